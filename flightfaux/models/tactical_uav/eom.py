"""Rigid-body equations of motion of the UAV, (7.1)-(7.10), with the aerodynamics (7.11)-(7.14).

State x = [u v w p q r phi theta psi h] (body axes, SI, still air so the body
velocity is also the air-relative velocity), controls = [da de dr thrust_n]
(rad, rad, rad, N; sign convention in :mod:`flightfaux.models.tactical_uav.parameters`).

Choices, each the one JSBSim's model (aircraft/tactical_uav) makes too:

- alpha = atan2(w, u), beta = atan2(v, sqrt(u^2 + w^2)), V = |(u, v, w)|;
- the body forces are the *exact* rotation (7.11), X = -D cos(alpha) + L sin(alpha) + T,
  Z = -D sin(alpha) - L cos(alpha), Y = CY qbar S along body y; not the small-angle (7.12);
- the rotational equations are solved with the inertia constants c1..c9 of (7.24)
  (c8 with +Jxz^2) and the gyroscopic pitch terms c5 p r - c6 (p^2 - r^2);
- alphadot, which appears in CL and Cm, is an algebraic loop (it depends on udot,
  wdot, which depend on the lift).  The loop is linear and is solved in closed form
  by default; pass ``alphadot_rps`` to impose a value instead (the SDC model of
  (7.19)-(7.22) uses alphadot = q, JSBSim uses the previous step's value).
"""

from __future__ import annotations

import math

import numpy as np

from flightfaux.jit import kernel
from flightfaux.models.tactical_uav.parameters import TacticalUAV


def air_data(x_in, rho_kgpm3: float) -> tuple[float, float, float, float]:
    """(V, qbar, alpha, beta) of an air-relative body velocity x_in[:3]: m/s, Pa, rad, rad."""
    u, v, w = float(x_in[0]), float(x_in[1]), float(x_in[2])
    Vuw2 = u * u + w * w
    V = math.sqrt(Vuw2 + v * v)
    return V, 0.5 * rho_kgpm3 * V * V, math.atan2(w, u), math.atan2(v, math.sqrt(Vuw2))


@kernel(inline=True)
def gravity_body_into(out, g_mps2: float, phi: float, theta: float) -> None:
    """Gravity in body axes, the right-hand terms of (7.1)-(7.3) divided by m, into out[:3]."""
    ct = math.cos(theta)
    out[0] = -g_mps2 * math.sin(theta)
    out[1] = g_mps2 * ct * math.sin(phi)
    out[2] = g_mps2 * ct * math.cos(phi)


@kernel
def gravity_body_mps2(g_mps2: float, phi: float, theta: float) -> np.ndarray:
    """Gravity in body axes, the right-hand terms of (7.1)-(7.3) divided by m."""
    out = np.empty(3)
    gravity_body_into(out, g_mps2, phi, theta)
    return out


def aero_forces_moments(params: TacticalUAV, x, controls, rho_kgpm3: float,
                        alphadot_rps: float = 0.0) -> np.ndarray:
    """Aerodynamic (X, Y, Z, L, M, N) in body axes about the CG, N and N m, (7.11), (7.13), (7.14).

    Only x[:6] and controls[:3] are used: the thrust controls[3] is not an
    aerodynamic force (:func:`dynamics` adds it along body x, as (7.11) does).
    X and Z are the exact rotation (7.11) of drag and lift by alpha.
    """
    uav = params
    p, q, r = float(x[3]), float(x[4]), float(x[5])
    da, de, dr = float(controls[0]), float(controls[1]), float(controls[2])
    _, qbar, alpha, beta = air_data(x, rho_kgpm3)
    bh, ch = uav.b_over_2u0_s, uav.c_over_2u0_s
    CD = uav.CD0 + uav.CD_alpha * alpha + uav.CD_de * de
    CL = (uav.CL0 + uav.CL_alpha * alpha + ch * (uav.CL_alphadot * alphadot_rps + uav.CL_q * q)
          + uav.CL_de * de)
    CY = uav.CY_beta * beta + bh * (uav.CY_p * p + uav.CY_r * r) + uav.CY_da * da + uav.CY_dr * dr
    Cl = uav.Cl_beta * beta + bh * (uav.Cl_p * p + uav.Cl_r * r) + uav.Cl_da * da + uav.Cl_dr * dr
    Cm = (uav.Cm0 + uav.Cm_alpha * alpha + ch * (uav.Cm_alphadot * alphadot_rps + uav.Cm_q * q)
          + uav.Cm_de * de)
    Cn = uav.Cn_beta * beta + bh * (uav.Cn_p * p + uav.Cn_r * r) + uav.Cn_da * da + uav.Cn_dr * dr
    qS = qbar * uav.wing_area_m2
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array([qS * (-CD * ca + CL * sa), qS * CY, qS * (-CD * sa - CL * ca),
                     qS * uav.span_m * Cl, qS * uav.chord_m * Cm, qS * uav.span_m * Cn])


