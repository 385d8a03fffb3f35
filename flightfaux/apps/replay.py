"""Replay a recorded flight through the live sinks (MAVLink, Rerun).

A run folder holds ``telemetry.csv`` (first line: column names, as in
:data:`~flightfaux.telemetry.columns.FLIGHT_COLUMNS`; extra columns are ignored,
optional ones may be missing) and optionally ``summary.json``, whose keys
``limits``, ``params`` and ``scenario`` become the sinks' meta and whose
``events`` (a list of {"t_s", "text", "level"}) are replayed at their times.
The sinks get exactly the calls of a live flight: open, samples in blocks,
event, close(summary).
"""

from __future__ import annotations

import csv
import json
import warnings
from pathlib import Path

import numpy as np

from flightfaux.telemetry.mavlink_sink import MavlinkSink
from flightfaux.telemetry.progress import Progress
from flightfaux.telemetry.rerun_sink import POSE_COLUMNS, RerunSink
from flightfaux.sim.sink import Sink, SinkSet


REQUIRED_COLUMNS = ("t_s", *POSE_COLUMNS)
META_KEYS = ("limits", "params", "scenario")
BLOCK_S = 1.0  # sim time per samples() call, as a flight loop would hand them over


def read_telemetry(path) -> tuple[tuple[str, ...], np.ndarray]:
    """(column names, rows) of a telemetry CSV; ValueError (one line) if it cannot be read.

    A file with a header and no rows (a run that failed at once) gives zero rows.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such telemetry file (a run folder holds telemetry.csv)")
    with path.open(newline="") as f:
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
            rows = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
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


def _read_summary(run_dir: Path) -> dict:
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


def _events(summary: dict) -> list[tuple[float, str, str]]:
    try:
        events = [(float(e["t_s"]), str(e["text"]), str(e.get("level", "info"))) for e in summary.get("events", [])]
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"summary.json: each event needs t_s and text ({exc!r})") from None
    return sorted(events, key=lambda e: e[0])


def live_sinks(mavlink_url: str | None = None, realtime: bool = False,
               rerun_target: str | None = None) -> list[Sink]:
    """The sinks a command's options ask for (``fly`` and ``replay``); ValueError for a bad URL or target."""
    sinks: list[Sink] = []
    if mavlink_url is not None:
        sinks.append(MavlinkSink(mavlink_url, realtime=realtime))
    if rerun_target is not None:
        sinks.append(RerunSink(rerun_target))
    return sinks


def replay(run_dir, mavlink_url: str | None = None, realtime: bool = False,
           rerun_target: str | None = None) -> int:
    """Stream run_dir/telemetry.csv to a MAVLink ground station and/or a Rerun target; return the rows sent.

    ``realtime=True`` paces the MAVLink stream to the wall clock.  Bad arguments
    and unreadable files raise ValueError with one line saying what to fix.
    """
    if mavlink_url is None and rerun_target is None:
        raise ValueError("replay: give a MAVLink URL, a Rerun target, or both")
    sinks = live_sinks(mavlink_url, realtime, rerun_target)
    run_dir = Path(run_dir)
    columns, rows = read_telemetry(run_dir / "telemetry.csv")
    if len(rows) == 0:
        raise ValueError(f"{run_dir / 'telemetry.csv'}: has a header but no rows to replay")
    summary = _read_summary(run_dir)
    events = _events(summary)
    t = rows[:, columns.index("t_s")]
    meta = {"columns": columns, "replay_of": str(run_dir), **{k: summary[k] for k in META_KEYS if k in summary}}

    # blocks of BLOCK_S, cut also where an event falls, so each event follows its sample
    starts = np.searchsorted(t, t[0] + BLOCK_S * np.arange(1, int((t[-1] - t[0]) / BLOCK_S) + 1))
    at = np.searchsorted(t, [e[0] for e in events], side="right")
    cuts = sorted({0, len(t), *starts.tolist(), *at.tolist()})
    fan = SinkSet(sinks)
    fan.open(meta)
    try:
        k = 0
        with Progress("replay") as bar:
            for a, b in zip(cuts[:-1], cuts[1:]):
                if not fan.sinks:
                    raise RuntimeError("replay: every sink failed; see the errors above")
                while k < len(events) and at[k] <= a:
                    fan.event(*events[k])
                    k += 1
                fan.samples(t[a:b], rows[a:b])
                bar.update(float(t[b - 1]), float(t[-1]))
            for event in events[k:]:
                fan.event(*event)
    finally:
        fan.close(summary)
    return len(t)
