"""The flight figures as a sink: it keeps the rows it is handed and, when the run
closes, draws the PNGs of :func:`~flightfaux.telemetry.flight_figures.write_flight_figures`
(the thesis's Figs. 7.3-7.19) into the run folder.

So a flight draws its figures from what it flew, without reading telemetry.csv back;
a flight that ended early is drawn up to where it ended.  The figures are drawn into
a temporary folder inside the run folder and each is then renamed into place, so a
failure (a full disk) leaves no torn PNG: the figures drawn before it, whole, or none.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np

from flightfaux.sim.sink import Sink
from flightfaux.telemetry.columns import FLIGHT_COLUMNS

#: Every figure a flight draws (write_flight_figures's files): what a new run in the same
#: folder removes first (flightfaux.apps.flight.clear_run).
FIGURES = ("xy_track.png", "altitude.png", "euler_angles.png", "alpha_beta.png",
           "velocities.png", "rates.png", "surfaces_thrust.png", "wind.png")
FIGURES_TMP = ".figures.tmp"  # the temporary folder's name (and prefix) in the run folder


class FiguresSink(Sink):
    """Write the flight figures into ``out_dir`` at close; ``files`` names those written.

    The controller of ``meta`` ("SDRE" or "FPRE") heads every figure.
    """

    def __init__(self, out_dir: Path | str):
        self.out_dir = Path(out_dir)
        self.files: list[str] = []
        self._rows: list[np.ndarray] = []

    def open(self, meta: dict) -> None:
        super().open(meta)
        missing = [c for c in FLIGHT_COLUMNS if c not in self.columns]
        if missing:
            raise ValueError(f"FiguresSink: the telemetry lacks {', '.join(missing)}")
        self._take = [self.columns.index(c) for c in FLIGHT_COLUMNS]  # to the figures' layout
        self._title = str(meta.get("controller", "flight")).upper()
        self._rows = []

    def samples(self, t_s, rows) -> None:
        self._rows.append(np.asarray(rows, dtype=float).reshape(-1, len(self.columns))[:, self._take])

    def close(self, summary: dict) -> None:
        from flightfaux.telemetry.flight_figures import write_flight_figures  # matplotlib

        rows, self._rows = self._rows, []
        if not any(len(block) for block in rows):
            return  # a run that failed at once: nothing to draw
        self.out_dir.mkdir(parents=True, exist_ok=True)
        paths = [leg.get("path") for leg in summary.get("legs", ())]
        tmp = self.out_dir / f"{FIGURES_TMP}-{os.getpid()}"
        self.files = []
        try:
            tmp.mkdir(exist_ok=True)
            files = write_flight_figures(np.concatenate(rows), tmp, self._title, paths)
            for name in files:
                os.replace(tmp / name, self.out_dir / name)
                self.files.append(name)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
