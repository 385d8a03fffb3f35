"""Examples 3.1 and 3.2: the internal model principle on the two-mass system."""

import json

import numpy as np
import pytest

from flightfaux import riccati
from flightfaux.apps.claims import RICCATI_GAP, TRACKING_FRACTION
from flightfaux.apps.examples import ch3
from flightfaux.apps.examples.readings import (
    fills_axis,
    panel_fits,
    panel_ranges,
)
from flightfaux.apps.examples.registry import run_example
from flightfaux.control import InternalModelControl
from flightfaux.models import two_mass
from flightfaux.sim import simulate


@pytest.fixture(scope="module", params=[False, True], ids=["full_state", "output"])
def runs(request):
    return request.param, ch3.two_mass_runs(output_feedback=request.param)


def window_peaks(tr, width=50):
    z = np.abs(tr.z[:, 0])
    return np.array([z[i:i + width].max() for i in range(0, z.size, width)])


def test_command_following_error_tends_to_zero_for_are_and_fpre(runs):
    _, trajs = runs
    for kind, tr in trajs.items():
        assert tr.completed, kind
        peaks = window_peaks(tr)
        # (3.54) / (3.93): z -> 0 despite the harmonic disturbance: below 1 % of the 0.5 m
        # command over the last 10 % of the run (it is at 1e-7 m there), and still shrinking.
        assert np.abs(tr.z[-50:, 0]).max() < TRACKING_FRACTION * ch3.COMMAND_AMPLITUDE_M, kind
        assert np.all(np.diff(np.log(peaks[2:])) < 0), kind


def test_full_state_are_error_decays_at_the_closed_loop_spectral_radius():
    trajs = ch3.two_mass_runs(output_feedback=False)
    Aa, Ba = ch3.augmented_plant()
    Pa = riccati.dare(Aa, Ba, np.eye(8), np.eye(1))
    rho = np.max(np.abs(np.linalg.eigvals(Aa + Ba @ riccati.discrete_gain(Pa, Aa, Ba, np.eye(1)))))
    peaks = window_peaks(trajs["ARE"])
    observed = np.log(peaks[-1] / peaks[-3]) / 100
    # The slowest pole pair dominates after ~300 steps; 10 % on the rate allows the
    # next pair (|z| = 0.86) and the window sampling of an oscillating envelope.
    assert observed == pytest.approx(np.log(rho), rel=0.1)


def test_fpre_Pa_converges_to_the_dare_solution_and_is_what_the_law_used():
    Pa, gaps = ch3.fpre_gap()
    Aa, Ba = ch3.augmented_plant()
    assert riccati.dare_residual(Pa, Aa, Ba, np.eye(8), np.eye(1)) < 1e-10
    # Fig. 3.5: from ||Pa,0 - Pa|| = 5e5 (ln 13.1, in the axis's top interval (10, 15]) down
    # to the round-off floor of ||Pa|| (~5e5 * 1e-13; the thesis's floor, above -10, is that
    # of its reference Pa), far below the RICCATI_GAP meaning of converged.
    assert 10.0 < np.log(gaps[0]) <= 15.0
    assert gaps[-1] < 1e-9 * np.linalg.norm(Pa, 2) < RICCATI_GAP * np.linalg.norm(Pa, 2)
    assert np.all(np.diff(np.log(gaps[:300])) < 0)  # exponential convergence before the floor
    # The controller's own Pa,k after 500 steps is the same recursion.
    model = two_mass.model().euler(two_mass.TS_S)
    law = ch3._law("FPRE", 8)
    policy = InternalModelControl(model, ch3.internal_model(), law)
    simulate(model, policy, two_mass.X0, steps=ch3.STEPS, command=ch3.command,
             disturbance=ch3.disturbance)
    P = np.eye(8)
    for _ in range(ch3.STEPS):
        P = riccati.fpre_discrete_step(P, Aa, Ba, np.eye(8), np.eye(1))
    np.testing.assert_allclose(law.P, P, rtol=1e-12, atol=1e-12 * np.abs(P).max())


