"""A one-line progress bar on stderr for long runs; silent when stderr is not a terminal."""

from __future__ import annotations

import sys
import time
from typing import TextIO

MIN_WALL_S = 2.0     # short runs finish before a bar would help
REDRAW_S = 0.1
WIDTH = 30


class Progress:
    """``with Progress("fly") as bar: ... bar.update(t_s, t_end)``.

    Draws nothing when ``stream`` (default stderr) is not a TTY, and nothing until
    the run has taken ``min_wall_s`` of wall time.  The bar shows sim time, the
    speed relative to real time and an estimate of the time left.
    """

    def __init__(self, label: str = "", stream: TextIO | None = None, min_wall_s: float = MIN_WALL_S):
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        try:
            self.enabled = self.stream.isatty()
        except (AttributeError, ValueError):  # no isatty, or a closed stream
            self.enabled = False
        self.min_wall_s = min_wall_s
        self.drawn = False
        self._start_wall = time.monotonic()
        self._start_t: float | None = None
        self._last_draw = -float("inf")

    def __enter__(self) -> Progress:
        self._start_wall = time.monotonic()
        return self

    def __exit__(self, *exc) -> bool:
        if self.drawn:
            self.stream.write("\n")
            self.stream.flush()
        return False

    def update(self, t_s: float, t_end: float) -> None:
        """Sim time ``t_s`` reached, of a run that ends at ``t_end``."""
        if self._start_t is None:
            self._start_t = t_s
        now = time.monotonic()
        wall_s = now - self._start_wall
        if not self.enabled or wall_s < self.min_wall_s or now - self._last_draw < REDRAW_S:
            return
        self._last_draw = now
        span = t_end - self._start_t
        done = min(max((t_s - self._start_t) / span, 0.0), 1.0) if span > 0 else 1.0
        fill = int(round(done * WIDTH))
        speed = (t_s - self._start_t) / wall_s
        eta = f"{(t_end - t_s) / speed:.0f} s" if speed > 0 else "?"
        self.stream.write(f"\r{self.label} [{'#' * fill}{'.' * (WIDTH - fill)}] {100 * done:3.0f}%  "
                          f"t = {t_s:.1f}/{t_end:.1f} s  {speed:.1f}x real time  {eta} left\x1b[K")
        self.stream.flush()
        self.drawn = True
