"""Examples 6.1-6.4 (FPRE stabilisation), and the 5.4 / 6.4 contrast, against independent mathematics."""

import json

import numpy as np
import pytest

from flightfaux.apps.examples import ch5
from flightfaux.apps.examples import ch6_stabilisation as ch6
from flightfaux.apps.examples.registry import run_example
from flightfaux.models import rtac
from flightfaux.models import van_der_pol as vdp

from .test_ch5 import undetectable_modes, vdp_sdc_by_hand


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


def test_6_1_pareto_state_cost_rises_and_control_cost_falls_with_R2():
    # Three of the example's seven R2 values, a decade apart, over the full horizon.
    _, table = ch5.pareto_sweep(vdp_truth(), "fpre", ch5.VDP_SDCS, ch5.VDP_R1, ch6.VDP_FULL_STEPS,
                                x0=vdp.X0, tol=ch5.VDP_TOL, R2_values=(0.01, 0.1, 1.0))
    for sdc, rows in table.items():
        assert all(r["converged"] for r in rows)
        Js, Jc = np.array([r["Js"] for r in rows]), np.array([r["Jc"] for r in rows])
        assert np.all(np.diff(Js) > 0) and np.all(np.diff(Jc) < 0), sdc


@pytest.mark.parametrize("sdc", ch5.VDP_SDCS)
def test_6_3_output_feedback_fpre_stabilises_from_a_zero_estimate(sdc):
    w = ch5.Weights(ch5.VDP_R1, 1.0, ch5.VDP_V1, ch5.VDP_V2)
    tr = ch5.stabilise(vdp_truth(), sdc, "fpre", w, ch6.VDP_OUTPUT_STEPS, x0=vdp.X0)
    assert tr.completed
    assert np.linalg.norm(tr.x[-1]) < 1e-4 * np.linalg.norm(vdp.X0)  # 20 s, fully settled
    assert tr.diagnostics["xhat_norm"][-1] < 1e-4 * np.linalg.norm(vdp.X0)


@pytest.mark.parametrize("sdc, q, steps", [("A1", 1e3, 5000), ("AJ", 100.0, ch5.RTAC_STEPS)])
def test_6_2_full_state_fpre_stabilises_the_rtac(sdc, q, steps):
    # A1 for the SDCs (A1-A4 behave alike) over half the thesis's 10000 steps, by which
    # its norm is below RTAC_TOL; the Jacobian AJ is the slowest, still settling at 10 s,
    # so it runs the whole horizon.
    tr = ch5.stabilise(rtac.model().euler(rtac.TS_S), sdc, "fpre", ch5.rtac_weights(q, 1.0),
                       steps, x0=rtac.X0)
    assert tr.completed
    assert np.linalg.norm(tr.x[-1]) < ch5.RTAC_TOL
    assert np.all(np.isfinite(tr.diagnostics["P_norm"]))


def test_6_4_contrast_cart_only_sdre_fails_and_fpre_runs_but_leaves_the_arm_unregulated():
    truth, w = rtac_case("sdre", "cart", "A2")
    sdre = ch5.stabilise(truth, "A2", "sdre", w, 10, x0=rtac.X0)
    assert sdre.failure is not None and sdre.steps == 0  # no stabilising estimator DARE at k = 0

    # 6000 of the thesis's 10000 steps: the cart is at rest by then, the arm is not.
    truth, w = rtac_case("fpre", "cart", "A2")
    fpre = ch5.stabilise(truth, "A2", "fpre", w, 6000, x0=rtac.X0)
    assert fpre.completed
    assert ch5.cart_variant(fpre, w.R1, ch5.CART_TOL)["converged"]  # the cart comes to rest
    # The arm is unobservable from the cart at rest, also at the origin (so no observer-based
    # law stabilises it to first order) ...
    assert undetectable_modes(truth.A(np.zeros(4)), rtac.C_CART)
    # ... and the estimator's Q grows along that direction without settling.
    Q = fpre.diagnostics["Q_norm"]
    assert np.all(np.diff(Q[len(Q) // 2:]) > 0) and Q[-1] > 1e4 * Q[0]
    assert np.linalg.norm(fpre.x[-1]) > ch5.RTAC_TOL  # the arm is still moving


def test_6_4_output_feedback_fpre_with_the_arm_angle_measured_stabilises():
    # A1 (A1-A4 behave alike) over the thesis's 10000 steps; the arm-only case, as
    # cart + arm measures more and settles alike (about 3 s per run).
    truth, w = rtac_case("fpre", "arm", "A1")
    tr = ch5.stabilise(truth, "A1", "fpre", w, ch5.RTAC_STEPS, x0=rtac.X0)
    assert tr.completed
    assert np.linalg.norm(tr.x[-1]) < ch5.RTAC_TOL
    Q = tr.diagnostics["Q_norm"]
    assert np.isclose(Q[-1], Q[len(Q) // 2], rtol=1e-2)  # with the arm seen, Q settles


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
