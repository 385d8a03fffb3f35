"""Ball and beam (6.17)-(6.22), Table 6.1: the six SDCs, the equations of motion, energy."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sdc_checks import assert_balanced, assert_euler_view, assert_exact_sdcs

from flightfaux.models import ball_beam
from flightfaux.models.base import numerical_jacobian

MODEL = ball_beam.model()
M, J, g = MODEL.params["M_kg"], MODEL.params["J_kgm2"], MODEL.params["g_mps2"]

# |x_i| <= 5 in SI units; theta = 0, where every SDC divides by x3, is drawn on purpose.
box = st.floats(-5.0, 5.0, allow_nan=False)
states = st.tuples(box, box, st.one_of(st.just(0.0), box), box).map(np.array)


@settings(max_examples=200, deadline=None)
@given(x=states, u=box, d=box)
def test_f_solves_the_equations_of_motion(x, u, d):
    qdd, thdd = MODEL.rhs(x, [u], [d])[[1, 3]]
    q, qdot, th, thdot = x
    # (6.17) with the disturbance added to qddot, and (6.18), each moved to one side.
    terms_17 = [qdd, g * np.sin(th), -q * thdot ** 2, -d]
    terms_18 = [(M * q ** 2 + J) * thdd, 2 * M * q * qdot * thdot, M * g * q * np.cos(th), -u]
    assert_balanced(terms_17, terms_18)
    assert MODEL.rhs(x, [u], [d])[[0, 2]] == pytest.approx(x[[1, 3]])


@settings(max_examples=200, deadline=None)
@given(x=states, u=box, d=box)
def test_exact_sdcs_reproduce_f(x, u, d):
    assert MODEL.exact == {f"A{i}" for i in range(1, 7)} == set(MODEL.parameterizations)
    assert_exact_sdcs(MODEL, x, u, d, MODEL.parameterizations)


@settings(max_examples=200, deadline=None)
@given(x=states, u=box, d=box)
def test_energy_balance(x, u, d):
    # E = M qdot^2/2 + (M q^2 + J) thetadot^2/2 + M g q sin(theta) (the Lagrangian's
    # energy of (6.17), (6.18)); the torque's power is tau thetadot, and d, an
    # acceleration of the ball, adds M d qdot.
    q, qdot, th, thdot = x
    grad_E = np.array([M * q * thdot ** 2 + M * g * np.sin(th), M * qdot,
                       M * g * q * np.cos(th), (M * q ** 2 + J) * thdot])
    terms = grad_E * MODEL.rhs(x, [u], [d])
    power = u * thdot + M * d * qdot
    assert abs(terms.sum() - power) <= 1e-10 * (1 + np.abs(terms).sum())


def test_linearisation_at_origin():
    J0 = numerical_jacobian(lambda z: MODEL.rhs(z, [0.0], [0.0]), np.zeros(4))
    # Small-angle ball and beam: qddot = -g theta, J thetaddot = -M g q.
    linear = np.array([[0, 1, 0, 0], [0, 0, -g, 0], [0, 0, 0, 1], [-M * g / J, 0, 0, 0]])
    # Finite differences of f (entries up to M g / J ~ 1e5) are good to ~1e-9 relative.
    assert np.allclose(J0, linear, rtol=1e-7, atol=1e-7)
    for name in MODEL.parameterizations:
        # Each SDC is continuous at 0 (sin(x3)/x3 -> 1), so A(0) is the Jacobian there.
        assert np.allclose(MODEL.A_continuous(np.zeros(4), name=name), linear, rtol=1e-12, atol=0)
    # s^4 = M g^2 / J: a real unstable pole, why the beam must be controlled.
    w = (M * g ** 2 / J) ** 0.25
    eig = np.sort_complex(np.linalg.eigvals(linear))
    assert np.allclose(eig, np.sort_complex(np.array([-w, -1j * w, 1j * w, w])), rtol=1e-10)


def test_division_by_theta_has_its_limit():
    # sin(x3)/x3 -> 1: at x3 = 0 the theta entry of x2' is -g, and it is continuous
    # (at x3 = 1e-7 it differs by O(x3^2) ~ 1e-14 relative).
    x = np.array([0.3, -0.2, 0.0, 2.0])
    for name in MODEL.parameterizations:
        assert MODEL.A_continuous(x, name=name)[1, 2] == pytest.approx(-g, rel=1e-15)
        assert MODEL.A_continuous(x + [0, 0, 1e-7, 0], name=name)[1, 2] == pytest.approx(-g, rel=1e-12)


def test_sdcs_are_distinct_factorisations():
    # With q, qdot and thetadot all non-zero the six factorisations are six matrices.
    x = np.array([0.3, -0.2, 0.1, 2.0])
    mats = [MODEL.A_continuous(x, name=n) for n in MODEL.parameterizations]
    for i in range(6):
        for j in range(i + 1, 6):
            assert not np.allclose(mats[i], mats[j])


def test_outputs_and_disturbance():
    x = np.array([0.1, 0.2, 0.3, 0.4])
    assert MODEL.H @ x == pytest.approx([0.1])
    assert MODEL.C(x) @ x == pytest.approx([0.1, 0.3])   # y_meas = [q, theta]
    # d is unmatched: it acts on the ball, u on the beam.
    assert np.linalg.matrix_rank(np.hstack([MODEL.B(x), MODEL.D1(x)])) == 2


@settings(max_examples=100, deadline=None)
@given(x=states, u=box, d=box)
def test_euler_view(x, u, d):
    assert_euler_view(MODEL, ball_beam.TS_S, x, u, d, MODEL.parameterizations)


def test_factory_overrides_and_errors():
    m = ball_beam.model(g_mps2=1.62)
    assert m.params["g_mps2"] == 1.62
    assert m.rhs([0.0, 0.0, np.pi / 2, 0.0], [0.0])[1] == pytest.approx(-1.62)
    with pytest.raises(TypeError, match="R_m"):
        ball_beam.model(R_m=0.015)
    with pytest.raises(ValueError, match="J_kgm2 must be positive"):
        ball_beam.model(J_kgm2=-1.0)
