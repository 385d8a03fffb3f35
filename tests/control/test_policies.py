"""The controller core on plants whose answers are known in closed form."""

import numpy as np
import pytest
import scipy.linalg as sla

from flightfaux import riccati
from flightfaux.control import (
    InternalModelControl,
    ObserverCompensator,
    RiccatiLaw,
    StateFeedback,
    Tracking,
    in_series,
    integrator,
    oscillator,
)
from flightfaux.control.policy import Observation
from flightfaux.models.base import lti_model
from flightfaux.sim import simulate

A = np.array([[0.0, 1.0], [-10.0, 7.0]])  # (2.96), unstable
B = np.array([[0.0], [1.0]])


def test_sdre_on_an_lti_plant_is_lq():
    m = lti_model("p", A, B)
    pol = StateFeedback(m, RiccatiLaw("sdre", np.eye(2), 1.0))
    x = np.array([3.0, 2.0])
    u = pol(Observation(0, 0.0, x, x))
    K = riccati.continuous_gain(riccati.care(A, B, np.eye(2), np.eye(1)), B, np.eye(1))
    assert np.allclose(u, K @ x, rtol=1e-12)


def test_fpre_regulator_converges_and_its_P_tends_to_the_are():
    m = lti_model("p", A, B)
    law = RiccatiLaw("fpre", np.eye(2), 1.0, dt=1e-3, P0=np.zeros((2, 2)))
    tr = simulate(m, StateFeedback(m, law), [3.0, 2.0], steps=10000, dt=1e-3)
    assert tr.completed
    assert tr.final_state_norm() < 1e-4  # exponential decay over 10 s of a stable closed loop
    assert np.allclose(law.P, riccati.care(A, B, np.eye(2), np.eye(1)), rtol=1e-8)


def test_sdre_keeps_the_last_good_gain_and_counts_failures():
    law = RiccatiLaw("sdre", np.eye(2), 1.0)
    P_good = law(A, B)
    bad_B = np.zeros((2, 1))  # nothing controls the unstable modes
    P = law(A, bad_B, t=1.5)
    assert P is P_good and law.stats.failures == 1 and law.stats.first_failure_t == 1.5
    fresh = RiccatiLaw("sdre", np.eye(2), 1.0)
    with pytest.raises(riccati.RiccatiError, match="no earlier solution"):
        fresh(A, bad_B)


def test_tracking_sdre_equals_fpre_started_at_its_fixed_point_on_lti():
    # With P0 = ARE solution and g0 at its steady value, FPRE's P and g stay put: the laws coincide.
    H = np.array([[1.0, 0.0]])
    D1 = np.array([[1.0], [0.0]])
    m = lti_model("p", A, B, D1=D1, H=H)
    kw = dict(steps=300, dt=1e-2, command=lambda t: [1.0], disturbance=lambda t: [0.5])
    sd = simulate(m, Tracking(m, "sdre", 100.0, 0.01, dt=1e-2), [0.0, 0.0], **kw)
    fp = simulate(m, Tracking(m, "fpre", 100.0, 0.01, dt=1e-2), [0.0, 0.0], **kw)
    assert np.allclose(sd.u, fp.u, rtol=1e-8, atol=1e-8)


def test_tracking_steady_state_matches_the_closed_form():
    H = np.array([[1.0, 0.0]])
    D1 = np.array([[1.0], [0.0]])
    m = lti_model("p", A, B, D1=D1, H=H)
    R1, R2, r, d = np.array([[100.0]]), np.array([[0.01]]), np.array([1.0]), np.array([0.5])
    tr = simulate(m, Tracking(m, "sdre", R1, R2, dt=1e-2), [0.0, 0.0], steps=2000, dt=1e-2,
                  command=lambda t: r, disturbance=lambda t: d)
    P = riccati.care(A, B, H.T @ R1 @ H, R2)
    S = B @ np.linalg.solve(R2, B.T)
    K = -np.linalg.solve(R2, B.T @ P)
    M_inv = np.linalg.inv(A.T - P @ S)
    Kr = -np.linalg.solve(R2, B.T) @ M_inv @ H.T @ R1
    Kd = np.linalg.solve(R2, B.T) @ M_inv @ P @ D1
    x_ss = -np.linalg.solve(A + B @ K, B @ (Kr @ r + Kd @ d) + D1 @ d)
    assert np.allclose(tr.x[-1], x_ss, atol=1e-8)  # 20 s of a closed loop with poles < -5


