"""Missions flown in JSBSim against the issue's bounds, with the errors measured from the
telemetry's own positions (not the guidance's path error column, which is checked too).

Short versions of the shipped missions (60-70 s); the full ones are benchmarks/missions.py.
Bounds (the thesis aircraft at 40 m/s, 1000 m, once a path is captured: an orbit after half
a turn, a line 200 m after it is joined): in uniform air with a 10 m/s steady wind, orbit
radial error max <= 10 m and rms <= 5 m, line cross-track max <= 10 m, every waypoint
reached in order; in light turbulence, orbit rms <= 10 m, line rms <= 10 m and max <= 30 m.
"""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg

from flightfaux import scenarios
from flightfaux.apps.flight import fly
from flightfaux.apps.replay import read_telemetry
from flightfaux.autopilot import dual_loop
from flightfaux.autopilot.dual_loop import Weights
from flightfaux.models.tactical_uav.parameters import TacticalUAV, isa_density_kgpm3
from flightfaux.telemetry.flight_figures import path_points

ORBIT = dict(center=(300.0, 0.0), radius=250.0)


def mission(duration_s, legs, atmosphere="", controller="sdre"):
    text = (f"[flight]\nduration_s = {duration_s}\nairspeed_mps = 40\naltitude_m = 1000\n"
            f"{legs}[atmosphere]\n{atmosphere}\n[controller]\nkind = '{controller}'\n")
    return scenarios.parse(text, "mission.toml")


def orbit(duration_s=70, atmosphere="wind_east_mps = 10", controller="sdre"):
    (n, e), R = ORBIT["center"], ORBIT["radius"]
    return mission(duration_s, f"[[legs]]\nkind = 'orbit'\ncenter_north_m = {n}\ncenter_east_m = "
                               f"{e}\nradius_m = {R}\n", atmosphere, controller)


CORNER = ((1000.0, 0.0), (1000.0, 1000.0))


def corner(atmosphere="wind_east_mps = 10", controller="sdre"):
    legs = "".join(f"[[legs]]\nkind = 'waypoint'\nnorth_m = {n}\neast_m = {e}\n"
                   for n, e in CORNER)
    return mission(60, legs, atmosphere, controller)


def rows_of(path):
    cols, rows = read_telemetry(path / "telemetry.csv")
    return {c: rows[:, i] for i, c in enumerate(cols)}


def captured(t, leg_summary):
    return (t >= leg_summary["captured_s"]) & (t < leg_summary["end_s"])


def radial_error(t, rows, leg):
    (n, e), R = ORBIT["center"], ORBIT["radius"]
    on = captured(t, leg)
    return np.hypot(rows["north_m"][on] - n, rows["east_m"][on] - e) - R, on


def cross_track(rows, on, a, b):
    """Signed distance from the line a -> b (positive to its right), metres."""
    course = math.atan2(b[1] - a[1], b[0] - a[0])
    return (-(rows["north_m"][on] - a[0]) * math.sin(course)
            + (rows["east_m"][on] - a[1]) * math.cos(course))


def test_an_orbit_in_a_10_mps_crosswind_holds_its_circle_over_the_ground(tmp_path):
    s = fly(orbit(), tmp_path)
    assert s["completed"], s["failure"]
    leg = s["legs"][0]
    rows = rows_of(tmp_path)
    err, on = radial_error(rows["t_s"], rows, leg)
    assert on.sum() >= 20 * 20  # at least 20 s of captured flight at 20 Hz
    assert np.max(np.abs(err)) <= 10.0 and np.sqrt(np.mean(err ** 2)) <= 5.0
    # The guidance's own column is the same distance (20 Hz rows; the CSV keeps 12 digits).
    assert np.allclose(rows["path_error_m"][on], err, atol=1e-6)
    assert leg["path_error_m_max"] <= 10.0 and leg["path_error_m_rms"] <= 5.0
    # Held over the ground, not through the air: the drift of 10 m/s over the flight would
    # carry an air-relative circle 100s of metres downwind.
    assert np.all(np.abs(rows["east_m"][on] - ORBIT["center"][1]) <= ORBIT["radius"] + 10.0)


def test_waypoint_lines_in_a_crosswind_are_held_and_every_point_reached_in_order(tmp_path):
    s = fly(corner(), tmp_path)
    assert s["completed"], s["failure"]
    assert [leg["reached"] for leg in s["legs"]] == [True, True]
    assert s["legs"][0]["end_s"] <= s["legs"][1]["start_s"]
    rows = rows_of(tmp_path)
    t = rows["t_s"]
    for leg, a, b in zip(s["legs"], ((0.0, 0.0), CORNER[0]), CORNER):
        on = captured(t, leg)
        assert on.sum() >= 4 * 20  # 4 s or more of each line captured
        xt = cross_track(rows, on, a, b)
        assert np.max(np.abs(xt)) <= 10.0
        assert np.allclose(rows["path_error_m"][on], xt, atol=1e-6)
    # The line is held by crabbing into the wind: heading and course differ by asin(W / V)
    # on the first line (10 m/s across 40 m/s: 14.5 deg), within the turbulence-free wobble.
    on = captured(t, s["legs"][0])
    crab = np.degrees(rows["course_rad"][on] - rows["psi_rad"][on])
    assert np.median(crab) == pytest.approx(math.degrees(math.asin(10 / 40)), abs=0.5)


