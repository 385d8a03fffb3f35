"""Examples 2.1-2.6: the closed forms against integration, and the thesis's claims."""

import json

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import solve_ivp

from flightfaux import riccati
from flightfaux.apps.claims import REGULATION_FRACTION, RICCATI_GAP
from flightfaux.apps.examples import ch2
from flightfaux.apps.examples.readings import fills_axis, finite_range
from flightfaux.apps.examples.registry import run_example
from flightfaux.apps.examples.riccati_curves import bpre_schedule, sampled_loop_step
from flightfaux.control import RiccatiLaw
from flightfaux.models import lti

R1, R2 = np.eye(2), np.eye(1)
PF = lti.THESIS_PF["2.34"]


def riccati_ode(A, B, sign):
    S = B @ B.T
    return lambda t, p: sign * riccati.riccati_rhs(p.reshape(A.shape), A, S, np.eye(len(A))).ravel()


def integrate(A, B, P_start, t_span, times, sign):
    sol = solve_ivp(riccati_ode(A, B, sign), t_span, P_start.ravel(), t_eval=times,
                    method="DOP853", rtol=1e-11, atol=1e-12)
    return sol.y.T.reshape(-1, *A.shape)


@pytest.mark.parametrize("eq", ["2.30", "2.31"])
def test_closed_forms_2_20_and_2_48_match_integration_and_each_other(eq):
    A, B = ch2._matrices(lti.plant(eq))
    t = np.linspace(0.0, 10.0, 11)
    forward = integrate(A, B, PF, (0.0, 10.0), t, +1)
    backward = integrate(A, B, PF, (10.0, 0.0), t[::-1], -1)[::-1]
    scale = np.linalg.norm(PF, 2) + np.linalg.norm(riccati.care(A, B, R1, R2), 2)
    # DOP853 at rtol 1e-11 against a closed form built from expm: agreement to ~1e-9 of ||P||.
    assert np.max(np.abs(riccati.fpre_closed_form(A, B, R1, R2, PF, t) - forward)) < 1e-8 * scale
    assert np.max(np.abs(riccati.bpre_closed_form(A, B, R1, R2, PF, t, 10.0) - backward)) < 1e-8 * scale
    # Example 2.3's remark: FPRE on [0, 10] is the mirror image of BPRE with tf = 10.
    assert np.max(np.abs(forward - backward[::-1])) < 1e-8 * scale
    # The batch closed form is the core's one-point formula, evaluated with one ARE solve.
    assert np.allclose(riccati.fpre_closed_form(A, B, R1, R2, PF, [3.0])[0],
                       riccati.fpre_closed_form(A, B, R1, R2, PF, 3.0), rtol=1e-12, atol=1e-12)


def test_bpre_schedule_is_tabulated_on_the_grid_only():
    A, B = ch2._matrices(lti.plant("2.30"))
    schedule = bpre_schedule(A, B, R1, R2, PF, 1.0, 0.1)
    assert np.allclose(schedule(1.0), PF, atol=1e-12)  # P(tf) = Pf, (2.29)
    with pytest.raises(ValueError, match="tabulated"):
        schedule(0.05)
    with pytest.raises(ValueError, match="whole number"):
        bpre_schedule(A, B, R1, R2, PF, 1.0, 0.3)


def test_sampled_loop_step_is_what_keeps_a_held_input_stable():
    # Pendulum, R2 = 0.1, P held at P0 = P + I: the fastest pole of the Pareto sweep.
    model = lti.inverted_pendulum()
    A, B = ch2._matrices(model)
    R2p = np.array([[0.1]])
    P0 = riccati.care(A, B, np.eye(4), R2p) + np.eye(4)
    dt = sampled_loop_step(A, B, R2p, (P0,), 0.01)
    assert dt == 0.0025  # |lambda| = 262 1/s: 0.01 / 4 is the first halving with dt |lambda| <= 1

    def held(h):
        law = RiccatiLaw("schedule", np.eye(4), 0.1, schedule=lambda t: P0)
        return ch2.run(model, law, lti.X0["2.92"], 1.0, h)

    # Sampled at the chosen step the loop follows x(1) = e^{A_cl} x0 of continuous feedback;
    # the held input's error is first order in dt (5e-4 of |x(1)| here, 1e-3 at 0.005 s) ...
    S = B @ np.linalg.solve(R2p, B.T)
    x1 = sla.expm(A - S @ P0) @ lti.X0["2.92"]
    assert np.linalg.norm(held(dt).x[-1] - x1) < 2e-3 * np.linalg.norm(x1)
    # ... sampled at 0.01 s (dt |lambda| = 2.6 > 2) it diverges.
    assert held(0.01).failure is not None and "diverged" in held(0.01).failure


