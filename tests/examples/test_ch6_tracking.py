"""Examples 6.5-6.11: the claims of the thesis, and what the runs find instead where they differ."""

import json

import numpy as np
import pytest
from scipy.optimize import fsolve

from flightfaux import riccati
from flightfaux.apps.examples import ch6_tracking as ch6
from flightfaux.apps.examples.registry import run_example
from flightfaux.control import Tracking, in_series, oscillator
from flightfaux.control.internal_model import augmented
from flightfaux.models import rtac, van_der_pol
from flightfaux.sim import simulate


def tail_max(z: np.ndarray, start: int, stop: int | None = None) -> float:
    return float(np.max(np.abs(z[start:stop])))


# ---- the normalised DARE the internal-model examples start from --------------------

def _vdp_augmented():
    plant = van_der_pol.model().using("A1").euler(van_der_pol.TS_S)
    im = in_series(oscillator(ch6.VDP_OMEGA_COMMAND), oscillator(ch6.VDP_OMEGA_DISTURBANCE))
    return augmented(plant.A(ch6.VDP_IM_X0), plant.B(ch6.VDP_IM_X0), plant.H, im)


def test_dare_for_R2_1e8_is_the_limit_of_the_difference_riccati_equation():
    # Example 6.6's augmented plant: scipy's DARE fails unless the weights are normalised; it must
    # be the fixed point the FPRE (3.45) converges to (Section 2.6), an independent solver.
    Aa, Ba = _vdp_augmented()
    R1, R2 = np.eye(6), 1e8 * np.eye(1)
    P = riccati.dare(Aa, Ba, R1, R2)
    Pk = np.eye(6)
    for _ in range(4000):  # closed-loop |eig| <= 0.991: 0.991^(2*4000) ~ 1e-31
        Pk = riccati.fpre_discrete_step(Pk, Aa, Ba, R1, R2)
    # P ~ 1e13 from entries ~1: 1e-9 relative is round-off of the scaled solve with margin.
    assert np.linalg.norm(P - Pk) / np.linalg.norm(P) < 1e-9
    assert riccati.dare_residual(P, Aa, Ba, R1, R2) < 1e-9
    K = riccati.discrete_gain(P, Aa, Ba, R2)
    assert np.max(np.abs(np.linalg.eigvals(Aa + Ba @ K))) < 1.0


# ---- Example 6.5: tracking FPRE -----------------------------------------------------

@pytest.fixture(scope="module")
def vdp_runs():
    # The step at the thesis's 20 s; the harmonic shortened from 60 s to 40 s, in which the
    # error has been periodic for more than two command periods.
    return ch6.vdp_tracking_runs(harmonic_horizon_s=40.0)


def _sdre_tracking_steady_state(r: float, d: float, R1: float, R2: float):
    """x with f(x, u(x), d) = 0 for the law (5.58)-(5.61) at P = CARE(A1(x)): solved by fsolve."""
    m = van_der_pol.model().using("A1")
    H, B, D1 = m.H, m.B(None), m.D1(None)
    V, W = H.T * R1 @ H, H.T * R1

    def law(x):
        A = m.A(x)
        P = riccati.care(A, B, V, R2 * np.eye(1))
        M = A.T - P @ B @ B.T / R2
        g = -np.linalg.solve(M, W @ [r] - P @ D1 @ [d])
        return riccati.continuous_gain(P, B, R2 * np.eye(1)) @ x + B.T @ g / R2, P

    x = fsolve(lambda x: m.rhs(x, law(x)[0], [d]), np.array([r, -d]), xtol=1e-13)
    return x, law(x)[1]


