"""The UAV's two SDC models: the inner loop (7.15)-(7.25) and the outer loop (7.26)-(7.30).

Inner loop: x_in = [u v w p q r], u_in = [da de dr thrust_n], d_in = the gravity
terms (7.25) with D1,in = I6, and xdot_in = A_in(x_in) x_in + B_in(x_in) u_in + d_in.

The entries keep the layout of (7.19)-(7.23) but are re-derived from the exact
aerodynamics of :mod:`flightfaux.models.tactical_uav.eom`, with Vuw = sqrt(u^2 + w^2),
cos(alpha) = u/Vuw, sin(alpha) = w/Vuw, tan(alpha) = w/u, and the exact
alpha/w = atan(w/u)/w and beta/v = atan(v/Vuw)/v.  For small angles each entry
reduces to the printed one (Vuw ~ u ~ V, sin(alpha) ~ tan(alpha) ~ alpha).  Further:

- the pitch row carries the gyroscopic terms c5 p r - c6 (p^2 - r^2) of (7.5)
  (entries (q, p) = -c6 p and (q, r) = c5 p + c6 r), which the printed (7.22) omits;
- c8 = ((Jxx - Jyy) Jxx + Jxz^2)/G (the printed (7.24) has -Jxz^2);
- the thrust column is 1/m, thrust being in newtons;
- alphadot is replaced by q, as (7.20) and (7.22) do by writing CLq + CLalphadot
  and Cmq + Cmalphadot.

So A_in x_in + B_in u_in + d_in equals the inner rows of eom.rhs to rounding when
alphadot = q, and otherwise differs from them by exactly
eom.alphadot_sensitivity(x_in) * (alphadot - q) (tested).  Defined for u > 0.

Outer loop: x_out = [phi theta psi h], u_out = [u v w p q r] (the inner loop's
reference), A_out = 0 and B_out(phi, theta) of (7.30), exact for the kinematics
(7.7)-(7.10); singular at theta = +-90 deg.
"""

from __future__ import annotations

import math

import numpy as np

from flightfaux.jit import kernel
from flightfaux.models.base import PseudoLinearModel
from flightfaux.models.tactical_uav import eom
from flightfaux.models.tactical_uav.parameters import TacticalUAV

INNER_STATE_NAMES = ("u_mps", "v_mps", "w_mps", "p_rps", "q_rps", "r_rps")
INNER_INPUT_NAMES = ("da_rad", "de_rad", "dr_rad", "thrust_n")
INNER_DISTURBANCE_NAMES = ("gx_mps2", "gy_mps2", "gz_mps2", "dp_rps2", "dq_rps2", "dr_rps2")
OUTER_STATE_NAMES = ("phi_rad", "theta_rad", "psi_rad", "h_m")


def sdc_constants(params: TacticalUAV, rho_kgpm3: float) -> np.ndarray:
    """The flight-condition-independent products the inner SDC needs, in :func:`inner_sdc`'s order."""
    uav = params
    c1, c2, c3, c4, c5, c6, c7, c8, c9 = uav.inertia_constants
    return np.array([
        0.5 * rho_kgpm3 * uav.wing_area_m2, uav.mass_kg, uav.span_m, uav.chord_m,
        uav.b_over_2u0_s, uav.c_over_2u0_s,
        uav.CD0, uav.CD_alpha, uav.CL0, uav.CL_alpha, uav.CL_q + uav.CL_alphadot, uav.CL_de, uav.CD_de,
        uav.CY_beta, uav.CY_p, uav.CY_r, uav.CY_da, uav.CY_dr,
        # roll (c3 L + c4 N), pitch (c7 M) and yaw (c4 L + c9 N) derivative combinations
        c3 * uav.Cl_beta + c4 * uav.Cn_beta, c3 * uav.Cl_p + c4 * uav.Cn_p, c3 * uav.Cl_r + c4 * uav.Cn_r,
        c3 * uav.Cl_da + c4 * uav.Cn_da, c3 * uav.Cl_dr + c4 * uav.Cn_dr,
        c7 * uav.Cm0, c7 * uav.Cm_alpha, c7 * (uav.Cm_q + uav.Cm_alphadot), c7 * uav.Cm_de,
        c4 * uav.Cl_beta + c9 * uav.Cn_beta, c4 * uav.Cl_p + c9 * uav.Cn_p, c4 * uav.Cl_r + c9 * uav.Cn_r,
        c4 * uav.Cl_da + c9 * uav.Cn_da, c4 * uav.Cl_dr + c9 * uav.Cn_dr,
        c1, c2, c5, c6, c8])


@kernel
def _atan_ratio(t):
    """atan(t)/t, continuous at 0 (atan is accurate to full precision for tiny t)."""
    return math.atan(t) / t if t != 0.0 else 1.0


