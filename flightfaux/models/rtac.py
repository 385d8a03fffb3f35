"""The rotational-translational actuator (RTAC) of Examples 5.2, 5.4, 6.2, 6.4 and 6.7.

A cart of mass M on a spring k and damper b carries an arm (inertia J, proof
mass m at eccentricity e) driven by a torque tau; a force d acts on the cart.
Equations of motion (5.31), (5.32):

    (M + m) qddot + b qdot + k q = -m e (thetaddot cos(theta) - thetadot^2 sin(theta)) + d
    (J + m e^2) thetaddot = -m e qddot cos(theta) + tau

Parameters: Table 5.1.  With x = [q, qdot, theta, thetadot],

    eps^2 = (m e)^2 / ((J + m e^2)(M + m)),   delta(x3) = 1 - eps^2 cos^2 x3  (>= 1 - eps^2 > 0)

and solving (5.31), (5.32) for qddot and thetaddot gives (5.33)-(5.35):

    x2' = (-k x1 - b x2 + m e x4^2 sin x3) / (delta (M + m))
          - eps^2 cos x3 / (delta m e) tau + d / (delta (M + m))
    x4' = eps^2 cos x3 (k x1 + b x2) / (delta m e) - eps^2 x4^2 sin x3 cos x3 / delta
          + tau / (delta (J + m e^2)) - eps^2 cos x3 / (delta m e) d

The extracted (5.34)-(5.41) are scrambled, so the forms here are re-derived
from (5.31), (5.32) and tested against them.  Where the printed text is
legible it agrees, except: D1's fourth entry (5.35) is printed without its
minus sign (the reaction of the cart force on the arm is -m e cos x3 qddot);
and in the Jacobian (5.41) A44 is printed without its minus sign and the first
term of A43 as +eps^2 (k x1 + b x2) sin x3 (delta - 2 eps^2 cos^2 x3) / delta^2,
where differentiating x4' gives -eps^2 (k x1 + b x2) sin x3 (1 + eps^2 cos^2 x3)
/ (m e delta^2).  The first term of A23 has delta^2 (printed delta).  The
derived forms are the ones checked against finite differences.

The four SDCs (5.36)-(5.39) factor the two x4^2 sin x3 terms either by x4
(column 4) or by x3 (column 3, coefficient x4^2 sin(x3)/x3):

    "A1": both by x4    "A2": x2' by x4, x4' by x3
    "A3": x2' by x3, x4' by x4    "A4": both by x3

The division by x3 is removable: sin(x3)/x3 is evaluated as np.sinc(x3/pi),
which is 1 at x3 = 0, so no SDC has a singularity.  "AJ" is the Jacobian
(5.40), (5.41) of f at tau = d = 0; it is not exact.

Example data: TS_S = 0.001 s (Euler, (3.62)), X0 = [0.05 m, 0.1 m/s, pi/6 rad,
0 rad/s]; the command output is the cart position (H); the output-feedback
examples measure the cart position (C_CART), the arm angle (C_ARM) or both
(C_CART_ARM), chosen with ``model(C=...)`` (full state when omitted).
"""

from __future__ import annotations

import numpy as np

from flightfaux.models.base import PseudoLinearModel

TS_S = 0.001
X0 = np.array([0.05, 0.1, np.pi / 6, 0.0])
H = np.array([[1.0, 0.0, 0.0, 0.0]])
C_CART = np.array([[1.0, 0.0, 0.0, 0.0]])
C_ARM = np.array([[0.0, 0.0, 1.0, 0.0]])
C_CART_ARM = np.vstack([C_CART, C_ARM])

# Where each SDC (5.36)-(5.39) puts the x4^2 sin(x3) terms of x2' and x4': the
# 0-based column, 2 (factored by x3) or 3 (factored by x4).
_SDC_COLUMNS = {"A1": (3, 3), "A2": (3, 2), "A3": (2, 3), "A4": (2, 2)}


