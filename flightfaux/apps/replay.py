"""Replay a recorded flight through the sinks of :mod:`flightfaux.telemetry.registry`
(MAVLink, Rerun, the progress bar).

A run folder holds ``telemetry.csv`` (first line: column names, as in
:data:`~flightfaux.telemetry.columns.FLIGHT_COLUMNS`; extra columns are ignored,
optional ones may be missing) and optionally ``summary.json``, whose keys
``limits``, ``params`` and ``scenario`` become the sinks' meta and whose
``events`` (a list of {"t_s", "text", "level"}) are replayed at their times.
The sinks get exactly the calls of a live flight: open, samples in blocks,
event, close(summary), finish().

A replay ends as a flight does: Ctrl-C, SIGTERM or SIGHUP stop it after the rows sent
so far (each once, in order), and the sinks are closed with the summary plus
``replay: {"completed": false, "rows": N, "failure": "interrupted"}``, so a recording
made from it is whole.  ``--realtime`` paces the rows to the wall clock here (the
sinks then send at once); a gap in t_s longer than MAX_WAIT_S is jumped, with one line.
"""

from __future__ import annotations

import csv
import json
import logging
import math
import time
import warnings
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from flightfaux.sim import signals
from flightfaux.sim.sink import Sink, SinkSet
from flightfaux.telemetry import registry
from flightfaux.telemetry.rerun_flight import POSE_COLUMNS

REQUIRED_COLUMNS = ("t_s", *POSE_COLUMNS)
META_KEYS = ("limits", "params", "scenario")
BLOCK_S = 1.0  # sim time per samples() call of a replay (a flight hands over 5 s blocks)
MAX_WAIT_S = 2.0  # a realtime replay's longest wait for a row: a longer gap in t_s is jumped
LEVELS = ("info", "warning", "error")  # an event's level, as the sinks take it

log = logging.getLogger(__name__)


class Replayed(int):
    """The rows a replay sent (an int); ``total``: the rows of the file; ``stopped``: the
    signal's words when one ended the replay early, else None."""

    total: int = 0
    stopped: str | None = None

    def __new__(cls, sent: int, total: int, stopped: str | None = None):
        out = super().__new__(cls, sent)
        out.total, out.stopped = total, stopped
        return out


