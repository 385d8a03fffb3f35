"""The autopilot's loop models, link and reference against the equations of motion."""

import math

import numpy as np
import pytest

from flightfaux.autopilot import dual_loop
from flightfaux.models.tactical_uav import eom
from flightfaux.models.tactical_uav.parameters import TacticalUAV, isa_density_kgpm3
from flightfaux.models.tactical_uav.state import STATE_SIZE, StateIndex
from flightfaux.models.tactical_uav.trim import level_turn_trim
from flightfaux.scenarios.maneuvers.coordinated_turn import roll_in

P = TacticalUAV()
RHO = isa_density_kgpm3(1000.0)


@pytest.mark.parametrize("seed", range(5))
def test_outer_model_is_the_exact_kinematics(seed):
    rng = np.random.default_rng(seed)
    m = dual_loop.outer_model()
    u = rng.uniform(20, 80)
    x_out = np.array([rng.uniform(-1, 1), rng.uniform(-0.5, 0.5), rng.uniform(-3, 3), 1000.0])
    ref, du = rng.normal(size=5), rng.normal(size=5)
    body = np.concatenate([[u], ref + du, x_out[:2]])
    truth = eom.kinematics(body)
    # A x + B du + D1 d reproduces (7.7)-(7.10) exactly (one rounding per term); the
    # measured u is the model's schedule w.
    w = np.array([u])
    assert np.allclose(m.pseudo_linear_rhs(x_out, du, ref, w=w), truth, rtol=1e-12, atol=1e-12)
    assert np.allclose(m.rhs(x_out, du, ref, w=w), truth, rtol=1e-12, atol=1e-12)
    # The factorisation against the model's own f: the same products, rounding only.
    np.testing.assert_allclose(m.pseudo_linear_rhs(x_out, du, ref, w=w), m.rhs(x_out, du, ref, w=w),
                               rtol=1e-13, atol=1e-12)


def test_outer_model_is_scheduled_and_exact_in_A():
    # Four states [phi theta psi h], five inputs [v w p q r]; its one parameterisation "A"
    # reproduces f exactly, and u arrives as the schedule, not as an input.
    m = dual_loop.outer_model()
    assert m.exact == {"A"} and m.n == 4 and m.m == 5
    assert m.schedule_names == ("u_mps",)


def test_outer_model_needs_its_schedule():
    with pytest.raises(ValueError, match="scheduled on u_mps"):
        dual_loop.outer_model().A(np.zeros(4))


def test_inner_model_feedforward_is_the_input_split():
    m = dual_loop.inner_model(P, RHO)
    x = np.array([40.0, 0.5, 2.0, 0.05, 0.1, 0.15])
    u_ref, du = np.array([0.01, 0.25, -0.02, 110.0]), np.array([0.02, -0.01, 0.01, -5.0])
    g = np.concatenate([eom.gravity_body_mps2(P.g_mps2, 0.3, 0.05), np.zeros(3)])
    d = np.concatenate([g, u_ref])
    # The same physics whichever way the input is split between u_ref and du.
    whole = eom.dynamics(P, x, u_ref + du, RHO, g[:3])
    assert np.allclose(m.rhs(x, du, d), whole, rtol=1e-12)
    # The SDC with d through D1 = [I, B]: exact but for the alphadot ~ q substitution of (7.20).
    err = m.pseudo_linear_rhs(x, du, d) - whole
    bound = np.abs(eom.alphadot_sensitivity(P, x, RHO)) * 1.0  # |alphadot - q| < 1 rad/s here
    assert np.all(np.abs(err) <= bound + 1e-9)
    # The compiled matrices are the model's.
    A, B, D1 = m.matrices(x)
    np.testing.assert_array_equal(A, m.A(x))
    np.testing.assert_array_equal(D1, m.D1(x))


