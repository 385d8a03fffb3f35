"""Replay a recorded flight through the sinks of :mod:`flightfaux.telemetry.registry`
(MAVLink, Rerun, the progress bar).

A run folder holds ``telemetry.csv`` (first line: column names, as in
:data:`~flightfaux.telemetry.columns.FLIGHT_COLUMNS`; extra columns are ignored,
optional ones may be missing) and optionally ``summary.json``, whose keys
``limits``, ``params`` and ``scenario`` become the sinks' meta and whose
``events`` (a list of {"t_s", "text", "level"}) are replayed at their times.
The sinks get exactly the calls of a live flight: open, samples in blocks,
event, close(summary), finish().
"""

from __future__ import annotations

import csv
import json
import warnings
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from flightfaux.sim.sink import Sink, SinkSet
from flightfaux.telemetry import registry
from flightfaux.telemetry.rerun_sink import POSE_COLUMNS

REQUIRED_COLUMNS = ("t_s", *POSE_COLUMNS)
META_KEYS = ("limits", "params", "scenario")
BLOCK_S = 1.0  # sim time per samples() call of a replay (a flight hands over 5 s blocks)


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


def replay(run_dir, mavlink_url: str | None = None, realtime: bool = False,
           rerun_target: str | None = None, *, sinks: Mapping[str, Sink] | None = None) -> int:
    """Stream run_dir/telemetry.csv to a MAVLink ground station and/or a Rerun target; return the rows sent.

    ``realtime=True`` paces the MAVLink stream to the wall clock.  ``sinks`` (by kind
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
    summary = _read_summary(run_dir)
    events = _events(summary)
    t = rows[:, columns.index("t_s")]
    meta = {"columns": columns, "replay_of": str(run_dir), "duration_s": float(t[-1]),
            **{k: summary[k] for k in META_KEYS if k in summary}}

    # blocks of BLOCK_S, cut also where an event falls, so each event follows its sample
    starts = np.searchsorted(t, t[0] + BLOCK_S * np.arange(1, int((t[-1] - t[0]) / BLOCK_S) + 1))
    at = np.searchsorted(t, [e[0] for e in events], side="right")
    cuts = sorted({0, len(t), *starts.tolist(), *at.tolist()})
    fan = SinkSet(sinks.values())
    fan.open(meta)
    try:
        k = 0
        for a, b in zip(cuts[:-1], cuts[1:]):
            if not any(sink in fan.sinks for sink in outputs):
                raise RuntimeError("replay: every sink failed; see the errors above")
            while k < len(events) and at[k] <= a:
                fan.event(*events[k])
                k += 1
            fan.samples(t[a:b], rows[a:b])
        for event in events[k:]:
            fan.event(*event)
    finally:
        fan.close(summary)
        fan.finish()
    return len(t)
