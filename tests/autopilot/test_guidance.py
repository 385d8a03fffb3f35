"""The path-following guidance against the equations it implements: Nelson et al.'s vector
fields, the wind triangle, the level turn's bank, the trims it interpolates, and its climbs."""

import math

import numpy as np
import pytest

from flightfaux.autopilot import guidance
from flightfaux.autopilot.dual_loop import INNER_FF, OUTER_FF
from flightfaux.models.tactical_uav.parameters import TacticalUAV, isa_density_kgpm3
from flightfaux.models.tactical_uav.state import STATE_SIZE, StateIndex
from flightfaux.models.tactical_uav.trim import level_turn_trim

UAV = TacticalUAV()
RHO = isa_density_kgpm3(1000.0)
DT = 1.0 / 120.0
V = 40.0
I = {name: i for i, name in enumerate(guidance.NAMES)}


def leg_row(kind, **keys):
    row = np.full(guidance.LEG_COLUMNS, np.nan)
    row[guidance.L_KIND] = guidance.LEG_KINDS[kind]
    row[guidance.L_CLIMB] = 3.0
    row[guidance.L_DURATION] = row[guidance.L_ANGLE] = math.inf
    for key, value in keys.items():
        row[getattr(guidance, f"L_{key.upper()}")] = value
    return row


def mission(*rows, heading_deg=0.0):
    return guidance.MissionReference(np.array(rows), UAV, RHO, DT,
                                     heading_rad=math.radians(heading_deg), altitude_m=1000.0,
                                     airspeed_mps=V)


def state(north=0.0, east=0.0, psi_deg=0.0, wind=(0.0, 0.0), airspeed=V, h=1000.0):
    """Level flight at psi through the air (no sideslip, no angle of attack), in a wind."""
    y = np.zeros(STATE_SIZE)
    y[StateIndex.u] = airspeed
    y[StateIndex.psi] = math.radians(psi_deg)
    y[StateIndex.north_m], y[StateIndex.east_m], y[StateIndex.h_m] = north, east, h
    y[StateIndex.wind_north_mps], y[StateIndex.wind_east_mps] = wind
    return y


def test_far_from_a_line_the_course_approaches_it_at_chi_inf():
    # Nelson eq. 2: chi_d = chi_q - chi_inf (2/pi) atan(k e); e = -1000 m is left of a north line.
    ref = mission(leg_row("straight"))
    ref(0, 0.0, state())  # the line starts where the leg does
    r, _ = ref(1, DT, state(east=-1000.0))
    expected = guidance.CHI_INF_RAD * 2 / math.pi * math.atan(guidance.K_LINE_PER_M * 1000.0)
    assert r[I["course_cmd_rad"]] == pytest.approx(expected, abs=1e-12)
    assert r[I["path_error_m"]] == pytest.approx(-1000.0, abs=1e-9)
    assert r[I["leg"]] == 0


def test_on_a_line_in_a_crosswind_the_heading_crabs_so_the_ground_track_is_the_line():
    # Wind triangle: V [cos psi, sin psi] + W must point along the line (north) for a 10 m/s
    # wind towards the east: V sin(psi) = -10.  The filtered wind starts at the measured one.
    ref = mission(leg_row("straight"))
    r, _ = ref(0, 0.0, state(wind=(0.0, 10.0)))
    psi = r[I["psi_cmd_rad"]]
    assert V * math.sin(psi) + 10.0 == pytest.approx(0.0, abs=1e-9)
    # Flying that heading, the aircraft's ground course is the line's: nothing to correct.
    r, _ = ref(1, DT, state(wind=(0.0, 10.0), psi_deg=math.degrees(psi)))
    assert r[I["course_rad"]] == pytest.approx(0.0, abs=1e-12)
    assert r[I["course_cmd_rad"]] == pytest.approx(0.0, abs=1e-12)
    assert r[I["phi_cmd_rad"]] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_on_a_circle_the_course_is_its_tangent_and_the_bank_the_level_turns(direction):
    # On the circle (d = R), flying its tangent in still air: chi_d = gamma + lam pi / 2
    # (Nelson eq. 13), and the course rate V / R needs tan(phi) = V^2 / (g R).
    R = 300.0
    ref = mission(leg_row("orbit", north=0.0, east=0.0, radius=R, lam=direction))
    gamma = math.radians(30.0)
    tangent = gamma + direction * math.pi / 2
    y = state(north=R * math.cos(gamma), east=R * math.sin(gamma),
              psi_deg=math.degrees(tangent))
    r, _ = ref(0, 0.0, y)
    assert math.remainder(r[I["course_cmd_rad"]] - tangent, 2 * math.pi) == pytest.approx(
        0.0, abs=1e-12)
    assert r[I["path_error_m"]] == pytest.approx(0.0, abs=1e-9)
    assert math.tan(r[I["phi_cmd_rad"]]) == pytest.approx(direction * V ** 2 / (UAV.g_mps2 * R),
                                                          rel=1e-9)


