"""Examples 5.1-5.5 (SDRE): the thesis's claims, checked against independent mathematics.

Every SDRE step solves a DARE or CARE (0.3-3 ms, with load), so the runs here
are shortened where the thesis's horizon would take more than a few seconds;
each such test says so and why the shorter horizon still shows the claim.
"""

import json

import numpy as np
import pytest
import scipy.linalg as sla

from flightfaux.apps.claims import REGULATION_FRACTION, TRACKING_FRACTION, TRACKING_WINDOW
from flightfaux.apps.examples import ch5
from flightfaux.apps.examples.registry import run_example
from flightfaux.models import rtac
from flightfaux.models import van_der_pol as vdp

MU, TS = 0.15, vdp.TS_S


def vdp_truth():
    return vdp.model().euler(vdp.TS_S)


def vdp_sdc_by_hand(name, x):
    """(5.27)-(5.29) written out again from (5.26) with mu = 0.15, then Euler (3.62)."""
    x1, x2 = x
    Ac = {"A1": [[0, 1], [-1, MU * (1 - x1 ** 2)]],
          "A2": [[0, 1], [-(1 + MU * x1 * x2), MU]],
          "AJ": [[0, 1], [-(1 + 2 * MU * x1 * x2), MU * (1 - x1 ** 2)]]}[name]
    return np.eye(2) + TS * np.array(Ac, dtype=float), TS * np.array([[0.0], [1.0]])


@pytest.mark.parametrize("sdc", ch5.VDP_SDCS)
def test_5_1_first_input_is_the_discrete_lq_gain_at_x0(sdc):
    tr = ch5.stabilise(vdp_truth(), sdc, "sdre", ch5.Weights(ch5.VDP_R1, 0.1), 1, x0=vdp.X0)
    A, B = vdp_sdc_by_hand(sdc, vdp.X0)
    P = sla.solve_discrete_are(A, B, ch5.VDP_R1, np.array([[0.1]]))
    K = -np.linalg.solve(B.T @ P @ B + 0.1, B.T @ P @ A)  # (5.23)
    assert np.allclose(tr.u[0], K @ vdp.X0, rtol=1e-9)  # two DARE solvers agree to ~1e-12


@pytest.mark.parametrize("sdc", ch5.VDP_SDCS)
def test_5_1_sdre_stabilises_the_van_der_pol_oscillator(sdc):
    # The thesis's 1000 steps, judged as every regulator is (claims.REGULATION_FRACTION).
    tr = ch5.stabilise(vdp_truth(), sdc, "sdre", ch5.Weights(ch5.VDP_R1, 0.1), ch5.VDP_FULL_STEPS,
                       x0=vdp.X0)
    norms = np.linalg.norm(tr.x, axis=1)
    assert tr.completed
    assert norms[-1] < REGULATION_FRACTION * norms[0]
    assert norms[-1] < norms[800] < norms[600]  # still decaying, not settling on a cycle


@pytest.mark.parametrize("sdc", ch5.VDP_SDCS)
def test_5_1_the_largest_input_is_the_first_set_by_the_dare_at_x0(sdc):
    # Fig. 5.1 shows inputs near -250 and x2 near -20.  The run's largest |u| is its first,
    # fixed by scipy's DARE at x0 alone, and it is five times smaller.
    tr = ch5.stabilise(vdp_truth(), sdc, "sdre", ch5.Weights(ch5.VDP_R1, 0.1), 300, x0=vdp.X0)
    A, B = vdp_sdc_by_hand(sdc, vdp.X0)
    P = sla.solve_discrete_are(A, B, ch5.VDP_R1, np.array([[0.1]]))
    u0 = (-np.linalg.solve(B.T @ P @ B + 0.1, B.T @ P @ A) @ vdp.X0)[0]  # (5.23)
    assert np.max(np.abs(tr.u)) == pytest.approx(abs(u0), rel=1e-9)  # two DARE solvers agree
    assert abs(u0) < 50.0 and np.min(tr.x[:, 1]) > -3.0  # against Fig. 5.1's 250 and -20


