"""The run folder's files: telemetry.csv as the flight goes, summary.json when it ends.

Rows are flushed block by block, so a crash or Ctrl-C leaves a complete, readable
file up to the last block.  summary.json is written at the end of the run, whole: to a
temporary file that is then renamed over it.
"""

from __future__ import annotations

import csv
import json
import os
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
        csv.writer(self._file).writerow(self.columns)
        self._file.flush()
        # A row is one %-format of all its numbers, as csv.writer would lay them out (12
        # significant digits, CRLF); per value, formatting costs a third as much.
        self._row_format = ",".join(["%.12g"] * len(self.columns)) + "\r\n"

    def samples(self, t_s: np.ndarray, rows: np.ndarray) -> None:
        self._file.write("".join(self._row_format % tuple(row) for row in rows.tolist()))
        self._file.flush()

    def close(self, summary: dict) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


class SummarySink(Sink):
    """summary.json: the summary a run is closed with, indented JSON."""

    def __init__(self, path: Path | str):
        self.path = Path(path)

    def close(self, summary: dict) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_name(f".{self.path.name}.tmp")
        tmp.write_text(json.dumps(summary, indent=2) + "\n")
        os.replace(tmp, self.path)
