"""Sweeps: many independent runs of one experiment, on local processes or a Dask cluster.

Sweep IDs and their points (one task each):

* ``6.10``: Van der Pol domain of attraction under output feedback, x0 on an N x N
  grid of [-10, 10]^2 (Example 6.10).
* ``6.11``: ball-and-beam domain of attraction, x1,0 in (0, 60] m, x2,0 in [-15, 5] m/s
  (Example 6.11), full-state or output feedback.
* ``rtac-map``: the RTAC's attainable amplitude/frequency map of Fig. 6.15, N x N.
* ``pareto-5.1``, ``pareto-5.3``, ``pareto-6.1``, ``pareto-6.3``: Js against Jc over R2
  for each Van der Pol SDC (Figs. 5.2, 5.6, 6.2, 6.5).
* ``monte-carlo``: N turbulent flights of a scenario over the seeds 1..N.

Every task is a module-level function of one dict of plain values, so the same
tasks run in a ``ProcessPoolExecutor`` (JSBSim holds the GIL, so processes rather
than threads) and on ``dask.distributed`` workers.  The domains of attraction (6.10,
6.11) also have a batched task, which runs a chunk of points as one simulation of
stacked arrays (``simulate`` with x0 of shape (B, n)); the executor then gets about
CHUNKS_PER_WORKER chunks per worker instead of one task per point, and a point's row
is the same to the bit in any chunk.  Rows reach DIR/sweep.csv as points (or chunks)
finish, one flushed line each, so an interrupted sweep loses only the points in
flight; a rerun into the same DIR skips the points already there (matched on the
inputs, which include the horizon) and in the end rewrites the file in grid order.
A rerun resumes only rows made from the same inputs: DIR/sweep.inputs.json records the
sweep, its columns, the code (a hash of flightfaux's sources) and each scenario file's
content; when they differ, or the record is missing, the rerun is refused unless
``--restart`` (``restart=True``) starts afresh.

Ctrl-C, SIGTERM and SIGHUP end a sweep as they end a flight: the worker processes are
stopped with it (and die with it on Linux, should it be killed), the points finished
so far stay in sweep.csv (rewritten in grid order), and summary.json says
``completed: false`` with the signal; a rerun resumes.
A task that raises is a row with converged = false and the exception as its
failure; a batched task that raises is rerun point by point, so that only the
points that fail do.
"""

from __future__ import annotations

import csv
import ctypes
import hashlib
import io
import json
import logging
import math
import os
import re
import signal
import sys
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from flightfaux import jit, scenarios
from flightfaux.apps import robustness
from flightfaux.apps.examples import ch5, ch6_stabilisation
from flightfaux.apps.examples import ch6_tracking as ch6
from flightfaux.apps.examples.registry import regulation_variant, tracking_variant
from flightfaux.models import rtac, van_der_pol
from flightfaux.scenarios.schema import CONTROLLERS
from flightfaux.sim import signals
from flightfaux.telemetry import plots
from flightfaux.sim.sink import FileError
from flightfaux.telemetry.files import write_atomic

CSV_NAME, FIGURE_NAME, SUMMARY_NAME = "sweep.csv", "sweep.png", "summary.json"
INPUTS_NAME = "sweep.inputs.json"  # what the rows of sweep.csv were made from
WORKER_STOP_S = 5.0  # a stopped sweep's workers get this long to end on SIGTERM, then SIGKILL
EXECUTORS = ("local", "dask")
PERCENTILES = (5, 50, 95)
MAX_FAILURES = 5  # distinct failure texts in the summary, in grid order
#: Points per axis (or seeds, or R2 values) when --grid is not given.
DEFAULT_GRID = {"6.10": 21, "6.11": 11, "rtac-map": 8, "monte-carlo": 20, "robustness": 20}
DEFAULT_SCENARIO = "coordinated-turn-turbulent"
DEFAULT_DURATION_S = 60.0
SCHEDULER_TIMEOUT_S = 10.0
#: Chunks of a batched sweep per worker: two keep both workers busy to the end (the chunks
#: are equal) while each batch stays large, which is where batching pays.
CHUNKS_PER_WORKER = 2
FLIGHT_METRICS = ("altitude_error_max_m", "altitude_error_rms_m", "sideslip_max_deg",
                  "bank_error_rms_deg", "turn_radius_m", "saturation_fraction", "completed")
#: pareto-ID -> (Riccati law, feedback, default horizon in steps), as the examples run them.
PARETO = {"pareto-5.1": ("sdre", "full-state", ch5.VDP_FULL_STEPS),
          "pareto-5.3": ("sdre", "output", ch5.VDP_OUTPUT_STEPS),
          "pareto-6.1": ("fpre", "full-state", ch6_stabilisation.VDP_FULL_STEPS),
          "pareto-6.3": ("fpre", "output", ch6_stabilisation.VDP_OUTPUT_STEPS)}
SWEEP_IDS = ("6.10", "6.11", "rtac-map", *PARETO, "monte-carlo", "robustness")
FLIGHT_SWEEPS = ("monte-carlo", "robustness")


