"""Batched runs: a stack of starts through one simulation gives each start's own run, to the bit.

Exact equality is the claim, not a tolerance: numpy's ``@``, ``.mT`` and ``np.linalg``
apply the same BLAS/LAPACK kernel to each matrix of a stack as to that matrix alone,
and everything else in a step is elementwise, so every point meets the same sequence
of roundings in a batch as on its own.
"""

import numpy as np
import pytest

from flightfaux import riccati
from flightfaux.apps.examples import ch6_tracking as ch6
from flightfaux.control import Tracking, in_series, oscillator
from flightfaux.control.internal_model import augmented
from flightfaux.models import ball_beam, van_der_pol
from flightfaux.sim import simulate

FIELDS = ("t", "x", "u", "y", "r", "z", "d")


def assert_same_run(batched, single):
    assert batched.failure == single.failure
    for name in FIELDS:
        a, b = getattr(batched, name), getattr(single, name)
        assert (a is None) == (b is None), name
        if a is not None:
            assert np.array_equal(a, b), name


def test_6_10_batch_equals_the_single_runs():
    # 150 samples: the grid's starts are still on their way (none within 1e-3 of the
    # command), and two starts outside the thesis's square diverge within 5 samples.
    x0s = np.array([[3.0, 2.0], [-10.0, 10.0], [10.0, -10.0], [100.0, 0.0], [50.0, 50.0]])
    runs = ch6.vdp_doa_run(x0s, 150)
    assert len(runs) == len(x0s)
    for x0, tr in zip(x0s, runs, strict=True):
        assert_same_run(tr, ch6.vdp_doa_run(x0, 150))
    assert [tr.completed for tr in runs] == [True, True, True, False, False]
    assert all("diverged" in tr.failure for tr in runs[3:])
    assert all(tr.final_error() > ch6.VDP_DOA_Z_TOL for tr in runs[:3])  # not converged yet


@pytest.mark.parametrize("feedback", ["full-state", "output"])
def test_6_11_batch_equals_the_single_runs_and_a_diverging_start_leaves_alone(feedback):
    # A ball started at 995 m and rolling outwards passes 1 km after 100 samples (0.1 s);
    # the starts beside it must run the whole horizon, as they do on their own.
    x0s = np.array([[30.0, -5.0, 0.0, 0.0], [995.0, 50.0, 0.0, 0.0], [60.0, 5.0, 0.0, 0.0]])
    runs = ch6.ball_beam_doa_run(x0s, feedback, 150)
    for x0, tr in zip(x0s, runs, strict=True):
        assert_same_run(tr, ch6.ball_beam_doa_run(x0, feedback, 150))
    assert [tr.steps for tr in runs] == [150, 100, 150]
    assert "diverged" in runs[1].failure and runs[0].completed and runs[2].completed


def test_batch_runs_reruns_a_batch_that_raises_point_by_point():
    def picky(x0s, steps):  # a batch raises, as a Riccati failure of any one point would
        if np.ndim(x0s) == 2:
            raise riccati.RiccatiError("forward difference Riccati solution is no longer finite")
        return ch6.vdp_doa_run(x0s, steps)

    x0s = [[3.0, 2.0], [100.0, 0.0]]
    runs = ch6.batch_runs(picky, x0s, 20)
    for x0, tr in zip(x0s, runs, strict=True):
        assert_same_run(tr, ch6.vdp_doa_run(np.array(x0), 20))


PLANTS = [
    (van_der_pol.model(), np.array([[3.0, 2.0], [-1.5, 0.5], [0.0, -7.0]])),
    (ball_beam.model(), np.array([[0.02, 0.1, 0.0, 0.0], [30.0, -5.0, 0.3, -2.0],
                                  [-1.0, 2.0, -1.2, 4.0]])),
]