def read_telemetry(path) -> tuple[tuple[str, ...], np.ndarray]:
    """(column names, rows) of a telemetry CSV; ValueError (one line) if it cannot be read.

    A file with a header and no rows (a run that failed at once) gives zero rows.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such telemetry file (a run folder holds telemetry.csv)")
    # utf-8-sig: a file saved by a spreadsheet may start with a byte-order mark
    with path.open(newline="", encoding="utf-8-sig") as f:
        columns = tuple(name.strip() for name in next(csv.reader(f), []))
    missing = [name for name in REQUIRED_COLUMNS if name not in columns]
    if missing:
        raise ValueError(f"{path}: the header lacks {', '.join(missing)}; its first line must name the "
                         f"columns (at least {','.join(REQUIRED_COLUMNS)})")
    duplicated = sorted({name for name in columns if columns.count(name) > 1})
    if duplicated:
        raise ValueError(f"{path}: the header names {', '.join(duplicated)} more than once")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # numpy warns about a file with no rows
            rows = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, encoding="utf-8-sig")
    except ValueError as exc:
        raise ValueError(f"{path}: cannot read the rows as numbers ({exc})") from None
    if rows.shape[0] == 0:
        return columns, np.empty((0, len(columns)))
    if rows.shape[1] != len(columns):
        raise ValueError(f"{path}: rows have {rows.shape[1]} values but the header names {len(columns)} columns")
    t = rows[:, columns.index("t_s")]
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise ValueError(f"{path}: t_s must be finite and non-decreasing")
    return columns, rows


def read_summary(run_dir: Path) -> dict:
    """run_dir/summary.json as a dict; {} when there is none; ValueError (one line) when unreadable."""
    path = run_dir / "summary.json"
    if not path.is_file():
        return {}
    try:
        summary = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(summary, dict):
        raise ValueError(f"{path}: must hold a JSON object")
    return summary


def summary_events(summary: dict) -> list[tuple[float, str, str]]:
    try:
        events = [(float(e["t_s"]), str(e["text"]), str(e.get("level", "info"))) for e in summary.get("events", [])]
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ValueError(f"summary.json: each event needs t_s and text ({exc!r})") from None
    for t, text, level in events:
        if level not in LEVELS:
            raise ValueError(f"summary.json: the event {text[:40]!r} at t = {t:g} s has level "
                             f"{level!r}; an event's level is {', '.join(LEVELS)}")
        if not math.isfinite(t):
            raise ValueError(f"summary.json: the event {text[:40]!r} has t_s = {t}; it must be finite")
    return sorted(events, key=lambda e: e[0])


class _Clock:
    """Rows due on the wall clock at their t_s from the first one; a gap longer than
    MAX_WAIT_S is jumped (the clock restarts at the row after it), with one line."""

    def __init__(self):
        self._origin: tuple[float, float] | None = None  # (t_s, its wall time)
        self._last: float | None = None

    def wait(self, t: float) -> None:
        now = time.monotonic()
        if self._last is not None and t - self._last > MAX_WAIT_S:
            log.warning("replay: no rows from t = %.2f to %.2f s; jumped the gap", self._last, t)
            self._origin = None
        self._last = t
        if self._origin is None:
            self._origin = (t, now)
            return
        delay = self._origin[1] + (t - self._origin[0]) - now
        if delay > 0:
            time.sleep(delay)


def replay(run_dir, mavlink_url: str | None = None, realtime: bool = False,
           rerun_target: str | None = None, *, sinks: Mapping[str, Sink] | None = None) -> Replayed:
    """Stream run_dir/telemetry.csv to a MAVLink ground station and/or a Rerun target; return the
    rows sent (:class:`Replayed`: also the rows of the file, and the signal that stopped it).

    ``realtime=True`` paces the stream to the wall clock.  ``sinks`` (by kind
    name, as :func:`flightfaux.telemetry.registry.build` makes them from the CLI's
    options) replace those the keywords ask for.  Bad arguments and unreadable files
    raise ValueError with one line saying what to fix.
    """
    run_dir = Path(run_dir)
    if sinks is None:
        sinks = registry.build("replay", {"mavlink": mavlink_url, "realtime": realtime, "rerun": rerun_target},
                               registry.Context("replay", run_dir))
    outputs = [sinks[name] for name in registry.outputs(sinks)]
    if not outputs:
        raise ValueError("replay: give a MAVLink URL, a Rerun target, or both")
    columns, rows = read_telemetry(run_dir / "telemetry.csv")
    if len(rows) == 0:
        raise ValueError(f"{run_dir / 'telemetry.csv'}: has a header but no rows to replay")
    summary = read_summary(run_dir)
    events = summary_events(summary)
    t = rows[:, columns.index("t_s")]
    meta = {"columns": columns, "replay_of": str(run_dir), "duration_s": float(t[-1]),
            **{k: summary[k] for k in META_KEYS if k in summary}}
    # A sink that paces itself would sleep through a gap in t_s: the replay paces instead.
    paced = [sink for sink in sinks.values() if getattr(sink, "realtime", False)]
    for sink in paced:
        sink.realtime = False
    clock = _Clock() if paced else None

    # blocks of BLOCK_S, cut also where an event falls, so each event follows its sample
    starts = np.searchsorted(t, t[0] + BLOCK_S * np.arange(1, int((t[-1] - t[0]) / BLOCK_S) + 1))
    at = np.searchsorted(t, [e[0] for e in events], side="right")
    cuts = sorted({0, len(t), *starts.tolist(), *at.tolist()})
    fan = SinkSet(sinks.values())
    sent, stopped = 0, None
    with signals.as_exceptions():
        try:
            fan.open(meta)
            k = 0
            for a, b in zip(cuts[:-1], cuts[1:]):
                if not any(sink in fan.sinks for sink in outputs):
                    raise ValueError("every sink failed; see the errors above")
                while k < len(events) and at[k] <= a:
                    fan.event(*events[k])
                    k += 1
                if clock is None:
                    fan.samples(t[a:b], rows[a:b])
                    sent = b
                    continue
                for i in range(a, b):  # row by row, each at its time
                    clock.wait(float(t[i]))
                    fan.samples(t[i:i + 1], rows[i:i + 1])
                    sent = i + 1
            for event in events[k:]:
                fan.event(*event)
        except signals.Stopped as exc:
            stopped = exc.reason
        finally:
            with signals.deferred():  # a second signal waits for the sinks' ends
                end = summary if stopped is None else {
                    **summary, "replay": {"completed": False, "rows": sent, "failure": stopped}}
                fan.close(end)
                fan.finish()
                for sink in paced:
                    sink.realtime = True
    return Replayed(sent, len(t), stopped)
