"""Rerun recordings of the runs a sink is handed: flights, and the runs of a thesis example.

One :class:`RerunSink` makes one recording: it starts at the first open() and is
completed by finish(), so the variants of an example, handed over one run after
another, land in one recording.  What a run looks like depends on ``meta["kind"]``.

A flight (any kind but "trajectory"), on the ``sim_time`` (duration) timeline:

    world                   ViewCoordinates RIGHT_HAND_Z_DOWN: x north, y east, z down (NED)
    world/track             LineStrips3D, the whole path so far (logged once per flush)
    world/aircraft          Transform3D per sample: (north, east, -h), attitude as a quaternion
    world/aircraft/shape    Boxes3D in body axes: fuselage, wing (span 4.3 m), tail (static)
    plots/...               Scalars in the units of the thesis's figures (m, deg, m/s, deg/s, N),
                            a command beside its response: plots/altitude/{cmd,actual},
                            plots/{phi,theta,psi,u,v,w,p,q,r,airspeed}/{cmd,actual},
                            plots/alpha_beta/{alpha,beta}, plots/surfaces/{aileron,elevator,rudder},
                            plots/thrust, plots/wind/{north,east,down}
    controller/...          P_in_norm, P_out_norm, K_in_norm, K_out_norm, riccati_failures, saturated
    events                  TextLog, one per event()

Samples are buffered and sent in bulk (``send_columns``) every FLUSH_EVERY_S of sim
time and at close, so a crash loses at most one block.

A model run (kind "trajectory", columns as :mod:`~flightfaux.telemetry.trajectory_runs`
lays them out): variants/<run>/x/<state>, variants/<run>/u/<input> and variants/<run>/z,
on the "step" sequence timeline for a discrete run and on "sim_time" otherwise.  Its
blueprint, sent at finish(), puts the runs of each state, input and z in one plot.

Each sink has its own ``rr.RecordingStream``, so sinks in one process never mix.
"""

from __future__ import annotations

import logging
import math
import socket
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from flightfaux.models.tactical_uav.parameters import TacticalUAV
from flightfaux.sim.sink import Sink
from flightfaux.telemetry import trajectory_runs

log = logging.getLogger(__name__)

APP_ID = "flightfaux"
FLUSH_EVERY_S = 10.0
VIEWER_TIMEOUT_S = 1.0   # to reach a viewer's port before connecting (Rerun itself waits 5 s)
FINISH_TIMEOUT_S = 10.0  # for the last data to reach the file or viewer at finish()
TIMELINE = "sim_time"
DEG = 180.0 / math.pi
POSE_COLUMNS = ("north_m", "east_m", "h_m", "phi_rad", "theta_rad", "psi_rad")  # what the 3D view needs
URL_SCHEMES = ("rerun://", "rerun+http://", "rerun+https://")

CMD_RGB, ACTUAL_RGB = (230, 120, 30), (30, 110, 220)
XYZ_RGB = ((220, 60, 60), (60, 170, 60), (60, 90, 220))
PALETTE = (ACTUAL_RGB, CMD_RGB, *XYZ_RGB, (120, 120, 120), (170, 60, 170))  # one colour per run


def _pair(quantity: str, column: str, cmd_column: str, scale: float = 1.0):
    return ((f"plots/{quantity}/cmd", cmd_column, scale, CMD_RGB),
            (f"plots/{quantity}/actual", column, scale, ACTUAL_RGB))


def _triple(group: str, leaves, columns, scale: float = 1.0):
    return tuple((f"{group}/{leaf}", col, scale, rgb) for leaf, col, rgb in zip(leaves, columns, XYZ_RGB))


# (entity, column, factor to the figures' unit, colour) of every scalar series
SERIES = (
    *_pair("altitude", "h_m", "h_cmd_m"),
    *_pair("phi", "phi_rad", "phi_cmd_rad", DEG), *_pair("theta", "theta_rad", "theta_cmd_rad", DEG),
    *_pair("psi", "psi_rad", "psi_cmd_rad", DEG),
    *_pair("u", "u_mps", "u_cmd_mps"), *_pair("v", "v_mps", "v_cmd_mps"), *_pair("w", "w_mps", "w_cmd_mps"),
    *_pair("p", "p_radps", "p_cmd_radps", DEG), *_pair("q", "q_radps", "q_cmd_radps", DEG),
    *_pair("r", "r_radps", "r_cmd_radps", DEG),
    *_pair("airspeed", "airspeed_mps", "airspeed_cmd_mps"),
    ("plots/alpha_beta/alpha", "alpha_rad", DEG, XYZ_RGB[0]), ("plots/alpha_beta/beta", "beta_rad", DEG, XYZ_RGB[2]),
    *_triple("plots/surfaces", ("aileron", "elevator", "rudder"), ("aileron_rad", "elevator_rad", "rudder_rad"), DEG),
    ("plots/thrust", "thrust_n", 1.0, ACTUAL_RGB),
    *_triple("plots/wind", ("north", "east", "down"), ("wind_north_mps", "wind_east_mps", "wind_down_mps")),
    *((f"controller/{c}", c, 1.0, rgb) for c, rgb in (
        ("P_in_norm", XYZ_RGB[0]), ("P_out_norm", XYZ_RGB[1]), ("K_in_norm", XYZ_RGB[2]),
        ("K_out_norm", CMD_RGB), ("riccati_failures", (120, 120, 120)), ("saturated", (170, 60, 170)))),
)