def test_example_2_1_theorem_1_gap_shrinks_as_tf_grows():
    variants, _, _, _ = ch2.theorem_curves("bpre")
    for eq in ("2.30", "2.31"):
        gaps = [variants[f"{eq} tf={tf}"]["final_error"] for tf in (5, 10, 15)]
        # (2.21); the 1e-15 floor is round-off of ||P||, reached by plant (2.31) at tf = 15.
        assert gaps[0] > gaps[1] > gaps[2] or gaps[2] < 1e-15
    # (2.20): the gap at t = 0 decays like e^{2 lambda tf}, lambda the slowest pole of A_bar
    # (-1 for plant 2.30; the second pole -1.118 is close, so allow 10 % on the rate).
    rate = np.log(variants["2.30 tf=15"]["final_error"] / variants["2.30 tf=10"]["final_error"]) / 5
    assert rate == pytest.approx(-2.0, rel=0.1)


def test_example_2_3_fpre_law_follows_the_closed_form_and_converges():
    variants, _, _, _ = ch2.theorem_curves("fpre", horizons=(10.0,))
    for v in variants.values():
        # One RK4 step of 0.01 s per control step, against (2.48): local error ~ (h/tau)^5.
        assert v["law_vs_closed_form"] < 1e-6
        assert v["converged"] and v["P_gap_at_end"] < RICCATI_GAP


def test_examples_2_1_and_2_3_ln_gap_fills_the_thesis_axes():
    # Figs. 2.1 and 2.3 read with Matlab's default limits: the curves' extremes lie in the
    # outer tick intervals.  log10 would put (2.31)'s minimum at -17, not in [-40, -30).
    _, _, _, bpre = ch2.theorem_curves("bpre")
    _, _, _, fpre = ch2.theorem_curves("fpre", horizons=(10.0,))
    assert fills_axis(*bpre["2.30"], (-30.0, 10.0), 10.0)
    assert fills_axis(*bpre["2.31"], (-40.0, 10.0), 10.0)
    assert fills_axis(*fpre["2.30"], (-15.0, 5.0), 5.0)
    assert fills_axis(*fpre["2.31"], (-40.0, 10.0), 10.0)
    # Example 2.3's mirror image, as the example reports it (closed forms; 1e-12 is round-off).
    assert max(ch2.mirror_gap(("2.30", "2.31"), 10.0).values()) < 1e-12


def test_example_2_2_proposition_2_as_the_thesis_states():
    holds = ch2.proposition_margins("bpre", "2.41", lti.THESIS_PF["2.43"])
    fails = ch2.proposition_margins("bpre", "2.41", lti.THESIS_PF["2.44"])
    assert holds["bound_below_P"] and fails["bound_below_P"]  # the hypothesis Pf < P
    assert holds["condition_holds"] and holds["P_t_below_P"] and holds["bound_below_P_t"]
    assert not fails["condition_holds"] and fails["P_t_below_P"] and not fails["bound_below_P_t"]
    # The thesis reads "[3.2, 5] s" off its Fig. 2.2 (b); one interval, ending at tf.
    [[start, end]] = fails["violation_intervals_s"]
    assert 3.1 <= start <= 3.3 and end > 4.95


def test_example_2_4_proposition_4_as_found():
    holds = ch2.proposition_margins("fpre", "2.63", lti.THESIS_P0["2.65"])
    fails = ch2.proposition_margins("fpre", "2.63", lti.THESIS_P0["2.66"])
    assert holds["condition_holds"] and holds["P_t_below_P"] and holds["bound_below_P_t"]
    assert not fails["condition_holds"] and fails["P_t_below_P"] and not fails["bound_below_P_t"]
    # The thesis says [0, 2.4] s; the closed form gives one interval from t = 0+ to 2.27 s
    # (on the 0.01 s grid) ...
    [[start, end]] = fails["violation_intervals_s"]
    assert start <= 0.011 and 2.25 <= end <= 2.29
    # ... and an adaptive integration of (2.46) puts the sign change of lambda_min(P(t) - P0)
    # in the same place: P0 <= P(t) already holds at 2.3 s and on to 2.4 s.
    A, B = ch2._matrices(lti.plant("2.63"))
    P0 = lti.THESIS_P0["2.66"]
    t = np.array([2.2, 2.3, 2.35, 2.4])
    margin = ch2.lambda_min(integrate(A, B, P0, (0.0, 2.4), t, +1) - P0)
    assert margin[0] < 0 and np.all(margin[1:] > 0)


def test_example_2_5_are_is_the_printed_2_93():
    P = ch2.pendulum_are()
    A, B = ch2._matrices(lti.inverted_pendulum())
    assert riccati.care_residual(P, A, B, np.eye(4), np.eye(1)) < 1e-12
    # (2.93) is printed to two decimals, truncated (40.047 -> 40.04): one unit of 0.01.
    assert np.max(np.abs(P - lti.THESIS_P["2.92"])) < 0.01


