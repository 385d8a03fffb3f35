"""Examples 4.1-4.7: FPRE on the LTV benchmark plants, and the thesis's claims as found."""

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flightfaux import riccati
from flightfaux.apps.claims import REGULATION_FRACTION, TRACKING_FRACTION
from flightfaux.apps.examples import ch4
from flightfaux.apps.examples.readings import (
    fills_axis,
    panel_fits,
    panel_ranges,
)
from flightfaux.apps.examples.registry import available, run_example
from flightfaux.models import flexible_beam, mathieu, rotating_disc


def test_every_example_of_chapter_4_is_registered():
    assert {f"4.{i}" for i in range(1, 8)} <= set(available())


@pytest.fixture(scope="module")
def mathieu_full():
    """Example 4.1's three FPRE loops, with the example's own settings."""
    return ch4._mathieu_runs(1.0, output=False)


def test_example_4_1_open_loop_diverges_and_fpre_stabilises_from_every_P0(mathieu_full):
    x0 = mathieu.X0
    opened = ch4.open_loop(mathieu.model(), x0, ch4.MATHIEU_HORIZON_S, ch4.MATHIEU_DT_S)
    # Fig. 4.1: inside the first instability tongue the free response grows (~8x in 20 s).
    assert opened.final_state_norm() > 5 * np.linalg.norm(x0)
    runs = mathieu_full
    for label, tr in runs.items():
        assert tr.completed and tr.final_state_norm() < REGULATION_FRACTION * np.linalg.norm(x0), label
    # Fig. 4.2 (b)'s axis [-20, 5]: u(0) = -R2^-1 b (P0 x0)_2 = -20 for P0 = 10 I is its bottom.
    u = np.concatenate([tr.u[:, 0] for tr in runs.values()])
    assert u.min() == pytest.approx(-20.0, rel=1e-9) and u.max() <= 5.0
    # The FPRE forgets P0: after 20 s the three solutions coincide (exponential convergence
    # to the one periodic solution): spread 2e-11 relative measured, 1e-8 allowed.
    final = [tr.diagnostics["P_norm"][-1] for tr in runs.values()]
    assert np.ptp(final) < 1e-8 * final[0]


def test_example_4_3_output_feedback_stabilises_the_mathieu_equation():
    # 10 s instead of the example's 20 s (time): the state is at 0.5-0.7 % of ||x0|| by then,
    # inside the standard meaning already.
    runs = ch4._mathieu_runs(1.0, output=True, horizon_s=10.0)
    for label, tr in runs.items():
        assert tr.completed, label
        assert tr.final_state_norm() < REGULATION_FRACTION * np.linalg.norm(mathieu.X0), label


def test_state_and_input_scales_of_figs_4_2_4_4_4_6_and_4_8(mathieu_full):
    runs = {"4.1e": (mathieu_full, None), "4.3c": (ch4._mathieu_runs(1.0, output=True), None),
            **{id: (ch4._disc_runs(10.0, output, horizon_s=ch4.DISC_FIGURE_S), ch4.DISC_FIGURE_S)
               for id, output in (("4.2c", False), ("4.4c", True))}}
    fits = {}
    for id, (trajs, span_s) in runs.items():
        summary = {"variants": {k: panel_ranges(tr, span_s) for k, tr in trajs.items()}}
        fits[id] = {label: ok for label, (_, ok) in
                    panel_fits(summary, ch4.STATE_PANELS[id][1], trajs).items()}
    # Figs. 4.2 (a) and 4.4: every panel filled.
    assert all(fits["4.1e"].values()) and all(fits["4.2c"].values())
    # Fig. 4.6: x1 below -0.5 for every P0, x2 below -1.5 for P0 = 10 I only, u short of 1.
    assert fits["4.3c"] == dict(x1=False, x2=False, u=False)
    output = runs["4.3c"][0]
    assert all(tr.x[:, 0].min() < -0.5 for tr in output.values())
    assert [tr.x[:, 1].min() < -1.5 for tr in output.values()] == [False, False, True]
    assert max(tr.u.max() for tr in output.values()) < 1.0
    # Fig. 4.8: the states fit, u's peak (P0 = 10 I, 1.13) stays below the top interval (1.5, 2].
    assert fits["4.4c"] == dict(x1=True, x2=True, x3=True, x4=True, u=False)
    assert 1.0 < max(tr.u.max() for tr in runs["4.4c"][0].values()) < 1.5