@kernel
def inner_sdc(k, x):
    """A_in, B_in from the constants k of :func:`sdc_constants` (compiled: called every step)."""
    (half_rho_S, m, b, c, bh, ch, CD0, CD_alpha, CL0, CL_alpha, CLqa, CL_de, CD_de,
     CY_beta, CY_p, CY_r, CY_da, CY_dr, L_beta, L_p, L_r, L_da, L_dr, M0, M_alpha, M_q, M_de,
     N_beta, N_p, N_r, N_da, N_dr, c1, c2, c5, c6, c8) = (
        k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], k[8], k[9], k[10], k[11], k[12], k[13],
        k[14], k[15], k[16], k[17], k[18], k[19], k[20], k[21], k[22], k[23], k[24], k[25], k[26],
        k[27], k[28], k[29], k[30], k[31], k[32], k[33], k[34], k[35], k[36])
    u, v, w, p, q, r = x[0], x[1], x[2], x[3], x[4], x[5]
    Vuw = math.sqrt(u * u + w * w)
    qS = half_rho_S * (Vuw * Vuw + v * v)
    alpha = math.atan2(w, u)
    ca, sa, ta = u / Vuw, w / Vuw, w / u
    alpha_per_w_u = _atan_ratio(ta)            # alpha = alpha_per_w_u * w / u
    beta_per_v = _atan_ratio(v / Vuw) / Vuw    # beta = beta_per_v * v
    kF = qS / (m * Vuw)
    qSm, qSb, qSc = qS / m, qS * b, qS * c

    A = np.zeros((6, 6))
    A[0, 0] = -kF * (CD0 + CD_alpha * alpha)
    A[0, 2] = kF * (CL0 + CL_alpha * alpha)
    A[0, 4] = qSm * ch * CLqa * sa - w
    A[0, 5] = v
    A[1, 1] = qSm * CY_beta * beta_per_v
    A[1, 3] = qSm * bh * CY_p + w
    A[1, 5] = qSm * bh * CY_r - u
    A[2, 0] = -kF * (CD0 * ta + CL0)
    A[2, 2] = -kF * (CD_alpha * alpha + CL_alpha * alpha_per_w_u)
    A[2, 3] = -v
    A[2, 4] = -qSm * ch * CLqa * ca + u
    A[3, 1] = qSb * L_beta * beta_per_v
    A[3, 3] = qSb * bh * L_p + c2 * q
    A[3, 5] = qSb * bh * L_r + c1 * q
    A[4, 0] = qSc * M0 / u
    A[4, 2] = qSc * M_alpha * alpha_per_w_u / u
    A[4, 3] = -c6 * p
    A[4, 4] = qSc * ch * M_q
    A[4, 5] = c5 * p + c6 * r
    A[5, 1] = qSb * N_beta * beta_per_v
    A[5, 3] = qSb * bh * N_p + c8 * q
    A[5, 5] = qSb * bh * N_r - c2 * q

    B = np.zeros((6, 4))
    B[0, 1] = qSm * (CL_de * sa - CD_de * ca)
    B[0, 3] = 1.0 / m
    B[1, 0] = qSm * CY_da
    B[1, 2] = qSm * CY_dr
    B[2, 1] = -qSm * (CL_de * ca + CD_de * sa)
    B[3, 0] = qSb * L_da
    B[3, 2] = qSb * L_dr
    B[4, 1] = qSc * M_de
    B[5, 0] = qSb * N_da
    B[5, 2] = qSb * N_dr
    return A, B


def checked_state(x_in) -> np.ndarray:
    """x_in[:6] as a float array, refused unless in forward flight (the SDC divides by u)."""
    x = np.ascontiguousarray(x_in[:6], dtype=float)
    if not x[0] > 0.0:
        raise ValueError(f"inner_matrices: the SDC needs forward flight, u > 0; got u = {x[0]} m/s")
    return x


def inner_matrices(params: TacticalUAV, x_in, rho_kgpm3: float) -> tuple[np.ndarray, np.ndarray]:
    """A_in(x_in) of (7.18)-(7.22) and B_in(x_in) of (7.23), with the changes of the module docstring."""
    return inner_sdc(sdc_constants(params, rho_kgpm3), checked_state(x_in))


def inner_disturbance(params: TacticalUAV, phi: float, theta: float) -> np.ndarray:
    """d_in of (7.25): [-g sin(theta), g cos(theta) sin(phi), g cos(theta) cos(phi), 0, 0, 0]."""
    return np.concatenate([eom.gravity_body_mps2(params.g_mps2, phi, theta), np.zeros(3)])


@kernel
def outer_B(phi: float, theta: float) -> np.ndarray:
    """B_out(phi, theta) of (7.30), 4 x 6."""
    sf, cf, st, ct = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta)
    B = np.zeros((4, 6))
    B[0, 3], B[0, 4], B[0, 5] = 1.0, st / ct * sf, st / ct * cf
    B[1, 4], B[1, 5] = cf, -sf
    B[2, 4], B[2, 5] = sf / ct, cf / ct
    B[3, 0], B[3, 1], B[3, 2] = st, -sf * ct, -cf * ct
    return B


def inner_model(params: TacticalUAV, rho_kgpm3: float) -> PseudoLinearModel:
    """The inner-loop model (7.17) at air density ``rho_kgpm3``; H_in = I6.

    f is eom.dynamics with the gravity taken from d_in (and d_in[3:] added to the
    rate rows, so that D1,in = I6 holds for any d_in).  The SDC "A" is not listed
    as exact: it replaces alphadot by q (see the module docstring).
    """
    if not rho_kgpm3 > 0:
        raise ValueError(f"inner_model: rho_kgpm3 must be positive, got {rho_kgpm3}")

    def f(x, u, d, t):
        xdot = eom.dynamics(params, x, u, rho_kgpm3, d[:3])
        xdot[3:] += d[3:]
        return xdot

    k = sdc_constants(params, rho_kgpm3)

    def matrices(x):
        return inner_sdc(k, checked_state(x))

    return PseudoLinearModel(
        name="tactical_uav_inner", f=f,
        sdc={"A": lambda x, t=0.0: matrices(x)[0]},
        input_matrix=lambda x, t=0.0: matrices(x)[1],
        disturbance_matrix=np.eye(6), H=np.eye(6),
        state_names=INNER_STATE_NAMES, input_names=INNER_INPUT_NAMES,
        disturbance_names=INNER_DISTURBANCE_NAMES, params={"rho_kgpm3": float(rho_kgpm3)})
