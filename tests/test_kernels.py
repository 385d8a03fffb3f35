"""The compiled kernels against scipy, numpy formulas and the theorems they rely on."""

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import given, settings
from hypothesis import strategies as st

from flightfaux import kernels, riccati
from flightfaux.autopilot.dual_loop import outer_matrices
from flightfaux.control.gains import RiccatiLaw
from flightfaux.models.tactical_uav import sdc
from flightfaux.models.tactical_uav.parameters import TacticalUAV, isa_density_kgpm3


def random_system(rng, n, m):
    A = rng.normal(size=(n, n))
    B = rng.normal(size=(n, m))
    L = rng.normal(size=(n, n))
    return A, B, L @ L.T + 0.1 * np.eye(n), np.diag(rng.uniform(0.1, 10, m))


def S_of(B, R2):
    return B @ np.linalg.solve(R2, B.T)


def aircraft_problems():
    """The inner (6x6) and outer (4x4) problems of the default weights at a few flight states."""
    params = TacticalUAV()
    k = sdc.sdc_constants(params, isa_density_kgpm3(1000.0))
    R1_in, R2_in = np.diag([1.0, 10, 10, 400, 2000, 2000]), np.diag([4000.0, 400, 4000, 1e-4])
    R1_out, R2_out = np.diag([100.0, 100, 25, 0.25]), np.diag([1000.0, 1000, 25, 25, 25])
    out = []
    for u, w, p, q, phi, theta in ((40.0, 1.0, 0.0, 0.0, 0.0, 0.02), (25.0, 2.5, 0.1, 0.05, 0.4, 0.08),
                                   (60.0, -0.5, -0.2, 0.1, -0.7, -0.05)):
        A, B = sdc.inner_sdc(k, np.array([u, 0.3, w, p, q, 0.05]))
        out.append((A, B, R1_in, R2_in))
        A, B, _ = outer_matrices(np.array([phi, theta, 0.0, 1000.0]), np.array([u]), np.zeros(0))
        out.append((A, B, R1_out, R2_out))
    return out


@pytest.mark.parametrize("seed", range(10))
def test_solve_matches_lapack(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 22))
    M, R = rng.normal(size=(n, n)), rng.normal(size=(n, 3))
    X, ok = kernels.solve(M, R)
    # Partial pivoting is backward stable: the error is cond(M) eps, cond of random M ~ n..1e3.
    assert ok and np.allclose(X, np.linalg.solve(M, R), rtol=1e-9, atol=1e-9)


def test_solve_reports_a_singular_matrix():
    M = np.array([[1.0, 2.0], [2.0, 4.0]])
    _, ok = kernels.solve(M, np.ones((2, 1)))
    assert not ok


