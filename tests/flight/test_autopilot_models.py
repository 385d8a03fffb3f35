"""The autopilot's pseudo-linear models and command generator against the equations of motion."""

import math

import numpy as np
import pytest

from flightfaux.models.tactical_uav import eom
from flightfaux.models.tactical_uav.parameters import TacticalUAV, isa_density_kgpm3
from flightfaux.autopilot.commands import coordinated_turn, level_turn_trim
from flightfaux.autopilot.dual_loop import (_MeasuredSpeed, inner_model_with_trim,
                                            outer_model_airspeed_held)

P = TacticalUAV()
RHO = isa_density_kgpm3(1000.0)


@pytest.mark.parametrize("seed", range(5))
def test_outer_model_is_the_exact_kinematics(seed):
    rng = np.random.default_rng(seed)
    speed = _MeasuredSpeed()
    m = outer_model_airspeed_held(speed)
    u = rng.uniform(20, 80)
    speed.u_mps = u
    x_out = np.array([rng.uniform(-1, 1), rng.uniform(-0.5, 0.5), rng.uniform(-3, 3), 1000.0])
    ref, du = rng.normal(size=5), rng.normal(size=5)
    body = np.concatenate([[u], ref + du, x_out[:2]])
    truth = eom.kinematics(body)
    # A x + B du + D1 d reproduces (7.7)-(7.10) exactly (one rounding per term).
    assert np.allclose(m.pseudo_linear_rhs(x_out, du, ref), truth, rtol=1e-12, atol=1e-12)
    assert np.allclose(m.rhs(x_out, du, ref), truth, rtol=1e-12, atol=1e-12)


def test_inner_model_feedforward_is_the_input_split():
    m = inner_model_with_trim(P, RHO)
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


def test_commands_are_consistent_with_the_turn():
    dt = 1 / 120
    cmd = coordinated_turn(P, steps=int(30 / dt), dt_s=dt, airspeed_mps=40, altitude_m=1000,
                           heading_rad=0.0, radius_m=200, direction="left", start_s=5)
    phi, psi = cmd.r_out[:, 0], cmd.r_out[:, 2]
    assert phi[: int(5 / dt)].max() == 0.0  # straight and level before the turn
    bank = -math.atan(40 ** 2 / (P.g_mps2 * 200))
    assert phi[-1] == pytest.approx(bank) and cmd.bank_rad == pytest.approx(bank)
    psidot = np.gradient(psi, dt)
    # Once banked, V / R is the turn rate; during the roll-in, g tan(phi) / V.
    assert psidot[-10] == pytest.approx(-40 / 200, rel=1e-6)
    assert np.allclose(psidot[1:-1], P.g_mps2 * np.tan(phi[1:-1]) / 40, atol=2e-4)
    assert np.all(cmd.r_out[:, 3] == 1000)