LEVELS = {"info": rr.TextLogLevel.INFO, "warning": rr.TextLogLevel.WARN, "error": rr.TextLogLevel.ERROR}


def validate_target(target: str) -> str:
    """A path ending in .rrd, "spawn", or a viewer's gRPC URL (rerun+http://HOST:PORT/proxy)."""
    if isinstance(target, (str, Path)) and (str(target) == "spawn" or str(target).endswith(".rrd")
                                            or str(target).startswith(URL_SCHEMES)):
        return str(target)
    raise ValueError(f"bad Rerun target {target!r}: expected a file ending in .rrd, 'spawn', "
                     "or a viewer URL such as rerun+http://127.0.0.1:9876/proxy")


def _check_viewer(url: str) -> None:
    """Fail at once, naming the URL, when nothing listens there (Rerun would block, then drop the data)."""
    parts = urlsplit(url)
    if parts.hostname is None or parts.port is None:
        return
    try:
        socket.create_connection((parts.hostname, parts.port), timeout=VIEWER_TIMEOUT_S).close()
    except OSError as exc:
        raise ConnectionError(f"no Rerun viewer at {url} ({exc}); start one with `rerun`, "
                              "or record to a .rrd file") from None


def _start(target: str, blueprint: rrb.Blueprint, name: str) -> rr.RecordingStream:
    rec = rr.RecordingStream(APP_ID)
    if target == "spawn":
        rec.spawn(default_blueprint=blueprint)
    elif target.startswith(URL_SCHEMES):
        _check_viewer(target)
        rec.connect_grpc(target, default_blueprint=blueprint)
    else:
        Path(target).parent.mkdir(parents=True, exist_ok=True)
        rec.save(target, default_blueprint=blueprint)
    rec.send_recording_name(name)
    return rec


def _duration(t_s):
    """Sim time for Rerun, rounded to its nanoseconds (plain float seconds would be truncated)."""
    return np.round(np.asarray(t_s, dtype=float) * 1e9).astype(np.int64).astype("timedelta64[ns]")


def _finish(rec: rr.RecordingStream) -> None:
    try:
        rec.flush(timeout_sec=FINISH_TIMEOUT_S)
    except RuntimeError as exc:  # a viewer that went away; the flight itself is over and fine
        log.warning("Rerun: the end of the recording was lost (%s)", exc)
    rec.disconnect()  # completes the .rrd (its footer) or the viewer stream


def quaternion_xyzw(phi, theta, psi) -> np.ndarray:
    """Unit quaternions (x, y, z, w; Rerun's order) of 3-2-1 Euler angles, body to NED; N x 4."""
    cf, sf = np.cos(np.asarray(phi) / 2), np.sin(np.asarray(phi) / 2)
    ct, st = np.cos(np.asarray(theta) / 2), np.sin(np.asarray(theta) / 2)
    cp, sp = np.cos(np.asarray(psi) / 2), np.sin(np.asarray(psi) / 2)
    return np.column_stack([sf * ct * cp - cf * st * sp, cf * st * cp + sf * ct * sp,
                            cf * ct * sp - sf * st * cp, cf * ct * cp + sf * st * sp])


def aircraft_shape(uav: TacticalUAV | None = None) -> rr.Boxes3D:
    """Fuselage, wing and tail as boxes in body axes (x forward, y right, z down), from Table 7.1."""
    uav = uav or TacticalUAV()
    L, b, c, d = uav.length_m, uav.span_m, uav.chord_m, uav.fuselage_width_m
    tail_x = -0.42 * L  # tail surfaces near the aft end; proportions of a typical tactical UAV
    centers = [(0, 0, 0), (0.05 * L, 0, -0.3 * d), (tail_x, 0, -0.3 * d), (tail_x, 0, -0.3 * d - 0.25 * b / 2)]
    half_sizes = [(L / 2, d / 2, d / 2), (c / 2, b / 2, 0.02), (0.8 * c / 2, 0.3 * b / 2, 0.015),
                  (0.8 * c / 2, 0.015, 0.25 * b / 2)]
    return rr.Boxes3D(centers=centers, half_sizes=half_sizes, colors=[(200, 200, 210), (90, 140, 220),
                                                                       (90, 140, 220), (220, 90, 60)],
                      fill_mode="solid")


