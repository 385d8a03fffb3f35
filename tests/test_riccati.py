"""Riccati solvers against independent solutions, closed forms and residuals."""

import numpy as np
import pytest
import scipy.linalg as sla

from flightfaux import riccati


def hamiltonian_care(A, B, R1, R2):
    """Independent CARE solution from the stable invariant subspace of the Hamiltonian."""
    n = A.shape[0]
    S = B @ np.linalg.solve(R2, B.T)
    Hm = np.block([[A, -S], [-R1, -A.T]])
    w, V = np.linalg.eig(Hm)
    Vs = V[:, w.real < 0]
    assert Vs.shape[1] == n
    return np.real(Vs[n:] @ np.linalg.inv(Vs[:n]))


def random_system(rng, n, m):
    A = rng.normal(size=(n, n))
    B = rng.normal(size=(n, m))
    L = rng.normal(size=(n, n))
    return A, B, L @ L.T + 0.1 * np.eye(n), np.diag(rng.uniform(0.1, 10, m))


@pytest.mark.parametrize("seed", range(20))
def test_care_matches_hamiltonian_and_has_small_residual(seed):
    rng = np.random.default_rng(seed)
    A, B, R1, R2 = random_system(rng, rng.integers(2, 7), rng.integers(1, 4))
    P = riccati.care(A, B, R1, R2)
    # Both come from backward-stable eigen-solvers on well-conditioned random problems.
    assert riccati.care_residual(P, A, B, R1, R2) < 1e-10
    assert np.allclose(P, hamiltonian_care(A, B, R1, R2), rtol=1e-7, atol=1e-9)
    K = riccati.continuous_gain(P, B, R2)
    assert np.all(np.linalg.eigvals(A + B @ K).real < 0)


@pytest.mark.parametrize("seed", range(10))
def test_dare_is_the_limit_of_the_forward_difference_equation(seed):
    rng = np.random.default_rng(100 + seed)
    A, B, R1, R2 = random_system(rng, 4, 2)
    A = A / max(1.0, np.max(np.abs(np.linalg.eigvals(A)))) * 1.2  # unstable but stabilisable
    P = riccati.dare(A, B, R1, R2)
    assert riccati.dare_residual(P, A, B, R1, R2) < 1e-10
    Pk = np.zeros_like(A)
    for _ in range(3000):  # value iteration (3.45) converges geometrically to the DARE solution
        Pk = riccati.fpre_discrete_step(Pk, A, B, R1, R2)
    assert np.allclose(Pk, P, rtol=1e-8)


def test_not_stabilisable_raises():
    A = np.diag([1.0, -1.0])
    B = np.array([[0.0], [1.0]])  # the unstable mode is not reachable
    with pytest.raises(riccati.RiccatiError):
        riccati.care(A, B, np.eye(2), np.eye(1))
    with pytest.raises(riccati.RiccatiError):
        riccati.dare(np.diag([1.5, 0.5]), B, np.eye(2), np.eye(1))


def test_shape_errors_name_the_problem():
    with pytest.raises(ValueError, match="R1 must be 2x2"):
        riccati.care(np.eye(2), np.ones((2, 1)), np.eye(3), np.eye(1))


PLANT_2_31 = (np.array([[0.0, 1.0], [-8.0, 6.0]]), np.array([[0.0], [1.0]]))


def test_fpre_rk4_matches_closed_form_2_48_and_converges_2_49():
    A, B = PLANT_2_31
    R1, R2, P0 = np.eye(2), np.eye(1), 5 * np.eye(2)
    S = B @ B.T
    P, dt = P0.copy(), 1e-3
    for k in range(1, 10001):
        P = riccati.fpre_continuous_step(P, A, S, R1, dt)
        if k in (500, 2000):
            ref = riccati.fpre_closed_form(A, B, R1, R2, P0, k * dt)
            # RK4 at dt = 1e-3 has a local error ~dt^5 ||P^(5)||; 1e-7 relative is ample.
            assert np.allclose(P, ref, rtol=1e-7), k
    assert np.allclose(P, riccati.care(A, B, R1, R2), rtol=1e-9)


def test_bpre_closed_form_2_20_solves_the_backward_equation():
    A, B = PLANT_2_31
    R1, R2, Pf, tf = np.eye(2), np.eye(1), 5 * np.eye(2), 3.0
    S = B @ B.T
    assert np.allclose(riccati.bpre_closed_form(A, B, R1, R2, Pf, tf, tf), Pf)
    for t in (0.5, 2.0, 2.9):
        h = 1e-5
        Pdot = (riccati.bpre_closed_form(A, B, R1, R2, Pf, t + h, tf)
                - riccati.bpre_closed_form(A, B, R1, R2, Pf, t - h, tf)) / (2 * h)
        P = riccati.bpre_closed_form(A, B, R1, R2, Pf, t, tf)
        # -Pdot = A^T P + P A - P S P + R1 (2.5); central differences are O(h^2) ~ 1e-10 * ||P'''||.
        assert np.allclose(-Pdot, riccati.riccati_rhs(P, A, S, R1), rtol=1e-5, atol=1e-5)


def test_gramian_2_13_tends_to_the_lyapunov_solution_2_16():
    A, B = PLANT_2_31
    P = riccati.care(A, B, np.eye(2), np.eye(1))
    S = B @ B.T
    Abar = A - S @ P
    W_inf = sla.solve_continuous_lyapunov(Abar, -S)
    assert np.allclose(riccati.gramian(Abar, S, 60.0), W_inf, rtol=1e-9)
    t, h = 0.7, 1e-5
    dW = (riccati.gramian(Abar, S, t + h) - riccati.gramian(Abar, S, t - h)) / (2 * h)
    E = sla.expm(Abar * t)
    assert np.allclose(dW, E @ S @ E.T, rtol=1e-6)


def test_finite_escape_is_reported_not_returned():
    # Pdot = -P^2 from P0 = -1 escapes at t = 1: P(t) = -1 / (1 - t).
    P = -np.eye(1)
    with pytest.raises(riccati.RiccatiError, match="finite"):
        for _ in range(2000):
            P = riccati.fpre_continuous_step(P, np.zeros((1, 1)), np.eye(1), np.zeros((1, 1)), 0.01)


def test_dare_with_weights_of_very_different_sizes():
    # R2 >> R1 with lightly damped modes: the homogeneity P(cR1, cR2) = c P(R1, R2) holds.
    A = sla.expm(0.1 * np.array([[0.0, 1.0], [-1.0, -1e-3]]))
    B = np.array([[0.0], [0.1]])
    P = riccati.dare(A, B, np.eye(2), np.array([[1e8]]))
    assert riccati.dare_residual(P, A, B, np.eye(2), np.array([[1e8]])) < 1e-9
    P1 = riccati.dare(A, B, np.eye(2) * 1e-8, np.eye(1))
    assert np.allclose(P, 1e8 * P1, rtol=1e-6)


@pytest.mark.parametrize("seed", range(10))
def test_fast_dare_matches_scipy(seed):
    rng = np.random.default_rng(300 + seed)
    A, B, R1, R2 = random_system(rng, 4, 2)
    A = np.eye(4) + 0.05 * A  # an Euler model, invertible
    P = riccati.dare(A, B, R1, R2)
    assert np.allclose(P, sla.solve_discrete_are(A, B, R1, R2), rtol=1e-7)
