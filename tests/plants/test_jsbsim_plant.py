"""aircraft/tactical_uav in JSBSim against the hand computation of flightfaux.models.tactical_uav.eom.

Both JSBSim's model and eom use the exact body-axis rotation (7.11) of lift and drag,
alpha = atan2(w, u), beta = atan2(v, sqrt(u^2 + w^2)) and rates nondimensionalised
with the fixed u0 of (7.14); so their forces agree to JSBSim's unit constants.
JSBSim flies a rotating WGS84 Earth; eom a flat, non-rotating one: where
accelerations are compared, the tolerances below are the size of the Earth terms.
"""

import math

import jsbsim
import numpy as np
import pytest
from scipy.optimize import fsolve
from scipy.spatial.transform import Rotation

from flightfaux.models.tactical_uav import eom
from flightfaux.models.tactical_uav.parameters import TacticalUAV, isa_density_kgpm3
from flightfaux.models.tactical_uav.state import X_IN, X_OUT, StateIndex
from flightfaux.plants import jsbsim as plant
from flightfaux.plants.jsbsim import FT_M, LBF_N, JSBSimAircraft, default_root

P = TacticalUAV()
SLUG_KG = 14.59390293720636
SLUGFT2_KGM2 = SLUG_KG * FT_M ** 2
SLUGFT3_KGPM3 = SLUG_KG / FT_M ** 3
EARTH_RATE_RPS = 7.292115e-5
# Centripetal acceleration of the Earth's rotation at the surface, the largest term
# a flat non-rotating Earth leaves out (Coriolis at 40-60 m/s is ~0.008 m/s^2).
EARTH_TERMS_MPS2 = EARTH_RATE_RPS ** 2 * 6.378e6 + 2 * EARTH_RATE_RPS * 60.0


@pytest.fixture(scope="module")
def trimmed():
    ac = JSBSimAircraft(altitude_m=1000.0, airspeed_mps=40.0)
    return ac, ac.trim()


def plain_fdm(properties):
    """The model loaded by plain JSBSim, no flightfaux code, after run_ic with ``properties`` set."""
    jsbsim.FGJSBBase().debug_lvl = 0
    fdm = jsbsim.FGFDMExec(str(default_root()))
    assert fdm.load_model("tactical_uav")
    fdm.disable_output()
    for name, value in properties.items():
        fdm[name] = value
    assert fdm.run_ic()
    return fdm


def jsbsim_inputs(fdm):
    """(x, controls, rho, alphadot, g) in SI as JSBSim sees them after run_ic."""
    x = np.array([fdm[f"velocities/{c}-aero-fps"] * FT_M for c in "uvw"]
                 + [fdm[f"velocities/{c}-aero-rad_sec"] for c in "pqr"]
                 + [fdm["attitude/phi-rad"], fdm["attitude/theta-rad"], fdm["attitude/psi-rad"],
                    fdm["position/h-sl-meters"]])
    controls = np.array([fdm["fcs/aileron-pos-rad"], fdm["fcs/elevator-pos-rad"],
                         fdm["fcs/rudder-pos-rad"], fdm["propulsion/engine/thrust-lbs"] * LBF_N])
    return (x, controls, fdm["atmosphere/rho-slugs_ft3"] * SLUGFT3_KGPM3,
            fdm["aero/alphadot-rad_sec"], fdm["accelerations/gravity-ft_sec2"] * FT_M)


SET_STATES = [
    {"ic/u-fps": 40 / FT_M, "ic/h-sl-ft": 1000 / FT_M},
    {"ic/u-fps": 50 / FT_M, "ic/v-fps": 5 / FT_M, "ic/w-fps": 6 / FT_M, "ic/p-rad_sec": 0.8,
     "ic/q-rad_sec": -0.5, "ic/r-rad_sec": 0.6, "ic/phi-deg": 20, "ic/theta-deg": 10,
     "fcs/aileron-cmd-norm": 0.3, "fcs/elevator-cmd-norm": 0.2, "fcs/rudder-cmd-norm": -0.4,
     "fcs/throttle-cmd-norm": 0.5, "ic/h-sl-ft": 1000 / FT_M},
    {"ic/u-fps": 20 / FT_M, "ic/v-fps": -4 / FT_M, "ic/w-fps": 5 / FT_M, "ic/p-rad_sec": -0.4,
     "ic/q-rad_sec": 0.7, "ic/r-rad_sec": -0.9, "fcs/elevator-cmd-norm": -0.8,
     "fcs/aileron-cmd-norm": -1.0, "fcs/throttle-cmd-norm": 1.0, "ic/h-sl-ft": 300 / FT_M},
    {"ic/u-fps": 80 / FT_M, "ic/v-fps": -10 / FT_M, "ic/w-fps": -12 / FT_M, "ic/q-rad_sec": 0.2,
     "fcs/rudder-cmd-norm": 0.7, "fcs/throttle-cmd-norm": 0.1, "ic/h-sl-ft": 2000 / FT_M},
]