@dataclass(frozen=True)
class Sweep:
    """The points of one sweep (grid order), the task run on each, and the figure of the rows.

    ``task(point)`` returns the metrics and ``converged`` (and ``failure``, text or
    None); ``figure(rows)`` draws the finished rows.  ``inputs`` are the point's keys
    and the first CSV columns; ``metrics`` follow ``converged``.  ``batch(points)``,
    where given, returns what ``task`` would for each point, computed together.
    """

    id: str
    title: str
    task: Callable[[dict], dict]
    points: tuple[dict, ...]
    inputs: tuple[str, ...]
    metrics: tuple[str, ...]
    figure: Callable[[list[dict]], object]
    batch: Callable[[list[dict]], list[dict]] | None = None
    report: Callable[[list[dict], Path], Path] | None = None  # a table of its own, written last

    @property
    def columns(self) -> tuple[str, ...]:
        return (*self.inputs, "converged", *self.metrics, "failure")


# ---- the tasks --------------------------------------------------------------------

def _judged(v: dict, tol: float) -> dict:
    # A run that finished but missed the tolerance has no failure text of its own.
    failure = v["failure"] or (None if v["converged"] else
                               f"final error {v['final_error']:.3g} not below {tol:g}")
    return {"converged": v["converged"], "final_error": v["final_error"], "Js": v["Js"],
            "Jc": v["Jc"], "failure": failure}


def _shared(points: list[dict], key: str):
    values = {p[key] for p in points}
    if len(values) != 1:
        raise ValueError(f"a batch of points must share its {key}, got {sorted(values)}")
    return values.pop()


def _vdp_doa_row(tr) -> dict:
    return _judged(tracking_variant(tr, np.eye(2), ch6.VDP_DOA_Z_TOL), ch6.VDP_DOA_Z_TOL)


def vdp_doa_point(p: dict) -> dict:
    """Example 6.10 from x0 = (x1_0, x2_0): ``ch6_tracking.vdp_doa_run``; converged: max |z| over
    the last 10 % below VDP_DOA_Z_TOL (as ``ch6_tracking.domain_of_attraction``)."""
    return _vdp_doa_row(ch6.vdp_doa_run([p["x1_0"], p["x2_0"]], p["steps"]))


def vdp_doa_points(points: list[dict]) -> list[dict]:
    """``vdp_doa_point`` of each point, the points run as one batch (a batch that raises is
    rerun point by point by :func:`run_chunk`)."""
    runs = ch6.vdp_doa_run(np.array([[p["x1_0"], p["x2_0"]] for p in points]),
                           _shared(points, "steps"))
    return [_vdp_doa_row(tr) for tr in runs]


def _ball_beam_doa_row(tr) -> dict:
    v = ch6.ball_beam_doa_variant(tr)
    return _judged(v, v["tolerance"])


def ball_beam_doa_point(p: dict) -> dict:
    """Example 6.11 from x0 = (x1_0_m, x2_0_mps, 0, 0): ``ch6_tracking.ball_beam_doa_run``;
    converged as ``ch6_tracking.ball_beam_doa_variant`` judges it."""
    return _ball_beam_doa_row(ch6.ball_beam_doa_run([p["x1_0_m"], p["x2_0_mps"], 0.0, 0.0],
                                                    p["feedback"], p["steps"]))


def ball_beam_doa_points(points: list[dict]) -> list[dict]:
    """``ball_beam_doa_point`` of each point, the points run as one batch (as vdp_doa_points)."""
    runs = ch6.ball_beam_doa_run(np.array([[p["x1_0_m"], p["x2_0_mps"], 0.0, 0.0] for p in points]),
                                 _shared(points, "feedback"), _shared(points, "steps"))
    return [_ball_beam_doa_row(tr) for tr in runs]


def rtac_map_point(p: dict) -> dict:
    """One point of Fig. 6.15: output feedback (SDC A1, d = 0, x0 = 0) following
    r_k = a sin(Omega k); converged within Z_TOL_FRACTION of a; ``arm_demand`` of (5.31)."""
    a, omega = p["amplitude_m"], p["omega_rad_per_sample"]
    tr = ch6.rtac_internal_model_run("A1", True, amplitude_m=a, omega=omega, disturbance_n=0.0,
                                     x0=np.zeros(4), steps=p["steps"])
    tol = ch6.Z_TOL_FRACTION * a
    row = _judged(tracking_variant(tr, np.eye(4), tol), tol)
    return {**row, "arm_demand": ch6.rtac_arm_demand(a, omega / rtac.TS_S)}


def pareto_point(p: dict) -> dict:
    """One Pareto point of Examples 5.1/5.3/6.1/6.3: ``ch5.stabilise`` of the Van der Pol
    oscillator from x0 = [3, 2] with R1 = 10 I and the point's R2 (and V1 = I, V2 = 0.1 for
    output feedback); Js, Jc of (2.94)-(2.95), converged: ||x_N|| < VDP_TOL."""
    output = p["feedback"] == "output"
    w = ch5.Weights(ch5.VDP_R1, p["R2"], ch5.VDP_V1 if output else None,
                    ch5.VDP_V2 if output else None)
    tr = ch5.stabilise(van_der_pol.model().euler(van_der_pol.TS_S), p["sdc"], p["kind"], w,
                       p["steps"], x0=van_der_pol.X0)
    return _judged(regulation_variant(tr, ch5.VDP_R1, ch5.VDP_TOL), ch5.VDP_TOL)


