"""telemetry.csv: one row per telemetry sample, written as the flight goes.

Rows are flushed block by block, so a crash or Ctrl-C leaves a complete,
readable file up to the last block.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from flightfaux.sim.sink import Sink


class CsvSink(Sink):
    def __init__(self, path: Path | str):
        self.path = Path(path)
        self._file = None

    def open(self, meta: dict) -> None:
        super().open(meta)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = self.path.open("w", newline="")
        self._writer = csv.writer(self._file)
        self._writer.writerow(self.columns)
        self._file.flush()

    def samples(self, t_s: np.ndarray, rows: np.ndarray) -> None:
        self._writer.writerows([[f"{v:.12g}" for v in row] for row in rows])
        self._file.flush()

    def close(self, summary: dict) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