@pytest.mark.parametrize("state", SET_STATES)
def test_jsbsim_forces_and_moments_match_the_hand_computation(state):
    fdm = plain_fdm(state)
    x, controls, rho, alphadot, _ = jsbsim_inputs(fdm)
    mine = eom.aero_forces_moments(P, x, controls, rho, alphadot)
    theirs = np.array([fdm[f"forces/fb{c}-aero-lbs"] * LBF_N for c in "xyz"]
                      + [fdm[f"moments/{c}-aero-lbsft"] * LBF_N * FT_M for c in "lmn"])
    # JSBSim's own ft/slug constants differ from the exact ones by ~5e-9: 1e-7 relative
    # to the largest force or moment is far below any modelling difference (the small-angle
    # (7.12) alone moves X, Z by ~1e-3 of the lift at these angles).
    np.testing.assert_allclose(theirs[:3], mine[:3], rtol=0, atol=1e-7 * np.max(np.abs(mine[:3])))
    np.testing.assert_allclose(theirs[3:], mine[3:], rtol=0, atol=1e-7 * np.max(np.abs(mine[3:])))
    throttle = fdm["fcs/throttle-cmd-norm"]
    assert controls[3] == pytest.approx(throttle * P.thrust_max_n, rel=1e-8, abs=1e-9)


def test_jsbsim_mass_geometry_and_density_match_the_parameters():
    fdm = plain_fdm(SET_STATES[0])
    # JSBSim turns pounds into slugs with its own rounded g (1e-7 off): 1e-6 relative.
    assert fdm["inertia/mass-slugs"] * SLUG_KG == pytest.approx(P.mass_kg, rel=1e-6)
    # The rest are SI values written with exact factors to 10 digits: 1e-8 relative.
    assert fdm["metrics/Sw-sqft"] * FT_M ** 2 == pytest.approx(P.wing_area_m2, rel=1e-8)
    assert fdm["metrics/bw-ft"] * FT_M == pytest.approx(P.span_m, rel=1e-8)
    assert fdm["metrics/cbarw-ft"] * FT_M == pytest.approx(P.chord_m, rel=1e-8)
    for axis, J in (("ixx", P.Jxx_kgm2), ("iyy", P.Jyy_kgm2), ("izz", P.Jzz_kgm2)):
        assert fdm[f"inertia/{axis}-slugs_ft2"] * SLUGFT2_KGM2 == pytest.approx(J, rel=1e-8)
    # JSBSim reports its inertia-matrix entry J[0][2], which must be the -Jxz of (7.4)-(7.6).
    assert fdm["inertia/ixz-slugs_ft2"] * SLUGFT2_KGM2 == pytest.approx(-P.Jxz_kgm2, rel=1e-8)
    # JSBSim's standard atmosphere and the ISA formula differ only in constants' digits.
    rho = fdm["atmosphere/rho-slugs_ft3"] * SLUGFT3_KGPM3
    assert rho == pytest.approx(isa_density_kgpm3(fdm["position/h-sl-meters"]), rel=1e-4)