def disc_run(R2, P0_scale, output):
    est = dict(V1=np.eye(4), V2=np.eye(2), Q0=np.zeros((4, 4))) if output else None
    return ch4.stabilisation_runs(rotating_disc.model(), rotating_disc.X0, R2, dt=ch4.DISC_DT_S,
                                  horizon_s=ch4.DISC_HORIZON_S, P0_scales={"P0": P0_scale},
                                  estimator=est)["P0"]


@pytest.fixture(scope="module")
def disc_10I():
    """P0 = 10 I, R2 = 10 over the example's 120 s: the slowest of the three P0 to settle."""
    return {output: disc_run(10.0, 10.0, output) for output in (False, True)}


@pytest.mark.parametrize("output", [False, True], ids=["full_state", "output"])
def test_examples_4_2_and_4_4_fpre_brings_the_rotating_disc_home(output, disc_10I):
    # P0 = 10 I, the slowest of the example's three to settle (0.07 % of ||x0|| at 120 s with
    # full state, 0.28 % with output feedback; the others 0.02 % and 0.1-0.14 %).
    tr = disc_10I[output]
    assert tr.completed and tr.final_state_norm() < REGULATION_FRACTION * np.linalg.norm(rotating_disc.X0)


def test_example_4_4_P0_10I_lies_outside_fig_4_9(disc_10I):
    # Claim 4.4b differs: Fig. 4.9 spans Js [12, 28], Jc [0, 7]; P0 = 10 I with Q0 = 0 lands
    # at Js 45, Jc 18 (R2 = 10).
    tr = disc_10I[True]
    assert tr.state_cost(np.eye(4)) > 28.0 and tr.control_cost() > 7.0


def test_pareto_points_against_the_thesis_axes():
    # One point of each sweep at an end of its R2 range, where it meets or misses the axes.
    # 4.2 (Fig. 4.5, Jc on decades 1e-2 .. 1e1): its extremes, P0 = 0 at R2 = 100 and
    # P0 = 10 I at R2 = 10, lie in the outer decades.
    assert 1e-2 <= disc_run(100.0, 0.0, False).control_cost() < 1e-1
    assert 1.0 < disc_run(10.0, 10.0, False).control_cost() <= 10.0
    # 4.1 (Fig. 4.3, Jc up to 1e2): P0 = 10 I at R2 = 0.1 starts at u(0) = -200, so its Jc
    # (about u(0)^2 / (2 * 100 1/s)) exceeds the axis: claim 4.1b differs.
    tr = ch4.stabilisation_runs(mathieu.model(), mathieu.X0, 0.1, dt=ch4.MATHIEU_DT_S,
                                horizon_s=ch4.MATHIEU_HORIZON_S, P0_scales={"P0": 10.0})["P0"]
    assert tr.u[0, 0] == pytest.approx(-200.0) and tr.control_cost() > 100.0
    # 4.3 (Fig. 4.7, Js up to 13.5): P0 = 0 at R2 = 10 lies above it: claim 4.3b differs.
    tr = ch4._mathieu_runs(10.0, output=True)["P0=0"]
    assert tr.state_cost(np.eye(2)) > 13.5


def test_example_4_5_beam_has_an_uncontrollable_and_an_unobservable_mode():
    model = flexible_beam.model()
    B, C = model.B(None)[:, 0], model.C(None)[0]
    # x_a = L/4 is a node of mode 4, x_s = L/3 of mode 3 (sin(pi) = 0, to round-off).
    assert abs(B[5 + 3]) < 1e-13 * np.abs(B).max() and abs(C[2]) < 1e-15
    with pytest.raises(riccati.RiccatiError):
        riccati.care(model.A(None, 0.0), model.B(None), np.eye(10), np.array([[0.01]]))


@pytest.fixture(scope="module")
def beam():
    """The nominal case as the thesis runs it: printed B and D1, R2 = 1e-3, P0 = Q0 = 0, 3 s."""
    return ch4.beam_runs(1e-3)


def test_example_4_5_open_loop_grows():
    tr = ch4.open_loop(flexible_beam.model(), ch4.BEAM_X0, 1.0, ch4.BEAM_DT_S)
    # Fig. 4.11: P1 + P2 = 40 N exceeds the first buckling load 35.5 N for part of each load
    # cycle, so mode 1 grows: here from 0.035 m to 20 m at x_a within 1 s.
    v = ch4.beam_deflection(tr, flexible_beam.model().params["xa_m"])
    assert np.abs(v[-200:]).max() > 100 * abs(v[0])


