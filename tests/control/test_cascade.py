"""The cascade's compiled step is its plain definition run with the two Tracking policies."""

import math

import numpy as np
import pytest

from flightfaux import scenarios
from flightfaux.apps.flight import fly
from flightfaux.autopilot import dual_loop
from flightfaux.control import tracking
from flightfaux.control.policy import Observation
from flightfaux.control.tracking import Tracking
from flightfaux.models.tactical_uav.parameters import TacticalUAV, isa_density_kgpm3
from flightfaux.models.tactical_uav.state import STATE_SIZE
from flightfaux.models.tactical_uav.state import StateIndex as S
from flightfaux.scenarios.maneuvers.coordinated_turn import roll_in

P = TacticalUAV()
ALT_M = 1000.0
RHO = isa_density_kgpm3(ALT_M)
DT = 1.0 / 120.0


def observations(steps: int):
    """Turn-entry commands and flight states scattered about them, as turbulence would."""
    bank = math.atan(40.0 ** 2 / (P.g_mps2 * 200.0))
    phi, psi = roll_in(P, steps, DT, 40.0, 0.0, bank, 0.0)
    table = dual_loop.reference_table(P, RHO, phi, psi, np.full(steps, ALT_M), 40.0)
    rng = np.random.default_rng(1)
    for k in range(steps):
        y = np.zeros(STATE_SIZE)
        y[S.u:S.r + 1] = np.concatenate([[40.0], table[k, 4:9]]) + rng.normal(
            0, [0.5, 0.3, 0.3, 0.02, 0.02, 0.02])
        y[S.phi:S.h_m + 1] = table[k, :4] + rng.normal(0, [0.02, 0.01, 0.01, 1.0])
        u, v, w = y[S.u:S.w + 1]
        y[S.alpha_rad], y[S.beta_rad] = math.atan2(w, u), math.asin(v / math.sqrt(u * u + v * v + w * w))
        yield Observation(k, k * DT, y, y, table[k], np.zeros(0))


def counting_policy_calls(monkeypatch):
    """Count Tracking.__call__ per policy: the plain path's loop steps."""
    calls: dict[int, int] = {}
    call = Tracking.__call__

    def counted(self, obs):
        calls[id(self)] = calls.get(id(self), 0) + 1
        return call(self, obs)

    monkeypatch.setattr(Tracking, "__call__", counted)
    return calls


@pytest.mark.parametrize("kind, update_every", [("sdre", 1), ("fpre", 1), ("sdre", 4)])
def test_compiled_step_equals_the_plain_one(kind, update_every, monkeypatch):
    calls = counting_policy_calls(monkeypatch)
    compiled = dual_loop.autopilot(kind, P, RHO, DT, update_every=update_every)
    plain = dual_loop.autopilot(kind, P, RHO, DT, update_every=update_every, compiled=False)
    steps = 40
    for obs in observations(steps):
        ua, ub = compiled(obs), plain(obs)
        # The same kernels on the same inputs, composed once compiled and once from Python:
        # inlining may reorder a few roundings.
        np.testing.assert_allclose(ua, ub, rtol=1e-11, atol=1e-12)
        # The diagnostics: the inner loop's reference as tight as u (it is computed before
        # any Riccati arithmetic), the norms of P and K as P and K below, saturation exactly.
        da, db, nr = compiled.state.diag, plain.state.diag, len(compiled.link.reference_names)
        np.testing.assert_allclose(da[:nr], db[:nr], rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(da[nr:-1], db[nr:-1], rtol=1e-10, atol=1e-12)
        assert da[-1] == db[-1]
    for a, b in ((compiled.inner, plain.inner), (compiled.outer, plain.outer)):
        scale = np.abs(b.P).max()  # entries that are zero up to rounding, relative to P
        np.testing.assert_allclose(a.P, b.P, rtol=1e-10, atol=1e-13 * scale)
        np.testing.assert_allclose(a.K, b.K, rtol=1e-10, atol=1e-12)
        assert a.solves == b.solves
        if kind == "fpre":
            np.testing.assert_allclose(a.g, b.g, rtol=1e-10, atol=1e-12)
        # The plain path stepped through Tracking.__call__ every step, the compiled one never.
        assert id(a) not in calls and calls[id(b)] == steps
    # The states moved: SDRE solved at every update step (k = 0, u, 2u, ...), FPRE once.
    expected = -(-steps // update_every) if kind == "sdre" else 1
    assert compiled.inner.solves == expected


def test_gains_are_held_between_updates():
    ap = dual_loop.autopilot("sdre", P, RHO, DT, update_every=60)
    seen = []
    for obs in observations(121):
        ap(obs)
        seen.append(ap.inner.K.copy())
    # 2 Hz at 120 Hz: new gains at k = 0, 60, 120 only, though the state moves every step.
    changes = [k for k in range(1, 121) if not np.array_equal(seen[k], seen[k - 1])]
    assert changes == [60, 120]


def test_a_step_that_cannot_finish_leaves_both_loops_as_they_were():
    ap = dual_loop.autopilot("fpre", P, RHO, DT)
    obs = next(observations(1))
    u, status = ap.kernels()[0](ap.state, obs.k, obs.t, obs.y, obs.r, obs.d)
    # No P yet: the outer loop asks for one, and nothing is taken.
    assert status == 100 + tracking.NEED_P
    assert ap.outer.P is None and ap.inner.P is None and ap.inner.K is None
    ap(obs)  # the policy mends it: both CAREs solved from scratch, then the step taken
    assert ap.outer.P is not None and ap.inner.g is not None


@pytest.mark.parametrize("controller", ["sdre", "fpre"])
def test_a_flight_flies_the_same_compiled_and_plain(controller, tmp_path):
    s = scenarios.load("coordinated-turn-turbulent").replace(
        flight={"duration_s": 4.0, "settle_s": 1.0}, maneuver={"start_s": 0.5},
        controller={"kind": controller})
    a = fly(s, tmp_path / "compiled")
    b = fly(s, tmp_path / "plain", compiled=False)
    assert a["completed"] and b["completed"]
    ra = np.loadtxt(tmp_path / "compiled" / "telemetry.csv", delimiter=",", skiprows=1)
    rb = np.loadtxt(tmp_path / "plain" / "telemetry.csv", delimiter=",", skiprows=1)
    assert ra.shape == rb.shape == (80, ra.shape[1])
    # 4 s of a closed loop in turbulence: round-off differences stay at round-off (the
    # telemetry is written to 12 digits).
    np.testing.assert_allclose(ra, rb, rtol=1e-9, atol=1e-9)
    for key in ("altitude_error_max_m", "sideslip_max_deg", "bank_error_rms_deg"):
        assert a[key] == pytest.approx(b[key], rel=1e-8)