def flight_point(p: dict) -> dict:
    """One flight of ``scenario`` with the point's turbulence seed and duration (and, where the
    point names them, its severity, controller, altitude and airspeed:
    :func:`robustness.flight_scenario`), no files written; converged = the flight completed."""
    from flightfaux.apps.flight import fly  # JSBSim: imported only by the workers that fly

    s = fly(robustness.flight_scenario(p) if "severity" in p else
            scenarios.load(p["scenario"]).with_overrides(seed=p["seed"],
                                                         duration_s=p["duration_s"]))
    return {"converged": s["completed"], **{m: s.get(m) for m in FLIGHT_METRICS},
            "failure": s["failure"]}


def run_point(task: Callable[[dict], dict], point: dict) -> dict:
    """``task(point)``, or a failed row naming the exception: a point is never dropped.

    A task that a signal ended early (a flight's loop takes the signal and ends the
    flight) is no result of the point's: it raises Stopped instead of making a row, so a
    rerun runs the point again."""
    before = signals.received()
    try:
        out = task(point)
    except Exception as exc:  # noqa: BLE001 - any failure of one point is that point's result
        out = {"converged": False, "failure": f"{type(exc).__name__}: {exc}"}
    _raise_if_signalled(before)
    return {**point, **out}


def _raise_if_signalled(before: int) -> None:
    if signals.received() != before:
        raise signals.Stopped(signals.last_reason() or "interrupted")


def run_chunk(batch: Callable[[list[dict]], list[dict]], task: Callable[[dict], dict],
              points: list[dict]) -> list[dict]:
    """The rows of ``points`` from ``batch(points)``; if that raises, ``run_point`` of each point,
    so that a failing point is a failed row of its own and the rest of its chunk is kept."""
    before = signals.received()
    try:
        outs = batch(points)
    except Exception:  # noqa: BLE001 - which point failed is found by running them one by one
        _raise_if_signalled(before)
        return [run_point(task, p) for p in points]
    _raise_if_signalled(before)
    return [{**p, **out} for p, out in zip(points, outs, strict=True)]


# ---- the sweeps -------------------------------------------------------------------

def _grid_points(names: tuple[str, str], a: np.ndarray, b: np.ndarray, **fixed) -> tuple[dict, ...]:
    # The order of ch6_tracking.domain_of_attraction: meshgrid(a, b), row by row.
    A, B = np.meshgrid(a, b)
    return tuple({names[0]: float(A[i]), names[1]: float(B[i]), **fixed} for i in np.ndindex(A.shape))


def _column(rows: list[dict], key: str) -> np.ndarray:
    return np.array([np.nan if r[key] is None else r[key] for r in rows], dtype=float)


def _ok(rows: list[dict]) -> np.ndarray:
    return np.array([r["converged"] is True for r in rows])


