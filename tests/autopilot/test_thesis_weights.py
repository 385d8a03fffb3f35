"""The thesis's weights (7.46)-(7.49) in the dual loop, and the control rate and weight set of
a scenario: what Chapter 7's claims in flightfaux/apps/thesis_flights.py rest on."""

import math
import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg

from flightfaux import scenarios
from flightfaux.apps import thesis_flights
from flightfaux.apps.flight import fly
from flightfaux.apps.replay import read_telemetry
from flightfaux.autopilot import dual_loop
from flightfaux.models.tactical_uav import sdc
from flightfaux.models.tactical_uav.parameters import TacticalUAV, isa_density_kgpm3
from flightfaux.models.tactical_uav.trim import level_turn_trim
from flightfaux.scenarios import ScenarioError, metrics

# (7.46)-(7.49) as printed; weights = "thesis" flies a reading (test_thesis_weights_reading.py).
THESIS, FLIGHTFAUX = dual_loop.THESIS_WEIGHTS, dual_loop.WEIGHT_SETS["flightfaux"]


def scipy_poles(A, B, R1, R2):
    """A - B K with K from scipy's CARE solver: independent of flightfaux's."""
    P = scipy.linalg.solve_continuous_are(A, B, np.diag(R1), np.diag(R2))
    return np.linalg.eigvals(A - B @ np.linalg.solve(np.diag(R2), B.T @ P))


def test_the_thesis_weights_make_the_dual_loop_unstable_at_trim(tmp_path):
    params, rho = TacticalUAV(), isa_density_kgpm3(1000.0)
    trim = level_turn_trim(params, 40.0, 0.0, rho)
    A_in, B_in = sdc.inner_sdc(sdc.sdc_constants(params, rho), trim.x_in)
    inner = scipy_poles(A_in, B_in, THESIS.R1_in, THESIS.R2_in)
    A_out, B_out, _ = dual_loop.outer_matrices(np.array([0.0, trim.theta_rad, 0.0, 1000.0]),
                                               trim.x_in[:1], np.zeros(0))
    outer = scipy_poles(A_out, B_out, THESIS.R1_out, THESIS.R2_out)
    # Each loop alone is stable, but the outer loop is three orders of magnitude faster than
    # the inner loop's slow (roll, yaw) poles: a cascade needs the inner loop the faster.
    assert inner.real.max() < 0 and outer.real.max() < 0
    assert np.abs(outer).max() > 4e3 and np.abs(inner).max() > 1.5e3
    assert np.sort(np.abs(inner))[2] < 10.0 < 1e3 < np.sort(np.abs(outer))[1]
    # The same poles from flightfaux's CARE (relative 1e-9: two backward-stable solvers on a
    # problem whose poles span 1e0-1e3; their conditioning allows far less agreement than
    # that only for the smallest, which 1e-9 of the largest still covers).
    mine = thesis_flights.loop_poles(THESIS)
    for ours, theirs in ((mine["inner"], inner), (mine["outer"], outer)):
        np.testing.assert_allclose(np.sort_complex(ours), np.sort_complex(theirs),
                                   atol=1e-9 * np.abs(theirs).max())
    # The dual loop as flown, linearised about that trim on the equations of motion: the
    # thesis's weights give it an eigenvalue in the right half plane (near +308 rad/s, so far
    # from zero that the differences' error, ~1e-4 rad/s, cannot move it across); flightfaux's
    # weights leave every eigenvalue in the left half plane.
    assert thesis_flights.cascade_eigenvalues(THESIS).real.max() > 100.0
    assert thesis_flights.cascade_eigenvalues(FLIGHTFAUX).real.max() < -0.01
    # And so the flight departs where the sampling realises the continuous design (6 kHz:
    # |lambda| dt = 0.75 at the fastest pole), as at 120 Hz (tests/apps/test_flight.py).
    s = thesis_flights.scenario("uniform", "sdre", "thesis").replace(
        flight={"duration_s": 8.0}, maneuver={"start_s": 2.0})
    assert s.control_hz == 6000.0
    summary = fly(s, tmp_path, weights=THESIS)
    assert not summary["completed"] and "departed" in summary["failure"]
    # Before it departs every input has hit its limits (the percentage of steps flown).
    sat = summary["saturation_percent"]
    assert all(sat[name]["at_min"] > 1.0 and sat[name]["at_max"] > 1.0 for name in sat)


def test_light_turbulence_exceeds_the_thesis_wind(tmp_path):
    # Fig. 7.7's components stay within -3 to 2 m/s over 120 s; JSBSim's light turbulence at
    # 1000 m passes +-3 m/s within 40 s (seed 1, the shipped scenario's).
    s = scenarios.load("coordinated-turn-turbulent").replace(flight={"duration_s": 40.0})
    fly(s, tmp_path)
    cols, rows = read_telemetry(tmp_path / "telemetry.csv")
    wind = rows[:, [cols.index(f"wind_{a}_mps") for a in ("north", "east", "down")]]
    assert np.abs(wind).max() > 3.0


