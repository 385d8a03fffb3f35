"""Synthetic telemetry (a coordinated turn with noise) and real MAVLink receivers for the sink tests.

The turn: a circle of radius 200 m flown clockwise at 40 m/s and 1000 m, sampled at
20 Hz.  Its ground velocity V (cos psi, sin psi, 0) and its bank atan(V^2 / (g R))
are closed forms; the body velocities and rates are derived from them with
scipy's rotation (not with the code under test), so a sink that rotates them
back to NED can be checked against the closed form.
"""

from __future__ import annotations

import json
import math
import os
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader
from scipy.spatial.transform import Rotation

from flightfaux.telemetry.columns import FLIGHT_COLUMNS, INDEX

RADIUS_M, SPEED_MPS, HEIGHT_M, RATE_HZ, G_MPS2 = 200.0, 40.0, 1000.0, 20.0, 9.80665
HOME_LAT_DEG, HOME_LON_DEG, EARTH_RADIUS_M = 39.8917, 32.7836, 6_378_137.0  # METU, Ankara
LIMITS = {"aileron_rad": 0.35, "elevator_rad": 0.3, "rudder_rad": 0.4, "thrust_n": 200.0}
PARAMS = {"R1_h": 10.0, "R2_thrust": 1e-4, "u0_mps": 40.0, "turn_radius_m": 200.0}


@dataclass
class Turn:
    t_s: np.ndarray
    rows: np.ndarray
    v_ned_mps: np.ndarray   # the closed-form ground velocity, N x 3
    meta: dict

    def col(self, name: str) -> np.ndarray:
        return self.rows[:, INDEX[name]]


def coordinated_turn(duration_s: float = 20.0, seed: int = 0) -> Turn:
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s * RATE_HZ))) / RATE_HZ
    n = t.size
    omega = SPEED_MPS / RADIUS_M
    psi_true = omega * t
    phi_true = math.atan(SPEED_MPS**2 / (G_MPS2 * RADIUS_M))       # ~39.2 deg
    noise = lambda scale: scale * rng.standard_normal(n)           # noqa: E731
    phi, theta, psi = phi_true + noise(0.01), 0.04 + noise(0.005), psi_true + noise(0.005)
    v_ned = np.c_[SPEED_MPS * np.cos(psi_true), SPEED_MPS * np.sin(psi_true), noise(0.05)]
    # body -> NED is the intrinsic z-y-x rotation (psi, theta, phi); its inverse takes NED to body
    R_bn = Rotation.from_euler("ZYX", np.c_[psi, theta, phi])
    uvw = R_bn.inv().apply(v_ned)
    # Euler rates of a steady turn (psidot = omega) mapped to body rates
    pqr = np.c_[-np.sin(theta) * omega, np.sin(phi) * np.cos(theta) * omega,
                np.cos(phi) * np.cos(theta) * omega] + 0.002 * rng.standard_normal((n, 3))
    north, east = RADIUS_M * np.sin(psi_true), RADIUS_M * (1.0 - np.cos(psi_true))
    h = HEIGHT_M + np.cumsum(-v_ned[:, 2]) / RATE_HZ
    values = {
        "t_s": t, "north_m": north, "east_m": east, "h_m": h,
        "lat_deg": HOME_LAT_DEG + np.degrees(north / EARTH_RADIUS_M),
        "lon_deg": HOME_LON_DEG + np.degrees(east / (EARTH_RADIUS_M * math.cos(math.radians(HOME_LAT_DEG)))),
        "u_mps": uvw[:, 0], "v_mps": uvw[:, 1], "w_mps": uvw[:, 2],
        "p_radps": pqr[:, 0], "q_radps": pqr[:, 1], "r_radps": pqr[:, 2],
        "phi_rad": phi, "theta_rad": theta, "psi_rad": psi,
        "alpha_rad": np.arctan2(uvw[:, 2], uvw[:, 0]), "beta_rad": np.arcsin(uvw[:, 1] / np.linalg.norm(uvw, axis=1)),
        "airspeed_mps": np.linalg.norm(uvw, axis=1),
        "aileron_rad": 0.02 + noise(0.05), "elevator_rad": -0.05 + noise(0.2),  # some beyond the limits
        "rudder_rad": noise(0.02), "thrust_n": 90.0 + noise(60.0),
        "phi_cmd_rad": np.full(n, phi_true), "theta_cmd_rad": np.full(n, 0.04), "psi_cmd_rad": psi_true,
        "h_cmd_m": np.full(n, HEIGHT_M), "u_cmd_mps": np.full(n, SPEED_MPS), "v_cmd_mps": np.zeros(n),
        "w_cmd_mps": np.zeros(n), "p_cmd_radps": np.zeros(n),
        "q_cmd_radps": np.full(n, math.sin(phi_true) * omega), "r_cmd_radps": np.full(n, math.cos(phi_true) * omega),
        "airspeed_cmd_mps": np.full(n, SPEED_MPS),
        "wind_north_mps": noise(1.0), "wind_east_mps": noise(1.0), "wind_down_mps": noise(0.3),
        "P_in_norm": 50.0 + np.abs(noise(5.0)), "P_out_norm": 8.0 + np.abs(noise(1.0)),
        "K_in_norm": 3.0 + np.abs(noise(0.3)), "K_out_norm": 0.5 + np.abs(noise(0.05)),
        "riccati_failures": np.floor(t / 7.0), "saturated": (np.abs(noise(1.0)) > 2.0).astype(float),
    }
    rows = np.column_stack([values[name] for name in FLIGHT_COLUMNS])
    meta = {"columns": FLIGHT_COLUMNS, "limits": dict(LIMITS), "params": dict(PARAMS),
            "scenario": "synthetic coordinated turn"}
    return Turn(t, rows, v_ned, meta)


