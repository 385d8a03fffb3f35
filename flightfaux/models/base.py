"""The pseudo-linear model contract shared by every plant and every controller.

A plant is written once, in continuous time, as its true right-hand side

    xdot = f(x, u, d, t)

together with one or more pseudo-linear factorisations of it,

    f(x, u, d, t) = A(x, t) x + B(x, t) u + D1(x, t) d          (5.3), (5.51)

which the thesis calls SDC (state-dependent coefficient) parameterisations.
A plant may carry several of them (e.g. ``"A1"``, ``"A2"``), and the Jacobian
pseudo-linear model ``"AJ"`` (5.7)-(5.8),
which is *not* an exact factorisation: A_J(x) x only approximates f(x).

Controllers never call a plant's equations directly; they see a
:class:`PseudoLinearModel` through the methods ``A``, ``B``, ``D1``, ``H``, ``C``.
The discrete-time examples of the thesis use the Euler discretisation (3.62)
both as the controller's model and as the truth model; :meth:`PseudoLinearModel.euler`
gives that view without a second copy of any plant.

A plant whose f, SDCs and B(x) work on the last axis of x (the Van der Pol
oscillator, the ball and beam) also takes a batch of states of shape (B, n):
``A``, ``B``, ``rhs`` and ``step`` then return stacks, as :mod:`flightfaux.stacked`
describes, and a batch of runs can share one simulation loop.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

Matrix = np.ndarray
# A(x, t) -> n x n; B(x, t) -> n x m; D1(x, t) -> n x p; C(x) -> l x n.
StateMatrix = Callable[[np.ndarray, float], np.ndarray]


def _const(M: np.ndarray) -> StateMatrix:
    M = np.array(M, dtype=float)
    M.setflags(write=False)
    return lambda x, t=0.0: M


def numerical_jacobian(fun: Callable[[np.ndarray], np.ndarray], x: np.ndarray,
                       rel_step: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian of ``fun`` at ``x`` (for plants with no analytic one)."""
    x = np.asarray(x, dtype=float)
    f0 = np.asarray(fun(x), dtype=float)
    J = np.empty((f0.size, x.size))
    for i in range(x.size):
        h = rel_step * max(1.0, abs(x[i]))
        e = np.zeros_like(x)
        e[i] = h
        J[:, i] = (np.asarray(fun(x + e)) - np.asarray(fun(x - e))) / (2 * h)
    return J


def _columns(M, n: int, m: int) -> np.ndarray:
    """M as n x m (a plant may return a flat vector for one column); a stack (..., n, m) as it is."""
    M = np.asarray(M, dtype=float)
    return M if M.ndim > 2 else M.reshape(n, m)


