"""Rotating disc (4.8): factorisation, Jacobian, closed-form thrust response, controllability."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad_vec

from flightfaux.models import rotating_disc
from flightfaux.models.base import numerical_jacobian

vec4 = st.lists(st.floats(-5.0, 5.0, allow_nan=False), min_size=4, max_size=4).map(np.array)
scalar = st.floats(-5.0, 5.0, allow_nan=False)
time_s = st.floats(0.0, 100.0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(x=vec4, u=scalar, t=time_s)
def test_exact_sdc(x, u, t):
    model = rotating_disc.model()
    # One product of O(1) numbers per row: round-off ~1e-15, 1e-9 relative leaves margin.
    np.testing.assert_allclose(model.pseudo_linear_rhs(x, [u], t=t), model.rhs(x, [u], t=t),
                               rtol=1e-9, atol=1e-9)


@settings(max_examples=50, deadline=None)
@given(x=vec4, t=time_s)
def test_jacobian_is_A(x, t):
    model = rotating_disc.model()
    J = numerical_jacobian(lambda z: model.rhs(z, [0.0], t=t), x)
    np.testing.assert_allclose(model.A(x, t), J, atol=1e-7)   # linear: exact up to round-off


@pytest.mark.parametrize("omega", [0.5, 1.0, 3.0])
def test_constant_thrust_from_rest_matches_the_closed_form(omega):
    model = rotating_disc.model(omega_rad_s=omega)
    u, dt = 0.7, 0.005
    period = 2 * np.pi / omega
    steps = int(round(period / dt))
    dt = period / steps
    x = rotating_disc.X0.copy()
    for k in range(steps):
        x = model.step(x, [u], t=k * dt, dt=dt)
    # Thrust turning a full circle: velocity back to zero, x back, y on by 2 pi u / omega^2.
    expected = rotating_disc.X0 + np.array([0.0, 0.0, 2 * np.pi * u / omega**2, 0.0])
    # RK4's global error is O((omega dt)^4) <= 5e-8 relative (~1e-11 observed); a wrong
    # sign or phase in B(t) would miss by O(1).
    np.testing.assert_allclose(x, expected, atol=1e-7)


def test_uniformly_controllable_over_one_revolution_and_observable_through_C():
    model = rotating_disc.model()
    period = 2 * np.pi / model.params["omega_rad_s"]

    def gramian_integrand(s):
        Phi = np.eye(4) + model.A(np.zeros(4)) * (period - s)   # exact: A^2 = 0
        b = Phi @ model.B(np.zeros(4), s)
        return b @ b.T

    W, _ = quad_vec(gramian_integrand, 0.0, period)
    # Smallest eigenvalue ~0.5 for omega = 1 rad/s; 1e-3 is far above quadrature error.
    assert np.linalg.eigvalsh(W).min() > 1e-3
    A, C = model.A(np.zeros(4)), model.C(np.zeros(4))
    assert np.linalg.matrix_rank(np.vstack([C, C @ A])) == 4


def test_parameters_and_euler_view():
    model = rotating_disc.model()
    assert model.params == {"omega_rad_s": 1.0}
    with pytest.raises(TypeError, match="omega\\b"):
        rotating_disc.model(omega=2.0)
    x, u, t, Ts = rotating_disc.X0, np.array([0.3]), 0.8, 0.05
    discrete = model.euler(Ts)
    np.testing.assert_allclose(discrete.step(x, u, t=t), x + Ts * model.rhs(x, u, t=t), rtol=1e-12)
    np.testing.assert_allclose(discrete.B(x, t), Ts * model.B(x, t), rtol=1e-12)
