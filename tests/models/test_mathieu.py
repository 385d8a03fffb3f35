"""Mathieu equation (4.5)-(4.7), (4.29): factorisation, Jacobian, and Floquet theory."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.special import mathieu_a, mathieu_b

from flightfaux.models import mathieu
from flightfaux.models.base import numerical_jacobian

vec2 = st.lists(st.floats(-5.0, 5.0, allow_nan=False), min_size=2, max_size=2).map(np.array)
scalar = st.floats(-5.0, 5.0, allow_nan=False)
time_s = st.floats(0.0, 100.0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(x=vec2, u=scalar, d=scalar, t=time_s)
def test_exact_sdc(x, u, d, t):
    model = mathieu.model()
    f = model.rhs(x, [u], [d], t)
    # Two products of O(1)-O(10) numbers; round-off ~1e-15, 1e-9 relative leaves margin.
    np.testing.assert_allclose(model.pseudo_linear_rhs(x, [u], [d], t), f, rtol=1e-9, atol=1e-9)
    # (4.5) written out: qddot = -(alpha + beta cos(omega t)) q + b u.
    np.testing.assert_allclose(f, [x[1] + d, -(1 + np.cos(2 * t)) * x[0] + u], rtol=1e-9,
                               atol=1e-9)


@settings(max_examples=50, deadline=None)
@given(x=vec2, t=time_s)
def test_jacobian_is_A(x, t):
    model = mathieu.model()
    J = numerical_jacobian(lambda z: model.rhs(z, [0.0], [0.0], t), x)
    # Linear in x: central differences exact up to round-off / step (~1e-10).
    np.testing.assert_allclose(model.A(x, t), J, atol=1e-7)


def monodromy(model, period_s):
    """State-transition matrix over one period, by an independent adaptive integrator."""
    def rhs(t, flat):
        return (model.A(np.zeros(2), t) @ flat.reshape(2, 2)).ravel()
    sol = solve_ivp(rhs, (0.0, period_s), np.eye(2).ravel(), rtol=1e-11, atol=1e-12)
    return sol.y[:, -1].reshape(2, 2)


def test_open_loop_is_parametrically_unstable_as_fig_4_1_shows():
    model = mathieu.model()
    p = model.params
    # In Mathieu's form y'' + (a - 2 q cos 2 tau) y = 0 with tau = omega t / 2.
    a = 4 * p["alpha"] / p["omega_rad_s"] ** 2
    q = 2 * p["beta"] / p["omega_rad_s"] ** 2
    assert mathieu_b(1, q) < a < mathieu_a(1, q)   # inside the first instability tongue
    Phi = monodromy(model, 2 * np.pi / p["omega_rad_s"])
    # Liouville: det Phi = exp(integral of trace A) = 1; integrator tolerance 1e-11.
    assert abs(np.linalg.det(Phi) - 1.0) < 1e-8
    assert np.abs(np.linalg.eigvals(Phi)).max() > 1.1


def test_outside_the_tongues_the_multipliers_lie_on_the_unit_circle():
    model = mathieu.model(alpha=2.0)   # a = 2 lies between the first and second tongues
    assert mathieu_a(1, 0.5) < 2.0 < mathieu_b(2, 0.5)
    Phi = monodromy(model, np.pi)
    # Multipliers of a stable Hamiltonian 2x2 are a conjugate pair of modulus 1.
    np.testing.assert_allclose(np.abs(np.linalg.eigvals(Phi)), 1.0, atol=1e-8)


def test_disturbance_output_and_parameters():
    model = mathieu.model()
    np.testing.assert_array_equal(model.D1(mathieu.X0), [[1.0], [0.0]])
    np.testing.assert_array_equal(model.H, [[1.0, 0.0]])
    np.testing.assert_array_equal(model.C(mathieu.X0), [[1.0, 0.0]])
    assert model.params == dict(alpha=1.0, beta=1.0, b=1.0, omega_rad_s=2.0)
    with pytest.raises(TypeError, match="gamma"):
        mathieu.model(gamma=1.0)


def test_euler_view_is_x_plus_Ts_f():
    model = mathieu.model()
    discrete = model.euler(mathieu.TS_S)
    x, u, d, t = mathieu.X0_TRACKING, np.array([0.5]), np.array([0.2]), 1.3
    np.testing.assert_allclose(discrete.step(x, u, d, t), x + 0.01 * model.rhs(x, u, d, t),
                               rtol=1e-12)
    np.testing.assert_allclose(discrete.A(x, t), np.eye(2) + 0.01 * model.A(x, t), rtol=1e-12)