def test_in_light_turbulence_orbits_and_lines_stay_within_their_bounds(tmp_path):
    s = fly(orbit(atmosphere="kind = 'turbulent'\nseverity = 'light'\nseed = 1"), tmp_path / "o")
    assert s["completed"], s["failure"]
    rows = rows_of(tmp_path / "o")
    err, _ = radial_error(rows["t_s"], rows, s["legs"][0])
    assert np.sqrt(np.mean(err ** 2)) <= 10.0
    s = fly(corner(atmosphere="kind = 'turbulent'\nseverity = 'light'\nseed = 1"), tmp_path / "l")
    assert s["completed"], s["failure"]
    rows = rows_of(tmp_path / "l")
    for leg, a, b in zip(s["legs"], ((0.0, 0.0), CORNER[0]), CORNER):
        xt = cross_track(rows, captured(rows["t_s"], leg), a, b)
        assert np.sqrt(np.mean(xt ** 2)) <= 10.0 and np.max(np.abs(xt)) <= 30.0
    # The turbulence is there (total wind rms of a light Milspec field at 1000 m: ~1 m/s).
    assert np.std(rows["wind_north_mps"]) > 0.3


@pytest.mark.parametrize("controller", ["fpre", "lqr"])
def test_every_controller_flies_a_racetrack_turn(controller, tmp_path):
    legs = ("[[legs]]\nkind = 'straight'\nduration_s = 5\n"
            "[[legs]]\nkind = 'turn'\nradius_m = 250\ndirection = 'right'\nangle_deg = 180\n"
            "[[legs]]\nkind = 'straight'\n")
    s = fly(mission(45, legs, "wind_east_mps = 10", controller), tmp_path)
    assert s["completed"], s["failure"]
    turn = s["legs"][1]
    assert turn["end_s"] is not None and turn["path_error_m_max"] <= 15.0  # FPRE's 7.5 m x 2


def test_lqr_holds_the_gains_of_the_initial_trim_for_the_whole_flight(tmp_path):
    s = fly(corner(controller="lqr"), tmp_path)
    assert s["completed"], s["failure"]
    rows = rows_of(tmp_path)
    K_in = rows["K_in_norm"]
    assert np.all(K_in == K_in[0]) and np.all(rows["K_out_norm"] == rows["K_out_norm"][0])
    # The gain is the CARE's at the first state (independent solver): K = -R2^-1 B^T P.
    x0 = np.array([rows[c][0] for c in ("u_mps", "v_mps", "w_mps", "p_radps", "q_radps",
                                        "r_radps")])
    model = dual_loop.inner_model(TacticalUAV(), isa_density_kgpm3(1000.0))
    A, B = model.A(x0), model.B(x0)
    w = Weights()
    R1, R2 = np.diag(w.R1_in), np.diag(w.R2_in)
    P = scipy.linalg.solve_continuous_are(A, B, R1, R2)
    K = np.linalg.solve(R2, B.T @ P)
    # The telemetry row's x0 is the first observation, which the gains were solved at; the
    # CSV's 12 significant digits of x0 bound the agreement well below 1e-6.
    assert K_in[0] == pytest.approx(np.linalg.norm(K), rel=1e-6)
    # SDRE re-solves on the same mission: its gain moves through the corner.
    sdre = fly(corner(), tmp_path / "sdre")
    assert sdre["completed"]
    assert np.ptp(rows_of(tmp_path / "sdre")["K_in_norm"]) > 1e-3 * K_in[0]


def test_a_mission_flies_the_same_bits_twice_and_plain_steps_agree(tmp_path):
    s = corner()
    fly(s, tmp_path / "a")
    fly(s, tmp_path / "b")
    assert (tmp_path / "a" / "telemetry.csv").read_bytes() == \
        (tmp_path / "b" / "telemetry.csv").read_bytes()
    short = s.replace(flight={"duration_s": 8.0})
    fly(short, tmp_path / "c")
    fly(short, tmp_path / "d", compiled=False)
    c, d = rows_of(tmp_path / "c"), rows_of(tmp_path / "d")
    # The same kernels called from Python: agreement to round-off of the printed digits.
    for name in ("north_m", "east_m", "h_m", "phi_cmd_rad", "psi_cmd_rad", "path_error_m"):
        assert np.allclose(c[name], d[name], rtol=1e-9, atol=1e-9), name


def test_the_summary_draws_each_legs_path_and_the_cli_reports_each_leg(tmp_path):
    r = subprocess.run([sys.executable, "-m", "flightfaux", "fly", "racetrack", "--duration",
                        "60", "--out", str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "leg 1 straight: 0.0-30.0 s" in r.stdout and "leg 2 turn: 30.0-" in r.stdout
    s = json.loads((tmp_path / "summary.json").read_text())
    north, east = path_points(s["legs"][1]["path"])
    arc = s["legs"][1]["path"]["arc"]
    assert np.allclose(np.hypot(north - arc["centre_m"][0], east - arc["centre_m"][1]), 250.0)
    line = s["legs"][0]["path"]["line"]
    # From where the aircraft starts (JSBSim's latitude gives it back to 1e-9 m) along the
    # flight's heading.
    assert np.allclose(line["from_m"], [0.0, 0.0], atol=1e-6) and line["course_rad"] == 0.0
    assert (tmp_path / "xy_track.png").stat().st_size > 10_000
