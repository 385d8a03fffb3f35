"""The Mathieu equation of Examples 4.1, 4.3, 4.6 and 4.7: (4.5)-(4.7), (4.29).

    qddot + (alpha + beta cos(omega t)) q = b u                       (4.5)

with state [q, qdot] gives the LTV plant xdot = A(t) x + B u of (4.6)-(4.7),
A(t) = [[0, 1], [-(alpha + beta cos(omega t)), 0]], B = [0 b]^T.  Defaults are
those of Example 4.1: alpha = beta = b = 1, omega = 2 rad/s; for them the
uncontrolled plant lies inside the first instability tongue of the Mathieu
chart and diverges (Fig. 4.1).

Section 4.2 adds the unmatched disturbance D1 = [1 0]^T of (4.29), which enters
the first row, d/dt q = qdot + d (so d has the units of a velocity), the command output
yr = q (H = [1 0]), and the output-feedback examples 4.3 and 4.7 measure q
(C = [1 0]).  The discrete Example 4.7 uses the Euler view (3.62) with
Ts = 0.01 s (``TS_S``).  The plant is linear in x: its one parameterisation
"A" is exact and has no singularity.
"""

from __future__ import annotations

import numpy as np

from .base import PseudoLinearModel

#: Initial state of Example 4.1 [m, m/s].
X0 = np.array([2.0, 2.0])
#: Initial state of the tracking Examples 4.6 and 4.7 [m, m/s].
X0_TRACKING = np.array([-1.0, -1.0])
#: Euler sample time of the discrete Example 4.7.
TS_S = 0.01
#: Command output yr = q of (4.29), also the measurement of Examples 4.3 and 4.7.
H = np.array([[1.0, 0.0]])


def model(*, alpha: float = 1.0, beta: float = 1.0, b: float = 1.0,
          omega_rad_s: float = 2.0) -> PseudoLinearModel:
    """The Mathieu equation (4.7) with the disturbance of (4.29), defaults from Example 4.1."""
    B = np.array([[0.0], [b]])
    D1 = np.array([[1.0], [0.0]])

    def stiffness(t):
        return alpha + beta * np.cos(omega_rad_s * t)

    def f(x, u, d, t):  # (4.5) with (4.29)
        return np.array([x[1] + d[0], -stiffness(t) * x[0] + b * u[0]])

    def A(x, t=0.0):  # (4.7)
        return np.array([[0.0, 1.0], [-stiffness(t), 0.0]])

    return PseudoLinearModel(
        name="mathieu", f=f, sdc={"A": A}, input_matrix=B, disturbance_matrix=D1, H=H,
        measurement=H, state_names=("q_m", "qdot_mps"), input_names=("u_mps2",),
        disturbance_names=("d_mps",), exact={"A"},
        params=dict(alpha=alpha, beta=beta, b=b, omega_rad_s=omega_rad_s))
