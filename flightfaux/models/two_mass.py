"""The two-mass system of Examples 3.1 and 3.2: (3.63)-(3.65).

Masses m1 and m2 joined by a spring k and a dashpot b; the control force f acts
on m2 and the (unmatched) disturbance force d on m1,

    m1 q1ddot + b (q1dot - q2dot) + k (q1 - q2) = d                 (3.63)
    m2 q2ddot + b (q2dot - q1dot) + k (q2 - q1) = f,                (3.64)

with state [q1, q1dot, q2, q2dot], command output yr = q1 (H = [1 0 0 0]) and,
for the output feedback of Example 3.2, the measurement ymeas = q1 as well.
Parameters: m1 = 1 kg, m2 = 0.5 kg, k = 2 N/m, b = 0.3 N s/m; x0 and the Euler
sample time Ts = 0.1 s of (3.62) are ``X0`` and ``TS_S``.

Deviation from the printed (3.65): the thesis prints Bcont = [0 0 0 1]^T, which
is (3.64) only if m2 = 1 kg; this module follows (3.64), Bcont = [0 0 0 1/m2]^T,
so that u is the force f in newtons (with m2 = 0.5 kg the input gain is twice
the printed one; D1cont = [0 1/m1 0 0]^T equals the printed one since m1 = 1 kg).
``printed_B=True`` builds the printed (3.65) instead, for comparison.

The thesis describes the flexible mode as "damped natural frequency 2.45 rad/s,
damping ratio 7.5%".  The eigenvalues of Acont are 0, 0 (rigid-body motion) and
those of the relative mode, omega_n^2 = k (1/m1 + 1/m2) = 6 rad^2/s^2 and
2 zeta omega_n = b (1/m1 + 1/m2): |lambda| = omega_n = 2.449 rad/s matches the
2.45, but zeta = 0.184, not 0.075.  The plant is linear: no SDC singularity.
"""

from __future__ import annotations

import numpy as np

from .base import PseudoLinearModel, lti_model

#: Initial state of Examples 3.1 and 3.2 [m, m/s, m, m/s].
X0 = np.array([0.2, 0.0, -0.1, 0.0])
#: Euler sample time of (3.62) used by Examples 3.1 and 3.2.
TS_S = 0.1
#: Command output yr = q1, also the measurement of Example 3.2.
H = np.array([[1.0, 0.0, 0.0, 0.0]])


def model(*, m1_kg: float = 1.0, m2_kg: float = 0.5, k_n_per_m: float = 2.0,
          b_n_s_per_m: float = 0.3, printed_B: bool = False) -> PseudoLinearModel:
    """The continuous-time two-mass system (3.65), defaults from Example 3.1.

    ``printed_B``: Bcont = [0 0 0 1]^T as printed, instead of (3.64)'s [0 0 0 1/m2]^T.
    """
    if not (m1_kg > 0 and m2_kg > 0):
        raise ValueError(f"masses must be positive, got m1_kg={m1_kg}, m2_kg={m2_kg}")
    k1, b1, k2, b2 = k_n_per_m / m1_kg, b_n_s_per_m / m1_kg, k_n_per_m / m2_kg, b_n_s_per_m / m2_kg
    A = [[0.0, 1.0, 0.0, 0.0],
         [-k1, -b1, k1, b1],
         [0.0, 0.0, 0.0, 1.0],
         [k2, b2, -k2, -b2]]
    return lti_model("two_mass", A, [0.0, 0.0, 0.0, 1.0 if printed_B else 1.0 / m2_kg],
                     D1=[0.0, 1.0 / m1_kg, 0.0, 0.0], H=H, C=H,
                     state_names=("q1_m", "q1dot_mps", "q2_m", "q2dot_mps"),
                     input_names=("f_n",), disturbance_names=("d_n",),
                     params=dict(m1_kg=m1_kg, m2_kg=m2_kg, k_n_per_m=k_n_per_m,
                                 b_n_s_per_m=b_n_s_per_m))
