"""Observer-based output feedback: (4.10)-(4.13), (5.14)-(5.19), (5.43)-(5.48), (6.4)-(6.7).

The compensator keeps an estimate xhat.  Its pseudo-linear matrices are
evaluated at the *modified* estimate xbar: xhat with every state that the
measurement reads directly (a row of C that is a unit vector) replaced by the
measured value, as Section 5.1.4 describes.  The control is u = K(xbar) xhat.
"""

from __future__ import annotations

import numpy as np

from flightfaux.control.gains import RiccatiLaw
from flightfaux.control.policy import (
    Observation,
    Policy,
    estimator_gain,
    regulator_gain,
    rk4_linear,
)
from flightfaux.models.base import PseudoLinearModel
from flightfaux.stacked import matvec


def directly_measured(C: np.ndarray) -> list[tuple[int, int]]:
    """(measurement row, state index) pairs for rows of C that read one state with unit gain."""
    pairs = []
    for i, row in enumerate(np.atleast_2d(C)):
        nz = np.flatnonzero(row)
        if nz.size == 1 and row[nz[0]] == 1.0:
            pairs.append((i, int(nz[0])))
    return pairs


def modified_estimate(xhat: np.ndarray, y: np.ndarray, pairs) -> np.ndarray:
    """xhat with the states of ``pairs`` (from :func:`directly_measured`) replaced by y's readings."""
    xbar = xhat.copy()
    for i, j in pairs:
        xbar[..., j] = y[..., i]
    return xbar


class ObserverCompensator(Policy):
    """Observer-based compensator; ``law`` for K, ``estimator`` (carrying V1, V2) for F.

    Continuous model: xhat' = A xhat + B u + F (y - C xhat) integrated over ``dt``
    with the step's matrices frozen (5.14).  Discrete model:
    xhat_{k+1} = (A + B K - F C) xhat + F y (5.43).  A discrete batch of B points:
    ``xhat0`` of shape (B, n) and laws started from stacks P0 of shape (B, n, n).
    """

    batchable = True

    def __init__(self, model: PseudoLinearModel, law: RiccatiLaw, estimator: RiccatiLaw,
                 xhat0, dt: float | None = None, modify: bool = True):
        if law.discrete != model.is_discrete or estimator.discrete != model.is_discrete:
            raise ValueError("regulator and estimator laws must match the model's time base")
        if not model.is_discrete and not (dt and dt > 0):
            raise ValueError("a continuous compensator needs its step dt > 0")
        self.model = model
        self.laws = (law, estimator)
        self.xhat0 = np.array(xhat0, dtype=float)
        self.dt = dt
        self.modify = modify
        self.reset()

    def reset(self) -> None:
        super().reset()
        self.xhat = self.xhat0.copy()

    def select(self, keep) -> None:
        super().select(keep)
        self.xhat = self.xhat[keep]

    def __call__(self, obs: Observation) -> np.ndarray:
        m, t, xhat, y = self.model, obs.t, self.xhat, obs.y
        C = m.C(xhat)
        xbar = modified_estimate(xhat, y, directly_measured(C)) if self.modify else xhat
        A, B, C = m.A(xbar, t), m.B(xbar, t), m.C(xbar)
        K, _ = regulator_gain(self.laws[0], A, B, t)
        F, _ = estimator_gain(self.laws[1], A, C, t)
        u = matvec(K, xhat)
        if m.is_discrete:
            self.xhat = matvec(A + B @ K - F @ C, xhat) + matvec(F, y)
        else:
            self.xhat = rk4_linear(A - F @ C, B @ u + F @ y, xhat, self.dt)
        return u

    def diagnostics(self) -> dict[str, float]:
        out = super().diagnostics()
        out["xhat_norm"] = float(np.linalg.norm(self.xhat))
        return out