def test_jsbsim_inertia_matrix_follows_the_thesis_convention():
    """JSBSim's angular accelerations solve J wdot = M - w x J w with J[0, 2] = -Jxz, not +Jxz."""
    fdm = plain_fdm(SET_STATES[1])
    w = np.array([fdm[f"velocities/{c}-rad_sec"] for c in "pqr"])
    M = np.array([fdm[f"moments/{c}-total-lbsft"] * LBF_N * FT_M for c in "lmn"])
    wdot = np.array([fdm[f"accelerations/{c}dot-rad_sec2"] for c in "pqr"])
    J = P.inertia_matrix_kgm2
    # JSBSim adds the Earth's rotation (7.3e-5 rad/s) to rates of ~1 rad/s: terms ~1e-4.
    np.testing.assert_allclose(wdot, np.linalg.solve(J, M - np.cross(w, J @ w)), atol=5e-4)
    J_flipped = J * np.array([[1, 1, -1], [1, 1, 1], [-1, 1, 1]])
    assert np.max(np.abs(wdot - np.linalg.solve(J_flipped, M - np.cross(w, J_flipped @ w)))) > 0.1


def test_trim_at_cruise_is_level_and_inside_the_thesis_ranges(trimmed):
    ac, trim = trimmed
    assert math.radians(2) <= trim.alpha_rad <= math.radians(5)        # Fig. 7.4
    assert 20.0 <= trim.thrust_n <= 140.0                               # Fig. 7.6
    assert 0.0 < trim.de_rad < P.elevator_max_rad                       # Cm0 > 0, Cm_de < 0
    assert trim.theta_rad == pytest.approx(trim.alpha_rad, abs=1e-4)    # level: gamma = 0
    fdm = ac.fdm
    # JSBSim's trim converges each axis far below these; 1e-3 m/s^2 would move the
    # aircraft by 5 cm in 10 s.
    for c in "uvw":
        assert abs(fdm[f"accelerations/{c}dot-ft_sec2"] * FT_M) < 1e-3
    for c in "pqr":
        assert abs(fdm[f"accelerations/{c}dot-rad_sec2"]) < 1e-3
    # The hand equations at JSBSim's trim (with JSBSim's g and rho) are in balance too,
    # up to the Earth terms they leave out.
    x, controls, rho, alphadot, g = jsbsim_inputs(fdm)
    xdot = eom.rhs(TacticalUAV(g_mps2=g), x, controls, rho, alphadot)
    assert np.all(np.abs(xdot[:3]) < 2 * EARTH_TERMS_MPS2)
    assert np.all(np.abs(xdot[3:6]) < 1e-3)


def test_jsbsim_trim_agrees_with_the_hand_trim(trimmed):
    ac, trim = trimmed
    x, _, rho, _, g = jsbsim_inputs(ac.fdm)
    params = TacticalUAV(g_mps2=g)
    V = 40.0

    def residual(z):
        alpha, de, T = z
        xs = np.array([V * math.cos(alpha), 0, V * math.sin(alpha), 0, 0, 0, 0, alpha, 0, x[9]])
        return eom.rhs(params, xs, [0, de, 0, T], rho)[[0, 2, 4]]

    alpha, de, T = fsolve(residual, [0.05, 0.2, 80.0], xtol=1e-12)
    # Earth terms of ~0.03 m/s^2 (0.3 % of g) shift the lift and drag balance by ~0.3 %.
    assert trim.alpha_rad == pytest.approx(alpha, abs=5e-4)
    assert trim.de_rad == pytest.approx(de, abs=5e-4)
    assert trim.thrust_n == pytest.approx(T, rel=5e-3)


def test_open_loop_hold_after_trim():
    """10 s with the trim controls: altitude within 3 m, 400 m flown due north at heading 0."""
    ac = JSBSimAircraft(altitude_m=1000.0, airspeed_mps=40.0, heading_deg=0.0)
    trim = ac.trim()
    for _ in range(1200):
        ac.apply(trim.controls)
        ac.advance()
    s = ac.observe().y
    assert s[StateIndex.t_s] == pytest.approx(10.0, abs=1e-9)
    assert abs(s[StateIndex.h_m] - 1000.0) < 3.0
    # Flight path within ~1e-4 rad of level: 400 m to ~0.1 m; the level-plane
    # approximation over 400 m errs by < 1 mm.
    assert s[StateIndex.north_m] == pytest.approx(400.0, abs=0.5)
    assert abs(s[StateIndex.east_m]) < 0.5
    np.testing.assert_array_equal(s[X_IN], s[[StateIndex.u, StateIndex.v, StateIndex.w,
                                              StateIndex.p, StateIndex.q, StateIndex.r]])
    np.testing.assert_array_equal(s[X_OUT], s[[StateIndex.phi, StateIndex.theta, StateIndex.psi,
                                               StateIndex.h_m]])


