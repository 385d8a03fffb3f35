"""RTAC (5.31)-(5.41), Table 5.1: the solved equations of motion, SDCs, Jacobian, energy."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sdc_checks import (
    assert_balanced,
    assert_euler_view,
    assert_exact_sdcs,
    assert_jacobian_is_the_finite_difference,
)

from flightfaux.models import rtac
from flightfaux.models.base import numerical_jacobian

MODEL = rtac.model()
P = MODEL.params
Mt = P["M_kg"] + P["m_kg"]
I = P["J_kgm2"] + P["m_kg"] * P["e_m"] ** 2
me = P["m_kg"] * P["e_m"]
k, b = P["k_n_per_m"], P["b_n_s_per_m"]

# |x_i| <= 5 in SI units; theta = 0, where A2-A4 divide by x3, is drawn on purpose.
box = st.floats(-5.0, 5.0, allow_nan=False)
states = st.tuples(box, box, st.one_of(st.just(0.0), box), box).map(np.array)


@settings(max_examples=200, deadline=None)
@given(x=states, u=box, d=box)
def test_f_solves_the_equations_of_motion(x, u, d):
    qdd, thdd = MODEL.rhs(x, [u], [d])[[1, 3]]
    s, c = np.sin(x[2]), np.cos(x[2])
    # (5.31) and (5.32), each moved to one side; rounding is relative to the terms' size.
    terms_31 = [Mt * qdd, b * x[1], k * x[0], me * thdd * c, -me * x[3] ** 2 * s, -d]
    terms_32 = [I * thdd, me * qdd * c, -u]
    assert_balanced(terms_31, terms_32)
    assert MODEL.rhs(x, [u], [d])[[0, 2]] == pytest.approx(x[[1, 3]])


@settings(max_examples=200, deadline=None)
@given(x=states, u=box, d=box)
def test_exact_sdcs_reproduce_f(x, u, d):
    assert MODEL.exact == {"A1", "A2", "A3", "A4"}
    assert_exact_sdcs(MODEL, x, u, d, sorted(MODEL.exact))


@settings(max_examples=200, deadline=None)
@given(x=states)
def test_analytic_jacobian_matches_finite_differences(x):
    assert_jacobian_is_the_finite_difference(MODEL, x)  # entries up to ~1e3 here


@settings(max_examples=200, deadline=None)
@given(x=states, u=box, d=box)
def test_energy_balance(x, u, d):
    # E = (M+m) qdot^2/2 + m e cos(theta) qdot thetadot + (J + m e^2) thetadot^2/2 + k q^2/2
    # (the Lagrangian's energy of (5.31), (5.32)); dE/dt = -b qdot^2 + d qdot + tau thetadot.
    s, c = np.sin(x[2]), np.cos(x[2])
    grad_E = np.array([k * x[0], Mt * x[1] + me * c * x[3], -me * s * x[1] * x[3],
                       me * c * x[1] + I * x[3]])
    terms = grad_E * MODEL.rhs(x, [u], [d])
    power = -b * x[1] ** 2 + d * x[1] + u * x[3]
    assert abs(terms.sum() - power) <= 1e-10 * (1 + np.abs(terms).sum())


def test_linearisation_at_origin():
    J0 = numerical_jacobian(lambda z: MODEL.rhs(z, [0.0], [0.0]), np.zeros(4))
    for name in MODEL.parameterizations:
        # Every SDC (with sin(x3)/x3 -> 1) is continuous at 0, so A(0) is the Jacobian.
        assert np.allclose(MODEL.A_continuous(np.zeros(4), name=name), J0, rtol=1e-7, atol=1e-7)
    # The arm is free at the origin (double zero eigenvalue) and the cart is a spring
    # whose effective mass is (M+m)(1 - eps^2): det(sI - A) = s^2 (s^2 + b' s + k').
    eps2 = P["eps"] ** 2
    b_eff, k_eff = b / (Mt * (1 - eps2)), k / (Mt * (1 - eps2))
    for s in (1.0, -3.0, 2.0j, 0.5 + 7.0j):
        char = np.linalg.det(s * np.eye(4) - J0)
        assert char == pytest.approx(s ** 2 * (s ** 2 + b_eff * s + k_eff), rel=1e-7)
    assert eps2 == pytest.approx(me ** 2 / (I * Mt))


# Which rows factor x4^2 sin(x3) by x3 in (5.37)-(5.39): (x2' row, x4' row).
BY_THETA = {"A2": (False, True), "A3": (True, False), "A4": (True, True)}


@pytest.mark.parametrize("name", sorted(BY_THETA))
def test_division_by_theta_has_its_limit(name):
    # At x3 = 0 the theta column must hold the limits sin(x3)/x3 -> 1:
    # m e x4^2 / ((1 - eps^2)(M+m)) and -eps^2 x4^2 / (1 - eps^2), and be
    # continuous: at x3 = 1e-7 it differs by O(x3^2) ~ 1e-14 relative.
    x = np.array([0.03, -0.2, 0.0, 4.0])
    eps2 = P["eps"] ** 2
    row2, row4 = BY_THETA[name]
    limit = [0.0, row2 * me * x[3] ** 2 / ((1 - eps2) * Mt), 0.0, -row4 * eps2 * x[3] ** 2 / (1 - eps2)]
    A0 = MODEL.A_continuous(x, name=name)
    assert A0[:, 2] == pytest.approx(limit, rel=1e-12)
    assert MODEL.A_continuous(x + [0, 0, 1e-7, 0], name=name)[:, 2] == pytest.approx(limit, rel=1e-10)


def test_sdcs_are_distinct_factorisations():
    # Away from theta = 0 and thetadot = 0 the four SDCs are four different matrices.
    x = rtac.X0 + [0, 0, 0, 1.0]
    mats = [MODEL.A_continuous(x, name=n) for n in ("A1", "A2", "A3", "A4")]
    for i in range(4):
        for j in range(i + 1, 4):
            assert not np.allclose(mats[i], mats[j])


def test_measurements_and_command_output():
    x = np.array([0.1, 0.2, 0.3, 0.4])
    assert rtac.C_CART @ x == pytest.approx([0.1])
    assert rtac.C_ARM @ x == pytest.approx([0.3])
    assert rtac.C_CART_ARM @ x == pytest.approx([0.1, 0.3])
    assert MODEL.H @ x == pytest.approx([0.1])
    assert np.array_equal(MODEL.C(x), np.eye(4))
    assert np.array_equal(rtac.model(C=rtac.C_ARM).C(x), rtac.C_ARM)


@settings(max_examples=100, deadline=None)
@given(x=states, u=box, d=box)
def test_euler_view(x, u, d):
    assert_euler_view(MODEL, rtac.TS_S, x, u, d, sorted(MODEL.exact))


def test_factory_overrides_and_errors():
    m = rtac.model(k_n_per_m=100.0, b_n_s_per_m=0.0)
    assert m.params["k_n_per_m"] == 100.0 and m.params["b_n_s_per_m"] == 0.0
    # Cart alone at theta = pi/2 (cos = 0, decoupled): qddot = -k q / (M + m).
    assert m.rhs([0.1, 0.0, np.pi / 2, 0.0], [0.0])[1] == pytest.approx(-100.0 * 0.1 / Mt)
    with pytest.raises(TypeError, match="mass_kg"):
        rtac.model(mass_kg=1.0)
    with pytest.raises(ValueError, match="J_kgm2 must be positive"):
        rtac.model(J_kgm2=0.0)
    with pytest.raises(ValueError, match="b_n_s_per_m must be non-negative"):
        rtac.model(b_n_s_per_m=-1.0)
