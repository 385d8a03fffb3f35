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

Every wait on the peer has a deadline: a viewer URL is tried for VIEWER_TIMEOUT_S
before the recording starts; Rerun's calls are then made by a thread of the sink's own
(:class:`_Calls`), so a viewer that accepts and never answers, or one that is
suspended, blocks none of the run: once a call has waited CALL_TIMEOUT_S, or the end of
the recording (finish()) FINISH_TIMEOUT_S, the viewer is dropped with one line and the
run ends as it would have; a signal while finish() waits drops it at once.  ``spawn`` looks for the viewer next to the Python running flightfaux first (a
virtual environment that is not activated), then on PATH; with no display to open it
on it fails at once, in one line, and the run goes on without it.
"""

from __future__ import annotations

import logging
import math
import os
import queue
import shutil
import socket
import sys
import threading
import time
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from flightfaux.models.tactical_uav.parameters import TacticalUAV
from flightfaux.sim import signals
from flightfaux.sim.sink import Sink
from flightfaux.telemetry import trajectory_runs

log = logging.getLogger(__name__)

APP_ID = "flightfaux"
FLUSH_EVERY_S = 10.0
VIEWER_TIMEOUT_S = 1.0   # to reach a viewer's port before connecting (Rerun itself waits 5 s)
FINISH_TIMEOUT_S = 10.0  # for the last data to reach the file or viewer at finish()
CALL_TIMEOUT_S = 10.0    # the longest one call on a recording may take: then its peer is dropped
SPAWN_PORT = 9876        # where a spawned viewer listens (Rerun's default)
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


def viewer_executable() -> str | None:
    """The Rerun viewer beside this Python (a venv's bin/ or Scripts/), else on PATH, else None."""
    here = Path(sys.executable).parent
    for name in ("rerun", "rerun.exe"):
        if (here / name).is_file() and os.access(here / name, os.X_OK):
            return str(here / name)
    return shutil.which("rerun")


def _has_display() -> bool:
    """Whether a viewer window can open: always on macOS and Windows; elsewhere an X11 or
    Wayland display must be named (the viewer exits at once without one)."""
    if sys.platform in ("darwin", "win32"):
        return True
    return any(os.environ.get(v) for v in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"))


def _spawn(blueprint) -> str:
    """Start a viewer (no connection yet); its URL.  One line when there is none to start."""
    if not _has_display():
        raise ConnectionError("no display to open the Rerun viewer on (DISPLAY and "
                              "WAYLAND_DISPLAY are unset); record to a .rrd file instead")
    viewer = viewer_executable()
    if viewer is None:
        raise ConnectionError("no Rerun viewer found (no rerun beside "
                              f"{sys.executable} nor on PATH); pip install rerun-sdk, or "
                              "record to a .rrd file")
    try:
        rr.spawn(port=SPAWN_PORT, connect=False, executable_path=viewer)
    except Exception as exc:  # noqa: BLE001 - Rerun's own words run to several lines
        raise ConnectionError(f"cannot start the Rerun viewer {viewer} "
                              f"({' '.join(str(exc).split())[:200]})") from None
    return f"rerun+http://127.0.0.1:{SPAWN_PORT}/proxy"


class _Calls:
    """The calls on one recording, made in order by a thread of their own.

    A viewer that accepts and never answers, or one that is suspended, blocks Rerun's
    calls (connecting, flushing, disconnecting) in native code for as long as it lives,
    where no signal reaches Python.  Made here, such a call blocks only this thread: once
    one has run CALL_TIMEOUT_S the peer is dropped with one line, and nothing more is
    sent to it.  ``error`` keeps the first exception a call raised.
    """

    def __init__(self, target: str):
        self.target = target
        self.dropped = False
        self.error: str | None = None
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._since: float | None = None  # when the call being made began
        self._thread = threading.Thread(target=self._serve, name=f"rerun {target}", daemon=True)
        self._thread.start()

    def __call__(self, fn, *args, **kwargs) -> None:
        if self._stuck():
            return
        self._queue.put((fn, args, kwargs))

    def drain(self, timeout_s: float) -> bool:
        """Wait for every call made so far, at most ``timeout_s`` (less if a signal comes)."""
        if self._stuck():
            return False
        done = threading.Event()
        self._queue.put((done.set, (), {}))
        deadline, signalled = time.monotonic() + timeout_s, signals.received()
        while not done.wait(0.05):
            if self._stuck(deadline) or signals.received() != signalled:
                self._drop("stopped waiting for it (a signal)"
                           if signals.received() != signalled else None)
                return False
        return True

    def stop(self) -> None:
        self._queue.put(None)

    def _stuck(self, deadline: float | None = None) -> bool:
        if self.dropped:
            return True
        since, now = self._since, time.monotonic()
        if (since is not None and now - since > CALL_TIMEOUT_S) or \
                (deadline is not None and now > deadline):
            self._drop(None)
            return True
        return False

    def _drop(self, why: str | None) -> None:
        if self.dropped:
            return
        self.dropped = True
        log.warning("Rerun: %s %s; dropped it (the run goes on; what it has not taken is lost "
                    "there)", self.target, why or f"has not answered for {CALL_TIMEOUT_S:g} s")
        # Rerun's exit handler would wait for that peer again, for ever: this process ends
        # without it (every other recording is completed by its own finish()).
        rr.unregister_shutdown()

    def _serve(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            fn, args, kwargs = item
            self._since = time.monotonic()
            try:
                fn(*args, **kwargs)
            except Exception as exc:  # noqa: BLE001 - reported once, at finish()
                self.error = self.error or " ".join(str(exc).split())
            finally:
                self._since = None


class _Recording:
    """A RecordingStream whose every method call goes through :class:`_Calls` (Rerun's time
    of a log call is the calling thread's: all of them are made in the one thread)."""

    def __init__(self, rec: rr.RecordingStream, calls: _Calls):
        self._rec, self.calls = rec, calls

    def __getattr__(self, name):
        method = getattr(self._rec, name)
        return lambda *args, **kwargs: self.calls(method, *args, **kwargs)


def _start(target: str, blueprint: rrb.Blueprint, name: str) -> _Recording:
    """The recording of ``target``; what can be checked at once (no viewer there, a path that
    cannot be written) raises here, the rest goes through the recording's own thread."""
    rec = rr.RecordingStream(APP_ID)
    calls = _Calls(target)
    if target == "spawn":
        calls(rec.connect_grpc, _spawn(blueprint), default_blueprint=blueprint)
    elif target.startswith(URL_SCHEMES):
        _check_viewer(target)
        calls(rec.connect_grpc, target, default_blueprint=blueprint)
    else:
        Path(target).parent.mkdir(parents=True, exist_ok=True)
        rec.save(target, default_blueprint=blueprint)
    calls(rec.send_recording_name, name)
    return _Recording(rec, calls)


def _duration(t_s):
    """Sim time for Rerun, rounded to its nanoseconds (plain float seconds would be truncated)."""
    return np.round(np.asarray(t_s, dtype=float) * 1e9).astype(np.int64).astype("timedelta64[ns]")


def _finish(rec: _Recording, target: str) -> None:
    """Complete the recording (the .rrd's footer, or the end of the viewer stream) within
    FINISH_TIMEOUT_S; a peer that takes no more is dropped with one line."""
    rec.flush(timeout_sec=FINISH_TIMEOUT_S)
    rec.disconnect()
    calls = rec.calls
    if calls.drain(FINISH_TIMEOUT_S) and calls.error is not None:
        log.warning("Rerun: the end of the recording did not reach %s (%s)", target, calls.error)
    calls.stop()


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
        self._rec: _Recording | None = None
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
        rec, self._rec = self._rec, None
        _finish(rec, self.target)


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