def wind_history(seed, severity="light", steps=240):
    ac = JSBSimAircraft()
    trim = ac.trim()
    ac.set_turbulence(severity, seed)
    out = []
    for _ in range(steps):
        ac.apply(trim.controls)
        ac.advance()
        out.append(ac.observe().y[[StateIndex.wind_north_mps, StateIndex.wind_east_mps,
                               StateIndex.wind_down_mps]])
    return np.array(out)


def test_turbulence_is_reproducible_by_seed():
    first, again, other = wind_history(7), wind_history(7), wind_history(8)
    np.testing.assert_array_equal(first, again)
    assert np.max(np.abs(first - other)) > 0.1      # m/s: light turbulence is ~1-3 m/s rms
    np.testing.assert_allclose(wind_history(7, "none", steps=60), 0.0, atol=1e-9)  # trim residue
    with pytest.raises(ValueError, match="severity"):
        JSBSimAircraft().set_turbulence("gusty", 1)


def test_steady_wind_and_air_relative_velocity():
    ac = JSBSimAircraft(heading_deg=30.0)
    trim = ac.trim()
    ac.set_steady_wind(3.0, -2.0, 0.5)
    ac.apply(trim.controls)
    ac.advance()
    s = ac.observe().y
    wind = s[[StateIndex.wind_north_mps, StateIndex.wind_east_mps, StateIndex.wind_down_mps]]
    np.testing.assert_allclose(wind, [3.0, -2.0, 0.5], atol=1e-9)
    ground = np.array([ac.fdm[f"velocities/v-{c}-fps"] * FT_M for c in ("north", "east", "down")])
    R = Rotation.from_euler("ZYX", s[[StateIndex.psi, StateIndex.theta, StateIndex.phi]]).as_matrix()
    # u, v, w are relative to the air mass: ground velocity minus wind, in body axes.
    np.testing.assert_allclose(R @ s[X_IN][:3], ground - wind, atol=1e-9)
    assert np.linalg.norm(s[X_IN][:3]) == pytest.approx(s[StateIndex.airspeed_mps], rel=1e-12)


def test_apply_clips_to_the_limits():
    ac = JSBSimAircraft()
    ac.trim()
    applied, status = ac.apply([1.0, -1.0, 0.1, 1000.0])
    assert status == plant.OK
    np.testing.assert_allclose(applied, [P.aileron_max_rad, -P.elevator_max_rad, 0.1, P.thrust_max_n])
    ac.advance()
    fdm = ac.fdm
    # Normalised command round trip: a few ulps.
    np.testing.assert_allclose([fdm["fcs/aileron-pos-rad"], fdm["fcs/elevator-pos-rad"],
                                fdm["fcs/rudder-pos-rad"]], applied[:3], rtol=1e-14)
    assert ac.observe().y[StateIndex.thrust_n] == pytest.approx(P.thrust_max_n, rel=1e-8)


def test_constructor_errors_say_what_to_fix(tmp_path):
    with pytest.raises(ValueError, match="airspeed_mps"):
        JSBSimAircraft(airspeed_mps=10.0)
    with pytest.raises(RuntimeError, match="could not load"):
        JSBSimAircraft(root=tmp_path)


def fly_open_loop(ac, trim, steps):
    ys = []
    for _ in range(steps):
        ys.append(ac.observe().y)
        ac.apply(trim.controls)
        ac.advance()
    return np.array(ys)


def test_reset_flies_the_same_flight_again():
    """Back to the trimmed initial condition with the same turbulence and gusts: the same
    states, bit for bit."""
    ac = JSBSimAircraft()
    trim = ac.trim()
    ac.set_turbulence("light", 5)
    ac.set_gusts([(0.5, 1.0, 0.0, 0.0, -4.0)])
    first = fly_open_loop(ac, trim, 240)
    ac.reset()
    assert ac.fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] == 25.0
    np.testing.assert_array_equal(fly_open_loop(ac, trim, 240), first)


WIND = [StateIndex.wind_north_mps, StateIndex.wind_east_mps, StateIndex.wind_down_mps]


