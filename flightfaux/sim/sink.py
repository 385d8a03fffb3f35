"""The sink contract: a run hands every sink the same calls, in this order.

    open(meta)              once per run, before its first sample (meta: scenario, controller, ...)
    samples(t_s, rows)      a block of rows (2-D array, columns as ``columns``), in time order
    event(t_s, text, level) something happened (turn entry, saturation, failure, end of run)
    close(summary)          once per run, always (also after a failure or Ctrl-C), with its summary
    finish()                once, after the last run: release files, streams and connections

A sink may be handed several runs (the variants of a thesis example), each open ...
close; finish() comes after the last one, so what the runs share (one Rerun
recording) stays open between them.  Sinks only read.  A sink that fails must not
stop the run: :class:`SinkSet` reports the sink's error once and carries on
without it.  The one exception is :class:`FileError`, raised by the sinks that keep the
run (telemetry.csv, summary.json) when their file cannot be written: the run has
nothing left to fly for, so it ends (see :class:`SinkSet`).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np

log = logging.getLogger(__name__)


class FileError(Exception):
    """A file that keeps the run cannot be written (a full disk, a lost mount, no permission).

    Its text is one line naming the file, why, and what the file holds now (e.g. "cannot
    write out/telemetry.csv (No space left on device): it keeps 540 whole rows, to
    t = 26.95 s").
    """


class Sink:
    columns: Sequence[str] = ()

    def open(self, meta: dict) -> None:
        """Called once before the first sample; ``meta['columns']`` names the row layout."""
        self.columns = tuple(meta["columns"])

    def samples(self, t_s: np.ndarray, rows: np.ndarray) -> None:
        """A block of telemetry rows (``rows[:, i]`` is column ``columns[i]``)."""

    def event(self, t_s: float, text: str, level: str = "info") -> None:
        """A discrete event; ``level`` is "info", "warning" or "error"."""

    def close(self, summary: dict) -> None:
        """Called once at the end of each run, whatever ended it."""

    def finish(self) -> None:
        """Called once after the last run: nothing more will come."""


class SinkSet:
    """Hands every call to every sink.  One that raises is reported once and dropped; on
    its way out it is closed (unless closing failed) and finished (unless finishing
    failed), so its files and streams are released.  The others carry on (a sink's
    failure never ends a run).

    A :class:`FileError` is not reported here but kept in ``file_errors`` and raised: from
    samples() and event() at once (the sinks after it do not get the block, so every
    sink holds the same rows), from open() once every sink is opened; close() and
    finish() go on to the last sink and leave it in ``file_errors`` for the caller.
    After a FileError, another sink's OSError (the same full disk, most likely) is
    not reported a second time.
    """

    def __init__(self, sinks):
        self.sinks = list(sinks)
        self.file_errors: list[FileError] = []

    def _call(self, method: str, *args) -> None:
        failed = None
        for sink in list(self.sinks):
            try:
                getattr(sink, method)(*args)
            except FileError as exc:
                self.sinks.remove(sink)
                _release(sink, method, exc)
                self.file_errors.append(exc)
                if method in ("samples", "event"):
                    raise
                failed = failed or exc
            except Exception as exc:  # reported, never raised: see the class docstring
                if not (self.file_errors and isinstance(exc, OSError)):
                    log.error("flightfaux: %s.%s failed (%s); continuing without it",
                              type(sink).__name__, method, exc)
                self.sinks.remove(sink)
                _release(sink, method, exc)
        if failed is not None and method == "open":
            raise failed

    def open(self, meta: dict) -> None:
        self._call("open", meta)

    def samples(self, t_s: np.ndarray, rows: np.ndarray) -> None:
        self._call("samples", t_s, rows)

    def event(self, t_s: float, text: str, level: str = "info") -> None:
        self._call("event", t_s, text, level)

    def close(self, summary: dict) -> None:
        self._call("close", summary)

    def finish(self) -> None:
        self._call("finish")


def _release(sink: Sink, failed: str, exc: Exception) -> None:
    """Close and finish a dropped sink: it gets no more calls."""
    if failed not in ("close", "finish"):
        _quietly(sink.close, {"failure": f"sink failed: {exc}"})
    if failed != "finish":
        _quietly(sink.finish)


def _quietly(call, *args) -> None:
    try:
        call(*args)
    except Exception:  # the sink's failure is already reported; releasing is best effort
        pass
