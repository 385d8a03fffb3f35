"""Random flight states inside the UAV's envelope, shared by the aircraft tests."""

import math

import numpy as np

from flightfaux.models.tactical_uav.parameters import TacticalUAV

P = TacticalUAV()


def envelope_states(n, seed):
    """(x, controls): x = [u v w p q r phi theta psi h] with 18-83 m/s, |alpha|, |beta| <= 15 deg,
    rates <= 1 rad/s, |phi| <= 60 deg, |theta| <= 30 deg, 500-1500 m; controls anywhere in limits."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        V = rng.uniform(18.0, 83.0)
        alpha, beta = rng.uniform(-0.26, 0.26, 2)
        uvw = V * np.array([math.cos(alpha) * math.cos(beta), math.sin(beta),
                            math.sin(alpha) * math.cos(beta)])
        x = np.concatenate([uvw, rng.uniform(-1, 1, 3), rng.uniform([-1.05, -0.52, -3, 500],
                                                                      [1.05, 0.52, 3, 1500])])
        yield x, rng.uniform(P.controls_min, P.controls_max)