def test_the_trims_it_interpolates_are_the_level_turns_trims():
    ref = mission(leg_row("straight"))
    s = ref.state
    out = np.empty(s.trims.shape[2])
    # On a grid point the table is the trim itself (to the solver's tolerance).
    bank = math.radians(30.0)
    guidance._trim_row(s, V, bank, out)
    trim = level_turn_trim(UAV, V, bank, RHO)
    assert out[0] == pytest.approx(trim.theta_rad, abs=1e-9)
    assert np.allclose(out[1:OUTER_FF + 2], trim.x_in[1:], atol=1e-9)
    assert np.allclose(out[INNER_FF - OUTER_FF + 1:], trim.controls, atol=1e-6)
    # Between grid points, linear interpolation over 2 deg: the error is bounded by h^2/8
    # times the curvature; thrust's second difference over the grid bounds it below 0.1 N.
    bank = math.radians(37.0)
    guidance._trim_row(s, V, bank, out)
    trim = level_turn_trim(UAV, V, bank, RHO)
    assert out[-1] == pytest.approx(trim.controls[3], abs=0.1)
    assert out[0] == pytest.approx(trim.theta_rad, abs=1e-4)


def test_a_step_taken_again_gets_the_same_reference_and_moves_nothing():
    ref = mission(leg_row("straight", altitude=1200.0))
    y = state(east=50.0)
    for k in range(3):
        r1 = ref(k, k * DT, y)[0].copy()
    g = ref.state.g.copy()
    r2 = ref(2, 2 * DT, y)[0].copy()
    assert np.array_equal(r1, r2) and np.array_equal(g, ref.state.g)


def test_a_climb_reaches_its_rate_without_overshooting_the_altitude():
    ref = mission(leg_row("straight", altitude=1050.0))
    y = state()
    h, theta = [], []
    for k in range(int(60 / DT)):
        r, _ = ref(k, k * DT, y)
        h.append(r[I["h_cmd_m"]])
        theta.append(r[I["theta_cmd_rad"]])
    h = np.array(h)
    rate = np.diff(h) / DT
    assert rate.max() == pytest.approx(3.0, abs=1e-9)  # the leg's climb_rate_mps
    assert np.all(np.abs(np.diff(rate)) <= guidance.CLIMB_ACCEL_MPS2 * DT + 1e-9)
    assert h.max() <= 1050.0 + 1e-9 and h[-1] == pytest.approx(1050.0, abs=0.05)
    # While climbing at 3 m/s, pitch is the level trim's plus the flight-path angle.
    level = level_turn_trim(UAV, V, 0.0, RHO).theta_rad
    k = int(np.argmax(rate))
    assert theta[k + 1] - level == pytest.approx(math.asin(3.0 / V), abs=1e-9)


def test_a_turn_leg_ends_after_its_angle_on_the_circle_tangent_to_its_course():
    # Flown exactly along the circle the turn leg sets, the leg hands over once the course has
    # turned by angle_deg: then the next leg (here the line held after the mission) begins.
    R, angle = 250.0, math.radians(90.0)
    ref = mission(leg_row("turn", radius=R, lam=1.0, angle=angle))
    r, _ = ref(0, 0.0, state())
    centre = ref.state.g[guidance.G_A0:guidance.G_A1 + 1].copy()
    assert centre == pytest.approx([0.0, R], abs=1e-9)  # to the right of a north course
    leg = []
    for k, a in enumerate(np.linspace(0.0, 1.2 * angle, 400)[1:], start=1):
        gamma = -math.pi / 2 + a  # round the centre, clockwise, from the start point (west of it)
        y = state(north=centre[0] + R * math.cos(gamma), east=centre[1] + R * math.sin(gamma),
                  psi_deg=math.degrees(a))
        leg.append(ref(k, k * DT, y)[0][I["leg"]])
    ended = np.flatnonzero(np.array(leg) == 1)[0] + 1
    assert np.linspace(0.0, 1.2 * angle, 400)[ended] == pytest.approx(angle, abs=1.2 * angle / 399)