def model(*, M_kg: float = 2.0, m_kg: float = 0.2, e_m: float = 0.1, J_kgm2: float = 0.0002,
          k_n_per_m: float = 200.0, b_n_s_per_m: float = 0.4, C=None) -> PseudoLinearModel:
    """The RTAC (5.31)-(5.35) with the SDCs (5.36)-(5.39) and the Jacobian (5.40), (5.41).

    Defaults are Table 5.1.  ``C`` is the measurement matrix (e.g. ``C_ARM``).
    """
    params = {"M_kg": M_kg, "m_kg": m_kg, "e_m": e_m, "J_kgm2": J_kgm2,
              "k_n_per_m": k_n_per_m, "b_n_s_per_m": b_n_s_per_m}
    for key in ("M_kg", "m_kg", "e_m", "J_kgm2"):
        if not params[key] > 0:
            raise ValueError(f"rtac: {key} must be positive, got {params[key]}")
    for key in ("k_n_per_m", "b_n_s_per_m"):
        if not params[key] >= 0:
            raise ValueError(f"rtac: {key} must be non-negative, got {params[key]}")

    k, b = k_n_per_m, b_n_s_per_m
    Mt = M_kg + m_kg                  # total translating mass
    I = J_kgm2 + m_kg * e_m ** 2      # arm inertia about its pivot
    me = m_kg * e_m
    eps2 = me ** 2 / (I * Mt)

    def delta(x3):
        return 1.0 - eps2 * np.cos(x3) ** 2

    def f(x, u, d, t):
        x1, x2, x3, x4 = x
        s, c, dl = np.sin(x3), np.cos(x3), delta(x3)
        cart_force = -k * x1 - b * x2 + me * x4 ** 2 * s + d[0]
        return np.array([
            x2,
            (cart_force - me * c * u[0] / I) / (dl * Mt),
            x4,
            (u[0] - me * c * cart_force / Mt) / (dl * I),
        ])

    def B(x, t=0.0):
        c, dl = np.cos(x[2]), delta(x[2])
        return np.array([[0.0], [-eps2 * c / (dl * me)], [0.0], [1.0 / (dl * I)]])

    def D1(x, t=0.0):
        c, dl = np.cos(x[2]), delta(x[2])
        return np.array([[0.0], [1.0 / (dl * Mt)], [0.0], [-eps2 * c / (dl * me)]])

    def linear_part(x3):
        """The rows of every SDC that do not depend on the factorisation."""
        c, dl = np.cos(x3), delta(x3)
        A = np.zeros((4, 4))
        A[0, 1] = A[2, 3] = 1.0
        A[1, 0], A[1, 1] = -k / (dl * Mt), -b / (dl * Mt)
        A[3, 0], A[3, 1] = k * eps2 * c / (dl * me), b * eps2 * c / (dl * me)
        return A

    def sdc(name):
        col2, col4 = _SDC_COLUMNS[name]

        def A(x, t=0.0):
            x3, x4 = x[2], x[3]
            s, c, dl = np.sin(x3), np.cos(x3), delta(x3)
            # x4^2 sin x3 = (x4 sin x3) x4 = (x4^2 sin(x3)/x3) x3
            by = {3: x4 * s, 2: x4 ** 2 * np.sinc(x3 / np.pi)}
            M = linear_part(x3)
            M[1, col2] = me * by[col2] / (dl * Mt)
            M[3, col4] = -eps2 * c * by[col4] / dl
            return M
        return A

    def AJ(x, t=0.0):
        x1, x2, x3, x4 = x
        s, c, dl = np.sin(x3), np.cos(x3), delta(x3)
        spring_damper = k * x1 + b * x2
        cart_force = -spring_damper + me * x4 ** 2 * s
        ddelta = eps2 * np.sin(2 * x3)
        J = linear_part(x3)
        J[1, 2] = me * x4 ** 2 * c / (dl * Mt) - cart_force * ddelta / (Mt * dl ** 2)
        J[1, 3] = 2 * me * x4 * s / (dl * Mt)
        J[3, 2] = (-eps2 * spring_damper * s * (1 + eps2 * c ** 2) / (me * dl ** 2)
                   + eps2 * x4 ** 2 * ((eps2 - 2) * np.cos(2 * x3) + eps2) / (2 * dl ** 2))
        J[3, 3] = -eps2 * x4 * np.sin(2 * x3) / dl
        return J

    return PseudoLinearModel(
        name="rtac", f=f, sdc={**{name: sdc(name) for name in _SDC_COLUMNS}, "AJ": AJ},
        input_matrix=B, disturbance_matrix=D1, H=H, measurement=C,
        state_names=("q_m", "qdot_mps", "theta_rad", "thetadot_radps"),
        input_names=("tau_nm",), disturbance_names=("d_n",),
        exact=set(_SDC_COLUMNS), params={**params, "eps": float(np.sqrt(eps2))})
