"""The dual-loop tracking autopilot of Section 7.2: the core's Tracking law in two loops, as a
:class:`~flightfaux.control.cascade.Cascade`.

Outer loop (7.26)-(7.30): x_out = [phi theta psi h], A_out = 0, tracking the
commands [phi theta psi h]; its input is the inner loop's reference.
Inner loop (7.15)-(7.25): x_in = [u v w p q r] tracking r_in, with the gravity
terms d_in measured from the attitude, giving [da de dr thrust_n].

Both loops are the core's Tracking law, unchanged: SDRE (7.31)-(7.45) or FPRE with
the g-equation (7.50)-(7.59).  What is the UAV's here is the link between the loops
(:func:`outer_inputs`, :func:`inner_inputs`, :func:`output`) and the two loop models.

Airspeed.  The thesis's outer loop lists u among its controls, but with A_out = 0
and R2,out weighting u, its optimal u command is pulled towards zero, not to the
cruise speed.  Here the outer loop controls [v w p q r] and is scheduled on the
measured u, an explicit input of the loop (the model's schedule w = [u]), factored
into A_out as u sin(theta)/theta (so altitude is flown through pitch); its model is
still the exact kinematics (7.7)-(7.10).  The inner loop's u reference is the
airspeed command resolved on the body x axis, u_cmd = V_cmd cos(alpha) cos(beta),
with alpha and beta measured.

Trim feed-forward.  Both laws penalise the whole input (u^T R2 u), so in a
steady turn they would trade tracking error against the elevator and thrust the
turn needs.  Each loop's input is therefore split into the steady-turn value
(:func:`reference_table`) and a deviation, u = u_ref + du; B u_ref enters the
model as a known disturbance (D1 gains the columns of B), the laws optimise du,
and Kd of (5.61) / the P D1 d term of (6.11) carry u_ref forward.  This is the
core's disturbance channel used as it stands, not a change to the laws.

The reference the autopilot follows is one vector per step, :data:`REFERENCE_NAMES`:
the commands, the feed-forward of both loops and the airspeed command.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from flightfaux.control.cascade import Cascade, Link
from flightfaux.control.tracking import Tracking
from flightfaux.jit import kernel
from flightfaux.models.base import PseudoLinearModel
from flightfaux.models.tactical_uav import eom, sdc
from flightfaux.models.tactical_uav.parameters import TacticalUAV
from flightfaux.models.tactical_uav.state import StateIndex
from flightfaux.models.tactical_uav.trim import level_turn_trim

# Where the reference vector holds what (ints: compiled code slices with them).
OUTER_FF, INNER_FF, AIRSPEED = 4, 9, 13  # [phi theta psi h | v w p q r | da de dr T | V]
REFERENCE_NAMES = ("phi_cmd_rad", "theta_cmd_rad", "psi_cmd_rad", "h_cmd_m",
                   "v_ref_mps", "w_ref_mps", "p_ref_radps", "q_ref_radps", "r_ref_radps",
                   "aileron_ref_rad", "elevator_ref_rad", "rudder_ref_rad", "thrust_ref_n",
                   "airspeed_cmd_mps")
INNER_REFERENCE_NAMES = ("u_cmd_mps", "v_cmd_mps", "w_cmd_mps", "p_cmd_radps", "q_cmd_radps",
                         "r_cmd_radps")
# The state's indices as module constants: compiled code reads ints, not class attributes.
_U, _R, _PHI, _THETA, _H = StateIndex.u, StateIndex.r, StateIndex.phi, StateIndex.theta, StateIndex.h_m
_ALPHA, _BETA = StateIndex.alpha_rad, StateIndex.beta_rad
_V = StateIndex.airspeed_mps
_H_CMD = 3  # h's place in the outer loop's reference [phi theta psi h]


@dataclass(frozen=True)
class Weights:
    """R1 on the tracking errors and R2 on the input deviations of each loop, as diagonals.

    The defaults are flightfaux's (see docs/decisions.md): Bryson-style scales
    (R1 = 1/error^2, R2 = 1/input^2).  The inner loop's fastest poles (pitch, then
    roll) grow with dynamic pressure: about -9 and -5 rad/s at 25 m/s, -25 and -14
    at 40 m/s, -58 and -32 at 60 m/s, so |lambda| dt stays below 0.5 at 120 Hz up to
    60 m/s; the outer loop's lie near -0.5 to -3 rad/s.  :data:`THESIS_WEIGHTS` are
    (7.46)-(7.49) as printed, :data:`THESIS_READING_WEIGHTS` what weights = "thesis" flies.
    """

    R1_in: tuple = (1.0, 10.0, 10.0, 400.0, 2000.0, 2000.0)  # u v w p q r
    R2_in: tuple = (4000.0, 400.0, 4000.0, 1e-4)             # da de dr T
    R1_out: tuple = (100.0, 100.0, 25.0, 0.25)               # phi theta psi h
    R2_out: tuple = (1000.0, 1000.0, 25.0, 25.0, 25.0)       # v w p q r


# (7.46)-(7.49) as printed; u's 1e2 is dropped from R2,out because u is not an outer input here.
# Their closed-loop poles reach -1.6e3 (inner) and -4.5e3 rad/s (outer), but the inner
# loop's roll and sideslip poles are -1 to -190 rad/s: the dual loop is unstable at trim (an
# eigenvalue near +308 rad/s), departs within seconds at any control rate, and a discrete
# design with these weights is unstable at every rate too (docs/decisions.md, "The thesis's
# weights").
THESIS_WEIGHTS = Weights(R1_in=(1e3, 1e2, 10.0, 1e5, 2e6, 4e6), R2_in=(1e4, 1e2, 1e4, 1e-3),
                         R1_out=(3e4, 2e4, 1e4, 1e4), R2_out=(1e2, 2e3, 1.5e-3, 1.5e-3, 1.5e-3))
# What weights = "thesis" flies: (7.46)-(7.49) with R2,out's block on p q r read as 1.5e3 I3,
# the printed 1.5e-3 I3 with its exponent's sign changed.  Of the readings tried it is the
# one under which the dual loop is stable at trim (largest real part -0.087 rad/s), the
# outer poles -2.6 to -10 rad/s below the inner loop's; the inner loop's -1645 rad/s still
# needs the 6 kHz rate (apps/thesis_flights.py: READINGS).
THESIS_READING_WEIGHTS = dataclasses.replace(THESIS_WEIGHTS,
                                             R2_out=(1e2, 2e3, 1.5e3, 1.5e3, 1.5e3))
#: (7.49)'s weight on u, which the thesis's own outer loop has among its inputs
#: (apps/thesis_flights.py: thesis_loop).
THESIS_R2_OUT_U = 1e2
#: The weight sets a scenario names ([controller] weights).
WEIGHT_SETS = {"flightfaux": Weights(), "thesis": THESIS_READING_WEIGHTS, "thesis-printed": THESIS_WEIGHTS}
#: The thrust limit each set flies with: the thesis's Figs. 7.11 and 7.19 saturate thrust
#: near 150 N (docs/decisions.md, "The thesis's weights").
THRUST_MAX_N = {"flightfaux": TacticalUAV.thrust_max_n, "thesis": 150.0, "thesis-printed": 150.0}


def limits(params: TacticalUAV, weights: str) -> TacticalUAV:
    """``params`` with the input limits the weight set ``weights`` flies with."""
    return dataclasses.replace(params, thrust_max_n=THRUST_MAX_N[weights])


# ---- the two loop models ------------------------------------------------------------------

@kernel(inline=True)
def outer_matrices(x, w, consts):
    """A_out of (7.28) with the measured u = w[0] as u sin(theta)/theta in its (h, theta)
    entry; B_out[:, 1:] of (7.30), the columns of the outer inputs [v w p q r]; D1 = B
    (the feed-forward enters where the inputs do)."""
    A = np.zeros((4, 4))
    theta = x[1]
    A[3, 1] = w[0] * (math.sin(theta) / theta if theta != 0.0 else 1.0)
    B = sdc.outer_B(x[0], theta)[:, 1:].copy()
    return A, B, B


@kernel(inline=True)
def inner_matrices(x, w, consts):
    """A_in, B_in of (7.18)-(7.23) (:func:`sdc.inner_sdc` on the constants), and
    D1 = [I6, B_in]: the gravity terms and the trim inputs u_ref enter as disturbances."""
    A, B = sdc.inner_sdc(consts, x)
    D1 = np.zeros((6, 6 + B.shape[1]))
    for i in range(6):
        D1[i, i] = 1.0
        D1[i, 6:] = B[i]
    return A, B, D1


def _from_kernel(matrices, consts, index: int):
    return lambda x, t=0.0, w=np.zeros(0): matrices(x, w, consts)[index]


def outer_model() -> PseudoLinearModel:
    """(7.28) scheduled on the measured u: A_out(x, u) carries u sin(theta) in its (h, theta) entry.

    hdot = u sin(theta) - v sin(phi) cos(theta) - w cos(phi) cos(theta) (7.10)
    is factored with (u sin(theta)/theta) theta in A_out, so the law sees that
    pitch changes altitude; inputs are dv = [v w p q r] - their steady-turn values,
    whose reference values enter as the disturbance d through B_out[:, 1:].
    """
    consts = np.zeros(0)

    def f(x, du, d, t, w):
        return sdc.outer_B(x[0], x[1]) @ np.concatenate([w[:1], du + d])

    return PseudoLinearModel(
        name="tactical_uav_outer_airspeed_scheduled", f=f,
        sdc={"A": _from_kernel(outer_matrices, consts, 0)},
        input_matrix=_from_kernel(outer_matrices, consts, 1),
        disturbance_matrix=_from_kernel(outer_matrices, consts, 2), H=np.eye(4),
        state_names=sdc.OUTER_STATE_NAMES,
        input_names=tuple(f"d{n}" for n in sdc.INNER_STATE_NAMES[1:]),
        disturbance_names=tuple(f"{n}_ref" for n in sdc.INNER_STATE_NAMES[1:]),
        exact={"A"}, schedule_names=("u_mps",), kernel=(outer_matrices, consts))


def inner_model(params: TacticalUAV, rho_kgpm3: float) -> PseudoLinearModel:
    """The inner model (7.17) with d = [gravity (7.25); u_ref] and D1 = [I6, B_in(x)]; inputs du."""
    base = sdc.inner_model(params, rho_kgpm3)
    consts = sdc.sdc_constants(params, rho_kgpm3)

    def f(x, du, d, t):
        return base.f(x, du + d[6:], d[:6], t)

    def checked(index):
        plain = _from_kernel(inner_matrices, consts, index)
        return lambda x, t=0.0: plain(sdc.checked_state(x), t)

    return PseudoLinearModel(
        name="tactical_uav_inner_with_trim", f=f, sdc={"A": checked(0)},
        input_matrix=checked(1), disturbance_matrix=checked(2), H=np.eye(6),
        state_names=base.state_names, input_names=tuple(f"d{n}" for n in base.input_names),
        disturbance_names=tuple(base.disturbance_names) + tuple(f"{n}_ref" for n in base.input_names),
        params=base.params, kernel=(inner_matrices, consts))


LQR_HOLD_STEPS = 2 ** 62  # gains held for longer than any flight: solved once, at step 0


# ---- the link between the loops ---------------------------------------------------------

class LinkState(NamedTuple):
    g_mps2: float
    lo: np.ndarray     # limits of [da de dr thrust_n]
    hi: np.ndarray
    r_in: np.ndarray   # the inner loop's reference, d and input of this step (the link's own:
    d_in: np.ndarray   # a step allocates none of them)
    u: np.ndarray
    none: np.ndarray   # the inner loop's schedule: nothing
    r_out: np.ndarray  # the outer loop's reference when the altitude gives way to airspeed
    floor_mps: float   # the airspeed at which the climb error is given up entirely


def link_state(params: TacticalUAV) -> LinkState:
    return LinkState(params.g_mps2, np.array(params.controls_min), np.array(params.controls_max),
                     np.zeros(6), np.zeros(6 + AIRSPEED - INNER_FF), np.zeros(4), np.zeros(0),
                     np.zeros(OUTER_FF), SPEED_FLOOR_STALLS * params.stall_speed_mps)


# Airspeed before altitude.  In a sustained downdraft (severe turbulence at 1000 m has
# 10-13 m/s for 10 s and more) the outer loop holds altitude by pitching up, 20-45 deg on
# full thrust, and trades the airspeed away until the aircraft stalls.  So the climb the
# outer loop is asked for shrinks as the airspeed falls short of its command: below
# SPEED_DEFICIT_MPS short, the altitude error it sees is at most CLIMB_ERROR_M, scaled down
# to nothing at SPEED_FLOOR_STALLS times the stall speed (it then holds the attitude of the
# steady turn and lets the altitude go until the airspeed is back).  Even at full airspeed
# the climb error seen is at most CLIMB_ERROR_M, so that 100 m lost in a downdraft is
# climbed back at the pace of a 10 m error, not with a 60 deg pull-up.  A descent is never
# limited: it gains airspeed.
SPEED_DEFICIT_MPS = 3.0
SPEED_FLOOR_STALLS = 1.4
CLIMB_ERROR_M = 10.0


@kernel(inline=True)
def outer_inputs(link, y, r):
    """The outer loop's (x, r, d, w): the attitude and altitude, their commands, the steady
    turn's [v w p q r] as the disturbance, and the measured u it is scheduled on (views of
    y and r, which the laws only read); the altitude command gives way to airspeed (above)."""
    ref = r[:OUTER_FF]
    slow = r[AIRSPEED] - SPEED_DEFICIT_MPS
    climb = r[_H_CMD] - y[_H]
    if climb > CLIMB_ERROR_M or y[_V] < slow and climb > 0.0:
        share = (y[_V] - link.floor_mps) / (slow - link.floor_mps)
        allowed = CLIMB_ERROR_M * min(max(share, 0.0), 1.0)
        if climb > allowed:
            for i in range(OUTER_FF):
                link.r_out[i] = r[i]
            link.r_out[_H_CMD] = y[_H] + allowed
            ref = link.r_out
    return y[_PHI:_H + 1], ref, r[OUTER_FF:INNER_FF], y[_U:_U + 1]


@kernel(inline=True)
def inner_inputs(link, y, r, du_outer):
    """The inner loop's (x, r, d, w): r_in = [V_cmd cos(alpha) cos(beta), the outer loop's
    v w p q r] and d_in = [gravity (7.25); u_ref]."""
    r_in, d_in = link.r_in, link.d_in
    r_in[0] = r[AIRSPEED] * math.cos(y[_ALPHA]) * math.cos(y[_BETA])
    for i in range(INNER_FF - OUTER_FF):
        r_in[1 + i] = r[OUTER_FF + i] + du_outer[i]
    eom.gravity_body_into(d_in, link.g_mps2, y[_PHI], y[_THETA])
    for i in range(AIRSPEED - INNER_FF):
        d_in[6 + i] = r[INNER_FF + i]
    return y[_U:_R + 1], r_in, d_in, link.none


@kernel(inline=True)
def output(link, y, r, du_inner):
    """[da de dr thrust_n] = the steady turn's inputs + the inner loop's deviation."""
    for i in range(link.u.size):
        link.u[i] = r[INNER_FF + i] + du_inner[i]
    return link.u


def autopilot(kind: str, params: TacticalUAV, rho_kgpm3: float, dt_s: float, *,
              update_every: int = 1, weights: Weights = Weights(),
              compiled: bool = True) -> Cascade:
    """The dual-loop autopilot with ``kind`` in both loops: "sdre", "fpre", or "lqr", the SDRE
    law whose gains are solved at the first step (the trim of the initial condition) and
    held for the whole flight: the baseline that shows what re-solving buys."""
    if kind == "lqr":
        kind, update_every = "sdre", LQR_HOLD_STEPS
    outer = Tracking(outer_model(), kind, np.diag(weights.R1_out), np.diag(weights.R2_out),
                     dt=dt_s, update_every=update_every)
    inner = Tracking(inner_model(params, rho_kgpm3), kind, np.diag(weights.R1_in),
                     np.diag(weights.R2_in), dt=dt_s, update_every=update_every)
    link = Link(link_state(params), outer_inputs, inner_inputs, output, INNER_REFERENCE_NAMES)
    return Cascade(outer, inner, link, compiled=compiled)


def reference_table(params: TacticalUAV, rho_kgpm3: float, phi_rad, psi_rad, h_m,
                    airspeed_mps: float) -> np.ndarray:
    """The autopilot's reference (:data:`REFERENCE_NAMES`) for level flight along the bank,
    heading and altitude commands given per step: theta and the feed-forward of both loops
    from the steady level turn at each bank (:func:`level_turn_trim`), tan(theta) =
    tan(alpha) cos(phi)."""
    phi = np.asarray(phi_rad, dtype=float)
    banks, where = np.unique(phi, return_inverse=True)  # a roll-in has few distinct banks
    trims = [None] * banks.size
    guess = None
    for i in np.argsort(np.abs(banks)):  # from level flight outwards, each warm-starting the next
        trims[i] = level_turn_trim(params, airspeed_mps, banks[i], rho_kgpm3, guess)
        guess = [trims[i].alpha_rad, trims[i].controls[1], trims[i].controls[3]]
    table = np.empty((phi.size, len(REFERENCE_NAMES)))
    table[:, 0] = phi
    table[:, 1] = np.array([tr.theta_rad for tr in trims])[where]
    table[:, 2] = psi_rad
    table[:, 3] = h_m
    table[:, OUTER_FF:INNER_FF] = np.array([tr.x_in[1:] for tr in trims])[where]
    table[:, INNER_FF:AIRSPEED] = np.array([tr.controls for tr in trims])[where]
    table[:, AIRSPEED] = airspeed_mps
    return table