@pytest.fixture(scope="session")
def turn() -> Turn:
    return coordinated_turn()


@pytest.fixture(scope="session")
def make_turn():
    return coordinated_turn


def _free_port(kind=socket.SOCK_DGRAM) -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def free_port():
    """``free_port()`` a free UDP port, ``free_port(socket.SOCK_STREAM)`` a free TCP one."""
    return _free_port


# A ground station in another process: it binds udpin, asks for the parameter list on
# the first packet, stores raw datagrams while the stream lasts (so it never falls
# behind and drops), then decodes them with pymavlink and prints them as JSON.
GROUND_STATION = r"""
import json, os, select, socket, sys, time
os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil
port, timeout_s = int(sys.argv[1]), float(sys.argv[2])
gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255, source_component=190)
gcs.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
print("ready", flush=True)
datagrams, peer, ended_at, deadline = [], None, None, time.monotonic() + timeout_s
while time.monotonic() < deadline:
    if not select.select([gcs.port], [], [], 0.05)[0]:
        if ended_at is not None and time.monotonic() - ended_at > 0.3:
            break
        continue
    data, addr = gcs.port.recvfrom(65535)
    datagrams.append(data)
    if peer is None:
        peer = addr
        gcs.port.sendto(gcs.mav.param_request_list_encode(1, 1).pack(gcs.mav), addr)
    if b"end of run" in data:
        ended_at = time.monotonic()
out = []
for data in datagrams:
    for m in gcs.mav.parse_buffer(data) or []:
        fields = {k: v for k, v in m.to_dict().items() if k != "mavpackettype"}
        out.append({"msg": m.get_type(), "sys": m.get_srcSystem(), "comp": m.get_srcComponent(),
                    "v2": data[0] == 0xFD, **fields})
json.dump(out, sys.stdout)
"""


