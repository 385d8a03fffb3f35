"""The inner (7.17)-(7.25) and outer (7.28)-(7.30) SDC models against the equations of motion."""


import numpy as np
import pytest
from envelope import envelope_states

from flightfaux.models.tactical_uav import eom, sdc
from flightfaux.models.tactical_uav.parameters import TacticalUAV, isa_density_kgpm3

P = TacticalUAV()
RHO = isa_density_kgpm3(1000.0)


def scale(f):
    """Size of the terms that make up f: the tolerances below are relative to it."""
    return np.abs(f) + 1.0


def test_inner_sdc_is_exact_when_alphadot_equals_q():
    """A_in x + B_in u + d_in reproduces (7.1)-(7.6) with the exact (7.11) to rounding."""
    for x, u in envelope_states(300, seed=10):
        x_in, phi, theta = x[:6], x[6], x[7]
        A, B = sdc.inner_matrices(P, x_in, RHO)
        d = sdc.inner_disturbance(P, phi, theta)
        f = eom.dynamics(P, x_in, u, RHO, d[:3], alphadot_rps=x_in[4])
        # Sums of ~10 terms each below ~1e3: 1e-13 relative to the terms is rounding.
        assert np.all(np.abs(A @ x_in + B @ u + d - f) <= 1e-13 * scale(f) * 10)


def test_inner_sdc_error_is_exactly_the_alphadot_approximation():
    """Against the consistent alphadot the residual is d(xdot)/d(alphadot) (alphadot - q), no more.

    It vanishes in steady flight (alphadot = q = 0) and is bounded over the envelope by
    |dwdot| <= qbar_max S CL_alphadot c/(2 u0)/m |alphadot - q| and
    |dqdot| <= qbar_max S c Cm_alphadot c/(2 u0)/Jyy |alphadot - q|, at 83 m/s.
    """
    qS_max = 0.5 * RHO * P.max_speed_mps ** 2 * P.wing_area_m2
    bound_w = qS_max * P.CL_alphadot * P.c_over_2u0_s / P.mass_kg           # ~0.40 m/s^2 per rad/s
    bound_q = qS_max * P.chord_m * abs(P.Cm_alphadot) * P.c_over_2u0_s / P.Jyy_kgm2  # ~1.7
    for x, u in envelope_states(300, seed=11):
        x_in, phi, theta = x[:6], x[6], x[7]
        A, B = sdc.inner_matrices(P, x_in, RHO)
        d = sdc.inner_disturbance(P, phi, theta)
        f = eom.dynamics(P, x_in, u, RHO, d[:3])
        Vuw2 = x_in[0] ** 2 + x_in[2] ** 2
        alphadot = (x_in[0] * f[2] - x_in[2] * f[0]) / Vuw2
        residual = f - (A @ x_in + B @ u + d)
        expected = eom.alphadot_sensitivity(P, x_in, RHO) * (alphadot - x_in[4])
        # Rounding of sums of ~10 terms of size |f| at most.
        assert np.all(np.abs(residual - expected) <= 1e-12 * scale(f))
        slip = abs(alphadot - x_in[4])
        assert abs(residual[0]) <= bound_w * slip and abs(residual[2]) <= bound_w * slip
        assert abs(residual[4]) <= bound_q * slip


def thesis_inner_matrices(x_in):
    """(7.19)-(7.23) as printed, read with alpha = w/u, beta = v/u and V = |(u, v, w)|.

    Corrected where the print is wrong (c8's sign, 1/m for the thrust) and with the
    gyroscopic pitch terms this project adds; so only the exact trigonometry differs.
    """
    u, v, w, p, q, r = x_in
    V = np.linalg.norm(x_in[:3])
    alpha = w / u
    m, S, b, c, u0, Jyy = P.mass_kg, P.wing_area_m2, P.span_m, P.chord_m, P.u0_mps, P.Jyy_kgm2
    qS = 0.5 * RHO * V * V * S
    rVS = 0.5 * RHO * V * S
    c1, c2, c3, c4, c5, c6, c7, c8, c9 = P.inertia_constants
    A11 = [[rVS * (-P.CD0 - P.CD_alpha * alpha) / m, 0, qS * (P.CL_alpha * alpha + P.CL0) / (m * u)],
           [0, qS * P.CY_beta / (m * u), 0],
           [rVS * (-P.CD0 * alpha - P.CL0) / m, 0, qS * (-P.CD_alpha * alpha - P.CL_alpha) / (m * u)]]
    A12 = [[0, qS * c * (P.CL_q + P.CL_alphadot) * alpha / (2 * m * u0) - w, v],
           [qS * b * P.CY_p / (2 * m * u0) + w, 0, qS * b * P.CY_r / (2 * m * u0) - u],
           [-v, qS * c * (-P.CL_q - P.CL_alphadot) / (2 * m * u0) + u, 0]]
    A21 = [[0, qS * b * (c3 * P.Cl_beta + c4 * P.Cn_beta) / u0, 0],
           [rVS * c * P.Cm0 / Jyy, 0, qS * c * P.Cm_alpha / (Jyy * u)],
           [0, qS * b * (c4 * P.Cl_beta + c9 * P.Cn_beta) / u0, 0]]
    A22 = [[qS * b * b * (c3 * P.Cl_p + c4 * P.Cn_p) / (2 * u0) + c2 * q, 0,
            qS * b * b * (c3 * P.Cl_r + c4 * P.Cn_r) / (2 * u0) + c1 * q],
           [-c6 * p, qS * c * c * (P.Cm_q + P.Cm_alphadot) / (2 * Jyy * u0), c5 * p + c6 * r],
           [qS * b * b * (c4 * P.Cl_p + c9 * P.Cn_p) / (2 * u0) + c8 * q, 0,
            qS * b * b * (c4 * P.Cl_r + c9 * P.Cn_r) / (2 * u0) - c2 * q]]
    B = [[0, qS * (P.CL_de * alpha - P.CD_de) / m, 0, 1 / m],
         [0, 0, qS * P.CY_dr / m, 0],
         [0, qS * (-P.CL_de - P.CD_de * alpha) / m, 0, 0],
         [qS * b * (c3 * P.Cl_da + c4 * P.Cn_da), 0, qS * b * (c3 * P.Cl_dr + c4 * P.Cn_dr), 0],
         [0, qS * c * P.Cm_de / Jyy, 0, 0],
         [qS * b * (c4 * P.Cl_da + c9 * P.Cn_da), 0, qS * b * (c4 * P.Cl_dr + c9 * P.Cn_dr), 0]]
    return np.block([[np.array(A11), np.array(A12)], [np.array(A21), np.array(A22)]]), np.array(B)


