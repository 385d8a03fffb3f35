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
    S = B @ np.linalg.solve(R2, B.T)
    res = A.T @ P + P @ A - P @ S @ P + R1
    scale = 2 * np.linalg.norm(A.T @ P) + np.linalg.norm(P @ S @ P) + np.linalg.norm(R1)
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


def care(A, B, R1, R2) -> np.ndarray:
    """Stabilising solution P of the CARE A^T P + P A - P S P + R1 = 0, (2.10), (5.11).

    Raises RiccatiError where (A, B) is not stabilisable at this point or the
    Hamiltonian has eigenvalues on the imaginary axis.
    """
    A, B, R1, R2 = _check_shapes(A, B, R1, R2)
    try:
        P = sla.solve_continuous_are(A, B, R1, R2)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise RiccatiError(f"CARE has no stabilising solution: {exc}") from None
    K = continuous_gain(P, B, R2)
    return _validated(P, np.linalg.eigvals(A + B @ K), lambda e: np.all(e.real < 0), "CARE")


def dare(A, B, R1, R2) -> np.ndarray:
    """Stabilising solution P of the DARE (3.43), (5.24)."""
    A, B, R1, R2 = _check_shapes(A, B, R1, R2)
    try:
        P = sla.solve_discrete_are(A, B, R1, R2)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise RiccatiError(f"DARE has no stabilising solution: {exc}") from None
    K = discrete_gain(P, A, B, R2)
    return _validated(P, np.linalg.eigvals(A + B @ K), lambda e: np.all(np.abs(e) < 1), "DARE")


def riccati_rhs(P, A, S, R1) -> np.ndarray:
    """Pdot = A^T P + P A - P S P + R1, the forward Riccati equation (2.46), (4.4), (6.10)."""
    return A.T @ P + P @ A - P @ S @ P + R1


def fpre_continuous_step(P, A, S, R1, dt: float) -> np.ndarray:
    """One RK4 step of the forward Riccati equation (2.46) with A, S frozen over dt.

    Raises RiccatiError if the solution leaves the finite numbers (finite escape).
    """
    with np.errstate(over="ignore", invalid="ignore"):  # escape is detected just below
        k1 = riccati_rhs(P, A, S, R1)
        k2 = riccati_rhs(P + 0.5 * dt * k1, A, S, R1)
        k3 = riccati_rhs(P + 0.5 * dt * k2, A, S, R1)
        k4 = riccati_rhs(P + dt * k3, A, S, R1)
        Pn = _sym(P + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4))
    if not np.all(np.isfinite(Pn)):
        raise RiccatiError("forward Riccati solution is no longer finite (finite escape)")
    return Pn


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


def fpre_closed_form(A, B, R1, R2, P0, t: float) -> np.ndarray:
    """P(t) = P + e^{A_bar^T t}(P0 - P)[I + W(t)(P0 - P)]^-1 e^{A_bar t}, (2.48), LTI plants."""
    A, B, R1, R2 = _check_shapes(A, B, R1, R2)
    P = care(A, B, R1, R2)
    S = B @ np.linalg.solve(R2, B.T)
    Abar = A - S @ P
    E = sla.expm(Abar * t)
    D = np.asarray(P0, dtype=float) - P
    W = gramian(Abar, S, t)
    return _sym(P + E.T @ D @ np.linalg.solve(np.eye(A.shape[0]) + W @ D, E))


def bpre_closed_form(A, B, R1, R2, Pf, t: float, tf: float) -> np.ndarray:
    """The backward Riccati solution (2.5) at time t for final weight Pf at tf, (2.20)."""
    return fpre_closed_form(A, B, R1, R2, Pf, tf - t)
