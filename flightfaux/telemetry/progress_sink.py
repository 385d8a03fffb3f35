"""The progress bar as a sink: a long flight or replay shows how far it has come.

It reads the sim time of each block's last row against ``meta["duration_s"]`` (the
time the run ends at) and draws :class:`~flightfaux.telemetry.progress.Progress` on
stderr; like the bar, it stays silent when stderr is not a terminal, so piped
output stays clean.
"""

from __future__ import annotations

from contextlib import ExitStack
from typing import TextIO

import numpy as np

from flightfaux.sim.sink import Sink
from flightfaux.telemetry.progress import MIN_WALL_S, Progress


class ProgressSink(Sink):
    """``label`` starts the line ("fly", "replay"); ``stream`` and ``min_wall_s`` as for Progress."""

    def __init__(self, label: str = "", stream: TextIO | None = None, min_wall_s: float = MIN_WALL_S):
        self.label, self.stream, self.min_wall_s = label, stream, min_wall_s
        self._bar: Progress | None = None
        self._open = ExitStack()

    def open(self, meta: dict) -> None:
        super().open(meta)
        self._end_s = meta.get("duration_s")  # none: no bar
        self._bar = self._open.enter_context(Progress(self.label, self.stream, self.min_wall_s))
        self._first = True

    def samples(self, t_s, rows) -> None:
        t_s = np.asarray(t_s, dtype=float).reshape(-1)
        if self._bar is None or self._end_s is None or t_s.size == 0:
            return
        if self._first:  # the bar measures from the run's first sample
            self._bar.update(float(t_s[0]), float(self._end_s))
            self._first = False
        self._bar.update(float(t_s[-1]), float(self._end_s))

    def close(self, summary: dict) -> None:
        self._open.close()  # ends the bar's line if it drew one
        self._bar = None
