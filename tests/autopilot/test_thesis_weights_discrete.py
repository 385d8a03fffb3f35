"""The thesis's weights (7.46)-(7.49) in a discrete-time design: each loop's gains from the DARE
of its zero-order-hold model, on the sampled aircraft (flightfaux/apps/thesis_flights.py)."""

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from flightfaux.apps import thesis_flights
from flightfaux.autopilot import dual_loop
from flightfaux.models.tactical_uav import sdc

# THESIS: (7.46)-(7.49) as printed; READING: what weights = "thesis" flies (1.5e3 on p q r).
THESIS, FLIGHTFAUX = dual_loop.THESIS_WEIGHTS, dual_loop.WEIGHT_SETS["flightfaux"]
READING = dual_loop.WEIGHT_SETS["thesis"]


def loop_models(point):
    """(A, B, D1) of the outer and inner loop models at the trim, as the autopilot builds them."""
    x0 = point.x0
    outer = dual_loop.outer_matrices(x0[6:], x0[:1], np.zeros(0))
    inner = dual_loop.inner_matrices(x0[:6], np.zeros(0),
                                     sdc.sdc_constants(point.params, point.rho_kgpm3))
    return {"out": outer, "in": inner}


def scipy_discrete_gain(A, B, D1, R1, R2, dt_s):
    """K = -(R2 + Bd^T P Bd)^-1 Bd^T P Ad from scipy's ZOH and DARE solver (5.23)-(5.24)."""
    n, m = B.shape
    BD = np.hstack([B, D1])
    Ad, BD, *_ = scipy.signal.cont2discrete((A, BD, np.eye(n), np.zeros_like(BD)), dt_s)
    Bd, Dd = BD[:, :m], BD[:, m:]
    P = scipy.linalg.solve_discrete_are(Ad, Bd, np.diag(R1), np.diag(R2))
    K = -np.linalg.solve(np.diag(R2) + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
    return K, Ad, Bd, Dd


def long_horizon_first_input(Ad, Bd, Dd, R1, R2, x0, r, d, steps):
    """u_0 of the finite-horizon tracking problem min sum_{k=1..N} (r - x_k)^T R1 (r - x_k) +
    sum_{k=0..N-1} u_k^T R2 u_k under x+ = Ad x + Bd u + Dd d, solved as one least-squares
    problem over all the inputs: independent of any Riccati or g recursion.  As N grows it
    tends to the steady tracker's K x0 + Kr r + Kd d."""
    n, m = Bd.shape
    free = np.zeros((steps, n))            # x_k with u = 0
    lift = np.zeros((steps, n, steps * m))  # dx_k / dU
    x, G = x0, np.zeros((n, steps * m))
    for k in range(steps):
        x = Ad @ x + Dd @ d
        G = Ad @ G
        G[:, k * m:(k + 1) * m] += Bd
        free[k], lift[k] = x, G
    w1, w2 = np.sqrt(np.asarray(R1)), np.sqrt(np.asarray(R2))
    rows = np.vstack([(w1[:, None] * lift).reshape(steps * n, -1),
                      np.kron(np.eye(steps), np.diag(w2))])
    rhs = np.concatenate([(w1 * (r - free)).ravel(), np.zeros(steps * m)])
    return np.linalg.lstsq(rows, rhs, rcond=None)[0][:m]


@pytest.mark.parametrize("loop, hz, weights, steps", [
    # Horizons of 200 and 1000 steps: the slowest closed-loop modes are 0.79 (outer, 120 Hz)
    # and 0.95 (inner, 20 Hz) a step, so the horizon's effect on u_0 is below 1e-20 of it.
    ("out", 120.0, THESIS, 200), ("in", 20.0, THESIS, 1000)])
def test_the_discrete_tracking_gains_are_the_long_horizon_optimum(loop, hz, weights, steps):
    point = thesis_flights.trim_point()
    A, B, D1 = loop_models(point)[loop]
    R1, R2 = getattr(weights, f"R1_{loop}"), getattr(weights, f"R2_{loop}")
    dt = 1.0 / hz
    K, Kr, Kd = thesis_flights.loop_gains(A, B, D1, R1, R2, dt)
    K_scipy, Ad, Bd, Dd = scipy_discrete_gain(A, B, D1, R1, R2, dt)
    # Two backward-stable DARE solvers on the same problem: 1e-8 of the gain's size (the
    # inner loop's problem has weights spanning 1e-3 to 4e6, which costs digits).
    np.testing.assert_allclose(K, K_scipy, atol=1e-8 * np.abs(K_scipy).max())
    rng = np.random.default_rng(7)
    x0, r, d = (rng.normal(size=n) for n in (A.shape[0], A.shape[0], D1.shape[1]))
    u0 = long_horizon_first_input(Ad, Bd, Dd, np.array(R1), np.array(R2), x0, r, d, steps)
    # The least squares' conditioning (weights over 10 decades) leaves ~1e-7 of the inputs.
    np.testing.assert_allclose(K @ x0 + Kr @ r + Kd @ d, u0, atol=1e-6 * np.abs(u0).max())


def test_the_discrete_tracking_gains_tend_to_the_continuous_ones():
    # As dt -> 0 the discrete Kr, Kd tend to (5.60)-(5.61), here from scipy's CARE.  At 1e-5 s
    # the fastest pole of flightfaux's weights (25 rad/s) moves by |lambda| dt = 2.5e-4: 1e-3.
    point = thesis_flights.trim_point()
    for loop, (A, B, D1) in loop_models(point).items():
        R1, R2 = (np.diag(getattr(FLIGHTFAUX, f"{w}_{loop}")) for w in ("R1", "R2"))
        P = scipy.linalg.solve_continuous_are(A, B, R1, R2)
        M = np.linalg.inv(A.T - P @ B @ np.linalg.solve(R2, B.T))
        continuous = (-np.linalg.solve(R2, B.T @ P), -np.linalg.solve(R2, B.T @ M @ R1),
                      np.linalg.solve(R2, B.T @ M @ P @ D1))
        discrete = thesis_flights.loop_gains(A, B, D1, np.diag(R1), np.diag(R2), 1e-5)
        for ours, theirs in zip(discrete, continuous):
            np.testing.assert_allclose(ours, theirs, atol=1e-3 * np.abs(theirs).max())


@pytest.mark.parametrize("weights, step", [(THESIS, 1e-8), (FLIGHTFAUX, 1e-4)])
def test_the_frozen_gain_loop_is_the_autopilot_as_flown(weights, step):
    # cascade_eigenvalues linearises thesis_flights.flightfaux_loop; it must be the LQR
    # autopilot's own u(x), at the trim and off it by ``step`` (small enough that the
    # thesis's gains leave the policy's inputs within their limits; u moves by ~1e-3).
    # Tolerances: the sums K x + Kr r + Kd d hold terms up to ~1e7 (gains to 1e4 on h of
    # 1e3 m) that cancel, so ~1e-8 of rounding: 1e-9 relative on u, 1e-4 on its move.
    point = thesis_flights.trim_point()
    law = thesis_flights.flightfaux_loop(weights, point)
    policy = dual_loop.autopilot("lqr", point.params, point.rho_kgpm3, 1e-3, weights=weights,
                                 compiled=False)
    u0 = policy(thesis_flights._observation(point.x0, point.reference, 0))  # solves at the trim
    np.testing.assert_allclose(law(point.x0), u0, rtol=1e-9, atol=1e-9 * np.abs(u0).max())
    rng = np.random.default_rng(3)
    for _ in range(3):
        x = point.x0 + step * rng.normal(size=10)
        du = policy(thesis_flights._observation(x, point.reference, 1)) - u0
        assert np.abs(du).max() > 1e-4
        np.testing.assert_allclose(law(x) - law(point.x0), du, atol=1e-4 * np.abs(du).max())


def test_the_discrete_design_with_the_thesis_weights_is_unstable_at_every_rate():
    for loop in ("flightfaux", "thesis"):
        radii = thesis_flights.spectral_radii(THESIS, loop)
        rho = np.array(list(radii.values()))
        # 1.33 at 120 Hz down to 1.046 at 6 kHz: at least 0.04 outside the unit circle, where
        # the central differences' error (~1e-4 rad/s, i.e. 1e-4 dt) cannot bring it back.
        assert list(radii) == ["120", "240", "500", "1000", "6000"]
        assert rho.min() > 1.04 and rho[0] == pytest.approx(1.3266, abs=1e-3)
        # Faster sampling leaves less of the design's discretisation: the radius falls
        # towards exp(308 dt) of the continuous cascade's root (1.053 at 6 kHz).
        assert np.all(np.diff(rho) < 0)
        assert 1.0 < rho[-1] < np.exp(308.34 / 6000.0)
    # The method's check: flightfaux's weights are stable at every rate, and so is the reading
    # weights = "thesis" flies; the sampled loop's slowest mode, log(rho)/dt, tends to the
    # continuous cascade's (-0.023 and -0.087 rad/s) as dt -> 0.  The discrete design moves
    # it by O(dt) (0.7 dt rad/s for the reading, whose inner loop's -1645 rad/s is sampled at
    # |lambda| dt = 14 at 120 Hz), so the tolerance is 1e-3 + dt rad/s.
    for weights in (FLIGHTFAUX, READING):
        continuous = thesis_flights.cascade_eigenvalues(weights).real.max()
        assert continuous < -0.02
        for hz, rho in thesis_flights.spectral_radii(weights).items():
            assert rho < 1.0
            assert np.log(rho) * float(hz) == pytest.approx(continuous, abs=1e-3 + 1 / float(hz))


def test_readings_of_the_weights():
    found = thesis_flights.readings()
    # Largest real parts in rad/s, far from zero against the differences' ~1e-4 rad/s.
    assert found["as printed"]["flightfaux"] > 300 and found["as printed"]["thesis"] > 300
    # An exponent's sign: p q r weighted 1.5e3 in R2,out makes both dual loops stable; it is
    # what weights = "thesis" flies.
    assert thesis_flights.READINGS["rates 1.5e3"][1] == READING
    assert found["rates 1.5e3"]["flightfaux"] < -0.05 and found["rates 1.5e3"]["thesis"] < -0.05
    # Every entry inverted: unstable either way.
    assert found["inverses"]["flightfaux"] > 1.0 and found["inverses"]["thesis"] > 1.0
    # R2,out read in the order [p q r u v w]: the thesis's own loop is stable (-0.016 rad/s),
    # flightfaux's, which has no u input, is not (+0.29 rad/s).
    assert found["inputs [p q r u v w]"]["thesis"] < -0.01
    assert found["inputs [p q r u v w]"]["flightfaux"] > 0.2
