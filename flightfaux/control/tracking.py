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
from flightfaux.control.policy import OK, Observation, Policy
from flightfaux.jit import kernel
from flightfaux.models.base import PseudoLinearModel
from flightfaux.riccati import RiccatiError

LAWS = {"sdre": 0, "fpre": 1}
SDRE = LAWS["sdre"]  # f[LAW] is SDRE or not (FPRE)
# What law_step returns besides u.
NEED_P, P_ESCAPED, G_ESCAPED = 1, 2, 3
# LoopState.flags: the law, the gain period, whether P, g, gains exist, how P was last given,
# the solutions and failures so far, whether a step is staged.
LAW, EVERY, HAS_P, HAS_G, HAS_GAINS, P_GIVEN, SOLVES, FAILURES, STAGED = range(9)
NEW_P, KEPT_P = 1, 2  # P_GIVEN: a fresh solution from Python, or the last good one kept


# The blocks of a loop's one array (name, rows, cols): the state, then what a step stages to
# replace it (the same blocks in the same order: a commit is one copy), then the weights,
# the last step's A and B, and the arrays a step computes in.
def _blocks(n: int, m: int, nr: int, p: int):
    nn, c = n * (n + 1) // 2, nr + p
    state = (("P", n, n), ("g", n, 1), ("K", m, n), ("Kr", m, nr), ("Kd", m, p))
    return (*state, *((f"staged_{name}", r, k) for name, r, k in state),
            ("W", n, nr), ("V", n, n), ("R2inv", m, m), ("A", n, n), ("B", n, m),
            ("S", n, n), ("RBt", m, n), ("M", n, n), ("c", n, 1), ("Dd", n, 1), ("gw", n, 1),
            ("u", m, 1), ("um1", m, 1), ("um2", m, 1),
            *((f"nn{i}", n, n) for i in range(1, 7)), *((f"v{i}", n, 1) for i in range(1, 5)),
            ("col", n, 1), ("lyap", nn, nn), ("lyap_lu", nn, nn), ("lyap_rhs", nn, 1),
            ("lyap_sol", nn, 1), ("gains_rhs", n, c), ("gains_sol", n, c), ("gains_G", m, c))


BLOCKS = tuple(name for name, _, _ in _blocks(1, 1, 1, 1))
(P_, G_, K_, KR_, KD_, SP_, SG_, SK_, SKR_, SKD_, W_, V_, R2INV_, A_, B_, S_, RBT_, M_, C_, DD_,
 GW_, U_, UM1_, UM2_, NN1_, NN2_, NN3_, NN4_, NN5_, NN6_, V1_, V2_, V3_, V4_, COL_, LYAP_,
 LYAP_LU_, LYAP_RHS_, LYAP_SOL_, GAINS_RHS_, GAINS_SOL_, GAINS_G_) = range(len(BLOCKS))


class LoopState(NamedTuple):
    """What one tracking loop keeps between steps: every matrix in one array (``lay`` holds
    each block's offset, rows and columns), the flags, and the law's constants.

    One array, not one per matrix: a compiled function that is handed a tuple pays for
    every array in it, and a step hands its loops' states on several times.
    """

    buf: np.ndarray        # float64, the blocks of _blocks
    lay: np.ndarray        # int64 (blocks, 3): offset, rows, columns
    flags: np.ndarray      # int64, indexed by LAW, EVERY, ...
    dt: float
    newton_tol: float
    newton_max_iter: int
    rk4_stable_step: float


@kernel(inline=True)
def mat(s, b):
    """Block b of a loop's array, as a matrix (a view)."""
    o = s.lay[b, 0]
    return s.buf[o:o + s.lay[b, 1] * s.lay[b, 2]].reshape((s.lay[b, 1], s.lay[b, 2]))


@kernel(inline=True)
def vec(s, b):
    """Block b of a loop's array, as a vector (a view)."""
    o = s.lay[b, 0]
    return s.buf[o:o + s.lay[b, 1] * s.lay[b, 2]]


