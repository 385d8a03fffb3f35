"""The one controller core: Riccati laws and the policies built on them."""

from flightfaux.control.gains import RiccatiLaw
from flightfaux.control.internal_model import (
                                               InternalModel,
                                               InternalModelControl,
                                               double_integrator,
                                               in_series,
                                               integrator,
                                               oscillator,
)
from flightfaux.control.observer import ObserverCompensator
from flightfaux.control.policy import Observation, Policy
from flightfaux.control.regulator import StateFeedback
from flightfaux.control.tracking import Tracking

__all__ = ["RiccatiLaw", "InternalModel", "InternalModelControl", "in_series", "double_integrator",
           "integrator", "oscillator", "ObserverCompensator", "Observation", "Policy",
           "StateFeedback", "Tracking"]
