"""Short flights in JSBSim with each controller, against the issue's bounds.

Each flight is 30 s of sim time (the turn starts at 2 s, metrics from 15 s):
about 4-8 s of wall time each.  The full 120 s flights are in benchmarks/.
"""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from flightfaux import scenarios
from flightfaux.apps.flight import fly
from flightfaux.apps.replay import read_telemetry
from flightfaux.scenarios.maneuvers.coordinated_turn import fit_circle_radius_m
from flightfaux.telemetry.columns import FLIGHT_COLUMNS
from flightfaux.telemetry.flight_figures import write_flight_figures


def short(name, controller, **atmosphere):
    return scenarios.load(name).replace(flight={"duration_s": 30.0, "settle_s": 15.0},
                                        maneuver={"start_s": 2.0},
                                        controller={"kind": controller}, atmosphere=atmosphere)


@pytest.mark.parametrize("controller", ["sdre", "fpre"])
def test_uniform_air_meets_the_bounds(controller, tmp_path):
    s = fly(short("coordinated-turn", controller), tmp_path)
    assert s["completed"], s["failure"]
    assert s["altitude_error_max_m"] <= 5.0
    assert s["sideslip_max_deg"] <= 2.0
    assert s["bank_error_rms_deg"] <= 2.0
    assert abs(s["turn_radius_m"] - 200.0) <= 0.10 * 200.0
    assert s["saturation_fraction"] == 0.0
    cols, rows = read_telemetry(tmp_path / "telemetry.csv")
    assert cols == FLIGHT_COLUMNS
    # 20 Hz telemetry over 30 s; surfaces and thrust inside their limits.
    assert rows.shape[0] == 600
    lim = math.radians(25.0)
    assert np.abs(rows[:, cols.index("aileron_rad"):cols.index("rudder_rad") + 1]).max() <= lim
    assert 0 <= rows[:, cols.index("thrust_n")].min() and rows[:, cols.index("thrust_n")].max() <= 350
    assert json.loads((tmp_path / "summary.json").read_text())["completed"] is True
    files = write_flight_figures(rows, tmp_path, controller)
    assert len(files) == 8
    assert all((tmp_path / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for f in files)


@pytest.mark.parametrize("controller", ["sdre", "fpre"])
def test_light_turbulence_meets_the_bounds(controller, tmp_path):
    s = fly(short("coordinated-turn-turbulent", controller), tmp_path)
    assert s["completed"], s["failure"]
    assert s["altitude_error_max_m"] <= 15.0
    assert s["altitude_error_rms_m"] <= 5.0
    assert s["sideslip_max_deg"] <= 6.0
    assert abs(s["turn_radius_m"] - 200.0) <= 0.20 * 200.0
    _, rows = read_telemetry(tmp_path / "telemetry.csv")
    wind = rows[:, FLIGHT_COLUMNS.index("wind_north_mps")]
    assert np.std(wind) > 0.3  # the turbulence is really there


def test_same_seed_same_telemetry_other_seed_other_telemetry(tmp_path):
    runs = {}
    for label, seed in (("a", 7), ("b", 7), ("c", 8)):
        s = short("coordinated-turn-turbulent", "sdre", seed=seed).replace(
            flight={"duration_s": 8.0, "settle_s": 4.0})
        fly(s, tmp_path / label)
        runs[label] = (tmp_path / label / "telemetry.csv").read_text()
    assert runs["a"] == runs["b"]
    assert runs["a"] != runs["c"]


def test_circle_fit_recovers_a_radius():
    th = np.linspace(0, 5, 200)
    assert fit_circle_radius_m(300 * np.cos(th) + 10, 300 * np.sin(th) - 4) == pytest.approx(300)


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "flightfaux", *args], capture_output=True,
                          text=True, timeout=60)