@pytest.fixture(scope="module")
def all_runs():
    """Both loops of Examples 3.1 (False) and 3.2 (True), for (3.64)'s B and the printed B."""
    return {(fb, printed): ch3.two_mass_runs(fb, printed_B=printed)
            for fb in (False, True) for printed in (False, True)}


@pytest.fixture(scope="module")
def levels(all_runs):
    """ln|z| range of each loop, for (3.64)'s B and the printed B."""
    return {key: {k: ch3.error_levels(tr)["ln_z_range"] for k, tr in trajs.items()}
            for key, trajs in all_runs.items()}


def test_error_levels_of_figs_3_4_and_3_9(levels):
    # Fig. 3.4 (b), full state, axis [-30, 0]: reached with (3.64)'s B (lowest samples -22.9),
    # not with the printed B (-18.9, whose axis would end at -20).
    for lo, hi in levels[False, False].values():
        assert fills_axis(lo, hi, (-30.0, 0.0), 10.0)
    assert all(lo > -20.0 for lo, _ in levels[False, True].values())
    # Fig. 3.9 (b), output feedback, axis [-20, 10]: the printed B fits it, (3.64)'s undercuts it.
    for lo, hi in levels[True, True].values():
        assert fills_axis(lo, hi, (-20.0, 10.0), 10.0)
    assert all(lo < -20.0 for lo, _ in levels[True, False].values())


def fits(trajs, panels):
    """Which panels of a figure the runs' curves fill (claims 3.1d, 3.2c)."""
    summary = {"variants": {k: panel_ranges(tr) for k, tr in trajs.items()}}
    return {label: ok for label, (_, ok) in panel_fits(summary, panels, trajs).items()}


def test_state_and_input_scales_of_figs_3_4_and_3_9(all_runs):
    full, output = all_runs[False, False], all_runs[True, False]
    # Fig. 3.4: x1, x2, u fill their axes; x3 (both loops) leaves +-2, x4 (FPRE) leaves +-10.
    assert fits(full, ch3.FIG_3_4_PANELS) == dict(x1=True, x2=True, x3=False, x4=False, u=True)
    assert all(tr.x[:, 2].max() > 2.0 for tr in full.values())
    assert np.abs(full["ARE"].x[:, 3]).max() <= 10.0 < np.abs(full["FPRE"].x[:, 3]).max()
    # The printed B brings x4 inside +-10, not x3 inside +-2.
    assert fits(all_runs[False, True], ch3.FIG_3_4_PANELS) == dict(x1=True, x2=True, x3=False,
                                                                   x4=True, u=True)
    # Fig. 3.9: x1-x3 fill their axes; FPRE's x4 leaves +-20 (ARE's does not) and its u +-50.
    assert fits(output, ch3.FIG_3_9_PANELS) == dict(x1=True, x2=True, x3=True, x4=False, u=False)
    assert np.abs(output["ARE"].x[:, 3]).max() <= 20.0 < np.abs(output["FPRE"].x[:, 3]).max()
    assert np.abs(output["ARE"].u).max() <= 50.0 < np.abs(output["FPRE"].u).max()
    # The printed B brings x4 inside +-20 and sends u further out (beyond 60).
    assert fits(all_runs[True, True], ch3.FIG_3_9_PANELS) == dict(x1=True, x2=True, x3=True,
                                                                  x4=True, u=False)
    assert np.abs(all_runs[True, True]["FPRE"].u).max() > 60.0


def test_run_example_3_2_writes_summary_and_figures(tmp_path):
    summary = run_example("3.2", tmp_path)
    data = json.loads((tmp_path / "summary.json").read_text())
    assert data["example"] == "3.2" and set(data["variants"]) == {"ARE", "FPRE"}
    for v in data["variants"].values():
        assert {"converged", "final_error", "Js", "Jc"} <= set(v) and v["converged"] is True
    assert summary["figures"] and all((tmp_path / f).is_file() for f in summary["figures"])
