"""Applications: one flight, replay, sweeps, and the thesis's examples and studies."""
