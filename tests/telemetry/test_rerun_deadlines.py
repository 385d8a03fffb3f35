"""Every wait of the Rerun sink has a deadline (issue 14).

A viewer URL whose listener accepts and never answers (a hung or suspended viewer) used
to block the end of the run for as long as the peer lived, with Ctrl-C ignored: now the
peer is dropped with one line and the flight and its files complete.  ``--rerun spawn``
with no display says so in one line at once, and finds the viewer beside the Python that
runs flightfaux when its folder is not on PATH.
"""

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from flightfaux.apps.replay import read_telemetry


@pytest.fixture
def silent_viewer():
    """A TCP listener that accepts every connection and never reads nor answers: its URL."""
    server = socket.socket()
    server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    server.bind(("127.0.0.1", 0))
    server.listen(16)
    held, stop = [], threading.Event()

    def accept():
        server.settimeout(0.2)
        while not stop.is_set():
            try:
                held.append(server.accept()[0])
            except OSError:
                pass

    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    yield f"rerun+http://127.0.0.1:{server.getsockname()[1]}/proxy"
    stop.set()
    thread.join()
    for conn in held:
        conn.close()
    server.close()


def _fly(out, target, **kw):
    return subprocess.Popen([sys.executable, "-m", "flightfaux", "fly", "coordinated-turn",
                             "--duration", "12", "--no-figures", "--out", str(out),
                             "--rerun", target], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, **kw)


def _rerun_lines(stderr):
    return [line for line in stderr.splitlines() if line.startswith("Rerun:")]


def test_a_viewer_that_never_answers_is_dropped_and_the_flight_completes(tmp_path, silent_viewer):
    proc = _fly(tmp_path / "run", silent_viewer)
    try:
        stdout, stderr = proc.communicate(timeout=240)  # a first compile included
    finally:
        proc.kill()
    assert proc.returncode == 0, stderr
    assert "Traceback" not in stderr
    lines = _rerun_lines(stderr)
    assert len(lines) == 1 and silent_viewer in lines[0] and "dropped" in lines[0]
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["completed"] is True
    assert read_telemetry(tmp_path / "run" / "telemetry.csv")[1].shape[0] == 240


def test_ctrl_c_while_waiting_for_a_silent_viewer_ends_the_wait_at_once(tmp_path, silent_viewer):
    out = tmp_path / "run"
    proc = _fly(out, silent_viewer)
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline:  # the flight is flown: the end waits for the viewer
            csv = out / "telemetry.csv"
            if csv.exists() and csv.read_text().count("\n") == 241:
                break
            time.sleep(0.05)
        time.sleep(0.5)
        proc.send_signal(signal.SIGINT)
        sent = time.monotonic()
        stdout, stderr = proc.communicate(timeout=60)
        waited = time.monotonic() - sent
    finally:
        proc.kill()
    assert waited < 5.0, stderr  # not the 10 s of the deadline, nor for ever
    assert proc.returncode == 130 and "Traceback" not in stderr
    assert "flightfaux: interrupted" in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] is True  # the flight was over: its files are whole


def test_spawn_with_no_display_fails_at_once_in_one_line(monkeypatch):
    from flightfaux.telemetry.rerun_sink import RerunSink

    for name in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    sink = RerunSink("spawn")
    started = time.monotonic()
    with pytest.raises(ConnectionError) as info:
        sink.open({"columns": ("t_s", "north_m", "east_m", "h_m", "phi_rad", "theta_rad",
                               "psi_rad")})
    assert time.monotonic() - started < 5.0
    message = str(info.value)
    assert "no display" in message and "\n" not in message and ".rrd" in message


def test_the_viewer_beside_this_python_is_found_without_path(monkeypatch):
    from flightfaux.telemetry import rerun_sink

    beside = Path(sys.executable).parent / "rerun"
    if not beside.is_file():
        pytest.skip("no rerun executable beside this Python")
    monkeypatch.setenv("PATH", "/nonexistent")
    assert rerun_sink.viewer_executable() == str(beside)
    # the venv's folder is first even when PATH has another viewer
    monkeypatch.setenv("PATH", os.pathsep.join(["/usr/bin", str(beside.parent)]))
    assert rerun_sink.viewer_executable() == str(beside)
