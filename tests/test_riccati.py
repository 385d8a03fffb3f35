"""Riccati solvers against independent solutions, closed forms and residuals."""

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

from flightfaux import kernels, riccati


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


# ---- the SLICOT benchmark collections (issue 14) ----------------------------------------------
#
# CAREX and DAREX: P. Benner, A. J. Laub, V. Mehrmann, "A collection of benchmark examples for
# the numerical solution of algebraic Riccati equations I: continuous-time case" (SPC 95_22)
# and "II: discrete-time case" (SPC 95_23), TU Chemnitz-Zwickau, 1995, with their default
# parameters, as scipy's own tests hold them (scipy/linalg/tests/test_solvers.py; CAREX 6, 15,
# 18, 19 and 20 are read from the data files scipy ships beside those tests).
#
# The rules the tests hold flightfaux to, with EPS the machine epsilon and n the state size:
#
# - Residual: flightfaux's relative residual (care_residual, dare_residual) is at most
#   RESIDUAL_FACTOR = 10 times max(scipy's, n EPS) on the same problem.  n EPS is the rounding
#   of the residual's own evaluation (an n-term inner product in each entry), below which two
#   answers cannot be ranked; 10 is the spread of residuals between backward-stable answers
#   (scipy's own residuals on the well-conditioned examples range from 1e-16 to 3e-14).
# - Solution: ||P - P_scipy|| <= 10 kappa (res + res_scipy + 2 n EPS) ||P_scipy|| (Frobenius),
#   kappa = ||L^-1|| d / ||P_scipy|| the relative condition number of P with respect to the
#   residual: L is the equation's linearisation at the solution (L(X) = Acl^T X + X Acl for
#   the CARE, X - Acl^T X Acl for the DARE), d the residual's normaliser.  To first order a
#   P with residual matrix E is L^-1(E) from the solution; n EPS bounds the rounding of E;
#   the 10 covers the second-order term and an estimated ||L^-1||.
# - Where scipy fails (raises, or returns a P that is not stabilising), flightfaux raises
#   RiccatiError, never another exception, with its reason in one line.

EPS = np.finfo(float).eps
RESIDUAL_FACTOR = 10.0
SCIPY_DATA = Path(sla.__file__).parent / "tests" / "data"


def _scipy_data(k):
    path = SCIPY_DATA / f"carex_{k}_data.npz"
    # scipy's wheels ship their tests' data; without it these problems cannot be posed.
    assert path.exists(), f"scipy's test data for CAREX {k} is not installed ({path})"
    with np.load(path) as f:
        return f["A"], f["B"], f["Q"], f["R"]


