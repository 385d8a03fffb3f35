"""Examples 6.1-6.4 (FPRE stabilisation), and the 5.4 / 6.4 contrast, against independent mathematics."""

import json

import numpy as np
import pytest
import scipy.linalg as sla

from flightfaux.apps.examples import ch5
from flightfaux.apps.examples import ch6_stabilisation as ch6
from flightfaux.apps.examples.registry import run_example
from flightfaux.models import rtac
from flightfaux.models import van_der_pol as vdp

from .test_ch5 import _tradeoff, undetectable_modes, vdp_sdc_by_hand


def vdp_truth():
    return vdp.model().euler(vdp.TS_S)


def rtac_case(kind, case, sdc):
    C, weights = ch5.rtac_output_cases(kind)[case]
    return rtac.model(C=C).euler(rtac.TS_S), weights[sdc][1]


@pytest.mark.parametrize("sdc", ch5.VDP_SDCS)
def test_6_1_first_two_inputs_follow_the_difference_riccati_equation_from_identity(sdc):
    R1, R2 = ch5.VDP_R1, 0.1
    tr = ch5.stabilise(vdp_truth(), sdc, "fpre", ch5.Weights(R1, R2), 2, x0=vdp.X0)
    P = np.eye(2)  # P0 = I (Example 6.1)
    for k in range(2):
        A, B = vdp_sdc_by_hand(sdc, tr.x[k])
        G = B.T @ P @ B + R2
        assert np.allclose(tr.u[k], -np.linalg.solve(G, B.T @ P @ A) @ tr.x[k], rtol=1e-10)  # (6.2)
        P = A.T @ P @ A - A.T @ P @ B @ np.linalg.solve(G, B.T @ P @ A) + R1  # (6.3)


@pytest.mark.parametrize("sdc", ch5.VDP_SDCS)
def test_6_1_fpre_stabilises_the_van_der_pol_oscillator(sdc):
    tr = ch5.stabilise(vdp_truth(), sdc, "fpre", ch5.Weights(ch5.VDP_R1, 0.1), ch6.VDP_FULL_STEPS,
                       x0=vdp.X0)
    assert tr.completed
    assert np.linalg.norm(tr.x[-1]) < 1e-4 * np.linalg.norm(vdp.X0)  # 15 s of a loop decaying ~e^-1.2t
    assert np.max(np.abs(tr.u)) < 25.0  # Fig. 6.1's inputs stay within -25..15


def test_6_1_pareto_state_cost_rises_and_control_cost_falls_with_R2():
    # Three of the example's ten R2 values, a decade apart, over 800 of 1500 steps
    # (the state is below the tolerance by then and the tail adds < 1 % to the costs).
    _tradeoff("fpre", (0.01, 0.1, 1.0), 800, output=False)


def _steady_lqg_costs(R2):
    """Js, Jc of (2.94)-(2.95) for x0 = [3, 2], xhat0 = 0 under steady LQG gains on the Van der
    Pol oscillator linearised at the origin (Euler, (3.62)): two discrete Lyapunov equations."""
    A = np.eye(2) + vdp.TS_S * np.array([[0.0, 1.0], [-1.0, 0.15]])
    B, C = vdp.TS_S * np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]])
    Q = sla.solve_discrete_are(A.T, C.T, ch5.VDP_V1, np.array([[ch5.VDP_V2]]))
    F = A @ Q @ C.T / (C @ Q @ C.T + ch5.VDP_V2)  # (5.45)
    P = sla.solve_discrete_are(A, B, ch5.VDP_R1, np.array([[R2]]))
    K = -np.linalg.solve(B.T @ P @ B + R2, B.T @ P @ A)  # (5.23)
    loop = np.block([[A, B @ K], [F @ C, A + B @ K - F @ C]])
    x0 = np.array([3.0, 2.0, 0.0, 0.0])
    Ls = sla.solve_discrete_lyapunov(loop.T, sla.block_diag(ch5.VDP_R1, np.zeros((2, 2))))
    G = np.hstack([np.zeros((1, 2)), K])
    return x0 @ Ls @ x0, x0 @ sla.solve_discrete_lyapunov(loop.T, G.T @ G) @ x0


def test_6_3_output_feedback_costs_flatten_where_steady_lqg_costs_keep_trading():
    # The thesis's Fig. 6.5 draws tradeoff curves.  The steady LQG loop does trade, Jc over
    # 40-fold across the range ...
    R2s = (0.01, 1.0, 2.0, 5.0, 10.0)
    lqg = np.array([_steady_lqg_costs(R2) for R2 in R2s])
    assert np.all(np.diff(lqg[:, 0]) > 0) and np.all(np.diff(lqg[:, 1]) < 0)
    assert lqg[0, 1] > 40 * lqg[-1, 1]
    # ... but the FPRE from P0 = Q0 = I, xhat0 = 0 (A1, the thesis's 2000 steps) hardly feels
    # R2: Jc changes about twofold, and Js dips between R2 = 1 and 5.
    w = {R2: ch5.Weights(ch5.VDP_R1, R2, ch5.VDP_V1, ch5.VDP_V2) for R2 in R2s}
    runs = {R2: ch5.stabilise(vdp_truth(), "A1", "fpre", w[R2], ch6.VDP_OUTPUT_STEPS, x0=vdp.X0)
            for R2 in R2s}
    Js = {R2: tr.state_cost(ch5.VDP_R1) for R2, tr in runs.items()}
    Jc = {R2: tr.control_cost() for R2, tr in runs.items()}
    assert Jc[0.01] < 3 * Jc[10.0]
    assert Js[5.0] < Js[1.0]


