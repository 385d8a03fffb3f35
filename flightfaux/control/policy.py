"""What a controller sees each step, and the gain formulas every controller shares.

A policy is called once per control step with an :class:`Observation` and
returns the input u.  It owns its state (P, g, an estimate, an internal
model's state), which ``reset()`` restores, and reports per-step scalars in
``diagnostics()`` for the sinks.  Full-state policies read ``obs.x``;
output-feedback policies read only ``obs.y``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flightfaux import kernels, riccati
from flightfaux.control.gains import RiccatiLaw

#: A compiled step's status: 0 goes on; a policy's own statuses are POLICY_STATUS and up
#: (below it they are the plant's), and :meth:`Policy.resolve` mends or raises on them.
OK = 0
POLICY_STATUS = 100


@dataclass(frozen=True)
class Observation:
    k: int
    t: float
    y: np.ndarray
    x: np.ndarray | None = None
    r: np.ndarray | None = None
    d: np.ndarray | None = None
    w: np.ndarray | None = None  # what the model's matrices are scheduled on, besides x


class Policy:
    """Base of every controller: ``reset()``, ``__call__(obs) -> u``, ``diagnostics()``."""

    laws: tuple[RiccatiLaw, ...] = ()
    batchable = False  # True: __call__ takes stacked observations and select() keeps points

    def reset(self) -> None:
        for law in self.laws:
            law.reset()

    def select(self, keep) -> None:
        """Keep only the points ``keep`` of a batch (simulate drops those that failed);
        a batchable policy extends this with its own stacked state."""
        for law in self.laws:
            law.P = law.P[keep]

    def __call__(self, obs: Observation) -> np.ndarray:  # pragma: no cover - contract
        raise NotImplementedError(f"{type(self).__name__} must implement __call__")

    def resolve(self, status: int, t: float) -> None:
        """Mend what a compiled step of this policy reported (``status``), or raise."""
        raise NotImplementedError(f"{type(self).__name__} runs no compiled step")

    def diagnostics(self) -> dict[str, float]:
        """Scalars of the step just taken: ||P||_F per law, and the failure counts.

        Frobenius norms: they cost a dot product per step where the 2-norm costs an SVD.
        """
        out: dict[str, float] = {}
        for name, law in zip(self.law_names, self.laws):
            out[f"{name}_norm"] = float(np.linalg.norm(law.P)) if law.P is not None else np.nan
            out[f"{name}_failures"] = float(law.stats.failures)
        return out

    @property
    def law_names(self) -> tuple[str, ...]:
        return tuple("P" if i == 0 else "Q" for i, _ in enumerate(self.laws))


def _fpre_discrete_gain(law: RiccatiLaw, A, B):
    """(K, P_k) of a discrete FPRE law, which steps on to P_{k+1} in the same pass (3.45), (5.23)."""
    P = law.initial(A, B)
    K, P_next = riccati.discrete_gain_step(P, A, B, law.R1, law.R2)
    law.advance(P_next, finite=True)  # discrete_gain_step raised if it was not
    return K, P


def regulator_gain(law: RiccatiLaw, A, B, t: float):
    """(K, P): K = -R2^-1 B^T P (5.10) in continuous time, -(B^T P B + R2)^-1 B^T P A (5.23) in discrete."""
    if law.discrete and law.kind == "fpre":
        return _fpre_discrete_gain(law, A, B)
    P = law(A, B, t)
    if law.discrete:
        return riccati.discrete_gain(P, A, B, law.R2), P
    return riccati.continuous_gain(P, B, law.R2), P


def estimator_gain(law: RiccatiLaw, A, C, t: float):
    """(F, Q) by duality: F = Q C^T V2^-1 (5.16) or A Q C^T (C Q C^T + V2)^-1 (5.45), (3.76).

    ``law`` carries V1, V2 as its R1, R2 and is fed (A^T, C^T), so Q solves
    (5.17) / (5.46) / (3.77) with the same solver as the regulator; in discrete time
    F^T is minus the regulator gain (5.23) of (A^T, C^T, Q, V2), Q and V2 being symmetric.
    """
    At, Ct = A.mT, C.mT  # .mT, not .T: stacks (..., n, n) of a batch transpose matrix by matrix
    if law.discrete and law.kind == "fpre":
        K, Q = _fpre_discrete_gain(law, At, Ct)
        return -K.mT, Q
    Q = law(At, Ct, t)
    if law.discrete:
        return -riccati.discrete_gain(Q, At, Ct, law.R2).mT, Q
    return Q @ Ct @ np.linalg.inv(law.R2), Q


def rk4_linear(M: np.ndarray, c: np.ndarray, x: np.ndarray, dt: float) -> np.ndarray:
    """One RK4 step of xdot = M x + c with M, c frozen over dt (a sampled compensator)."""
    f64 = np.ascontiguousarray
    return kernels.rk4_linear(f64(M, dtype=float), f64(c, dtype=float), f64(x, dtype=float),
                              float(dt))