def alphadot_sensitivity(params: TacticalUAV, x_in, rho_kgpm3: float) -> np.ndarray:
    """d(xdot_in)/d(alphadot): what the alphadot terms of CL and Cm add to xdot_in per rad/s."""
    uav = params
    _, qbar, alpha, _ = air_data(x_in, rho_kgpm3)
    qS = qbar * uav.wing_area_m2
    lift = qS * uav.CL_alphadot * uav.c_over_2u0_s / uav.mass_kg
    return np.array([lift * math.sin(alpha), 0.0, -lift * math.cos(alpha), 0.0,
                     qS * uav.chord_m * uav.Cm_alphadot * uav.c_over_2u0_s * uav.c7, 0.0])


def dynamics(params: TacticalUAV, x_in, controls, rho_kgpm3: float, gravity_mps2,
             alphadot_rps: float | None = None) -> np.ndarray:
    """[udot vdot wdot pdot qdot rdot] of (7.1)-(7.6) for x_in = [u v w p q r].

    ``gravity_mps2`` is the body-axis gravity (see :func:`gravity_body_mps2`), so this
    needs no attitude.  With ``alphadot_rps=None`` alphadot is the consistent one,
    (u wdot - w udot)/(u^2 + w^2) of the very accelerations returned.
    """
    uav = params
    u, v, w, p, q, r = (float(s) for s in x_in[:6])
    X, Y, Z, L, M, N = aero_forces_moments(uav, x_in, controls, rho_kgpm3,
                                           0.0 if alphadot_rps is None else alphadot_rps)
    c1, c2, c3, c4, c5, c6, c7, c8, c9 = uav.inertia_constants
    m = uav.mass_kg
    xdot = np.array([
        (X + float(controls[3])) / m - q * w + v * r + gravity_mps2[0],
        Y / m - r * u + p * w + gravity_mps2[1],
        Z / m - p * v + q * u + gravity_mps2[2],
        (c1 * r + c2 * p) * q + c3 * L + c4 * N,
        c5 * p * r - c6 * (p * p - r * r) + c7 * M,
        (c8 * p - c2 * r) * q + c4 * L + c9 * N,
    ])
    if alphadot_rps is None:
        # alphadot = a0 + k alphadot with a0 from the alphadot-free accelerations; k < 0.
        g_ad = alphadot_sensitivity(uav, x_in, rho_kgpm3)
        Vuw2 = u * u + w * w
        a0 = (u * xdot[2] - w * xdot[0]) / Vuw2
        k = (u * g_ad[2] - w * g_ad[0]) / Vuw2
        xdot += g_ad * (a0 / (1.0 - k))
    return xdot


def kinematics(x) -> np.ndarray:
    """[phidot thetadot psidot hdot] of (7.7)-(7.10) from x = [u v w p q r phi theta ...]."""
    u, v, w, p, q, r, phi, theta = (float(s) for s in x[:8])
    sf, cf, st, ct = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta)
    return np.array([p + st / ct * (q * sf + r * cf), q * cf - r * sf, (q * sf + r * cf) / ct,
                     u * st - v * sf * ct - w * cf * ct])


def rhs(params: TacticalUAV, x, controls, rho_kgpm3: float,
        alphadot_rps: float | None = None) -> np.ndarray:
    """xdot of (7.1)-(7.10) for x = [u v w p q r phi theta psi h], controls = [da de dr thrust_n]."""
    x = np.asarray(x, dtype=float)
    if x.shape != (10,):
        raise ValueError("rhs: x must be [u v w p q r phi theta psi h] (10 values), "
                         f"got shape {x.shape}")
    controls = np.asarray(controls, dtype=float)
    if controls.shape != (4,):
        raise ValueError("rhs: controls must be [da de dr thrust_n] (4 values), "
                         f"got shape {controls.shape}")
    g_body = gravity_body_mps2(params.g_mps2, x[6], x[7])
    return np.concatenate([dynamics(params, x[:6], controls, rho_kgpm3, g_body, alphadot_rps),
                           kinematics(x)])