@pytest.fixture(scope="module")
def pendulum():
    return ch2.pendulum_runs()  # the example's own settings: R2 = 1, tf = 15 s, 0.01 s


def test_example_2_5_every_controller_regulates_and_P_plus_I_is_the_best_fpre(pendulum):
    x0 = lti.X0["2.92"]
    for name, tr in pendulum.items():
        assert tr.completed and tr.final_state_norm() < REGULATION_FRACTION * np.linalg.norm(x0), name
    cost = {k: (tr.state_cost(np.eye(4)), tr.control_cost()) for k, tr in pendulum.items()}
    for worse in ("FPRE P0=I", "FPRE P0=0"):
        assert all(b < w for b, w in zip(cost["FPRE P0=P+I"], cost[worse]))


def test_example_2_5_lyapunov_derivative_formula_and_its_initial_sign(pendulum):
    A, B = ch2._matrices(lti.inverted_pendulum())
    tr = pendulum["FPRE P0=0"]
    V, Vdot = ch2.lyapunov(tr, A, B, np.eye(4), 1.0, np.zeros((4, 4)))
    # Central differences of V along the sampled run differ from (2.81), which assumes
    # continuous feedback, by the held input's first-order error: 3 % of max |Vdot| at
    # 0.01 s (1.5 % at 0.005 s); 5 % bounds it.
    fd = (V[2:] - V[:-2]) / (2 * tr.dt)
    assert np.max(np.abs(fd - Vdot[1:-1])) < 0.05 * np.max(np.abs(Vdot))
    # With P0 = 0, Vdot(0) = x0^T R1 x0 > 0: no Lyapunov decrease at the start (Fig. 2.9 (b)).
    assert Vdot[0] == pytest.approx(lti.X0["2.92"] @ lti.X0["2.92"], rel=1e-12)
    assert np.all(Vdot[-100:] <= 0)
    # The other two initial conditions too have Vdot > 0 early on (Fig. 2.9 (b)'s initial
    # interval): P0 = I from t = 0, P0 = P + I for a few hundredths of a second after 0.02 s.
    P = ch2.pendulum_are()
    for name, P0 in (("FPRE P0=I", np.eye(4)), ("FPRE P0=P+I", P + np.eye(4))):
        tr = pendulum[name]
        _, Vdot = ch2.lyapunov(tr, A, B, np.eye(4), 1.0, P0)
        rising = ch2.intervals(tr.t, Vdot > 0)
        assert rising and rising[0][0] < 0.1, name


def test_example_2_5_ln_gap_reaches_the_bottom_of_fig_2_7():
    # Closed forms (2.20), (2.48) of the example's curves: both panels' minima lie in the
    # lowest tick interval [-30, -20) of Fig. 2.7.
    A, B = ch2._matrices(lti.inverted_pendulum())
    I4, P = np.eye(4), ch2.pendulum_are()
    t = ch2._grid(15.0, 0.01)
    bpre = [ch2.log_gap(riccati.bpre_closed_form(A, B, I4, 1.0, Pf, ch2._grid(tf, 0.01), tf), P)
            for Pf in (I4, 0 * I4) for tf in (5.0, 10.0, 15.0)]
    fpre = [ch2.log_gap(riccati.fpre_closed_form(A, B, I4, 1.0, P0, t), P)
            for P0 in (I4, 0 * I4, P + I4)]
    for curves in (bpre, fpre):
        assert -30.0 <= finite_range(*curves)[0] < -20.0


def test_example_2_5_pareto_claims():
    # Two R2 values and a 0.02 s step instead of the sweep's six and 0.01 s (time); the
    # step still meets the RK4 bound for R2 >= 1.
    pareto = ch2.pendulum_pareto(R2_values=(1.0, 10.0), dt_max=0.02)
    assert all(all(v["completed"]) for v in pareto.values())
    claims = ch2.pareto_claims(pareto)
    for pf in ("I", "0"):
        assert claims[f"Pf={pf}: BPRE more efficient than every FPRE"]
        assert claims[f"Pf={pf}: FPRE P0=P+I dominates FPRE P0=I"]
        assert claims[f"Pf={pf}: FPRE P0=P+I dominates FPRE P0=0"]
        # BPRE departs from LQ only near tf = 15 s, when |x| ~ 1e-6: costs agree to 1e-4.
        assert claims[f"Pf={pf}: largest relative BPRE-LQ cost difference"] < 1e-4