def test_saturation_per_input_counts_every_step_at_a_limit(tmp_path):
    # Telemetry at the control rate has every step: the per-input count must be the rows at
    # each limit, counted here independently.  The printed thesis weights saturate everything.
    s = thesis_flights.scenario("uniform", "fpre", "thesis").replace(
        flight={"duration_s": 1.0, "telemetry_hz": 6000.0}, maneuver={"start_s": 0.5})
    summary = fly(s, tmp_path, weights=THESIS)
    cols, rows = read_telemetry(tmp_path / "telemetry.csv")
    lo, hi = dual_loop.limits(TacticalUAV(), "thesis").controls_min, \
        dual_loop.limits(TacticalUAV(), "thesis").controls_max
    assert hi[3] == 150.0
    for i, name in enumerate(("aileron_rad", "elevator_rad", "rudder_rad", "thrust_n")):
        col = rows[:, cols.index(name)]
        # Thrust is read back from JSBSim through lbf, off its limit by rounding: "at a limit"
        # is within AT_LIMIT of the limits' span (1.5e-7 N for thrust).
        tol = metrics.AT_LIMIT * (hi[i] - lo[i])
        at_min, at_max = col <= lo[i] + tol, col >= hi[i] - tol
        assert summary["saturation_percent"][name]["at_min"] == pytest.approx(
            100 * at_min.mean(), abs=1e-9)
        assert summary["saturation_percent"][name]["at_max"] == pytest.approx(
            100 * at_max.mean(), abs=1e-9)
        assert col.min() >= lo[i] - tol and col.max() <= hi[i] + tol


def controller(**keys):
    return scenarios.load("coordinated-turn").replace(controller=keys)


def test_the_control_rate_follows_the_weights_unless_given():
    assert controller().control_hz == 120.0
    assert controller(weights="thesis").control_hz == 6000.0
    assert controller(weights="thesis", control_hz=2400.0).control_hz == 2400.0
    s = controller(weights="thesis", control_hz=2400.0).replace(flight={"duration_s": 12.0})
    assert s.steps == 28800
    # A gain update every step stays every step when the command line changes the rate, so
    # the shipped file's gain_update_hz = 120 does not refuse FPRE at the thesis's rate.
    fpre = scenarios.load("coordinated-turn").with_overrides(controller="fpre", weights="thesis")
    assert fpre.controller.update_hz == fpre.control_hz == 6000.0
    sdre = scenarios.load("coordinated-turn").with_overrides(control_hz=600.0)
    assert sdre.controller.update_hz == 600.0
    held = controller(gain_update_hz=2.0).with_overrides(control_hz=600.0)
    assert held.controller.update_hz == 2.0


@pytest.mark.parametrize("keys, words", [
    ({"weights": "bryson"}, "[controller] weights = 'bryson'; choose one of flightfaux, thesis, thesis-printed"),
    ({"control_hz": 0.5}, "[controller] control_hz = 0.5 is outside 1-20000 Hz"),
    ({"control_hz": 50000.0}, "is outside 1-20000 Hz"),
    ({"control_hz": 1000.0, "gain_update_hz": 300.0},
     "gain_update_hz = 300 is not an update every whole number of 1000 Hz control steps"),
    ({"kind": "fpre", "control_hz": 1000.0, "gain_update_hz": 500.0}, "applies to SDRE only"),
])
def test_bad_controller_keys_are_refused_in_one_line(keys, words):
    with pytest.raises(ScenarioError) as err:
        controller(**keys)
    assert words in str(err.value) and "\n" not in str(err.value)


def test_rates_must_divide_the_control_rate_and_the_steps_are_bounded():
    with pytest.raises(ScenarioError, match=r"telemetry_hz = 20 is not a row every whole number "
                                            r"of 70 Hz control steps; choose 70/n Hz"):
        scenarios.load("coordinated-turn").with_overrides(control_hz=70.0)
    # A flight keeps every step in memory: the longest is 6 h at 120 Hz, 2592000 steps.
    s = scenarios.load("coordinated-turn").with_overrides(control_hz=20000.0)
    with pytest.raises(ScenarioError, match=r"at 20000 Hz is 2600000 control steps, beyond"):
        s.replace(flight={"duration_s": 130.0})
    assert math.isclose(s.replace(flight={"duration_s": 129.6}).steps, 2592000)


def test_the_command_line_names_the_weights_and_the_rate(tmp_path):
    r = subprocess.run([sys.executable, "-m", "flightfaux", "fly", "coordinated-turn", "--weights",
                        "bryson", "--out", str(tmp_path)], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines() == [
        "flightfaux fly: coordinated-turn.toml: [controller] weights = 'bryson'; choose one of "
        "flightfaux, thesis, thesis-printed"]
    r = subprocess.run([sys.executable, "-m", "flightfaux", "fly", "coordinated-turn",
                        "--control-hz", "240", "--duration", "11", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "(flightfaux weights, 240 Hz)" in r.stdout
    cols, rows = read_telemetry(tmp_path / "telemetry.csv")
    assert rows.shape[0] == 220  # 11 s at 20 Hz from 240 Hz steps