def test_inner_sdc_reduces_to_the_printed_matrices():
    """Equal to (7.19)-(7.23) at alpha = beta = 0 and u = u0; apart by O(angle^2) near it."""
    rates = np.array([0.3, -0.2, 0.4])
    x0 = np.concatenate([[P.u0_mps, 0.0, 0.0], rates])
    for mine, printed in zip(sdc.inner_matrices(P, x0, RHO), thesis_inner_matrices(x0)):
        np.testing.assert_allclose(mine, printed, rtol=1e-13, atol=1e-13)

    def gap(eps):
        x = np.concatenate([P.u0_mps * np.array([1.0, eps, eps]), rates])
        return max(np.max(np.abs(mine - printed)) / np.max(np.abs(printed))
                   for mine, printed in zip(sdc.inner_matrices(P, x, RHO), thesis_inner_matrices(x)))

    # Second order: halving the angles quarters the gap (3.5-4.5 allows the O(eps^3) remainder).
    assert 3.5 < gap(0.02) / gap(0.01) < 4.5


def test_inner_model_follows_the_pseudo_linear_contract():
    model = sdc.inner_model(P, RHO)
    assert model.n == 6 and model.m == 4 and model.p == 6
    assert model.exact == frozenset()  # alphadot ~ q: not an exact factorisation
    np.testing.assert_array_equal(model.H, np.eye(6))
    for x, u in envelope_states(20, seed=12):
        x_in, phi, theta = x[:6], x[6], x[7]
        d = sdc.inner_disturbance(P, phi, theta)
        np.testing.assert_array_equal(model.D1(x_in), np.eye(6))
        A, B = sdc.inner_matrices(P, x_in, RHO)
        np.testing.assert_array_equal(model.A(x_in), A)
        np.testing.assert_array_equal(model.B(x_in), B)
        x = np.concatenate([x_in, [phi, theta, 0.3, 1000.0]])
        # f is the first six rows of eom.rhs, gravity arriving through d_in.
        np.testing.assert_allclose(model.rhs(x_in, u, d), eom.rhs(P, x, u, RHO)[:6],
                                   rtol=1e-13, atol=1e-12)
        d_extra = d + np.array([0, 0, 0, 0.1, -0.2, 0.3])  # D1 = I6 for the rate rows too
        np.testing.assert_allclose(model.rhs(x_in, u, d_extra) - model.rhs(x_in, u, d),
                                   [0, 0, 0, 0.1, -0.2, 0.3], atol=1e-12)


def test_inner_matrices_need_forward_flight():
    with pytest.raises(ValueError, match="u > 0"):
        sdc.inner_matrices(P, [-5.0, 0, 1, 0, 0, 0], RHO)
    with pytest.raises(ValueError, match="rho_kgpm3"):
        sdc.inner_model(P, 0.0)


def test_outer_B_is_exact_for_the_kinematics():
    """B_out(phi, theta) u_out of (7.30) equals (7.7)-(7.10) exactly (the thesis's factorisation:
    A_out = 0, u among the inputs)."""
    for x, _ in envelope_states(50, seed=13):
        x_in, phi, theta = x[:6], x[6], x[7]
        x = np.concatenate([x_in, [phi, theta, 2.0, 1000.0]])
        expected = eom.rhs(P, x, np.zeros(4), RHO)[6:]
        # One product of ~3 factors per term: rounding only.
        np.testing.assert_allclose(sdc.outer_B(phi, theta) @ x_in, expected, rtol=1e-13, atol=1e-12)