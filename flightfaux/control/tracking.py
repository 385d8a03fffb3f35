"""Command following with disturbance rejection: SDRE (5.58)-(5.61), (7.31)-(7.45) and FPRE
with the g-equation (4.26)-(4.28), (6.8)-(6.11), (7.50)-(7.59), in continuous time.

With z = r - H x weighted by R1 and u by R2, S = B R2^-1 B^T, W = H^T R1 and
V = H^T R1 H (5.55)-(5.57), both laws apply

    u = K x + R2^-1 B^T g,   K = -R2^-1 B^T P.

SDRE takes g at its steady state of the g-equation,
g = -(A^T - P S)^-1 (W r - P D1 d), which is exactly u = K x + Kr r + Kd d of
(5.58)-(5.61).  FPRE integrates gdot = (A^T - P S) g + W r - P D1 d forward from
g(0) (by default that same steady value at the first point, (7.58)-(7.59)).

``update_every`` > 1 recomputes the SDRE gains K, Kr, Kd only every that many
steps and holds them in between, as the thesis's 2 Hz gain update did.
"""

from __future__ import annotations

import numpy as np

from flightfaux.control.gains import RiccatiLaw
from flightfaux.riccati import RiccatiError
from flightfaux.control.policy import Observation, Policy, rk4_linear
from flightfaux.models.base import PseudoLinearModel


class Tracking(Policy):
    def __init__(self, model: PseudoLinearModel, kind: str, R1, R2, *, dt: float,
                 P0=None, g0="steady", update_every: int = 1):
        if model.is_discrete:
            raise ValueError("Tracking is the continuous-time law; use InternalModelControl "
                             "for the discrete examples")
        if model.H is None:
            raise ValueError(f"{model.name} has no command output H")
        if kind not in ("sdre", "fpre"):
            raise ValueError(f"tracking kind must be 'sdre' or 'fpre', got {kind!r}")
        self.model = model
        self.kind = kind
        H = model.H
        R1 = np.atleast_2d(np.asarray(R1, dtype=float))
        self.W = H.T @ R1  # (5.56)
        if update_every < 1:
            raise ValueError(f"update_every must be >= 1, got {update_every}")
        self.update_every = update_every
        law = RiccatiLaw(kind, H.T @ R1 @ H, R2, dt=dt,
                         P0=("are" if P0 is None else P0) if kind == "fpre" else None)
        self.laws = (law,)
        self.dt = dt
        self.g0 = g0
        self.reset()

    def reset(self) -> None:
        super().reset()
        self.g = None if isinstance(self.g0, str) else np.array(self.g0, dtype=float)
        self.K = self._Kr = self._Kd = None
        self._step = 0

    def _steady_g(self, M, r, PD1d):
        return -np.linalg.solve(M, self.W @ r - PD1d)

    def __call__(self, obs: Observation) -> np.ndarray:
        m, t, x = self.model, obs.t, obs.x
        law = self.laws[0]
        r = np.zeros(self.W.shape[1]) if obs.r is None else obs.r
        d = np.zeros(m.p) if obs.d is None else obs.d
        step, self._step = self._step, self._step + 1
        if self.kind == "sdre" and self.K is not None and step % self.update_every:
            return self.K @ x + self._Kr @ r + self._Kd @ d
        A, B = m.A(x, t), m.B(x, t)
        P = law(A, B, t)
        R2inv_Bt = np.linalg.solve(law.R2, B.T)
        K = -R2inv_Bt @ P  # (5.59), sharing R2^-1 B^T with Kr, Kd and the g-term
        M = A.T - P @ B @ R2inv_Bt  # A^T - P S
        D1 = m.D1(x, t)
        if self.kind == "sdre":
            Minv = np.linalg.inv(M)
            self.K, self._Kr, self._Kd = K, -R2inv_Bt @ Minv @ self.W, R2inv_Bt @ Minv @ P @ D1
            return K @ x + self._Kr @ r + self._Kd @ d
        if self.g is None:
            self.g = self._steady_g(M, r, P @ D1 @ d)
        g = self.g
        self.g = rk4_linear(M, self.W @ r - P @ D1 @ d, g, self.dt)
        if not np.all(np.isfinite(self.g)):
            raise RiccatiError(f"g-equation solution is no longer finite at t = {t:g}")
        self.K = K
        return K @ x + R2inv_Bt @ g

    def diagnostics(self) -> dict[str, float]:
        out = super().diagnostics()
        out["K_norm"] = float(np.linalg.norm(self.K)) if self.K is not None else np.nan
        if self.g is not None:
            out["g_norm"] = float(np.linalg.norm(self.g))
        return out
