"""Command following with disturbance rejection: SDRE (5.58)-(5.61), (7.31)-(7.45) and FPRE
with the g-equation (4.26)-(4.28), (6.8)-(6.11), (7.50)-(7.59), in continuous time.

With z = r - H x weighted by R1 and u by R2, S = B R2^-1 B^T, W = H^T R1 and
V = H^T R1 H (5.55)-(5.57), both laws apply

    u = K x + R2^-1 B^T g,   K = -R2^-1 B^T P.

SDRE takes g at its steady state of the g-equation,
g = -(A^T - P S)^-1 (W r - P D1 d), which is exactly u = K x + Kr r + Kd d of
(5.58)-(5.61).  FPRE integrates gdot = (A^T - P S) g + W r - P D1 d forward from
g(0) (by default that same steady value at the first point, (7.58)-(7.59)).

``update_every`` > 1 recomputes the SDRE gains K, Kr, Kd only at the steps k (``obs.k``)
that are multiples of it and holds them in between, as the thesis's 2 Hz gain update did.

One step of the law is one compiled function, :func:`law_step`, on the arrays of a
:class:`LoopState`; the :class:`Tracking` policy calls it, and so does a compiled
cascade of loops (:mod:`flightfaux.control.cascade`), so both run the same code.  A
step *stages* its new P, g and gains and :func:`law_commit` makes them the loop's
state, so that a step which cannot finish (below) leaves the loop as it was.  Where
the step needs an algebraic solution it cannot vouch for (the first point, or a
Newton answer without its certificate) it returns NEED_P; the policy's
:meth:`Tracking.resolve` then solves from scratch in Python (:meth:`RiccatiLaw.solve`,
with its failure rules) and the step is taken again.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from flightfaux import kernels, riccati
from flightfaux.control.gains import RiccatiLaw
from flightfaux.control.policy import Observation, Policy
from flightfaux.jit import kernel
from flightfaux.models.base import PseudoLinearModel
from flightfaux.riccati import RiccatiError

LAWS = {"sdre": 0, "fpre": 1}
SDRE, FPRE = LAWS["sdre"], LAWS["fpre"]
# What law_step returns besides u.
OK, NEED_P, P_ESCAPED, G_ESCAPED = 0, 1, 2, 3
# LoopState.flags: the law, the gain period, whether P, g, gains exist, how P was last given,
# the solutions and failures so far, whether a step is staged.
LAW, EVERY, HAS_P, HAS_G, HAS_GAINS, P_GIVEN, SOLVES, FAILURES, STAGED = range(9)
NEW_P, KEPT_P = 1, 2  # P_GIVEN: a fresh solution from Python, or the last good one kept


class LoopState(NamedTuple):
    """What one tracking loop keeps between steps, as arrays a compiled step reads and writes.

    ``A``, ``B``: the matrices of the last step (a solve from scratch needs them);
    ``staged_*``: a step's results until :func:`law_commit`.
    """

    P: np.ndarray          # n x n
    g: np.ndarray          # n
    K: np.ndarray          # m x n, (5.59)
    Kr: np.ndarray         # m x nr, (5.60)
    Kd: np.ndarray         # m x p, (5.61)
    W: np.ndarray          # n x nr, H^T R1 (5.56)
    V: np.ndarray          # n x n, H^T R1 H (5.57)
    R2inv: np.ndarray      # m x m
    A: np.ndarray
    B: np.ndarray
    staged_P: np.ndarray
    staged_g: np.ndarray
    staged_K: np.ndarray
    staged_Kr: np.ndarray
    staged_Kd: np.ndarray
    flags: np.ndarray      # int64, indexed by LAW, EVERY, ...
    work: kernels.Work     # what a step computes in
    dt: float
    newton_tol: float
    newton_max_iter: int
    rk4_stable_step: float


def new_loop_state(law: str, n: int, m: int, nr: int, p: int, W, V, R2inv, *, dt: float,
                   update_every: int = 1) -> LoopState:
    """A loop with no P yet (its first step asks for one)."""
    def z(*shape):
        return np.zeros(shape)

    flags = np.zeros(STAGED + 1, dtype=np.int64)
    flags[LAW], flags[EVERY] = LAWS[law], update_every
    return LoopState(z(n, n), z(n), z(m, n), z(m, nr), z(m, p), np.array(W, dtype=float),
                     np.array(V, dtype=float), np.array(R2inv, dtype=float), z(n, n), z(n, m),
                     z(n, n), z(n), z(m, n), z(m, nr), z(m, p), flags,
                     kernels.work(n, m, nr, p), float(dt), riccati.NEWTON_TOL,
                     riccati.NEWTON_MAX_ITER, riccati.RK4_STABLE_STEP)


@kernel(allocates=False)
def law_step(s, A, B, D1, x, r, d, k):
    """u of step k by the loop's law, (5.58)-(5.61) or (6.8)-(6.11), into ``s.work.u``; the status.

    SDRE solves the CARE (2.10) by Newton from the last P (``kernels.care_newton_into``), or
    takes the P that Python gave; between gain updates it applies the held gains.  FPRE
    applies P, g of this step and stages them RK4-integrated over dt with A, B frozen.
    Nothing of the loop changes until :func:`law_commit`; a status other than OK leaves it
    as it was.  The arrays computed in are the loop's own (``s.work``): a step allocates
    nothing (and so returns no array).
    """
    f, w = s.flags, s.work
    kernels.copy_into(s.A, A)
    kernels.copy_into(s.B, B)
    f[STAGED] = 0
    u = w.u
    if f[HAS_P] == 0:
        _zero(u)
        return NEED_P
    if f[LAW] == SDRE:
        if f[HAS_GAINS] == 1 and k % f[EVERY] != 0:
            _gains_times(u, s.K, s.Kr, s.Kd, x, r, d, w.um1, w.um2)
            return OK
        kernels.input_weight_into(w.S, w.RBt, B, s.R2inv)
        P = s.staged_P
        kernels.copy_into(P, s.P)
        if f[P_GIVEN] == 0:
            _, ok = kernels.care_newton_into(P, A, w.S, s.V, s.newton_tol, s.newton_max_iter,
                                             w.nn1, w.nn2, w.nn3, w.nn4, w.nn5, w.nn6, w.lyap,
                                             w.lyap_lu, w.lyap_rhs, w.lyap_sol)
            if not ok:
                _zero(u)
                return NEED_P
        kernels.sdre_gains_into(s.staged_K, s.staged_Kr, s.staged_Kd, A, w.S, w.RBt, D1, P,
                                s.W, w.M, w.nn1, w.PD1, w.gains_rhs, w.gains_sol, w.gains_G)
        f[STAGED] = 1
        _gains_times(u, s.staged_K, s.staged_Kr, s.staged_Kd, x, r, d, w.um1, w.um2)
        return OK
    K = s.staged_K
    kernels.tracking_terms_into(K, w.S, w.RBt, w.M, w.Dd, w.c, A, B, D1, s.P, s.R2inv, s.W, r, d)
    g = w.g
    if f[HAS_G] == 1:
        for i in range(g.size):
            g[i] = s.g[i]
    else:  # the g-equation's steady state at the first point (7.58)-(7.59)
        for i in range(g.size):
            w.col[i, 0] = w.c[i]
        kernels.solve_into(w.col, w.nn1, w.M, w.col)
        for i in range(g.size):
            g[i] = -w.col[i, 0]
    kernels.matvec_into(w.um1, K, x)
    kernels.matvec_into(u, w.RBt, g)
    for i in range(u.size):
        u[i] = w.um1[i] + u[i]
    # M = (A - S P)^T sizes the RK4 substeps: the product is not formed twice.
    n_sub = kernels.rk4_substeps_into(w.M, s.dt, s.rk4_stable_step, w.nn1, w.nn2)
    P_next = s.staged_P
    kernels.copy_into(P_next, s.P)
    kernels.riccati_rk4_into(P_next, A, w.S, s.V, s.dt, n_sub, w.nn1, w.nn2, w.nn3, w.nn4)
    kernels.rk4_linear_into(s.staged_g, w.M, w.c, g, s.dt, w.v1, w.v2, w.v3, w.v4)
    if not kernels.all_finite(P_next):
        return P_ESCAPED
    if not kernels.all_finite(s.staged_g):
        return G_ESCAPED
    f[STAGED] = 1
    return OK


@kernel(allocates=False)
def _zero(u):
    for i in range(u.size):
        u[i] = 0.0


@kernel(allocates=False)
def _gains_times(u, K, Kr, Kd, x, r, d, Kx, Krr):
    """u = K x + Kr r + Kd d (5.58), summed in that order (Kx, Krr: work space)."""
    kernels.matvec_into(Kx, K, x)
    kernels.matvec_into(Krr, Kr, r)
    kernels.matvec_into(u, Kd, d)
    for i in range(u.size):
        u[i] = Kx[i] + Krr[i] + u[i]


@kernel(inline=True)
def law_commit(s):
    """Make what the last :func:`law_step` staged the loop's state (held gains stage nothing)."""
    f = s.flags
    if f[STAGED] == 0:
        return
    s.P[:, :] = s.staged_P
    s.K[:, :] = s.staged_K
    f[HAS_GAINS] = 1
    if f[LAW] == SDRE:
        s.Kr[:, :] = s.staged_Kr
        s.Kd[:, :] = s.staged_Kd
        f[SOLVES] += f[P_GIVEN] != KEPT_P  # the Newton answer, or a fresh one from Python
    else:
        s.g[:] = s.staged_g
        f[HAS_G] = 1
        f[SOLVES] += f[P_GIVEN] == NEW_P  # FPRE solves the CARE at its first point only
    f[P_GIVEN] = 0
    f[STAGED] = 0


