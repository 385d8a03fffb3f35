"""Compiled kernels of the per-step hot path: Riccati solves and steps, tracking gains.

A controller step on the aircraft handles 4x4 to 12x12 matrices, where numpy's
per-call overhead (1-5 us a call) costs more than the arithmetic.  These
functions do the same mathematics as the equations they cite in one compiled
call each (numba, cached on disk).  They take and return float64 arrays and do
not validate shapes; the Python functions of :mod:`flightfaux.riccati` and the
policies that call them do.  Loops are written out because at these sizes they
beat BLAS calls.

Each computation is written once, as a ``*_into`` kernel that writes its results
and works in arrays it is given; the plain-named function beside it allocates
those arrays and calls it.  A loop that steps 120 times a second keeps its arrays
(:class:`flightfaux.control.tracking.LoopState`) and calls the ``*_into`` kernels,
which allocate nothing; both give the same numbers to the bit, the arithmetic being
the same in the same order.
"""

from __future__ import annotations

import math

import numpy as np

from flightfaux.jit import kernel


# ---- products ---------------------------------------------------------------------------

@kernel(allocates=False)
def _product_into(out, A, B, transpose_a):
    # Row i of the product accumulated as sum_p A[i, p] B[p, :]: the inner loop has no
    # carried dependency, so it vectorises (a dot-product loop is latency-bound).
    n = A.shape[1] if transpose_a else A.shape[0]
    k = A.shape[0] if transpose_a else A.shape[1]
    m = B.shape[1]
    for i in range(n):
        for j in range(m):
            out[i, j] = 0.0
        for p in range(k):
            a = A[p, i] if transpose_a else A[i, p]
            for j in range(m):
                out[i, j] += a * B[p, j]


@kernel(inline=True)
def matmul_into(out, A, B):
    """out = A B."""
    _product_into(out, A, B, False)


@kernel(inline=True)
def matmul_tn_into(out, A, B):
    """out = A^T B, summed as :func:`matmul_into` sums (without forming A^T)."""
    _product_into(out, A, B, True)


@kernel
def matmul(A, B):
    out = np.empty((A.shape[0], B.shape[1]))
    matmul_into(out, A, B)
    return out


@kernel(allocates=False)
def matvec_into(out, A, x):
    n, k = A.shape
    for i in range(n):
        s = 0.0
        for p in range(k):
            s += A[i, p] * x[p]
        out[i] = s


@kernel(allocates=False)
def copy_into(out, A):
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            out[i, j] = A[i, j]


@kernel(allocates=False)
def frobenius(A):
    s = 0.0
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            s += A[i, j] * A[i, j]
    return math.sqrt(s)


@kernel(allocates=False)
def all_finite(X):
    for v in X.flat:
        if not math.isfinite(v):
            return False
    return True


# ---- linear equations -------------------------------------------------------------------

@kernel(allocates=False)
def solve_into(X, U, M, R):
    """X = M^-1 R by Gaussian elimination with partial pivoting (LAPACK's getrf/getrs without
    blocking, which these sizes do not need), U holding the elimination of M; returns
    whether it succeeded (False for a singular M or a result that is not finite)."""
    n = M.shape[0]
    copy_into(U, M)
    copy_into(X, R)
    for j in range(n):
        p = j
        for i in range(j + 1, n):
            if abs(U[i, j]) > abs(U[p, j]):
                p = i
        if U[p, j] == 0.0:
            return False
        if p != j:
            for c in range(n):
                U[j, c], U[p, c] = U[p, c], U[j, c]
            for c in range(X.shape[1]):
                X[j, c], X[p, c] = X[p, c], X[j, c]
        for i in range(j + 1, n):
            f = U[i, j] / U[j, j]
            if f != 0.0:
                for c in range(j + 1, n):
                    U[i, c] -= f * U[j, c]
                for c in range(X.shape[1]):
                    X[i, c] -= f * X[j, c]
    for j in range(n - 1, -1, -1):
        for c in range(X.shape[1]):
            s = X[j, c]
            for k in range(j + 1, n):
                s -= U[j, k] * X[k, c]
            X[j, c] = s / U[j, j]
    return all_finite(X)


