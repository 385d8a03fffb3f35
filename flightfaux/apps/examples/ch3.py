"""Examples 3.1 and 3.2: internal-model control of the two-mass system (Chapter 3).

The Euler model (3.62) of the two-mass system (3.63)-(3.65) with Ts = 0.1 s
follows the harmonic command r_k = 0.5 sin(0.1 k) m while rejecting the
harmonic disturbance d_k = cos(0.5 k) N.  The internal model is the cascade
of the two undamped oscillators (3.57) at 0.1 and 0.5 rad/sample; the
controller is InternalModelControl with R1 = I8, R2 = 1 and either the ARE
gain (3.42)-(3.43) ("fixed" law) or the FPRE gain (3.44)-(3.45) from
Pa,0 = I8.  Example 3.2 measures only yr = q1 and adds the augmented observer
(3.72)-(3.77) with V1 = R1, V2 = R2, Qa,0 = I8 and xa,0 = 0.

Choices and deviations (also in the notes):
- Js of (2.94) sums x^T x over the plant's four states (the R1 block that
  weighs them); the internal model's state is the controller's own.
- The input is the force on m2 in newtons: the two-mass module follows (3.64),
  B = [0 0 0 1/m2]^T, not the printed [0 0 0 1]^T, so u is half the thesis's.
- ``converged`` is command following: max |z_k| over the last 10 % of the
  run below ``Z_TOL``.

What the examples find: all four loops (ARE and FPRE, full state and yr only)
drive z to zero despite the unmatched disturbance, as the thesis states; by
k = 500 |z| is ~1e-8 m (ln|z| ~ -17, where Fig. 3.4 (b) reaches about -30:
the loop differs, B being twice the printed one), and for the full-state ARE
loop it decays at the spectral radius 0.963 of Aa + Ba Ka.  ln||Pa,k - Pa||
falls from 13 to the round-off floor (-10, 1e-10 of ||Pa||) by k ~ 300, the
range of Fig. 3.5.
"""

from __future__ import annotations

import numpy as np

from flightfaux import riccati
from flightfaux.apps.examples.registry import ExampleOutput, example, tracking_variant
from flightfaux.control import InternalModelControl, RiccatiLaw, in_series, oscillator
from flightfaux.control.internal_model import augmented
from flightfaux.models import two_mass
from flightfaux.sim import Trajectory, simulate
from flightfaux.telemetry import plots

#: Command and disturbance frequencies of Example 3.1 [rad/sample].
OMEGA_COMMAND, OMEGA_DISTURBANCE = 0.1, 0.5
#: Horizon of Figs. 3.4, 3.5 and 3.9 [samples].
STEPS = 500
#: Largest |z_k| over the last 10 % of the run that counts as command following [m].
Z_TOL = 1e-6


def command(t: float) -> np.ndarray:
    """r_k = 0.5 sin(0.1 k) m."""
    return np.array([0.5 * np.sin(OMEGA_COMMAND * round(t / two_mass.TS_S))])


def disturbance(t: float) -> np.ndarray:
    """d_k = cos(0.5 k) N."""
    return np.array([np.cos(OMEGA_DISTURBANCE * round(t / two_mass.TS_S))])


def internal_model():
    """The cascade of two undamped oscillators (3.57) at the command and disturbance frequencies."""
    return in_series(oscillator(OMEGA_COMMAND), oscillator(OMEGA_DISTURBANCE))


def augmented_plant():
    """(Aa, Ba) of (3.39) for the Euler two-mass model and the internal model."""
    model = two_mass.model().euler(two_mass.TS_S)
    return augmented(model.A(None), model.B(None), model.H, internal_model())


def _law(kind: str, na: int) -> RiccatiLaw:
    if kind == "ARE":
        return RiccatiLaw("fixed", np.eye(na), 1.0, discrete=True)
    return RiccatiLaw("fpre", np.eye(na), 1.0, discrete=True, P0=np.eye(na))


def two_mass_runs(output_feedback: bool, steps: int = STEPS) -> dict[str, Trajectory]:
    """ARE and FPRE internal-model control of the two-mass system, full state or yr only."""
    model = two_mass.model().euler(two_mass.TS_S)
    im = internal_model()
    na = model.n + im.n
    out = {}
    for kind in ("ARE", "FPRE"):
        # V1 = R1 = I, V2 = R2 = 1, Qa,0 = Pa,0 = I: the estimator law is the regulator's twin.
        policy = InternalModelControl(model, im, _law(kind, na),
                                      _law(kind, na) if output_feedback else None,
                                      xhat0=np.zeros(na), extra_measurement=False)
        out[kind] = simulate(model, policy, two_mass.X0, steps=steps, command=command,
                             disturbance=disturbance, measure=lambda x: model.H @ x,
                             full_state=not output_feedback)
    return out


def fpre_gap(steps: int = STEPS) -> tuple[np.ndarray, np.ndarray]:
    """(Pa, ||Pa,k - Pa||_2 for k = 0 .. steps): the difference equation (3.45) from Pa,0 = I."""
    Aa, Ba = augmented_plant()
    R1, R2 = np.eye(Aa.shape[0]), np.eye(1)
    Pa = riccati.dare(Aa, Ba, R1, R2)
    P, gaps = R1.copy(), []
    for _ in range(steps + 1):
        gaps.append(np.linalg.norm(P - Pa, 2))
        P = riccati.fpre_discrete_step(P, Aa, Ba, R1, R2)
    return Pa, np.array(gaps)


def _output(trajs: dict[str, Trajectory], title: str, extra: dict) -> ExampleOutput:
    variants = {k: tracking_variant(tr, np.eye(4), Z_TOL) for k, tr in trajs.items()}
    figures = {"states": plots.states(trajs, f"{title}: states", command_row=0),
               "input_and_error": plots.inputs(trajs, f"{title}: control and error", error=True)}
    notes = [f"Ts = {two_mass.TS_S} s, r_k = 0.5 sin(0.1 k) m, d_k = cos(0.5 k) N, R1 = I8, "
             "R2 = 1, Pa,0 = I8",
             "Js sums x^T x over the plant's 4 states; u is the force in N (B = 1/m2, see the "
             "two-mass model: the printed B assumes m2 = 1 kg)",
             f"'converged' means max |z_k| over the last 10 % of {STEPS} steps < {Z_TOL:g} m"]
    return ExampleOutput(variants=variants, figures=figures, trajectories=trajs, notes=notes,
                         extra=extra)


@example("3.1", "Two-mass system, internal model, full-state feedback: ARE and FPRE")
def example_3_1() -> ExampleOutput:
    Pa, gaps = fpre_gap()
    out = _output(two_mass_runs(output_feedback=False), "Example 3.1", {"Pa_are": Pa})
    k = np.arange(gaps.size)
    out.figures["Fig3.5_log_gap"] = plots.series(k, {"FPRE": np.log(gaps)},
                                                 "Convergence of Pa,k to Pa", "ln ||Pa,k - Pa||",
                                                 xlabel="Time step (k)")
    out.extra["Pa_gap_final"] = float(gaps[-1])
    return out


@example("3.2", "Two-mass system, internal model, output feedback (yr only): ARE and FPRE")
def example_3_2() -> ExampleOutput:
    out = _output(two_mass_runs(output_feedback=True), "Example 3.2", {})
    out.notes.append("measured: yr = q1 only; V1 = R1, V2 = R2, Qa,0 = I8, xa,0 = 0")
    return out