class GroundStation:
    """``with GroundStation(port) as gcs: ...`` then ``gcs.messages`` (dicts with "msg", the type)."""

    def __init__(self, port: int, timeout_s: float = 15.0):
        self.port, self.timeout_s, self.messages = port, timeout_s, []

    def __enter__(self):
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.proc = subprocess.Popen([sys.executable, "-c", GROUND_STATION, str(self.port), str(self.timeout_s)],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        line = self.proc.stdout.readline()
        if line.strip() != "ready":
            self.proc.kill()
            raise RuntimeError(f"ground station did not start: {line!r} {self.proc.stderr.read()}")
        return self

    def __exit__(self, *exc):
        out, err = self.proc.communicate(timeout=self.timeout_s + 5)
        if exc[0] is None:
            assert self.proc.returncode == 0, err
            self.messages = json.loads(out)
        return False

    def of(self, kind: str) -> list[dict]:
        return [m for m in self.messages if m["msg"] == kind]


@pytest.fixture(scope="session")
def ground_station():
    """``with ground_station(port) as gcs: ...`` streams to a pymavlink receiver in another process."""
    return GroundStation


# ---- reading a Rerun recording back, headless ----------------------------------
def times(batch, timeline: str = "sim_time") -> np.ndarray:
    """A timeline column: durations (int nanoseconds) as seconds, sequences as integers."""
    column = batch.column(timeline)
    if pa.types.is_duration(column.type):
        return np.asarray(column.cast(pa.int64())) / 1e9
    return np.asarray(column)


def flat(batch, name: str) -> list:
    """A component with one instance per row, as one value per row."""
    return [row[0] for row in batch.column(name).to_pylist()]


class Recording:
    """What an .rrd holds: temporal and static record batches by entity path, and the blueprint."""

    flat, times = staticmethod(flat), staticmethod(times)

    def __init__(self, path):
        reader = RrdReader(path)
        self.temporal, self.static = defaultdict(list), defaultdict(list)
        for chunk in reader.stream():
            (self.static if chunk.is_static else self.temporal)[chunk.entity_path].append(chunk.to_record_batch())
        self.recordings = reader.recordings()
        self.views, self.view_contents = [], []  # (kind, origin) of each view; each one's entity queries
        for bp in reader.blueprints():
            for chunk in reader.stream(store=bp):
                batch = chunk.to_record_batch()
                if "ViewBlueprint:space_origin" in batch.schema.names:
                    self.views.append((flat(batch, "ViewBlueprint:class_identifier")[0],
                                       flat(batch, "ViewBlueprint:space_origin")[0]))
                if "ViewContents:query" in batch.schema.names:
                    self.view_contents.append(batch.column("ViewContents:query").to_pylist()[0])

    def column(self, entity: str, name: str, timeline: str = "sim_time") -> tuple[np.ndarray, np.ndarray]:
        """(times, values) of a temporal component, in time order; durations in seconds."""
        batches = self.temporal[entity]
        t = np.concatenate([times(b, timeline) for b in batches])
        v = np.concatenate([np.array(b.column(name).to_pylist(), dtype=float) for b in batches])
        order = np.argsort(t, kind="stable")
        return t[order], v[order]

    def scalars(self, entity: str, timeline: str = "sim_time"):
        t, v = self.column(entity, "Scalars:scalars", timeline)
        return t, v.reshape(len(t), -1)


@pytest.fixture(scope="session")
def read_rrd():
    """``read_rrd(path)``: a :class:`Recording` of an .rrd file."""
    return Recording


def start_rerun_server(port: int, saved) -> subprocess.Popen:
    """`rerun --port P --save FILE`, a viewer's gRPC server, in a process group of its own (the
    `rerun` script starts the viewer binary as a child), once it listens.  It gets Rerun's own
    log filter, as a viewer a user starts would: flightfaux quiets Rerun's client in its own
    process, and the line this waits for is the server's INFO."""
    env = {**os.environ, "RUST_LOG": "info"}
    server = subprocess.Popen([str(Path(sys.executable).parent / "rerun"), "--port", str(port), "--save",
                               str(saved)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                              start_new_session=True, env=env)
    lines: queue.SimpleQueue = queue.SimpleQueue()
    threading.Thread(target=lambda: [lines.put(line) for line in server.stdout], daemon=True).start()
    deadline = time.monotonic() + 30  # it starts in about a second; 30 s on two busy cores
    while True:
        try:
            if "Listening for gRPC" in lines.get(timeout=max(0.0, deadline - time.monotonic())):
                return server
        except queue.Empty:
            os.killpg(server.pid, signal.SIGKILL)
            raise AssertionError("rerun did not start listening within 30 s") from None


@pytest.fixture
def rerun_server():
    """:func:`start_rerun_server`, for the tests that stream to a real viewer's server."""
    return start_rerun_server