def _tradeoff(kind, R2_values, steps, output):
    V = dict(V1=ch5.VDP_V1, V2=ch5.VDP_V2) if output else {}
    _, table = ch5.pareto_sweep(vdp_truth(), kind, ch5.VDP_SDCS, ch5.VDP_R1, steps, x0=vdp.X0,
                                tol=ch5.VDP_TOL, R2_values=R2_values, **V)
    for sdc, rows in table.items():
        assert all(r["converged"] for r in rows), sdc
        Js, Jc = np.array([r["Js"] for r in rows]), np.array([r["Jc"] for r in rows])
        assert np.all(np.diff(Js) > 0) and np.all(np.diff(Jc) < 0), sdc


def test_5_1_pareto_state_cost_rises_and_control_cost_falls_with_R2():
    # Every model over 600 steps, by which each is below the tolerance: Js and Jc are within
    # 1 % of their 1000-step values (the tail adds ~0); three R2 values a decade apart span
    # most of the thesis's range (the example sweeps ten).
    _tradeoff("sdre", (0.01, 0.1, 1.0), 600, output=False)


def test_5_3_pareto_state_cost_rises_and_control_cost_falls():
    # Output feedback, every model, 700 of 1500 steps: by then the state is below the
    # regulation tolerance for every R2 here, and the rest of the run adds < 1 % to Js, Jc.
    _tradeoff("sdre", (0.01, 0.1, 1.0), 700, output=True)


@pytest.mark.parametrize("sdc", ch5.VDP_SDCS)
def test_5_3_output_feedback_sdre_stabilises_from_a_zero_estimate(sdc):
    # 700 of 1500 steps (two DAREs per step): state and estimate are both below the
    # regulation tolerance, and the rest of the thesis's horizon only continues the decay.
    w = ch5.Weights(ch5.VDP_R1, 1.0, ch5.VDP_V1, ch5.VDP_V2)
    tr = ch5.stabilise(vdp_truth(), sdc, "sdre", w, 700, x0=vdp.X0)
    assert tr.completed
    assert np.linalg.norm(tr.x[-1]) < ch5.VDP_TOL
    assert tr.diagnostics["xhat_norm"][-1] < ch5.VDP_TOL
    assert np.allclose(tr.y[:, 0], tr.x[:-1, 0])  # the compensator was fed q only


def undetectable_modes(A, C):
    """Eigenvalues of A with |lambda| >= 1 that C does not see (PBH rank test)."""
    n = A.shape[0]
    bad = []
    for lam in np.linalg.eigvals(A):
        if abs(lam) >= 1 - 1e-12:
            s = np.linalg.svd(np.vstack([lam * np.eye(n) - A, C]), compute_uv=False)
            if s[-1] < 1e-9 * s[0]:  # rank-deficient to rounding
                bad.append(lam)
    return bad


@pytest.mark.parametrize("sdc", ch5.RTAC_SDCS)
def test_5_4_cart_only_the_arm_is_undetectable_at_the_zero_estimate(sdc):
    m = rtac.model(C=rtac.C_CART).euler(rtac.TS_S).using(sdc)
    xbar0 = np.array([rtac.X0[0], 0.0, 0.0, 0.0])  # xhat0 = 0 with the measured cart position
    assert undetectable_modes(m.A(xbar0), rtac.C_CART)
    assert undetectable_modes(m.A(np.zeros(4)), rtac.C_CART)  # and at the origin itself


def test_pbh_helper_finds_exactly_the_unseen_unstable_mode():
    A = np.diag([1.0, 0.5, 1.2])
    assert undetectable_modes(A, np.array([[0.0, 1.0, 1.0]])) == [1.0]
    assert undetectable_modes(A, np.array([[1.0, 0.0, 1.0]])) == []


def test_5_4_cart_only_A1_is_undetectable_everywhere():
    # In A1 no equation contains x3 (its column is zero): x3 is never seen through the cart.
    m = rtac.model(C=rtac.C_CART).euler(rtac.TS_S).using("A1")
    rng = np.random.default_rng(0)
    for x in rng.uniform(-2, 2, size=(20, 4)):
        assert undetectable_modes(m.A(x), rtac.C_CART)


