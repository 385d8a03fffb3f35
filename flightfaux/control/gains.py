"""Riccati laws: how a controller obtains P at each step.

One object, :class:`RiccatiLaw`, serves every controller of the thesis: the
regulator (with A, B, R1, R2) and, by duality, the estimator (with A^T, C^T,
V1, V2) of (5.17), (5.46), (3.77).  Its ``kind`` says where P comes from:

``"sdre"``
    the algebraic equation solved at the current point, (5.11) / (5.24);
    where it has no stabilising solution the last good P is kept, the failure
    is counted and the reason is kept (``last_failure``).  A ``P0`` given to an
    SDRE law is the fallback before its first successful solve; without one, a
    failure at the first point raises.
``"fpre"``
    the forward-propagating equation, continuous (2.46), (4.4), (6.10)
    integrated over ``dt`` with the current A, B frozen, or discrete (6.3), (3.45),
    from ``P0``; ``P0="are"`` starts from the algebraic solution at the first
    point, as Section 7.5.1 starts the aircraft's FPRE.  A solution that stops
    being finite raises RiccatiError.
``"fixed"``
    P computed once from the first point and then held (LQ on the plant's
    linearisation; the "ARE" comparisons of Chapters 3 and 4).
``"schedule"``
    P(t) from a given function (BPRE solutions of Chapter 2).

The law only produces P; turning P into K or F is the controller's business
(continuous (2.4) or discrete (5.23)).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from flightfaux import kernels, riccati

KINDS = ("sdre", "fpre", "fixed", "schedule")


@dataclass
class RiccatiStats:
    """Counters a run reports: solves, failures (kept the last good P), last reason."""

    solves: int = 0
    failures: int = 0
    last_failure: str | None = None
    first_failure_t: float | None = None


@dataclass
class RiccatiLaw:
    kind: str
    R1: np.ndarray
    R2: np.ndarray
    discrete: bool = False
    dt: float | None = None
    P0: np.ndarray | str | None = None
    schedule: Callable[[float], np.ndarray] | None = None
    P: np.ndarray | None = field(default=None, init=False)
    stats: RiccatiStats = field(default_factory=RiccatiStats, init=False)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"unknown Riccati law {self.kind!r}; choose one of {KINDS}")
        self.R1 = np.atleast_2d(np.asarray(self.R1, dtype=float))
        self.R2 = np.atleast_2d(np.asarray(self.R2, dtype=float))
        self.R2inv = np.linalg.inv(self.R2)
        if isinstance(self.P0, str) and self.P0 != "are":
            raise ValueError(f"P0 must be a matrix or 'are', got {self.P0!r}")
        if self.kind == "fpre":
            if self.P0 is None:
                raise ValueError("an FPRE law needs an initial condition P0 (a matrix or 'are')")
            if not self.discrete and not (self.dt and self.dt > 0):
                raise ValueError("a continuous FPRE law needs the step dt > 0 to integrate over")
        if self.kind == "schedule" and self.schedule is None:
            raise ValueError("a scheduled law needs schedule(t) -> P")
        self.reset()

    def reset(self) -> None:
        self.P = None if self.P0 is None or isinstance(self.P0, str) else np.array(self.P0, dtype=float)
        self.stats = RiccatiStats()

    def _solve(self, A, B):
        if self.discrete:
            return riccati.dare(A, B, self.R1, self.R2)
        if self.P is not None:  # warm start from the last P: the problems change little per step
            P = riccati.care_from_guess(A, B, self.R1, self.R2inv, self.P)
            if P is not None:
                return P
        return riccati.care(A, B, self.R1, self.R2)

    def initial(self, A, B) -> np.ndarray:
        """P of this step for an FPRE law; with P0 = "are", the algebraic solution at the first point."""
        if self.P is None:
            self.accept(self._solve(A, B))
        return self.P

    def advance(self, P_next: np.ndarray, finite: bool | None = None) -> None:
        """Take the FPRE solution of the next step; ``finite``: what the caller found when it
        checked, None to check here."""
        if not (np.all(np.isfinite(P_next)) if finite is None else finite):
            raise riccati.RiccatiError("forward Riccati solution is no longer finite (finite escape)")
        self.P = P_next

    def accept(self, P: np.ndarray) -> None:
        """Take an SDRE solution the caller solved and certified."""
        self.P = P
        self.stats.solves += 1

    def __call__(self, A: np.ndarray, B: np.ndarray, t: float = 0.0) -> np.ndarray:
        """P to use at this step, given the pseudo-linear A, B of this step.

        For FPRE, this returns P_k and then advances the internal state to
        P_{k+1} with this step's A, B, so the gain at step k uses P_k as (6.2).
        """
        if self.kind == "schedule":
            self.P = np.asarray(self.schedule(t), dtype=float)
            return self.P
        if self.kind == "fpre":
            P_now = self.initial(A, B)
            if self.discrete:
                P_next = riccati.fpre_discrete_step(P_now, A, B, self.R1, self.R2)
            else:
                S = kernels.input_weight(np.ascontiguousarray(B, dtype=float), self.R2inv)[0]
                P_next = riccati.fpre_continuous_step(P_now, A, S, self.R1, self.dt)
            self.advance(P_next)
            return P_now
        if self.kind == "fixed" and self.P is not None:
            return self.P
        return self.solve(A, B, t)

    def solve(self, A: np.ndarray, B: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Solve the algebraic equation at this point (from the last P where there is one) and
        take the answer; where it has no stabilising solution keep the last good P, count the
        failure and keep the reason.  Raises RiccatiError when there is no P to keep."""
        try:
            self.accept(self._solve(A, B))
        except riccati.RiccatiError as exc:
            self.stats.failures += 1
            self.stats.last_failure = str(exc)
            if self.stats.first_failure_t is None:
                self.stats.first_failure_t = t
            if self.P is None:
                raise riccati.RiccatiError(
                    f"{exc} at t = {t:g} and no earlier solution to fall back on") from None
        return self.P
