"""The autopilot's compiled step is the two Tracking policies, step for step."""

import math

import numpy as np
import pytest

from flightfaux.models.tactical_uav.parameters import TacticalUAV, isa_density_kgpm3
from flightfaux.autopilot.commands import coordinated_turn
from flightfaux.autopilot.dual_loop import DualLoopAutopilot
from flightfaux.control.tracking import Tracking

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


def counting_policy_calls(monkeypatch):
    """Count Tracking.__call__ per policy: the steps that did not run compiled."""
    calls: dict[int, int] = {}
    call = Tracking.__call__

    def counted(self, obs):
        calls[id(self)] = calls.get(id(self), 0) + 1
        return call(self, obs)

    monkeypatch.setattr(Tracking, "__call__", counted)
    return calls


@pytest.mark.parametrize("kind, update_every", [("sdre", 1), ("fpre", 1), ("sdre", 4)])
def test_compiled_step_equals_the_policies(kind, update_every, monkeypatch):
    calls = counting_policy_calls(monkeypatch)
    compiled = DualLoopAutopilot(kind, P, isa_density_kgpm3(ALT_M), DT, update_every=update_every)
    policies = DualLoopAutopilot(kind, P, isa_density_kgpm3(ALT_M), DT, update_every=update_every)
    policies._compiled = False  # every step through Tracking.__call__
    steps = 40
    for args in states(steps):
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
        # Only the first step (no P yet) went through the compiled autopilot's policies.
        assert calls[id(a)] == 1 and calls[id(b)] == steps
    # The states moved: SDRE solved at every update step (k = 0, u, 2u, ...), FPRE once.
    expected = -(-steps // update_every) if kind == "sdre" else 1
    assert compiled.inner.laws[0].stats.solves == expected


def test_gains_are_held_between_updates():
    ap = DualLoopAutopilot("sdre", P, isa_density_kgpm3(ALT_M), DT, update_every=60)
    seen = []
    for args in states(121):
        ap(*args)
        seen.append(ap.inner.K.copy())
    # 2 Hz at 120 Hz: new gains at k = 0, 60, 120 only, though the state moves every step.
    changes = [k for k in range(1, 121) if not np.array_equal(seen[k], seen[k - 1])]
    assert changes == [60, 120]
