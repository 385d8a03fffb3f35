"""The thesis's tactical UAV (Chapter 7): parameters, equations of motion, SDC models, JSBSim plant."""

from flightfaux.aircraft.eom import aero_forces_moments, rhs
from flightfaux.aircraft.jsbsim_plant import X_IN, X_OUT, JSBSimAircraft, StateIndex, TrimPoint
from flightfaux.aircraft.parameters import TacticalUAV, isa_density_kgpm3
from flightfaux.aircraft.sdc import inner_matrices, inner_model, outer_B, outer_model

__all__ = ["aero_forces_moments", "rhs", "X_IN", "X_OUT", "JSBSimAircraft", "StateIndex",
           "TrimPoint", "TacticalUAV", "isa_density_kgpm3", "inner_matrices", "inner_model",
           "outer_B", "outer_model"]
