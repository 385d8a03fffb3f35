"""A full disk, for real: a 64 kB tmpfs filled by the flight's own telemetry.

The flight ends with one line naming the file and the rows it keeps, exit code 1, no
traceback; telemetry.csv holds whole rows only; nothing torn or empty is left beside it.
Needs root and a sandbox that lets it mount; skipped otherwise.
"""

import json
import os
import subprocess
import sys
import uuid

import numpy as np
import pytest

from flightfaux.apps.replay import read_telemetry
from flightfaux.telemetry.columns import FLIGHT_COLUMNS


@pytest.fixture
def small_disk(tmp_path):
    mount = tmp_path / f"disk-{uuid.uuid4().hex[:6]}"
    mount.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs needs root")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip()}")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False)


def _no_torn_or_empty_file(folder):
    for path in folder.iterdir():
        assert not path.name.endswith(".tmp") and not path.name.startswith(".figures")
        assert path.stat().st_size > 0, f"{path.name} is empty"


def test_a_full_disk_ends_the_flight_in_one_line_with_whole_rows(small_disk):
    out = small_disk / "run"
    r = subprocess.run([sys.executable, "-m", "flightfaux", "fly", "coordinated-turn",
                        "--duration", "120", "--out", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr
    lines = [line for line in r.stderr.splitlines() if "compiling" not in line]
    assert len(lines) == 1, r.stderr
    assert "telemetry.csv" in lines[0] and "No space left on device" in lines[0]
    assert "whole rows" in lines[0]
    data = (out / "telemetry.csv").read_bytes()
    assert data.endswith(b"\r\n")  # no row cut in half
    cols, rows = read_telemetry(out / "telemetry.csv")
    assert cols == FLIGHT_COLUMNS and rows.shape[0] > 0 and np.all(np.isfinite(rows))
    assert np.all(np.diff(rows[:, 0]) > 0)
    assert f"keeps {rows.shape[0]} whole rows, to t = {rows[-1, 0]:.2f} s" in lines[0]
    _no_torn_or_empty_file(out)
    summary = out / "summary.json"
    if summary.exists():  # written if the space the cut row freed holds it; whole if written
        s = json.loads(summary.read_text())
        assert s["completed"] is False and "No space left on device" in s["failure"]


def test_a_full_disk_in_process_is_a_file_error_after_every_sink_finished(small_disk):
    from flightfaux import scenarios
    from flightfaux.apps.flight import fly
    from flightfaux.sim.sink import FileError, Sink

    class Finished(Sink):
        done = False

        def finish(self):
            Finished.done = True

    s = scenarios.load("coordinated-turn").replace(flight={"duration_s": 120.0})
    with pytest.raises(FileError, match="telemetry.csv") as info:
        fly(s, small_disk / "run", sinks=[Finished()])
    assert "\n" not in str(info.value) and Finished.done
    _no_torn_or_empty_file(small_disk / "run")