def build(sweep_id: str, grid: int | None = None, *, steps: int | None = None,
          duration_s: float | None = None, scenario: str = DEFAULT_SCENARIO,
          feedback: str = "output", severities=None, controllers=None, altitudes_m=None,
          airspeeds_mps=None) -> Sweep:
    """The :class:`Sweep` of ``sweep_id`` on an N x N grid (N R2 values, N seeds).

    ``steps`` overrides the examples' horizons, ``duration_s`` the flights' (default 60 s);
    ``feedback`` ("full-state" or "output") applies to 6.11.  The flight sweeps take
    ``severities`` ("none" for uniform air), ``controllers``, ``altitudes_m`` and
    ``airspeeds_mps``: monte-carlo one of each (default the scenario's), robustness every
    combination (default every severity and controller).  Bad input raises ValueError.
    """
    if sweep_id not in SWEEP_IDS:
        raise ValueError(f"unknown sweep {sweep_id!r}; known: {', '.join(SWEEP_IDS)}")
    if grid is not None and (not isinstance(grid, int) or grid < 2):
        raise ValueError(f"grid must be an integer >= 2, got {grid!r}")
    if steps is not None and (not isinstance(steps, int) or steps < 1):
        raise ValueError(f"steps must be a positive integer, got {steps!r}")
    flight_options = (severities, controllers, altitudes_m, airspeeds_mps)
    if sweep_id not in FLIGHT_SWEEPS and (duration_s is not None
                                          or any(o is not None for o in flight_options)):
        raise ValueError("duration, severity, controller, altitude and airspeed apply to the "
                         "flight sweeps (monte-carlo, robustness) only")
    if sweep_id in FLIGHT_SWEEPS and steps is not None:
        raise ValueError(f"steps does not apply to the {sweep_id} sweep; use duration")
    if sweep_id == "monte-carlo" and any(o is not None and len(o) > 1 for o in flight_options):
        raise ValueError("monte-carlo flies one severity, controller, altitude and airspeed; "
                         "the robustness sweep flies several")
    n = grid if grid is not None else DEFAULT_GRID.get(sweep_id)

    if sweep_id == "6.10":
        pts = _grid_points(("x1_0", "x2_0"), np.linspace(-10, 10, n), np.linspace(-10, 10, n),
                           steps=steps or ch6.VDP_DOA_STEPS)
        return Sweep("6.10", "Example 6.10: Van der Pol, output feedback", vdp_doa_point, pts,
                     ("x1_0", "x2_0", "steps"), ("final_error", "Js", "Jc"),
                     lambda rows: plots.outcome_grid(
                         _column(rows, "x1_0"), _column(rows, "x2_0"), _ok(rows),
                         f"Example 6.10: domain of attraction, {n} x {n}", "q", "qdot_per_s"),
                     batch=vdp_doa_points)
    if sweep_id == "6.11":
        if feedback not in ("full-state", "output"):
            raise ValueError(f"6.11 feedback must be 'full-state' or 'output', got {feedback!r}")
        pts = _grid_points(("x1_0_m", "x2_0_mps"), *ch6.ball_beam_doa_axes(n, n),
                           feedback=feedback, steps=steps or ch6.BB_DOA_STEPS)
        return Sweep("6.11", f"Example 6.11: ball and beam, {feedback} feedback",
                     ball_beam_doa_point, pts, ("x1_0_m", "x2_0_mps", "feedback", "steps"),
                     ("final_error", "Js", "Jc"),
                     lambda rows: plots.outcome_grid(
                         _column(rows, "x1_0_m"), _column(rows, "x2_0_mps"), _ok(rows),
                         f"Example 6.11: domain of attraction, {feedback} feedback",
                         "x1,0 (m)", "x2,0 (m/s)"),
                     batch=ball_beam_doa_points)
    if sweep_id == "rtac-map":
        # Amplitude outer, frequency inner, as rtac_amplitude_frequency_map's [i, j].
        pts = tuple({"amplitude_m": float(a), "omega_rad_per_sample": float(w),
                     "steps": steps or ch6.RTAC_MAP_STEPS}
                    for a in np.linspace(0.005, 0.12, n) for w in np.linspace(0.005, 0.02, n))
        return Sweep("rtac-map", "Fig. 6.15: RTAC amplitude/frequency map", rtac_map_point, pts,
                     ("amplitude_m", "omega_rad_per_sample", "steps"),
                     ("final_error", "arm_demand", "Js", "Jc"),
                     lambda rows: plots.outcome_grid(
                         1e3 * _column(rows, "omega_rad_per_sample"), _column(rows, "amplitude_m"),
                         _ok(rows), "Fig. 6.15: output feedback, SDC A1",
                         "Frequency (rad/sample) x 1e-3", "Amplitude (m)"))
    if sweep_id in PARETO:
        kind, fb, default_steps = PARETO[sweep_id]
        R2s = ch5.PARETO_R2 if grid is None else np.geomspace(0.01, 10.0, grid)
        pts = tuple({"kind": kind, "feedback": fb, "sdc": sdc, "R2": float(R2),
                     "steps": steps or default_steps} for sdc in ch5.VDP_SDCS for R2 in R2s)
        example = sweep_id.split("-")[1]
        return Sweep(sweep_id, f"Example {example} Pareto: {kind.upper()} {fb}, Van der Pol",
                     pareto_point, pts, ("kind", "feedback", "sdc", "R2", "steps"),
                     ("final_error", "Js", "Jc"),
                     lambda rows: plots.pareto(_pareto_curves(rows),
                                               f"Example {example} Pareto: {kind.upper()} {fb}"))
    duration_s = DEFAULT_DURATION_S if duration_s is None else float(duration_s)
    # A file is named by its absolute path, so that workers elsewhere in the tree find it.
    name = str(Path(scenario).resolve()) if Path(scenario).is_file() else scenario
    base = scenarios.load(name)
    if sweep_id == "robustness":
        pts = robustness.points(name, n, duration_s, severities or robustness.LEVELS,
                                controllers or CONTROLLERS, altitudes_m, airspeeds_mps)
        return Sweep("robustness", f"Robustness: {n} seeds a cell, {Path(name).stem}",
                     robustness.flight, pts, ("scenario", "duration_s", *robustness.CELL, "seed"),
                     robustness.ERRORS, robustness.figure, report=robustness.write_summary_csv)
    if any(o is not None for o in flight_options):  # one condition: checked as the file's keys
        level = (severities or [None])[0] or (
            base.atmosphere.severity if base.atmosphere.kind == "turbulent" else "none")
        if level == "none":
            raise ValueError("monte-carlo flies turbulence seeds: give a severity, not uniform air")
        pts = robustness.points(name, n, duration_s, [level],
                                controllers or [base.controller.kind], altitudes_m, airspeeds_mps)
        p = pts[0]
        return Sweep("monte-carlo", f"Monte Carlo: {n} flights of {Path(name).stem}, "
                     f"{p['severity']} turbulence, {p['controller'].upper()}", flight_point,
                     pts, ("scenario", "duration_s", *robustness.CELL, "seed"), FLIGHT_METRICS,
                     _monte_carlo_figure)
    base.with_overrides(duration_s=duration_s)  # refuse a bad scenario before running
    pts = tuple({"scenario": name, "duration_s": duration_s, "seed": k} for k in range(1, n + 1))
    return Sweep("monte-carlo", f"Monte Carlo: {n} flights of {Path(name).stem}", flight_point,
                 pts, ("scenario", "duration_s", "seed"), FLIGHT_METRICS, _monte_carlo_figure)


def _pareto_curves(rows: list[dict]) -> dict:
    """plots.pareto's curves: the converged points of each SDC, in R2 order."""
    curves = {}
    for sdc in dict.fromkeys(r["sdc"] for r in rows):
        ok = sorted((r for r in rows if r["sdc"] == sdc and r["converged"] is True),
                    key=lambda r: r["R2"])
        if ok:
            curves[sdc] = (_column(ok, "Jc"), _column(ok, "Js"))
    return curves