def test_5_4_cart_only_output_feedback_sdre_fails_for_every_model():
    _, weights = ch5.rtac_output_cases("sdre")["cart"]
    truth = rtac.model(C=rtac.C_CART).euler(rtac.TS_S)
    for sdc, w in weights.values():
        tr = ch5.stabilise(truth, sdc, "sdre", w, 50, x0=rtac.X0)
        v = ch5.cart_variant(tr, w.R1, ch5.CART_TOL)
        assert not v["converged"] and "DARE" in tr.failure


@pytest.mark.parametrize("case", ["arm", "cart+arm"])
def test_5_4_with_the_arm_measured_the_compensator_is_locally_stabilising(case):
    # Every SDC and AJ: the compensator (5.47)-(5.48) linearised at the origin, where
    # every SDC equals the Jacobian, built with scipy's own DARE solver.
    C, weights = ch5.rtac_output_cases("sdre")[case]
    m = rtac.model(C=C).euler(rtac.TS_S)
    A, B = m.A(np.zeros(4)), m.B(np.zeros(4))
    for sdc, w in weights.values():
        assert np.allclose(m.using(sdc).A(np.zeros(4)), A)
        R2, V2 = np.atleast_2d(w.R2), np.atleast_2d(w.V2)
        P = sla.solve_discrete_are(A, B, w.R1, R2)
        Q = sla.solve_discrete_are(A.T, C.T, w.V1, V2)
        K = -np.linalg.solve(B.T @ P @ B + R2, B.T @ P @ A)  # (5.23)
        F = A @ Q @ C.T @ np.linalg.inv(C @ Q @ C.T + V2)  # (5.45)
        loop = np.block([[A, B @ K], [F @ C, A + B @ K - F @ C]])
        assert np.max(np.abs(np.linalg.eigvals(loop))) < 1 - 1e-6  # strictly inside


@pytest.mark.parametrize("case", ["arm", "cart+arm"])
def test_5_4_output_feedback_sdre_with_the_arm_measured_stabilises_the_rtac(case):
    # A1 (A1-A4 end alike, two DAREs per step) over the thesis's 10000 steps.  The norm is then
    # at a tenth of ||x0|| and falling tenfold in 5000 steps; with the compensator strictly
    # stable at the origin (test above) that decay goes on to zero (the example runs 80000
    # steps and ends below 1e-8; AJ of the arm case, weighting the cart by 1, needs ~75000).
    C, weights = ch5.rtac_output_cases("sdre")[case]
    sdc, w = weights["A1"]
    tr = ch5.stabilise(rtac.model(C=C).euler(rtac.TS_S), sdc, "sdre", w, ch5.RTAC_THESIS_STEPS,
                       x0=rtac.X0)
    assert tr.completed and tr.diagnostics["Q_failures"][-1] == 0
    norms = np.linalg.norm(tr.x, axis=1)
    assert norms[-1] < 0.15 * norms[0]
    assert norms[-1] < 0.2 * norms[5000]  # decaying, not a limit cycle


@pytest.mark.parametrize("sdc, q, R2, steps", [("A3", 1e3, 1.0, 6000), ("AJ", 100.0, 5.0, 15000)])
def test_5_2_full_state_sdre_stabilises_the_rtac(sdc, q, R2, steps):
    # A3 (A1-A4 alike; one DARE per step) is below the regulation tolerance by 6000 steps;
    # the Jacobian AJ, weighting the cart ten times less, by 15000 (the thesis shows 10000,
    # where AJ is at 8 % of ||x0||).  Every DARE was solvable.
    truth = rtac.model().euler(rtac.TS_S)
    tr = ch5.stabilise(truth, sdc, "sdre", ch5.rtac_weights(q, R2), steps, x0=rtac.X0)
    assert tr.completed and tr.diagnostics["P_failures"][-1] == 0
    assert np.linalg.norm(tr.x[-1]) < ch5.RTAC_TOL