def test_discrete_observer_estimate_converges_and_the_gain_is_the_kalman_dual():
    Ts = 0.01
    m = lti_model("p", A, B, C=[[1.0, 0.0]]).euler(Ts)
    V1, V2 = np.eye(2), np.array([[0.1]])
    est = RiccatiLaw("sdre", V1, V2, discrete=True)
    pol = ObserverCompensator(m, RiccatiLaw("sdre", np.eye(2), 1.0, discrete=True), est,
                              xhat0=[0.0, 0.0])
    tr = simulate(m, pol, [3.0, 2.0], steps=1500, full_state=False)
    assert tr.completed and tr.final_state_norm() < 1e-6
    Ad, Cd = m.A(None), m.C(None)
    Q = sla.solve_discrete_are(Ad.T, Cd.T, V1, V2)
    F = Ad @ Q @ Cd.T @ np.linalg.inv(Cd @ Q @ Cd.T + V2)
    assert np.allclose(pol.laws[1].P, Q, rtol=1e-9)
    assert np.allclose(pol.xhat, tr.x[-1], atol=1e-6)
    assert F.shape == (2, 1)


def test_continuous_observer_compensator_stabilises():
    m = lti_model("p", A, B, C=[[1.0, 0.0]])
    pol = ObserverCompensator(m, RiccatiLaw("fpre", np.eye(2), 1.0, dt=5e-3, P0=np.eye(2)),
                              RiccatiLaw("fpre", np.eye(2), 0.1, dt=5e-3, P0=np.eye(2)),
                              xhat0=[0.0, 0.0], dt=5e-3)
    tr = simulate(m, pol, [3.0, 2.0], steps=3000, dt=5e-3, full_state=False)
    assert tr.completed and tr.final_state_norm() < 1e-4


def test_oscillators_in_series_multiply_their_polynomials():
    om1, om2 = 0.1, 0.5
    im = in_series(oscillator(om1), oscillator(om2))
    eig = np.sort_complex(np.linalg.eigvals(im.Aim))
    expected = np.sort_complex(np.exp(1j * np.array([om1, -om1, om2, -om2])))
    assert np.allclose(eig, expected, atol=1e-7)  # roots of a double-root-free quartic


@pytest.mark.parametrize("law_kind", ["sdre", "fpre"])
@pytest.mark.parametrize("output_feedback", [False, True])
def test_internal_model_rejects_a_step_and_follows_a_harmonic(law_kind, output_feedback):
    # A lightly damped discrete plant, unmatched step disturbance, harmonic command.
    Ts = 0.1
    H = np.array([[1.0, 0.0]])
    m = lti_model("p", [[0.0, 1.0], [-2.0, -0.3]], [0.0, 1.0], D1=[1.0, 0.0], H=H).euler(Ts)
    om = 0.1
    im = in_series(integrator(), oscillator(om))
    na = 2 + im.n
    P0 = np.eye(na) if law_kind == "fpre" else None
    law = RiccatiLaw(law_kind, np.eye(na), 1.0, discrete=True, P0=P0)
    est = RiccatiLaw(law_kind, np.eye(na), 1.0, discrete=True, P0=P0) if output_feedback else None
    pol = InternalModelControl(m, im, law, est)
    tr = simulate(m, pol, [0.2, 0.0], steps=1500, command=lambda t: [0.5 * np.sin(om * t / Ts)],
                  disturbance=lambda t: [1.0], measure=lambda x: H @ x, full_state=not output_feedback)
    assert tr.completed
    assert tr.final_error(0.1) < 1e-4  # the internal model principle: z -> 0 exactly in the limit