@pytest.mark.parametrize("body,needle", [
    ("[flight]\nairspeed_mps = 10\n", "airspeed_mps"),
    ("[flight]\nairspeed_mps = 90\n", "airspeed_mps"),
    ("[maneuver]\nradius_m = 0\n", "radius_m"),
    ("[maneuver]\nradius_m = 100\n[flight]\nairspeed_mps = 60\n", "bank"),
    ("[flight]\nwingspan = 3\n", "wingspan"),
    ("[flight]\nduration_s = \"long\"\n", "duration_s"),
    ("[atmosphere]\nseverity = \"extreme\"\n", "severity"),
])
def test_bad_scenarios_are_refused_in_one_line(tmp_path, body, needle):
    path = tmp_path / "bad.toml"
    path.write_text(body)
    r = run_cli("fly", str(path), "--out", str(tmp_path / "out"))
    assert r.returncode == 2
    assert needle in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists()


def test_unknown_scenario_and_bad_option_exit_2():
    for args in (["fly", "no-such-scenario"], ["fly", "coordinated-turn", "--controller", "pid"]):
        r = run_cli(*args)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_thesis_weights_depart_and_what_was_flown_is_kept(tmp_path):
    # docs/decisions.md: the thesis's weights put the closed-loop poles far beyond what a
    # 120 Hz loop realises; the flight ends early, and its files are still complete.
    from flightfaux.autopilot.dual_loop import THESIS_WEIGHTS

    s = fly(short("coordinated-turn", "sdre"), tmp_path, weights=THESIS_WEIGHTS)
    assert not s["completed"]
    assert any(w in s["failure"] for w in ("departed", "stalled", "crashed", "Riccati"))
    assert s["flown_s"] < 30.0
    _, rows = read_telemetry(tmp_path / "telemetry.csv")
    assert rows.shape[0] >= 1 and np.all(np.isfinite(rows))
    assert rows[-1, FLIGHT_COLUMNS.index("t_s")] <= s["flown_s"]
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert saved["completed"] is False and saved["failure"] == s["failure"]


def test_a_heading_beyond_180_deg_flies_as_its_equivalent():
    # 250 deg and -110 deg are one heading: the plant's unwrapped heading must start where
    # the commands start, or the autopilot sees a whole turn of heading error and departs.
    a, b = (fly(short("coordinated-turn", "sdre").replace(flight={"heading_deg": h}))
            for h in (250.0, -110.0))
    assert a["completed"], a["failure"]
    # The two start headings differ by rounding only (radians(250) - 2 pi vs radians(-110)).
    for key in ("altitude_error_max_m", "bank_error_rms_deg", "turn_radius_m"):
        assert a[key] == pytest.approx(b[key], rel=1e-6)


def test_a_sustained_downdraft_costs_altitude_not_airspeed(tmp_path):
    # 12 m/s down for a whole minute: more than the 7 m/s the UAV can climb on full thrust at
    # 40 m/s ((350 N - 160 N drag) x 40 m/s / (105 kg g)).  Holding the altitude would need
    # a pitch-up that trades the airspeed away: the thesis's loops stalled at 21.8 s.  With
    # the airspeed first (dual_loop.outer_inputs) the aircraft sinks and keeps flying.
    s = scenarios.parse("[flight]\nduration_s = 60\n[maneuver]\nkind = 'coordinated-turn'\n"
                        "start_s = 5\n[atmosphere]\nwind_down_mps = 12\n", "downdraft.toml")
    summary = fly(s, tmp_path)
    assert summary["completed"], summary["failure"]
    cols, rows = read_telemetry(tmp_path / "telemetry.csv")
    c = {name: rows[:, i] for i, name in enumerate(cols)}
    # The airspeed never falls below 1.4 stall speeds (where the climb is given up entirely).
    assert c["airspeed_mps"].min() >= 1.4 * 18.0
    # It gives the altitude up at less than the downdraft's rate (it climbs what it can).
    sink_mps = (c["h_m"][0] - c["h_m"][-1]) / c["t_s"][-1]
    assert 0.0 < sink_mps < 12.0 - 5.0