def _f64(M) -> np.ndarray:
    return np.ascontiguousarray(M, dtype=float)


class Tracking(Policy):
    """The tracking law on ``model`` (continuous, with a command output H): SDRE or FPRE.

    ``P0`` (FPRE; default: the ARE at the first point) and ``g0`` (default: the steady
    g of the first point) start the forward equations.
    """

    def __init__(self, model: PseudoLinearModel, kind: str, R1, R2, *, dt: float,
                 P0=None, g0="steady", update_every: int = 1):
        if model.is_discrete:
            raise ValueError("Tracking is the continuous-time law; use InternalModelControl "
                             "for the discrete examples")
        if model.H is None:
            raise ValueError(f"{model.name} has no command output H")
        if kind not in LAWS:
            raise ValueError(f"tracking kind must be 'sdre' or 'fpre', got {kind!r}")
        if update_every < 1:
            raise ValueError(f"update_every must be >= 1, got {update_every}")
        if not dt > 0:
            raise ValueError(f"Tracking needs the control step dt > 0, got {dt}")
        self.model, self.kind, self.dt = model, kind, dt
        H = model.H
        R1 = np.atleast_2d(np.asarray(R1, dtype=float))
        self.law = RiccatiLaw("sdre", H.T @ R1 @ H, R2)  # solves from scratch, with its rules
        self.W = H.T @ R1  # (5.56)
        self.update_every = update_every
        self.P0, self.g0 = P0, g0
        self.reset()

    def reset(self) -> None:
        m, law = self.model, self.law
        law.reset()
        self.state = new_loop_state(self.kind, m.n, m.m, self.W.shape[1], m.p, self.W, law.R1,
                                    law.R2inv, dt=self.dt, update_every=self.update_every)
        if self.kind == "fpre" and self.P0 is not None:
            self.state.P[:, :] = self.P0
            self.state.flags[HAS_P] = 1
        if not isinstance(self.g0, str):
            self.state.g[:] = self.g0
            self.state.flags[HAS_G] = 1

    @property
    def laws(self) -> tuple[RiccatiLaw, ...]:
        return (self.law,)

    def __call__(self, obs: Observation) -> np.ndarray:
        m, t, x = self.model, obs.t, _f64(obs.x)
        r = np.zeros(self.W.shape[1]) if obs.r is None else _f64(obs.r)
        d = np.zeros(m.p) if obs.d is None else _f64(obs.d)
        A, B, D1 = (_f64(M) for M in m.matrices(x, t, obs.w))
        while True:
            status = law_step(self.state, A, B, D1, x, r, d, obs.k)
            if status != NEED_P:
                break
            self.resolve(t)
        self.check(status, t)
        law_commit(self.state)
        return self.state.work.u.copy()  # the loop's work array, which the next step overwrites

    def resolve(self, t: float) -> None:
        """Solve the CARE at the last step's A, B from scratch and give the loop that P (or keep
        the last good one where there is none: :meth:`RiccatiLaw.solve`); then step again."""
        s, law = self.state, self.law
        law.P = s.P.copy() if s.flags[HAS_P] else None
        failures = law.stats.failures
        s.P[:, :] = law.solve(s.A, s.B, t)
        s.flags[HAS_P] = 1
        kept = law.stats.failures > failures
        s.flags[P_GIVEN] = KEPT_P if kept else NEW_P
        s.flags[FAILURES] += kept

    @staticmethod
    def check(status: int, t: float) -> None:
        """Raise RiccatiError for a step that escaped (FPRE's P or g stopped being finite)."""
        if status == P_ESCAPED:
            raise RiccatiError("forward Riccati solution is no longer finite (finite escape)")
        if status == G_ESCAPED:
            raise RiccatiError(f"g-equation solution is no longer finite at t = {t:g}")

    # ---- what the loop's state says ------------------------------------------------------
    @property
    def P(self) -> np.ndarray | None:
        return self.state.P if self.state.flags[HAS_P] else None

    @property
    def K(self) -> np.ndarray | None:
        return self.state.K if self.state.flags[HAS_GAINS] else None

    @property
    def g(self) -> np.ndarray | None:
        return self.state.g if self.state.flags[HAS_G] else None

    @property
    def solves(self) -> int:
        """CARE solutions the gains were computed from (Newton or from scratch)."""
        return int(self.state.flags[SOLVES])

    def diagnostics(self) -> dict[str, float]:
        P, K = self.P, self.K
        out = {"P_norm": float(np.linalg.norm(P)) if P is not None else np.nan,
               "P_failures": float(self.state.flags[FAILURES]),
               "K_norm": float(np.linalg.norm(K)) if K is not None else np.nan}
        if self.g is not None:
            out["g_norm"] = float(np.linalg.norm(self.g))
        return out