def test_example_4_5_printed_model_nominal_case_converges(beam):
    tr = beam["no disturbance"]
    assert tr.completed
    assert tr.final_state_norm() < REGULATION_FRACTION * np.linalg.norm(ch4.BEAM_X0)
    # Mode 4 is neither actuated nor disturbed: it stays at the round-off of sin(pi).
    assert np.abs(tr.x[:, 3]).max() < 1e-15
    # Claim 4.5d differs: Js and Jc both scale with |x0|^2 here (a linear loop, gains independent
    # of x), so Jc / Js does not depend on the unprinted x(0); Fig. 4.13 bounds it by 500 / 2.5.
    assert tr.control_cost() / tr.state_cost(np.eye(10)) > 10 * 500 / 2.5


def test_example_4_5_noise_leaves_a_small_deflection(beam):
    xa = flexible_beam.model().params["xa_m"]
    noisy, quiet = (ch4.beam_levels(beam[k], xa) for k in ("with disturbance", "no disturbance"))
    # The noise keeps the beam moving, at a level far below the transient and far above the
    # noiseless run's decay.
    peak = max(abs(v) for v in noisy["v_xa_range_m"])
    assert quiet["v_xa_tail_rms_m"] < noisy["v_xa_tail_rms_m"] < 0.05 * peak


def test_fpre_step_on_the_beam_matches_an_adaptive_reference():
    # 0.1 s of the beam's FPRE (R2 = 0.1, P0 = 0) against an adaptive DOP853 reference, on the
    # point-force beam: its 876 times larger S makes the Riccati equation the stiffer of the two.
    model = flexible_beam.model()
    B = model.B(None)
    S, R1, dt = B @ B.T / 0.1, np.eye(10), ch4.BEAM_DT_S

    def A(t):
        return model.A(None, t)

    ref = solve_ivp(lambda t, p: riccati.riccati_rhs(p.reshape(10, 10), A(t), S, R1).ravel(),
                    (0.0, 200 * dt), np.zeros(100), method="DOP853", rtol=1e-11, atol=1e-14,
                    max_step=dt / 4).y[:, -1].reshape(10, 10)
    P = np.zeros((10, 10))
    for k in range(200):  # A frozen at mid-step, so only the RK4 error is left
        P = riccati.fpre_continuous_step(P, A((k + 0.5) * dt), S, R1, dt)
    # The eigenvalue-sized split gives two RK4 sub-steps per 0.5 ms against the 1759 rad/s
    # mode: phase error of the fifth mode's block, 3.6e-4 of ||P|| measured.
    assert np.abs(P - ref).max() < 1e-3 * np.abs(ref).max()


def test_example_4_6_tracking_fpre_follows_the_step_command():
    # 20 s instead of 60 s (time): the step command at 5 s has settled by 12 s.
    tr = ch4.tracking_runs(horizon_s=20.0)["step"]
    assert tr.completed
    z = np.abs(tr.z[:, 0])
    steps_12s = round(12.0 / ch4.MATHIEU_DT_S)
    # The g-equation has no integral action and the plant is periodic: a small periodic
    # residual stays (5.5e-4), below 1 % of the unit command.
    assert z[steps_12s:].max() < TRACKING_FRACTION * ch4.COMMAND_AMPLITUDE


def test_example_4_6_harmonic_command_leaves_a_residual():
    # Claim 4.6b differs: 30 s of the example's 60 (time); the residual at the command's
    # frequency is established by 20 s and stays at ~0.14, 14 times the standard 1 %.
    tr = ch4.tracking_runs(horizon_s=30.0)["harmonic"]
    tail = np.abs(tr.z[-round(10.0 / ch4.MATHIEU_DT_S):, 0]).max()
    assert 0.05 < tail < 0.3


@pytest.fixture(scope="module")
def step_runs():
    # 2000 of the example's 5000 steps (time): the residual is established by k ~ 1000.
    cases = ch4.internal_model_cases()
    with_osc = dict(cases["step, full state"],
                    im=ch4.in_series(ch4.integrator(), ch4.oscillator(ch4.STIFFNESS_OMEGA)))
    return {"full state": ch4.internal_model_run(cases["step, full state"], steps=2000),
            "output": ch4.internal_model_run(cases["step, output"], steps=2000),
            "full state + oscillator": ch4.internal_model_run(with_osc, steps=2000)}