@pytest.mark.parametrize("plant,X", PLANTS, ids=["van_der_pol", "ball_beam"])
def test_models_take_a_batch_of_states(plant, X):
    U, D = np.array([[0.5], [-2.0], [1.0]]), np.array([[0.1], [0.0], [-0.3]])
    euler = plant.euler(0.01)
    assert np.array_equal(euler.step(X, U, D), np.array([euler.step(x, u, d)
                                                          for x, u, d in zip(X, U, D)]))
    for sdc in plant.parameterizations:
        m = plant.using(sdc)
        A, B = m.A(X), m.B(X)
        assert A.shape == (3, plant.n, plant.n)
        assert np.array_equal(A, np.array([m.A(x) for x in X]))
        assert np.array_equal(np.broadcast_to(B, (3, plant.n, 1)), np.array([m.B(x) for x in X]))
        if sdc not in m.exact:
            continue  # the Jacobian model AJ is no factorisation of f
        # The SDC is an exact factorisation on every point of the batch: A(x) x + B u + D1 d = f.
        # 1e-12 relative: a few roundings of terms of order |x|^3 at most.
        f = m.rhs(X, U, D)
        fac = ((A @ X[..., None]) + (B @ U[..., None]) + m.D1(X) @ D[..., None])[..., 0]
        assert np.allclose(fac, f, rtol=1e-12, atol=1e-12 * np.abs(f).max())


def test_simulate_refuses_a_state_of_the_wrong_shape_and_a_policy_without_batches():
    m = van_der_pol.model().euler(van_der_pol.TS_S)
    with pytest.raises(ValueError, match=r"\(B, 2\)"):
        simulate(m, None, np.zeros((2, 2, 2)), steps=1)
    continuous = van_der_pol.model()
    tracking = Tracking(continuous, "sdre", 1.0, 0.01, dt=0.01)
    with pytest.raises(ValueError, match="one at a time"):
        simulate(continuous, tracking, np.zeros((3, 2)), steps=1, dt=0.01)


@pytest.mark.parametrize("R2", [1.0, 1e8])
def test_dare_of_a_stack_is_the_dare_of_each_point(R2):
    # Example 6.6's augmented plant at three states.  With R2 = 1 the symplectic residuals fall
    # either side of the 1e-9 acceptance (1.2e-9, 5.7e-10, 1.0e-9), with R2 = 1e8 all are refused:
    # both paths of the stack, the one-call fast path and scipy point by point, are exercised.
    plant = van_der_pol.model().using("A1").euler(van_der_pol.TS_S)
    im = in_series(oscillator(ch6.VDP_OMEGA_COMMAND), oscillator(ch6.VDP_OMEGA_DISTURBANCE))
    X = np.array([ch6.VDP_IM_X0, [3.0, -2.0], [-8.0, 1.0]])
    A, B = augmented(plant.A(X), plant.B(X), plant.H, im)
    R1 = np.eye(6)
    P = riccati.dare(A, B, R1, R2)
    for i in range(len(X)):
        assert np.array_equal(P[i], riccati.dare(A[i], B, R1, R2))
        # The DARE holds at each point: 1e-9 relative is the solvers' acceptance threshold.
        assert riccati.dare_residual(P[i], A[i], B, R1, R2) < 1e-9


def test_dare_of_a_stack_whose_points_differ_in_spectrum_kind():
    # Example 6.11's estimator DAREs at four first estimates: for x1 = 60 m the symplectic matrix
    # has only real eigenvalues and for x1 = 0 complex ones, so eig returns the stack complex;
    # each point must still be solved as eig of it alone (real vectors) would have it.
    plant = ball_beam.model().using("A1").euler(ball_beam.TS_S)
    X = np.array([[0.0, 0.0, 0.0, 0.0], [60.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0],
                  [60.0, 0.0, 0.0, 0.0]])
    A, Ct, V1, V2 = plant.A(X).mT, ball_beam.C.T, np.eye(4), 1e2 * np.eye(2)
    Q = riccati.dare(A, Ct, V1, V2)
    for i in range(len(X)):
        assert np.array_equal(Q[i], riccati.dare(A[i], Ct, V1, V2))