@kernel
def solve(M, R):
    """(X, ok): X = M^-1 R (:func:`solve_into`)."""
    X = np.empty(R.shape)
    ok = solve_into(X, np.empty(M.shape), M, R)
    return X, ok


@kernel(allocates=False)
def _sym_index(i, j, n):
    if i > j:
        i, j = j, i
    return i * n - i * (i - 1) // 2 + (j - i)


@kernel(allocates=False)
def lyapunov_into(X, Acl, Q, L, LU, rhs, sol):
    """X with Acl^T X + X Acl + Q = 0, symmetric Q, the n(n+1)/2 unknowns of X solved at once;
    returns False where the operator is singular (eigenvalues lambda_i = -lambda_j).

    Each equation (i <= j) reads sum_k Acl[k, i] X[k, j] + X[i, k] Acl[k, j] = -Q[i, j]
    (the Kronecker form of (2.16), halved by symmetry).  L, LU (m x m), rhs, sol (m x 1)
    are its work space.
    """
    n = Acl.shape[0]
    for a in range(L.shape[0]):
        for b in range(L.shape[1]):
            L[a, b] = 0.0
    for i in range(n):
        for j in range(i, n):
            e = _sym_index(i, j, n)
            rhs[e, 0] = -Q[i, j]
            for k in range(n):
                L[e, _sym_index(k, j, n)] += Acl[k, i]
                L[e, _sym_index(i, k, n)] += Acl[k, j]
    ok = solve_into(sol, LU, L, rhs)
    for i in range(n):
        for j in range(i, n):
            X[i, j] = X[j, i] = sol[_sym_index(i, j, n), 0]
    return ok


@kernel
def lyapunov(Acl, Q):
    """(X, ok) of :func:`lyapunov_into`."""
    n = Acl.shape[0]
    m = n * (n + 1) // 2
    X = np.empty((n, n))
    ok = lyapunov_into(X, Acl, Q, np.empty((m, m)), np.empty((m, m)), np.empty((m, 1)),
                       np.empty((m, 1)))
    return X, ok


# ---- the algebraic Riccati equation -----------------------------------------------------

@kernel(allocates=False)
def input_weight_into(S, R2inv_Bt, B, R2inv):
    """S = B R2^-1 B^T (2.10) and R2^-1 B^T."""
    matmul_into(R2inv_Bt, R2inv, B.T)
    matmul_into(S, B, R2inv_Bt)


@kernel
def input_weight(B, R2inv):
    """(S, R2^-1 B^T) with S = B R2^-1 B^T, (2.10)."""
    n, m = B.shape
    S, R2inv_Bt = np.empty((n, n)), np.empty((m, n))
    input_weight_into(S, R2inv_Bt, B, R2inv)
    return S, R2inv_Bt


@kernel(allocates=False)
def care_relative_residual_into(P, A, S, R1, AtP, PS, PSP, res):
    """||A^T P + P A - P S P + R1|| / (2||A^T P|| + ||P S P|| + ||R1||), Frobenius norms."""
    n = P.shape[0]
    matmul_tn_into(AtP, A, P)
    matmul_into(PS, P, S)
    matmul_into(PSP, PS, P)
    for i in range(n):
        for j in range(n):
            res[i, j] = AtP[i, j] + AtP[j, i] - PSP[i, j] + R1[i, j]
    scale = 2.0 * frobenius(AtP) + frobenius(PSP) + frobenius(R1)
    return frobenius(res) / max(scale, 1e-300)


@kernel
def care_relative_residual(P, A, S, R1):
    n = P.shape[0]
    return care_relative_residual_into(P, A, S, R1, np.empty((n, n)), np.empty((n, n)),
                                       np.empty((n, n)), np.empty((n, n)))


