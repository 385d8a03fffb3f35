"""Two-mass system (3.63)-(3.65): the matrices against the equations of motion,
the flexible mode, and momentum and energy."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flightfaux.models import two_mass
from flightfaux.models.base import numerical_jacobian

M1, M2, K, B = 1.0, 0.5, 2.0, 0.3
vec4 = st.lists(st.floats(-5.0, 5.0, allow_nan=False), min_size=4, max_size=4).map(np.array)
scalar = st.floats(-5.0, 5.0, allow_nan=False)


def equations_of_motion(x, f, d):
    """(3.63), (3.64) solved for the accelerations."""
    q1, q1dot, q2, q2dot = x
    q1ddot = (d - B * (q1dot - q2dot) - K * (q1 - q2)) / M1
    q2ddot = (f - B * (q2dot - q1dot) - K * (q2 - q1)) / M2
    return np.array([q1dot, q1ddot, q2dot, q2ddot])


@settings(max_examples=200, deadline=None)
@given(x=vec4, f=scalar, d=scalar)
def test_model_is_the_equations_of_motion(x, f, d):
    model = two_mass.model()
    truth = equations_of_motion(x, f, d)
    # Sums of a few O(10) products: round-off ~1e-14; 1e-9 relative leaves margin.
    np.testing.assert_allclose(model.rhs(x, [f], [d]), truth, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(model.pseudo_linear_rhs(x, [f], [d]), truth, rtol=1e-9, atol=1e-9)


def test_jacobian_is_A():
    model = two_mass.model()
    x = two_mass.X0
    J = numerical_jacobian(lambda z: model.rhs(z, [0.0], [0.0]), x)
    # Central differences of a linear map are exact up to round-off / step (~1e-10).
    np.testing.assert_allclose(model.A(x), J, atol=1e-7)


def test_flexible_mode_frequency_and_damping():
    eigs = np.linalg.eigvals(two_mass.model().A(np.zeros(4)))
    rigid = eigs[np.abs(eigs) < 1e-6]
    flexible = eigs[np.abs(eigs) >= 1e-6]
    assert rigid.size == 2 and flexible.size == 2
    inv_mass = 1 / M1 + 1 / M2
    omega_n = np.sqrt(K * inv_mass)
    zeta = B * inv_mass / (2 * omega_n)
    # Eigenvalues of a well-conditioned 4x4: accurate to ~1e-12.
    np.testing.assert_allclose(np.abs(flexible), omega_n, rtol=1e-9)
    np.testing.assert_allclose(-flexible.real / np.abs(flexible), zeta, rtol=1e-9)
    # The thesis's 2.45 rad/s, printed to two decimals, is |lambda| = omega_n.
    assert abs(omega_n - 2.45) < 0.005


@settings(max_examples=100, deadline=None)
@given(x=vec4)
def test_momentum_is_conserved_and_energy_dissipated_when_unforced(x):
    xdot = two_mass.model().rhs(x, [0.0], [0.0])
    momentum_rate = M1 * xdot[1] + M2 * xdot[3]
    energy_rate = (M1 * x[1] * xdot[1] + M2 * x[3] * xdot[3]
                   + K * (x[0] - x[2]) * (x[1] - x[3]))
    # Cancellation of O(10) terms: round-off ~1e-14.
    assert abs(momentum_rate) < 1e-12
    np.testing.assert_allclose(energy_rate, -B * (x[1] - x[3]) ** 2, atol=1e-12)


def test_outputs_and_parameters():
    model = two_mass.model()
    np.testing.assert_array_equal(model.H, [[1.0, 0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(model.C(two_mass.X0), model.H)
    assert model.params == dict(m1_kg=M1, m2_kg=M2, k_n_per_m=K, b_n_s_per_m=B)
    with pytest.raises(TypeError, match="m3_kg"):
        two_mass.model(m3_kg=1.0)
    with pytest.raises(ValueError, match="masses must be positive"):
        two_mass.model(m2_kg=0.0)


def test_euler_view_is_x_plus_Ts_f():
    model = two_mass.model()
    discrete = model.euler(two_mass.TS_S)
    x, u, d = two_mass.X0, np.array([0.4]), np.array([-0.2])
    np.testing.assert_allclose(discrete.step(x, u, d), x + 0.1 * model.rhs(x, u, d), rtol=1e-12)
    np.testing.assert_allclose(discrete.D1(x), 0.1 * model.D1(x), rtol=1e-12)
