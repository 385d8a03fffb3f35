"""Chapter 2 LTI plants: ARE solutions against the printed ones, the thesis's
claims about Pf and P0, and (2.92) against the nonlinear cart-pendulum equations."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import solve_continuous_are

from flightfaux.models import lti
from flightfaux.models.base import numerical_jacobian

# Decimals the thesis prints each P with (the coarsest entry of the matrix);
# printed values may be truncated, so they lie within one unit of that decimal.
PRINTED_DECIMALS = {"2.30": 1, "2.31": 1, "2.41": 2, "2.63": 1, "2.92": 2}

box = st.floats(-5.0, 5.0, allow_nan=False)


def matrices(model):
    """(A, B) of a constant-matrix plant (evaluated anywhere, here at the origin)."""
    origin = np.zeros(model.n)
    return model.A(origin), model.B(origin)


def care(model):
    return solve_continuous_are(*matrices(model), np.eye(model.n), np.eye(model.m))


@pytest.mark.parametrize("eq", sorted(lti.THESIS_P))
def test_are_solution_matches_the_printed_one(eq):
    model = lti.plant(eq)
    P = care(model)
    A, B = matrices(model)
    # The solver's own residual, relative to the size of the terms.
    residual = A.T @ P + P @ A - P @ B @ B.T @ P + np.eye(model.n)
    assert np.abs(residual).max() < 1e-9 * max(1.0, np.abs(P).max() ** 2)
    assert np.all(np.abs(P - lti.THESIS_P[eq]) < 10.0 ** -PRINTED_DECIMALS[eq])


@pytest.mark.parametrize("eq, stable", [("2.30", True), ("2.31", False), ("2.41", False),
                                        ("2.63", False), ("2.96", False), ("2.92", False)])
def test_stability_as_the_thesis_states(eq, stable):
    eigs = np.linalg.eigvals(matrices(lti.plant(eq))[0])
    assert (eigs.real.max() < 0) == stable


def riccati_lhs(A, B, X):
    """A^T X + X A - X S X + R1 with S = B B^T and R1 = I, the left side of (2.35) and (2.58)."""
    return A.T @ X + X @ A - X @ B @ B.T @ X + np.eye(A.shape[0])


@pytest.mark.parametrize("eq, weight, satisfied", [("2.41", lti.THESIS_PF["2.43"], True),
                                                   ("2.41", lti.THESIS_PF["2.44"], False),
                                                   ("2.63", lti.THESIS_P0["2.65"], True),
                                                   ("2.63", lti.THESIS_P0["2.66"], False)])
def test_examples_2_2_and_2_4_weights_are_below_P_and_meet_or_miss_the_condition(eq, weight,
                                                                                  satisfied):
    model = lti.plant(eq)
    A, B = matrices(model)
    # The claim of both examples: weight < P, yet (2.35)/(2.58) may fail (n >= 2).
    assert np.linalg.eigvalsh(care(model) - weight).min() > 0
    # Margins are 0.46 and above (see eigenvalues), far from round-off.
    assert (np.linalg.eigvalsh(riccati_lhs(A, B, weight)).min() >= 0) == satisfied


def cart_pendulum_rhs(state, force_n, M=0.5, m=0.2, b=0.1, J=0.006, l=0.3, g=9.8):
    """Nonlinear cart-pendulum from Lagrange's equations, centre of mass at (x - l sin, l cos)."""
    _, xdot, theta, thetadot = state
    s, c = np.sin(theta), np.cos(theta)
    mass = np.array([[M + m, -m * l * c], [-m * l * c, J + m * l**2]])
    rhs = np.array([force_n - b * xdot - m * l * s * thetadot**2, m * g * l * s])
    xddot, thetaddot = np.linalg.solve(mass, rhs)
    return np.array([xdot, xddot, thetadot, thetaddot])


def test_pendulum_matrices_are_the_linearised_equations_of_motion():
    model = lti.plant("2.92")
    zero = np.zeros(4)
    A_fd = numerical_jacobian(lambda x: cart_pendulum_rhs(x, 0.0), zero)
    B_fd = numerical_jacobian(lambda u: cart_pendulum_rhs(zero, u[0]), np.zeros(1))
    # Central differences of a smooth function with step 1e-6: error ~1e-10.
    A, B = matrices(model)
    np.testing.assert_allclose(A, A_fd, atol=1e-7)
    np.testing.assert_allclose(B, B_fd, atol=1e-7)


def test_pendulum_parameters_are_table_2_1_and_overrides_are_checked():
    model = lti.inverted_pendulum()
    assert model.params == dict(cart_mass_kg=0.5, pendulum_mass_kg=0.2, friction_n_per_mps=0.1,
                                inertia_kg_m2=0.006, length_to_com_m=0.3, g_mps2=9.8)
    heavier = lti.inverted_pendulum(cart_mass_kg=1.0)
    assert matrices(heavier)[0][1, 1] != matrices(model)[0][1, 1]
    with pytest.raises(TypeError, match="cart_mass"):
        lti.inverted_pendulum(cart_mass=1.0)
    with pytest.raises(ValueError, match="choose one of"):
        lti.plant("2.99")


@pytest.mark.parametrize("eq", lti.PLANTS)
@settings(max_examples=50, deadline=None)
@given(data=st.data())
def test_exact_sdc_and_jacobian(eq, data):
    model = lti.plant(eq)
    x = np.array(data.draw(st.lists(box, min_size=model.n, max_size=model.n)))
    u = np.array([data.draw(box)])
    f = model.rhs(x, u)
    # One matrix product of O(1)-O(100) entries: round-off well below 1e-9 relative.
    np.testing.assert_allclose(model.pseudo_linear_rhs(x, u), f, rtol=1e-9, atol=1e-9)
    J = numerical_jacobian(lambda z: model.rhs(z, np.zeros(1)), x)
    # Linear f: central differences exact up to round-off eps |f| / step ~ 1e-8.
    np.testing.assert_allclose(model.A(x), J, rtol=1e-7, atol=1e-7)


@pytest.mark.parametrize("eq", lti.PLANTS)
def test_euler_view_is_x_plus_Ts_f(eq):
    model = lti.plant(eq)
    x = lti.X0.get(eq, np.linspace(1.0, -1.0, model.n))
    u, Ts = np.array([0.3]), 0.01
    discrete = model.euler(Ts)
    np.testing.assert_allclose(discrete.step(x, u), x + Ts * model.rhs(x, u), rtol=1e-12)
    np.testing.assert_allclose(discrete.A(x), np.eye(model.n) + Ts * model.A(x), rtol=1e-12)
