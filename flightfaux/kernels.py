"""Compiled kernels of the per-step hot path: Riccati solves and steps, tracking gains.

A controller step on the aircraft handles 4x4 to 12x12 matrices, where numpy's
per-call overhead (1-5 us a call) costs more than the arithmetic.  These
functions do the same mathematics as the equations they cite in one compiled
call each (numba, ``cache=True``: compiled once per machine, loaded from disk
afterwards).  They take and return float64 arrays and do not validate shapes;
the Python functions of :mod:`flightfaux.riccati` and the policies that call
them do.  Loops are written out because at these sizes they beat BLAS calls.
"""

from __future__ import annotations

import math

import numpy as np

from flightfaux.jit import kernel


@kernel
def matmul(A, B):
    # Row i of the product accumulated as sum_p A[i, p] B[p, :]: the inner loop has no
    # carried dependency, so it vectorises (a dot-product loop is latency-bound).
    n, k = A.shape
    m = B.shape[1]
    out = np.zeros((n, m))
    for i in range(n):
        for p in range(k):
            a = A[i, p]
            for j in range(m):
                out[i, j] += a * B[p, j]
    return out


@kernel
def matvec(A, x):
    n, k = A.shape
    out = np.zeros(n)
    for i in range(n):
        s = 0.0
        for p in range(k):
            s += A[i, p] * x[p]
        out[i] = s
    return out


@kernel
def frobenius(A):
    s = 0.0
    for v in A.ravel():
        s += v * v
    return math.sqrt(s)


@kernel
def solve(M, R):
    """(X, ok): X = M^-1 R by Gaussian elimination with partial pivoting (LAPACK's getrf/getrs
    without blocking, which these sizes do not need); ok is False for a singular M."""
    n = M.shape[0]
    U = M.copy()
    X = R.copy()
    for j in range(n):
        p = j
        for i in range(j + 1, n):
            if abs(U[i, j]) > abs(U[p, j]):
                p = i
        if U[p, j] == 0.0:
            return X, False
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
    return X, all_finite(X)


@kernel
def all_finite(X):
    for v in X.ravel():
        if not math.isfinite(v):
            return False
    return True


@kernel
def input_weight(B, R2inv):
    """(S, R2^-1 B^T) with S = B R2^-1 B^T, (2.10)."""
    R2inv_Bt = matmul(R2inv, B.T.copy())
    return matmul(B, R2inv_Bt), R2inv_Bt


@kernel
def _riccati_rhs_into(out, P, A, S, R1, PS):
    """out = A^T P + P A - P S P + R1 for symmetric P, S (``PS`` is work space).

    The rate of a symmetric P is symmetric: the upper triangle is computed and mirrored.
    """
    n = P.shape[0]
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for k in range(n):
                acc += P[i, k] * S[k, j]
            PS[i, j] = acc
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


@kernel
def care_relative_residual(P, A, S, R1):
    """||A^T P + P A - P S P + R1|| / (2||A^T P|| + ||P S P|| + ||R1||), Frobenius norms."""
    AtP = matmul(A.T.copy(), P)
    PSP = matmul(matmul(P, S), P)
    res = AtP + AtP.T - PSP + R1
    scale = 2.0 * frobenius(AtP) + frobenius(PSP) + frobenius(R1)
    return frobenius(res) / max(scale, 1e-300)


@kernel
def is_positive_definite(M):
    """Cholesky without storing the factor: True iff the symmetric part of M is positive definite."""
    n = M.shape[0]
    L = np.zeros((n, n))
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


@kernel
def _sym_index(i, j, n):
    if i > j:
        i, j = j, i
    return i * n - i * (i - 1) // 2 + (j - i)


@kernel
def lyapunov(Acl, Q):
    """(X, ok): X with Acl^T X + X Acl + Q = 0, symmetric Q, the n(n+1)/2 unknowns of X solved
    at once; ok is False where the operator is singular (eigenvalues lambda_i = -lambda_j).

    Each equation (i <= j) reads sum_k Acl[k, i] X[k, j] + X[i, k] Acl[k, j] = -Q[i, j]
    (the Kronecker form of (2.16), halved by symmetry).
    """
    n = Acl.shape[0]
    m = n * (n + 1) // 2
    L = np.zeros((m, m))
    rhs = np.empty(m)
    for i in range(n):
        for j in range(i, n):
            e = _sym_index(i, j, n)
            rhs[e] = -Q[i, j]
            for k in range(n):
                L[e, _sym_index(k, j, n)] += Acl[k, i]
                L[e, _sym_index(i, k, n)] += Acl[k, j]
    v, ok = solve(L, rhs.reshape(m, 1))
    X = np.empty((n, n))
    for i in range(n):
        for j in range(i, n):
            X[i, j] = X[j, i] = v[_sym_index(i, j, n), 0]
    return X, ok