@kernel(allocates=False)
def is_positive_definite_into(M, L):
    """Cholesky into L: True iff the symmetric part of M is positive definite."""
    n = M.shape[0]
    for j in range(n):
        d = M[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:
            return False
        L[j, j] = math.sqrt(d)
        for i in range(j + 1, n):
            s = 0.5 * (M[i, j] + M[j, i])
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / L[j, j]
    return True


@kernel(inline=True)
def _closed_loop_into(Acl, SP, A, S, P):
    """Acl = A - S P, with SP = S P kept."""
    matmul_into(SP, S, P)
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            Acl[i, j] = A[i, j] - SP[i, j]


@kernel(allocates=False)
def care_newton_into(P, A, S, R1, tol, max_iter, SP, Acl, Q, Qs, t1, t2, L, LU, rhs, sol):
    """Newton-Kleinman iterations for the CARE (2.10) from the guess in P, which they overwrite:
    (relative residual, ok).

    P_{k+1} solves (A - S P_k)^T P_{k+1} + P_{k+1} (A - S P_k) + R1 + P_k S P_k = 0.
    From a stabilising guess the iterates converge quadratically to the stabilising
    solution; ``ok`` also certifies the answer by Lyapunov's theorem: P > 0 and
    -(Acl^T P + P Acl) > 0 with Acl = A - S P prove Acl Hurwitz.  ``ok`` is False when
    the residual did not reach ``tol`` in ``max_iter`` steps or the certificate fails
    (e.g. R1 only semidefinite): the caller then solves from scratch.  SP ... t2 (n x n),
    L, LU, rhs, sol (of :func:`lyapunov_into`): work space.
    """
    n = P.shape[0]
    res = care_relative_residual_into(P, A, S, R1, t1, t2, Q, Qs)
    it = 0
    while res > tol and it < max_iter:
        _closed_loop_into(Acl, SP, A, S, P)
        matmul_into(Q, P, SP)
        for i in range(n):
            for j in range(n):
                Q[i, j] = R1[i, j] + Q[i, j]
        for i in range(n):
            for j in range(n):
                Qs[i, j] = 0.5 * (Q[i, j] + Q[j, i])
        if not lyapunov_into(P, Acl, Qs, L, LU, rhs, sol):
            return np.inf, False
        res = care_relative_residual_into(P, A, S, R1, t1, t2, Q, Qs)
        it += 1
    if res > tol:
        return res, False
    _closed_loop_into(Acl, SP, A, S, P)
    matmul_tn_into(t1, Acl, P)
    for i in range(n):
        for j in range(n):
            Q[i, j] = -(t1[i, j] + t1[j, i])
    return res, is_positive_definite_into(P, t2) and is_positive_definite_into(Q, t2)


@kernel
def care_newton(A, S, R1, P, tol, max_iter):
    """(P, relative residual, ok) of :func:`care_newton_into` from the guess P (not changed)."""
    n = P.shape[0]
    m = n * (n + 1) // 2
    out = P.copy()
    e = np.empty
    res, ok = care_newton_into(out, A, S, R1, tol, max_iter, e((n, n)), e((n, n)), e((n, n)),
                               e((n, n)), e((n, n)), e((n, n)), e((m, m)), e((m, m)), e((m, 1)),
                               e((m, 1)))
    return out, res, ok


# ---- the discrete algebraic Riccati equation --------------------------------------------

@kernel(allocates=False)
def stein_into(X, Acl, Q, L, LU, rhs, sol):
    """X with X - Acl^T X Acl = Q, symmetric Q (the discrete Lyapunov equation), the n(n+1)/2
    unknowns of X solved at once as :func:`lyapunov_into` solves its equation; returns False
    where the operator is singular (eigenvalues with lambda_i lambda_j = 1).

    Each equation (i <= j) reads X[i, j] - sum_kl Acl[k, i] X[k, l] Acl[l, j] = Q[i, j].
    L, LU (m x m), rhs, sol (m x 1) are its work space.
    """
    n = Acl.shape[0]
    for a in range(L.shape[0]):
        for b in range(L.shape[1]):
            L[a, b] = 0.0
    for i in range(n):
        for j in range(i, n):
            e = _sym_index(i, j, n)
            rhs[e, 0] = Q[i, j]
            L[e, e] += 1.0
            for k in range(n):
                a = Acl[k, i]
                for l in range(n):
                    L[e, _sym_index(k, l, n)] -= a * Acl[l, j]
    ok = solve_into(sol, LU, L, rhs)
    for i in range(n):
        for j in range(i, n):
            X[i, j] = X[j, i] = sol[_sym_index(i, j, n), 0]
    return ok


@kernel(allocates=False)
def dare_residual_into(Res, Acl, P, A, B, R1, R2, G, GU, BtP, BtPA, K, AtP, AtPA):
    """Res = A^T P A - (B^T P A)^T G^-1 B^T P A + R1 - P with G = B^T P B + R2, the DARE's
    (3.43) residual, and Acl = A - B K with K = G^-1 B^T P A; returns the relative residual
    ||Res|| / (||P|| + ||A^T P A|| + ||R1||) (Frobenius norms, riccati.dare_residual's), inf
    where G is singular.  G, GU (m x m), BtP, BtPA, K (m x n), AtP, AtPA (n x n): work space."""
    n, m = B.shape
    matmul_tn_into(BtP, B, P)
    matmul_into(G, BtP, B)
    for i in range(m):
        for j in range(m):
            G[i, j] += R2[i, j]
    matmul_into(BtPA, BtP, A)
    if not solve_into(K, GU, G, BtPA):
        return np.inf
    matmul_tn_into(AtP, A, P)
    matmul_into(AtPA, AtP, A)
    matmul_tn_into(Res, BtPA, K)
    for i in range(n):
        for j in range(n):
            Res[i, j] = AtPA[i, j] - Res[i, j] + R1[i, j] - P[i, j]
    matmul_into(Acl, B, K)
    for i in range(n):
        for j in range(n):
            Acl[i, j] = A[i, j] - Acl[i, j]
    scale = frobenius(P) + frobenius(AtPA) + frobenius(R1)
    return frobenius(Res) / max(scale, 1e-300)


@kernel(allocates=False)
def dare_newton_into(P, Acl, Res, A, B, R1, R2, floor, max_iter, Pn, Acln, Resn, D, Q, G, GU,
                     BtP, BtPA, K, AtP, AtPA, L, LU, rhs, sol):
    """Newton's method for the DARE (3.43) in correction form, from the symmetric P, which it
    overwrites: (relative residual of P as given, of P returned, certified).

    While the residual is above ``floor`` (at most ``max_iter`` times) the correction D of
    D - Acl^T D Acl = Res(P) (:func:`stein_into`) is added to P, and kept only where it lowers
    the residual; Acl and Res are those of the P returned.  From a stabilising P the
    corrections converge quadratically (Hewer's iteration, written for the correction).
    ``certified``: P was not corrected, or Lyapunov's theorem proves the corrected Acl
    stable, P > 0 and P - Acl^T P Acl > 0 by more than their rounding (where the weights
    are only semidefinite it may not: the caller then looks at Acl's eigenvalues).
    Pn, Acln, Resn, D, Q (n x n), the rest (:func:`dare_residual_into`, :func:`stein_into`):
    work space.
    """
    n = P.shape[0]
    res0 = dare_residual_into(Res, Acl, P, A, B, R1, R2, G, GU, BtP, BtPA, K, AtP, AtPA)
    res = res0
    it = 0
    moved = False
    while res > floor and it < max_iter and math.isfinite(res):
        it += 1
        for i in range(n):
            for j in range(n):
                Q[i, j] = 0.5 * (Res[i, j] + Res[j, i])
        if not stein_into(D, Acl, Q, L, LU, rhs, sol):
            break
        for i in range(n):
            for j in range(n):
                Pn[i, j] = P[i, j] + D[i, j]
        rn = dare_residual_into(Resn, Acln, Pn, A, B, R1, R2, G, GU, BtP, BtPA, K, AtP, AtPA)
        if not rn < res:
            break
        copy_into(P, Pn)
        copy_into(Acl, Acln)
        copy_into(Res, Resn)
        res = rn
        moved = True
    if not moved:
        return res0, res, True
    # Q = P - Acl^T P Acl; each positive definite with a margin of 10 n EPS times the norms
    # it is computed from (D, Pn: work space).
    matmul_tn_into(D, Acl, P)
    matmul_into(Pn, D, Acl)
    margin = 10.0 * n * 2.220446049250313e-16 * (frobenius(P) + frobenius(Pn))
    for i in range(n):
        for j in range(n):
            Q[i, j] = P[i, j] - Pn[i, j] - (margin if i == j else 0.0)
            Pn[i, j] = P[i, j] - (margin if i == j else 0.0)
    return res0, res, is_positive_definite_into(Pn, D) and is_positive_definite_into(Q, D)


@kernel
def dare_newton(P, A, B, R1, R2, floor, max_iter):
    """(P, Acl, Res, residual before, residual after, certified) of :func:`dare_newton_into` at
    each point of the stacks P, A (N x n x n), B (N x n x m), on a copy of P; ``max_iter = 0``
    gives the residuals alone.  Each point is computed alike whatever the stack around it."""
    N, n, m = B.shape
    q = n * (n + 1) // 2 if max_iter > 0 else 1
    out, Acl, Res = P.copy(), np.empty_like(P), np.empty_like(P)
    res0, res, certified = np.empty(N), np.empty(N), np.empty(N, dtype=np.bool_)
    e = np.empty
    Pn, Acln, Resn, D, Q, AtP, AtPA = e((n, n)), e((n, n)), e((n, n)), e((n, n)), e((n, n)), \
        e((n, n)), e((n, n))
    G, GU, BtP, BtPA, K = e((m, m)), e((m, m)), e((m, n)), e((m, n)), e((m, n))
    L, LU, rhs, sol = e((q, q)), e((q, q)), e((q, 1)), e((q, 1))
    for p in range(N):
        res0[p], res[p], certified[p] = dare_newton_into(
            out[p], Acl[p], Res[p], A[p], B[p], R1, R2, floor, max_iter, Pn, Acln, Resn, D, Q, G,
            GU, BtP, BtPA, K, AtP, AtPA, L, LU, rhs, sol)
    return out, Acl, Res, res0, res, certified


# ---- the forward Riccati equation -------------------------------------------------------

@kernel(allocates=False)
def _riccati_rhs_into(out, P, A, S, R1, PS):
    """out = A^T P + P A - P S P + R1 for symmetric P, S (``PS`` is work space).

    The rate of a symmetric P is symmetric: the upper triangle is computed and mirrored.
    """
    n = P.shape[0]
    matmul_into(PS, P, S)
    for i in range(n):
        for j in range(i, n):
            acc = R1[i, j]
            for k in range(n):
                acc += A[k, i] * P[k, j] + P[i, k] * A[k, j] - PS[i, k] * P[k, j]
            out[i, j] = acc
            out[j, i] = acc


@kernel
def riccati_rhs(P, A, S, R1):
    """A^T P + P A - P S P + R1 for symmetric P, S: the FPRE's rate (2.46)."""
    out = np.empty_like(P)
    _riccati_rhs_into(out, P, A, S, R1, np.empty_like(P))
    return out


@kernel(allocates=False)
def spectral_radius_bound_into(M, X, X2):
    """An upper bound on max|eig(M)|: ||M^8||_F^(1/8) (Gelfand), scaled against overflow
    (X, X2: work space).

    Close to the spectral radius where a norm is not: for the modal block
    [[0, 1], [-w^2, 0]] ||M|| is w^2 but M^8 = w^8 I gives 2^(1/16) w (the Frobenius
    norm of I_n contributes at most n^(1/16)).
    """
    return _gelfand_bound_into(M, frobenius(M), X, X2)


@kernel(allocates=False)
def _gelfand_bound_into(M, s, X, X2):
    """:func:`spectral_radius_bound_into` given s = ||M||_F."""
    if not s > 0.0 or not math.isfinite(s):
        return s
    n = M.shape[0]
    for i in range(n):
        for j in range(n):
            X[i, j] = M[i, j] / s
    matmul_into(X2, X, X)
    matmul_into(X, X2, X2)
    matmul_into(X2, X, X)
    return s * frobenius(X2) ** 0.125


@kernel
def spectral_radius_bound(M):
    return spectral_radius_bound_into(M, np.empty(M.shape), np.empty(M.shape))


@kernel(allocates=False)
def rk4_substeps_into(M, dt, stable_step, X, X2):
    """Substeps of dt for RK4 on the forward Riccati equation, M = A - S P or its transpose.

    The equation's linearisation has the eigenvalues lambda_i + lambda_j of A - S P, so dt
    is split until 2 rho(M) h <= ``stable_step`` (a bound of RK4's stability region); the
    bound of :func:`spectral_radius_bound_into` is the same for M and M^T.
    """
    # ||M||_F bounds the Gelfand bound from above: where it already allows one step (with a
    # margin for rounding), the bound's three products are not needed.
    norm = frobenius(M)
    if 2.0 * norm * dt <= stable_step * (1.0 - 1e-12):
        return 1
    rate = 2.0 * _gelfand_bound_into(M, norm, X, X2)
    if not math.isfinite(rate):
        return 1
    return max(1, int(math.ceil(rate * dt / stable_step)))


@kernel(allocates=False)
def riccati_rk4_into(P, A, S, R1, dt, n_sub, Y, PS, k, acc):
    """RK4 of the forward Riccati equation (2.46) over dt in ``n_sub`` steps, A and S frozen, on
    P in place (Y, PS, k, acc: work space).

    P and S are symmetric (the stages are kept so: P is symmetrised on entry).
    """
    n = P.shape[0]
    h = dt / n_sub
    for i in range(n):
        for j in range(i + 1, n):
            P[i, j] = P[j, i] = 0.5 * (P[i, j] + P[j, i])
        P[i, i] = 0.5 * (P[i, i] + P[i, i])
    for _ in range(n_sub):
        _riccati_rhs_into(k, P, A, S, R1, PS)                       # k1
        for i in range(n):
            for j in range(n):
                acc[i, j] = k[i, j]
                Y[i, j] = P[i, j] + 0.5 * h * k[i, j]
        _riccati_rhs_into(k, Y, A, S, R1, PS)                       # k2
        for i in range(n):
            for j in range(n):
                acc[i, j] += 2.0 * k[i, j]
                Y[i, j] = P[i, j] + 0.5 * h * k[i, j]
        _riccati_rhs_into(k, Y, A, S, R1, PS)                       # k3
        for i in range(n):
            for j in range(n):
                acc[i, j] += 2.0 * k[i, j]
                Y[i, j] = P[i, j] + h * k[i, j]
        _riccati_rhs_into(k, Y, A, S, R1, PS)                       # k4
        for i in range(n):
            for j in range(n):
                P[i, j] += h / 6.0 * (acc[i, j] + k[i, j])


@kernel
def fpre_rk4(P, A, S, R1, dt, stable_step):
    """RK4 of the forward Riccati equation (2.46) over dt, A and S frozen, sub-stepped
    (:func:`rk4_substeps_into`), on a copy of P."""
    out = P.copy()
    e = np.empty
    n_sub = rk4_substeps_into(A - matmul(S, P), dt, stable_step, e(P.shape), e(P.shape))
    riccati_rk4_into(out, A, S, R1, dt, n_sub, e(P.shape), e(P.shape), e(P.shape), e(P.shape))
    return out


@kernel(allocates=False)
def _affine_into(out, M, y, c):
    """out = M y + c."""
    for i in range(M.shape[0]):
        s = 0.0
        for p in range(M.shape[1]):
            s += M[i, p] * y[p]
        out[i] = s + c[i]


@kernel(allocates=False)
def rk4_linear_into(out, M, c, x, dt, k1, k2, k3, k4):
    """One RK4 step of xdot = M x + c with M, c frozen over dt, into out (not x)."""
    n = x.size
    _affine_into(k1, M, x, c)
    for i in range(n):
        out[i] = x[i] + 0.5 * dt * k1[i]
    _affine_into(k2, M, out, c)
    for i in range(n):
        out[i] = x[i] + 0.5 * dt * k2[i]
    _affine_into(k3, M, out, c)
    for i in range(n):
        out[i] = x[i] + dt * k3[i]
    _affine_into(k4, M, out, c)
    for i in range(n):
        out[i] = x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@kernel
def rk4_linear(M, c, x, dt):
    """One RK4 step of xdot = M x + c with M, c frozen over dt."""
    n = x.size
    out = np.empty(n)
    rk4_linear_into(out, M, c, x, dt, np.empty(n), np.empty(n), np.empty(n), np.empty(n))
    return out


# ---- the tracking laws' terms -----------------------------------------------------------

@kernel(inline=True)
def _gain_and_g_matrix_into(K, M, A, S, R2inv_Bt, P):
    """K = -R2^-1 B^T P (5.59) and M = A^T - P S, the g-equation's matrix (4.27)."""
    matmul_into(K, R2inv_Bt, P)
    for i in range(K.shape[0]):
        for j in range(K.shape[1]):
            K[i, j] = -K[i, j]
    matmul_into(M, P, S)
    for i in range(M.shape[0]):
        for j in range(M.shape[1]):
            M[i, j] = A[j, i] - M[i, j]


@kernel(allocates=False)
def tracking_terms_into(K, M, Dd, c, A, S, R2inv_Bt, D1, P, W, r, d):
    """K and M of :func:`_gain_and_g_matrix_into` and c = W r - P D1 d, the g-equation's
    input (4.27), (6.11), from S and R2^-1 B^T of :func:`input_weight_into`; Dd: work space."""
    _gain_and_g_matrix_into(K, M, A, S, R2inv_Bt, P)
    n = A.shape[0]
    matvec_into(Dd, D1, d)
    for i in range(n):
        s, t = 0.0, 0.0
        for p in range(W.shape[1]):
            s += W[i, p] * r[p]
        for p in range(n):
            t += P[i, p] * Dd[p]
        c[i] = s - t


@kernel(allocates=False)
def sdre_gains_into(K, Kr, Kd, A, S, R2inv_Bt, D1, P, W, M, U, rhs, sol, G):
    """K, Kr, Kd of (5.59)-(5.61): K = -R2^-1 B^T P, Kr = -R2^-1 B^T M^-1 W,
    Kd = R2^-1 B^T M^-1 P D1 with M = A^T - P S (S and R2^-1 B^T from :func:`input_weight`);
    M, U (n x n), rhs, sol (n x (nr + p)), G (m x (nr + p)): work space."""
    n, nw, m = A.shape[0], W.shape[1], K.shape[0]
    _gain_and_g_matrix_into(K, M, A, S, R2inv_Bt, P)
    # M^-1 [W, P D1] in one factorisation; a singular M gives non-finite gains.
    matmul_into(rhs[:, nw:], P, D1)
    for i in range(n):
        for j in range(nw):
            rhs[i, j] = W[i, j]
    solve_into(sol, U, M, rhs)
    matmul_into(G, R2inv_Bt, sol)
    for i in range(m):
        for j in range(nw):
            Kr[i, j] = -G[i, j]
        for j in range(Kd.shape[1]):
            Kd[i, j] = G[i, nw + j]


@kernel
def sdre_gains(A, S, R2inv_Bt, D1, P, W):
    """(K, Kr, Kd) of :func:`sdre_gains_into`."""
    n, m, nw, p = A.shape[0], R2inv_Bt.shape[0], W.shape[1], D1.shape[1]
    K, Kr, Kd = np.empty((m, n)), np.empty((m, nw)), np.empty((m, p))
    c = nw + p
    sdre_gains_into(K, Kr, Kd, A, S, R2inv_Bt, D1, P, W, np.empty((n, n)), np.empty((n, n)),
                    np.empty((n, c)), np.empty((n, c)), np.empty((m, c)))
    return K, Kr, Kd
