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

from flightfaux import kernels


class RiccatiError(RuntimeError):
    """A Riccati equation has no acceptable solution (not stabilising, non-finite, escaped)."""


def _sym(P: np.ndarray) -> np.ndarray:
    return 0.5 * (P + P.mT)


def _f64(M) -> np.ndarray:
    return np.ascontiguousarray(M, dtype=float)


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
    return float(kernels.care_relative_residual(_f64(P), _f64(A), _f64(S), _f64(R1)))


def dare_residual(P, A, B, R1, R2):
    """Relative residual of the DARE (3.43), (5.24); for stacks of P, A, B, one per point."""
    if np.ndim(A) == 2:
        A, B, R1, R2 = _check_shapes(A, B, R1, R2)
    Bt = B.mT
    BtPA = Bt @ P @ A
    AtPA = A.mT @ P @ A
    rhs = AtPA - BtPA.mT @ np.linalg.solve(Bt @ P @ B + R2, BtPA) + R1

    def fro(M):  # one formula for one point and for a stack: the same residual either way
        return np.sqrt(np.sum(M * M, axis=(-2, -1)))

    res = fro(P - rhs) / np.maximum(fro(P) + fro(AtPA) + fro(R1), np.finfo(float).tiny)
    return float(res) if np.ndim(res) == 0 else res


def continuous_gain(P, B, R2) -> np.ndarray:
    """K = -R2^-1 B^T P, (2.4), (5.10)."""
    return -np.linalg.solve(np.atleast_2d(R2), np.asarray(B).T @ P)


def _solve_small(G, X) -> np.ndarray:
    """G^-1 X for the m x m G = B^T P B + R2 of the discrete laws (m inputs or outputs).

    With one input G is 1 x 1 and this is a division: for a batch of points it costs
    a few percent of np.linalg.solve, whose set-up per matrix dominates a batched step.
    """
    return X / G if G.shape[-1] == 1 else np.linalg.solve(G, X)


def discrete_gain(P, A, B, R2) -> np.ndarray:
    """K = -(B^T P B + R2)^-1 B^T P A, (3.42), (5.23), (6.2); stacks (..., n, n) broadcast."""
    BtP = np.asarray(B).mT @ P
    return -_solve_small(BtP @ B + np.atleast_2d(R2), BtP @ A)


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


# Relative residual the warm-started Newton iterations stop at: a tenth of CARE_TOL.  At 120 Hz
# one iteration reaches it at 70-90 % of the aircraft's steps, two always (1e-12 needs two at half).
NEWTON_TOL = 1e-10
NEWTON_MAX_ITER = 8  # quadratic convergence: from a nearby P, one or two suffice