def static_optimum(x, r, d, R1, R2):
    """(x, u) minimising R1 (r - Hx)^2 + R2 u^2 subject to A1(x) x + B u + D1 d = 0: the KKT system."""
    m = vdp.model()
    A, B, D1, H = m.A_continuous(x, 0.0, "A1"), m.B_continuous(x), m.D1_continuous(x), vdp.H
    KKT = np.block([[R1 * H.T @ H, np.zeros((2, 1)), A.T],
                    [np.zeros((1, 2)), np.array([[R2]]), B.T],
                    [A, B, np.zeros((2, 2))]])
    rhs = np.concatenate([R1 * r * H[0], [0.0], -d * D1[:, 0]])
    sol = np.linalg.solve(KKT, rhs)
    return sol[:2], sol[2]


def test_5_5_step_tracking_settles_on_the_static_optimum_not_on_zero_error():
    tr = ch5.tracking_run(ch5.step_command, ch5.step_disturbance, 1.0, 0.01, ch5.STEP_HORIZON_S)
    assert tr.completed
    before = np.searchsorted(tr.t, 10.0) - 1  # the last sample before the disturbance
    for k, d in ((before, 0.0), (tr.steps - 1, 1.0)):
        x_opt, u_opt = static_optimum(tr.x[k], 1.0, d, 1.0, 0.01)
        # ~9 s after each step with closed-loop poles at -2.2 +- 2.2j: transients < 1e-7.
        assert np.allclose(tr.x[k], x_opt, atol=1e-6)
        assert np.isclose(tr.u[k, 0], u_opt, atol=1e-6)
        # The law has no integral action: about R2 / (R1 + R2) of the command remains.
        assert np.isclose(tr.z[k, 0], 0.01 / 1.01, rtol=0.01)  # mu (1 - x1^2) d adds < 0.5 %
    # ... which is within the tracking tolerance: the step is followed, d rejected.
    assert tr.final_error(TRACKING_WINDOW) < TRACKING_FRACTION


def test_5_5_harmonic_error_is_the_frequency_response_of_the_quasi_static_law():
    # 16 s (one period of r after a 3 s transient) instead of 60 s, without the disturbance,
    # so the error is the command's alone.  The SDC A1 changes little along the run
    # (mu (1 - x1^2) in [0, 0.15]), so the LQ loop frozen at x = 0 predicts z.
    R1, R2, omega = 100.0, 0.01, 0.5
    tr = ch5.tracking_run(ch5.harmonic_command(omega), lambda t: [0.0], R1, R2, 16.0)
    A = np.array([[0.0, 1.0], [-1.0, MU]])
    B, H = np.array([[0.0], [1.0]]), vdp.H
    P = sla.solve_continuous_are(A, B, R1 * H.T @ H, np.array([[R2]]))
    K = -B.T @ P / R2
    Kr = -B.T / R2 @ np.linalg.inv(A.T - P @ B @ B.T / R2) @ H.T * R1  # (5.60)
    Acl = A + B @ K
    Z = 1 - (H @ np.linalg.solve(1j * omega * np.eye(2) - Acl, B @ Kr))[0, 0]
    dZ0 = (H @ np.linalg.matrix_power(np.linalg.inv(Acl), 2) @ B @ Kr)[0, 0]  # dZ/ds at s = 0
    t = tr.t[:-1]
    tail = t > 3.0
    z_pred = np.abs(Z) * np.sin(omega * t[tail] + np.angle(Z))
    amplitude = np.max(np.abs(tr.z[tail, 0]))
    assert np.max(np.abs(tr.z[tail, 0] - z_pred)) < 0.01 * amplitude  # frozen-SDC model error
    # A rate error: |Z(j omega)| is omega |dZ/ds(0)| to first order (the rest is ~ 0.1 %).
    assert np.isclose(np.abs(Z), omega * abs(dZ0), rtol=0.01)


def test_run_example_5_5_writes_summary_and_figures(tmp_path, monkeypatch):
    # Shortened horizons: this checks what run_example writes, not the example's claims.
    monkeypatch.setattr(ch5, "STEP_HORIZON_S", 1.5)
    monkeypatch.setattr(ch5, "HARMONIC_HORIZON_S", 1.0)
    summary = run_example("5.5", tmp_path)
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["example"] == "5.5" and set(on_disk["variants"]) == {"step", "harmonic"}
    for v in on_disk["variants"].values():
        assert {"converged", "final_error", "Js", "Jc"} <= set(v)
    assert summary["figures"] and all((tmp_path / f).is_file() for f in summary["figures"])
