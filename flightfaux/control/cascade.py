"""Two tracking loops in cascade, as one policy: the outer loop's input, through a link, is
the inner loop's reference.  The thesis's dual-loop autopilot (Section 7.2) is one.

The step is written once, :func:`cascade_step`, over its parts:

    OUTER_INPUTS(link, y, r)        -> (x, r, d, w) of the outer loop
    OUTER(loop, k, t, x, r, d, w)   -> (du, status)       a Tracking step
    INNER_INPUTS(link, y, r, du)    -> (x, r, d, w) of the inner loop
    INNER(loop, k, t, x, r, d, w)   -> (du, status)
    COMMIT(loop)                       both loops take their step only when both could
    OUTPUT(link, y, r, du)          -> u before the limits
    REPORT(diag, outer law, inner law, r_in, saturated)

``y`` is the plant's measurement, ``r`` the reference the link knows how to read.
The constructor binds the parts to compiled kernels (the loops' laws on their models'
compiled matrices; :meth:`Cascade.kernels` hands them to the loop); with ``compiled=False``
the policy runs the same
definition with its two :class:`Tracking` policies called from Python.  A test flies
both and holds them to round-off.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from flightfaux import kernels
from flightfaux.control import tracking
from flightfaux.control.policy import OK, POLICY_STATUS, Observation, Policy
from flightfaux.control.tracking import Tracking, law_commit, law_step
from flightfaux.jit import compose, kernel

#: status = LOOP_STATUS * (1 + loop) + the law's status, loop 0 outer, 1 inner
LOOP_STATUS = POLICY_STATUS


class CascadeState(NamedTuple):
    outer: tracking.LoopState
    inner: tracking.LoopState
    link: tuple
    diag: np.ndarray  # the inner reference, ||P|| and ||K|| of both loops, failures, saturated


class Link(NamedTuple):
    """How a cascade reads the plant and the reference: compiled functions and their constants.

    ``state`` must have ``lo`` and ``hi``, the limits of the plant's inputs; ``reference_names``
    name the inner loop's reference (reported in the diagnostics).  ``output`` may return
    an array of the link's own, which the cascade clips in place.
    """

    state: tuple
    outer_inputs: object
    inner_inputs: object
    output: object
    reference_names: tuple[str, ...]


def loop_step(s, k, t, x, r, d, w):
    """A Tracking step on a model's compiled matrices (bound: MATRICES)."""
    A, B, D1 = MATRICES(x, w, s.consts)  # noqa: F821 - bound by compose
    status = law_step(s.law, A, B, D1, x, r, d, k)
    return tracking.vec(s.law, tracking.U_), status


def cascade_step(c, k, t, y, r, d):
    """One step of the cascade: (u within the limits, status)."""
    x_o, r_o, d_o, w_o = OUTER_INPUTS(c.link, y, r)  # noqa: F821 - the parts are bound by compose
    du_o, status = OUTER(c.outer, k, t, x_o, r_o, d_o, w_o)  # noqa: F821
    if status != OK:
        return np.zeros(c.link.lo.size), LOOP_STATUS + status
    x_i, r_i, d_i, w_i = INNER_INPUTS(c.link, y, r, du_o)  # noqa: F821
    du_i, status = INNER(c.inner, k, t, x_i, r_i, d_i, w_i)  # noqa: F821
    if status != OK:
        return np.zeros(c.link.lo.size), 2 * LOOP_STATUS + status
    COMMIT(c.outer)  # noqa: F821
    COMMIT(c.inner)  # noqa: F821
    u, saturated = clipped(OUTPUT(c.link, y, r, du_i), c.link.lo, c.link.hi)  # noqa: F821
    REPORT(c.diag, c.outer.law, c.inner.law, r_i, saturated)  # noqa: F821
    return u, OK


@kernel(inline=True)
def clipped(u, lo, hi):
    """(u within [lo, hi], clipped in place; whether any input was at a limit)."""
    saturated = False
    for i in range(u.size):
        v = np.minimum(np.maximum(u[i], lo[i]), hi[i])  # NaN stays NaN
        saturated |= v != u[i]
        u[i] = v
    return u, saturated


@kernel(inline=True)
def report(diag, outer, inner, r_in, saturated):
    """The diagnostics a cascade step leaves: r_in, ||P||_F and ||K||_F (inner, outer), failures."""
    n = r_in.size
    diag[:n] = r_in
    diag[n] = kernels.frobenius(tracking.mat(inner, tracking.P_))
    diag[n + 1] = kernels.frobenius(tracking.mat(outer, tracking.P_))
    diag[n + 2] = kernels.frobenius(tracking.mat(inner, tracking.K_))
    diag[n + 3] = kernels.frobenius(tracking.mat(outer, tracking.K_))
    diag[n + 4] = outer.flags[tracking.FAILURES] + inner.flags[tracking.FAILURES]
    diag[n + 5] = 1.0 if saturated else 0.0