@dataclass(frozen=True)
class PseudoLinearModel:
    """A plant with its true dynamics and its pseudo-linear (SDC or Jacobian) forms.

    Parameters
    ----------
    name:
        Short name of the plant, e.g. ``"van_der_pol"``.
    f:
        True continuous-time right-hand side ``f(x, u, d, t) -> xdot``.
    sdc:
        Mapping from a parameterisation's name to ``A(x, t)``; the first entry is
        the default.  The Jacobian model, where a plant has one, is listed under
        ``"AJ"``; ``exact`` names those that satisfy A(x)x + Bu + D1 d = f exactly.
    input_matrix, disturbance_matrix:
        B(x, t) and D1(x, t), returned by the methods ``B`` and ``D1`` (constant
        arrays are accepted and wrapped).
    H:
        Command-following output matrix, yr = H x (3.35), (5.50).
    measurement:
        Measurement matrix C(x) for output feedback, y = C(x) x (5.13), returned
        by the method ``C``; full-state measurement when omitted.
    state_names, input_names, disturbance_names:
        Names with units, e.g. ``"q_m"``, used by sinks and figures.
    exact:
        Names of the parameterisations in ``sdc`` that reproduce ``f`` exactly.
    discrete_dt:
        ``None`` for continuous time; otherwise the Euler sample time Ts of
        (3.62), in which case ``A``, ``B``, ``D1`` return the discrete matrices
        and :meth:`step` is the discrete truth model.
    schedule_names:
        Names of measured quantities outside the state that the matrices also depend
        on (an aircraft loop scheduled on airspeed); the matrix functions then take
        them as a third argument w, ``A(x, t, w)``.
    kernel:
        Optionally ``(matrices, constants)``: a compiled ``matrices(x, w, constants)
        -> (A, B, D1)`` of the same factorisation, for compiled loops.
    """

    name: str
    f: Callable[..., np.ndarray]
    sdc: Mapping[str, StateMatrix]
    input_matrix: StateMatrix
    state_names: Sequence[str]
    input_names: Sequence[str]
    disturbance_matrix: StateMatrix | None = None
    disturbance_names: Sequence[str] = ()
    H: np.ndarray | None = None
    measurement: Callable[[np.ndarray], np.ndarray] | np.ndarray | None = None
    exact: frozenset[str] = frozenset()
    selected: str | None = None
    discrete_dt: float | None = None
    params: Mapping[str, float] = field(default_factory=dict)
    schedule_names: Sequence[str] = ()
    kernel: tuple[Callable, np.ndarray] | None = None

    def __post_init__(self):
        if not self.sdc:
            raise ValueError(f"{self.name}: at least one SDC parameterisation is needed")
        if self.selected is None:
            object.__setattr__(self, "selected", next(iter(self.sdc)))
        if self.selected not in self.sdc:
            raise ValueError(f"{self.name}: unknown parameterisation {self.selected!r}; "
                             f"choose one of {sorted(self.sdc)}")
        if not callable(self.input_matrix):
            object.__setattr__(self, "input_matrix", _const(self.input_matrix))
        if self.disturbance_matrix is not None and not callable(self.disturbance_matrix):
            object.__setattr__(self, "disturbance_matrix", _const(self.disturbance_matrix))
        if self.H is not None:
            object.__setattr__(self, "H", np.atleast_2d(np.asarray(self.H, dtype=float)))
        if self.measurement is not None and not callable(self.measurement):
            object.__setattr__(self, "measurement", _const(np.atleast_2d(self.measurement)))
        object.__setattr__(self, "exact", frozenset(self.exact))

    # ---- sizes ---------------------------------------------------------
    @property
    def n(self) -> int:
        return len(self.state_names)

    @property
    def m(self) -> int:
        return len(self.input_names)

    @property
    def p(self) -> int:
        return len(self.disturbance_names)

    @property
    def is_discrete(self) -> bool:
        return self.discrete_dt is not None

    @property
    def parameterizations(self) -> tuple[str, ...]:
        return tuple(self.sdc)

    # ---- choosing a factorisation ---------------------------------------
    def using(self, name: str) -> PseudoLinearModel:
        """The same plant with ``name`` as the parameterisation ``A`` returns (a compiled
        ``kernel`` is of the selected one, so another choice leaves none)."""
        return replace(self, selected=name, kernel=self.kernel if name == self.selected else None)

    def euler(self, Ts: float) -> PseudoLinearModel:
        """The Euler-discretised plant of (3.60)-(3.62): A = I + Ts A_c, B = Ts B_c, D1 = Ts D1_c."""
        if self.is_discrete:
            raise ValueError(f"{self.name} is already discrete (Ts = {self.discrete_dt})")
        if not Ts > 0:
            raise ValueError(f"Ts must be positive, got {Ts}")
        return replace(self, discrete_dt=float(Ts))

    # ---- the matrices a controller sees --------------------------------
    def A(self, x, t: float = 0.0, w=None) -> np.ndarray:
        Ac = self.A_continuous(x, t, w=w)
        if self.discrete_dt is None:
            return Ac
        return np.eye(self.n) + self.discrete_dt * Ac

    def B(self, x, t: float = 0.0, w=None) -> np.ndarray:
        Bc = self.B_continuous(x, t, w)
        return Bc if self.discrete_dt is None else self.discrete_dt * Bc

    def D1(self, x, t: float = 0.0, w=None) -> np.ndarray:
        Dc = self.D1_continuous(x, t, w)
        return Dc if self.discrete_dt is None else self.discrete_dt * Dc

    def matrices(self, x, t: float = 0.0, w=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, D1) at x (and the schedule w), as a controller uses them each step: from the
        compiled ``kernel`` in one call where there is one."""
        if self.kernel is None or self.is_discrete:
            return self.A(x, t, w), self.B(x, t, w), self.D1(x, t, w)
        x, t, *w = self._args(x, t, w)
        matrices, constants = self.kernel
        return matrices(np.ascontiguousarray(x), w[0] if w else np.zeros(0), constants)

    def C(self, x) -> np.ndarray:
        if self.measurement is None:
            return np.eye(self.n)
        return np.atleast_2d(np.asarray(self.measurement(np.asarray(x, dtype=float)), dtype=float))

    def _args(self, x, t, w) -> tuple:
        x = np.asarray(x, dtype=float)
        if not self.schedule_names:
            return x, t
        if w is None:
            raise ValueError(f"{self.name}: the matrices are scheduled on "
                             f"{', '.join(self.schedule_names)}; give w")
        return x, t, np.asarray(w, dtype=float)

    def A_continuous(self, x, t: float = 0.0, name: str | None = None, w=None) -> np.ndarray:
        return np.asarray(self.sdc[name or self.selected](*self._args(x, t, w)), dtype=float)

    def B_continuous(self, x, t: float = 0.0, w=None) -> np.ndarray:
        return _columns(self.input_matrix(*self._args(x, t, w)), self.n, self.m)

    def D1_continuous(self, x, t: float = 0.0, w=None) -> np.ndarray:
        if self.disturbance_matrix is None:
            return np.zeros((self.n, self.p))
        return _columns(self.disturbance_matrix(*self._args(x, t, w)), self.n, self.p)

    # ---- the truth -----------------------------------------------------
    def rhs(self, x, u, d=None, t: float = 0.0, w=None) -> np.ndarray:
        """True continuous-time right-hand side f(x, u, d, t) (f(x, u, d, t, w) when scheduled)."""
        x, t, *w = self._args(x, t, w)
        u = np.atleast_1d(np.asarray(u, dtype=float))
        d = np.zeros(self.p) if d is None else np.atleast_1d(np.asarray(d, dtype=float))
        return np.asarray(self.f(x, u, d, t, *w), dtype=float)

    def pseudo_linear_rhs(self, x, u, d=None, t: float = 0.0, name: str | None = None,
                          w=None) -> np.ndarray:
        """A(x)x + B(x)u + D1(x)d in continuous time with parameterisation ``name``."""
        x = np.asarray(x, dtype=float)
        u = np.atleast_1d(np.asarray(u, dtype=float))
        d = np.zeros(self.p) if d is None else np.atleast_1d(np.asarray(d, dtype=float))
        return (self.A_continuous(x, t, name, w) @ x + self.B_continuous(x, t, w) @ u
                + self.D1_continuous(x, t, w) @ d)

    def step(self, x, u, d=None, t: float = 0.0, dt: float | None = None) -> np.ndarray:
        """Advance the truth by one step.

        A discrete (Euler) plant takes x + Ts f, the thesis's truth model (3.60).
        A continuous plant is integrated with classical RK4 over ``dt``, with u
        and d held (zero-order hold, as a sampled controller applies them).
        """
        x = np.asarray(x, dtype=float)
        if self.discrete_dt is not None:
            return x + self.discrete_dt * self.rhs(x, u, d, t)
        if dt is None:
            raise ValueError(f"{self.name}: a continuous plant needs dt to step")
        k1 = self.rhs(x, u, d, t)
        k2 = self.rhs(x + 0.5 * dt * k1, u, d, t + 0.5 * dt)
        k3 = self.rhs(x + 0.5 * dt * k2, u, d, t + 0.5 * dt)
        k4 = self.rhs(x + dt * k3, u, d, t + dt)
        return x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def lti_model(name: str, A, B, *, D1=None, H=None, C=None, state_names=None,
              input_names=None, disturbance_names=None, params=None) -> PseudoLinearModel:
    """A linear time-invariant plant as a pseudo-linear model whose one SDC is A."""
    A = np.array(A, dtype=float)
    B = np.array(B, dtype=float).reshape(A.shape[0], -1)
    n, m = B.shape
    D1a = None if D1 is None else np.array(D1, dtype=float).reshape(n, -1)
    p = 0 if D1a is None else D1a.shape[1]
    state_names = tuple(state_names or (f"x{i + 1}" for i in range(n)))
    input_names = tuple(input_names or (f"u{i + 1}" for i in range(m)))
    disturbance_names = tuple(disturbance_names or (f"d{i + 1}" for i in range(p)))

    def f(x, u, d, t):
        out = A @ x + B @ u
        return out if D1a is None else out + D1a @ d

    return PseudoLinearModel(name=name, f=f, sdc={"A": _const(A)}, input_matrix=B,
                             disturbance_matrix=D1a, H=H, measurement=C,
                             state_names=state_names, input_names=input_names,
                             disturbance_names=disturbance_names, exact={"A"},
                             params=dict(params or {}))