def _carex(k):
    """CAREX example k (A, B, R1, R2), default parameters."""
    from scipy.linalg import block_diag
    if k in (6, 15, 18, 19, 20):
        return _scipy_data(k)
    return {
        1: lambda: (np.diag([1.0], 1), np.array([[0], [1]]), block_diag(1.0, 2.0), 1),
        2: lambda: (np.array([[4, 3], [-4.5, -3.5]]), np.array([[1], [-1]]),
                    np.array([[9, 6], [6, 4.0]]), 1),
        3: lambda: (np.array([[0, 1, 0, 0], [0, -1.89, 0.39, -5.53], [0, -0.034, -2.98, 2.43],
                              [0.034, -0.0011, -0.99, -0.21]]),
                    np.array([[0, 0], [0.36, -1.6], [-0.95, -0.032], [0.03, 0]]),
                    np.array([[2.313, 2.727, 0.688, 0.023], [2.727, 4.271, 1.148, 0.323],
                              [0.688, 1.148, 0.313, 0.102], [0.023, 0.323, 0.102, 0.083]]),
                    np.eye(2)),
        4: lambda: (np.array([[-0.991, 0.529, 0, 0, 0, 0, 0, 0],
                              [0.522, -1.051, 0.596, 0, 0, 0, 0, 0],
                              [0, 0.522, -1.118, 0.596, 0, 0, 0, 0],
                              [0, 0, 0.522, -1.548, 0.718, 0, 0, 0],
                              [0, 0, 0, 0.922, -1.64, 0.799, 0, 0],
                              [0, 0, 0, 0, 0.922, -1.721, 0.901, 0],
                              [0, 0, 0, 0, 0, 0.922, -1.823, 1.021],
                              [0, 0, 0, 0, 0, 0, 0.922, -1.943]]),
                    np.array([[3.84, 4.00, 37.60, 3.08, 2.36, 2.88, 3.08, 3.00],
                              [-2.88, -3.04, -2.80, -2.32, -3.32, -3.82, -4.12, -3.96]]).T * 0.001,
                    np.array([[1.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.1],
                              [0.0, 1.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0],
                              [0.0, 0.0, 1.0, 0.0, 0.0, 0.5, 0.0, 0.0],
                              [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
                              [0.5, 0.1, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0],
                              [0.0, 0.0, 0.5, 0.0, 0.0, 0.1, 0.0, 0.0],
                              [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.0],
                              [0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1]]),
                    np.eye(2)),
        5: lambda: (np.array([[-4.019, 5.120, 0., 0., -2.082, 0., 0., 0., 0.870],
                              [-0.346, 0.986, 0., 0., -2.340, 0., 0., 0., 0.970],
                              [-7.909, 15.407, -4.069, 0., -6.450, 0., 0., 0., 2.680],
                              [-21.816, 35.606, -0.339, -3.870, -17.800, 0., 0., 0., 7.390],
                              [-60.196, 98.188, -7.907, 0.340, -53.008, 0., 0., 0., 20.400],
                              [0, 0, 0, 0, 94.000, -147.200, 0., 53.200, 0.],
                              [0, 0, 0, 0, 0, 94.000, -147.200, 0, 0],
                              [0, 0, 0, 0, 0, 12.800, 0.000, -31.600, 0],
                              [0, 0, 0, 0, 12.800, 0.000, 0.000, 18.800, -31.600]]),
                    np.array([[0.010, -0.011, -0.151], [0.003, -0.021, 0.000],
                              [0.009, -0.059, 0.000], [0.024, -0.162, 0.000],
                              [0.068, -0.445, 0.000]] + [[0.0, 0.0, 0.0]] * 4),
                    np.eye(9), np.eye(3)),
        7: lambda: (np.array([[1, 0], [0, -2.0]]), np.array([[1e-6], [0]]), np.ones((2, 2)), 1.0),
        8: lambda: (block_diag(-0.1, -0.02), np.array([[0.100, 0.000], [0.001, 0.010]]),
                    np.array([[100, 1000], [1000, 10000]]), np.ones((2, 2)) + block_diag(1e-6, 0)),
        9: lambda: (np.array([[0, 1e6], [0, 0]]), np.array([[0], [1.0]]), np.eye(2), 1.0),
        10: lambda: (np.array([[1.0000001, 1], [1.0, 1.0000001]]), np.eye(2), np.eye(2), np.eye(2)),
        11: lambda: (np.array([[3, 1.0], [4, 2]]), np.array([[1], [1]]),
                     np.array([[-11, -5], [-5, -2.0]]), 1.0),
        12: lambda: (np.array([[7000000.0, 2000000.0, -0.0], [2000000.0, 6000000.0, -2000000.0],
                               [0.0, -2000000.0, 5000000.0]]) / 3,
                     np.eye(3),
                     np.array([[1.0, -2.0, -2.0], [-2.0, 1.0, -2.0], [-2.0, -2.0, 1.0]])
                     @ np.diag([1e-6, 1, 1e6])
                     @ np.array([[1.0, -2.0, -2.0], [-2.0, 1.0, -2.0], [-2.0, -2.0, 1.0]]) / 9,
                     np.eye(3) * 1e6),
        13: lambda: (np.array([[0, 0.4, 0, 0], [0, 0, 0.345, 0], [0, -0.524e6, -0.465e6, 0.262e6],
                               [0, 0, 0, -1e6]]),
                     np.array([[0, 0, 0, 1e6]]).T, np.diag([1, 0, 1, 0]), 1.0),
        14: lambda: (np.array([[-1e-6, 1, 0, 0], [-1, -1e-6, 0, 0], [0, 0, 1e-6, 1],
                               [0, 0, -1, 1e-6]]),
                     np.ones((4, 1)), np.ones((4, 4)), 1.0),
        16: lambda: (np.eye(64, 64, k=-1) + np.eye(64, 64) * (-2.0)
                     + np.rot90(block_diag(1, np.zeros((62, 62)), 1)) + np.eye(64, 64, k=1),
                     np.eye(64), np.eye(64), np.eye(64)),
        17: lambda: (np.diag(np.ones((20,)), 1), np.flipud(np.eye(21, 1)),
                     np.eye(21, 1) * np.eye(21, 1).T, 1),
    }[k]()


def _darex(k):
    """DAREX example k (A, B, R1, R2), default parameters (DAREX 4 without its cross term)."""
    return {
        1: lambda: (np.array([[4, 3], [-4.5, -3.5]]), np.array([[1], [-1]]),
                    np.array([[9, 6], [6, 4]]), np.array([[1]])),
        2: lambda: (np.array([[0.9512, 0], [0, 0.9048]]),
                    np.array([[4.877, 4.877], [-1.1895, 3.569]]),
                    np.array([[0.005, 0], [0, 0.02]]), np.array([[1 / 3, 0], [0, 3]])),
        3: lambda: (np.array([[2, -1], [1, 0]]), np.array([[1], [0]]), np.array([[0, 0], [0, 1]]),
                    np.array([[0]])),
        4: lambda: (np.array([[0, 1], [0, -1]]), np.array([[1, 0], [2, 1]]),
                    np.array([[-4, -4], [-4, 7]]) * (1 / 11), np.array([[9, 3], [3, 1]])),
        5: lambda: (np.array([[0, 1], [0, 0]]), np.array([[0], [1]]), np.array([[1, 2], [2, 4]]),
                    np.array([[1]])),
        6: lambda: (np.array([[0.998, 0.067, 0, 0], [-0.067, 0.998, 0, 0], [0, 0, 0.998, 0.153],
                              [0, 0, -0.153, 0.998]]),
                    np.array([[0.0033, 0.0200], [0.1000, -0.0007], [0.0400, 0.0073],
                              [-0.0028, 0.1000]]),
                    np.array([[1.87, 0, 0, -0.244], [0, 0.744, 0.205, 0], [0, 0.205, 0.589, 0],
                              [-0.244, 0, 0, 1.048]]),
                    np.eye(2)),
        7: lambda: (np.array([[0.984750, -0.079903, 0.0009054, -0.0010765],
                              [0.041588, 0.998990, -0.0358550, 0.0126840],
                              [-0.546620, 0.044916, -0.3299100, 0.1931800],
                              [2.662400, -0.100450, -0.9245500, -0.2632500]]),
                    np.array([[0.0037112, 0.0007361], [-0.0870510, 9.3411e-6],
                              [-1.198440, -4.1378e-4], [-3.192700, 9.2535e-4]]),
                    np.eye(4) * 1e-2, np.eye(2)),
        8: lambda: (np.array([[-0.6000000, -2.2000000, -3.6000000, -5.4000180],
                              [1.0000000, 0.6000000, 0.8000000, 3.3999820],
                              [0.0000000, 1.0000000, 1.8000000, 3.7999820],
                              [0.0000000, 0.0000000, 0.0000000, -0.9999820]]),
                    np.array([[1.0, -1.0, -1.0, -1.0], [0.0, 1.0, -1.0, -1.0],
                              [0.0, 0.0, 1.0, -1.0], [0.0, 0.0, 0.0, 1.0]]),
                    np.array([[2, 1, 3, 6], [1, 2, 2, 5], [3, 2, 6, 11], [6, 5, 11, 22]]),
                    np.eye(4)),
        9: lambda: (np.array([[95.4070, 1.9643, 0.3597, 0.0673, 0.0190],
                              [40.8490, 41.3170, 16.0840, 4.4679, 1.1971],
                              [12.2170, 26.3260, 36.1490, 15.9300, 12.3830],
                              [4.1118, 12.8580, 27.2090, 21.4420, 40.9760],
                              [0.1305, 0.5808, 1.8750, 3.6162, 94.2800]]) * 0.01,
                    np.array([[0.0434, -0.0122], [2.6606, -1.0453], [3.7530, -5.5100],
                              [3.6076, -6.6000], [0.4617, -0.9148]]) * 0.01,
                    np.eye(5), np.eye(2)),
        10: lambda: (np.kron(np.eye(2), np.diag([1, 1], k=1)),
                     np.kron(np.eye(2), np.array([[0], [0], [1]])),
                     np.array([[1, 1, 0, 0, 0, 0], [1, 1, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0],
                               [0, 0, 0, 1, -1, 0], [0, 0, 0, -1, 1, 0], [0, 0, 0, 0, 0, 0]]),
                     np.array([[3, 0], [0, 1]])),
        11: lambda: (0.001 * np.array(
                         [[870.1, 135.0, 11.59, .5014, -37.22, .3484, 0, 4.242, 7.249],
                          [76.55, 897.4, 12.72, 0.5504, -40.16, .3743, 0, 4.53, 7.499],
                          [-127.2, 357.5, 817, 1.455, -102.8, .987, 0, 11.85, 18.72],
                          [-363.5, 633.9, 74.91, 796.6, -273.5, 2.653, 0, 31.72, 48.82],
                          [-960, 1645.9, -128.9, -5.597, 71.42, 7.108, 0, 84.52, 125.9],
                          [-664.4, 112.96, -88.89, -3.854, 84.47, 13.6, 0, 144.3, 101.6],
                          [-410.2, 693, -54.71, -2.371, 66.49, 12.49, .1063, 99.97, 69.67],
                          [-179.9, 301.7, -23.93, -1.035, 60.59, 22.16, 0, 213.9, 35.54],
                          [-345.1, 580.4, -45.96, -1.989, 105.6, 19.86, 0, 219.1, 215.2]]),
                     np.array([[4.7600, -0.5701, -83.6800], [0.8790, -4.7730, -2.7300],
                               [1.4820, -13.1200, 8.8760], [3.8920, -35.1300, 24.8000],
                               [10.3400, -92.7500, 66.8000], [7.2030, -61.5900, 38.3400],
                               [4.4540, -36.8300, 20.2900], [1.9710, -15.5400, 6.9370],
                               [3.7730, -30.2800, 14.6900]]) * 0.001,
                     np.diag([50, 0, 0, 0, 50, 0, 0, 0, 0]), np.eye(3)),
        12: lambda: (np.array([[0, 1e6], [0, 0]]), np.array([[0], [1]]), np.eye(2),
                     np.array([[1]])),
        13: lambda: (np.array([[16, 10, -2], [10, 13, -8], [-2, -8, 7]]) * (1 / 9), np.eye(3),
                     1e6 * np.eye(3), 1e6 * np.eye(3)),
        14: lambda: (np.array([[1 - 1 / 1e8, 0, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]),
                     np.array([[1e-08], [0], [0], [0]]), np.diag([0, 0, 0, 1]), np.array([[0.25]])),
        15: lambda: (np.eye(100, k=1), np.flipud(np.eye(100, 1)), np.eye(100), np.array([[1]])),
    }[k]()


def _as_problem(A, B, R1, R2):
    A = np.atleast_2d(np.asarray(A, dtype=float))
    return (A, np.asarray(B, dtype=float).reshape(A.shape[0], -1),
            np.atleast_2d(np.asarray(R1, dtype=float)), np.atleast_2d(np.asarray(R2, dtype=float)))


def _closed_loop(kind, P, A, B, R2):
    K = riccati.continuous_gain(P, B, R2) if kind == "care" else riccati.discrete_gain(P, A, B, R2)
    return A + B @ K


def _stabilising(kind, P, A, B, R2):
    e = np.linalg.eigvals(_closed_loop(kind, P, A, B, R2))
    return bool(np.all(e.real < 0) if kind == "care" else np.all(np.abs(e) < 1))


def _residual_normaliser(kind, P, A, B, R1, R2):
    """d of the relative residual: 2||A^T P|| + ||P S P|| + ||R1|| (CARE), ||P|| + ||A^T P A||
    + ||R1|| (DARE), as care_residual and dare_residual divide by."""
    fro = np.linalg.norm
    if kind == "care":
        S = B @ np.linalg.solve(R2, B.T)
        return 2 * fro(A.T @ P) + fro(P @ S @ P) + fro(R1)
    return fro(P) + fro(A.T @ P @ A) + fro(R1)


def _inverse_linearisation_norm(kind, Acl):
    """||L^-1|| (Frobenius) for L(X) = Acl^T X + X Acl (CARE) or X - Acl^T X Acl (DARE): exactly
    from the Kronecker matrix up to n = 30, else by power iteration on L^-* L^-1."""
    n = Acl.shape[0]
    if n <= 30:
        eye = np.eye(n)
        M = (np.kron(Acl.T, eye) + np.kron(eye, Acl.T) if kind == "care"
             else np.eye(n * n) - np.kron(Acl.T, Acl.T))
        s = np.linalg.svd(M, compute_uv=False)[-1]
        return np.inf if s == 0 else 1 / s
    if kind == "care":  # in the Schur basis Acl = U T U^T, where the operator keeps its norm
        T, _ = sla.schur(Acl)
        trsyl = sla.get_lapack_funcs("trsyl", (T,))

        def inv(C):
            X, scale, _ = trsyl(T, T, C, trana="T", tranb="N")
            return X / scale

        def inv_adjoint(C):
            X, scale, _ = trsyl(T, T, C, trana="N", tranb="T")
            return X / scale
    else:
        def inv(C):
            return sla.solve_discrete_lyapunov(Acl.T, C)

        def inv_adjoint(C):
            return sla.solve_discrete_lyapunov(Acl, C)
    X = np.random.default_rng(0).normal(size=(n, n))
    X /= np.linalg.norm(X)
    sigma = 0.0
    for _ in range(50):
        Y = inv(X)
        previous, sigma = sigma, np.linalg.norm(Y)
        Z = inv_adjoint(Y)
        X = Z / np.linalg.norm(Z)
        if abs(sigma - previous) <= 1e-3 * sigma:
            break
    return sigma


def _solvers(kind):
    if kind == "care":
        return riccati.care, sla.solve_continuous_are, riccati.care_residual
    return riccati.dare, sla.solve_discrete_are, riccati.dare_residual


def _check_against_scipy(kind, A, B, R1, R2):
    """The benchmark rule of this section for one problem; returns (flightfaux's, scipy's)
    relative residuals, or None where scipy fails."""
    ours, theirs, residual = _solvers(kind)
    try:
        P_ref = theirs(A, B, R1, R2)
        solved = bool(np.all(np.isfinite(P_ref))) and _stabilising(kind, P_ref, A, B, R2)
    except (np.linalg.LinAlgError, ValueError):
        solved = False
    if not solved:
        with pytest.raises(riccati.RiccatiError) as refused:
            ours(A, B, R1, R2)
        assert "\n" not in str(refused.value)
        return None
    P = ours(A, B, R1, R2)
    n = A.shape[0]
    res, res_ref = residual(P, A, B, R1, R2), residual(P_ref, A, B, R1, R2)
    assert res <= RESIDUAL_FACTOR * max(res_ref, n * EPS), (res, res_ref)
    assert _stabilising(kind, P, A, B, R2)
    size = np.linalg.norm(P_ref)
    kappa = (_inverse_linearisation_norm(kind, _closed_loop(kind, P_ref, A, B, R2))
             * _residual_normaliser(kind, P_ref, A, B, R1, R2) / size)
    assert np.linalg.norm(P - P_ref) <= 10 * kappa * (res + res_ref + 2 * n * EPS) * size
    return res, res_ref


@pytest.mark.parametrize("k", range(1, 21), ids=lambda k: f"CAREX-{k}")
def test_care_on_the_carex_collection_is_as_accurate_as_scipy(k):
    _check_against_scipy("care", *_as_problem(*_carex(k)))


@pytest.mark.parametrize("k", range(1, 16), ids=lambda k: f"DAREX-{k}")
def test_dare_on_the_darex_collection_is_as_accurate_as_scipy(k):
    _check_against_scipy("dare", *_as_problem(*_darex(k)))


def _infeasible():  # scipy's test_infeasible, from arXiv:1505.04861
    A = np.triu(np.ones((3, 3)))
    A[0, 1] = -1
    return (A, np.array([[1, 1, 0], [0, 0, 1]]).T, np.full_like(A, -2) + np.diag([8, -1, -1.9]),
            np.diag([-10, 0.1]))


UNSOLVABLE = {
    "CARE-infeasible-arXiv-1505.04861": ("care", _infeasible(), "imaginary axis"),
    "CARE-singular-R2-CAREX-1": ("care", (*_carex(1)[:3], 0.0), "R2 is singular"),
    "CARE-not-stabilisable": ("care", (np.diag([1.0, -1.0]), [[0.0], [1.0]], np.eye(2), 1.0),
                              "not stabilisable"),
    "CARE-uncontrollable-mode-on-the-axis": (
        "care", (np.array([[0, 1.0, 0], [-1, 0, 0], [0, 0, -1]]), [[0.0], [0], [1]], np.eye(3),
                 1.0),
        "not stabilisable"),
    "CARE-unobservable-mode-on-the-axis": (
        "care", (np.array([[0, 1.0], [-1, 0]]), [[0.0], [1]], np.zeros((2, 2)), 1.0),
        "not observable"),
    "DARE-not-stabilisable": ("dare", (np.diag([1.5, 0.5]), [[0.0], [1.0]], np.eye(2), 1.0),
                              "not stabilisable"),
    "DARE-unobservable-mode-on-the-circle": (
        "dare", (np.array([[0, 1.0], [-1, 0]]), [[0.0], [1]], np.zeros((2, 2)), 1.0),
        "not observable"),
    "DARE-singular-R2-and-R2+BtPB": ("dare", (0.5 * np.eye(2), np.zeros((2, 1)), np.eye(2), 0.0),
                                     "singular"),
}


@pytest.mark.parametrize("name", UNSOLVABLE)
def test_where_scipy_fails_riccati_error_says_why_in_one_line(name):
    kind, problem, reason = UNSOLVABLE[name]
    assert _check_against_scipy(kind, *_as_problem(*problem)) is None
    with pytest.raises(riccati.RiccatiError, match=reason):
        _solvers(kind)[0](*_as_problem(*problem))


# The three defects of issue 14, each on the example the issue found it on.

def test_issue_14_dare_with_a_singular_R2_is_solved_as_scipy_solves_it():
    # DAREX 3 has R2 = 0; the DARE needs only R2 + B^T P B invertible (1 here).
    A, B, R1, R2 = _as_problem(*_darex(3))
    P = riccati.dare(A, B, R1, R2)
    assert riccati.dare_residual(P, A, B, R1, R2) <= RESIDUAL_FACTOR * 2 * EPS
    assert np.allclose(P, sla.solve_discrete_are(A, B, R1, R2), rtol=1e-12)
    # ... and where R2 + B^T P B is singular too, a RiccatiError, not numpy's LinAlgError.
    with pytest.raises(riccati.RiccatiError, match="singular"):
        riccati.dare(0.5 * np.eye(2), np.zeros((2, 1)), np.eye(2), np.zeros((1, 1)))


def test_issue_14_care_with_hamiltonian_eigenvalues_5e_13_from_the_axis_is_solved():
    # CAREX 14: two lightly (1e-6) damped and anti-damped oscillators; the Hamiltonian's
    # eigenvalues are 5e-13 from the imaginary axis and scipy solves it to 14 decimals.
    A, B, R1, R2 = _as_problem(*_carex(14))
    S = B @ B.T
    w = np.linalg.eigvals(np.block([[A, -S], [-R1, -A.T]]))
    assert np.abs(w.real).min() < 1e-12
    P = riccati.care(A, B, R1, R2)
    ref = sla.solve_continuous_are(A, B, R1, R2)
    assert riccati.care_residual(P, A, B, R1, R2) <= RESIDUAL_FACTOR * max(
        riccati.care_residual(ref, A, B, R1, R2), 4 * EPS)


# scipy's own tests of these examples (test_solvers.py) hold its residual X - A^T X A + ... to
# these absolute tolerances: flightfaux's answers were 3, 2 and 80 times above them.
SCIPY_DAREX_ATOL = {6: 1.5e-13, 9: 1.5e-13, 11: 1.5e-12}


@pytest.mark.parametrize("k", SCIPY_DAREX_ATOL, ids=lambda k: f"DAREX-{k}")
def test_issue_14_dare_residuals_pass_scipys_own_test_of_the_example(k):
    A, B, R1, R2 = _as_problem(*_darex(k))
    X = riccati.dare(A, B, R1, R2)
    XA, XB = X @ A, X @ B
    res = A.T @ XA - X + R1 - A.T @ XB @ np.linalg.solve(R2 + B.T @ XB, B.T @ XA)
    assert np.abs(res).max() <= SCIPY_DAREX_ATOL[k]


def test_the_examples_dares_reach_scipys_accuracy():
    # The RTAC of Examples 5.2 and 5.4, Euler at Ts, at states along its first transient: the
    # symplectic path alone gave relative residuals of 1e-12 to 1e-11 here, scipy 1e-15.
    from flightfaux.models import rtac
    plant = rtac.model().using("A1").euler(rtac.TS_S)
    X = np.outer(np.linspace(0.0, 1.0, 5), rtac.X0)
    R1, R2 = np.diag([1.0, 1.0, 1.0, 1.0]), np.array([[5.0]])
    for x in X:
        A, B = plant.A(x), plant.B(x)
        P = riccati.dare(A, B, R1, R2)
        c = np.linalg.norm(R2, 2)
        ref = c * sla.solve_discrete_are(A, B, R1 / c, R2 / c)
        assert riccati.dare_residual(P, A, B, R1, R2) <= RESIDUAL_FACTOR * max(
            riccati.dare_residual(ref, A, B, R1, R2), 4 * EPS)


def test_stein_kernel_solves_the_discrete_lyapunov_equation():
    rng = np.random.default_rng(11)
    for n in (1, 3, 6):
        A = rng.normal(size=(n, n))
        A *= 0.9 / np.abs(np.linalg.eigvals(A)).max()
        Q = rng.normal(size=(n, n))
        Q = Q + Q.T
        m = n * (n + 1) // 2
        X = np.empty((n, n))
        assert kernels.stein_into(X, A, Q, np.empty((m, m)), np.empty((m, m)), np.empty((m, 1)),
                                  np.empty((m, 1)))
        assert np.allclose(X, sla.solve_discrete_lyapunov(A.T, Q), rtol=1e-10, atol=1e-12)


def test_dare_newton_does_not_certify_an_anti_stabilising_solution():
    # From the anti-stabilising solution (the unstable eigenvectors of the symplectic matrix),
    # a Newton correction stays there; neither the compiled certificate nor the eigenvalues
    # may pass it, and dare still returns the stabilising solution.
    rng = np.random.default_rng(5)
    A, B, R1, R2 = random_system(rng, 4, 2)
    A = np.eye(4) + 0.05 * A
    AinvT = np.linalg.inv(A).T
    S = B @ np.linalg.solve(R2, B.T)
    w, V = np.linalg.eig(np.block([[A + S @ AinvT @ R1, -S @ AinvT], [-AinvT @ R1, AinvT]]))
    Vu = V[:, np.abs(w) > 1]
    anti = np.real(Vu[4:] @ np.linalg.inv(Vu[:4]))
    anti = 0.5 * (anti + anti.T) * (1 + 1e-9)  # off the solution, so that a correction is taken
    P, Acl, _, res0, res, certified = kernels.dare_newton(anti[None], A[None], B[None], R1, R2,
                                                          4 * EPS, 3)
    assert res[0] < res0[0] and not certified[0]
    _, _, ok, _ = riccati._dare_refined(anti[None], A[None], B[None], R1, R2)
    assert not ok[0]
    assert np.allclose(riccati.dare(A, B, R1, R2), sla.solve_discrete_are(A, B, R1, R2), rtol=1e-9)


@pytest.mark.parametrize("kind", ["care", "dare"])
@pytest.mark.parametrize("bad", ["A", "B", "R1", "R2"])
def test_data_that_is_not_finite_is_refused_as_such(kind, bad):
    example = _carex(3) if kind == "care" else _darex(6)
    problem = dict(zip("A B R1 R2".split(), _as_problem(*example)))
    problem[bad] = problem[bad].copy()
    problem[bad][0, 0] = np.nan
    with pytest.raises(riccati.RiccatiError, match="not finite"):
        _solvers(kind)[0](*problem.values())
