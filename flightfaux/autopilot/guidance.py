"""Path following for missions: legs flown over the ground by vector-field guidance, turned into
the dual-loop autopilot's reference at each control step.

The guidance is the vector-field path following of Nelson, Beard, McLain and Barber,
"Vector field path following for miniature air vehicles", IEEE Trans. Robotics 23(3),
2007.  Over a straight line of course chi_q, with e the cross-track error (positive to
the right of the line), the desired course is

    chi_d = chi_q - chi_inf (2/pi) atan(k_line e)                      (Nelson eq. 2)

and around a circle of centre c and radius R flown in direction lam (+1 clockwise seen
from above, a right turn), with d the distance from c and gamma the bearing from c,

    chi_d = gamma + lam (pi/2 + atan(k_orbit (d - R) / R))               (Nelson eq. 13)

Both fields are written in the ground frame and fed the ground velocity, so they hold
the path over the ground in wind.  What the thesis's outer loop tracks is heading and
bank, so the course is turned into them:

- heading, from the wind triangle with the wind low-pass filtered (a crab angle):
  psi_d = chi_d - asin(W_cross / V);
- bank, for the course rate the field asks along the aircraft's motion: a coordinated
  turn at heading rate psidot has tan(phi) = V psidot / g, and in steady wind
  psidot = chidot V_g / (V cos(chi - psi)) (differentiate v_g = V [cos psi, sin psi] + W);
- pitch and the feed-forward of both loops from the steady level turn at that bank and
  airspeed (:func:`dual_loop.reference_table`'s trims, tabulated on a grid of banks and
  airspeeds and interpolated), pitch raised by the flight-path angle of the commanded
  climb and thrust by its weight component.

Altitude and airspeed move to each leg's targets at bounded rates: the climb rate of
the leg (its vertical speed reached at CLIMB_ACCEL_MPS2) and AIRSPEED_RATE_MPS2.

A leg's geometry is fixed when it starts, from where the aircraft is and the course
the previous leg ended on (the exit course): a straight leg is the line from there
along that course, a turn the circle tangent to it, a waypoint leg the line from the
previous waypoint (or from where the leg starts) to its point; an orbit's circle is
given.  After the last leg ends, a line along its exit course is held to the end.

Every step is one compiled call (:func:`refer`), idempotent in k: a step the loop takes
again (a Riccati solution it had to find in Python) gets the same reference.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from flightfaux.autopilot import dual_loop
from flightfaux.autopilot.dual_loop import AIRSPEED, OUTER_FF, REFERENCE_NAMES
from flightfaux.jit import kernel
from flightfaux.models.tactical_uav.parameters import TacticalUAV
from flightfaux.models.tactical_uav.state import StateIndex

# Leg kinds, as the leg table codes them.
STRAIGHT, TURN, ORBIT, WAYPOINT = range(4)
LEG_KINDS = {"straight": STRAIGHT, "turn": TURN, "orbit": ORBIT, "waypoint": WAYPOINT}
# The columns of the leg table (one row a leg); NaN targets keep the last, inf ends never.
(L_KIND, L_AIRSPEED, L_ALTITUDE, L_CLIMB, L_DURATION, L_RADIUS, L_LAM, L_ANGLE, L_NORTH, L_EAST,
 L_ACCEPT) = range(11)
LEG_COLUMNS = 11

# What the guidance adds to the autopilot's reference, for the telemetry: the active leg
# (the number of legs once the mission is over), the signed path error (cross-track for
# lines, d - R for circles), whether the path is captured, the course commanded and flown,
# the waypoints reached so far, and the plan (0: the scenario's mission; each command that
# gives a new one counts up).
GUIDANCE_NAMES = ("leg", "path_error_m", "path_captured", "course_cmd_rad", "course_rad",
                  "waypoints_reached", "plan")
NAMES = REFERENCE_NAMES + GUIDANCE_NAMES
_LEG, _PATH_ERROR, _CAPTURED, _COURSE_CMD, _COURSE, _REACHED, _PLAN = range(len(REFERENCE_NAMES),
                                                                            len(NAMES))

# Gains of the fields: at 40 m/s a line is approached at 60 deg from far away and
# converges with a time constant of 1 / (V chi_inf (2/pi) k_line) = 2.5 s once near.
CHI_INF_RAD = math.radians(60.0)
K_LINE_PER_M = 0.015
K_ORBIT = 3.0
TURN_BANK_RAD = math.radians(40.0)  # a corner's arc is planned at this bank: room to correct
MAX_FILLET_TURN_RAD = math.radians(150.0)  # sharper corners: no arc, the field turns
CAPTURE_LINE_M = 200.0          # a line is captured after its first 200 m ...
CAPTURE_TURN_RAD = math.pi      # ... a circle after half a turn (or half a shorter turn)
WIND_FILTER_S = 5.0             # the wind the crab angle is taken from, low-passed
AIRSPEED_RATE_MPS2 = 0.5
CLIMB_ACCEL_MPS2 = 0.5
CLIMB_GAIN_PER_S = 0.2          # the vertical speed asked: this times the altitude to go,
MAX_CRAB = 0.9                  # at most the climb rate; sin of the largest crab angle
# The course error closes a loop of the guidance's own on the bank: the outer loop tracks
# the heading with a lag in a steady turn (5-15 deg at 40 m/s), which the field alone
# would answer with a path error.
K_COURSE_PER_S = 0.3
MAX_COURSE_RATE_RADPS = 0.2     # the most the course error adds to the rate
# The most bank the guidance commands: the aircraft's 60 deg limit less a margin for the
# loops' overshoot in a roll (a step to 60 deg reached 70 deg).
BANK_LIMIT_RAD = math.radians(50.0)
# The integral of the path error turns the course further towards the path: without it a
# steady turn leaves the error at which the field's correction equals the heading loop's
# lag (about 13 m on a 250 m orbit).  Near the path only, and bounded (no wind-up).
K_INTEGRAL_PER_MS = 0.001
INTEGRAL_NEAR_M = 30.0
INTEGRAL_MAX_RAD = math.radians(20.0)

# The guidance's own state (one float array).
(G_K, G_LEG, G_T0, G_LINE, G_A0, G_A1, G_A2, G_LAM, G_LEN, G_TRAVEL, G_GAMMA, G_EXIT,
 G_H, G_HDOT, G_V, G_WN, G_WE, G_ALT_TARGET, G_V_TARGET, G_CLIMB, G_INT,
 G_REACHED, G_FILLET_R, G_FILLET_EXIT, G_CAPTURE, G_NLEGS, G_PLAN, G_RESTART,
 G_FIRST) = range(29)
STATE_SIZE = 29
MAX_LEGS = 256  # the most legs a plan may have (a ground station's mission included)
ENDED, REACHED, MISSED = 1, 2, 3  # how a leg ends

_N, _E, _H = StateIndex.north_m, StateIndex.east_m, StateIndex.h_m
_U, _V, _W = StateIndex.u, StateIndex.v, StateIndex.w
_PHI, _THETA, _PSI = StateIndex.phi, StateIndex.theta, StateIndex.psi
_WIND_N, _WIND_E = StateIndex.wind_north_mps, StateIndex.wind_east_mps


class GuidanceState(NamedTuple):
    legs: np.ndarray         # (MAX_LEGS, LEG_COLUMNS): the plan flown, its first G_NLEGS rows
    mission: np.ndarray      # (legs, LEG_COLUMNS): the scenario's own, flown from step 0
    g: np.ndarray            # the guidance's state, G_*
    path: np.ndarray         # (MAX_LEGS + 1, 7): each leg's path as flown so far (planned_paths)
    r: np.ndarray            # this step's reference, NAMES
    trims: np.ndarray        # (airspeeds, banks, 10): theta, v w p q r, da de dr thrust_n
    airspeeds: np.ndarray    # the trims' airspeed grid, ascending
    banks: np.ndarray        # [first, step] of the uniform bank grid, rad
    start: np.ndarray        # [heading_rad, altitude_m, airspeed_mps] of the flight's start
    g_mps2: float
    mass_kg: float
    max_bank_rad: float
    dt_s: float
    disturbance: np.ndarray  # the measured disturbance: none


@kernel(inline=True)
def wrap(angle):
    """The angle in [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@kernel(inline=True)
def _count(s):
    """The number of legs of the plan flown."""
    return int(s.g[G_NLEGS])


@kernel(inline=True)
def _waypoint_line(s, i, n, e):
    """Waypoint leg i's line: from the last waypoint, or from (n, e) if it was not one or the
    plan starts at this leg."""
    g, legs = s.g, s.legs
    n0, e0 = n, e
    if i > int(g[G_FIRST]) and legs[i - 1, L_KIND] == WAYPOINT:
        n0, e0 = legs[i - 1, L_NORTH], legs[i - 1, L_EAST]
    dn, de = legs[i, L_NORTH] - n0, legs[i, L_EAST] - e0
    g[G_LINE], g[G_A0], g[G_A1], g[G_A2] = 1.0, n0, e0, math.atan2(de, dn)
    g[G_LEN] = math.hypot(dn, de)
    g[G_EXIT] = g[G_A2]
    # Captured 200 m after the aircraft joins the line (where a fillet hands it over).
    g[G_CAPTURE] = max(0.0, (n - n0) * math.cos(g[G_A2]) + (e - e0) * math.sin(g[G_A2]))
    g[G_CAPTURE] += CAPTURE_LINE_M


@kernel(inline=True)
def _set_circle(s, centre_n, centre_e, radius, lam, n, e):
    g = s.g
    g[G_LINE], g[G_A0], g[G_A1], g[G_A2], g[G_LAM] = 0.0, centre_n, centre_e, radius, lam
    g[G_GAMMA] = math.atan2(e - centre_e, n - centre_n)


@kernel(inline=True)
def _begin_leg(s, i, k, y):
    """Fix leg i's geometry from where the aircraft is and the exit course of the last leg;
    a waypoint reached by its turn's lead hands the next leg a fillet to begin with."""
    g, legs = s.g, s.legs
    n, e = y[_N], y[_E]
    g[G_LEG], g[G_T0], g[G_TRAVEL], g[G_INT] = i, k * s.dt_s, 0.0, 0.0
    s.path[i, 5:] = 0.0
    course = g[G_EXIT]
    kind = legs[i, L_KIND] if i < _count(s) else STRAIGHT
    if kind == STRAIGHT:
        g[G_LINE], g[G_A0], g[G_A1], g[G_A2], g[G_LEN] = 1.0, n, e, course, math.inf
        g[G_CAPTURE] = CAPTURE_LINE_M
    elif kind == WAYPOINT:
        _waypoint_line(s, i, n, e)
        radius = g[G_FILLET_R]
        if radius > 0.0:  # the arc tangent to the last line and this one, inside the corner
            turn = wrap(g[G_A2] - course)
            lam = 1.0 if turn > 0.0 else -1.0
            to_centre = course + lam * (0.5 * math.pi + 0.5 * abs(turn))
            reach = radius / math.cos(0.5 * turn)
            _set_circle(s, g[G_A0] + reach * math.cos(to_centre),
                        g[G_A1] + reach * math.sin(to_centre), radius, lam, n, e)
            g[G_FILLET_EXIT] = g[G_EXIT] - lam * 0.5 * math.pi
    else:
        lam, radius = legs[i, L_LAM], legs[i, L_RADIUS]
        if kind == TURN:  # the circle tangent to the course, on the turn's side
            _set_circle(s, n + radius * math.cos(course + lam * 0.5 * math.pi),
                        e + radius * math.sin(course + lam * 0.5 * math.pi), radius, lam, n, e)
            g[G_EXIT] = course + lam * legs[i, L_ANGLE]
        else:
            _set_circle(s, legs[i, L_NORTH], legs[i, L_EAST], radius, lam, n, e)
    g[G_FILLET_R] = 0.0
    if i < _count(s):
        if not math.isnan(legs[i, L_ALTITUDE]):
            g[G_ALT_TARGET] = legs[i, L_ALTITUDE]
        if not math.isnan(legs[i, L_AIRSPEED]):
            g[G_V_TARGET] = legs[i, L_AIRSPEED]
        g[G_CLIMB] = legs[i, L_CLIMB]


@kernel(inline=True)
def _fillet_lead_m(s, i):
    """How far before waypoint i the turn onto the next line begins, R tan(dchi / 2) for its
    course change dchi; the radius R (kept for the next leg's arc) is that of a
    TURN_BANK_RAD turn at the highest ground speed the wind allows, less where the lines
    are too short for it (the lead at most half of either).  0 when no waypoint follows or
    the corner is too sharp for an arc (the field then turns)."""
    g, legs = s.g, s.legs
    g[G_FILLET_R] = 0.0
    if i + 1 >= _count(s) or legs[i + 1, L_KIND] != WAYPOINT:
        return 0.0
    dn, de = legs[i + 1, L_NORTH] - legs[i, L_NORTH], legs[i + 1, L_EAST] - legs[i, L_EAST]
    half = 0.5 * abs(wrap(math.atan2(de, dn) - g[G_A2]))
    if half > 0.5 * MAX_FILLET_TURN_RAD or half < 1e-3:
        return 0.0
    ground = g[G_V] + math.hypot(g[G_WN], g[G_WE])
    radius = ground * ground / (s.g_mps2 * math.tan(TURN_BANK_RAD))
    radius = min(radius, 0.5 * min(math.hypot(dn, de), g[G_LEN]) / math.tan(half))
    g[G_FILLET_R] = radius
    return radius * math.tan(half)


@kernel(inline=True)
def _leg_over(s, k, y):
    """0 while the active leg goes on; else how it ended: ENDED, or for a waypoint REACHED
    (within acceptance_m, or where its fillet begins) or MISSED (passed).  A finished
    mission goes on."""
    g, legs = s.g, s.legs
    i = int(g[G_LEG])
    if i >= _count(s):
        return 0
    kind = legs[i, L_KIND]
    if kind == WAYPOINT:
        if g[G_LINE] == 0.0:  # on the fillet into this leg: the line comes after it
            if g[G_LAM] * wrap(g[G_GAMMA] - g[G_FILLET_EXIT]) >= 0.0:
                _waypoint_line(s, i, y[_N], y[_E])
            return 0
        dn, de = legs[i, L_NORTH] - y[_N], legs[i, L_EAST] - y[_E]
        if math.hypot(dn, de) <= max(legs[i, L_ACCEPT], _fillet_lead_m(s, i)):
            return REACHED
        g[G_FILLET_R] = 0.0
        along = (y[_N] - g[G_A0]) * math.cos(g[G_A2]) + (y[_E] - g[G_A1]) * math.sin(g[G_A2])
        return MISSED if along >= g[G_LEN] else 0
    if k * s.dt_s - g[G_T0] >= legs[i, L_DURATION]:
        return ENDED
    return ENDED if kind != STRAIGHT and g[G_TRAVEL] >= legs[i, L_ANGLE] else 0


@kernel(inline=True)
def _integral(g, err, dt):
    """The course offset of the path error's integral (see K_INTEGRAL_PER_MS)."""
    if abs(err) < INTEGRAL_NEAR_M:
        g[G_INT] += err * dt
    offset = K_INTEGRAL_PER_MS * g[G_INT]
    if abs(offset) > INTEGRAL_MAX_RAD:
        offset = math.copysign(INTEGRAL_MAX_RAD, offset)
        g[G_INT] = offset / K_INTEGRAL_PER_MS
    return offset


@kernel(inline=True)
def _trim_row(s, airspeed_mps, bank_rad, out):
    """The steady level turn's [theta, v w p q r, da de dr thrust_n] at this airspeed and bank,
    bilinear in the trim grid (clamped to it)."""
    nb = s.trims.shape[1]
    x = (bank_rad - s.banks[0]) / s.banks[1]
    x = min(max(x, 0.0), nb - 1.0)
    ib = min(int(x), nb - 2)
    fb = x - ib
    V = s.airspeeds
    iv, fv = 0, 0.0
    if V.size > 1:
        while iv < V.size - 2 and airspeed_mps > V[iv + 1]:
            iv += 1
        fv = min(max((airspeed_mps - V[iv]) / (V[iv + 1] - V[iv]), 0.0), 1.0)
    jv = min(iv + 1, V.size - 1)
    T = s.trims
    for c in range(out.size):
        lo = (1.0 - fb) * T[iv, ib, c] + fb * T[iv, ib + 1, c]
        hi = (1.0 - fb) * T[jv, ib, c] + fb * T[jv, ib + 1, c]
        out[c] = (1.0 - fv) * lo + fv * hi


@kernel(inline=True)
def refer(s, k, t, y):
    """The autopilot's reference of step k from the measurement y (see the module docstring),
    and the (empty) measured disturbance."""
    g, r, dt = s.g, s.r, s.dt_s
    if k == g[G_K] and k > 0:  # the step taken again: the same reference
        return r, s.disturbance
    if k == 0:  # a (re)start: the flight's initial condition
        g[G_EXIT], g[G_H], g[G_HDOT], g[G_V] = s.start[0], s.start[1], 0.0, s.start[2]
        g[G_REACHED], g[G_PLAN], g[G_RESTART] = 0.0, 0.0, 0.0
        g[G_NLEGS] = s.mission.shape[0]
        s.legs[:s.mission.shape[0]] = s.mission
        s.path[:, :] = math.nan
        g[G_FIRST] = 0.0
        g[G_ALT_TARGET], g[G_V_TARGET], g[G_WN], g[G_WE] = s.start[1], s.start[2], y[_WIND_N], y[_WIND_E]
        _begin_leg(s, 0, k, y)
    g[G_K] = k
    # The ground velocity: the body's velocity through the air, turned to north-east, plus wind.
    sph, cph = math.sin(y[_PHI]), math.cos(y[_PHI])
    sth, cth = math.sin(y[_THETA]), math.cos(y[_THETA])
    sps, cps = math.sin(y[_PSI]), math.cos(y[_PSI])
    u, v, w = y[_U], y[_V], y[_W]
    vn = (cth * cps * u + (sph * sth * cps - cph * sps) * v + (cph * sth * cps + sph * sps) * w
          + y[_WIND_N])
    ve = (cth * sps * u + (sph * sth * sps + cph * cps) * v + (cph * sth * sps - sph * cps) * w
          + y[_WIND_E])
    a = dt / WIND_FILTER_S
    g[G_WN] += a * (y[_WIND_N] - g[G_WN])
    g[G_WE] += a * (y[_WIND_E] - g[G_WE])
    if g[G_RESTART] == 1.0:  # a new plan (a ground station's command), from where it is now
        g[G_RESTART], g[G_EXIT] = 0.0, math.atan2(ve, vn)
        s.path[:, :] = math.nan
        _begin_leg(s, int(g[G_FIRST]), k, y)
    # Travel around a circle, then the end of the leg.
    if g[G_LINE] == 0.0:
        gamma = math.atan2(y[_E] - g[G_A1], y[_N] - g[G_A0])
        g[G_TRAVEL] += g[G_LAM] * wrap(gamma - g[G_GAMMA])
        g[G_GAMMA] = gamma
    ended = _leg_over(s, k, y)
    if ended:
        g[G_REACHED] += ended == REACHED
        if g[G_LINE] == 0.0 and s.legs[int(g[G_LEG]), L_KIND] == ORBIT:
            g[G_EXIT] = g[G_GAMMA] + g[G_LAM] * 0.5 * math.pi
        _begin_leg(s, int(g[G_LEG]) + 1, k, y)
    # The desired course and its rate along the motion.
    i = int(g[G_LEG])
    if g[G_LINE] == 1.0:
        cq, sq = math.cos(g[G_A2]), math.sin(g[G_A2])
        dn, de = y[_N] - g[G_A0], y[_E] - g[G_A1]
        err = -dn * sq + de * cq
        along = dn * cq + de * sq
        ke = K_LINE_PER_M * err
        chi_d = g[G_A2] - CHI_INF_RAD * (2.0 / math.pi) * math.atan(ke) - _integral(g, err, dt)
        chidot = -CHI_INF_RAD * (2.0 / math.pi) * K_LINE_PER_M / (1.0 + ke * ke) * (-vn * sq + ve * cq)
        captured = along >= g[G_CAPTURE]
        path = s.path[i]
        path[0], path[1], path[2], path[3], path[4] = 1.0, g[G_A0], g[G_A1], g[G_A2], 0.0
        path[6] = max(path[6], along, g[G_LEN] if g[G_LEN] < math.inf else 0.0)
    else:
        R, lam = g[G_A2], g[G_LAM]
        dn, de = y[_N] - g[G_A0], y[_E] - g[G_A1]
        d = max(math.hypot(dn, de), 1e-6)
        err = d - R
        ke = K_ORBIT * err / R
        chi_d = g[G_GAMMA] + lam * (0.5 * math.pi + math.atan(ke) + _integral(g, err, dt))
        ddot = (dn * vn + de * ve) / d
        gammadot = (dn * ve - de * vn) / (d * d)
        chidot = gammadot + lam * K_ORBIT / R / (1.0 + ke * ke) * ddot
        half = min(CAPTURE_TURN_RAD, 0.5 * s.legs[i, L_ANGLE]) if i < _count(s) else CAPTURE_TURN_RAD
        captured = g[G_TRAVEL] >= half
        if i >= _count(s) or s.legs[i, L_KIND] != WAYPOINT:  # a fillet is not drawn
            path = s.path[i]
            path[0], path[1], path[2], path[3], path[4] = 0.0, g[G_A0], g[G_A1], R, lam
            path[5], path[6] = g[G_GAMMA] - lam * g[G_TRAVEL], g[G_TRAVEL]
    # Airspeed and altitude towards the leg's targets at bounded rates.
    step_v = AIRSPEED_RATE_MPS2 * dt
    g[G_V] += min(max(g[G_V_TARGET] - g[G_V], -step_v), step_v)
    V = g[G_V]
    climb = g[G_CLIMB]
    hdot_want = min(max(CLIMB_GAIN_PER_S * (g[G_ALT_TARGET] - g[G_H]), -climb), climb)
    step_h = CLIMB_ACCEL_MPS2 * dt
    g[G_HDOT] += min(max(hdot_want - g[G_HDOT], -step_h), step_h)
    g[G_H] += g[G_HDOT] * dt
    # Heading from the wind triangle, bank from the course rate.
    cc, sc = math.cos(chi_d), math.sin(chi_d)
    cross = min(max((-g[G_WN] * sc + g[G_WE] * cc) / V, -MAX_CRAB), MAX_CRAB)
    crab = math.asin(cross)
    ground_mps = V * math.cos(crab) + g[G_WN] * cc + g[G_WE] * sc
    chi = math.atan2(ve, vn)
    extra = min(max(K_COURSE_PER_S * wrap(chi_d - chi), -MAX_COURSE_RATE_RADPS),
                MAX_COURSE_RATE_RADPS)
    bank = math.atan((chidot + extra) * ground_mps / (s.g_mps2 * math.cos(crab)))
    bank = min(max(bank, -s.max_bank_rad), s.max_bank_rad)
    psi_d = chi_d - crab
    gamma_rad = math.asin(min(max(g[G_HDOT] / V, -0.5), 0.5))
    # The reference: [phi theta psi h | v w p q r | da de dr thrust | V | guidance].
    ff = r[OUTER_FF - 1:AIRSPEED]  # theta's slot, then the feed-forward
    _trim_row(s, V, bank, ff)      # writes theta into r[3] first: h is set after
    r[0] = bank
    r[1] = ff[0] + gamma_rad
    r[2] = y[_PSI] + wrap(psi_d - y[_PSI])  # the plant's psi is unwrapped: stay beside it
    r[3] = g[G_H]
    r[AIRSPEED - 1] += s.mass_kg * s.g_mps2 * math.sin(gamma_rad)
    r[AIRSPEED] = V
    r[_LEG], r[_PATH_ERROR], r[_CAPTURED] = i, err, 1.0 if captured else 0.0
    r[_COURSE_CMD], r[_COURSE], r[_REACHED], r[_PLAN] = wrap(chi_d), chi, g[G_REACHED], g[G_PLAN]
    return r, s.disturbance


BANK_GRID_STEP_RAD = math.radians(2.0)


def trim_grid(params: TacticalUAV, rho_kgpm3: float, airspeeds_mps, max_bank_rad: float):
    """The steady level turns the guidance interpolates: (airspeeds, banks, trims) with trims
    [theta, v w p q r, da de dr thrust_n] at each airspeed and bank of a uniform grid."""
    half = math.ceil(max_bank_rad / BANK_GRID_STEP_RAD)
    banks = np.arange(-half, half + 1) * BANK_GRID_STEP_RAD
    airspeeds = np.unique(np.asarray(airspeeds_mps, dtype=float))
    trims = np.empty((airspeeds.size, banks.size, 1 + AIRSPEED - OUTER_FF))
    for j, V in enumerate(airspeeds):
        table = dual_loop.reference_table(params, rho_kgpm3, banks, np.zeros(banks.size),
                                          np.zeros(banks.size), V)
        trims[j] = table[:, OUTER_FF - 1:AIRSPEED]
        trims[j, :, 0] = table[:, 1]  # theta, in the slot of h
    return airspeeds, np.array([banks[0], BANK_GRID_STEP_RAD]), trims


class MissionReference:
    """The reference of a mission: legs (rows of :data:`LEG_COLUMNS`) flown by the guidance
    from the flight's start (heading, altitude, airspeed), for the one loop.

    ``airspeeds_mps``: airspeeds beyond the legs' own that the trim table must cover (those
    a ground station may command).  Between steps (the loop's block boundaries) a new plan
    replaces the one flown (:meth:`fly`) and targets change (:meth:`set_targets`); step 0
    flies the scenario's mission again.
    """

    names = NAMES

    def __init__(self, legs: np.ndarray, params: TacticalUAV, rho_kgpm3: float, dt_s: float, *,
                 heading_rad: float, altitude_m: float, airspeed_mps: float, airspeeds_mps=()):
        legs = np.ascontiguousarray(legs, dtype=float).reshape(-1, LEG_COLUMNS)
        if legs.shape[0] > MAX_LEGS:
            raise ValueError(f"MissionReference: at most {MAX_LEGS} legs, got {legs.shape[0]}")
        speeds = [airspeed_mps, *legs[~np.isnan(legs[:, L_AIRSPEED]), L_AIRSPEED], *airspeeds_mps]
        airspeeds, banks, trims = trim_grid(params, rho_kgpm3, speeds, BANK_LIMIT_RAD)
        g = np.zeros(STATE_SIZE)
        g[G_K] = -1.0
        plan = np.full((MAX_LEGS, LEG_COLUMNS), np.nan)
        path = np.full((MAX_LEGS + 1, 7), np.nan)
        self._paths = None  # the scenario's mission's paths, kept when a command replaces it
        self.state = GuidanceState(plan, legs, g, path, np.zeros(len(NAMES)), trims, airspeeds,
                                   banks,
                                   np.array([heading_rad, altitude_m, airspeed_mps]),
                                   params.g_mps2, params.mass_kg, BANK_LIMIT_RAD, float(dt_s),
                                   np.zeros(0))

    def __call__(self, k, t, y):
        return refer(self.state, k, t, y)

    def fly(self, legs, first: int = 0) -> None:
        """Fly the plan ``legs`` (rows of :data:`LEG_COLUMNS`) from its leg ``first``, from the
        next step on and from where the aircraft is then."""
        legs = np.asarray(legs, dtype=float).reshape(-1, LEG_COLUMNS)
        if not 0 < legs.shape[0] <= MAX_LEGS or not 0 <= first < legs.shape[0]:
            raise ValueError(f"a plan of 1-{MAX_LEGS} legs flown from one of them, got "
                             f"{legs.shape[0]} from {first}")
        s, g = self.state, self.state.g
        if g[G_PLAN] == 0.0:
            self._paths = self.planned_paths()
        s.legs[:legs.shape[0]] = legs
        g[G_NLEGS], g[G_FIRST], g[G_RESTART] = legs.shape[0], first, 1.0
        g[G_PLAN] += 1.0

    def set_targets(self, *, altitude_m: float = math.nan, airspeed_mps: float = math.nan) -> None:
        """Change the altitude or airspeed flown to (NaN: unchanged), from the next step on;
        a later leg's own target replaces it."""
        g = self.state.g
        if not math.isnan(altitude_m):
            g[G_ALT_TARGET] = altitude_m
        if not math.isnan(airspeed_mps):
            g[G_V_TARGET] = airspeed_mps

    @property
    def plan(self) -> int:
        """0 while the scenario's mission is flown; counts up with each new plan."""
        return int(self.state.g[G_PLAN])

    def mission_paths(self) -> list[dict | None]:
        """:meth:`planned_paths` of the scenario's mission (as it was when a command replaced it)."""
        paths = self._paths if self.plan > 0 else self.planned_paths()
        return paths[:self.state.mission.shape[0]]

    def planned_paths(self) -> list[dict | None]:
        """Each leg's path (then the line held after the mission) as the guidance set it,
        in metres north and east: a line from its origin along its course, as far as it
        was planned or flown; or an arc of a circle from its start bearing, as far as it
        was flown (angles in rad, direction +1 clockwise); None for a leg never begun."""
        out = []
        for kind, a0, a1, a2, lam, start, extent in self.state.path.tolist():
            if math.isnan(kind):
                out.append(None)
            elif kind == 1.0:
                out.append({"line": {"from_m": [a0, a1], "course_rad": a2, "length_m": extent}})
            else:
                out.append({"arc": {"centre_m": [a0, a1], "radius_m": a2, "direction": lam,
                                    "start_rad": math.remainder(start, 2 * math.pi),
                                    "angle_rad": extent}})
        return out

    def kernels(self):
        return refer, self.state
