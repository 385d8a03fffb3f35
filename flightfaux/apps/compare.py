"""Flights side by side: two or more run folders (written by ``flightfaux fly``) in one Rerun
recording, one figure set and one table of metrics.

Each run is named by its controller and seed (``SDRE seed 3``; ``SDRE uniform`` in uniform air,
which draws no seed; from summary.json, else the folder's name; the folder's name is added
where two would be named alike).  The recording
holds every run under ``runs/<name>/`` (the entities of a flight,
:mod:`flightfaux.telemetry.rerun_flight`) with a layout in which each panel overlays the
runs; the figures (``compare_*.png``) overlay them as the flight figures draw one; the
metrics are measured from the telemetry itself, from the latest settle time of the runs
on, so runs written by earlier versions (or without summary.json) compare alike.  A
column a run lacks leaves its metric empty ("n/a") and its line out.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flightfaux.apps.replay import BLOCK_S, read_summary, read_telemetry, summary_events
from flightfaux.sim.sink import SinkSet

DEG = 180.0 / math.pi


@dataclass
class Run:
    """A run folder read back: its name in the comparison, telemetry and summary."""

    name: str
    folder: Path
    columns: tuple[str, ...]
    rows: np.ndarray
    summary: dict

    def col(self, name: str) -> np.ndarray | None:
        return self.rows[:, self.columns.index(name)] if name in self.columns else None

    @property
    def t(self) -> np.ndarray:
        return self.col("t_s")


def load(run_dirs) -> list[Run]:
    """The runs of ``run_dirs``, named; ValueError (one line) for a folder that is not a run."""
    dirs = [Path(d) for d in run_dirs]
    if len(dirs) < 2:
        raise ValueError(f"give two or more run folders to compare (got {len(dirs)})")
    runs = []
    for d in dirs:
        if not d.is_dir():
            raise ValueError(f"{d}: no such folder (give folders written by flightfaux fly)")
        if not (d / "telemetry.csv").is_file():
            raise ValueError(f"{d}: not a run folder (it has no telemetry.csv)")
        columns, rows = read_telemetry(d / "telemetry.csv")
        if len(rows) == 0:
            raise ValueError(f"{d / 'telemetry.csv'}: has a header but no rows to compare")
        summary = read_summary(d)
        runs.append(Run(_name(summary, d), d, columns, rows, summary))
    names = [r.name for r in runs]
    for r in runs:
        if names.count(r.name) > 1:
            r.name = f"{r.name} ({r.folder.name})"
    if len({r.name for r in runs}) < len(runs):
        raise ValueError("two of the folders are the same run (" + ", ".join(str(d) for d in dirs) + ")")
    return runs


def _name(summary: dict, folder: Path) -> str:
    controller = summary.get("controller")
    if controller is None:
        return folder.name
    seed = summary.get("seed")
    if summary.get("atmosphere") == "uniform" or seed is None:  # uniform air draws nothing: no seed
        return f"{str(controller).upper()} {summary.get('atmosphere') or ''}".strip()
    return f"{str(controller).upper()} seed {seed}"


# ---- metrics ------------------------------------------------------------------------

def _rms(a):
    return None if a is None or not a.size else float(np.sqrt(np.mean(a ** 2)))


def _max_abs(a):
    return None if a is None or not a.size else float(np.max(np.abs(a)))


def _error(run: Run, late, column: str, cmd: str, scale: float = 1.0):
    a, b = run.col(column), run.col(cmd)
    return None if a is None or b is None else (a[late] - b[late]) * scale


def _at(run: Run, late, column: str, scale: float = 1.0):
    a = run.col(column)
    return None if a is None else a[late] * scale


#: (header, function of (run, rows from the settle time on) -> value or None, format)
METRICS = (
    ("flown (s)", lambda r, late: float(r.t[-1]), ".1f"),
    ("altitude error max (m)", lambda r, late: _max_abs(_error(r, late, "h_m", "h_cmd_m")), ".2f"),
    ("altitude error rms (m)", lambda r, late: _rms(_error(r, late, "h_m", "h_cmd_m")), ".2f"),
    ("airspeed error rms (m/s)", lambda r, late: _rms(_error(r, late, "airspeed_mps", "airspeed_cmd_mps")), ".3f"),
    ("bank error rms (deg)", lambda r, late: _rms(_error(r, late, "phi_rad", "phi_cmd_rad", DEG)), ".2f"),
    ("sideslip max (deg)", lambda r, late: _max_abs(_at(r, late, "beta_rad", DEG)), ".2f"),
    ("path error rms (m)", lambda r, late: _rms(_at(r, late, "path_error_m")), ".1f"),
    ("saturated (%)", lambda r, late: (None if r.col("saturated") is None or not late.any()
                                       else 100.0 * float(np.mean(r.col("saturated")[late] != 0))), ".1f"),
    ("Riccati failures", lambda r, late: None if r.col("riccati_failures") is None
     else float(r.col("riccati_failures")[-1]), "g"),
    ("mean P_in norm", lambda r, late: None if r.col("P_in_norm") is None or not late.any()
     else float(np.mean(r.col("P_in_norm")[late])), ".1f"),
)


def metrics(runs: list[Run]) -> tuple[float, list[dict]]:
    """(from_s, one row per run): the metrics from the latest settle time of the runs on
    (0 for runs whose summary gives none)."""
    from_s = max(float(r.summary.get("settle_s") or 0.0) for r in runs)
    table = []
    for r in runs:
        late = r.t >= from_s
        table.append({"run": r.name, "folder": str(r.folder), "completed": r.summary.get("completed"),
                      **{header: fn(r, late) for header, fn, _ in METRICS}})
    return from_s, table


def markdown(from_s: float, table: list[dict]) -> str:
    headers = ["run", *(h for h, _, _ in METRICS)]
    formats = dict((h, f) for h, _, f in METRICS)
    lines = [f"Metrics from t = {from_s:g} s on", "", "| " + " | ".join(headers) + " |",
             "|" + "|".join("---" if h == "run" else "---:" for h in headers) + "|"]
    for row in table:
        cells = [row["run"]] + ["n/a" if row[h] is None else format(row[h], formats[h]) for h in headers[1:]]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def csv_text(table: list[dict]) -> str:
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=list(table[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows({k: "" if v is None else v for k, v in row.items()} for row in table)
    return out.getvalue()


# ---- the recording ------------------------------------------------------------------

def record(runs: list[Run], sink) -> None:
    """Every run into the one recording of ``sink`` (a RerunSink), one run after another."""
    fan = SinkSet([sink])
    for r in runs:
        fan.open({"columns": r.columns, "run": r.name, "recording": "compare: " + ", ".join(x.name for x in runs),
                  **{k: r.summary[k] for k in ("limits", "scenario") if k in r.summary}})
        # in blocks, as a replay hands them over: the track grows with sim time
        for cut in np.array_split(np.arange(len(r.t)), max(1, int(r.t[-1] - r.t[0]) // int(BLOCK_S))):
            fan.samples(r.t[cut], r.rows[cut])
        for event in summary_events(r.summary):
            fan.event(*event)
        fan.close(r.summary)
    fan.finish()
    if sink not in fan.sinks:
        raise ValueError(f"the recording {sink.target} could not be made; see the error above")


# ---- the figures --------------------------------------------------------------------

#: (file, title, [(ylabel, column, command column or None, factor)]) of each figure
FIGURES = (
    ("compare_altitude.png", "altitude", [("h (m)", "h_m", "h_cmd_m", 1.0)]),
    ("compare_euler_angles.png", "Euler angles", [("phi (deg)", "phi_rad", "phi_cmd_rad", DEG),
                                                  ("theta (deg)", "theta_rad", "theta_cmd_rad", DEG),
                                                  ("psi (deg)", "psi_rad", "psi_cmd_rad", DEG)]),
    ("compare_airspeed_sideslip.png", "airspeed and sideslip", [("V (m/s)", "airspeed_mps", "airspeed_cmd_mps", 1.0),
                                                                ("beta (deg)", "beta_rad", None, DEG)]),
    ("compare_surfaces_thrust.png", "control surfaces and thrust", [
        ("da (deg)", "aileron_rad", None, DEG), ("de (deg)", "elevator_rad", None, DEG),
        ("dr (deg)", "rudder_rad", None, DEG), ("T (N)", "thrust_n", None, 1.0)]),
    ("compare_riccati_norms.png", "Riccati solutions and gains", [
        ("||P_in||", "P_in_norm", None, 1.0), ("||P_out||", "P_out_norm", None, 1.0),
        ("||K_in||", "K_in_norm", None, 1.0), ("||K_out||", "K_out_norm", None, 1.0)]),
)


def write_figures(runs: list[Run], out_dir: Path) -> list[str]:
    """The PNGs of the comparison in ``out_dir``; their file names.  A subplot no run has a
    column for is left out, and a figure with no subplot."""
    from flightfaux.telemetry.flight_figures import path_points
    from flightfaux.telemetry.plots import plt

    files = []
    fig, ax = plt.subplots(figsize=(6, 5.5))
    plans = [path_points(leg["path"]) for leg in runs[0].summary.get("legs") or () if leg.get("path")]
    for i, (north, east) in enumerate(plans):
        ax.plot(east, north, "k--", lw=0.8, label="planned path" if i == 0 else None)
    for r in runs:
        ax.plot(r.col("east_m"), r.col("north_m"), lw=1, label=r.name)
    ax.legend(fontsize=7, loc="best")
    ax.set_xlabel("East, Y (m)")
    ax.set_ylabel("North, X (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.set_title("XY position")
    fig.tight_layout()
    fig.savefig(out_dir / "compare_xy_track.png", dpi=110)
    plt.close(fig)
    files.append("compare_xy_track.png")
    for name, title, specs in FIGURES:
        specs = [s for s in specs if any(s[1] in r.columns for r in runs)]
        if not specs:
            continue
        fig, axes = plt.subplots(len(specs), 1, figsize=(7, 1.9 * len(specs) + 0.8), sharex=True, squeeze=False)
        for ax, (ylabel, column, cmd, scale) in zip(axes[:, 0], specs):
            for r in runs:
                if column not in r.columns:
                    continue
                (line,) = ax.plot(r.t, r.col(column) * scale, lw=1, label=r.name)
                if cmd is not None and cmd in r.columns:
                    ax.plot(r.t, r.col(cmd) * scale, "--", lw=0.8, color=line.get_color(),
                            label=f"{r.name} command")
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="best")
        axes[-1, 0].set_xlabel("Time (sec)")
        fig.suptitle(f"{' vs '.join(r.name for r in runs)}: {title}")
        fig.tight_layout()
        fig.savefig(out_dir / name, dpi=110)
        plt.close(fig)
        files.append(name)
    return files


def compare(run_dirs, out_dir=None, rerun_target: str | None = None,
            aircraft_scale: float | None = None) -> dict:
    """Compare the runs of ``run_dirs``: the metrics table (markdown, and compare.md,
    compare.csv and the figures in ``out_dir`` if given), and a recording at ``rerun_target``
    if given.  Returns {"runs", "from_s", "table", "markdown", "figures"}."""
    sink = None
    if rerun_target is not None:  # made first: a bad target or scale is refused before anything is read
        from flightfaux.telemetry.rerun_sink import AIRCRAFT_SCALE, RerunSink

        sink = RerunSink(rerun_target, AIRCRAFT_SCALE if aircraft_scale is None else aircraft_scale)
    runs = load(run_dirs)
    from_s, table = metrics(runs)
    text = markdown(from_s, table)
    files = []
    if out_dir is not None:
        out = Path(out_dir)
        try:
            out.mkdir(parents=True, exist_ok=True)
            (out / "compare.md").write_text(text)
            (out / "compare.csv").write_text(csv_text(table))
        except OSError as exc:
            raise ValueError(f"cannot write to {out} ({exc.strerror or exc})") from None
        files = write_figures(runs, out)
    if sink is not None:
        record(runs, sink)
    return {"runs": [r.name for r in runs], "from_s": from_s, "table": table, "markdown": text, "figures": files}
