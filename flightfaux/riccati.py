"""Riccati equations: algebraic (CARE/DARE), forward-propagating, and Chapter 2's closed forms.

Every solver here either returns a solution that has been checked (finite,
symmetric, stabilising) or raises :class:`RiccatiError` with the reason, so a
controller can never act on a silent NaN.

Notation follows the thesis: S = B R2^-1 B^T; R1 the state weight, R2 the input
weight; P the control Riccati solution; K the gain.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla


class RiccatiError(RuntimeError):
    """A Riccati equation has no acceptable solution (not stabilising, non-finite, escaped)."""


def _sym(P: np.ndarray) -> np.ndarray:
    return 0.5 * (P + P.T)


def _check_shapes(A, B, R1, R2):
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    B = np.asarray(B, dtype=float).reshape(n, -1)
    m = B.shape[1]
    R1 = np.atleast_2d(np.asarray(R1, dtype=float))
    R2 = np.atleast_2d(np.asarray(R2, dtype=float))
    if A.shape != (n, n):
        raise ValueError(f"A must be square, got shape {A.shape}")
    if R1.shape != (n, n):
        raise ValueError(f"R1 must be {n}x{n} to match A, got {R1.shape}")
    if R2.shape != (m, m):
        raise ValueError(f"R2 must be {m}x{m} to match B's {m} columns, got {R2.shape}")
    return A, B, R1, R2


def care_residual(P, A, B, R1, R2) -> float:
    """Relative residual of A^T P + P A - P S P + R1 = 0 (2.10)."""
    A, B, R1, R2 = _check_shapes(A, B, R1, R2)
    return _care_residual(P, A, B @ np.linalg.solve(R2, B.T), R1)


def _care_residual(P, A, S, R1) -> float:
    AtP = A.T @ P
    PSP = P @ S @ P
    res = AtP + AtP.T - PSP + R1
    scale = 2 * np.linalg.norm(AtP) + np.linalg.norm(PSP) + np.linalg.norm(R1)
    return float(np.linalg.norm(res) / max(scale, np.finfo(float).tiny))


def dare_residual(P, A, B, R1, R2) -> float:
    """Relative residual of the DARE (3.43), (5.24)."""
    A, B, R1, R2 = _check_shapes(A, B, R1, R2)
    BtPA = B.T @ P @ A
    G = B.T @ P @ B + R2
    rhs = A.T @ P @ A - BtPA.T @ np.linalg.solve(G, BtPA) + R1
    scale = np.linalg.norm(P) + np.linalg.norm(A.T @ P @ A) + np.linalg.norm(R1)
    return float(np.linalg.norm(P - rhs) / max(scale, np.finfo(float).tiny))


def continuous_gain(P, B, R2) -> np.ndarray:
    """K = -R2^-1 B^T P, (2.4), (5.10)."""
    return -np.linalg.solve(np.atleast_2d(R2), np.asarray(B).T @ P)


def discrete_gain(P, A, B, R2) -> np.ndarray:
    """K = -(B^T P B + R2)^-1 B^T P A, (3.42), (5.23), (6.2)."""
    B = np.asarray(B)
    return -np.linalg.solve(B.T @ P @ B + np.atleast_2d(R2), B.T @ P @ A)


def _validated(P, closed_loop_eigs, stable, what: str) -> np.ndarray:
    if not np.all(np.isfinite(P)):
        raise RiccatiError(f"{what}: solution is not finite")
    if not stable(closed_loop_eigs):
        raise RiccatiError(f"{what}: solution is not stabilising "
                           f"(closed-loop eigenvalues {np.round(closed_loop_eigs, 6).tolist()})")
    return _sym(P)


CARE_TOL = 1e-9  # relative residual accepted from the fast path before falling back to scipy


def _from_stable_subspace(V, stable, n: int):
    """P = X2 X1^-1 from the eigenvectors [X1; X2] of the n stable eigenvalues, or None."""
    if stable.sum() != n:
        return None
    X1, X2 = V[:n, stable], V[n:, stable]
    try:
        P = np.linalg.solve(X1.T, X2.T).T
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(P)) or np.abs(P.imag).max() > 1e-8 * max(np.abs(P).max(), 1.0):
        return None
    return _sym(P.real)


def _care_hamiltonian(A, S, R1):
    """P from the stable eigenvectors of the Hamiltonian [[A, -S], [-R1, -A^T]], or None.

    Small dense problems (the aircraft's 6x6 and 4x4) cost one 2n x 2n eigen-
    decomposition here, an order of magnitude less than scipy's ordered-QZ
    solver; ``None`` means this path cannot vouch for its answer.
    """
    n = A.shape[0]
    w, V = np.linalg.eig(np.block([[A, -S], [-R1, -A.T]]))
    scale = max(np.abs(w).max(), 1.0)
    if np.any(np.abs(w.real) <= 1e-10 * scale):
        raise RiccatiError("CARE has no stabilising solution: the Hamiltonian has eigenvalues "
                           "on the imaginary axis (an uncontrollable or unobservable mode there)")
    return _from_stable_subspace(V, w.real < 0, n)


def care(A, B, R1, R2) -> np.ndarray:
    """Stabilising solution P of the CARE A^T P + P A - P S P + R1 = 0, (2.10), (5.11).

    Tries the Hamiltonian eigenvector solution first and accepts it when its
    relative residual is below CARE_TOL; otherwise uses scipy's Schur solver.
    Raises RiccatiError where (A, B) is not stabilisable at this point or the
    Hamiltonian has eigenvalues on the imaginary axis.
    """
    A, B, R1, R2 = _check_shapes(A, B, R1, R2)
    S = B @ np.linalg.solve(R2, B.T)
    P = _care_hamiltonian(A, S, R1)
    if P is not None and _care_residual(P, A, S, R1) <= CARE_TOL:
        return P
    try:
        P = sla.solve_continuous_are(A, B, R1, R2)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise RiccatiError(f"CARE has no stabilising solution: {exc}") from None
    K = continuous_gain(P, B, R2)
    return _validated(P, np.linalg.eigvals(A + B @ K), lambda e: np.all(e.real < 0), "CARE")


def _dare_symplectic(A, B, R1, R2):
    """P from the stable eigenvectors of the symplectic matrix of the DARE, or None.

    Z = [[A + S A^-T R1, -S A^-T], [-A^-T R1, A^-T]] (S = B R2^-1 B^T) needs A
    invertible, which the Euler models I + Ts A_c are; one 2n x 2n eigen-
    decomposition replaces scipy's ordered QZ.  ``None``: cannot vouch for it.
    """
    n = A.shape[0]
    try:
        AinvT = np.linalg.inv(A).T
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(AinvT)) or np.abs(AinvT).max() > 1e8:
        return None
    S = B @ np.linalg.solve(R2, B.T)
    Z = np.block([[A + S @ AinvT @ R1, -S @ AinvT], [-AinvT @ R1, AinvT]])
    w, V = np.linalg.eig(Z)
    mod = np.abs(w)
    if np.any(np.abs(mod - 1.0) <= 1e-10):
        raise RiccatiError("DARE has no stabilising solution: the symplectic matrix has "
                           "eigenvalues on the unit circle (an uncontrollable or unobservable "
                           "mode there)")
    return _from_stable_subspace(V, mod < 1.0, n)


def dare(A, B, R1, R2) -> np.ndarray:
    """Stabilising solution P of the DARE (3.43), (5.24).

    Tries the symplectic eigenvector solution first and accepts it when its
    relative residual is below CARE_TOL; otherwise scipy's QZ solver on the
    weights divided by ||R2|| (the DARE is homogeneous in (R1, R2) and the gain
    unchanged; scipy fails on well-posed problems with R2 >> R1 otherwise).
    """
    A, B, R1, R2 = _check_shapes(A, B, R1, R2)
    P = _dare_symplectic(A, B, R1, R2)
    if P is not None and dare_residual(P, A, B, R1, R2) <= CARE_TOL:
        return P
    c = float(np.linalg.norm(R2, 2))
    try:
        P = c * sla.solve_discrete_are(A, B, R1 / c, R2 / c)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise RiccatiError(f"DARE has no stabilising solution: {exc}") from None
    K = discrete_gain(P, A, B, R2)
    return _validated(P, np.linalg.eigvals(A + B @ K), lambda e: np.all(np.abs(e) < 1), "DARE")


def riccati_rhs(P, A, S, R1) -> np.ndarray:
    """Pdot = A^T P + P A - P S P + R1, the forward Riccati equation (2.46), (4.4), (6.10)."""
    return A.T @ P + P @ A - P @ S @ P + R1


RK4_STABLE_STEP = 1.5  # |lambda| h kept below this; RK4's real-axis stability limit is 2.78


def fpre_continuous_step(P, A, S, R1, dt: float) -> np.ndarray:
    """Integrate the forward Riccati equation (2.46) over dt with A, S frozen (RK4).

    The equation's linearisation has the eigenvalues lambda_i + lambda_j of
    A - S P; the step is split so that 2 max|eig(A - S P)| h stays within RK4's
    stability region (a fast closed loop would otherwise make P blow up
    numerically rather than physically).  The eigenvalues, not a matrix norm:
    for a structure in modal coordinates the norm is Omega^2 where the
    eigenvalues are +-j Omega.  This bounds stability, not accuracy.  Raises
    RiccatiError on finite escape.
    """
    with np.errstate(over="ignore", invalid="ignore"):  # escape is detected below
        M = A - S @ P
        rate = 2.0 * np.max(np.abs(np.linalg.eigvals(M))) if np.all(np.isfinite(M)) else np.inf
        n = max(1, int(np.ceil(rate * dt / RK4_STABLE_STEP))) if np.isfinite(rate) else 1
        h = dt / n
        for _ in range(n):
            k1 = riccati_rhs(P, A, S, R1)
            k2 = riccati_rhs(P + 0.5 * h * k1, A, S, R1)
            k3 = riccati_rhs(P + 0.5 * h * k2, A, S, R1)
            k4 = riccati_rhs(P + h * k3, A, S, R1)
            P = _sym(P + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4))
    if not np.all(np.isfinite(P)):
        raise RiccatiError("forward Riccati solution is no longer finite (finite escape)")
    return P


def fpre_discrete_step(P, A, B, R1, R2) -> np.ndarray:
    """P_{k+1} = A^T P A - A^T P B (B^T P B + R2)^-1 B^T P A + R1, (3.45), (6.3)."""
    BtPA = B.T @ P @ A
    Pn = _sym(A.T @ P @ A - BtPA.T @ np.linalg.solve(B.T @ P @ B + R2, BtPA) + R1)
    if not np.all(np.isfinite(Pn)):
        raise RiccatiError("forward difference Riccati solution is no longer finite")
    return Pn


# ---- Chapter 2's closed forms (test oracles and Example 2.x curves) ----------

def gramian(A, S, t: float) -> np.ndarray:
    """W(t) = int_0^t e^{A s} S e^{A^T s} ds of (2.13) for a Hurwitz A (the closed-loop A_bar).

    Computed as W_inf - e^{A t} W_inf e^{A^T t}, with W_inf from the Lyapunov
    equation (2.16): well conditioned for every t, unlike a block exponential
    whose e^{-A t} part overflows for long horizons.
    """
    if not np.all(np.linalg.eigvals(A).real < 0):
        raise ValueError("gramian needs a Hurwitz matrix (the closed-loop A_bar of (2.11))")
    W_inf = sla.solve_continuous_lyapunov(A, -S)
    E = sla.expm(A * t)
    return _sym(W_inf - E @ W_inf @ E.T)


def fpre_closed_form(A, B, R1, R2, P0, t):
    """P(t) = P + e^{A_bar^T t}(P0 - P)[I + W(t)(P0 - P)]^-1 e^{A_bar t}, (2.48), LTI plants.

    ``t`` a number gives one n x n matrix; an array of times gives an array of
    them (one ARE and one Lyapunov solve for all).
    """
    A, B, R1, R2 = _check_shapes(A, B, R1, R2)
    times = np.atleast_1d(np.asarray(t, dtype=float))
    if np.any(times < 0):
        raise ValueError(f"the closed form (2.48) holds for t >= 0, got t = {times.min()}")
    P = care(A, B, R1, R2)
    S = B @ np.linalg.solve(R2, B.T)
    Abar = A - S @ P
    W_inf = sla.solve_continuous_lyapunov(Abar, -S)  # (2.16)
    D = np.asarray(P0, dtype=float) - P
    n = A.shape[0]
    out = np.empty((times.size, n, n))
    for i, ti in enumerate(times):
        E = sla.expm(Abar * ti)
        W = W_inf - E @ W_inf @ E.T  # (2.13), as gramian()
        out[i] = _sym(P + E.T @ D @ np.linalg.solve(np.eye(n) + W @ D, E))
    return out[0] if np.ndim(t) == 0 else out


def bpre_closed_form(A, B, R1, R2, Pf, t, tf: float):
    """The backward Riccati solution (2.5) at time(s) t <= tf for final weight Pf at tf, (2.20)."""
    times = np.asarray(t, dtype=float)
    if np.any(times > tf * (1 + 1e-12)):
        raise ValueError(f"the BPRE solution (2.20) is defined on [0, tf = {tf}] only")
    return fpre_closed_form(A, B, R1, R2, Pf, np.maximum(tf - times, 0.0))
