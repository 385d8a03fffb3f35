"""The Van der Pol oscillator of Examples 5.1, 5.3, 5.5 and 6.1 (Chapters 5, 6).

Equation of motion (5.26), with x = [q, qdot]:

    qddot - mu (1 - q^2) qdot + q = b u,      mu > 0, b != 0

The only nonlinear term, -mu x1^2 x2, is factored two ways, giving the SDCs

    "A1" (5.27): [[0, 1], [-1, mu (1 - x1^2)]]            (-mu x1^2 x2 = -(mu x1^2) x2)
    "A2" (5.28): [[0, 1], [-(1 + mu x1 x2), mu]]          (-mu x1^2 x2 = -(mu x1 x2) x1)

and the Jacobian model "AJ" (5.29): [[0, 1], [-(1 + 2 mu x1 x2), mu (1 - x1^2)]].
B = [0, b]^T (5.30).  The extracted (5.28) lost the "1 +" of the (2, 1) entry;
the form above is re-derived from (5.26) and tested against it.  No SDC has a
singularity.

The disturbance of Example 5.5 is unmatched, D1 = [1, 0]^T (5.62): it enters
the first state equation, x1' = x2 + d, on which u does not act.  The command
output is yr = q (H = [1, 0]) and the output-feedback examples measure q only
(C = [1, 0], Example 5.3).  The discrete examples use the Euler model (3.62)
with TS_S = 0.01 s and start from X0 = [3, 2].
"""

from __future__ import annotations

import numpy as np

from flightfaux.models.base import PseudoLinearModel
from flightfaux.stacked import vector

TS_S = 0.01
X0 = np.array([3.0, 2.0])
H = np.array([[1.0, 0.0]])
C = np.array([[1.0, 0.0]])
D1 = np.array([[1.0], [0.0]])


def _companion(x, a21, a22) -> np.ndarray:
    """[[0, 1], [a21, a22]] with the batch shape of x."""
    A = np.zeros(np.shape(x)[:-1] + (2, 2))
    A[..., 0, 1] = 1.0
    A[..., 1, 0] = a21
    A[..., 1, 1] = a22
    return A


def model(*, mu: float = 0.15, b: float = 1.0, C=C) -> PseudoLinearModel:
    """The Van der Pol oscillator (5.26) with the SDCs (5.27), (5.28) and Jacobian (5.29).

    ``C`` is the measurement matrix, q only by default (Example 5.3).
    """
    if not mu > 0:
        raise ValueError(f"van_der_pol: mu must be positive (5.26), got {mu}")
    if b == 0:
        raise ValueError("van_der_pol: b must be non-zero (5.26), or u has no effect")
    B = np.array([[0.0], [b]])

    # Written on the last axis, so that x of shape (B, 2) gives a batch of B (flightfaux.stacked).
    def f(x, u, d, t):
        x1, x2 = x[..., 0], x[..., 1]
        return vector(x2 + d[..., 0], -x1 + mu * (1.0 - x1 ** 2) * x2 + b * u[..., 0])

    def A1(x, t=0.0):
        return _companion(x, -1.0, mu * (1.0 - x[..., 0] ** 2))

    def A2(x, t=0.0):
        return _companion(x, -(1.0 + mu * x[..., 0] * x[..., 1]), mu)

    def AJ(x, t=0.0):
        return _companion(x, -(1.0 + 2.0 * mu * x[..., 0] * x[..., 1]), mu * (1.0 - x[..., 0] ** 2))

    return PseudoLinearModel(
        name="van_der_pol", f=f, sdc={"A1": A1, "A2": A2, "AJ": AJ}, input_matrix=B,
        disturbance_matrix=D1, H=H, measurement=C,
        state_names=("q", "qdot_per_s"), input_names=("u",), disturbance_names=("d_per_s",),
        exact={"A1", "A2"}, params={"mu": mu, "b": b})