def flight_blueprint() -> rrb.Blueprint:
    """The 3D world large on the left; altitude, attitude, surfaces + thrust and controller on the right."""
    ts = rrb.TimeSeriesView
    return rrb.Blueprint(rrb.Horizontal(
        rrb.Vertical(rrb.Spatial3DView(origin="world", name="flight (NED)"),
                     rrb.TextLogView(origin="events", name="events"), row_shares=[5, 1]),
        rrb.Vertical(
            ts(origin="plots/altitude", name="altitude (m)"),
            rrb.Horizontal(ts(origin="plots/phi", name="phi (deg)"), ts(origin="plots/theta", name="theta (deg)"),
                           ts(origin="plots/psi", name="psi (deg)"), name="attitude"),
            rrb.Horizontal(ts(origin="plots/surfaces", name="surfaces (deg)"),
                           ts(origin="plots/thrust", name="thrust (N)")),
            rrb.Tabs(ts(origin="controller", name="controller"),
                     *(ts(origin=f"plots/{q}", name=f"{q} ({unit})") for q, unit in (
                         ("u", "m/s"), ("v", "m/s"), ("w", "m/s"), ("p", "deg/s"), ("q", "deg/s"), ("r", "deg/s"),
                         ("airspeed", "m/s"), ("alpha_beta", "deg"), ("wind", "m/s")))),
        ),
        column_shares=[3, 2]), collapse_panels=True)


class RerunSink(Sink):
    """Record the runs handed to it for the Rerun viewer; ``target`` as :func:`validate_target` accepts.

    close() sends what the run left buffered; finish() completes the recording (the
    .rrd file's footer, or the end of the viewer stream).
    """

    def __init__(self, target: str):
        self.target = validate_target(target)
        self._rec: rr.RecordingStream | None = None
        self._run: _FlightRun | _TrajectoryRun | None = None
        self._runs = 0
        self._plots: dict[str, list[str]] = {}  # trajectory runs: plot title -> entity paths

    def open(self, meta: dict) -> None:
        super().open(meta)
        trajectory = meta.get("kind") == trajectory_runs.KIND
        run = _TrajectoryRun(meta, self._runs) if trajectory else _FlightRun(self.columns)
        if self._rec is None:
            name = str(meta.get("recording", meta.get("scenario", "flight")))
            self._rec = _start(self.target, None if trajectory else flight_blueprint(), name)
        run.start(self._rec)
        if trajectory:
            for title, entity, *_ in run.plots:
                self._plots.setdefault(title, []).append(entity)
        self._run, self._runs = run, self._runs + 1

    def samples(self, t_s, rows) -> None:
        self._run.samples(t_s, rows)

    def event(self, t_s: float, text: str, level: str = "info") -> None:
        if level not in LEVELS:
            raise ValueError(f"event level {level!r}: use one of {', '.join(LEVELS)}")
        self._run.event(t_s, str(text), LEVELS[level])

    def close(self, summary: dict) -> None:
        if self._run is not None:
            self._run.close()
            self._run = None

    def finish(self) -> None:
        if self._rec is None:
            return
        if self._plots:
            self._rec.send_blueprint(trajectory_blueprint(self._plots))
        _finish(self._rec)
        self._rec = None