def test_6_5_step_settles_at_the_static_offset_of_the_tracking_law(vdp_runs):
    tr = vdp_runs["step"]
    assert tr.completed
    x_ss, P_ss = _sdre_tracking_steady_state(r=1.0, d=1.0, R1=1.0, R2=0.01)
    # The FPRE's fixed point is the SDRE's: P -> CARE and g -> its steady value, 10 s after the
    # disturbance step (closed-loop time constants < 1 s): 1e-6 is far above e^-10 decay.
    assert np.allclose(tr.x[-1], x_ss, atol=1e-6)
    P_norm = np.linalg.norm(P_ss)  # the diagnostics report ||P||_F
    assert abs(tr.diagnostics["P_norm"][-1] - P_norm) < 1e-6 * P_norm
    # The law has no integral action: a strictly positive offset, and it is small.
    offset = 1.0 - x_ss[0]
    assert 1e-3 < offset < ch6.Z_TOL_FRACTION
    assert tr.final_error(0.1) == pytest.approx(offset, rel=1e-4)
    assert x_ss[1] == pytest.approx(-1.0, abs=1e-12)  # x1' = x2 + d = 0 at rest


def test_6_5_harmonic_error_is_periodic_and_larger_than_the_sdre_laws(vdp_runs):
    tr = vdp_runs["harmonic"]
    assert tr.completed
    period = round(2 * np.pi / 0.5 / tr.dt)  # one command period, 12.57 s
    last, before = tail_max(tr.z, -period), tail_max(tr.z, -2 * period, -period)
    assert last == pytest.approx(before, rel=0.02)  # settled: periodic to within 2 %
    m = van_der_pol.model().using("A1")
    # The SDRE has no g transient: one period after a 15 s run-in is its steady error.
    sdre = simulate(m, Tracking(m, "sdre", 100.0, 0.01, dt=tr.dt), np.zeros(2),
                    steps=round(15.0 / tr.dt) + period, dt=tr.dt,
                    command=lambda t: np.array([np.sin(0.5 * t)]),
                    disturbance=lambda t: np.array([0.1 * np.cos(5.0 * t)]))
    # The forward g of (6.11) lags where the SDRE's steady g does not: a larger error.
    assert last > 1.5 * tail_max(sdre.z, -period)
    assert last < 0.5  # but it follows: the error is well below the unit amplitude


def test_run_example_6_5_writes_its_summary_and_figures(tmp_path, monkeypatch, vdp_runs):
    monkeypatch.setattr(ch6, "vdp_tracking_runs", lambda: vdp_runs)  # reuse the runs above
    summary = run_example("6.5", tmp_path)
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["example"] == "6.5" and set(on_disk["variants"]) == {"step", "harmonic"}
    for v in on_disk["variants"].values():
        assert {"converged", "final_error", "Js", "Jc"} <= set(v)
    assert on_disk["variants"]["step"]["converged"] is True
    assert on_disk["variants"]["harmonic"]["converged"] is False
    assert summary["figures"] and all((tmp_path / f).stat().st_size > 0 for f in summary["figures"])


# ---- Example 6.6: internal-model FPRE on the Van der Pol oscillator --------------------

def test_6_6_in_the_linear_limit_the_internal_model_drives_z_to_zero():
    # mu -> 0 leaves a linear oscillator: the internal-model principle (3.54) applies exactly.
    tr = ch6.vdp_internal_model_run("A1", False, mu=1e-9)
    assert tr.completed
    # z fell below 1e-11 in the run; 1e-8 leaves margin and is 7 orders under the amplitude.
    assert tail_max(tr.z, -500) < 1e-8


@pytest.mark.parametrize("output_feedback", [False, True])
def test_6_6_with_mu_0_15_z_falls_by_orders_then_levels_off(output_feedback):
    tr = ch6.vdp_internal_model_run("A1", output_feedback, steps=2000)  # level by ~1000
    assert tr.completed
    first, mid, last = tail_max(tr.z, 0, 200), tail_max(tr.z, 1400, 1700), tail_max(tr.z, 1700)
    assert last < ch6.Z_TOL_FRACTION * 1.0 and last < first / 100
    # The residual of the harmonics the nonlinearity makes: steady, not decaying (within 10 %).
    assert last == pytest.approx(mid, rel=0.1)
    assert last > 1e-5


def _fit_residual(u: np.ndarray, omegas) -> float:
    """max |u - its least-squares fit by sinusoids of the given frequencies (rad/sample)|."""
    k = np.arange(len(u))
    basis = np.column_stack([f(w * k) for w in omegas for f in (np.sin, np.cos)])
    coef, *_ = np.linalg.lstsq(basis, u, rcond=None)
    return float(np.max(np.abs(u - basis @ coef)))


