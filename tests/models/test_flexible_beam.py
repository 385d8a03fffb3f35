"""Flexible beam (4.15)-(4.22): modal forms, natural frequencies and buckling loads
against closed forms and a finite-difference beam, and the static point-load deflection."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import cholesky, eigvalsh, solve_triangular

from flightfaux.models import flexible_beam
from flightfaux.models.base import numerical_jacobian

E, RHO, L, W = 69e9, 2700.0, 1.0, 0.005
EI = E * W**4 / 12
MASS_PER_LENGTH = RHO * W**2
I = np.arange(1, 6)

vec10 = st.lists(st.floats(-5.0, 5.0, allow_nan=False), min_size=10, max_size=10).map(np.array)
scalar = st.floats(-5.0, 5.0, allow_nan=False)
time_s = st.floats(0.0, 10.0, allow_nan=False)


def frozen_frequencies(model, t=0.0):
    """Modal frequencies of A at time t (each mode is an undamped oscillator +-j w)."""
    eigs = np.linalg.eigvals(model.A(np.zeros(model.n), t))
    return np.sort(np.abs(eigs.imag[eigs.imag > 0]))


@settings(max_examples=200, deadline=None)
@given(x=vec10, u=scalar, d=scalar, t=time_s)
def test_exact_sdc_4_21_reproduces_4_18(x, u, d, t):
    model = flexible_beam.model()
    f = model.rhs(x, [u], [d], t)
    # Entries up to omega_5^2 ~ 2e6 times |x| <= 5, summed from two algebraically equal
    # forms: relative round-off ~1e-15 per operation; 1e-9 relative to |f| leaves margin.
    np.testing.assert_allclose(model.pseudo_linear_rhs(x, [u], [d], t), f,
                               rtol=1e-9, atol=1e-9 * np.abs(f).max())


@settings(max_examples=30, deadline=None)
@given(x=vec10, t=time_s)
def test_jacobian_is_A(x, t):
    model = flexible_beam.model()
    J = numerical_jacobian(lambda z: model.rhs(z, [0.0], [0.0], t), x)
    A = model.A(x, t)
    # Linear in x: central differences exact up to round-off eps |f| / step ~ 1e-3, entries ~1e6.
    np.testing.assert_allclose(J, A, atol=1e-8 * np.abs(A).max())


def test_unloaded_natural_frequencies_match_the_closed_form():
    model = flexible_beam.model(P1_n=0.0, P2_n=0.0)
    closed_form = I**2 * np.pi**2 / L**2 * np.sqrt(EI / MASS_PER_LENGTH)   # (4.16)
    # Eigenvalues of decoupled 2x2 oscillator blocks: relative round-off ~1e-15.
    np.testing.assert_allclose(frozen_frequencies(model), closed_form, rtol=1e-10)


def test_loaded_frequencies_are_omega_i_sqrt_1_minus_P1_over_P_star():
    P1, P2 = 30.0, 10.0
    model = flexible_beam.model(P1_n=P1, P2_n=P2)
    omega_i = I**2 * np.pi**2 / L**2 * np.sqrt(EI / MASS_PER_LENGTH)
    P_star = I**2 * np.pi**2 * EI / L**2
    # At omega t = pi/2 the periodic part vanishes: the frequencies are the Omega_i of (4.20).
    t_quarter = np.pi / 2 / model.params["omega_rad_s"]
    np.testing.assert_allclose(frozen_frequencies(model, t_quarter),
                               omega_i * np.sqrt(1 - P1 / P_star), rtol=1e-10)
    # At omega t = pi the load is P1 - P2, (4.18).  (At t = 0, P1 + P2 = 40 N exceeds P*_1:
    # the frozen mode 1 is then unstable and has no frequency.)
    np.testing.assert_allclose(frozen_frequencies(model, 2 * t_quarter),
                               omega_i * np.sqrt(1 - (P1 - P2) / P_star), rtol=1e-10)


def finite_difference_beam(n_interior=200):
    """Second-difference operator with v = 0 at both ends; D2 @ D2 also imposes v'' = 0."""
    h = L / (n_interior + 1)
    return (np.diag(-2.0 * np.ones(n_interior)) + np.diag(np.ones(n_interior - 1), 1)
            + np.diag(np.ones(n_interior - 1), -1)) / h**2


def test_frequencies_and_buckling_loads_against_a_finite_difference_beam():
    D2 = finite_difference_beam()
    # EI v'''' = w^2 m v and EI v'''' = -P v'' (4.15) on the discretised beam.
    K = EI * D2 @ D2
    w2 = eigvalsh(K / MASS_PER_LENGTH, subset_by_index=[0, 4])
    Lc = cholesky(-D2, lower=True)   # K v = P (-D2) v as a symmetric standard problem
    Linv_K = solve_triangular(Lc, K, lower=True)
    P_fd = eigvalsh(solve_triangular(Lc, Linv_K.T, lower=True), subset_by_index=[0, 4])
    # Second differences on sin(i pi x / L) err by (i pi h / L)^2 / 12 <= 5.1e-4 for i <= 5.
    np.testing.assert_allclose(frozen_frequencies(flexible_beam.model(P1_n=0.0, P2_n=0.0)),
                               np.sqrt(w2), rtol=1e-3)
    # The modal stiffness Omega_1^2 is linear in P1 (so the extrapolation is exact) and
    # vanishes at the buckling load (4.19); P_fd carries the same 5e-4 discretisation error.
    loads = np.array([0.0, 20.0])
    stiff = [frozen_frequencies(flexible_beam.model(P1_n=p, P2_n=0.0))[0] ** 2 for p in loads]
    P1_zero_stiffness = loads[0] - stiff[0] * (loads[1] - loads[0]) / (stiff[1] - stiff[0])
    np.testing.assert_allclose(P1_zero_stiffness, P_fd[0], rtol=1e-3)
    np.testing.assert_allclose(P_fd, I**2 * np.pi**2 * EI / L**2, rtol=1e-3)
    with pytest.raises(ValueError, match="buckling load"):
        flexible_beam.model(P1_n=P_fd[0] * 1.001)


def point_load_deflection(F, a, x):
    """Static deflection of a simply supported beam at x under a point load F at a."""
    if x > a:
        a, x = L - a, L - x   # mirror the beam
    b = L - a
    return F * b * x * (L**2 - b**2 - x**2) / (6 * L * EI)


@pytest.mark.parametrize("n_modes", [5, 40])
def test_static_point_load_deflection_checks_the_input_and_output_matrices(n_modes):
    model = flexible_beam.model(P1_n=0.0, P2_n=0.0, n_modes=n_modes)
    F = 1.0
    x_eq = np.linalg.solve(model.A(np.zeros(model.n)), -model.B(np.zeros(model.n))[:, 0] * F)
    deflection = (model.C(x_eq) @ x_eq)[0]
    exact = point_load_deflection(F, L / 4, L / 3)
    # Each omitted mode contributes at most 2 F L^3 / (EI pi^4 i^4).
    omitted = np.arange(n_modes + 1, 100_000, dtype=float)
    bound = 2 * F * L**3 / (EI * np.pi**4) * np.sum(1.0 / omitted**4)
    assert abs(deflection - exact) <= bound
    assert bound < 1e-2 * abs(exact)   # the check is sharp enough to catch a wrong 2/(m L)


def test_matrices_are_the_mode_shapes_at_the_points():
    model = flexible_beam.model()
    x = np.zeros(10)
    gain = 2 / (MASS_PER_LENGTH * L)
    np.testing.assert_allclose(model.B(x)[5:, 0], gain * np.sin(I * np.pi / 4), rtol=1e-12)
    np.testing.assert_allclose(model.D1(x)[5:, 0], gain * np.sin(I * 3 * np.pi / 4), rtol=1e-12)
    np.testing.assert_allclose(model.C(x)[0, :5], np.sin(I * np.pi / 3), rtol=1e-12)
    assert not model.B(x)[:5].any() and not model.C(x)[0, 5:].any()
    with pytest.raises(ValueError, match="interior point"):
        flexible_beam.model(xs_m=1.5)
    with pytest.raises(TypeError, match="E_pa"):
        flexible_beam.model(E_pa=1.0)


def test_euler_view_is_x_plus_Ts_f():
    model = flexible_beam.model()
    x, u, d, t, Ts = np.linspace(-1e-3, 1e-3, 10), np.array([2.0]), np.array([0.5]), 0.3, 1e-4
    discrete = model.euler(Ts)
    np.testing.assert_allclose(discrete.step(x, u, d, t), x + Ts * model.rhs(x, u, d, t),
                               rtol=1e-12)
