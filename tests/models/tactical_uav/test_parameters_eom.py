"""The UAV's parameters and equations of motion (7.1)-(7.14) against independent forms."""

import dataclasses
import math

import numpy as np
import pytest
from envelope import envelope_states
from scipy.optimize import fsolve
from scipy.spatial.transform import Rotation

from flightfaux.models.tactical_uav import eom
from flightfaux.models.tactical_uav.parameters import TacticalUAV, isa_density_kgpm3

P = TacticalUAV()
RHO = isa_density_kgpm3(1000.0)


def test_isa_density_matches_the_standard_table():
    # U.S. Standard Atmosphere 1976 table (by geometric altitude), printed to 4-5 digits:
    # 1e-4 relative covers that rounding.
    for h_m, rho in ((0.0, 1.2250), (1000.0, 1.1117), (5000.0, 0.73643), (11000.0, 0.36480)):
        assert isa_density_kgpm3(h_m) == pytest.approx(rho, rel=1e-4)
    with pytest.raises(ValueError, match="troposphere"):
        isa_density_kgpm3(20000.0)


def test_parameters_reject_unphysical_values():
    with pytest.raises(ValueError, match="mass_kg"):
        TacticalUAV(mass_kg=0.0)
    with pytest.raises(ValueError, match="Jxx Jzz - Jxz"):
        TacticalUAV(Jxz_kgm2=60.0)


def test_inertia_constants_solve_the_rotational_equations():
    """c1..c9 of (7.24) are J^-1 and the gyroscopic terms of J^-1 (M - w x J w), c8 with +Jxz^2."""
    J = P.inertia_matrix_kgm2
    Jinv = np.linalg.inv(J)
    c1, c2, c3, c4, c5, c6, c7, c8, c9 = P.inertia_constants
    # Exact algebra, so only rounding (condition number of J ~ 2) remains.
    np.testing.assert_allclose(Jinv, [[c3, 0, c4], [0, c7, 0], [c4, 0, c9]], rtol=1e-13, atol=1e-16)
    rng = np.random.default_rng(1)
    for p, q, r in rng.uniform(-2, 2, (20, 3)):
        w = np.array([p, q, r])
        gyro = -Jinv @ np.cross(w, J @ w)
        expected = [(c1 * r + c2 * p) * q, c5 * p * r - c6 * (p * p - r * r), (c8 * p - c2 * r) * q]
        np.testing.assert_allclose(gyro, expected, rtol=1e-12, atol=1e-14)
    G = P.Jxx_kgm2 * P.Jzz_kgm2 - P.Jxz_kgm2 ** 2
    printed_c8 = ((P.Jxx_kgm2 - P.Jyy_kgm2) * P.Jxx_kgm2 - P.Jxz_kgm2 ** 2) / G
    assert abs(printed_c8 - P.c8) > 0.02  # the printed sign is not a rounding issue: it is wrong


def test_dynamics_is_newton_euler_in_vector_form():
    """(7.1)-(7.6) against m (vdot + w x v) = F + m g and J wdot + w x J w = M."""
    J = P.inertia_matrix_kgm2
    for x, u in envelope_states(50, seed=2):
        g_body = eom.gravity_body_mps2(P.g_mps2, x[6], x[7])
        alphadot = 0.3
        xdot = eom.dynamics(P, x[:6], u, RHO, g_body, alphadot_rps=alphadot)
        F = eom.aero_forces_moments(P, x, u, RHO, alphadot)
        v, w = x[:3], x[3:6]
        # Both sides are sums of terms up to ~1e3; 1e-12 relative is rounding.
        np.testing.assert_allclose(xdot[:3], (F[:3] + [u[3], 0, 0]) / P.mass_kg + g_body
                                   - np.cross(w, v), rtol=1e-12, atol=1e-10)
        np.testing.assert_allclose(xdot[3:], np.linalg.solve(J, F[3:] - np.cross(w, J @ w)),
                                   rtol=1e-12, atol=1e-10)


def test_alphadot_is_solved_consistently():
    """With alphadot=None the returned accelerations reproduce the alphadot used, d/dt atan2(w, u)."""
    for x, u in envelope_states(30, seed=3):
        g_body = eom.gravity_body_mps2(P.g_mps2, x[6], x[7])
        xdot = eom.dynamics(P, x[:6], u, RHO, g_body)
        h = 1e-6
        alphadot_fd = (math.atan2(x[2] + h * xdot[2], x[0] + h * xdot[0])
                       - math.atan2(x[2] - h * xdot[2], x[0] - h * xdot[0])) / (2 * h)
        # Central difference of a smooth function, step 1e-6 s: error ~1e-9 rad/s.
        np.testing.assert_allclose(eom.dynamics(P, x[:6], u, RHO, g_body, alphadot_fd), xdot,
                                   rtol=1e-8, atol=1e-8)