@kernel
def care_newton(A, S, R1, P, tol, max_iter):
    """Newton-Kleinman iterations for the CARE (2.10) from a guess P: (P, relative residual, ok).

    P_{k+1} solves (A - S P_k)^T P_{k+1} + P_{k+1} (A - S P_k) + R1 + P_k S P_k = 0.
    From a stabilising guess the iterates converge quadratically to the stabilising
    solution; ``ok`` also certifies the answer by Lyapunov's theorem: P > 0 and
    -(Acl^T P + P Acl) > 0 with Acl = A - S P prove Acl Hurwitz.  ``ok`` is False when
    the residual did not reach ``tol`` in ``max_iter`` steps or the certificate fails
    (e.g. R1 only semidefinite): the caller then solves from scratch.
    """
    res = care_relative_residual(P, A, S, R1)
    it = 0
    while res > tol and it < max_iter:
        SP = matmul(S, P)
        Acl = A - SP
        Q = R1 + matmul(P, SP)
        P, solved = lyapunov(Acl, 0.5 * (Q + Q.T))
        if not solved:
            return P, np.inf, False
        res = care_relative_residual(P, A, S, R1)
        it += 1
    if res > tol:
        return P, res, False
    Acl = A - matmul(S, P)
    AtP = matmul(Acl.T.copy(), P)
    return P, res, is_positive_definite(P) and is_positive_definite(-(AtP + AtP.T))


@kernel
def spectral_radius_bound(M):
    """An upper bound on max|eig(M)|: ||M^8||_F^(1/8) (Gelfand), scaled against overflow.

    Close to the spectral radius where a norm is not: for the modal block
    [[0, 1], [-w^2, 0]] ||M|| is w^2 but M^8 = w^8 I gives 2^(1/16) w (the Frobenius
    norm of I_n contributes at most n^(1/16)).
    """
    s = frobenius(M)
    if not s > 0.0 or not math.isfinite(s):
        return s
    X = M / s
    for _ in range(3):
        X = matmul(X, X)
    return s * frobenius(X) ** 0.125


@kernel
def rk4_substeps(M, dt, stable_step):
    """Substeps of dt for RK4 on the forward Riccati equation, M = A - S P or its transpose.

    The equation's linearisation has the eigenvalues lambda_i + lambda_j of A - S P, so dt
    is split until 2 rho(M) h <= ``stable_step`` (a bound of RK4's stability region); the
    bound of :func:`spectral_radius_bound` is the same for M and M^T.
    """
    rate = 2.0 * spectral_radius_bound(M)
    if not math.isfinite(rate):
        return 1
    return max(1, int(math.ceil(rate * dt / stable_step)))


@kernel
def riccati_rk4(P, A, S, R1, dt, n_sub):
    """RK4 of the forward Riccati equation (2.46) over dt in ``n_sub`` steps, A and S frozen.

    P and S are symmetric (the stages are kept so: P is symmetrised on entry).
    """
    n = P.shape[0]
    h = dt / n_sub
    P = 0.5 * (P + P.T)
    Y = np.empty((n, n))
    PS = np.empty((n, n))
    k = np.empty((n, n))
    acc = np.empty((n, n))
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
    return P


@kernel
def fpre_rk4(P, A, S, R1, dt, stable_step):
    """RK4 of the forward Riccati equation (2.46) over dt, A and S frozen, sub-stepped
    (:func:`rk4_substeps`)."""
    return riccati_rk4(P, A, S, R1, dt, rk4_substeps(A - matmul(S, P), dt, stable_step))


@kernel
def rk4_linear(M, c, x, dt):
    """One RK4 step of xdot = M x + c with M, c frozen over dt."""
    k1 = matvec(M, x) + c
    k2 = matvec(M, x + 0.5 * dt * k1) + c
    k3 = matvec(M, x + 0.5 * dt * k2) + c
    k4 = matvec(M, x + dt * k3) + c
    return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@kernel
def tracking_terms(A, B, D1, P, R2inv, W, r, d):
    """(K, R2^-1 B^T, S, M, c) of the tracking laws: K = -R2^-1 B^T P (5.59), S = B R2^-1 B^T,
    M = A^T - P S and c = W r - P D1 d, the g-equation's matrix and input (4.27), (6.11)."""
    S, R2inv_Bt = input_weight(B, R2inv)
    K = -matmul(R2inv_Bt, P)
    M = A.T - matmul(P, S)
    c = matvec(W, r) - matvec(P, matvec(D1, d))
    return K, R2inv_Bt, S, M, c


@kernel
def sdre_gains(A, S, R2inv_Bt, D1, P, W):
    """(K, Kr, Kd) of (5.59)-(5.61): K = -R2^-1 B^T P, Kr = -R2^-1 B^T M^-1 W,
    Kd = R2^-1 B^T M^-1 P D1 with M = A^T - P S (S and R2^-1 B^T from :func:`input_weight`)."""
    M = A.T - matmul(P, S)
    # M^-1 [W, P D1] in one factorisation.
    Y, _ = solve(M, np.hstack((W, matmul(P, D1))))  # a singular M gives non-finite gains
    G = matmul(R2inv_Bt, Y)
    nw = W.shape[1]
    return -matmul(R2inv_Bt, P), -G[:, :nw].copy(), G[:, nw:].copy()