def _no_commit(loop):
    """The plain path's loops are Tracking policies, which commit their own steps."""


class CompiledLoop(NamedTuple):
    """A loop as a compiled cascade sees it: its law's state and its model's constants."""

    law: tracking.LoopState
    consts: np.ndarray


def _plain_loop(policy: Tracking):
    def step(loop, k, t, x, r, d, w):
        return policy(Observation(k, t, x, x, r, d, w)), OK
    return step


class Cascade(Policy):
    """``outer`` and ``inner`` Tracking policies joined by ``link`` (see the module docstring).

    ``compiled`` (default) runs each step as one compiled call; both models then need a
    compiled ``kernel``.  ``names`` label the loops in the diagnostics (``P_in_norm``, ...).
    """

    def __init__(self, outer: Tracking, inner: Tracking, link: Link, *, compiled: bool = True,
                 names: tuple[str, str] = ("out", "in")):
        self.outer, self.inner, self.link = outer, inner, link
        self.compiled = compiled
        o, i = names
        self.diagnostic_names = (*link.reference_names, f"P_{i}_norm", f"P_{o}_norm",
                                 f"K_{i}_norm", f"K_{o}_norm", "riccati_failures", "saturated")
        for loop in (outer, inner):
            if compiled and loop.model.kernel is None:
                raise ValueError(f"a compiled cascade needs compiled matrices for {loop.model.name}")
        if compiled:
            self._step = compose(
                cascade_step, compiled=True, inline=True, OUTER_INPUTS=link.outer_inputs,
                OUTER=compose(loop_step, compiled=True, inline=True,
                              MATRICES=outer.model.kernel[0]),
                INNER_INPUTS=link.inner_inputs,
                INNER=compose(loop_step, compiled=True, inline=True,
                              MATRICES=inner.model.kernel[0]),
                COMMIT=_commit, OUTPUT=link.output, REPORT=report)
        else:
            self._step = compose(
                cascade_step, compiled=False, OUTER_INPUTS=link.outer_inputs,
                OUTER=_plain_loop(outer), INNER_INPUTS=link.inner_inputs,
                INNER=_plain_loop(inner), COMMIT=_no_commit, OUTPUT=link.output, REPORT=report)
        self.reset()

    def kernels(self):
        """The compiled step ``(state, k, t, y, r, d) -> (u, status)`` and :attr:`state`, or
        None for a cascade run from Python."""
        return (self._step, self.state) if self.compiled else None

    def reset(self) -> None:
        self.outer.reset()
        self.inner.reset()
        diag = np.full(len(self.diagnostic_names), np.nan)
        if self.compiled:
            self.state = CascadeState(CompiledLoop(self.outer.state, self.outer.model.kernel[1]),
                                      CompiledLoop(self.inner.state, self.inner.model.kernel[1]),
                                      self.link.state, diag)
        else:
            self.state = CascadeState(CompiledLoop(self.outer.state, np.zeros(0)),
                                      CompiledLoop(self.inner.state, np.zeros(0)),
                                      self.link.state, diag)

    def __call__(self, obs: Observation) -> np.ndarray:
        u, status = self._step(self.state, obs.k, obs.t, obs.y, obs.r, obs.d)
        while status != OK:
            self.resolve(status, obs.t)
            u, status = self._step(self.state, obs.k, obs.t, obs.y, obs.r, obs.d)
        return u.copy()  # the link's own array, which the next step overwrites

    def resolve(self, status: int, t: float) -> None:
        """After a step returned ``status``: give the loop that asked its P (the step is then
        taken again), or raise RiccatiError for one that escaped."""
        (self.outer, self.inner)[status // LOOP_STATUS - 1].resolve(status % LOOP_STATUS, t)

    def diagnostics(self) -> dict[str, float]:
        return dict(zip(self.diagnostic_names, self.state.diag.tolist()))

    @property
    def failures(self) -> int:
        """Steps whose CARE had no stabilising solution (the last good P was kept), both loops."""
        return int(self.outer.state.flags[tracking.FAILURES] + self.inner.state.flags[tracking.FAILURES])


@kernel(inline=True)
def _commit(loop):
    law_commit(loop.law)
