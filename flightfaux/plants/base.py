"""The plant contract: what the one loop (:func:`flightfaux.sim.loop.run`) steps.

A plant holds the truth of a run and is driven through

    reset()                 back to the initial condition
    observe()               the measurement of the current state
    check(y)                0, or a status naming why the run cannot go on (crash, departure)
    apply(u, d)             take the input for this step; returns what is applied (limits)
    advance()               move on by one control step with the input applied
    save() / restore(s)     a snapshot of the state, and going back to it

A step of the loop is written once (:func:`flightfaux.sim.loop.step`) over parts: the
plant's ``observe``, ``check`` and ``apply`` are three of them.  A plant whose parts are
compiled (:meth:`Plant.kernels`) lets the loop run a step as one compiled call; between
steps :meth:`run_block` does the plant's own I/O (``pull`` before the step, ``push``
after it).

Statuses from 1 to 99 are the plant's; :meth:`failure` says what one means.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

OK = 0
#: A status of the plant's: some points of a batch left it, the others go on.
POINTS_LEFT = 99


class Observed(NamedTuple):
    """What a plant's :meth:`Plant.observe` gives the loop."""

    y: np.ndarray
    x: np.ndarray | None  # None where the policy may not see the state


class Plant:
    dt_s: float
    names: tuple[str, ...] = ()  # of the measurement, where it is a vector of named values

    # ---- the contract -------------------------------------------------------------------
    def reset(self) -> None:
        raise NotImplementedError(f"{type(self).__name__} must implement reset")

    def observe(self):
        raise NotImplementedError(f"{type(self).__name__} must implement observe")

    def check(self, y) -> int:
        return OK

    def apply(self, u, d=None):
        raise NotImplementedError(f"{type(self).__name__} must implement apply")

    def advance(self) -> None:
        raise NotImplementedError(f"{type(self).__name__} must implement advance")

    def save(self):
        raise NotImplementedError(f"{type(self).__name__} must implement save")

    def restore(self, snapshot) -> None:
        raise NotImplementedError(f"{type(self).__name__} must implement restore")

    def failure(self, status: int) -> str:
        """What ``status`` (from :meth:`check`, :meth:`apply` or :meth:`push`) means."""
        return f"plant status {status}"

    def stop(self, k: int, reason: str) -> None:
        """The run ended after k steps for ``reason`` (an exception or a signal, not a status)."""

    def take_kept(self):
        """After POINTS_LEFT: which of the points the policy last knew are still running."""
        raise NotImplementedError(f"{type(self).__name__} runs no batch")

    # ---- the loop's view ------------------------------------------------------------------
    def kernels(self):
        """``(observe, check, apply, state)``: compiled parts on a state of arrays, or None."""
        return None

    def pull(self) -> int:
        """I/O before a step (a plant whose state lives elsewhere reads it here)."""
        return OK

    def push(self) -> int:
        """After a step: advance with the input applied; a status if the new state is not viable."""
        self.advance()
        return OK

    def run_block(self, step: Callable, parts, k0: int, k1: int) -> tuple[int, int]:
        """Steps k0 ... k1 - 1 of ``step(k, t, parts)``; returns (the next step, status).

        On a status the block stops: a step's own status leaves k at that step (it did
        not happen), one of :meth:`push` after it (the step happened).
        """
        dt = self.dt_s
        for k in range(k0, k1):
            status = self.pull() or step(k, k * dt, parts)
            if status:
                return k, status
            status = self.push()
            if status:
                return k + 1, status
        return k1, OK