def _monte_carlo_figure(rows: list[dict]):
    metrics = [m for m in FLIGHT_METRICS if m != "completed"]
    fig, axes = plt.subplots(len(metrics), 1, figsize=(7, 1.5 * len(metrics) + 1), sharex=True)
    seeds = _column(rows, "seed")
    for ax, m in zip(axes, metrics, strict=True):
        y = _column(rows, m)
        ax.plot(seeds, y, "o", ms=4)
        if np.isfinite(y).any():
            p5, p95 = np.nanpercentile(y, (5, 95))
            ax.axhspan(p5, p95, color="tab:blue", alpha=0.12, label="5-95 %")
            ax.axhline(np.nanmean(y), color="k", lw=1, label="mean")
        ax.set_ylabel(m, fontsize=7)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel("Turbulence seed")
    fig.suptitle(f"Monte Carlo: {len(rows)} turbulent flights")
    fig.tight_layout()
    return fig


# ---- CSV rows ---------------------------------------------------------------------

def _cell(v) -> str:
    """Canonical text of a value: repr of floats round-trips, so inputs match exactly on resume."""
    if v is None:
        return ""
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return " ".join(str(v).split())  # one physical line per row


def _value(text: str):
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _line(cells: list[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(cells)
    return buf.getvalue()


def _read_done(path: Path, sweep: Sweep, keys: set) -> dict[tuple, list[str]]:
    """Rows of an earlier run of the same sweep, keyed by their inputs; a torn last line is dropped."""
    if not path.exists():
        return {}
    text = path.read_text()
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]  # the line being written when the run stopped
    lines = list(csv.reader(io.StringIO(text)))
    if not lines:
        return {}
    if tuple(lines[0]) != sweep.columns:
        raise ValueError(f"{path} holds another sweep (columns {', '.join(lines[0])}); "
                         f"use another --out or remove it")
    done, k = {}, len(sweep.inputs)
    for cells in lines[1:]:
        if len(cells) != len(sweep.columns):
            continue
        key = tuple(cells[:k])
        if key not in keys:
            raise ValueError(f"{path} holds a point not in this sweep ({', '.join(cells[:k])}: "
                             f"another grid or horizon?); use another --out or remove it")
        done.setdefault(key, cells)
    return done


def inputs_record(sweep: Sweep) -> dict:
    """What a sweep's rows are made from besides each point's inputs (which the rows carry):
    the sweep, its columns, the code (:data:`flightfaux.jit.SOURCE_HASH`, a hash of every
    source of the package) and the content of each scenario file its points fly."""
    names = sorted({str(p["scenario"]) for p in sweep.points if "scenario" in p})
    return {"sweep": sweep.id, "columns": list(sweep.columns), "code": jit.SOURCE_HASH,
            "scenarios": {name: hashlib.sha256(scenarios.resolve(name).read_bytes()).hexdigest()
                          for name in names}}


def _check_inputs(out: Path, record: dict) -> None:
    """Refuse to resume rows made from other inputs than ``record`` (ValueError, one line)."""
    path = out / INPUTS_NAME
    try:
        old = json.loads(path.read_text())
    except (OSError, ValueError):
        old = None
    if old == record:
        return
    if not isinstance(old, dict):
        why = f"has no record of the inputs its rows were made from ({INPUTS_NAME})"
    else:
        changed = [Path(n).name for n, h in record["scenarios"].items()
                   if old.get("scenarios", {}).get(n) != h]
        why = "was made from other inputs: " + ", ".join(
            ([f"the scenario file {', '.join(changed)} changed since"] if changed else [])
            + (["the code changed since"] if old.get("code") != record["code"] else [])
            or ["another sweep"])
    raise ValueError(f"{out / CSV_NAME} {why}; rerun with --restart to start afresh, or use "
                     "another --out")


def _outputs(out: Path, sweep: Sweep) -> list[Path]:
    """The files a run of ``sweep`` writes into ``out`` at its end."""
    return [out / SUMMARY_NAME, out / FIGURE_NAME,
            *([out / robustness.SUMMARY_CSV] if sweep.report is not None else [])]


# ---- executors --------------------------------------------------------------------

def check_scheduler(address: str) -> str:
    """``address`` as tcp://HOST:PORT (a bare HOST:PORT gets tcp://); ValueError if malformed."""
    m = re.fullmatch(r"(?:(tcp|tls)://)?(\[[0-9a-fA-F:]+\]|[A-Za-z0-9.\-]+):(\d{1,5})", address)
    if not m or not 0 < int(m.group(3)) < 65536:
        raise ValueError(f"scheduler address {address!r} is not tcp://HOST:PORT")
    return f"{m.group(1) or 'tcp'}://{m.group(2)}:{m.group(3)}"


def _dask_client(stack: ExitStack, workers: int, scheduler: str | None, timeout_s: float):
    from distributed import Client, LocalCluster

    if scheduler is None:
        # silence_logs: a point's failure reaches the sweep through its future; what the local
        # workers would log is Dask's own, e.g. a heartbeat's traceback when a signal stops the
        # cluster under it, which is no error of the sweep's.
        cluster = stack.enter_context(LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
            dashboard_address=None, silence_logs=logging.CRITICAL))
        return stack.enter_context(Client(cluster))
    try:
        return stack.enter_context(Client(scheduler, timeout=timeout_s))
    except (OSError, TimeoutError) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise ValueError(f"cannot reach the Dask scheduler at {scheduler}: {reason}") from None