def care_from_guess(A, B, R1, R2inv, P_guess) -> np.ndarray | None:
    """The stabilising CARE solution by Newton-Kleinman iterations from P_guess, or None.

    The fast path for a sequence of nearby problems (SDRE gains at every step): the
    previous step's P is a stabilising guess, and one or two Newton steps
    (kernels.care_newton) reach a relative residual of NEWTON_TOL.  The answer is
    returned only when its residual is below CARE_TOL and Lyapunov's theorem
    certifies A - S P Hurwitz; otherwise None and the caller solves from scratch
    with :func:`care`.  Arguments as float64 arrays; ``R2inv`` is R2^-1.
    """
    S, _ = kernels.input_weight(_f64(B), _f64(R2inv))
    P, res, ok = kernels.care_newton(_f64(A), S, _f64(R1), _f64(P_guess), NEWTON_TOL,
                                     NEWTON_MAX_ITER)
    return P if ok and res <= CARE_TOL else None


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
    Stacks A (N, n, n), B (N, n, m): a list of N answers from one call for all.
    """
    n = A.shape[-1]
    try:
        AinvT = np.linalg.inv(A).mT
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(AinvT)) or np.abs(AinvT).max() > 1e8:
        return None
    S = B @ np.linalg.solve(R2, B.mT)
    Z = np.concatenate([np.concatenate([A + S @ AinvT @ R1, -S @ AinvT], axis=-1),
                        np.concatenate([-AinvT @ R1, AinvT], axis=-1)], axis=-2)
    w, V = np.linalg.eig(Z)
    mod = np.abs(w)
    if np.any(np.abs(mod - 1.0) <= 1e-10):
        raise RiccatiError("DARE has no stabilising solution: the symplectic matrix has "
                           "eigenvalues on the unit circle (an uncontrollable or unobservable "
                           "mode there)")
    if A.ndim == 2:
        return _from_stable_subspace(V, mod < 1.0, n)
    # eig of one matrix with real eigenvalues returns real vectors; a stack is complex if any
    # matrix's are: take each point's as eig of it alone would give, so that it rounds alike.
    return [_from_stable_subspace(v if np.any(wi.imag) else v.real, m < 1.0, n)
            for v, wi, m in zip(V, w, mod, strict=True)]


def dare(A, B, R1, R2) -> np.ndarray:
    """Stabilising solution P of the DARE (3.43), (5.24).

    Tries the symplectic eigenvector solution first and accepts it when its
    relative residual is below CARE_TOL; otherwise scipy's QZ solver on the
    weights divided by ||R2|| (the DARE is homogeneous in (R1, R2) and the gain
    unchanged; scipy fails on well-posed problems with R2 >> R1 otherwise).
    Stacks A (N, n, n) and B (N, n, m) or (n, m) give the N solutions, stacked.
    """
    if np.ndim(A) == 3:
        return _dare_stack(np.asarray(A, dtype=float), np.asarray(B, dtype=float), R1, R2)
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


def _dare_stack(A, B, R1, R2) -> np.ndarray:
    """:func:`dare` at each point of a stack, each point's solution equal to the bit to dare's
    for it alone: the symplectic path and its residual check in one call for all points, and
    dare itself for the points that check does not pass.  A point without a stabilising
    solution raises RiccatiError for the stack, as dare raises for it."""
    B = np.broadcast_to(B, A.shape[:1] + B.shape[-2:])
    _, _, R1, R2 = _check_shapes(A[0], B[0], R1, R2)
    fast = _dare_symplectic(A, B, R1, R2) or [None] * len(A)
    # Checked on A and B as given: a copy in another memory layout could round the residual
    # differently from dare's own check and decide a point near CARE_TOL the other way.
    trial = np.stack([np.zeros(A.shape[1:]) if P is None else P for P in fast])
    ok = dare_residual(trial, A, B, R1, R2) <= CARE_TOL
    return np.stack([P if P is not None and good else dare(A[i], B[i], R1, R2)
                     for i, (P, good) in enumerate(zip(fast, ok, strict=True))])


def riccati_rhs(P, A, S, R1) -> np.ndarray:
    """Pdot = A^T P + P A - P S P + R1, the forward Riccati equation (2.46), (4.4), (6.10).

    For symmetric P and S, the equation's domain: the upper triangle is computed and mirrored.
    """
    return kernels.riccati_rhs(_f64(P), _f64(A), _f64(S), _f64(R1))


RK4_STABLE_STEP = 1.5  # rho h kept below this; RK4's real-axis stability limit is 2.78


def fpre_continuous_step(P, A, S, R1, dt: float) -> np.ndarray:
    """Integrate the forward Riccati equation (2.46) over dt with A, S frozen (RK4).

    The equation's linearisation has the eigenvalues lambda_i + lambda_j of
    A - S P; the step is split so that 2 rho(A - S P) h stays within RK4's
    stability region (a fast closed loop would otherwise make P blow up
    numerically rather than physically).  rho is bounded by ||(A - S P)^8||^(1/8),
    not by a norm of A - S P: for a structure in modal coordinates the norm is
    Omega^2 where the eigenvalues are +-j Omega (see kernels.spectral_radius_bound).
    This bounds stability, not accuracy.  Raises RiccatiError on finite escape.
    """
    with np.errstate(over="ignore", invalid="ignore"):  # escape is detected below
        P = kernels.fpre_rk4(_f64(P), _f64(A), _f64(S), _f64(R1), float(dt), RK4_STABLE_STEP)
    if not np.all(np.isfinite(P)):
        raise RiccatiError("forward Riccati solution is no longer finite (finite escape)")
    return P


def fpre_discrete_step(P, A, B, R1, R2) -> np.ndarray:
    """P_{k+1} = A^T P A - A^T P B (B^T P B + R2)^-1 B^T P A + R1, (3.45), (6.3).

    Stacks (..., n, n) of P, A, B broadcast: a batch of points steps at once.
    """
    return discrete_gain_step(P, A, B, R1, R2)[1]


def discrete_gain_step(P, A, B, R1, R2) -> tuple[np.ndarray, np.ndarray]:
    """(K_k, P_{k+1}): the gain (5.23) at P_k and the step (3.45) from it.

    (3.45) is written P_{k+1} = A^T P_k (A + B K_k) + R1, so that the gain and the
    step share B^T P B + R2 and B^T P A: a discrete FPRE law needs both each step.
    """
    K = discrete_gain(P, A, B, R2)
    Pn = _sym(A.mT @ P @ (A + B @ K) + R1)
    if not np.all(np.isfinite(Pn)):
        raise RiccatiError("forward difference Riccati solution is no longer finite")
    return K, Pn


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
