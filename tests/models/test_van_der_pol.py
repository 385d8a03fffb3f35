"""Van der Pol oscillator (5.26)-(5.30), (5.62): factorisations, Jacobian, limit cycle."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from sdc_checks import (
    assert_euler_view,
    assert_exact_sdcs,
    assert_jacobian_is_the_finite_difference,
)

from flightfaux.models import van_der_pol
from flightfaux.models.base import numerical_jacobian

MODEL = van_der_pol.model()
MU, B = MODEL.params["mu"], MODEL.params["b"]

# The oscillator's usual operating box; no SDC of this plant has a singularity.
box = st.floats(-5.0, 5.0, allow_nan=False)
states = st.tuples(box, box).map(np.array)


@settings(max_examples=200, deadline=None)
@given(x=states, u=box, d=box)
def test_exact_sdcs_reproduce_f(x, u, d):
    assert MODEL.exact == {"A1", "A2"}
    assert_exact_sdcs(MODEL, x, u, d, sorted(MODEL.exact))


def test_jacobian_model_is_not_exact():
    x = van_der_pol.X0
    assert "AJ" not in MODEL.exact
    # Euler's theorem for the cubic term c(x) = -mu x1^2 x2: (dc/dx) x = 3 c(x), so
    # AJ(x) x - f(x) = 2 c(x), -5.4 at X0: far from rounding.
    miss = MODEL.pseudo_linear_rhs(x, [0.0], name="AJ") - MODEL.rhs(x, [0.0])
    assert miss == pytest.approx([0.0, -2 * MU * x[0] ** 2 * x[1]], rel=1e-12)


@settings(max_examples=200, deadline=None)
@given(x=states)
def test_analytic_jacobian_matches_finite_differences(x):
    assert_jacobian_is_the_finite_difference(MODEL, x)


def test_linearisation_at_origin_is_an_unstable_focus():
    J0 = numerical_jacobian(lambda z: MODEL.rhs(z, [0.0]), np.zeros(2))
    for name in MODEL.parameterizations:
        # Every SDC is continuous, so A(0) is the Jacobian at the origin (finite
        # differences of a cubic-term f are accurate to ~1e-10).
        assert np.allclose(MODEL.A_continuous(np.zeros(2), name=name), J0, atol=1e-8)
    # Characteristic polynomial s^2 - mu s + 1: eigenvalues mu/2 +- i sqrt(1 - mu^2/4).
    eig = np.sort_complex(np.linalg.eigvals(J0))
    expected = np.array([MU / 2 - 1j * np.sqrt(1 - MU ** 2 / 4), MU / 2 + 1j * np.sqrt(1 - MU ** 2 / 4)])
    assert np.allclose(eig, expected, atol=1e-8)


@settings(max_examples=200, deadline=None)
@given(x=states, u=box, d=box)
def test_energy_rate(x, u, d):
    # E = (q^2 + qdot^2)/2 changes by the negative damping mu (1 - q^2) qdot^2,
    # the input's power b qdot u and the disturbance's q d.
    E_dot = x @ MODEL.rhs(x, [u], [d])
    expected = MU * (1 - x[0] ** 2) * x[1] ** 2 + B * x[1] * u + x[0] * d
    assert E_dot == pytest.approx(expected, rel=1e-9, abs=1e-9 * (1 + abs(expected)))


def test_unforced_motion_settles_on_the_amplitude_two_limit_cycle():
    # Averaging theory: amplitude a obeys a' = mu a (1 - a^2/4)/2, so a -> 2 with rate mu;
    # from X0 (a ~ 3.6) the transient is ~1.6 exp(-mu t) ~ 2e-4 at 60 s, and the
    # second-order correction to the amplitude is ~mu^2/96 ~ 2e-4: 2e-3 bounds both.
    sol = solve_ivp(lambda t, x: MODEL.rhs(x, [0.0]), (0.0, 80.0), van_der_pol.X0,
                    rtol=1e-8, atol=1e-10, dense_output=True)
    q = sol.sol(np.linspace(60.0, 80.0, 4001))[0]
    assert abs(np.abs(q).max() - 2.0) < 2e-3


def test_disturbance_is_unmatched_and_outputs_pick_q():
    # Unmatched (5.62): D1 is not in the range of B, so u cannot cancel d directly.
    assert np.linalg.matrix_rank(np.hstack([MODEL.B(van_der_pol.X0), MODEL.D1(van_der_pol.X0)])) == 2
    x = np.array([0.7, -1.3])
    assert MODEL.H @ x == pytest.approx([x[0]])
    assert MODEL.C(x) @ x == pytest.approx([x[0]])


@settings(max_examples=100, deadline=None)
@given(x=states, u=box, d=box)
def test_euler_view(x, u, d):
    assert_euler_view(MODEL, van_der_pol.TS_S, x, u, d, sorted(MODEL.exact))


def test_factory_overrides_and_errors():
    m = van_der_pol.model(mu=0.5, b=2.0)
    assert m.params == {"mu": 0.5, "b": 2.0}
    assert m.rhs([2.0, 1.0], [1.0])[1] == pytest.approx(-2.0 + 0.5 * (1 - 2.0 ** 2) * 1.0 + 2.0 * 1.0)
    with pytest.raises(TypeError, match="nu"):
        van_der_pol.model(nu=0.1)
    with pytest.raises(ValueError, match="mu must be positive"):
        van_der_pol.model(mu=0.0)
    with pytest.raises(ValueError, match="b must be non-zero"):
        van_der_pol.model(b=0.0)