def chunks(points: list[dict], workers: int, size: int | None = None) -> list[list[dict]]:
    """``points`` in grid order cut into chunks of ``size`` (default: CHUNKS_PER_WORKER per worker)."""
    size = size or max(1, math.ceil(len(points) / (CHUNKS_PER_WORKER * workers)))
    return [points[i:i + size] for i in range(0, len(points), size)]


def _worker_start() -> None:
    """A local worker process: Ctrl-C (which a terminal sends the whole process group) is
    the parent's to handle, which stops the workers; on Linux the worker is killed if the
    parent dies (a SIGKILL leaves no one to stop it otherwise)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for s in signals.SIGNALS:
        signal.signal(s, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
        if os.getppid() == 1:  # the parent died before prctl: no one will read our rows
            os._exit(1)


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """End a pool's work now: nothing more starts, the workers are terminated (then killed)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        if proc.is_alive():
            proc.terminate()
    for proc in procs:
        proc.join(WORKER_STOP_S)
        if proc.is_alive():
            proc.kill()
            proc.join()


def _finished(sweep: Sweep, points: list[dict], executor: str, workers: int,
              scheduler: str | None, timeout_s: float, chunk_points: int | None) -> Iterator[dict]:
    """The row of each point as it (or its chunk, for a batched sweep) finishes.  Left before
    the last (a signal, an error), it stops the workers: local processes are terminated, a
    Dask cluster of its own is closed, and on a cluster given by ``scheduler`` the jobs not
    yet done are cancelled."""
    if sweep.batch is None:
        jobs = [(run_point, sweep.task, p) for p in points]
    else:
        jobs = [(run_chunk, sweep.batch, sweep.task, c)
                for c in chunks(points, workers, chunk_points)]
    left = [True]  # until the last row is out: then the workers may end as usual

    def unless_done(stop, *args):
        if left[0]:
            stop(*args)

    with ExitStack() as stack:
        if executor == "local":
            pool = stack.enter_context(ProcessPoolExecutor(max_workers=workers,
                                                           initializer=_worker_start))
            # runs before the pool's own exit, which would wait for every job to finish
            stack.callback(unless_done, _stop_pool, pool)
            futures = as_completed([pool.submit(*job) for job in jobs])
        else:
            from distributed import as_completed as dask_completed

            client = _dask_client(stack, workers, scheduler, timeout_s)
            # pure=False: each job is computed even if two happen to hash alike.
            submitted = [client.submit(*job, pure=False) for job in jobs]
            stack.callback(unless_done, _cancel, client, submitted)
            futures = dask_completed(submitted)
        for f in futures:
            out = f.result()
            yield from (out if sweep.batch is not None else [out])
        left[0] = False


def _cancel(client, futures) -> None:
    """The Dask jobs not done yet are cancelled (a local cluster is then closed by its own exit)."""
    pending = [f for f in futures if not f.done()]
    if pending:
        try:
            client.cancel(pending, force=True)
        except Exception:  # noqa: BLE001 - a scheduler gone already has nothing left to run
            pass


