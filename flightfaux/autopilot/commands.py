"""Command generator: consistent phi, theta, psi, h commands for a level coordinated turn.

The aircraft flies straight and level until ``start_s``, then rolls smoothly
into a turn of radius R at airspeed V (tan(phi) = V^2 / (g R), psidot = g tan(phi) / V,
= V / R once the bank is reached) and holds altitude.  The heading command
integrates psidot through the roll-in, so every command is consistent with the
kinematics (7.7)-(7.10) at every instant.  theta is the pitch of level flight at
that bank: tan(theta) = tan(alpha) cos(phi) (zero sideslip, hdot = 0 in (7.10)),
with alpha, elevator and thrust from the force and pitching-moment balance of
(7.1)-(7.5) in the steady turn (:func:`level_turn_trim`).

Commands are tabulated once per flight at the control rate (no work in the loop).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flightfaux.models.tactical_uav import eom
from flightfaux.models.tactical_uav.parameters import TacticalUAV, isa_density_kgpm3

ROLL_RATE_CMD_RADPS = math.radians(15.0)  # a gentle roll-in, well inside the aileron's authority


@dataclass(frozen=True)
class TurnTrim:
    """The steady level coordinated turn at one bank: state, rates and controls of (7.1)-(7.10)."""

    alpha_rad: float
    theta_rad: float
    x_in: np.ndarray      # [u v w p q r] with v = 0 (zero sideslip)
    controls: np.ndarray  # [da de dr thrust_n]; da = dr = 0, the small lateral trim left to feedback


def level_turn_trim(params: TacticalUAV, airspeed_mps: float, phi_rad: float,
                    rho_kgpm3: float, guess=None) -> TurnTrim:
    """Solve udot = wdot = qdot = 0 of (7.1)-(7.5) for (alpha, de, thrust) in a level turn at bank phi.

    The turn rate is psidot = g tan(phi) / V; with zero sideslip and hdot = 0,
    tan(theta) = tan(alpha) cos(phi) and the body rates follow from (7.7)-(7.9).
    """
    from scipy.optimize import fsolve

    P = params
    V = airspeed_mps
    psidot = P.g_mps2 * math.tan(phi_rad) / V

    def state(alpha):
        theta = math.atan(math.tan(alpha) * math.cos(phi_rad))
        st, ct = math.sin(theta), math.cos(theta)
        rates = psidot * np.array([-st, math.sin(phi_rad) * ct, math.cos(phi_rad) * ct])
        return theta, np.concatenate([[V * math.cos(alpha), 0.0, V * math.sin(alpha)], rates])

    def residual(z):
        alpha, de, thrust = z
        theta, x_in = state(alpha)
        g = eom.gravity_body_mps2(P.g_mps2, phi_rad, theta)
        xdot = eom.dynamics(P, x_in, [0.0, de, 0.0, thrust], rho_kgpm3, g, alphadot_rps=0.0)
        return [xdot[0], xdot[2], xdot[4]]

    if guess is None:  # level flight's lift and pitch balance, small angles
        qbar_S = 0.5 * rho_kgpm3 * V * V * P.wing_area_m2
        alpha0 = (P.mass_kg * P.g_mps2 / math.cos(phi_rad) / qbar_S - P.CL0) / P.CL_alpha
        guess = [alpha0, -(P.Cm0 + P.Cm_alpha * alpha0) / P.Cm_de, 0.1 * P.thrust_max_n]
    z, info, ok, msg = fsolve(residual, guess, full_output=True, xtol=1e-12)
    # fsolve may stop short of xtol at the rounding floor; the residual is what counts.
    if not np.max(np.abs(info["fvec"])) < 1e-8:
        raise ValueError(f"no level-turn trim at {V} m/s and {math.degrees(phi_rad):.0f} deg bank: "
                         f"{msg}")
    alpha, de, thrust = z
    theta, x_in = state(alpha)
    return TurnTrim(alpha, theta, x_in, np.array([0.0, de, 0.0, thrust]))


@dataclass(frozen=True)
class CommandTable:
    """Commands and their steady-turn feed-forward at each control step.

    r_out = [phi theta psi h]; u_out_ref = [v w p q r] and u_in_ref = [da de dr T]
    are the steady turn's values at the commanded bank (the trim the tracking laws
    deviate from, see :mod:`flightfaux.autopilot.dual_loop`).
    """

    t_s: np.ndarray
    r_out: np.ndarray          # (N, 4)
    u_out_ref: np.ndarray      # (N, 5)
    u_in_ref: np.ndarray       # (N, 4)
    airspeed_mps: np.ndarray   # (N,)
    turn_start_s: float
    bank_rad: float

    def __len__(self) -> int:
        return self.t_s.size


def coordinated_turn(params: TacticalUAV, *, steps: int, dt_s: float, airspeed_mps: float,
                     altitude_m: float, heading_rad: float, radius_m: float | None,
                     direction: str = "right", start_s: float = 10.0) -> CommandTable:
    """Tabulate the commands of a level turn (``radius_m=None``: straight and level)."""
    t = np.arange(steps) * dt_s
    rho = isa_density_kgpm3(altitude_m)
    sign = 1.0 if direction == "right" else -1.0
    bank = 0.0 if radius_m is None else sign * math.atan(airspeed_mps ** 2 /
                                                         (params.g_mps2 * radius_m))
    roll_in_s = max(2.0, abs(bank) / ROLL_RATE_CMD_RADPS)
    tau = np.clip((t - start_s) / roll_in_s, 0.0, 1.0)
    phi = bank * 0.5 * (1.0 - np.cos(np.pi * tau))
    psidot = params.g_mps2 * np.tan(phi) / airspeed_mps
    psi = heading_rad + np.concatenate([[0.0], np.cumsum(0.5 * (psidot[1:] + psidot[:-1]) * dt_s)])
    banks, where = np.unique(phi, return_inverse=True)  # the roll-in has few distinct banks
    trims = [None] * banks.size
    guess = None
    for i in np.argsort(np.abs(banks)):  # from level flight outwards, each warm-starting the next
        trims[i] = level_turn_trim(params, airspeed_mps, banks[i], rho, guess)
        guess = [trims[i].alpha_rad, trims[i].controls[1], trims[i].controls[3]]
    theta = np.array([tr.theta_rad for tr in trims])[where]
    u_out_ref = np.array([tr.x_in[1:] for tr in trims])[where]
    u_in_ref = np.array([tr.controls for tr in trims])[where]
    r_out = np.column_stack([phi, theta, psi, np.full(steps, altitude_m)])
    return CommandTable(t, r_out, u_out_ref, u_in_ref, np.full(steps, airspeed_mps), start_s, bank)
