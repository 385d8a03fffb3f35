"""Plants: what a policy controls, behind one interface (the JSBSim aircraft, a model's truth simulation)."""