def run(sweep: Sweep, out_dir: Path | str, *, executor: str = "local", workers: int | None = None,
        scheduler: str | None = None, scheduler_timeout_s: float = SCHEDULER_TIMEOUT_S,
        on_row: Callable[[dict, int, int], None] | None = None,
        chunk_points: int | None = None, restart: bool = False) -> dict:
    """Run the points of ``sweep`` not yet in out_dir/sweep.csv; write the CSV, figure and summary.

    Returns {"rows" (grid order, parsed from the CSV), "computed", "skipped", "summary",
    "csv", "figure", "stopped", "points" (of the sweep)}.  ``on_row(row, done, total)`` is
    called as each point finishes.  ``chunk_points`` sets the points per batch of a batched
    sweep (default: see :func:`chunks`).  Rows already in the CSV are reused only if they were made from the
    same inputs (:func:`inputs_record`); otherwise ValueError, unless ``restart`` (start
    afresh).  A signal ends the sweep early: ``stopped`` says which, the summary says
    ``completed: false``, the CSV holds the points done, in grid order, and no figure
    is drawn (a rerun resumes).
    """
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {', '.join(EXECUTORS)}, got {executor!r}")
    workers = (os.cpu_count() or 1) if workers is None else workers
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    if chunk_points is not None and (not isinstance(chunk_points, int) or chunk_points < 1):
        raise ValueError(f"chunk_points must be an integer >= 1, got {chunk_points!r}")
    if scheduler is not None:
        if executor != "dask":
            raise ValueError("a scheduler address needs the dask executor")
        scheduler = check_scheduler(scheduler)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / CSV_NAME
    k = len(sweep.inputs)
    keys = [tuple(_cell(p[c]) for c in sweep.inputs) for p in sweep.points]
    record = inputs_record(sweep)
    if restart:
        path.unlink(missing_ok=True)
    done = _read_done(path, sweep, set(keys))
    if done:  # rows to reuse: only if made from the same inputs
        _check_inputs(out, record)
    todo = [p for p, key in zip(sweep.points, keys, strict=True) if key not in done]
    skipped = len(sweep.points) - len(todo)
    for stale in _outputs(out, sweep):  # an earlier run's: this one writes its own at its end
        stale.unlink(missing_ok=True)
    write_atomic(out / INPUTS_NAME, json.dumps(record, indent=2) + "\n")

    stopped, completed = None, False
    with signals.as_exceptions():
        try:
            # Rewrite what was kept (dropping a torn line), then append as points finish.
            write_atomic(path, _line(list(sweep.columns)) + "".join(_line(c) for c in done.values()))
            if todo:
                with path.open("a", newline="") as f:
                    for n_done, row in enumerate(_finished(sweep, todo, executor, workers, scheduler,
                                                           scheduler_timeout_s, chunk_points), 1):
                        cells = [_cell(row.get(c)) for c in sweep.columns]
                        with signals.deferred():  # a row is written whole
                            _append(f, path, _line(cells), len(done))
                            done[tuple(cells[:k])] = cells
                        if on_row is not None:
                            on_row(row, skipped + n_done, len(sweep.points))
            completed = True
        except signals.Stopped as exc:
            stopped = exc.reason
        except BrokenProcessPool:  # a worker killed from outside, or out of memory
            stopped = "a worker process ended unexpectedly"
        finally:
            with signals.deferred():
                # The rows done, in grid order; on an error (raised on from here) nothing more.
                ordered = [done[key] for key in keys if key in done]
                write_atomic(path, _line(list(sweep.columns)) + "".join(_line(c) for c in ordered))
                rows = [dict(zip(sweep.columns, map(_value, cells), strict=True))
                        for cells in ordered]
                if completed or stopped is not None:
                    summary = {**summarise(sweep, rows), "completed": completed,
                               "failure": None if completed else
                               f"{stopped} after {len(rows)} of {len(sweep.points)} points"}
                    if not completed:  # the counts and statistics are the points done's
                        summary.update(points=len(sweep.points), points_done=len(rows))
                    write_atomic(out / SUMMARY_NAME, json.dumps(summary, indent=2) + "\n")
                if completed:
                    fig = sweep.figure(rows)
                    fig.savefig(out / FIGURE_NAME, dpi=120)
                    plt.close(fig)
                    if sweep.report is not None:
                        sweep.report(rows, out)
    return {"rows": rows, "computed": len(rows) - skipped, "skipped": skipped,
            "summary": summary, "csv": path, "figure": out / FIGURE_NAME, "stopped": stopped,
            "points": len(sweep.points)}


def _append(f, path: Path, line: str, rows: int) -> None:
    try:
        f.write(line)
        f.flush()
    except OSError as exc:
        raise FileError(f"cannot write {path} ({exc.strerror or exc}): it keeps {rows} points' "
                        "rows, from which a rerun resumes") from exc


def summarise(sweep: Sweep, rows: list[dict]) -> dict:
    """Counts, the first distinct failure texts, and the mean and 5/50/95 percentiles (linear
    interpolation) of each numeric metric over the converged points."""
    ok = [r for r in rows if r["converged"] is True]
    stats = {}
    for m in sweep.metrics:
        vals = np.array([r[m] for r in ok if isinstance(r[m], (int, float))
                         and not isinstance(r[m], bool) and math.isfinite(r[m])], dtype=float)
        if vals.size:
            stats[m] = {"n": int(vals.size), "mean": float(vals.mean()),
                        **{f"p{q}": float(np.percentile(vals, q)) for q in PERCENTILES}}
    return {"id": sweep.id, "title": sweep.title, "points": len(rows), "converged": len(ok),
            "fraction_converged": len(ok) / len(rows) if rows else 0.0,
            "first_failures": list(dict.fromkeys(
                str(r["failure"]) for r in rows if r["converged"] is not True))[:MAX_FAILURES],
            "statistics": stats}


def run_sweep(sweep_id: str, *, grid: int | None = None, workers: int | None = None,
              executor: str = "local", scheduler: str | None = None,
              out_dir: Path | str | None = None, steps: int | None = None,
              duration_s: float | None = None, scenario: str = DEFAULT_SCENARIO,
              feedback: str = "output", on_row=None, restart: bool = False,
              **conditions) -> dict:
    """``flightfaux sweep ID``: :func:`build` then :func:`run` into ``out_dir``
    (default out/sweep-ID).  ``conditions``: the flight sweeps' severities, controllers,
    altitudes_m, airspeeds_mps.  Bad input raises ValueError with one line."""
    sweep = build(sweep_id, grid, steps=steps, duration_s=duration_s, scenario=scenario,
                  feedback=feedback, **conditions)
    return run(sweep, out_dir or f"out/sweep-{sweep_id}", executor=executor, workers=workers,
               scheduler=scheduler, on_row=on_row, restart=restart)


# ---- command line -----------------------------------------------------------------

