"""Rerun recordings of the runs a sink is handed: flights, flights compared, a thesis example's runs.

One :class:`RerunSink` makes one recording: it starts at the first open() and is
completed by finish(), so runs handed over one after another land in one recording.
What a run looks like depends on its meta:

- a flight (any kind but "trajectory"): :mod:`~flightfaux.telemetry.rerun_flight`'s
  entities; with ``meta["run"]`` (a comparison's runs) under ``runs/<run>/``;
- a model run (kind "trajectory"): :mod:`~flightfaux.telemetry.rerun_examples`.

The layout (:func:`~flightfaux.telemetry.rerun_blueprint.blueprint_for`) of a single
flight is sent as the recording starts; a comparison's and an example's at finish(),
when every run is known.  Each sink has its own ``rr.RecordingStream``, so sinks in one
process never mix.

Every wait on the peer has a deadline: a viewer URL is tried for VIEWER_TIMEOUT_S
before the recording starts; Rerun's calls are then made by a thread of the sink's own
(:class:`_Calls`), so a viewer that accepts and never answers, or one that is
suspended or gone, blocks none of the run: once a call has waited CALL_TIMEOUT_S, or the
end of the recording (finish()) FINISH_TIMEOUT_S, the viewer is dropped with one line and
the run ends as it would have; a signal while finish() waits drops it at once.  ``spawn``
looks for the viewer next to the Python running flightfaux first (a virtual environment
that is not activated), then on PATH; with no display to open it on it fails at once, in
one line, and the run goes on without it.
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
from flightfaux.telemetry.rerun_blueprint import blueprint_for
from flightfaux.telemetry.rerun_examples import ExampleRun, part
from flightfaux.telemetry.rerun_flight import FlightRun

log = logging.getLogger(__name__)

# One application id per kind of recording: the viewer keeps one active layout per id, so a
# comparison or an example opened after a flight gets its own layout, not the flight's.
APP_IDS = {"flight": "flightfaux flight", "compare": "flightfaux comparison",
           "example": "flightfaux example"}
VIEWER_TIMEOUT_S = 1.0   # to reach a viewer's port before connecting (Rerun itself waits 5 s)
FINISH_TIMEOUT_S = 10.0  # for the last data to reach the file or viewer at finish()
CALL_TIMEOUT_S = 10.0    # the longest one call on a recording may take: then its peer is dropped
PROBE_EVERY_S = 1.0      # wall time between two checks that a viewer still listens
SPAWN_PORT = 9876        # where a spawned viewer listens (Rerun's default)
AIRCRAFT_SCALE = 20.0    # the model's default scale: a 2 m airframe on a 400 m circle is a dot
URL_SCHEMES = ("rerun://", "rerun+http://", "rerun+https://")

LEVELS = {"info": rr.TextLogLevel.INFO, "warning": rr.TextLogLevel.WARN, "error": rr.TextLogLevel.ERROR}


def validate_target(target: str) -> str:
    """A path ending in .rrd, "spawn", or a viewer's gRPC URL (rerun+http://HOST:PORT/proxy)."""
    if isinstance(target, (str, Path)) and (str(target) == "spawn" or str(target).endswith(".rrd")
                                            or str(target).startswith(URL_SCHEMES)):
        return str(target)
    raise ValueError(f"bad Rerun target {target!r}: expected a file ending in .rrd, 'spawn', "
                     "or a viewer URL such as rerun+http://127.0.0.1:9876/proxy")


def _unreachable(url: str) -> OSError | None:
    """Why nothing listens at the viewer URL's host and port; None when something does."""
    parts = urlsplit(url)
    if parts.hostname is None or parts.port is None:
        return None
    try:
        socket.create_connection((parts.hostname, parts.port), timeout=VIEWER_TIMEOUT_S).close()
    except OSError as exc:
        return exc
    return None


