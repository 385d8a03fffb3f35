"""References tabulated per control step: r_k is a row of a table (no work in the loop)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from flightfaux.jit import kernel


class TableState(NamedTuple):
    table: np.ndarray        # (steps, len(names))
    disturbance: np.ndarray  # the measured disturbance d, none: shape (0,)


@kernel(inline=True)
def refer(s, k, t, y):
    """r of step k, and the (empty) measured disturbance."""
    return s.table[k], s.disturbance


class TableReference:
    def __init__(self, table, names):
        table = np.ascontiguousarray(table, dtype=float)
        if table.ndim != 2 or table.shape[1] != len(names):
            raise ValueError(f"TableReference: a table of {len(names)} columns, got {table.shape}")
        self.names = tuple(names)
        self.state = TableState(table, np.zeros(0))

    def __call__(self, k, t, y):
        return refer(self.state, k, t, y)

    def kernels(self):
        return refer, self.state