def add_sweep_arguments(parser) -> None:
    """The options of ``flightfaux sweep`` on an argparse (sub)parser; see :func:`command`."""
    parser.add_argument("id", help=f"what to sweep: {', '.join(SWEEP_IDS)}")
    parser.add_argument("--grid", type=int, metavar="N",
                        help="N x N initial states or amplitude/frequency points, N R2 values "
                             "(log-spaced over [0.01, 10]) or N seeds (default: "
                             + ", ".join(f"{k} {v}" for k, v in DEFAULT_GRID.items())
                             + ", Pareto the thesis's 7 R2 values)")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes (default: the number of CPUs)")
    parser.add_argument("--executor", choices=EXECUTORS, default="local",
                        help="local processes, or a Dask cluster (default local)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="a running Dask scheduler (tcp://HOST:PORT); without it --executor "
                             "dask starts a local cluster on 127.0.0.1")
    parser.add_argument("--out", metavar="DIR",
                        help="output folder (default out/sweep-ID); a rerun into it resumes, "
                             "when its rows were made from the same scenario files and code "
                             f"(DIR/{INPUTS_NAME}), and is refused otherwise")
    parser.add_argument("--restart", action="store_true",
                        help="start afresh: drop the rows already in DIR/sweep.csv (needed when "
                             "the scenario file or the code changed since they were made)")
    parser.add_argument("--steps", type=int, metavar="N",
                        help="horizon of each run in samples (default: the example's)")
    parser.add_argument("--duration", type=float, metavar="S",
                        help=f"monte-carlo: seconds per flight (default {DEFAULT_DURATION_S:g})")
    parser.add_argument("--scenario", default=DEFAULT_SCENARIO,
                        help=f"monte-carlo: scenario name or TOML file (default {DEFAULT_SCENARIO})")
    parser.add_argument("--feedback", choices=("full-state", "output"), default="output",
                        help="6.11: the controller's feedback (default output)")
    parser.add_argument("--severity", metavar="LIST",
                        help="flight sweeps: turbulence severities, comma-separated, of "
                             f"{', '.join(robustness.LEVELS)} (none: uniform air; monte-carlo "
                             "takes one; default the scenario's, robustness all)")
    parser.add_argument("--controller", metavar="LIST",
                        help=f"flight sweeps: controllers of {', '.join(CONTROLLERS)} (monte-carlo "
                             "takes one; default the scenario's, robustness all)")
    parser.add_argument("--altitude", metavar="LIST",
                        help="flight sweeps: altitudes in m (default the scenario's)")
    parser.add_argument("--airspeed", metavar="LIST",
                        help="flight sweeps: airspeeds in m/s (default the scenario's)")


def command(args) -> int:
    """Run the sweep the parsed ``args`` describe and print its summary; ValueError on bad input."""
    def progress(row, done, total):
        print(f"  [{done}/{total}] {'ok' if row['converged'] is True else 'failed'}", flush=True)

    try:
        result = run_sweep(args.id, grid=args.grid, workers=args.workers, executor=args.executor,
                           scheduler=args.scheduler, out_dir=args.out, steps=args.steps,
                           duration_s=args.duration, scenario=args.scenario,
                           feedback=args.feedback, on_row=progress,
                           restart=getattr(args, "restart", False),
                           severities=_list(args.severity, str, "--severity"),
                           controllers=_list(args.controller, str, "--controller"),
                           altitudes_m=_list(args.altitude, float, "--altitude"),
                           airspeeds_mps=_list(args.airspeed, float, "--airspeed"))
    except FileError as exc:  # a full disk, say: one line; the rows written are kept
        print(f"flightfaux sweep: {exc}", file=sys.stderr)
        return 1
    for line in summary_lines(result):
        print(line)
    if result["stopped"] is not None:
        print(f"sweep ended early ({result['stopped']}): {len(result['rows'])} of "
              f"{result['points']} points are in {result['csv']}; the same command resumes it")
        return 1
    if args.id == "robustness":
        print(f"success rate a cell (95 % Wilson interval), also in "
              f"{result['csv'].parent / robustness.SUMMARY_CSV}:")
        for line in robustness.lines(result["rows"]):
            print(line)
    return 0


def _list(text: str | None, kind, flag: str):
    """A comma-separated option as a list of ``kind``; ValueError (one line) naming the flag."""
    if text is None:
        return None
    try:
        values = [kind(v.strip()) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"{flag} {text!r}: expected comma-separated "
                         f"{'numbers' if kind is float else 'names'}") from None
    if not values or (kind is float and not all(math.isfinite(v) for v in values)):
        raise ValueError(f"{flag} {text!r}: expected one or more finite values")
    return values


def summary_lines(result: dict) -> list[str]:
    s = result["summary"]
    lines = [(f"{s['title']}: {s['converged']} of {s['points']} converged "
              f"({result['computed']} run, {result['skipped']} already in {result['csv']})")]
    for m, st in s["statistics"].items():
        lines.append(f"  {m:<22} mean {st['mean']:.4g}  p5 {st['p5']:.4g}  p50 {st['p50']:.4g}  "
                     f"p95 {st['p95']:.4g}  (n = {st['n']})")
    lines += [f"  failure: {f}" for f in s["first_failures"]]
    if result.get("stopped") is None:
        lines.append(f"wrote {result['csv']}, {result['figure']} and "
                     f"{result['csv'].parent / SUMMARY_NAME}")
    else:
        lines.append(f"wrote {result['csv']} and {result['csv'].parent / SUMMARY_NAME} "
                     "(no figure: the sweep did not finish)")
    return lines
