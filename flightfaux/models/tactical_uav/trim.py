"""The steady level coordinated turn of the UAV: the trim of (7.1)-(7.10) at a bank angle.

In a level turn at airspeed V and bank phi the turn rate is psidot = g tan(phi) / V;
with zero sideslip and hdot = 0 in (7.10), tan(theta) = tan(alpha) cos(phi), and the
body rates follow from (7.7)-(7.9).  :func:`level_turn_trim` solves the force and
pitching-moment balance of (7.1)-(7.5) for alpha, elevator and thrust.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flightfaux.models.tactical_uav import eom
from flightfaux.models.tactical_uav.parameters import TacticalUAV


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

    V = airspeed_mps
    psidot = params.g_mps2 * math.tan(phi_rad) / V

    def state(alpha):
        theta = math.atan(math.tan(alpha) * math.cos(phi_rad))
        st, ct = math.sin(theta), math.cos(theta)
        rates = psidot * np.array([-st, math.sin(phi_rad) * ct, math.cos(phi_rad) * ct])
        return theta, np.concatenate([[V * math.cos(alpha), 0.0, V * math.sin(alpha)], rates])

    def residual(z):
        alpha, de, thrust = z
        theta, x_in = state(alpha)
        g = eom.gravity_body_mps2(params.g_mps2, phi_rad, theta)
        xdot = eom.dynamics(params, x_in, [0.0, de, 0.0, thrust], rho_kgpm3, g, alphadot_rps=0.0)
        return [xdot[0], xdot[2], xdot[4]]

    if guess is None:  # level flight's lift and pitch balance, small angles
        qbar_S = 0.5 * rho_kgpm3 * V * V * params.wing_area_m2
        lift_coefficient = params.mass_kg * params.g_mps2 / math.cos(phi_rad) / qbar_S
        alpha0 = (lift_coefficient - params.CL0) / params.CL_alpha
        guess = [alpha0, -(params.Cm0 + params.Cm_alpha * alpha0) / params.Cm_de,
                 0.1 * params.thrust_max_n]
    z, info, ok, msg = fsolve(residual, guess, full_output=True, xtol=1e-12)
    # fsolve may stop short of xtol at the rounding floor; the residual is what counts.
    if not np.max(np.abs(info["fvec"])) < 1e-8:
        raise ValueError(f"no level-turn trim at {V} m/s and {math.degrees(phi_rad):.0f} deg bank: "
                         f"{msg}")
    alpha, de, thrust = z
    theta, x_in = state(alpha)
    return TurnTrim(alpha, theta, x_in, np.array([0.0, de, 0.0, thrust]))
