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

from dataclasses import dataclass

import numpy as np

from flightfaux.aircraft import sdc
from flightfaux.aircraft.parameters import TacticalUAV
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
        out = np.zeros((4, 4))
        out[3, 1] = speed.u_mps * np.sinc(x[1] / np.pi)  # u sin(theta)/theta
        return out

    def B(x, t=0.0):
        return sdc.outer_B(x[0], x[1])[:, 1:]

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
        disturbance_matrix=lambda x, t=0.0: np.hstack([np.eye(6), base.input_matrix(x, t)]),
        H=np.eye(6), state_names=base.state_names,
        input_names=tuple(f"d{n}" for n in base.input_names),
        disturbance_names=tuple(base.disturbance_names) + tuple(f"{n}_ref" for n in base.input_names),
        params=base.params)


class DualLoopAutopilot:
    """Outer and inner Tracking policies in cascade, run at every control step."""

    def __init__(self, kind: str, params: TacticalUAV, rho_kgpm3: float, dt_s: float, *,
                 update_every: int = 1, weights: Weights = Weights()):
        self.params = params
        self.inner = Tracking(inner_model_with_trim(params, rho_kgpm3), kind, np.diag(weights.R1_in),
                              np.diag(weights.R2_in), dt=dt_s, update_every=update_every)
        self.speed = _MeasuredSpeed()
        self.outer = Tracking(outer_model_airspeed_held(self.speed), kind, np.diag(weights.R1_out),
                              np.diag(weights.R2_out), dt=dt_s, update_every=update_every)
        self.lo = params.controls_min
        self.hi = params.controls_max

    def reset(self) -> None:
        self.inner.reset()
        self.outer.reset()

    def __call__(self, k: int, t: float, x_in, x_out, r_out, u_out_ref, u_in_ref,
                 airspeed_cmd_mps: float, alpha_rad: float, beta_rad: float):
        """(controls [da de dr T] clipped to the limits, r_in [u v w p q r], saturated?)."""
        self.speed.u_mps = float(x_in[0])
        vwpqr = u_out_ref + self.outer(Observation(k, t, x_out, x_out, r_out, u_out_ref))
        u_cmd = airspeed_cmd_mps * np.cos(alpha_rad) * np.cos(beta_rad)
        r_in = np.concatenate([[u_cmd], vwpqr])
        d_in = np.concatenate([sdc.inner_disturbance(self.params, x_out[0], x_out[1]), u_in_ref])
        controls = u_in_ref + self.inner(Observation(k, t, x_in, x_in, r_in, d_in))
        clipped = np.clip(controls, self.lo, self.hi)
        return clipped, r_in, bool(np.any(clipped != controls))

    def diagnostics(self) -> dict[str, float]:
        i, o = self.inner.diagnostics(), self.outer.diagnostics()
        return {"P_in_norm": i["P_norm"], "P_out_norm": o["P_norm"], "K_in_norm": i["K_norm"],
                "K_out_norm": o["K_norm"],
                "riccati_failures": i["P_failures"] + o["P_failures"]}
