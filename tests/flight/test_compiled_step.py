"""The autopilot's compiled step is the two Tracking policies, step for step."""

import math

import numpy as np
import pytest

from flightfaux.aircraft.parameters import TacticalUAV, isa_density_kgpm3
from flightfaux.autopilot.commands import coordinated_turn
from flightfaux.autopilot.dual_loop import DualLoopAutopilot

P = TacticalUAV()
ALT_M = 1000.0
DT = 1.0 / 120.0


def states(steps: int):
    """Turn-entry commands and flight states scattered about them, as turbulence would."""
    cmd = coordinated_turn(P, steps=steps, dt_s=DT, airspeed_mps=40.0, altitude_m=ALT_M,
                           heading_rad=0.0, radius_m=200.0, start_s=0.0)
    rng = np.random.default_rng(1)
    for k in range(steps):
        x_in = np.concatenate([[40.0], cmd.u_out_ref[k]]) + rng.normal(0, [0.5, 0.3, 0.3, 0.02,
                                                                           0.02, 0.02])
        x_out = cmd.r_out[k] + rng.normal(0, [0.02, 0.01, 0.01, 1.0])
        alpha, beta = math.atan2(x_in[2], x_in[0]), math.asin(x_in[1] / np.linalg.norm(x_in[:3]))
        yield (k, k * DT, x_in, x_out, cmd.r_out[k], cmd.u_out_ref[k], cmd.u_in_ref[k], 40.0,
               alpha, beta)


@pytest.mark.parametrize("kind", ["sdre", "fpre"])
def test_compiled_step_equals_the_policies(kind):
    compiled = DualLoopAutopilot(kind, P, isa_density_kgpm3(ALT_M), DT)
    policies = DualLoopAutopilot(kind, P, isa_density_kgpm3(ALT_M), DT)
    policies._compiled = False  # every step through Tracking.__call__
    for args in states(40):
        (ca, ra, sa), (cb, rb, sb) = compiled(*args), policies(*args)
        # The same compiled kernels on the same inputs; inlining may reorder a few roundings.
        np.testing.assert_allclose(ca, cb, rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(ra, rb, rtol=1e-11, atol=1e-12)
        assert sa == sb
    for a, b in ((compiled.inner, policies.inner), (compiled.outer, policies.outer)):
        scale = np.abs(b.laws[0].P).max()  # entries that are zero up to rounding, relative to P
        np.testing.assert_allclose(a.laws[0].P, b.laws[0].P, rtol=1e-10, atol=1e-13 * scale)
        np.testing.assert_allclose(a.K, b.K, rtol=1e-10, atol=1e-12)
        assert a.laws[0].stats.solves == b.laws[0].stats.solves
        if kind == "fpre":
            np.testing.assert_allclose(a.g, b.g, rtol=1e-10, atol=1e-12)
    # Only the first step (no P yet) went through the policies of the compiled autopilot.
    assert compiled.inner._step == compiled.outer._step == 1 and policies.inner._step == 40
    # The states moved: the gains were recomputed, not held.
    assert compiled.inner.laws[0].stats.solves == (40 if kind == "sdre" else 1)