def test_a_gust_starts_at_its_step_stepped_alone_or_in_blocks():
    """advance() and run_block (the loop's path, compiled or not) start a gust at one step."""
    ac = JSBSimAircraft()
    trim = ac.trim()
    dt = ac.dt_s
    # The second starts one step after the first ends: the earliest JSBSim allows.
    ac.set_gusts([(1.5 + dt, 1.0, 0.0, 0.0, 2.0), (0.5, 1.0, 3.0, -4.0, 0.0)])
    alone = fly_open_loop(ac, trim, 360)[:, WIND]
    ac.reset()
    rows = []

    def step(k, t, parts):
        rows.append(ac.observe().y[WIND])
        return plant.OK

    assert ac.run_block(step, None, 0, 200) == (200, plant.OK)  # the second gust in mid-block
    assert ac.run_block(step, None, 200, 360) == (360, plant.OK)
    np.testing.assert_array_equal(np.array(rows), alone)
    # Each gust is observed a step late (set_gusts): 5 m/s at the first's middle, 2 m/s at the
    # second's, nothing before, between or after.
    k = np.arange(360)
    assert np.linalg.norm(alone[round(1.0 / dt) + 1]) == pytest.approx(5.0, abs=1e-9)
    assert alone[round(2.0 / dt) + 2, 2] == pytest.approx(2.0, abs=1e-9)
    between = round(1.5 / dt) + np.array([1, 2])
    quiet = (k <= round(0.5 / dt) + 1) | np.isin(k, between) | (k >= round(2.5 / dt) + 2)
    np.testing.assert_allclose(alone[quiet], 0.0, atol=1e-9)  # trim residue
    assert np.all(np.linalg.norm(alone[~quiet], axis=1) > 1e-6)


@pytest.mark.parametrize("gusts, words", [
    ([(1.0, 1.0, 0.0, 3.0, 0.0), (2.0, 1.0, 1.0, 0.0, 0.0)], "starts before the one before it ends"),
    ([(1.0, 0.0, 0.0, 3.0, 0.0)], "duration_s > 0"),
    ([(-1.0, 1.0, 0.0, 3.0, 0.0)], "start_s >= 0"),
    ([(1.0, 1.0, 0.0, 0.0, 0.0)], "nonzero wind"),
    ([(1.0, 1.0, math.nan, 0.0, 0.0)], "finite"),
    ([(1.0, 1.0, 3.0)], "finite"),
])
def test_gusts_that_cannot_be_flown_are_refused(gusts, words):
    with pytest.raises(ValueError, match=words):
        JSBSimAircraft().set_gusts(gusts)


def test_restore_continues_from_the_saved_state():
    ac = JSBSimAircraft(heading_deg=350.0)
    trim = ac.trim()
    fly_open_loop(ac, trim, 120)
    snapshot = ac.save()
    saved = ac.observe().y
    ahead = fly_open_loop(ac, trim, 120)
    ac.restore(snapshot)
    np.testing.assert_allclose(ac.observe().y, saved, rtol=1e-9, atol=1e-9)
    again = fly_open_loop(ac, trim, 120)
    # JSBSim's integrators restart from the state, not from their history: one second on,
    # the flight agrees to millimetres and micro-radians, not to the bit.
    np.testing.assert_allclose(again[:, StateIndex.north_m:StateIndex.east_m + 1],
                               ahead[:, StateIndex.north_m:StateIndex.east_m + 1], atol=5e-3)
    np.testing.assert_allclose(again[:, StateIndex.phi:StateIndex.psi + 1],
                               ahead[:, StateIndex.phi:StateIndex.psi + 1], atol=1e-5)


@pytest.mark.parametrize("index, value, status, words", [
    (StateIndex.h_m, -0.5, plant.CRASHED, "crashed (h = -0.5 m)"),
    (StateIndex.phi, math.radians(-85.0), plant.DEPARTED, "departed (|phi| = 85 deg > 80 deg)"),
    (StateIndex.airspeed_mps, 17.0, plant.STALLED, "stalled (airspeed 17.0 m/s < 18 m/s)"),
    (StateIndex.q, math.nan, plant.NOT_FINITE, "state is not finite"),
])
def test_check_says_why_a_flight_cannot_go_on(index, value, status, words):
    ac = JSBSimAircraft()
    ac.trim()
    y = ac.observe()
    assert ac.check(y) == plant.OK
    y.y[index] = value
    ac.state.y[:] = y.y
    assert ac.check(y) == status
    assert ac.failure(status) == words
