"""A recorder of named columns at every control step, compiled, handed out in blocks.

A row's columns are picked by name from what a step has: the plant's measurement y,
the reference r, the input u as applied and the policy's diagnostics.  The picking is
worked out once (:class:`RowRecorder`); each step copies by index
(:func:`record_row`), inside the compiled step when the loop runs one.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from flightfaux.jit import kernel
from flightfaux.sim.loop import BLOCK_STEPS

NEW_BLOCK, TOTAL = 0, 1  # RowState.count: rows in the current block, rows so far


class RowState(NamedTuple):
    rows: np.ndarray    # (block, columns)
    source: np.ndarray  # per column, its place in concat(y, r, u, diagnostics)
    count: np.ndarray   # int64 [NEW_BLOCK, TOTAL]


@kernel(inline=True)
def record_row(s, y, r, u, diag):
    """Append the row of this step (see the module docstring)."""
    i = s.count[NEW_BLOCK]
    ny, nr, nu = y.size, r.size, u.size
    row = s.rows[i]
    for j in range(s.source.size):
        q = s.source[j]
        if q < ny:
            row[j] = y[q]
        elif q < ny + nr:
            row[j] = r[q - ny]
        elif q < ny + nr + nu:
            row[j] = u[q - ny - nr]
        else:
            row[j] = diag[q - ny - nr - nu]
    s.count[NEW_BLOCK] = i + 1
    s.count[TOTAL] += 1


@kernel(inline=True)
def record(s, k, t, y, r, d, u, policy, plant):
    """The loop's RECORD part, compiled: the policy's state carries its diagnostics as ``diag``."""
    record_row(s, y, r, u, policy.diag)


class RowRecorder:
    """Rows of ``columns``, each found among the names of y, r, u and the diagnostics."""

    def __init__(self, columns, *, measurement, reference, inputs, diagnostics):
        sources = [*measurement, *reference, *inputs, *diagnostics]
        place = {}
        for i, name in enumerate(sources):
            place.setdefault(name, i)  # the first source of a name wins: the plant's measurement
        missing = [c for c in columns if c not in place]
        if missing:
            raise ValueError(f"RowRecorder: no source for the columns {', '.join(missing)}")
        self.columns = tuple(columns)
        self.diagnostic_names = tuple(diagnostics)
        # A block of the loop's rows between two hand-overs: the compiled record does not
        # check bounds, so the capacity is the loop's own constant.
        self.state = RowState(np.zeros((BLOCK_STEPS, len(columns))),
                              np.array([place[c] for c in columns], dtype=np.int64),
                              np.zeros(2, dtype=np.int64))

    @property
    def count(self) -> int:
        return int(self.state.count[TOTAL])

    def kernels(self):
        return record, self.state

    def record(self, k, t, obs, r, d, u, policy, plant) -> None:
        diagnostics = policy.diagnostics()
        record_row(self.state, obs.y, r, np.asarray(u, dtype=float),
                   np.array([diagnostics[n] for n in self.diagnostic_names], dtype=float))

    def take(self):
        """(first step, rows) of the block recorded since the last take, or None."""
        n = int(self.state.count[NEW_BLOCK])
        if not n:
            return None
        self.state.count[NEW_BLOCK] = 0
        return self.count - n, self.state.rows[:n].copy()