def test_link_reads_the_cascade_of_section_7_2():
    """r_in = [V_cmd cos(alpha) cos(beta), v w p q r of the outer loop], d_in = [gravity; u_ref]."""
    rng = np.random.default_rng(3)
    y = rng.normal(size=STATE_SIZE)
    r = rng.normal(size=len(dual_loop.REFERENCE_NAMES))
    ap = dual_loop.autopilot("sdre", P, RHO, 1 / 120)
    link = ap.link.state
    x_o, r_o, d_o, w_o = dual_loop.outer_inputs(link, y, r)
    np.testing.assert_array_equal(x_o, y[[StateIndex.phi, StateIndex.theta, StateIndex.psi,
                                          StateIndex.h_m]])
    np.testing.assert_array_equal(r_o, r[:4])
    np.testing.assert_array_equal(w_o, [y[StateIndex.u]])
    du_o = rng.normal(size=5)
    x_i, r_i, d_i, _ = dual_loop.inner_inputs(link, y, r, du_o)
    np.testing.assert_array_equal(x_i, y[StateIndex.u:StateIndex.r + 1])
    assert r_i[0] == pytest.approx(r[13] * math.cos(y[StateIndex.alpha_rad])
                                   * math.cos(y[StateIndex.beta_rad]), rel=1e-15)
    np.testing.assert_allclose(r_i[1:], d_o + du_o, rtol=1e-15)
    np.testing.assert_array_equal(d_i[:3], eom.gravity_body_mps2(P.g_mps2, y[StateIndex.phi],
                                                                 y[StateIndex.theta]))
    np.testing.assert_array_equal(d_i[6:], r[9:13])


@pytest.mark.parametrize("V,phi_deg", [(25, 20), (40, 39.2), (60, 45), (40, -39.2)])
def test_level_turn_trim_balances_forces_and_moments(V, phi_deg):
    phi = math.radians(phi_deg)
    tr = level_turn_trim(P, V, phi, RHO)
    g = eom.gravity_body_mps2(P.g_mps2, phi, tr.theta_rad)
    xdot = eom.dynamics(P, tr.x_in, tr.controls, RHO, g, alphadot_rps=0.0)
    assert np.allclose(xdot[[0, 2, 4]], 0.0, atol=1e-9)
    x = np.concatenate([tr.x_in, [phi, tr.theta_rad, 0.0, 1000.0]])
    kin = eom.kinematics(x)
    assert kin[0] == pytest.approx(0.0, abs=1e-12) and kin[1] == pytest.approx(0.0, abs=1e-12)
    assert kin[2] == pytest.approx(P.g_mps2 * math.tan(phi) / V, rel=1e-12)  # coordinated
    assert kin[3] == pytest.approx(0.0, abs=1e-9)  # level
    assert 0 < tr.controls[3] < P.thrust_max_n


def test_reference_is_consistent_with_the_turn():
    dt = 1 / 120
    steps = int(30 / dt)
    bank = -math.atan(40 ** 2 / (P.g_mps2 * 200))
    phi, psi = roll_in(P, steps, dt, 40.0, 0.0, bank, 5.0)
    table = dual_loop.reference_table(P, RHO, phi, psi, np.full(steps, 1000.0), 40.0)
    assert phi[: int(5 / dt)].max() == 0.0  # straight and level before the turn
    assert phi[-1] == pytest.approx(bank)
    psidot = np.gradient(psi, dt)
    # Once banked, V / R is the turn rate; during the roll-in, g tan(phi) / V.
    assert psidot[-10] == pytest.approx(-40 / 200, rel=1e-6)
    assert np.allclose(psidot[1:-1], P.g_mps2 * np.tan(phi[1:-1]) / 40, atol=2e-4)
    assert np.all(table[:, 3] == 1000) and np.all(table[:, 13] == 40.0)
    # theta and the feed-forward are the steady turn's at each bank.
    tr = level_turn_trim(P, 40.0, bank, RHO)
    assert table[-1, 1] == pytest.approx(tr.theta_rad, rel=1e-9)
    np.testing.assert_allclose(table[-1, 4:9], tr.x_in[1:], rtol=1e-9)
    np.testing.assert_allclose(table[-1, 9:13], tr.controls, rtol=1e-9, atol=1e-12)