def test_lift_is_normal_and_drag_opposite_to_the_airflow():
    """(7.11) is the exact rotation: dCL moves the force normal to (u, w), dCD along -(u, w)."""
    x = np.array([38.0, 4.0, 6.5, 0.1, -0.2, 0.3, 0, 0, 0, 1000])
    u = np.array([0.05, 0.1, -0.05, 100.0])
    F0 = eom.aero_forces_moments(P, x, u, RHO)
    airflow = np.array([x[0], x[2]]) / math.hypot(x[0], x[2])
    for field, along_airflow in (("CL0", False), ("CD0", True)):
        dF = eom.aero_forces_moments(dataclasses.replace(P, **{field: getattr(P, field) + 0.1}),
                                     x, u, RHO) - F0
        dxz = np.array([dF[0], dF[2]])
        qS = 0.5 * RHO * (x[:3] @ x[:3]) * P.wing_area_m2
        assert np.hypot(*dxz) == pytest.approx(0.1 * qS, rel=1e-12)
        if along_airflow:
            np.testing.assert_allclose(dxz, -0.1 * qS * airflow, rtol=1e-12)
        else:
            assert dxz @ airflow == pytest.approx(0.0, abs=1e-9 * qS)
            assert dxz[1] < 0  # lift points up (body -z) in upright flight
        assert dF[1] == 0.0 and not dF[3:].any()


def test_aero_derivatives_by_finite_differences():
    """Slopes of (7.13)-(7.14) at u = V, v = w = 0 against closed forms from Table 7.3."""
    V = 40.0
    x = np.array([V, 0, 0, 0, 0, 0, 0, 0, 0, 1000.0])
    u = np.zeros(4)
    qS = 0.5 * RHO * V * V * P.wing_area_m2
    b, c, bh, ch = P.span_m, P.chord_m, P.b_over_2u0_s, P.c_over_2u0_s

    def slope(out, i, of_controls=False):
        h = 1e-4
        z = np.concatenate([x, u])
        e = np.zeros(z.size)
        e[10 + i if of_controls else i] = h
        Fp = eom.aero_forces_moments(P, (z + e)[:10], (z + e)[10:], RHO)
        Fm = eom.aero_forces_moments(P, (z - e)[:10], (z - e)[10:], RHO)
        return (Fp[out] - Fm[out]) / (2 * h)

    Y, Z, L, M, N = 1, 2, 3, 4, 5
    # dY/dv = qS CY_beta / V since beta ~ v/V; the rest are linear in the variable.
    cases = [(slope(Y, 1), qS * P.CY_beta / V), (slope(M, 2), qS * c * P.Cm_alpha / V),
             (slope(L, 3), qS * b * P.Cl_p * bh), (slope(N, 5), qS * b * P.Cn_r * bh),
             (slope(M, 4), qS * c * P.Cm_q * ch), (slope(Z, 4), -qS * P.CL_q * ch),
             (slope(L, 0, True), qS * b * P.Cl_da), (slope(M, 1, True), qS * c * P.Cm_de),
             (slope(N, 2, True), qS * b * P.Cn_dr), (slope(Y, 2, True), qS * P.CY_dr)]
    for got, expected in cases:
        # Central differences of functions smooth on the 1e-4 scale: truncation ~1e-8 relative.
        assert got == pytest.approx(expected, rel=1e-6)


def test_kinematics_match_the_rotation_matrix():
    """(7.7)-(7.10) against d/dt of the body-to-NED rotation, R' = R [w]x, and hdot = -(R v)_down."""
    rng = np.random.default_rng(4)
    for _ in range(20):
        x = np.concatenate([rng.uniform(-30, 30, 3), rng.uniform(-1, 1, 3),
                            rng.uniform([-1.2, -1.2, -3], [1.2, 1.2, 3]), [1000.0]])
        angles_dot = eom.kinematics(x)[:3]
        R = lambda ang: Rotation.from_euler("ZYX", ang[::-1]).as_matrix()  # noqa: E731
        h = 1e-6
        Rdot = (R(x[6:9] + h * angles_dot) - R(x[6:9] - h * angles_dot)) / (2 * h)
        p, q, r = x[3:6]
        # Central difference of a smooth rotation, step 1e-6: truncation ~1e-11, rounding ~1e-10.
        np.testing.assert_allclose(Rdot, R(x[6:9]) @ [[0, -r, q], [r, 0, -p], [-q, p, 0]], atol=1e-8)
        assert eom.kinematics(x)[3] == pytest.approx(-(R(x[6:9]) @ x[:3])[2], rel=1e-12, abs=1e-12)


def test_rhs_rejects_wrong_shapes():
    with pytest.raises(ValueError, match=r"\[u v w p q r phi theta psi h\]"):
        eom.rhs(P, np.zeros(9), np.zeros(4), RHO)
    with pytest.raises(ValueError, match=r"\[da de dr thrust_n\]"):
        eom.rhs(P, np.ones(10), np.zeros(3), RHO)


def test_level_trim_at_cruise_is_inside_the_thesis_ranges():
    """The chosen S, c trim at 40 m/s, 1000 m with alpha 2-5 deg (Fig. 7.4), thrust 20-140 N (Fig. 7.6)."""
    V = 40.0

    def residual(z):
        alpha, de, T = z
        x = np.array([V * math.cos(alpha), 0, V * math.sin(alpha), 0, 0, 0, 0, alpha, 0, 1000.0])
        return eom.rhs(P, x, [0, de, 0, T], RHO)[[0, 2, 4]]

    z, info, ok, msg = fsolve(residual, [0.05, 0.2, 80.0], full_output=True)
    assert ok == 1, msg
    alpha, de, T = z
    assert math.radians(2) <= alpha <= math.radians(5)
    assert 20.0 <= T <= 140.0
    # Cm0 > 0 and Cm_de < 0: trimming needs a positive (trailing-edge-down) elevator, in range.
    assert 0 < de < P.elevator_max_rad
