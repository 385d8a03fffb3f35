"""A pseudo-linear model's truth simulation as a plant: the benchmark plants of the examples.

A discrete (Euler) model steps with its own Ts, a continuous one is integrated with
RK4 over dt with the input held.  ``measure(x)`` gives y (default C(x) x);
``full_state=False`` hides x from the policy.

A batch of runs: x0 of shape (B, n) runs B points at once with stacked arrays, each
point as it would run alone.  A point whose control or state stops being finite, or
that diverges, leaves the batch with its own failure (:meth:`ModelPlant.points`) and
the others go on; :meth:`push` then says POINTS_LEFT so that the loop drops the point
from the policy too.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from flightfaux.models.base import PseudoLinearModel
from flightfaux.plants.base import OK, POINTS_LEFT, Observed, Plant
from flightfaux.stacked import matvec

#: Statuses: every point has left (:meth:`ModelPlant.failure` gives the reason of the
#: highest-numbered point that failed).
ALL_LEFT = 1


class Point(NamedTuple):
    """How one point of a run ended: the steps it took, why it stopped, its last state."""

    steps: int
    failure: str | None
    final_x: np.ndarray


class ModelPlant(Plant):
    def __init__(self, truth: PseudoLinearModel, x0, *, dt: float | None = None,
                 measure: Callable[[np.ndarray], np.ndarray] | None = None,
                 full_state: bool = True, divergence: float = 1e8):
        if truth.is_discrete:
            if dt is not None and dt != truth.discrete_dt:
                raise ValueError(f"dt = {dt} disagrees with the discrete plant's Ts = "
                                 f"{truth.discrete_dt}")
            dt = truth.discrete_dt
        elif not (dt and dt > 0):
            raise ValueError("a continuous plant needs dt > 0")
        x0 = np.array(x0, dtype=float)
        if x0.ndim not in (1, 2) or x0.shape[-1] != truth.n:
            raise ValueError(f"x0 must have shape ({truth.n},), or (B, {truth.n}) for a batch, "
                             f"for {truth.name}; got shape {x0.shape}")
        self.truth, self.x0, self.dt_s = truth, x0, float(dt)
        self.measure = measure or (lambda s: matvec(truth.C(s), s))
        self.full_state, self.divergence = full_state, divergence
        self._diverged = f"state diverged (|x| > {divergence:g})"
        self.batched = x0.ndim == 2
        self.size = x0.shape[0] if self.batched else 1
        self.reset()

    def reset(self) -> None:
        self.x = self.x0.copy()
        self.k = 0
        self.live = np.arange(self.size)  # the points still running
        self._policy_live = self.live.copy()
        self.kept = None                  # of the last observation's rows, those still running
        self._steps = np.full(self.size, -1)
        self._failures: list[str | None] = [None] * self.size
        self._final: list[np.ndarray | None] = [None] * self.size
        self._left = False
        self.u = self.d = None

    def observe(self) -> Observed:
        return Observed(np.atleast_1d(self.measure(self.x)), self.x if self.full_state else None)

    def apply(self, u, d=None):
        """Hold u (and d) for this step; points whose u is not finite leave the batch."""
        u = np.atleast_1d(u)
        bad = ~np.all(np.isfinite(u), axis=-1)
        self.kept = ~np.atleast_1d(bad)
        if bad.any():
            self._leave(bad, self.k, "control is not finite")
            if not self.live.size:
                return u, ALL_LEFT
            u, self.x = u[self.kept], self.x[self.kept]
        self.u, self.d = u, d
        return u, OK

    def advance(self) -> None:
        self.x = self.truth.step(self.x, self.u, self.d, self.k * self.dt_s, self.dt_s)
        self.k += 1

    def push(self) -> int:
        self.advance()
        bad = ~np.all(np.isfinite(self.x), axis=-1)
        if bad.any() and self._drop(bad, "state is not finite"):
            return ALL_LEFT
        bad = np.max(np.abs(self.x), axis=-1) > self.divergence
        if bad.any() and self._drop(bad, self._diverged):
            return ALL_LEFT
        if self._left:
            self._left = False
            return POINTS_LEFT
        return OK

    def _drop(self, bad, why: str) -> bool:
        """The points flagged in ``bad`` leave after this step; True when none is left."""
        bad = np.atleast_1d(bad)
        self._leave(bad, self.k, why)
        if not self.live.size:
            return True
        self.x = self.x[~bad]
        return False

    def _leave(self, bad, k: int, why: str) -> None:
        """End the points flagged in ``bad`` (over the live ones) after k steps."""
        rows = self.x if self.batched else self.x[None]
        for j, i in enumerate(self.live[bad]):
            self._steps[i], self._failures[i] = k, f"t = {k * self.dt_s:g}: {why}"
            self._final[i] = rows[np.flatnonzero(bad)[j]].copy()
        self.live = self.live[~bad]
        self._left = True

    def take_kept(self) -> np.ndarray:
        """Which of the points the policy last knew are still running (for its ``select``)."""
        kept = np.isin(self._policy_live, self.live)
        self._policy_live = self.live.copy()
        return kept

    def stop(self, k: int, why: str) -> None:
        """End every point still running after k steps (an exception ended the run)."""
        if self.live.size:
            self._leave(np.ones(self.live.size, dtype=bool), k, why)

    def failure(self, status: int) -> str:
        return next(f for f in reversed(self._failures) if f is not None)

    def points(self) -> list[Point]:
        """Each point's end: the steps it took, its failure (None: it completed), its last state."""
        rows = self.x if self.batched else self.x[None]
        final = dict(zip(self.live.tolist(), rows))
        return [Point(self.k if s < 0 else int(s), f, final[i] if s < 0 else x)
                for i, (s, f, x) in enumerate(zip(self._steps, self._failures, self._final))]

    def save(self):
        return (self.x.copy(), self.k, self.live.copy(), self._steps.copy(),
                list(self._failures), list(self._final))

    def restore(self, snapshot) -> None:
        x, self.k, live, steps, failures, final = snapshot
        self.x, self.live, self._steps = x.copy(), live.copy(), steps.copy()
        self._failures, self._final = list(failures), list(final)
