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
"""

from __future__ import annotations

import numpy as np

from flightfaux import kernels, riccati
from flightfaux.control.gains import RiccatiLaw
from flightfaux.riccati import RiccatiError
from flightfaux.control.policy import Observation, Policy
from flightfaux.models.base import PseudoLinearModel


def _f64(M) -> np.ndarray:
    return np.ascontiguousarray(M, dtype=float)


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
        self.K = self.Kr = self.Kd = None

    def __call__(self, obs: Observation) -> np.ndarray:
        m, t, x = self.model, obs.t, obs.x
        law = self.laws[0]
        r = np.zeros(self.W.shape[1]) if obs.r is None else np.asarray(obs.r, dtype=float)
        d = np.zeros(m.p) if obs.d is None else np.asarray(obs.d, dtype=float)
        if self.kind == "sdre" and self.K is not None and obs.k % self.update_every:
            return self.K @ x + self.Kr @ r + self.Kd @ d
        A, B, D1 = _f64(m.A(x, t)), _f64(m.B(x, t)), _f64(m.D1(x, t))
        x = _f64(x)
        if self.kind == "sdre":
            if law.P is not None:  # Newton from the last P, gains and u in one compiled call
                u, P, K, Kr, Kd, ok = kernels.sdre_tracking_step(
                    A, B, D1, self.W, law.R1, law.R2inv, law.P, x, r, d, riccati.NEWTON_TOL,
                    riccati.NEWTON_MAX_ITER)
                if ok:
                    self.take_gains(P, K, Kr, Kd)
                    return u
            P = law(A, B, t)  # from scratch (first step, or Newton could not vouch for P)
            self.K, self.Kr, self.Kd = kernels.sdre_tracking_gains(A, B, D1, P, law.R2inv, self.W)
            return self.K @ x + self.Kr @ r + self.Kd @ d
        u, P_next, g_next, K, P_ok, g_ok = kernels.fpre_tracking_step(
            A, B, D1, self.W, law.R1, law.R2inv, law.initial(A, B), self.g_or_zero, self.g is None,
            x, r, d, self.dt, riccati.RK4_STABLE_STEP)
        self.advance(P_next, g_next, K, t, P_ok, g_ok)
        return u

    def take_gains(self, P, K, Kr, Kd) -> None:
        """Take a certified SDRE solution P and its gains (this policy's, or a compiled caller's)."""
        self.laws[0].accept(P)
        self.K, self.Kr, self.Kd = K, Kr, Kd

    def advance(self, P_next, g_next, K, t: float, P_ok: bool, g_ok: bool) -> None:
        """Take the next P and g of an FPRE step (this policy's, or a compiled caller's) and
        its K; ``P_ok``, ``g_ok``: the kernel found them finite."""
        self.laws[0].advance(P_next, P_ok)  # raises if P escaped
        if not g_ok:
            raise RiccatiError(f"g-equation solution is no longer finite at t = {t:g}")
        self.g, self.K = g_next, K

    @property
    def g_or_zero(self) -> np.ndarray:
        return np.zeros(self.W.shape[0]) if self.g is None else self.g

    def diagnostics(self) -> dict[str, float]:
        out = super().diagnostics()
        out["K_norm"] = float(np.linalg.norm(self.K)) if self.K is not None else np.nan
        if self.g is not None:
            out["g_norm"] = float(np.linalg.norm(self.g))
        return out
