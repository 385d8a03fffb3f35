"""The dual-loop tracking autopilot of Section 7.2, built from the core's Tracking policy.

Outer loop (7.26)-(7.30): x_out = [phi theta psi h], A_out = 0, tracking the
command generator's r_out; its output is the inner loop's reference.
Inner loop (7.15)-(7.25): x_in = [u v w p q r] tracking r_in, with the gravity
terms d_in measured from the attitude, giving [da de dr thrust_n].

Both loops are the core's :class:`~flightfaux.control.tracking.Tracking`,
unchanged: SDRE (7.31)-(7.45) or FPRE with the g-equation (7.50)-(7.59).

Airspeed.  The thesis's outer loop lists u among its controls, but with A_out = 0
and R2,out weighting u, its optimal u command is pulled towards zero, not to the
cruise speed.  Here the outer loop controls [v w p q r] and is scheduled on the
measured u, factored into A_out as u sin(theta)/theta (so altitude is flown
through pitch); its model is still the exact kinematics (7.7)-(7.10).  The inner loop's u reference
is the airspeed command resolved on the body x axis, u_cmd = V_cmd cos(alpha)
cos(beta), with alpha and beta measured.

Trim feed-forward.  Both laws penalise the whole input (u^T R2 u), so in a
steady turn they would trade tracking error against the elevator and thrust the
turn needs.  Each loop's input is therefore split into the steady-turn value
from the command generator and a deviation, u = u_ref + du; B u_ref enters the
model as a known disturbance (D1 gains the columns of B), the laws optimise du,
and Kd of (5.61) / the P D1 d term of (6.11) carry u_ref forward.  This is the
core's disturbance channel used as it stands, not a change to the laws.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from flightfaux import kernels, riccati
from flightfaux.models.tactical_uav import eom, sdc
from flightfaux.models.tactical_uav.parameters import TacticalUAV
from flightfaux.control.policy import Observation
from flightfaux.control.tracking import Tracking
from flightfaux.models.base import PseudoLinearModel


@dataclass(frozen=True)
class Weights:
    """R1 on the tracking errors and R2 on the input deviations of each loop, as diagonals.

    The defaults are flightfaux's (see docs/decisions.md): Bryson-style scales
    (R1 = 1/error^2, R2 = 1/input^2).  The inner loop's fastest poles (pitch, then
    roll) grow with dynamic pressure: about -9 and -5 rad/s at 25 m/s, -25 and -14
    at 40 m/s, -58 and -32 at 60 m/s, so |lambda| dt stays below 0.5 at 120 Hz up to
    60 m/s; the outer loop's lie near -0.5 to -3 rad/s.  :data:`THESIS_WEIGHTS` are
    (7.46)-(7.49).
    """

    R1_in: tuple = (1.0, 10.0, 10.0, 400.0, 2000.0, 2000.0)  # u v w p q r
    R2_in: tuple = (4000.0, 400.0, 4000.0, 1e-4)             # da de dr T
    R1_out: tuple = (100.0, 100.0, 25.0, 0.25)               # phi theta psi h
    R2_out: tuple = (1000.0, 1000.0, 25.0, 25.0, 25.0)       # v w p q r


# (7.46)-(7.49); u's 1e2 is dropped from R2,out because u is not an outer input here.
# Their closed-loop poles reach -1.6e3 (inner) and -4.5e3 rad/s (outer): a 120 Hz loop
# cannot realise them (|lambda| dt >> 1) and the flight departs within seconds.
THESIS_WEIGHTS = Weights(R1_in=(1e3, 1e2, 10.0, 1e5, 2e6, 4e6), R2_in=(1e4, 1e2, 1e4, 1e-3),
                         R1_out=(3e4, 2e4, 1e4, 1e4), R2_out=(1e2, 2e3, 1.5e-3, 1.5e-3, 1.5e-3))


class _MeasuredSpeed:
    """The body-axis speed u the outer SDC is scheduled on; the autopilot sets it each step."""

    u_mps: float = 0.0


def outer_model_airspeed_held(speed: _MeasuredSpeed) -> PseudoLinearModel:
    """(7.28) with u measured: A_out(x) carries u sin(theta) in its (h, theta) entry.

    hdot = u sin(theta) - v sin(phi) cos(theta) - w cos(phi) cos(theta) (7.10)
    is factored with (u sin(theta)/theta) theta in A_out, so the law sees that
    pitch changes altitude; inputs are dv = [v w p q r] - their steady-turn values,
    whose reference values enter as the disturbance d through B_out[:, 1:].
    """
    def A(x, t=0.0):
        return _outer_matrices(speed.u_mps, x[0], x[1])[0]

    def B(x, t=0.0):
        return _outer_matrices(speed.u_mps, x[0], x[1])[1]

    def f(x, du, d, t):
        return sdc.outer_B(x[0], x[1]) @ np.concatenate([[speed.u_mps], du + d])

    return PseudoLinearModel(
        name="tactical_uav_outer_airspeed_held", f=f, sdc={"A": A}, input_matrix=B,
        disturbance_matrix=B, H=np.eye(4), state_names=sdc.OUTER_STATE_NAMES,
        input_names=tuple(f"d{n}" for n in sdc.INNER_STATE_NAMES[1:]),
        disturbance_names=tuple(f"{n}_ref" for n in sdc.INNER_STATE_NAMES[1:]), exact={"A"})


def inner_model_with_trim(params: TacticalUAV, rho_kgpm3: float) -> PseudoLinearModel:
    """The inner model (7.17) with d = [gravity (7.25); u_ref] and D1 = [I6, B_in(x)]; inputs du."""
    base = sdc.inner_model(params, rho_kgpm3)

    def f(x, du, d, t):
        return base.f(x, du + d[6:], d[:6], t)

    return PseudoLinearModel(
        name="tactical_uav_inner_with_trim", f=f, sdc=base.sdc, input_matrix=base.input_matrix,
        disturbance_matrix=lambda x, t=0.0: _inner_D1(base.input_matrix(x, t)),
        H=np.eye(6), state_names=base.state_names,
        input_names=tuple(f"d{n}" for n in base.input_names),
        disturbance_names=tuple(base.disturbance_names) + tuple(f"{n}_ref" for n in base.input_names),
        params=base.params)


@njit(cache=True, nogil=True)
def _outer_matrices(u_mps, phi, theta):
    """A_out of (7.28) with u measured, u sin(theta)/theta in its (h, theta) entry, and
    B_out[:, 1:] of (7.30), the columns of the outer inputs [v w p q r]."""
    A = np.zeros((4, 4))
    A[3, 1] = u_mps * (math.sin(theta) / theta if theta != 0.0 else 1.0)
    return A, sdc.outer_B(phi, theta)[:, 1:].copy()


@njit(cache=True, nogil=True)
def _inner_D1(B_in):
    """D1 = [I6, B_in]: the gravity terms and the trim inputs u_ref enter as disturbances."""
    D1 = np.zeros((6, 6 + B_in.shape[1]))
    for i in range(6):
        D1[i, i] = 1.0
        D1[i, 6:] = B_in[i]
    return D1


@njit(cache=True, nogil=True)
def _inner_reference(g_mps2, x_out, vwpqr, u_in_ref, airspeed_cmd_mps, alpha_rad, beta_rad):
    """(r_in, d_in): r_in = [V_cmd cos(alpha) cos(beta), the outer loop's v w p q r];
    d_in = [gravity (7.25); u_ref]."""
    r_in = np.empty(6)
    r_in[0] = airspeed_cmd_mps * math.cos(alpha_rad) * math.cos(beta_rad)
    r_in[1:] = vwpqr
    d_in = np.zeros(6 + u_in_ref.size)
    d_in[:3] = eom.gravity_body_mps2(g_mps2, x_out[0], x_out[1])
    d_in[6:] = u_in_ref
    return r_in, d_in


@njit(cache=True, nogil=True)
def _clipped(controls, lo, hi):
    out = np.minimum(np.maximum(controls, lo), hi)
    return out, bool(np.any(out != controls))


@njit(cache=True, nogil=True)
def _sdre_step(k_sdc, g_mps2, W_o, R1_o, R2inv_o, P_o, W_i, R1_i, R2inv_i, P_i, x_in, x_out,
               r_out, u_out_ref, u_in_ref, airspeed_cmd_mps, alpha_rad, beta_rad, lo, hi, tol,
               max_iter):
    """Both SDRE loops of one control step, compiled: the same kernels as Tracking's.
    Returns (ok, controls, r_in, saturated, (P, K, Kr, Kd) outer, (P, K, Kr, Kd) inner)."""
    A_o, B_o = _outer_matrices(x_in[0], x_out[0], x_out[1])
    du_o, P_o, K_o, Kr_o, Kd_o, ok_o = kernels.sdre_tracking_step(
        A_o, B_o, B_o, W_o, R1_o, R2inv_o, P_o, x_out, r_out, u_out_ref, tol, max_iter)
    r_in, d_in = _inner_reference(g_mps2, x_out, u_out_ref + du_o, u_in_ref, airspeed_cmd_mps,
                                  alpha_rad, beta_rad)
    A_i, B_i = sdc.inner_sdc(k_sdc, x_in)
    du_i, P_i, K_i, Kr_i, Kd_i, ok_i = kernels.sdre_tracking_step(
        A_i, B_i, _inner_D1(B_i), W_i, R1_i, R2inv_i, P_i, x_in, r_in, d_in, tol, max_iter)
    controls, saturated = _clipped(u_in_ref + du_i, lo, hi)
    return (ok_o and ok_i, controls, r_in, saturated, (P_o, K_o, Kr_o, Kd_o),
            (P_i, K_i, Kr_i, Kd_i))


@njit(cache=True, nogil=True)
def _held_step(g_mps2, K_o, Kr_o, Kd_o, K_i, Kr_i, Kd_i, x_in, x_out, r_out, u_out_ref, u_in_ref,
               airspeed_cmd_mps, alpha_rad, beta_rad, lo, hi):
    """Both SDRE loops between gain updates: u = K x + Kr r + Kd d with the held gains (5.58).
    Returns (controls, r_in, saturated)."""
    du_o = kernels.matvec(K_o, x_out) + kernels.matvec(Kr_o, r_out) + kernels.matvec(Kd_o, u_out_ref)
    r_in, d_in = _inner_reference(g_mps2, x_out, u_out_ref + du_o, u_in_ref, airspeed_cmd_mps,
                                  alpha_rad, beta_rad)
    du_i = kernels.matvec(K_i, x_in) + kernels.matvec(Kr_i, r_in) + kernels.matvec(Kd_i, d_in)
    controls, saturated = _clipped(u_in_ref + du_i, lo, hi)
    return controls, r_in, saturated


@njit(cache=True, nogil=True)
def _fpre_step(k_sdc, g_mps2, W_o, R1_o, R2inv_o, P_o, g_o, W_i, R1_i, R2inv_i, P_i, g_i,
               g_steady, x_in, x_out, r_out, u_out_ref, u_in_ref, airspeed_cmd_mps, alpha_rad,
               beta_rad, lo, hi, dt, stable_step):
    """Both FPRE loops of one control step, compiled: the same kernels as Tracking's.
    Returns (controls, r_in, saturated, (P_next, g_next, K, P ok, g ok) outer, the same inner)."""
    A_o, B_o = _outer_matrices(x_in[0], x_out[0], x_out[1])
    du_o, P_o, g_o, K_o, Pok_o, gok_o = kernels.fpre_tracking_step(
        A_o, B_o, B_o, W_o, R1_o, R2inv_o, P_o, g_o, g_steady, x_out, r_out, u_out_ref, dt,
        stable_step)
    r_in, d_in = _inner_reference(g_mps2, x_out, u_out_ref + du_o, u_in_ref, airspeed_cmd_mps,
                                  alpha_rad, beta_rad)
    A_i, B_i = sdc.inner_sdc(k_sdc, x_in)
    du_i, P_i, g_i, K_i, Pok_i, gok_i = kernels.fpre_tracking_step(
        A_i, B_i, _inner_D1(B_i), W_i, R1_i, R2inv_i, P_i, g_i, g_steady, x_in, r_in, d_in, dt,
        stable_step)
    controls, saturated = _clipped(u_in_ref + du_i, lo, hi)
    return (controls, r_in, saturated, (P_o, g_o, K_o, Pok_o, gok_o),
            (P_i, g_i, K_i, Pok_i, gok_i))


class DualLoopAutopilot:
    """Outer and inner Tracking policies in cascade, run at every control step.

    A step runs as one compiled call (:func:`_sdre_step`, :func:`_held_step` between
    SDRE gain updates when ``update_every`` > 1, :func:`_fpre_step`) built from the same
    kernels as :class:`Tracking`, reading and writing the two policies' state.  The
    policies themselves run the steps the compiled calls do not cover: the first (the
    CAREs from scratch) and any step whose Newton solve cannot be certified.
    """

    def __init__(self, kind: str, params: TacticalUAV, rho_kgpm3: float, dt_s: float, *,
                 update_every: int = 1, weights: Weights = Weights()):
        self.params = params
        self.kind = kind
        self.inner = Tracking(inner_model_with_trim(params, rho_kgpm3), kind, np.diag(weights.R1_in),
                              np.diag(weights.R2_in), dt=dt_s, update_every=update_every)
        self.speed = _MeasuredSpeed()
        self.outer = Tracking(outer_model_airspeed_held(self.speed), kind, np.diag(weights.R1_out),
                              np.diag(weights.R2_out), dt=dt_s, update_every=update_every)
        self.lo = params.controls_min
        self.hi = params.controls_max
        self._k_sdc = sdc.sdc_constants(params, rho_kgpm3)
        self.update_every = update_every
        self._compiled = True  # False: every step through the Tracking policies (tests compare)

    def reset(self) -> None:
        self.inner.reset()
        self.outer.reset()

    def __call__(self, k: int, t: float, x_in, x_out, r_out, u_out_ref, u_in_ref,
                 airspeed_cmd_mps: float, alpha_rad: float, beta_rad: float):
        """(controls [da de dr T] clipped to the limits, r_in [u v w p q r], saturated?)."""
        self.speed.u_mps = float(x_in[0])
        o, i = self.outer, self.inner
        lo, li = o.laws[0], i.laws[0]
        args = (x_in, x_out, r_out, u_out_ref, u_in_ref, airspeed_cmd_mps, alpha_rad, beta_rad,
                self.lo, self.hi)
        if self._compiled and lo.P is not None and li.P is not None:
            g = self.params.g_mps2
            if self.kind == "sdre" and k % self.update_every and i.K is not None:
                return _held_step(g, o.K, o.Kr, o.Kd, i.K, i.Kr, i.Kd, *args)
            if self.kind == "sdre":
                ok, controls, r_in, saturated, outer, inner = _sdre_step(
                    self._k_sdc, g, o.W, lo.R1, lo.R2inv, lo.P, i.W, li.R1, li.R2inv, li.P, *args,
                    riccati.NEWTON_TOL, riccati.NEWTON_MAX_ITER)
                if ok:
                    o.take_gains(*outer)
                    i.take_gains(*inner)
                    return controls, r_in, saturated
            else:
                controls, r_in, saturated, outer, inner = _fpre_step(
                    self._k_sdc, g, o.W, lo.R1, lo.R2inv, lo.P, o.g_or_zero, i.W, li.R1,
                    li.R2inv, li.P, i.g_or_zero, o.g is None, *args, o.dt, riccati.RK4_STABLE_STEP)
                o.advance(*outer, t)
                i.advance(*inner, t)
                return controls, r_in, saturated
        vwpqr = u_out_ref + o(Observation(k, t, x_out, x_out, r_out, u_out_ref))
        r_in, d_in = _inner_reference(self.params.g_mps2, x_out, vwpqr, u_in_ref, airspeed_cmd_mps,
                                      alpha_rad, beta_rad)
        controls, saturated = _clipped(u_in_ref + i(Observation(k, t, x_in, x_in, r_in, d_in)),
                                       self.lo, self.hi)
        return controls, r_in, saturated

    def diagnostics(self) -> dict[str, float]:
        i, o = self.inner.diagnostics(), self.outer.diagnostics()
        return {"P_in_norm": i["P_norm"], "P_out_norm": o["P_norm"], "K_in_norm": i["K_norm"],
                "K_out_norm": o["K_norm"],
                "riccati_failures": i["P_failures"] + o["P_failures"]}
