"""The run folder's files: telemetry.csv as the flight goes, summary.json when it ends.

Rows are written block by block, each block straight to the file (no buffer of
Python's in between), so a crash, a signal or a kill leaves a readable file of whole
rows up to the last block.  A write that fails (a full disk) is undone to the end of
the last whole block and raises :class:`~flightfaux.sim.sink.FileError`, which ends the
run: the file keeps every row before that block, each whole.

summary.json is written at finish(), after every other sink of the run has finished
(the run's sinks hand it the last place), whole: to a temporary file, flushed to the
disk, then renamed over summary.json.  A reader that sees summary.json sees the
run's files complete.
"""

from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path

import numpy as np

from flightfaux.sim.sink import FileError, Sink


def _why(exc: OSError) -> str:
    return exc.strerror or str(exc)


class CsvSink(Sink):
    def __init__(self, path: Path | str):
        self.path = Path(path)
        self._fd: int | None = None
        self.rows = 0  # whole rows in the file
        self._bytes = 0  # the file's length: header and whole rows
        self._t_last: float | None = None

    def open(self, meta: dict) -> None:
        super().open(meta)
        header = io.StringIO()
        csv.writer(header).writerow(self.columns)  # CRLF, as csv.writer writes rows
        # A row is one %-format of all its numbers, as csv.writer would lay them out (12
        # significant digits, CRLF); per value, formatting costs a third as much.
        self._row_format = ",".join(["%.12g"] * len(self.columns)) + "\r\n"
        self.rows, self._bytes, self._t_last = 0, 0, None
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)
            self._write(header.getvalue().encode())
        except OSError as exc:
            self._abandon()
            raise FileError(f"cannot write {self.path} ({_why(exc)})") from exc

    def samples(self, t_s: np.ndarray, rows: np.ndarray) -> None:
        if self._fd is None or not len(rows):
            return
        data = "".join(self._row_format % tuple(row) for row in rows.tolist()).encode()
        try:
            self._write(data)
        except OSError as exc:
            self._abandon()
            raise FileError(f"cannot write {self.path} ({_why(exc)}): {self.kept()}") from exc
        self.rows += len(rows)
        self._t_last = float(rows[-1, 0])

    def kept(self) -> str:
        """What the file holds, in words: "it keeps 540 whole rows, to t = 26.95 s"."""
        if not self.rows:
            return "it keeps its header and no rows"
        return f"it keeps {self.rows} whole rows, to t = {self._t_last:.2f} s"

    def close(self, summary: dict) -> None:
        if self._fd is not None:
            fd, self._fd = self._fd, None
            os.close(fd)

    def _write(self, data: bytes) -> None:
        view = memoryview(data)
        while view:
            view = view[os.write(self._fd, view):]  # a short write (a disk filling) goes on
        self._bytes += len(data)

    def _abandon(self) -> None:
        """After a failed write: cut what was written of the block, close the file."""
        if self._fd is None:
            return
        fd, self._fd = self._fd, None
        try:
            os.ftruncate(fd, self._bytes)  # frees space: it cannot fail for a full disk
        except OSError:
            pass
        finally:
            os.close(fd)


class SummarySink(Sink):
    """summary.json: the summary the run is closed with, indented JSON, written at finish()."""

    def __init__(self, path: Path | str):
        self.path = Path(path)
        self._summary: dict | None = None

    def close(self, summary: dict) -> None:
        self._summary = summary

    def finish(self) -> None:
        if self._summary is None:
            return
        summary, self._summary = self._summary, None
        write_atomic(self.path, json.dumps(summary, indent=2) + "\n")


def write_atomic(path: Path, text: str) -> None:
    """``text`` to ``path`` whole or not at all: a temporary file beside it, flushed to the
    disk, renamed over it.  A failure removes the temporary file and raises FileError."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass
        raise FileError(f"cannot write {path} ({_why(exc)})") from exc