def new_loop_state(law: str, n: int, m: int, nr: int, p: int, W, V, R2inv, *, dt: float,
                   update_every: int = 1) -> LoopState:
    """A loop with no P yet (its first step asks for one)."""
    blocks = _blocks(n, m, nr, p)
    sizes = np.array([r * c for _, r, c in blocks])
    lay = np.column_stack([np.concatenate([[0], np.cumsum(sizes)[:-1]]),
                           [r for _, r, _ in blocks], [c for _, _, c in blocks]]).astype(np.int64)
    flags = np.zeros(STAGED + 1, dtype=np.int64)
    flags[LAW], flags[EVERY] = LAWS[law], update_every
    s = LoopState(np.zeros(int(sizes.sum())), lay, flags, float(dt), riccati.NEWTON_TOL,
                  riccati.NEWTON_MAX_ITER, riccati.RK4_STABLE_STEP)
    for b, value in ((W_, W), (V_, V), (R2INV_, R2inv)):
        block(s, b)[:, :] = value
    return s


def block(s: LoopState, b: int) -> np.ndarray:
    """Block b of a loop's array, from Python (a view)."""
    o, r, c = s.lay[b]
    return s.buf[o:o + r * c].reshape(r, c)


@kernel(allocates=False)
def law_step(s, A, B, D1, x, r, d, k):
    """u of step k by the loop's law, (5.58)-(5.61) or (6.8)-(6.11), into block U_; the status.

    SDRE solves the CARE (2.10) by Newton from the last P (``kernels.care_newton_into``), or
    takes the P that Python gave; between gain updates it applies the held gains.  FPRE
    applies P, g of this step and stages them RK4-integrated over dt with A, B frozen.
    Nothing of the loop changes until :func:`law_commit`; a status other than OK leaves it
    as it was.  The arrays computed in are the loop's own: a step allocates nothing (and so
    returns no array).
    """
    f = s.flags
    kernels.copy_into(mat(s, A_), A)
    kernels.copy_into(mat(s, B_), B)
    f[STAGED] = 0
    u = vec(s, U_)
    if f[HAS_P] == 0:
        _zero(u)
        return NEED_P
    S, RBt, P = mat(s, S_), mat(s, RBT_), mat(s, SP_)
    if f[LAW] == SDRE and f[HAS_GAINS] == 1 and k % f[EVERY] != 0:
        _gains_times(u, mat(s, K_), mat(s, KR_), mat(s, KD_), x, r, d, vec(s, UM1_),
                     vec(s, UM2_))
        return OK
    kernels.input_weight_into(S, RBt, B, mat(s, R2INV_))
    if f[LAW] == SDRE:
        kernels.copy_into(P, mat(s, P_))
        if f[P_GIVEN] == 0:
            _, ok = kernels.care_newton_into(
                P, A, S, mat(s, V_), s.newton_tol, s.newton_max_iter, mat(s, NN1_),
                mat(s, NN2_), mat(s, NN3_), mat(s, NN4_), mat(s, NN5_), mat(s, NN6_),
                mat(s, LYAP_), mat(s, LYAP_LU_), mat(s, LYAP_RHS_), mat(s, LYAP_SOL_))
            if not ok:
                _zero(u)
                return NEED_P
        K, Kr, Kd = mat(s, SK_), mat(s, SKR_), mat(s, SKD_)
        kernels.sdre_gains_into(K, Kr, Kd, A, S, RBt, D1, P, mat(s, W_), mat(s, M_),
                                mat(s, NN1_), mat(s, GAINS_RHS_),
                                mat(s, GAINS_SOL_), mat(s, GAINS_G_))
        f[STAGED] = 1
        _gains_times(u, K, Kr, Kd, x, r, d, vec(s, UM1_), vec(s, UM2_))
        return OK
    K, M, c = mat(s, SK_), mat(s, M_), vec(s, C_)
    P_now = mat(s, P_)
    kernels.tracking_terms_into(K, M, vec(s, DD_), c, A, S, RBt, D1, P_now, mat(s, W_), r, d)
    if f[HAS_G] == 1:
        g = vec(s, G_)
    else:  # the g-equation's steady state at the first point (7.58)-(7.59)
        g = vec(s, GW_)
        col = mat(s, COL_)
        kernels.solve_into(col, mat(s, NN1_), M, mat(s, C_))
        for i in range(g.size):
            g[i] = -col[i, 0]
    um1 = vec(s, UM1_)
    kernels.matvec_into(um1, K, x)
    kernels.matvec_into(u, RBt, g)
    for i in range(u.size):
        u[i] = um1[i] + u[i]
    # M = (A - S P)^T sizes the RK4 substeps: the product is not formed twice.
    n_sub = kernels.rk4_substeps_into(M, s.dt, s.rk4_stable_step, mat(s, NN1_), mat(s, NN2_))
    kernels.copy_into(P, P_now)
    kernels.riccati_rk4_into(P, A, S, mat(s, V_), s.dt, n_sub, mat(s, NN1_), mat(s, NN2_),
                             mat(s, NN3_), mat(s, NN4_))
    g_next = vec(s, SG_)
    kernels.rk4_linear_into(g_next, M, c, g, s.dt, vec(s, V1_), vec(s, V2_), vec(s, V3_),
                            vec(s, V4_))
    if not kernels.all_finite(P):
        return P_ESCAPED
    if not kernels.all_finite(g_next):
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


