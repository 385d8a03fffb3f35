"""Streaming a flight to a live viewer: a real Rerun gRPC server takes it while it flies, and
one that is missing, or killed mid-flight, neither stalls nor fails the flight (one line)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from flightfaux.apps.replay import read_telemetry

DURATION_S = 12  # flown in real time (--realtime): long enough to kill the viewer in the middle


def _fly(out, target, udp_port):
    """`flightfaux fly` paced to the wall clock (a MAVLink stream to a port nobody reads paces it)."""
    return subprocess.Popen([sys.executable, "-m", "flightfaux", "fly", "coordinated-turn", "--duration",
                             str(DURATION_S), "--no-figures", "--out", str(out), "--mavlink",
                             f"udpout:127.0.0.1:{udp_port}", "--realtime", "--rerun", target],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.fixture
def viewer(free_port, tmp_path, rerun_server):
    """`rerun --port P --save FILE`, a viewer's gRPC server, in a process group of its own (the
    `rerun` script starts the viewer binary as a child): (url, saved file, process)."""
    port = free_port(socket.SOCK_STREAM)
    saved = tmp_path / "viewer.rrd"
    server = rerun_server(port, saved)
    yield f"rerun+http://127.0.0.1:{port}/proxy", saved, server
    if server.poll() is None:
        os.killpg(server.pid, signal.SIGKILL)
    server.wait(30)


def _rows_flown(out) -> int:
    path = out / "telemetry.csv"
    return max(0, len(path.read_text().splitlines()) - 1) if path.is_file() else 0


def test_a_viewer_killed_mid_flight_is_dropped_in_one_line(viewer, free_port, tmp_path):
    url, _, server = viewer
    out = tmp_path / "fly"
    flight = _fly(out, url, free_port())
    try:
        deadline = time.monotonic() + 180  # the first flight of a fresh tree compiles its step
        while _rows_flown(out) < 60:  # 3 s of flight (20 rows a second) have reached the viewer
            assert flight.poll() is None and time.monotonic() < deadline, flight.stderr.read() if flight.poll() else ""
            time.sleep(0.1)
        os.killpg(server.pid, signal.SIGKILL)  # the viewer vanishes: no goodbye on its socket
        stdout, stderr = flight.communicate(timeout=120)  # a stalled flight fails here
    finally:
        if flight.poll() is None:
            flight.kill()
    assert flight.returncode == 0, stderr
    assert "completed" in stdout
    ours = [line for line in stderr.splitlines() if line.startswith("Rerun:")]
    assert len(ours) == 1 and url in ours[0] and "has closed" in ours[0], stderr
    assert "Traceback" not in stderr
    _, rows = read_telemetry(out / "telemetry.csv")
    assert len(rows) == DURATION_S * 20  # every row of the flight, after the viewer went


def test_a_viewer_streamed_to_while_flying_gets_the_flight(viewer, free_port, tmp_path, read_rrd):
    url, saved, server = viewer
    out = tmp_path / "fly"
    flight = _fly(out, url, free_port())
    stdout, stderr = flight.communicate(timeout=180)
    assert flight.returncode == 0, stderr
    assert not [line for line in stderr.splitlines() if line.startswith("Rerun:")], stderr
    os.killpg(server.pid, signal.SIGINT)  # its Ctrl-C writes the saved file out
    server.wait(60)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a streamed file has no footer
        rec = read_rrd(saved)
    cols, rows = read_telemetry(out / "telemetry.csv")
    t, thrust = rec.scalars("/plots/thrust")
    assert len(t) == len(rows)
    assert np.allclose(thrust[:, 0], rows[:, cols.index("thrust_n")], rtol=1e-11)  # the CSV keeps 12 digits
    assert any(kind == "Map" for kind, _ in rec.views) and "/world/aircraft/model" in rec.static


def test_no_viewer_at_the_url_is_one_line_and_the_flight_flies(free_port, tmp_path):
    url = f"rerun+http://127.0.0.1:{free_port(socket.SOCK_STREAM)}/proxy"
    r = subprocess.run([sys.executable, "-m", "flightfaux", "fly", "coordinated-turn", "--duration", "11",
                        "--no-figures", "--out", str(tmp_path), "--rerun", url],
                       capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stderr
    lines = [line for line in r.stderr.splitlines() if url in line]
    assert len(lines) == 1 and "no Rerun viewer" in lines[0]
    assert len(read_telemetry(tmp_path / "telemetry.csv")[1]) == 11 * 20
