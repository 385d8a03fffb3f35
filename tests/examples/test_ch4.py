"""Examples 4.1-4.7: FPRE on the LTV benchmark plants, and the thesis's claims as found."""

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flightfaux import riccati
from flightfaux.apps.examples import ch4
from flightfaux.apps.examples.registry import available, run_example
from flightfaux.models import flexible_beam, mathieu, rotating_disc


def test_every_example_of_chapter_4_is_registered():
    assert {f"4.{i}" for i in range(1, 8)} <= set(available())


def test_example_4_1_open_loop_diverges_and_fpre_stabilises_from_every_P0():
    x0 = mathieu.X0
    opened = ch4.open_loop(mathieu.model(), x0, ch4.MATHIEU_HORIZON_S, ch4.MATHIEU_DT_S)
    # Fig. 4.1: inside the first instability tongue the free response grows (~8x in 20 s).
    assert opened.final_state_norm() > 5 * np.linalg.norm(x0)
    runs = ch4._mathieu_runs(1.0, output=False)  # the example's own settings
    for label, tr in runs.items():
        assert tr.completed and tr.final_state_norm() < ch4.X_TOL * np.linalg.norm(x0), label
    # The FPRE forgets P0: after 20 s the three solutions coincide (exponential convergence
    # to the one periodic solution): spread 2e-11 relative measured, 1e-8 allowed.
    final = [tr.diagnostics["P_norm"][-1] for tr in runs.values()]
    assert np.ptp(final) < 1e-8 * final[0]


def test_example_4_3_output_feedback_stabilises_the_mathieu_equation():
    # 10 s instead of the example's 20 s (time): the state is at 0.5-0.7 % of ||x0|| by then.
    runs = ch4._mathieu_runs(1.0, output=True, horizon_s=10.0)
    for label, tr in runs.items():
        assert tr.completed and tr.final_state_norm() < 1e-2 * np.linalg.norm(mathieu.X0), label


@pytest.mark.parametrize("output", [False, True], ids=["full_state", "output"])
def test_examples_4_2_and_4_4_fpre_brings_the_rotating_disc_home(output):
    est = dict(V1=np.eye(4), V2=np.eye(2), Q0=np.zeros((4, 4))) if output else None
    tr = ch4.stabilisation_runs(rotating_disc.model(), rotating_disc.X0, 10.0, dt=ch4.DISC_DT_S,
                                horizon_s=ch4.DISC_HORIZON_S, P0_scales={"P0=I": 1.0},
                                estimator=est)["P0=I"]
    # One P0 of the example's three, over the example's 60 s: a tenfold decay.
    x0_norm = np.linalg.norm(rotating_disc.X0)
    assert tr.completed and tr.final_state_norm() < ch4.DISC_X_TOL * x0_norm
    # The thrust turns with the disc: u must change sign as the body rotates (period 2 pi s).
    assert np.any(tr.u[:, 0] > 0) and np.any(tr.u[:, 0] < 0)


def test_example_4_5_beam_has_an_uncontrollable_and_an_unobservable_mode():
    model = flexible_beam.model()
    B, C = model.B(None)[:, 0], model.C(None)[0]
    # x_a = L/4 is a node of mode 4, x_s = L/3 of mode 3 (sin(pi) = 0, to round-off).
    assert abs(B[5 + 3]) < 1e-13 * np.abs(B).max() and abs(C[2]) < 1e-15
    with pytest.raises(riccati.RiccatiError):
        riccati.care(model.A(None, 0.0), model.B(None), np.eye(10), np.array([[0.01]]))


def test_example_4_5_fpre_output_feedback_makes_the_modal_amplitudes_decay():
    # R2 = 0.1 (the Pareto sweep's end) over 1.5 s instead of R2 = 1e-3 over 3 s (time):
    # the first mode peaks at ~0.7 m while P builds up from 0, then decays.
    tr = ch4.stabilisation_runs(flexible_beam.model(), ch4.BEAM_X0, 0.1, dt=ch4.BEAM_DT_S,
                                horizon_s=1.5, P0_scales={"P0=0": 0.0},
                                estimator=dict(V1=np.eye(10), V2=0.1, Q0=np.zeros((10, 10))))["P0=0"]
    assert tr.completed
    peak = np.abs(tr.x[:, :5]).max(axis=0)
    tail = np.abs(tr.x[-1000:, :5]).max(axis=0)  # the last 0.5 s
    assert np.all(tail[[0, 1, 2, 4]] < 0.1 * peak[[0, 1, 2, 4]])
    # Mode 4 is neither actuated nor disturbed: it stays at the round-off of sin(pi).
    assert peak[3] < 1e-15


def test_fpre_step_on_the_beam_matches_an_adaptive_reference():
    # 0.1 s of the beam's FPRE (R2 = 0.1, P0 = 0) against an adaptive DOP853 reference.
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
    # residual stays (5.5e-4), below the Z_TOL = 1e-3 the example uses.
    assert z[steps_12s:].max() < ch4.Z_TOL


def harmonic_amplitudes(tr, steps, omega, harmonics=(1, 2)):
    """Least-squares amplitudes of z at h * omega over the last ``steps`` samples (plus a mean)."""
    t = tr.t[:-1][-steps:]
    cols = [np.ones_like(t)]
    for h in harmonics:
        cols += [np.cos(h * omega * t), np.sin(h * omega * t)]
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), tr.z[-steps:, 0], rcond=None)
    return coef[0], [float(np.hypot(*coef[1 + 2 * i:3 + 2 * i])) for i in range(len(harmonics))]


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
    omega = mathieu.model().params["omega_rad_s"]
    amp = {}
    for name in ("full state", "output"):
        tr = step_runs[name]
        mean, (a1, a2) = harmonic_amplitudes(tr, 1000, omega)
        amp[name] = a1
        # The integrator removes the mean of z (sum z = change of x_im, bounded) ...
        assert abs(mean) < 0.05 * a1, name
        # ... but not the oscillation at the stiffness frequency, which dominates the residual.
        assert a1 > 5 * a2 and a1 > 0.5 * np.abs(tr.z[-1000:, 0]).max(), name
    # The thesis sees it for output feedback only; here full state has it too, 10x smaller.
    assert 0.005 < amp["full state"] < 0.1 * amp["output"]


def test_example_4_7_oscillator_at_the_stiffness_frequency_removes_that_residual(step_runs):
    omega = mathieu.model().params["omega_rad_s"]
    _, (before, _) = harmonic_amplitudes(step_runs["full state"], 1000, omega)
    tr = step_runs["full state + oscillator"]
    _, (a1, a2) = harmonic_amplitudes(tr, 1000, omega)
    # The internal model now contains omega: its amplitude falls by > 1e5 (to round-off of the
    # fit) and what remains is the second harmonic, which the internal model lacks.
    assert a1 < 1e-5 * before and a2 > 10 * a1
    assert np.abs(tr.z[-1000:, 0]).max() < 1e-6


def test_run_example_4_6_writes_summary_and_figures(tmp_path, monkeypatch):
    # A 10 s horizon instead of 60 s: this checks the files, the claims are tested above.
    monkeypatch.setattr(ch4, "TRACKING_HORIZON_S", 10.0)
    summary = run_example("4.6", tmp_path)
    data = json.loads((tmp_path / "summary.json").read_text())
    assert data["example"] == "4.6" and set(data["variants"]) == {"step", "harmonic"}
    for v in data["variants"].values():
        assert {"converged", "final_error", "Js", "Jc"} <= set(v)
    assert summary["figures"] and all((tmp_path / f).is_file() for f in summary["figures"])