def _check_viewer(url: str) -> None:
    """Fail at once, naming the URL, when nothing listens there (Rerun would block, then drop the data)."""
    exc = _unreachable(url)
    if exc is not None:
        raise ConnectionError(f"no Rerun viewer at {url} ({exc}); start one with `rerun`, "
                              "or record to a .rrd file")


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
                self.drop("stopped waiting for it (a signal)"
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
            self.drop(None)
            return True
        return False

    def drop(self, why: str | None) -> None:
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

    def __init__(self, rec: rr.RecordingStream, calls: _Calls, viewer_url: str | None = None):
        self._rec, self.calls, self.viewer_url = rec, calls, viewer_url
        self._probed = time.monotonic()

    def watch(self) -> None:
        """Every PROBE_EVERY_S of wall time, check (on the recording's thread) that the viewer
        still listens: one that closed is dropped with one line, where Rerun would go on
        sending into the void without a word."""
        if self.viewer_url is None or time.monotonic() - self._probed < PROBE_EVERY_S:
            return
        self._probed = time.monotonic()
        self.calls(self._probe)

    def _probe(self) -> None:
        exc = _unreachable(self.viewer_url)
        if exc is not None:
            self.calls.drop(f"has closed ({exc})")

    def __getattr__(self, name):
        method = getattr(self._rec, name)
        return lambda *args, **kwargs: self.calls(method, *args, **kwargs)


def _start(target: str, blueprint: rrb.Blueprint, name: str, kind: str) -> _Recording:
    """The recording of ``target`` (``kind`` a key of APP_IDS); what can be checked at once (no
    viewer there, a path that cannot be written) raises here, the rest goes through the
    recording's own thread."""
    rec = rr.RecordingStream(APP_IDS[kind])
    calls = _Calls(target)
    url = None
    if target == "spawn":
        url = _spawn(blueprint)
        calls(rec.connect_grpc, url, default_blueprint=blueprint)
    elif target.startswith(URL_SCHEMES):
        url = target
        _check_viewer(url)
        calls(rec.connect_grpc, url, default_blueprint=blueprint)
    else:
        Path(target).parent.mkdir(parents=True, exist_ok=True)
        rec.save(target, default_blueprint=blueprint)
    calls(rec.send_recording_name, name)
    return _Recording(rec, calls, url)


def _finish(rec: _Recording, target: str) -> None:
    """Complete the recording (the .rrd's footer, or the end of the viewer stream) within
    FINISH_TIMEOUT_S; a peer that takes no more is dropped with one line."""
    rec.flush(timeout_sec=FINISH_TIMEOUT_S)
    rec.disconnect()
    calls = rec.calls
    if calls.drain(FINISH_TIMEOUT_S) and calls.error is not None:
        log.warning("Rerun: the end of the recording did not reach %s (%s)", target, calls.error)
    calls.stop()


class RerunSink(Sink):
    """Record the runs handed to it for the Rerun viewer; ``target`` as :func:`validate_target`
    accepts; ``aircraft_scale``: how many times its size the aircraft model is drawn.

    close() sends what the run left buffered (and a mission's planned path, from the
    summary); finish() completes the recording (the .rrd file's footer, or the end of the
    viewer stream).
    """

    def __init__(self, target: str, aircraft_scale: float = AIRCRAFT_SCALE):
        self.target = validate_target(target)
        try:
            self.aircraft_scale = float(aircraft_scale)
        except (TypeError, ValueError):
            self.aircraft_scale = float("nan")
        if not self.aircraft_scale > 0 or self.aircraft_scale == float("inf"):
            raise ValueError(f"--rerun-aircraft-scale {aircraft_scale!r}: give a number > 0 "
                             f"(default {AIRCRAFT_SCALE:g}: the model is visible on a 400 m turn)")
        self._rec: _Recording | None = None
        self._run: FlightRun | ExampleRun | None = None
        self._runs = 0
        self._plots: dict[str, list[str]] = {}  # an example's runs: panel title -> entity paths
        self._bases: list[str] = []             # a comparison's runs: their bases
        self._entities: set[str] = set()        # ... and the scalar entities they log
        self._bounds: list = []                 # ... and their tracks' [lat, lon] bounds

    def open(self, meta: dict) -> None:
        super().open(meta)
        trajectory = meta.get("kind") == trajectory_runs.KIND
        compared = not trajectory and "run" in meta
        if trajectory:
            run = ExampleRun(meta, self._runs)
        elif compared:
            run = FlightRun(self.columns, meta, self.aircraft_scale, base=f"runs/{part(meta['run'])}/",
                            number=self._runs, name=str(meta["run"]))
        else:
            run = FlightRun(self.columns, meta, self.aircraft_scale, on_layout=self._layout)
        if self._rec is None:
            name = str(meta.get("recording", meta.get("scenario", "flight")))
            alone = None if trajectory or compared else blueprint_for("flight", entities=run.entities())
            kind = "example" if trajectory else "compare" if compared else "flight"
            self._rec = _start(self.target, alone, name, kind)
            if compared:  # the 3D view of every run's world
                self._rec.log("runs", rr.ViewCoordinates.RIGHT_HAND_Z_DOWN, static=True)
        run.start(self._rec)
        if trajectory:
            for title, entity, *_ in run.plots:
                self._plots.setdefault(title, []).append(entity)
        elif compared:
            self._bases.append(run.base)
            self._entities |= run.entities()
        self._run, self._runs = run, self._runs + 1

    def samples(self, t_s, rows) -> None:
        self._run.samples(t_s, rows)
        self._rec.watch()

    def _layout(self, final: bool) -> None:
        """A single flight's layout again once its start is known (the followed view's eye starts
        behind the aircraft) and at its end (the map fits the whole track).  The end's becomes
        the default only ("Reset blueprint"), so a viewer watching live keeps its own layout."""
        run = self._run
        self._rec.send_blueprint(blueprint_for(
            "flight", entities=run.entities(), start=run.start_pose, bounds=run.latlon_bounds(),
            span_m=TacticalUAV().span_m * self.aircraft_scale), make_active=not final)

    def event(self, t_s: float, text: str, level: str = "info") -> None:
        if level not in LEVELS:
            raise ValueError(f"event level {level!r}: use one of {', '.join(LEVELS)}")
        self._run.event(t_s, str(text), LEVELS[level])

    def close(self, summary: dict) -> None:
        if self._run is not None:
            self._run.close(summary)
            if self._bases and self._run.base == self._bases[-1]:
                self._bounds.append(self._run.latlon_bounds())
            self._run = None

    def finish(self) -> None:
        if self._rec is None:
            return
        if self._plots:
            self._rec.send_blueprint(blueprint_for("example", plots=self._plots))
        elif self._bases:
            known = [b for b in self._bounds if b is not None]
            bounds = np.array([np.min([b[0] for b in known], axis=0), np.max([b[1] for b in known], axis=0)]) \
                if known else None
            self._rec.send_blueprint(blueprint_for("compare", runs=self._bases, entities=self._entities,
                                                   bounds=bounds))
        rec, self._rec = self._rec, None
        rec._probed = -math.inf  # a viewer closed since the last check is named before the end waits
        rec.watch()
        _finish(rec, self.target)