def test_6_6_the_level_of_z_is_set_by_the_harmonics_missing_from_the_internal_model():
    # The input that makes the Euler plant (3.62) of (5.26) follow r exactly, from the
    # equations alone: x1 = r, x1' = x2 + d gives x2, and x2' = -x1 + mu (1 - x1^2) x2 + u gives u.
    Ts, mu, k = van_der_pol.TS_S, 0.15, np.arange(5000)
    r = np.sin(ch6.VDP_OMEGA_COMMAND * np.arange(5002))
    d = np.cos(ch6.VDP_OMEGA_DISTURBANCE * np.arange(5002))
    x2 = np.diff(r) / Ts - d[:-1]
    x1 = r[:-1]
    u = np.diff(x2) / Ts + x1[:-1] - mu * (1 - x1[:-1] ** 2) * x2[:-1]
    thesis = (ch6.VDP_OMEGA_COMMAND, ch6.VDP_OMEGA_DISTURBANCE)
    # The thesis's internal model cannot make it: what Omega1, Omega2 leave is ~mu/4 ...
    assert _fit_residual(u[k], thesis) > 0.03
    # ... and the harmonics of mu x1^2 x2 make it to rounding (u ~ 100: 1e-9 is rounding's margin).
    assert _fit_residual(u[k], (*thesis, *ch6.VDP_HARMONICS)) < 1e-9
    # So the level of z is the internal model's: with the harmonics added z falls to the
    # thesis's ln|z| ~ -20 (|z| ~ 2e-9; ~3e-10 is reached), without them it stays > 1e-5.
    level = {h: tail_max(ch6.vdp_internal_model_run("A1", False, harmonics=h).z, -500)
             for h in (False, True)}
    assert level[True] < np.exp(-20.0) < 1e-5 < level[False]


# ---- Example 6.7: RTAC --------------------------------------------------------------

def test_rtac_arm_demand_matches_the_equations_of_motion():
    # Build the arm motion the formula asks for (sin theta = its phasor), find tau from the
    # arm equation, and check that the plant's own f then gives the cart q = a sin(w t).
    m = rtac.model()
    p = m.params
    a, w, d_hat = 0.004, 7.0, 0.1j
    me, Mt = p["m_kg"] * p["e_m"], p["M_kg"] + p["m_kg"]
    Z = p["k_n_per_m"] - Mt * w ** 2 + 1j * p["b_n_s_per_m"] * w
    s_hat = (Z * a - d_hat) / (me * w ** 2)
    assert abs(s_hat) == pytest.approx(ch6.rtac_arm_demand(a, w, d_hat), rel=1e-12)
    assert abs(s_hat) < 1.0
    for t in np.linspace(0.0, 1.0, 7):
        e = np.exp(1j * w * t)
        sig, dsig, ddsig = (s_hat * e).imag, (1j * w * s_hat * e).imag, (-w ** 2 * s_hat * e).imag
        th = np.arcsin(sig)
        dth = dsig / np.cos(th)
        ddth = (ddsig + sig * dth ** 2) / np.cos(th)
        q, dq, ddq = (a * e).imag, (1j * w * a * e).imag, (-w ** 2 * a * e).imag
        x, d = np.array([q, dq, th, dth]), [(d_hat * e).imag]
        f0 = m.rhs(x, [0.0], d)
        tau = (ddth - f0[3]) / m.B(x)[3, 0]  # f is affine in tau
        # Round-off of the phasor algebra against terms ~ k a = 0.8 N: 1e-9 m/s^2.
        assert m.rhs(x, [tau], d)[1] == pytest.approx(ddq, abs=1e-9)


