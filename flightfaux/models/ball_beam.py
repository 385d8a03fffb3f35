"""The ball and beam of Example 6.8 (Chapter 6).

A beam of inertia J turns in a vertical plane under a torque tau; a ball of
mass M rolls on it without friction, its own inertia neglected.  Equations of
motion (6.17), (6.18):

    qddot + g sin(theta) - q thetadot^2 = 0
    (M q^2 + J) thetaddot + 2 M q qdot thetadot + M g q cos(theta) = tau

which with x = [q, qdot, theta, thetadot] are (6.19)-(6.22):

    x1' = x2,  x2' = -g sin x3 + x1 x4^2,  x3' = x4,
    x4' = (-2 M x1 x2 x4 - M g x1 cos x3 + tau) / (M x1^2 + J)

B(x) = [0, 0, 0, 1/(M x1^2 + J)]^T.  Parameters: Table 6.1 (the ball radius
R = 0.015 m of the table does not enter the model, as the ball's inertia is
neglected).  The disturbance D1 = [0, 1, 0, 0]^T acts on the ball; because it
is added to qddot itself, d is an acceleration (m/s^2), though Example 6.8
quotes its amplitude in N.

The six SDCs keep the thesis's names.  sin x3 = (sin(x3)/x3) x3 in all of them;
x1 x4^2 is factored by x1 (coefficient x4^2) in "A1"-"A3" and by x4
(coefficient x1 x4) in "A4"-"A6"; x1 x2 x4 is factored by x1 (coefficient
x2 x4) in "A1"/"A4", by x2 (x1 x4) in "A2"/"A5" and by x4 (x1 x2) in
"A3"/"A6"; x1 cos x3 = (cos x3) x1.  (The thesis's text names the last term
"x2 cos x3"; (6.22) and its matrices have x1 cos x3.)  The extracted matrices
are scrambled; the forms here are re-derived from (6.17), (6.18) and tested
against them.  sin(x3)/x3 is evaluated as np.sinc(x3/pi), 1 at x3 = 0, and
M x1^2 + J >= J > 0, so no SDC has a singularity.  The thesis gives no Jacobian
model for this plant and none is listed here.

Example data: TS_S = 0.001 s (Euler, (3.62)), X0 = [0.02 m, 0.1 m/s, 0, 0];
the command output is the ball position (H) and the measurement is the ball
position and beam angle (C; the thesis prints C = [0 0 1 0], which does not
match its y_meas = [q theta]^T).
"""

from __future__ import annotations

import numpy as np

from flightfaux.models.base import PseudoLinearModel
from flightfaux.stacked import vector

TS_S = 0.001
X0 = np.array([0.02, 0.1, 0.0, 0.0])
H = np.array([[1.0, 0.0, 0.0, 0.0]])
C = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
D1 = np.array([[0.0], [1.0], [0.0], [0.0]])

# For each SDC, the 0-based column that takes x1 x4^2 in x2' and x1 x2 x4 in x4'.
_SDC_COLUMNS = {"A1": (0, 0), "A2": (0, 1), "A3": (0, 3),
                "A4": (3, 0), "A5": (3, 1), "A6": (3, 3)}


def model(*, M_kg: float = 0.1, J_kgm2: float = 1e-5, g_mps2: float = 9.8,
          C=C) -> PseudoLinearModel:
    """The ball and beam (6.19)-(6.22) with its six SDCs; defaults are Table 6.1."""
    params = {"M_kg": M_kg, "J_kgm2": J_kgm2, "g_mps2": g_mps2}
    for key, value in params.items():
        if not value > 0:
            raise ValueError(f"ball_beam: {key} must be positive, got {value}")
    M, J, g = M_kg, J_kgm2, g_mps2

    # Written on the last axis, so that x of shape (B, 4) gives a batch of B (flightfaux.stacked).
    def f(x, u, d, t):
        x1, x2, x3, x4 = (x[..., i] for i in range(4))
        return vector(x2, -g * np.sin(x3) + x1 * x4 ** 2 + d[..., 0], x4,
                      (-2 * M * x1 * x2 * x4 - M * g * x1 * np.cos(x3) + u[..., 0])
                      / (M * x1 ** 2 + J))

    def B(x, t=0.0):
        B = np.zeros(np.shape(x)[:-1] + (4, 1))
        B[..., 3, 0] = 1.0 / (M * x[..., 0] ** 2 + J)
        return B

    def sdc(name):
        col2, col4 = _SDC_COLUMNS[name]

        def A(x, t=0.0):
            x1, x2, x3, x4 = (x[..., i] for i in range(4))
            inertia = M * x1 ** 2 + J
            A = np.zeros(np.shape(x)[:-1] + (4, 4))
            A[..., 0, 1] = A[..., 2, 3] = 1.0
            A[..., 1, 2] = -g * np.sinc(x3 / np.pi)
            A[..., 1, col2] = {0: x4 ** 2, 3: x1 * x4}[col2]
            A[..., 3, 0] = -M * g * np.cos(x3) / inertia
            A[..., 3, col4] += -2 * M * {0: x2 * x4, 1: x1 * x4, 3: x1 * x2}[col4] / inertia
            return A
        return A

    return PseudoLinearModel(
        name="ball_beam", f=f, sdc={name: sdc(name) for name in _SDC_COLUMNS},
        input_matrix=B, disturbance_matrix=D1, H=H, measurement=C,
        state_names=("q_m", "qdot_mps", "theta_rad", "thetadot_radps"),
        input_names=("tau_nm",), disturbance_names=("d_mps2",),
        exact=set(_SDC_COLUMNS), params=params)
