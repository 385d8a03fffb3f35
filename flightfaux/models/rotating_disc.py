"""The rotating disc of Examples 4.2 and 4.4: (4.8).

A disc translates on a horizontal plane while spinning at the constant rate
omega; one thruster at its centre of mass pushes along a direction fixed in the
disc, so in the plane frame the thrust points at angle omega t.  With state
[x, xdot, y, ydot] (the extracted "y(y)" of (4.8) reads y(t)),

    A = [[0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]],
    B(t) = [0, cos(omega t), 0, sin(omega t)]^T,                          (4.8)

two double integrators (A^2 = 0: open-loop growth is polynomial, not
exponential).  B carries no mass, so u is the thrust per unit mass (m/s^2).

Choices where the thesis is silent:
- the rotation rate omega is not given in the extracted text; this module uses
  omega = 1 rad/s (``params["omega_rad_s"]``, override with ``model(omega_rad_s=...)``);
- Example 4.4 (output feedback) names no C; this module measures both positions,
  C = [[1, 0, 0, 0], [0, 0, 1, 0]] (one position alone leaves the other axis
  unobservable, since A does not couple them).

The example's initial state is ``X0``; the plant is linear in x: its one
parameterisation "A" is exact and has no singularity.
"""

from __future__ import annotations

import numpy as np

from .base import PseudoLinearModel

#: Initial state of Example 4.2 [m, m/s, m, m/s].
X0 = np.array([1.0, 0.0, 1.0, 0.0])

_A = np.array([[0.0, 1.0, 0.0, 0.0],
               [0.0, 0.0, 0.0, 0.0],
               [0.0, 0.0, 0.0, 1.0],
               [0.0, 0.0, 0.0, 0.0]])
_A.setflags(write=False)
#: Measured outputs of Example 4.4 (a choice, see above): the positions x and y.
C = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]])


def model(*, omega_rad_s: float = 1.0) -> PseudoLinearModel:
    """The rotating disc (4.8) spinning at ``omega_rad_s`` (a choice: see the module docstring)."""

    def B(x, t=0.0):
        angle = omega_rad_s * t
        return np.array([[0.0], [np.cos(angle)], [0.0], [np.sin(angle)]])

    def f(x, u, d, t):  # thrust resolved along the rotating body axis
        angle = omega_rad_s * t
        return np.array([x[1], np.cos(angle) * u[0], x[3], np.sin(angle) * u[0]])

    return PseudoLinearModel(
        name="rotating_disc", f=f, sdc={"A": lambda x, t=0.0: _A}, input_matrix=B,
        measurement=C, state_names=("x_m", "xdot_mps", "y_m", "ydot_mps"),
        input_names=("thrust_per_mass_mps2",), exact={"A"},
        params=dict(omega_rad_s=omega_rad_s))