def test_6_7_the_thesis_command_is_unattainable_and_the_map_marks_it():
    w = ch6.RTAC_OMEGA / rtac.TS_S
    assert ch6.rtac_arm_demand(0.015, w, 0.1j) > 4 / np.pi  # the fundamental bound
    assert ch6.rtac_arm_demand(0.005, w, 0.1j) < 1.0
    # A 1 x 1 map, shortened (the full one takes minutes): its one point, 0.005 m at
    # 5 rad/s, needs a demand of 1.45 > 4/pi and must not be reported as followed.
    amps, omegas, ok, metrics = ch6.rtac_amplitude_frequency_map(1, 1, steps=1000)
    assert ok.shape == metrics["final_error_m"].shape == (1, 1)
    demand = ch6.rtac_arm_demand(amps[0], omegas[0] / rtac.TS_S)
    assert metrics["arm_demand"][0, 0] == pytest.approx(demand, rel=1e-12)
    assert demand > 4 / np.pi and not ok[0, 0]


def test_6_7_inputs_of_A1_A2_oscillate_more_than_those_of_A3_A4():
    # The closest pair of the example's four (max |u| after the first third: A1 38.8, A2 29.3,
    # A3 15.7, A4 8.7), over 10000 of its 20000 samples, by which the oscillation has set in.
    late = {sdc: float(np.max(np.abs(tr.u[len(tr.u) // 3:])))
            for sdc, tr in ((s, ch6.rtac_internal_model_run(s, False, steps=10000)) for s in ("A2", "A3"))}
    assert late["A2"] > 1.5 * late["A3"]


def test_6_7_near_the_natural_frequency_larger_amplitudes_are_followed():
    # Without a disturbance, from rest: 0.06 m near the natural frequency (0.0095 rad/sample)
    # is followed more closely, relative to its amplitude, than 0.005 m at 0.0075 rad/sample.
    # 6000 samples: the ratio of the two relative errors has settled (it is ~5 at 10000).
    rel = {}
    for a, om in ((0.06, 0.0095), (0.005, 0.0075)):
        tr = ch6.rtac_internal_model_run("A1", True, amplitude_m=a, omega=om, disturbance_n=0.0,
                                         x0=np.zeros(4), steps=6000)
        rel[a] = tail_max(tr.z, -600) / a
    assert rel[0.06] < rel[0.005] / 2
    # The bound of (5.31) says why: near resonance the arm needs less to move the cart.
    assert ch6.rtac_arm_demand(0.06, 9.5) < ch6.rtac_arm_demand(0.005, 7.5)


# ---- Examples 6.8, 6.9: ball and beam -------------------------------------------------

@pytest.fixture(scope="module")
def ball_beam_full_state():
    # Shortened from 15000 samples: at 0.1 m z has levelled off by 3500; at 0.05 m it is
    # still falling at 4500, which only lowers the ratio tested below.
    return {a: ch6.ball_beam_run("A1", False, amplitude_m=a, steps=4500) for a in (0.1, 0.05)}


def test_6_8_internal_model_tracking_drives_z_down_by_orders(ball_beam_full_state):
    tr = ball_beam_full_state[0.1]
    assert tr.completed
    first, last = tail_max(tr.z, 0, 500), tail_max(tr.z, -600)
    assert last < first / 300 and last < ch6.Z_TOL_FRACTION * 0.1


def test_6_8_the_residual_is_a_nonlinear_effect(ball_beam_full_state):
    # A linear plant's residual would scale with the amplitude (ratio 1 of the relative
    # residuals below) and a quadratic nonlinearity's relative one like it (ratio 2);
    # it falls faster than that (~10 here, ~50 between 0.1 and 0.03 m over 15000 samples).
    rel = {a: tail_max(tr.z, -600) / a for a, tr in ball_beam_full_state.items()}
    assert rel[0.1] / rel[0.05] > (0.1 / 0.05) ** 2


def test_6_8_R2_1e4_A4_oscillates_and_R2_1e5_removes_it():
    # A4 at the thesis's two weights over 7500 of its 15000 samples, by which the bursts have
    # come (max |u| after the first third: 1.65 against 0.098; the example's 1.47, 0.12).
    late = {R2: float(np.max(np.abs(tr.u[len(tr.u) // 3:]))) for R2, tr in
            ((R2, ch6.ball_beam_run("A4", False, R2=R2, steps=7500)) for R2 in (1e4, 1e5))}
    assert late[1e4] > 5 * late[1e5]
    assert late[1e5] < 0.2


def test_6_8_at_omega_0_005_the_sdcs_respond_alike():
    # Fig. 6.21's case, full state: A1 and A4, the two families of SDCs (A1-A3 and A4-A6 each
    # alike to 1e-6), over 6000 samples, by which z has levelled off (at 2.7e-4 and 8.2e-4 in
    # the example's 15000).  Both follow within 1 % with inputs alike to 10 %.
    runs = {s: ch6.ball_beam_run(s, False, R2=1.0, omega=0.005, steps=6000) for s in ("A1", "A4")}
    late = {s: float(np.max(np.abs(tr.u[len(tr.u) // 3:]))) for s, tr in runs.items()}
    for tr in runs.values():
        assert tr.completed and tail_max(tr.z, -600) < ch6.Z_TOL_FRACTION * ch6.BB_AMPLITUDE_M
    assert late["A4"] == pytest.approx(late["A1"], rel=0.1)


def test_6_9_from_identity_the_fpre_gain_stabilises_only_after_the_state_has_diverged():
    # The thesis: Pa,0 = Pa gives the better transient, both converge at the same rate.  From
    # Pa,0 = I the state diverges within 0.35 s, from Pa,0 = Pa it does not.  The cause:
    # A1(x0) of (6.19)-(6.22) written out here has a real eigenvalue of +20.9 rad/s ...
    M, J, g, Ts = 0.1, 1e-5, 9.8, ch6.ball_beam.TS_S
    x1 = ch6.ball_beam.X0[0]
    A_cont = np.array([[0, 1, 0, 0], [0, 0, -g, 0], [0, 0, 0, 1],
                       [-M * g / (M * x1 ** 2 + J), 0, 0, 0]])  # x2 = x3 = x4 = 0 terms vanish
    assert np.max(np.linalg.eigvals(A_cont).real) > 20.0
    # ... and (3.45) from I, iterated here on the frozen augmented plant (3.39), first gives
    # a stabilising gain (3.44) after more than 0.35 s (the example's own loop: k = 508).
    A, B = np.eye(4) + Ts * A_cont, Ts * np.array([[0], [0], [0], [1 / (M * x1 ** 2 + J)]])
    w = 0.001
    Aim, Bim = np.array([[0, 1], [-1, 2 * np.cos(w)]]), np.array([[0.0], [1.0]])  # (3.57)
    Aa = np.block([[A, np.zeros((4, 2))], [-Bim @ np.array([[1.0, 0, 0, 0]]), Aim]])
    Ba = np.vstack([B, np.zeros((2, 1))])
    R1, R2 = ch6.BB_R1, 1e4
    P, first = np.eye(6), None
    for k in range(2000):
        G = Ba.T @ P @ Ba + R2
        if np.max(np.abs(np.linalg.eigvals(Aa - Ba @ np.linalg.solve(G, Ba.T @ P @ Aa)))) < 1:
            first = k
            break
        P = Aa.T @ P @ Aa - Aa.T @ P @ Ba @ np.linalg.solve(G, Ba.T @ P @ Aa) + R1
    assert first is not None and first * Ts > 0.35
    assert ch6.first_stabilising_step(np.eye(6)) == first
    from_identity = ch6.ball_beam_run("A1", True, P0="identity", steps=1000)
    from_are = ch6.ball_beam_run("A1", True, P0="are", steps=1000)
    assert not from_identity.completed and from_identity.t[-1] < 0.5
    assert from_are.completed and np.max(np.abs(from_are.x[:, 2])) < np.pi / 2


def test_6_8_triangle_is_followed_between_corners_and_kicked_at_each():
    # 8000 samples hold the corners at 4500 and 7500 (every 3000 from 1500).  Just before
    # each, z is within 1 % of the 0.1 m amplitude (8.4e-4 measured); each slope reversal,
    # which the double integrator does not model, kicks it to ~0.028, over 1 %.
    tr = ch6.ball_beam_run("A1", True, R2=1.0, command="triangle", steps=8000)
    assert tr.completed
    for corner in (4500, 7500):
        assert tail_max(tr.z, corner - 300, corner) < ch6.Z_TOL_FRACTION * ch6.BB_AMPLITUDE_M
    assert tail_max(tr.z, 4500, 6000) > ch6.Z_TOL_FRACTION * ch6.BB_AMPLITUDE_M


def test_triangle_is_piecewise_linear_with_the_given_amplitude():
    k = np.arange(0, 2 * ch6.TRIANGLE_PERIOD_SAMPLES)
    r = np.array([ch6.triangle(i) for i in k])
    a = ch6.BB_AMPLITUDE_M
    assert r.max() == pytest.approx(a) and r.min() == pytest.approx(-a)
    slope = 4 * ch6.BB_AMPLITUDE_M / ch6.TRIANGLE_PERIOD_SAMPLES
    # |dr/dk| is the constant slope away from the corners (second difference zero there).
    assert np.allclose(np.abs(np.diff(r))[np.abs(np.diff(r, 2, prepend=0, append=0))[1:] < 1e-12],
                       slope, rtol=1e-9)


# ---- Example 6.10: domain of attraction ------------------------------------------------

def test_6_10_every_initial_state_converges_to_zero_error_at_1_minus_1():
    # A 3 x 3 grid with the corners of [-10, 10]^2 (the example runs 7 x 7), shortened from
    # 1000 to 800 samples: the largest final error is then 7e-4, below the 1 % tolerance.
    X1, X2, ok, metrics = ch6.domain_of_attraction("6.10", 3, steps=800)
    assert X1.shape == X2.shape == ok.shape == (3, 3)
    assert {X1.min(), X1.max(), X2.min(), X2.max()} == {-10.0, 10.0}
    assert ok.all(), metrics["final_error"]  # as the thesis found for [-10, 10]^2
    for path in metrics["paths"]:  # and to [1, -d] = [1, -1]: 1e-2 after 800 samples
        assert np.allclose(path[-1], [1.0, -1.0], atol=1e-2)
        assert not np.allclose(path[-1], [1.0, 0.0], atol=0.5)  # not the thesis's [1, 0]


# ---- Example 6.11: ball and beam, domain of attraction ------------------------------------

def test_6_11_grid_is_that_of_fig_6_26_without_x1_0_equal_to_zero():
    x1, x2 = ch6.ball_beam_doa_axes(*ch6.BB_DOA_GRID)
    assert x1.min() > 0 and x1.max() == 60.0 and np.allclose(np.diff(x1), 5.0)
    assert (x2.min(), x2.max()) == (-15.0, 5.0) and np.allclose(np.diff(x2), 2.5)


def test_6_11_some_starts_converge_and_one_turns_the_beam_past_a_quarter_turn():
    # Starts of Fig. 6.26's range with the thesis's 20000 samples.  Under output feedback
    # (q, theta) the near start with x2,0 = -5 m/s turns the beam over and does not converge,
    # the far one does.  Under full state (40 m, -12.5 m/s), of the example's grid, converges
    # after the beam passed 1.78 rad: the thesis's |theta| < pi/2 does not hold.
    out = [[10.0, -5.0, 0, 0], [60.0, -5.0, 0, 0]]
    near, far = (ch6.ball_beam_doa_variant(tr)
                 for tr in ch6.batch_runs(ch6.ball_beam_doa_run, out, "output"))
    assert far["converged"] and far["theta_max_rad"] < np.pi / 2
    assert not near["converged"] and near["theta_max_rad"] > np.pi / 2
    past = ch6.ball_beam_doa_variant(ch6.ball_beam_doa_run([40.0, -12.5, 0.0, 0.0], "full-state"))
    assert past["converged"] and past["theta_max_rad"] > np.pi / 2


def test_6_11_position_only_starts_converge_far_out_on_the_beam():
    # The farthest start, x1,0 = 60 m (the example runs 10..60 m): with the thesis's 20000
    # samples it comes to rest (below 1e-5 of its start; 10000 samples were too few).
    tr = ch6.ball_beam_doa_run([60.0, 0.0, 0.0, 0.0], "position")
    v = ch6.ball_beam_doa_variant(tr)
    assert v["converged"] and v["final_error"] < 1e-5 * 60.0


def test_domain_of_attraction_rejects_unknown_examples():
    with pytest.raises(ValueError, match="6.10"):
        ch6.domain_of_attraction("5.1", 3)