def test_example_2_6_bpre_tf_3_diverges_at_tf_and_fpre_recovers():
    runs = ch2.transient_runs()
    short, long_, fpre = runs["BPRE tf=3"], runs["BPRE tf=10"], runs["FPRE P0=0"]
    # P(tf) = 0 makes A_cl(tf) = A, unstable; the thesis reads [1.4, 3] s off Fig. 2.10 (e).
    [[start, end]] = short["unstable_intervals_s"]
    assert 1.3 <= start <= 1.5 and end == pytest.approx(3.0)
    norms = np.linalg.norm(short["traj"].x, axis=1)
    assert norms[-1] > 2 * norms.min()  # the state grows again near tf
    assert long_["traj"].final_state_norm() < 1e-4  # stable until 8.4 s: decayed by then
    assert long_["unstable_intervals_s"][0][0] > 8.0
    # FPRE from P0 = 0: A_cl(0) = A (spectral abscissa 5), unstable until ~1.6 s, then decays.
    assert fpre["spectral_abscissa"][0] == pytest.approx(5.0, rel=1e-12)
    [[start, end]] = fpre["unstable_intervals_s"]
    assert start == 0.0 and 1.4 <= end <= 2.0
    assert fpre["traj"].final_state_norm() < 1e-4
    # The levels of Figs. 2.10 (c)-(f), 2.11 (b), (c): the curves fill the thesis's axes.
    assert fills_axis(*finite_range(short["log_gap"]), (-2.0, 6.0), 2.0)  # far from P
    for res in (long_, fpre):
        assert fills_axis(*finite_range(res["log_gap"]), (-30.0, 10.0), 10.0)
    for res in (short, long_, fpre):
        assert fills_axis(*finite_range(res["spectral_abscissa"]), (-2.0, 6.0), 2.0)
    # The BPRE states stay inside Fig. 2.10 (a), (b)'s axes.
    assert -6.0 <= short["traj"].x.min() and short["traj"].x.max() <= 4.0
    assert np.abs(long_["traj"].x).max() <= 4.0


def test_example_2_6_fpre_transient_matches_an_adaptive_integration():
    # The coupled (x, P) system of (2.3), (2.46), integrated with DOP853, against the
    # sampled loop (RK4 truth, one RK4 Riccati step and a held input per 0.01 s).
    A, B = ch2._matrices(lti.plant("2.96"))
    S = B @ B.T

    def f(t, z):
        x, P = z[:2], z[2:].reshape(2, 2)
        return np.concatenate([(A - S @ P) @ x, riccati.riccati_rhs(P, A, S, R1).ravel()])

    tr = ch2.transient_runs()["FPRE P0=0"]["traj"]
    sol = solve_ivp(f, (0.0, 3.0), np.concatenate([lti.X0["2.96"], np.zeros(4)]),
                    t_eval=tr.t[:301], method="DOP853", rtol=1e-10, atol=1e-10)
    # A held input over 0.01 s on a loop whose state peaks at ~16 with rates ~50/s:
    # first-order hold error ~ 0.5 * 0.01 * 50 relative, so 5 % of the peak.
    peak = np.max(np.abs(sol.y[:2]))
    assert np.max(np.abs(tr.x[:301].T - sol.y[:2])) < 0.05 * peak
    # The claim 2.6d differs: the printed data's transient peaks at 16, far below the +-300
    # axis of Fig. 2.11 (a); the example's own adaptive run agrees to 2 %, the two sampling the
    # peak (rates ~50/s) on different grids of at most 0.01 s.
    assert 14.0 < peak < 18.0
    assert ch2.fpre_transient_peak(1.0) == pytest.approx(peak, rel=0.02)
    # R2 = 10 gives the +-300 scale (peak 251), but then BPRE tf = 3 s turns unstable at
    # 0.8 s, where Fig. 2.10 (e) (drawn with R2 = 1) shows 1.4 s.
    assert 200.0 < ch2.fpre_transient_peak(10.0) < 300.0
    t = ch2._grid(3.0, 0.01)
    Ps = riccati.bpre_closed_form(A, B, R1, np.array([[10.0]]), np.zeros((2, 2)), t, 3.0)
    [[onset, _]] = ch2.intervals(t, ch2.spectral_abscissa(A, B, np.array([[10.0]]), Ps) > 0)
    assert 0.7 < onset < 0.9


def test_run_example_2_2_writes_summary_and_figures(tmp_path):
    summary = run_example("2.2", tmp_path)
    data = json.loads((tmp_path / "summary.json").read_text())
    assert data["example"] == "2.2" and set(data["variants"]) == {"Pf=(2.43)", "Pf=(2.44)"}
    for v in data["variants"].values():
        assert {"converged", "final_error", "Js", "Jc"} <= set(v)
        assert isinstance(v["converged"], bool)
    assert summary["figures"] and all((tmp_path / f).is_file() for f in summary["figures"])