@pytest.mark.parametrize("sdc", ch5.VDP_SDCS)
def test_6_3_output_feedback_fpre_stabilises_from_a_zero_estimate(sdc):
    w = ch5.Weights(ch5.VDP_R1, 1.0, ch5.VDP_V1, ch5.VDP_V2)
    tr = ch5.stabilise(vdp_truth(), sdc, "fpre", w, ch6.VDP_OUTPUT_STEPS, x0=vdp.X0)
    assert tr.completed
    assert np.linalg.norm(tr.x[-1]) < 1e-4 * np.linalg.norm(vdp.X0)  # 20 s, fully settled
    assert tr.diagnostics["xhat_norm"][-1] < 1e-4 * np.linalg.norm(vdp.X0)


@pytest.mark.parametrize("sdc, q, steps", [("A1", 1e3, 6000), ("AJ", 100.0, 20000)])
def test_6_2_full_state_fpre_stabilises_the_rtac(sdc, q, steps):
    # A1 for the SDCs (A1-A4 behave alike) over 6000 steps, by which its norm is below the
    # regulation tolerance; the Jacobian AJ is the slowest (8 % of ||x0|| at the thesis's
    # 10000 steps) and is below it by 20000.
    tr = ch5.stabilise(rtac.model().euler(rtac.TS_S), sdc, "fpre", ch5.rtac_weights(q, 1.0),
                       steps, x0=rtac.X0)
    assert tr.completed
    assert np.linalg.norm(tr.x[-1]) < ch5.RTAC_TOL
    assert np.all(np.isfinite(tr.diagnostics["P_norm"]))


def test_6_4_contrast_cart_only_sdre_fails_and_fpre_runs_but_leaves_the_arm_unregulated():
    truth, w = rtac_case("sdre", "cart", "A2")
    sdre = ch5.stabilise(truth, "A2", "sdre", w, 10, x0=rtac.X0)
    assert sdre.failure is not None and sdre.steps == 0  # no stabilising estimator DARE at k = 0

    # The thesis's 10000 steps: the FPRE runs where the SDRE cannot start, with finite P, Q ...
    truth, w = rtac_case("fpre", "cart", "A2")
    fpre = ch5.stabilise(truth, "A2", "fpre", w, ch5.RTAC_THESIS_STEPS, x0=rtac.X0)
    assert fpre.completed and np.all(np.isfinite(fpre.diagnostics["P_norm"]))
    # ... but it cannot stabilise: the arm is unobservable from the cart at rest, also at the
    # origin, so no observer-based law stabilises it to first order ...
    assert undetectable_modes(truth.A(np.zeros(4)), rtac.C_CART)
    # ... and the estimator's Q grows along that direction without settling.
    Q = fpre.diagnostics["Q_norm"]
    assert np.all(np.diff(Q[len(Q) // 2:]) > 0) and Q[-1] > 1e4 * Q[0]
    assert np.linalg.norm(fpre.x[-1]) > ch5.RTAC_TOL  # the arm is still moving


@pytest.mark.parametrize("case", ["arm", "cart+arm"])
def test_6_4_output_feedback_fpre_with_the_arm_measured_stabilises(case):
    # A1 (A1-A4 behave alike) over the thesis's 10000 steps: the norm has fallen to a sixth
    # of ||x0|| and is falling fivefold in 5000 steps, Q has settled, and the loop at the
    # origin is the strictly stable compensator of test_ch5 (the same weights; the FPRE
    # converges to its DAREs).  The example runs 80000 steps and ends below 1e-8.
    truth, w = rtac_case("fpre", case, "A1")
    tr = ch5.stabilise(truth, "A1", "fpre", w, ch5.RTAC_THESIS_STEPS, x0=rtac.X0)
    assert tr.completed
    norms = np.linalg.norm(tr.x, axis=1)
    assert norms[-1] < 0.2 * norms[0] and norms[-1] < 0.2 * norms[5000]
    Q = tr.diagnostics["Q_norm"]
    assert np.isclose(Q[-1], Q[len(Q) // 2], rtol=1e-2)  # with the arm seen, Q settles


def test_6_4_the_jacobian_model_has_the_largest_state_cost_with_cart_and_arm_measured():
    # 5000 steps: A1 (A1-A4 have Js within 0.3 % of each other) against AJ, with the same
    # weights; by then Js is within 5 % of its 80000-step value for both (ratio 1.28 either way).
    costs = {}
    for sdc in ("A1", "AJ"):
        truth, w = rtac_case("fpre", "cart+arm", sdc)
        tr = ch5.stabilise(truth, sdc, "fpre", w, 5000, x0=rtac.X0)
        assert tr.completed
        costs[sdc] = tr.state_cost(w.R1)
    assert costs["AJ"] > 1.2 * costs["A1"]  # the example measures 4.19e4 against 3.28e4


def test_run_example_6_1_writes_summary_and_figures(tmp_path, monkeypatch):
    # Shortened horizon and sweep: this checks what run_example writes, not the claims
    # (800 steps still bring the state below VDP_TOL, so the Pareto figure has points).
    monkeypatch.setattr(ch6, "VDP_FULL_STEPS", 800)
    monkeypatch.setattr(ch5, "PARETO_R2", (1.0,))
    summary = run_example("6.1", tmp_path)
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["example"] == "6.1" and set(on_disk["variants"]) == set(ch5.VDP_SDCS)
    for v in on_disk["variants"].values():
        assert {"converged", "final_error", "Js", "Jc"} <= set(v)
    assert set(on_disk["pareto"]) == set(ch5.VDP_SDCS)
    assert "fig6_2_pareto.png" in summary["figures"]
    assert all((tmp_path / f).is_file() for f in summary["figures"])
