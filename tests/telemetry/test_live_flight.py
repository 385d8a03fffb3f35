"""A real JSBSim flight streamed by `flightfaux fly` to a pymavlink ground station in another
process and recorded to Rerun: what arrives equals telemetry.csv."""

import subprocess
import sys

import numpy as np
import pytest

from flightfaux.apps.replay import read_telemetry

F32_EPS = np.finfo(np.float32).eps


@pytest.fixture(scope="module")
def flight(tmp_path_factory, ground_station, free_port):
    out = tmp_path_factory.mktemp("live")
    port = free_port()
    with ground_station(port, timeout_s=30.0) as gcs:
        r = subprocess.run([sys.executable, "-m", "flightfaux", "fly", "coordinated-turn",
                            "--duration", "14", "--no-figures", "--out", str(out),
                            "--mavlink", f"udpout:127.0.0.1:{port}", "--rerun", str(out / "run.rrd")],
                           capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    cols, rows = read_telemetry(out / "telemetry.csv")
    return out, gcs, cols, rows


def test_attitude_and_position_arrive_as_flown(flight):
    out, gcs, cols, rows = flight
    t = rows[:, cols.index("t_s")]
    att = gcs.of("ATTITUDE")
    assert len(att) >= 130  # 10 Hz of 14 s of sim time
    idx = np.searchsorted(t, [m["time_boot_ms"] / 1000.0 - 1e-6 for m in att])
    roll = np.array([m["roll"] for m in att])
    want = rows[idx, cols.index("phi_rad")]
    assert np.all(np.abs(roll - want) <= np.abs(want) * F32_EPS / 2 + 1e-12)  # float32 rounding
    assert np.degrees(roll).max() > 25  # the turn begins at 10 s and shows up at the station
    gpi = gcs.of("GLOBAL_POSITION_INT")
    idx = np.searchsorted(t, [m["time_boot_ms"] / 1000.0 - 1e-6 for m in gpi])
    lat = np.array([m["lat"] for m in gpi]) / 1e7
    alt = np.array([m["alt"] for m in gpi]) / 1e3
    assert np.all(np.abs(lat - rows[idx, cols.index("lat_deg")]) <= 1e-7)  # degE7 encoding
    assert np.all(np.abs(alt - rows[idx, cols.index("h_m")]) <= 1e-3)      # mm encoding
    assert any("turn entry" in m["text"] for m in gcs.of("STATUSTEXT"))
    assert {m["sys"] for m in gcs.messages} == {1} and {m["comp"] for m in gcs.messages} == {1}


def test_the_recording_holds_the_flight(flight, read_rrd):
    out, _, cols, rows = flight
    rec = read_rrd(out / "run.rrd")
    t, h = rec.scalars("/plots/altitude/actual")
    assert len(t) == rows.shape[0]
    assert np.allclose(h[:, 0], rows[:, cols.index("h_m")], rtol=1e-9)
    t, phi = rec.scalars("/plots/phi/actual")
    assert np.allclose(phi[:, 0], np.degrees(rows[:, cols.index("phi_rad")]), rtol=1e-9, atol=1e-9)
    assert "/world/aircraft" in rec.temporal and "/world/track" in rec.temporal
    assert any(kind == "3D" for kind, _ in rec.views)
