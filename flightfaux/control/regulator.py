"""Full-state-feedback regulators: SDRE (5.9)-(5.11), (5.22)-(5.24); FPRE (2.46), (4.2)-(4.4), (6.1)-(6.3)."""

from __future__ import annotations

import numpy as np

from flightfaux.control.gains import RiccatiLaw
from flightfaux.control.policy import Observation, Policy, regulator_gain
from flightfaux.models.base import PseudoLinearModel
from flightfaux.stacked import matvec


class StateFeedback(Policy):
    """u = K(x) x with K from ``law`` at the pseudo-linear A(x, t), B(x, t) of ``model``.

    The model's time base decides the gain formula: a continuous model gives
    (2.4)/(5.10), an Euler-discretised one (5.23)/(6.2).  A batch of B points: x of
    shape (B, n) and a law started from a stack P0 of shape (B, n, n).
    """

    batchable = True

    def __init__(self, model: PseudoLinearModel, law: RiccatiLaw):
        if law.discrete != model.is_discrete:
            raise ValueError(f"law is {'discrete' if law.discrete else 'continuous'} but model "
                             f"{model.name} is {'discrete' if model.is_discrete else 'continuous'}")
        self.model = model
        self.laws = (law,)

    def __call__(self, obs: Observation) -> np.ndarray:
        x = obs.x
        K, _ = regulator_gain(self.laws[0], self.model.A(x, obs.t), self.model.B(x, obs.t), obs.t)
        return matvec(K, x)