def test_example_4_7_integrator_leaves_a_residual_at_the_stiffness_frequency(step_runs):
    amp = {}
    for name in ("full state", "output"):
        tr = step_runs[name]
        res = ch4.stiffness_residual(tr)
        mean, (a1, a2) = res["mean"], res["amplitudes"]
        amp[name] = a1
        # The integrator removes the mean of z (sum z = change of x_im, bounded) ...
        assert abs(mean) < 0.05 * a1, name
        # ... but not the oscillation at the stiffness frequency, which dominates the residual.
        assert a1 > 5 * a2 and a1 > 0.5 * np.abs(tr.z[-1000:, 0]).max(), name
    # The thesis sees it for output feedback only; here full state has it too, 10x smaller.
    assert 0.005 < amp["full state"] < 0.1 * amp["output"]


def test_example_4_7_oscillator_at_the_stiffness_frequency_removes_that_residual(step_runs):
    before = ch4.stiffness_residual(step_runs["full state"])["amplitudes"][0]
    tr = step_runs["full state + oscillator"]
    a1, a2 = ch4.stiffness_residual(tr)["amplitudes"]
    # The internal model now contains omega: its amplitude falls by > 1e5 (to round-off of the
    # fit) and what remains is the second harmonic, which the internal model lacks.
    assert a1 < 1e-5 * before and a2 > 10 * a1
    assert np.abs(tr.z[-1000:, 0]).max() < 1e-6


def test_error_panels_of_examples_4_6_and_4_7_fill_the_thesis_axes():
    # The panels' extremes must fall in the outer tick intervals of the thesis's axes
    # (readings.fills_axis).  4.6 over 10 s of its 60: its lowest sample lies at 4.7 s, where q
    # crosses the zero command just before the step; 4.7's runs at full length.
    cases = ch4.internal_model_cases()
    runs = {"4.6": ch4.tracking_runs(horizon_s=10.0),
            "4.7": {k: ch4.internal_model_run(cases[k]) for k in (
                "step, full state", "step, output", "step + oscillator, output",
                "ramp/step + oscillator, output")}}
    for example, panels in ch4.ERROR_PANELS.items():
        summary = {"example": example, "variants": ch4.tracked(runs[example], np.eye(2))}
        for fig, (names, axis, tick) in panels.items():
            assert fills_axis(*ch4._joint_ln_z(summary, names), axis, tick), fig


def test_example_4_7_harmonic_case_from_identity_has_a_large_transient():
    # Claim 4.7d differs: 2000 of the 6000 steps (time); the transient is over by k ~ 1500.
    cases = ch4.internal_model_cases()
    printed = ch4.internal_model_run(cases["harmonic, full state"], steps=2000)
    # From Pa,0 = I6 the gain builds up while the plant runs open: far off Fig. 4.18's scales
    # (|u| <= 100, ln|z| <= 0).
    assert np.abs(printed.z[:, 0]).max() > 10.0 and np.abs(printed.u).max() > 1000.0
    # With Fig. 4.17's Pa,0 = Pa, R2 = 1e8 the loop stays near them: |z| never exceeds its
    # first-step value 1.014 by more than 1 % (z_1 = r_1 - q_1 with q_1 = q_0 + Ts qdot_0 +
    # Ts d_0), and u peaks at 122.
    alt = ch4.internal_model_run(cases["harmonic, full state, Pa,0 = Pa, R2 = 1e8"], steps=2000)
    assert np.abs(alt.z[:, 0]).max() < 1.03 and np.abs(alt.u).max() < 130.0


def test_run_example_4_6_writes_summary_and_figures(tmp_path, monkeypatch):
    # A 10 s horizon instead of 60 s: this checks the files, the claims are tested above.
    monkeypatch.setattr(ch4, "TRACKING_HORIZON_S", 10.0)
    summary = run_example("4.6", tmp_path)
    data = json.loads((tmp_path / "summary.json").read_text())
    assert data["example"] == "4.6" and set(data["variants"]) == {"step", "harmonic"}
    for v in data["variants"].values():
        assert {"converged", "final_error", "Js", "Jc"} <= set(v)
    assert summary["figures"] and all((tmp_path / f).is_file() for f in summary["figures"])