@kernel(allocates=False)
def law_commit(s):
    """Make what the last :func:`law_step` staged the loop's state (held gains stage nothing):
    the staged blocks over the state's, in one copy."""
    f = s.flags
    if f[STAGED] == 0:
        return
    to, frm = s.lay[P_, 0], s.lay[SP_, 0]
    for i in range(frm - to):
        s.buf[to + i] = s.buf[frm + i]
    f[HAS_GAINS] = 1
    if f[LAW] == SDRE:
        f[SOLVES] += f[P_GIVEN] != KEPT_P  # the Newton answer, or a fresh one from Python
    else:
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
            block(self.state, P_)[:, :] = self.P0
            self.state.flags[HAS_P] = 1
        if not isinstance(self.g0, str):
            block(self.state, G_)[:, 0] = self.g0
            self.state.flags[HAS_G] = 1

    def __call__(self, obs: Observation) -> np.ndarray:
        m, t, x = self.model, obs.t, _f64(obs.x)
        r = np.zeros(self.W.shape[1]) if obs.r is None else _f64(obs.r)
        d = np.zeros(m.p) if obs.d is None else _f64(obs.d)
        A, B, D1 = (_f64(M) for M in m.matrices(x, t, obs.w))
        status = law_step(self.state, A, B, D1, x, r, d, obs.k)
        while status != OK:
            self.resolve(status, t)
            status = law_step(self.state, A, B, D1, x, r, d, obs.k)
        law_commit(self.state)
        return block(self.state, U_)[:, 0].copy()  # the next step overwrites the loop's own

    def resolve(self, status: int, t: float) -> None:
        """After a step returned ``status``: for NEED_P solve the CARE at that step's A, B from
        scratch and give the loop that P (or keep the last good one where there is none:
        :meth:`RiccatiLaw.solve`), and the step is taken again; an escape raises RiccatiError."""
        if status != NEED_P:
            self.check(status, t)
            raise AssertionError(f"law status {status} is not one to mend")  # pragma: no cover
        s, law = self.state, self.law
        law.P = block(s, P_).copy() if s.flags[HAS_P] else None
        failures = law.stats.failures
        block(s, P_)[:, :] = law.solve(block(s, A_).copy(), block(s, B_).copy(), t)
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
        return block(self.state, P_) if self.state.flags[HAS_P] else None

    @property
    def K(self) -> np.ndarray | None:
        return block(self.state, K_) if self.state.flags[HAS_GAINS] else None

    @property
    def g(self) -> np.ndarray | None:
        return block(self.state, G_)[:, 0] if self.state.flags[HAS_G] else None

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