class _FlightRun:
    """A flight's entities (see the module docstring), sent in blocks of FLUSH_EVERY_S."""

    def __init__(self, columns):
        index = {name: i for i, name in enumerate(columns)}
        for name in POSE_COLUMNS:
            if name not in index:
                raise ValueError(f"RerunSink: the telemetry has no {name!r} column; it needs {', '.join(POSE_COLUMNS)}")
        self._pose = [index[n] for n in POSE_COLUMNS]
        self._series = [(entity, index[col], scale, rgb) for entity, col, scale, rgb in SERIES if col in index]
        self._t, self._rows, self._track = [], [], []
        self._flushed_s = -math.inf

    def start(self, rec: rr.RecordingStream) -> None:
        self._rec = rec
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_DOWN, static=True)
        rec.log("world/aircraft/shape", aircraft_shape(), static=True)
        for entity, _, _, rgb in self._series:
            rec.log(entity, rr.SeriesLines(names=[entity.rsplit("/", 1)[-1]], colors=[rgb]), static=True)

    def samples(self, t_s, rows) -> None:
        t_s = np.asarray(t_s, dtype=float).reshape(-1)
        if t_s.size == 0:
            return
        self._t.append(t_s)
        self._rows.append(np.asarray(rows, dtype=float).reshape(t_s.size, -1))
        if math.isinf(self._flushed_s):
            self._flushed_s = float(t_s[0])
        if t_s[-1] - self._flushed_s >= FLUSH_EVERY_S:
            self._flush()

    def event(self, t_s: float, text: str, level) -> None:
        self._rec.set_time(TIMELINE, duration=_duration(t_s))
        self._rec.log("events", rr.TextLog(text, level=level))

    def close(self) -> None:
        self._flush()

    def _flush(self) -> None:
        if not self._t:
            return
        t, rows = np.concatenate(self._t), np.concatenate(self._rows)
        self._t, self._rows = [], []
        self._flushed_s = float(t[-1])
        rec, times = self._rec, [rr.TimeColumn(TIMELINE, duration=_duration(t))]
        north, east, h, phi, theta, psi = rows[:, self._pose].T
        position = np.column_stack([north, east, -h])
        rec.send_columns("world/aircraft", indexes=times, columns=rr.Transform3D.columns(
            translation=position, quaternion=quaternion_xyzw(phi, theta, psi)))
        self._track.append(position)
        rec.set_time(TIMELINE, duration=_duration(t[-1]))
        rec.log("world/track", rr.LineStrips3D([np.concatenate(self._track)], colors=[ACTUAL_RGB]))
        for entity, i, scale, _ in self._series:
            rec.send_columns(entity, indexes=times, columns=rr.Scalars.columns(scalars=rows[:, i] * scale))


def _part(name: str) -> str:
    return rr.escape_entity_path_part(str(name))


class _TrajectoryRun:
    """One model run under variants/<run>: an entity per state and input, one for z (all of its
    components); sent whole at close, in the colour of the ``number``-th run."""

    def __init__(self, meta: dict, number: int):
        self.name, self.discrete, self.number = str(meta["run"]), bool(meta.get("discrete")), number
        self.base = f"variants/{_part(self.name)}"
        groups: dict[str, list[tuple[int, str]]] = {}
        for i, column in enumerate(meta["columns"]):
            group, name = trajectory_runs.split(column)
            groups.setdefault(group, []).append((i, name))
        self.plots = tuple(self._plots(groups))
        self._t, self._rows = [], []

    def _plots(self, groups):
        """(plot title, entity, column indices, series names, colours) of each entity of the run;
        the runs of one state, input or z share the plot of that title."""
        rgb = PALETTE[self.number % len(PALETTE)]
        for group in ("x", "u"):
            for i, name in groups.get(group, []):
                yield f"{group}: {name}", f"{self.base}/{group}/{_part(name)}", [i], [self.name], [rgb]
        z = groups.get("z", [])
        if z:
            names = [self.name] if len(z) == 1 else [f"{self.name} {name}" for _, name in z]
            colors = [PALETTE[(self.number + j) % len(PALETTE)] for j in range(len(z))]
            yield "z", f"{self.base}/z", [i for i, _ in z], names, colors

    def start(self, rec: rr.RecordingStream) -> None:
        self._rec = rec
        for _, entity, _, names, colors in self.plots:
            rec.log(entity, rr.SeriesLines(names=names, colors=colors), static=True)

    def samples(self, t_s, rows) -> None:
        t_s = np.asarray(t_s).reshape(-1)
        self._t.append(t_s)
        self._rows.append(np.asarray(rows, dtype=float).reshape(t_s.size, -1))

    def event(self, t_s: float, text: str, level) -> None:
        if self.discrete:
            self._rec.set_time("step", sequence=int(t_s))
        else:
            self._rec.set_time(TIMELINE, duration=_duration(t_s))
        self._rec.log(f"{self.base}/events", rr.TextLog(text, level=level))

    def close(self) -> None:
        if not self._t:
            return
        t, rows = np.concatenate(self._t), np.concatenate(self._rows)
        for _, entity, cols, _, _ in self.plots:
            values = rows[:, cols]
            kept = ~np.all(np.isnan(values), axis=1)  # the final state has no input (nor z)
            if self.discrete:
                times = [rr.TimeColumn("step", sequence=t[kept].astype(np.int64))]
            else:
                times = [rr.TimeColumn(TIMELINE, duration=_duration(t[kept]))]
            self._rec.send_columns(entity, indexes=times, columns=rr.Scalars.columns(scalars=values[kept]))


def trajectory_blueprint(plots: dict[str, list[str]]) -> rrb.Blueprint:
    """A grid of time series, one per title, each holding the entities of every run."""
    return rrb.Blueprint(rrb.Grid(*(rrb.TimeSeriesView(name=title, origin="/", contents=paths)
                                    for title, paths in plots.items())), collapse_panels=True)