@pytest.mark.parametrize("seed", range(10))
def test_lyapunov_matches_scipy(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 8))
    A = rng.normal(size=(n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.5) * np.eye(n)  # Hurwitz, margin 0.5
    L = rng.normal(size=(n, n))
    Q = L @ L.T
    X, ok = kernels.lyapunov(A, Q)
    ref = sla.solve_continuous_lyapunov(A.T, -Q)  # A^T X + X A = -Q
    # Both are backward-stable dense solves of a well-separated spectrum (margin 0.5).
    assert ok and np.allclose(X, ref, rtol=1e-9, atol=1e-10 * np.abs(ref).max())


@pytest.mark.parametrize("seed", range(20))
def test_newton_from_a_nearby_guess_reaches_scipys_solution(seed):
    rng = np.random.default_rng(seed)
    A, B, R1, R2 = random_system(rng, int(rng.integers(2, 7)), int(rng.integers(1, 4)))
    ref = sla.solve_continuous_are(A, B, R1, R2)
    guess = ref * (1 + 1e-3 * rng.normal(size=ref.shape))  # as a step of a smooth SDRE run
    guess = 0.5 * (guess + guess.T)
    P = riccati.care_from_guess(A, B, R1, np.linalg.inv(R2), guess)
    assert P is not None
    # Newton stops at a relative residual of 1e-12; P then agrees with scipy's to the
    # problem's conditioning (random, well-posed: ~1e-9 relative at most).
    assert riccati.care_residual(P, A, B, R1, R2) <= riccati.NEWTON_TOL
    assert np.allclose(P, ref, rtol=1e-8, atol=1e-10 * np.abs(ref).max())


@pytest.mark.parametrize("problem", aircraft_problems(), ids=lambda p: f"{p[0].shape[0]}x")
def test_newton_on_the_aircraft_problems(problem):
    A, B, R1, R2 = problem
    ref = sla.solve_continuous_are(A, B, R1, R2)
    # From the solution of a neighbouring flight state (A, B perturbed by 1 %), as the loop does.
    rng = np.random.default_rng(0)
    A_prev = A * (1 + 0.01 * rng.normal(size=A.shape))
    guess = sla.solve_continuous_are(A_prev, B, R1, R2)
    P = riccati.care_from_guess(A, B, R1, np.linalg.inv(R2), guess)
    assert P is not None
    assert riccati.care_residual(P, A, B, R1, R2) <= riccati.NEWTON_TOL
    # R2's spread (1e-4 to 4e3) makes P ill-scaled; the residual is the sharper check,
    # and the two solutions still agree to 1e-7 of P's size.
    assert np.allclose(P, ref, rtol=1e-6, atol=1e-7 * np.abs(ref).max())


def test_newton_refuses_a_non_stabilisable_problem_and_the_law_fails_as_the_cold_path():
    A = np.diag([1.0, -1.0])
    B = np.array([[0.0], [1.0]])  # the unstable mode is not reachable: no stabilising P
    R1, R2 = np.eye(2), np.eye(1)
    for guess in (np.eye(2), 10 * np.eye(2), np.diag([0.0, 1.0])):
        assert riccati.care_from_guess(A, B, R1, np.linalg.inv(R2), guess) is None
    with pytest.raises(riccati.RiccatiError) as cold:
        riccati.care(A, B, R1, R2)
    law = RiccatiLaw("sdre", R1, R2)
    good = law(np.diag([1.0, -1.0]), np.array([[1.0], [1.0]]))  # stabilisable: a warm P exists
    assert law(A, B, t=1.0) is good  # the last good P is kept ...
    assert law.stats.failures == 1 and law.stats.last_failure == str(cold.value)  # ... and why


def test_newton_never_certifies_a_non_stabilising_solution():
    # From an anti-stabilising guess Newton converges to the anti-stabilising solution of
    # the CARE (residual 0); the Lyapunov certificate must reject it.
    rng = np.random.default_rng(3)
    A, B, R1, R2 = random_system(rng, 4, 2)
    S = S_of(B, R2)
    H = np.block([[A, -S], [-R1, -A.T]])
    w, V = np.linalg.eig(H)
    Vu = V[:, w.real > 0]
    anti = np.real(Vu[4:] @ np.linalg.inv(Vu[:4]))
    P, res, ok = kernels.care_newton(A, S, R1, 0.5 * (anti + anti.T), 1e-12, 8)
    assert not ok


def test_newton_near_singular_weight_still_matches_or_defers():
    # R2 -> 0: cheap control, a nearly singular Riccati problem (P -> 0 along B).
    rng = np.random.default_rng(7)
    A, B, R1, _ = random_system(rng, 5, 2)
    R2 = 1e-9 * np.eye(2)
    ref = sla.solve_continuous_are(A, B, R1, R2)
    P = riccati.care_from_guess(A, B, R1, np.linalg.inv(R2), ref * 1.001)
    if P is not None:  # when it answers, it answers to the same accuracy as the slow path
        assert riccati.care_residual(P, A, B, R1, R2) <= riccati.CARE_TOL
        assert np.all(np.linalg.eigvals(A - S_of(B, R2) @ P).real < 0)


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 10_000))
def test_spectral_radius_bound_bounds_the_eigenvalues(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 9))
    M = rng.normal(size=(n, n)) * 10.0 ** rng.uniform(-3, 3)
    rho = np.max(np.abs(np.linalg.eigvals(M)))
    bound = kernels.spectral_radius_bound(M)
    # Gelfand: rho <= ||M^8||^(1/8) <= ||M||_F; rounding in the three squarings ~1e-15.
    assert rho * (1 - 1e-12) <= bound <= np.linalg.norm(M) * (1 + 1e-12)


def test_spectral_radius_bound_is_exact_for_a_structural_mode():
    omega = 300.0
    M = np.array([[0.0, 1.0], [-omega ** 2, 0.0]])  # eigenvalues +-j omega, norm omega^2
    # M^8 = omega^8 I2, whose Frobenius norm is sqrt(2) omega^8: the bound is 2^(1/16) omega.
    assert kernels.spectral_radius_bound(M) == pytest.approx(2 ** (1 / 16) * omega, rel=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_sdre_gains_are_the_closed_forms(seed):
    rng = np.random.default_rng(seed)
    A, B, R1, R2 = random_system(rng, 4, 2)
    P = sla.solve_continuous_are(A, B, R1, R2)
    D1, W = rng.normal(size=(4, 3)), rng.normal(size=(4, 2))
    S, R2inv_Bt = kernels.input_weight(B, np.linalg.inv(R2))
    K, Kr, Kd = kernels.sdre_gains(A, S, R2inv_Bt, D1, P, W)
    Minv = np.linalg.inv(A.T - P @ S_of(B, R2))
    R2inv_Bt = np.linalg.solve(R2, B.T)
    # (5.59)-(5.61) by numpy; same arithmetic in a different order: 1e-10 relative.
    assert np.allclose(K, -R2inv_Bt @ P, rtol=1e-10, atol=1e-12)
    assert np.allclose(Kr, -R2inv_Bt @ Minv @ W, rtol=1e-10, atol=1e-12)
    assert np.allclose(Kd, R2inv_Bt @ Minv @ P @ D1, rtol=1e-10, atol=1e-12)
