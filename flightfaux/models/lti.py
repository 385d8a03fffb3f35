"""The linear time-invariant plants of Chapter 2: Examples 2.1-2.6.

Five second-order plants xdot = A x + B u with B = [0 1]^T,

    "2.30"  A = [[0, 1], [-0.5, -1.5]]   asymptotically stable   (Examples 2.1, 2.3)
    "2.31"  A = [[0, 1], [-8, 6]]        unstable                (Examples 2.1, 2.3)
    "2.41"  A = [[0, 1], [-0.34, 1.2]]   unstable                (Example 2.2)
    "2.63"  A = [[0, 1], [-1.5, 2.5]]    unstable                (Example 2.4)
    "2.96"  A = [[0, 1], [-10, 7]]       unstable                (Example 2.6)

and the inverted pendulum on a cart linearised about the upright position,
(2.92) with the parameters of Table 2.1 (Example 2.5), state
[x_m, xdot_mps, theta_rad, thetadot_radps] and the force on the cart as input.

(2.92) re-derived.  The extracted text of (2.92) lost the factor (M + m) of the
(4, 3) entry.  Writing the cart-pendulum equations with the pendulum's centre of
mass at (x - l sin(theta), l cos(theta)) (theta = 0 upright, theta > 0 leaning
towards -x), viscous friction b on the cart and force F on it,

    (M + m) xddot - m l cos(theta) thetaddot + m l sin(theta) thetadot^2 = F - b xdot
    (J + m l^2) thetaddot - m l cos(theta) xddot - m g l sin(theta) = 0,

and linearising about the origin gives, with p = J (M + m) + M m l^2,

    A[1, 1] = -(J + m l^2) b / p     A[1, 2] = m^2 g l^2 / p
    A[3, 1] = -m l b / p             A[3, 2] = m g l (M + m) / p
    B[1] = (J + m l^2) / p           B[3] = m l / p,

which is the sign pattern the thesis prints, and whose ARE solution with
R1 = I, R2 = 1 reproduces (2.93) (the opposite sign convention for theta flips
the signs of P[0:2, 2:4] and does not).

Printed ARE solutions ``THESIS_P`` ((2.32), (2.33), (2.42), (2.64), and (2.93)
for the pendulum) are keyed by the plant's equation number.  The thesis prints
them to one or two decimals, sometimes truncated rather than rounded (e.g.
2.204 appears as 2.20, 40.047 as 40.04), so they agree with an ARE solver only
to within one unit of the last printed decimal.  The plants are linear: A has no
singularity, and its one parameterisation "A" is exact.
"""

from __future__ import annotations

import numpy as np

from .base import PseudoLinearModel, lti_model

_B2 = np.array([[0.0], [1.0]])

_SECOND_ORDER_A = {
    "2.30": [[0.0, 1.0], [-0.5, -1.5]],
    "2.31": [[0.0, 1.0], [-8.0, 6.0]],
    "2.41": [[0.0, 1.0], [-0.34, 1.2]],
    "2.63": [[0.0, 1.0], [-1.5, 2.5]],
    "2.96": [[0.0, 1.0], [-10.0, 7.0]],
}

#: Solutions P of the ARE (2.10) with R1 = I, R2 = 1 as printed, keyed by plant.
THESIS_P = {
    "2.30": np.array([[1.6, 0.6], [0.6, 0.6]]),                 # (2.32)
    "2.31": np.array([[97.1, 0.06], [0.06, 12.1]]),             # (2.33)
    "2.41": np.array([[2.48, 0.71], [0.71, 3.17]]),             # (2.42)
    "2.63": np.array([[8.8, 0.3], [0.3, 5.3]]),                 # (2.64)
    "2.92": np.array([[1.94, 1.37, -3.93, -0.77],               # (2.93)
                      [1.37, 2.20, -6.85, -1.33],
                      [-3.93, -6.85, 40.04, 7.22],
                      [-0.77, -1.33, 7.22, 1.39]]),
}

#: Final-state weightings Pf of the BPRE examples: (2.34) for plants 2.30 and
#: 2.31; (2.43), which satisfies (2.35), and (2.44), which does not, for 2.41.
THESIS_PF = {
    "2.34": 5.0 * np.eye(2),
    "2.43": np.array([[0.8, 0.3], [0.3, 1.2]]),
    "2.44": np.array([[2.0, 0.1], [0.1, 0.5]]),
}

#: Initial conditions P0 of the FPRE Example 2.4 for plant 2.63: (2.65)
#: satisfies (2.58), (2.66) does not.
THESIS_P0 = {
    "2.65": np.array([[0.6, -0.5], [-0.5, 1.4]]),
    "2.66": np.array([[2.0, 1.8], [1.8, 4.0]]),
}

#: Initial states of Examples 2.5 (pendulum, m, m/s, rad, rad/s) and 2.6.
X0 = {
    "2.92": np.array([0.1, 0.0, 0.2618, 0.0]),
    "2.96": np.array([3.0, 2.0]),
}

PLANTS = (*_SECOND_ORDER_A, "2.92")


def inverted_pendulum(*, cart_mass_kg: float = 0.5, pendulum_mass_kg: float = 0.2,
                      friction_n_per_mps: float = 0.1, inertia_kg_m2: float = 0.006,
                      length_to_com_m: float = 0.3, g_mps2: float = 9.8) -> PseudoLinearModel:
    """The linearised inverted pendulum on a cart (2.92), defaults from Table 2.1."""
    M, m, b = cart_mass_kg, pendulum_mass_kg, friction_n_per_mps
    J, l, g = inertia_kg_m2, length_to_com_m, g_mps2
    p = J * (M + m) + M * m * l**2
    if not p > 0:
        raise ValueError(f"J (M + m) + M m l^2 must be positive, got {p}: check masses and inertia")
    A = [[0.0, 1.0, 0.0, 0.0],
         [0.0, -(J + m * l**2) * b / p, m**2 * g * l**2 / p, 0.0],
         [0.0, 0.0, 0.0, 1.0],
         [0.0, -m * l * b / p, m * g * l * (M + m) / p, 0.0]]
    B = [0.0, (J + m * l**2) / p, 0.0, m * l / p]
    params = dict(cart_mass_kg=M, pendulum_mass_kg=m, friction_n_per_mps=b,
                  inertia_kg_m2=J, length_to_com_m=l, g_mps2=g)
    return lti_model("inverted_pendulum", A, B,
                     state_names=("x_m", "xdot_mps", "theta_rad", "thetadot_radps"),
                     input_names=("force_n",), params=params)


def plant(eq: str) -> PseudoLinearModel:
    """The Chapter 2 plant printed as equation ``eq``: one of :data:`PLANTS`."""
    if eq == "2.92":
        return inverted_pendulum()
    if eq not in _SECOND_ORDER_A:
        raise ValueError(f"no Chapter 2 plant ({eq!r}); choose one of {PLANTS}")
    return lti_model(f"lti_{eq}", _SECOND_ORDER_A[eq], _B2, state_names=("x1", "x2"),
                     input_names=("u",))
