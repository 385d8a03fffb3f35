"""Riccati equations: algebraic (CARE/DARE), forward-propagating, and Chapter 2's closed forms.

Every solver here either returns a solution that has been checked (finite,
symmetric, stabilising) or raises :class:`RiccatiError` with the reason, so a
controller can never act on a silent NaN.

Notation follows the thesis: S = B R2^-1 B^T; R1 the state weight, R2 the input
weight; P the control Riccati solution; K the gain.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg as sla

from flightfaux import kernels


class RiccatiError(RuntimeError):
    """A Riccati equation has no acceptable solution (not stabilising, non-finite, escaped).

    The message says why in one line: not stabilisable, a mode on the imaginary axis or the
    unit circle, a singular R2 (CARE) or R2 + B^T P B (DARE), non-finite data, ..."""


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


EPS = np.finfo(float).eps

# Acceptance (issue 14).  A relative residual of n EPS is the rounding of the residual's own
# evaluation (each entry an n-term sum of products): below it two answers cannot be ranked.
# A solution is accepted at ACCEPT_FACTOR n EPS, within the spread of backward-stable solvers'
# residuals (scipy's own run from 1e-16 to 3e-14 on well-conditioned problems); where it
# cannot be reached, the best residual of the answers found (refined and scipy's) is taken.
ACCEPT_FACTOR = 10.0
CARE_TOL = 1e-9  # an eigenvector answer above this is not trusted at all (nor care_from_guess's)
DARE_NEWTON_MAX_ITER = 3  # corrections of an answer near the solution: one suffices, as a rule
KRONECKER_MAX_N = 12  # up to this size the DARE's corrections are compiled (n(n+1)/2 unknowns)


def accept_tol(n: int) -> float:
    """The relative residual at which an answer is accepted as it is: ACCEPT_FACTOR n EPS."""
    return ACCEPT_FACTOR * n * EPS


def _stabilising(Acl, discrete: bool) -> bool:
    """Whether the closed loop Acl is stable by more than the rounding of its eigenvalues,
    n EPS times the largest |eigenvalue| (1 at least for the DARE): an eigenvalue on the
    imaginary axis or the unit circle computed a hair inside it does not make a solution
    stabilising."""
    try:
        e = np.linalg.eigvals(Acl)
    except (np.linalg.LinAlgError, ValueError):
        return False
    if not np.all(np.isfinite(e)):
        return False
    margin = Acl.shape[-1] * EPS * max(float(np.abs(e).max(initial=0.0)), float(discrete))
    return bool(np.all(np.abs(e) < 1.0 - margin) if discrete else np.all(e.real < -margin))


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


# Eigenvalues this close (relative) to the imaginary axis or the unit circle are not split
# into stable and unstable by the eigenvector paths, which then leave the problem to scipy:
# a double eigenvalue on the axis (a mode there that R1 weighs but B cannot move) is computed
# as a pair split by about sqrt(EPS), one each side.
SPLIT_MARGIN = float(np.sqrt(EPS))


def _care_hamiltonian(A, S, R1):
    """P from the stable eigenvectors of the Hamiltonian [[A, -S], [-R1, -A^T]], or None.

    Small dense problems (the aircraft's 6x6 and 4x4) cost one 2n x 2n eigen-
    decomposition here, an order of magnitude less than scipy's ordered-QZ
    solver; ``None`` means this path cannot vouch for its answer (eigenvalues within
    SPLIT_MARGIN of the imaginary axis among them: scipy's solver may still separate them).
    """
    n = A.shape[0]
    try:
        w, V = np.linalg.eig(np.block([[A, -S], [-R1, -A.T]]))
    except (np.linalg.LinAlgError, ValueError):
        return None
    scale = max(np.abs(w).max(), 1.0)
    if np.any(np.abs(w.real) <= SPLIT_MARGIN * scale):
        return None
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


def _care_refined(P, A, S, R1, max_iter: int = 4):
    """(P, relative residual) after corrections D of Acl^T D + D Acl = -Res(P), each kept only
    where it lowers the residual (stopping at n EPS).

    Acl = A - S P is that of P as given, in real Schur form Acl = U T U^T once, each
    correction a triangular solve (LAPACK trsyl): Newton's method with its first Jacobian
    kept (the chord method), which from an answer near the solution converges as fast as
    refinement needs, at a fraction of a Schur decomposition per step on large problems.
    """
    res = _care_residual(P, A, S, R1)
    floor = A.shape[0] * EPS
    if not res > floor:  # or NaN
        return P, res
    try:
        T, U = sla.schur(A - S @ P)
    except (np.linalg.LinAlgError, ValueError):
        return P, res
    trsyl = sla.get_lapack_funcs("trsyl", (T,))
    for _ in range(max_iter):
        Res = _sym(A.T @ P + P @ A - (P @ S) @ P + R1)
        try:
            Y, scale, info = trsyl(T, T, -(U.T @ Res @ U), trana="T", tranb="N")
        except (np.linalg.LinAlgError, ValueError):
            break
        if info < 0 or not scale > 0:
            break
        Pn = _sym(P + U @ (Y / scale) @ U.T)
        if not np.all(np.isfinite(Pn)):
            break
        rn = _care_residual(Pn, A, S, R1)
        if not rn < res:
            break
        P, res = Pn, rn
        if not res > floor:
            break
    return P, res


def care(A, B, R1, R2) -> np.ndarray:
    """Stabilising solution P of the CARE A^T P + P A - P S P + R1 = 0, (2.10), (5.11).

    The Hamiltonian eigenvector solution is returned as it is when its relative residual is
    at most :func:`accept_tol` (n EPS times ACCEPT_FACTOR).  Otherwise it is refined by
    Newton corrections, and returned once refined to that residual with a stable closed
    loop; failing that, scipy's Schur solver runs (refined alike where its residual is
    above the tolerance) and the stabilising answer with the smallest residual is returned:
    never a worse one than scipy's.  Raises RiccatiError, with the reason, where there is
    no stabilising solution (not stabilisable, a mode on the imaginary axis, R2 singular).
    """
    A, B, R1, R2 = _check_shapes(A, B, R1, R2)
    n = A.shape[0]
    try:
        S = B @ np.linalg.solve(R2, B.T)
    except np.linalg.LinAlgError:
        raise RiccatiError("CARE has no solution: R2 is singular (the CARE needs R2 "
                           "invertible)") from None
    tol = accept_tol(n)
    candidates = []
    P = _care_hamiltonian(A, S, R1)
    if P is not None:
        res = _care_residual(P, A, S, R1)
        if res <= tol:
            return P
        refined, res_refined = _care_refined(P, A, S, R1)
        if res_refined < res and _stabilising(A - S @ refined, discrete=False):
            P, res = refined, res_refined
        if res <= tol:
            return P
        if res <= CARE_TOL:
            candidates.append((res, P))
    detail = None
    try:
        P = _sym(sla.solve_continuous_are(A, B, R1, R2))
    except (np.linalg.LinAlgError, ValueError) as exc:
        detail = str(exc)
    else:
        if np.all(np.isfinite(P)) and _stabilising(A - S @ P, discrete=False):
            res = _care_residual(P, A, S, R1)
            if res > tol and all(res < r for r, _ in candidates):  # else the first is better
                refined, res_refined = _care_refined(P, A, S, R1)
                if res_refined < res and _stabilising(A - S @ refined, discrete=False):
                    P, res = refined, res_refined
            candidates.append((res, P))
        else:
            detail = "scipy's solution is not stabilising"
    if not candidates:
        raise RiccatiError(why_no_solution("CARE", A, B, R1, R2, detail))
    return min(candidates, key=lambda c: c[0])[1]


def _dare_symplectic(A, B, R1, R2):
    """P from the stable eigenvectors of the symplectic matrix of the DARE, or None.

    Z = [[A + S A^-T R1, -S A^-T], [-A^-T R1, A^-T]] (S = B R2^-1 B^T) needs A and R2
    invertible, which the Euler models I + Ts A_c and their weights are; one 2n x 2n eigen-
    decomposition replaces scipy's ordered QZ.  ``None``: cannot vouch for it (eigenvalues
    within SPLIT_MARGIN of the unit circle among them: scipy's solver may still split them).
    Stacks A (N, n, n), B (N, n, m): a list of N answers from one call for all.
    """
    n = A.shape[-1]
    try:
        AinvT = np.linalg.inv(A).mT
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(AinvT)) or np.abs(AinvT).max() > 1e8:
        return None
    try:
        S = B @ np.linalg.solve(R2, B.mT)
        Z = np.concatenate([np.concatenate([A + S @ AinvT @ R1, -S @ AinvT], axis=-1),
                            np.concatenate([-AinvT @ R1, AinvT], axis=-1)], axis=-2)
        w, V = np.linalg.eig(Z)
    except (np.linalg.LinAlgError, ValueError):
        return None
    mod = np.abs(w)
    if A.ndim == 2:
        if np.any(np.abs(mod - 1.0) <= SPLIT_MARGIN):
            return None
        return _from_stable_subspace(V, mod < 1.0, n)
    # eig of one matrix with real eigenvalues returns real vectors; a stack is complex if any
    # matrix's are: take each point's as eig of it alone would give, so that it rounds alike.
    return [None if np.any(np.abs(m - 1.0) <= SPLIT_MARGIN)
            else _from_stable_subspace(v if np.any(wi.imag) else v.real, m < 1.0, n)
            for v, wi, m in zip(V, w, mod, strict=True)]


def _dare_refined(P, A, B, R1, R2, refine: bool = True):
    """Newton corrections of the stacks P, A (N, n, n), B (N, n, m) towards the DARE's solution,
    each point as it would be alone: (P, its relative residual, acceptable, the residual of
    P as given) with ``acceptable`` False where a correction was taken and left the closed
    loop not stable.  ``refine=False``: the residuals alone.

    Up to KRONECKER_MAX_N the corrections (kernels.dare_newton) are compiled, the residual
    and a Lyapunov certificate of the corrected closed loop computed in the same call: a few
    microseconds for the examples' 2x2 to 8x8 problems.  Above it each point's Stein
    equation is scipy's.
    """
    n = A.shape[-1]
    P, A, B, R1, R2 = _f64(P), _f64(A), _f64(B), _f64(R1), _f64(R2)
    floor = n * EPS
    if not refine:
        out, _, _, res0, res, ok = kernels.dare_newton(P, A, B, R1, R2, floor, 0)
        return out, res, ok, res0
    if n <= KRONECKER_MAX_N:
        out, Acl, _, res0, res, ok = kernels.dare_newton(P, A, B, R1, R2, floor,
                                                         DARE_NEWTON_MAX_ITER)
    else:
        out, Acl, Res, res0, res, _ = kernels.dare_newton(P, A, B, R1, R2, floor, 0)
        for i in range(len(out)):
            for _ in range(DARE_NEWTON_MAX_ITER):
                if not res[i] > floor:
                    break
                try:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", RuntimeWarning)
                        D = sla.solve_discrete_lyapunov(Acl[i].T, _sym(Res[i]))
                except (np.linalg.LinAlgError, ValueError):
                    break
                trial = _f64((out[i] + _sym(D))[None])
                t_P, t_Acl, t_Res, _, t_res, _ = kernels.dare_newton(
                    trial, A[i:i + 1], B[i:i + 1], R1, R2, floor, 0)
                if not t_res[0] < res[i]:
                    break
                out[i], Acl[i], Res[i], res[i] = t_P[0], t_Acl[0], t_Res[0], t_res[0]
        ok = ~(res < res0)  # not corrected: stabilising as it was
    # Where the compiled certificate (P > 0, P - Acl^T P Acl > 0) does not vouch for a
    # corrected P, Acl's eigenvalues decide.
    for i in np.flatnonzero(~ok):
        ok[i] = _stabilising(Acl[i], discrete=True)
    return out, res, ok, res0


def dare(A, B, R1, R2) -> np.ndarray:
    """Stabilising solution P of the DARE (3.43), (5.24).

    The symplectic eigenvector solution, built with A^-1, is less accurate than its
    residual check alone would admit (1e-13 to 1e-10 on the examples' Euler models, where
    scipy reaches 1e-15): it is given Newton corrections (compiled, :func:`_dare_refined`)
    while its relative residual is above n EPS, and returned once at most
    :func:`accept_tol` with a stable closed loop.  Failing that, scipy's QZ solver runs on
    the weights divided by ||R2|| (the DARE is homogeneous in (R1, R2) and the gain
    unchanged; scipy fails on well-posed problems with R2 >> R1 otherwise), refined alike,
    and the stabilising answer with the smallest residual is returned.  R2 may be singular
    where R2 + B^T P B is not.  Raises RiccatiError, with the reason, where there is no
    stabilising solution.  Stacks A (N, n, n) and B (N, n, m) or (n, m) give the N
    solutions, stacked.
    """
    if np.ndim(A) == 3:
        return _dare_stack(np.asarray(A, dtype=float), np.asarray(B, dtype=float), R1, R2)
    A, B, R1, R2 = _check_shapes(A, B, R1, R2)
    n = A.shape[0]
    tol = accept_tol(n)
    candidates = []
    P = _dare_symplectic(A, B, R1, R2)
    if P is not None:
        refined, res, ok, res0 = _dare_refined(P[None], A[None], B[None], R1, R2)
        if ok[0] and res[0] <= tol:
            return refined[0]
        res, P = (res[0], refined[0]) if ok[0] else (res0[0], P)  # stabilising as it was
        if res <= CARE_TOL:
            candidates.append((res, P))
    try:
        c = float(np.linalg.norm(R2, 2))
    except np.linalg.LinAlgError:  # not finite, which scipy reports
        c = 1.0
    if not (c > 0 and np.isfinite(c)):
        c = 1.0  # R2 = 0 (or not finite, which scipy reports)
    detail = None
    try:
        P = _sym(c * sla.solve_discrete_are(A, B, R1 / c, R2 / c))
    except (np.linalg.LinAlgError, ValueError) as exc:
        detail = str(exc)
    else:
        try:
            with np.errstate(all="ignore"):  # a singular B^T P B + R2: not finite, refused below
                K = discrete_gain(P, A, B, R2)
        except np.linalg.LinAlgError:
            K = None
        if K is not None and np.all(np.isfinite(P)) and _stabilising(A + B @ K, discrete=True):
            _, _, _, res0 = _dare_refined(P[None], A[None], B[None], R1, R2, refine=False)
            if res0[0] > tol and all(res0[0] < r for r, _ in candidates):
                refined, res, ok, _ = _dare_refined(P[None], A[None], B[None], R1, R2)
                candidates.append((res[0], refined[0]) if ok[0] else (res0[0], P))
            else:
                candidates.append((res0[0], P))
        else:
            detail = "scipy's solution is not stabilising"
    if not candidates:
        raise RiccatiError(why_no_solution("DARE", A, B, R1, R2, detail))
    return min(candidates, key=lambda c: c[0])[1]


def _dare_stack(A, B, R1, R2) -> np.ndarray:
    """:func:`dare` at each point of a stack, each point's solution equal to the bit to dare's
    for it alone: the symplectic path for all points in one call, their corrections in
    another, and dare itself for the points those do not settle.  A point without a
    stabilising solution raises RiccatiError for the stack, as dare raises for it."""
    B = np.broadcast_to(B, A.shape[:1] + B.shape[-2:])
    _, _, R1, R2 = _check_shapes(A[0], B[0], R1, R2)
    fast = _dare_symplectic(A, B, R1, R2) or [None] * len(A)
    done = [i for i, P in enumerate(fast) if P is not None]
    out: list = [None] * len(A)
    if done:
        P, res, ok, _ = _dare_refined(np.stack([fast[i] for i in done]), A[done], B[done], R1, R2)
        tol = accept_tol(A.shape[-1])
        for j, i in enumerate(done):
            if ok[j] and res[j] <= tol:
                out[i] = P[j]
    return np.stack([P if P is not None else dare(A[i], B[i], R1, R2)
                     for i, P in enumerate(out)])


def _fmt(z) -> str:
    z = complex(z)
    return f"{z.real:.6g}" if z.imag == 0 else f"{z.real:.6g}{z.imag:+.6g}j"


def why_no_solution(kind: str, A, B, R1, R2, detail: str | None = None) -> str:
    """The reason, in one line, that the CARE or DARE (``kind``) of (A, B, R1, R2) has no
    stabilising solution, for RiccatiError: non-finite data, a singular R2, (A, B) not
    stabilisable, a mode on the imaginary axis (CARE) or unit circle (DARE) not observable
    through R1, the Hamiltonian's or symplectic pencil's eigenvalues there (indefinite
    weights), or else ``detail`` (what the solver said)."""
    what = f"{kind} has no stabilising solution"
    discrete = kind == "DARE"
    where = "unit circle" if discrete else "imaginary axis"
    if not all(np.all(np.isfinite(M)) for M in (A, B, R1, R2)):
        return f"{what}: A, B, R1 or R2 is not finite"
    n, m = B.shape
    r2_scale = float(np.linalg.norm(R2, 1))
    r2_sv = np.linalg.svd(R2, compute_uv=False)
    r2_singular = r2_sv[-1] == 0 or r2_sv[-1] < EPS * r2_scale
    if r2_singular and not discrete:
        return f"{what}: R2 is singular (the CARE needs R2 invertible)"
    lam = np.linalg.eigvals(A)
    scale = max(float(np.linalg.norm(A, 2)), float(np.linalg.norm(B, 2)), EPS)
    rank_tol = np.sqrt(EPS) * scale
    eye = np.eye(n)
    edge = (np.abs(np.abs(lam) - 1.0) if discrete else np.abs(lam.real)) <= np.sqrt(EPS) * max(
        1.0 if discrete else float(np.abs(lam).max()), EPS)
    unstable = (np.abs(lam) >= 1.0) if discrete else (lam.real >= 0)
    for z in lam[unstable | edge]:
        if np.linalg.svd(np.hstack([A - z * eye, B]), compute_uv=False)[-1] <= rank_tol:
            return (f"{what}: (A, B) is not stabilisable (the mode of A at {_fmt(z)} is not "
                    f"controllable)")
    r1_tol = np.sqrt(EPS) * max(float(np.linalg.norm(R1, 2)), scale)
    for z in lam[edge]:
        if np.linalg.svd(np.vstack([A - z * eye, R1]), compute_uv=False)[-1] <= r1_tol:
            return (f"{what}: the mode of A at {_fmt(z)} on the {where} is not observable "
                    f"through R1")
    if r2_singular:
        # Every input direction that R2 does not weight must act through B, or
        # R2 + B^T P B is singular for every P.
        _, s, Vt = np.linalg.svd(R2)
        null = Vt[s <= EPS * max(r2_scale, EPS)].T
        if null.size and np.linalg.svd(B @ null, compute_uv=False).min(initial=np.inf) <= rank_tol:
            return f"{what}: R2 + B^T P B is singular for every P (an input R2 does not weigh " \
                   f"moves nothing through B)"
    try:
        if discrete:  # the pencil of scipy's solver, [[A, 0, B], [-R1, I, 0], [0, 0, R2]] - z [...]
            H = np.block([[A, np.zeros((n, n)), B], [-R1, eye, np.zeros((n, m))],
                          [np.zeros((m, n)), np.zeros((m, n)), R2]])
            J = np.block([[eye, np.zeros((n, n + m))], [np.zeros((n, n)), A.T, np.zeros((n, m))],
                          [np.zeros((m, n)), -B.T, np.zeros((m, m))]])
            w = sla.eigvals(H, J)
            w = w[np.isfinite(w)]
            near = np.abs(np.abs(w) - 1.0) <= np.sqrt(EPS)
        else:
            S = B @ np.linalg.solve(R2, B.T)
            w = np.linalg.eigvals(np.block([[A, -S], [-R1, -A.T]]))
            near = np.abs(w.real) <= np.sqrt(EPS) * max(float(np.abs(w).max()), EPS)
    except (np.linalg.LinAlgError, ValueError):
        near = np.zeros(0, dtype=bool)
    if np.any(near):
        pencil = "symplectic pencil" if discrete else "Hamiltonian"
        return (f"{what}: the {pencil} has eigenvalues on the {where} (to within "
                f"{np.sqrt(EPS):.0e}): a mode there is uncontrollable or unobservable, or the "
                f"weights are indefinite")
    return f"{what}: {detail or 'no stabilising answer was found'}".replace("\n", " ")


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
