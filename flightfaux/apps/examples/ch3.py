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
- ``converged`` is command following (:data:`~flightfaux.apps.claims.TRACKING_FRACTION`):
  max |z_k| over the last 10 % of the run below 1 % of the command's 0.5 m.

What the examples find: all four loops (ARE and FPRE, full state and yr only)
drive z to zero despite the unmatched disturbance, as the thesis states.  The
-30 at the bottom of Fig. 3.4 (b) is an axis limit, not the error's level: z
oscillates, so ln|z_k| dips far below its envelope wherever a sample lands near
a zero crossing.  The envelope decays at the spectral radius of Aa + Ba Ka
(0.963 with this module's B, 0.975 with the printed one) to ln|z| = -18.8 at
k = 500 (-13.0 printed), and the lowest samples reach -22.9 (-18.9 printed):
inside the axis's last decade [-30, -20) with (3.64)'s B only.  Fig. 3.9 is
the other way round: its axis ends at -20, which the printed B's output
feedback (-17.3, -18.5) respects and (3.64)'s (-22.9, -22.6) undercuts, so the
two figures were not drawn with one B.  ln||Pa,k - Pa|| falls from 13 to the
round-off floor (-18.5 to -17, 6e-14 of ||Pa||) by k ~ 300; Fig. 3.5's floor, above
-10 (1e-10 of ||Pa|| or more), is the accuracy of the thesis's reference Pa.
The state panels match the figures in part: the FPRE's transient from Pa,0 = I8
leaves Fig. 3.4's x3 and x4 axes and Fig. 3.9's x4 and u axes, which the ARE
loops keep to except x3 in Fig. 3.4 (claims 3.1d, 3.2c).
"""

from __future__ import annotations

import numpy as np

from flightfaux import riccati
from flightfaux.apps.claims import TRACKING_FRACTION, TRACKING_WINDOW, claim
from flightfaux.apps.examples.readings import (
    finite_range,
    panel_ranges,
    scale_claim,
)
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
#: Amplitude of the command r_k [m].
COMMAND_AMPLITUDE_M = 0.5


def command(t: float) -> np.ndarray:
    """r_k = 0.5 sin(0.1 k) m."""
    return np.array([COMMAND_AMPLITUDE_M * np.sin(OMEGA_COMMAND * round(t / two_mass.TS_S))])


def disturbance(t: float) -> np.ndarray:
    """d_k = cos(0.5 k) N."""
    return np.array([np.cos(OMEGA_DISTURBANCE * round(t / two_mass.TS_S))])


def internal_model():
    """The cascade of two undamped oscillators (3.57) at the command and disturbance frequencies."""
    return in_series(oscillator(OMEGA_COMMAND), oscillator(OMEGA_DISTURBANCE))


def augmented_plant(printed_B: bool = False):
    """(Aa, Ba) of (3.39) for the Euler two-mass model and the internal model."""
    model = two_mass.model(printed_B=printed_B).euler(two_mass.TS_S)
    return augmented(model.A(None), model.B(None), model.H, internal_model())


def _law(kind: str, na: int) -> RiccatiLaw:
    if kind == "ARE":
        return RiccatiLaw("fixed", np.eye(na), 1.0, discrete=True)
    return RiccatiLaw("fpre", np.eye(na), 1.0, discrete=True, P0=np.eye(na))


def two_mass_runs(output_feedback: bool, steps: int = STEPS,
                  printed_B: bool = False) -> dict[str, Trajectory]:
    """ARE and FPRE internal-model control of the two-mass system, full state or yr only."""
    model = two_mass.model(printed_B=printed_B).euler(two_mass.TS_S)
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


def error_levels(tr: Trajectory) -> dict:
    """ln|z_k| as Figs. 3.4 (b) and 3.9 (b) draw it: its range over the run, and its envelope
    at the end (ln of max |z_k| over the last 50 steps, one period of the slowest signal
    being 63 steps)."""
    z = np.abs(tr.z[:, 0])
    with np.errstate(divide="ignore"):
        ln_z = np.log(z)
    return {"ln_z_range": finite_range(ln_z), "ln_z_end": float(np.log(z[-50:].max())),
            "peak_u": float(np.abs(tr.u).max())}








def _output(output_feedback: bool, title: str, extra: dict) -> ExampleOutput:
    trajs = two_mass_runs(output_feedback)
    tol = TRACKING_FRACTION * COMMAND_AMPLITUDE_M
    variants = {k: tracking_variant(tr, np.eye(4), tol, TRACKING_WINDOW, **error_levels(tr),
                                     **panel_ranges(tr))
                for k, tr in trajs.items()}
    extra["printed_B"] = {k: {**error_levels(tr), **panel_ranges(tr)} for k, tr in
                          two_mass_runs(output_feedback, printed_B=True).items()}
    figures = {"states": plots.states(trajs, f"{title}: states", command_row=0),
               "input_and_error": plots.inputs(trajs, f"{title}: control and error", error=True)}
    notes = [f"Ts = {two_mass.TS_S} s, r_k = 0.5 sin(0.1 k) m, d_k = cos(0.5 k) N, R1 = I8, "
             "R2 = 1, Pa,0 = I8",
             "Js sums x^T x over the plant's 4 states; u is the force in N (B = 1/m2, see the "
             "two-mass model: the printed B assumes m2 = 1 kg); printed_B: the error levels "
             "with the printed B = [0 0 0 1]^T",
             f"'converged' means max |z_k| over the last 10 % of {STEPS} steps < {tol:g} m"]
    return ExampleOutput(variants=variants, figures=figures, trajectories=trajs, notes=notes,
                         extra=extra)


@example("3.1", "Two-mass system, internal model, full-state feedback: ARE and FPRE")
def example_3_1() -> ExampleOutput:
    Pa, gaps = fpre_gap()
    out = _output(False, "Example 3.1", {"Pa_are": Pa})
    k = np.arange(gaps.size)
    out.figures["Fig3.5_log_gap"] = plots.series(k, {"FPRE": np.log(gaps)},
                                                 "Convergence of Pa,k to Pa", "ln ||Pa,k - Pa||",
                                                 xlabel="Time step (k)")
    out.extra["Pa_gap_final"] = float(gaps[-1] / np.linalg.norm(Pa, 2))
    out.extra["Pa_ln_gap_range"] = finite_range(np.log(gaps))
    return out


@example("3.2", "Two-mass system, internal model, output feedback (yr only): ARE and FPRE")
def example_3_2() -> ExampleOutput:
    out = _output(True, "Example 3.2", {})
    out.notes.append("measured: yr = q1 only; V1 = R1, V2 = R2, Qa,0 = I8, xa,0 = 0")
    return out


# ---- the thesis's claims ------------------------------------------------------------------

T3 = "tests/examples/test_ch3.py::"


def _following(s) -> str:
    return ", ".join(f"{k} max |z| over the last 10 % {v['final_error']:.3g} m" for k, v in
                     s["variants"].items())


def _levels(s) -> str:
    def one(v):
        lo, hi = v["ln_z_range"]
        return f"[{lo:.3g}, {hi:.3g}] (end {v['ln_z_end']:.3g})"
    return ("ln|z|: " + ", ".join(f"{k} {one(v)}" for k, v in s["variants"].items())
            + "; printed B: " + ", ".join(f"{k} {one(v)}" for k, v in s["printed_B"].items()))


claim("3.1a", "3.1", "Fig. 3.4",
      "internal-model full-state feedback, ARE and FPRE, makes q1 follow the harmonic command "
      "while rejecting the unmatched harmonic disturbance",
      _following, test=T3 + "test_command_following_error_tends_to_zero_for_are_and_fpre")
claim("3.1b", "3.1", "Fig. 3.4 (b)",
      "ln|z_k| falls from about 0 to the bottom of the axis, -30, within 500 steps (ticks every 10)",
      _levels, test=T3 + "test_error_levels_of_figs_3_4_and_3_9")
claim("3.1c", "3.1", "Fig. 3.5",
      "Pa,k of the FPRE converges exponentially to Pa: ln||Pa,k - Pa|| falls from the axis's "
      "top interval (10, 15] as a straight line to a floor",
      lambda s: f"ln||Pa,k - Pa|| {s['Pa_ln_gap_range'][1]:.3g} at k = 0 down to "
                f"{s['Pa_ln_gap_range'][0]:.3g}; ||Pa,500 - Pa|| / ||Pa|| = {s['Pa_gap_final']:.3g}",
      test=T3 + "test_fpre_Pa_converges_to_the_dare_solution_and_is_what_the_law_used")
claim("3.2a", "3.2", "Fig. 3.9",
      "with yr = q1 measured only, the augmented observer-based compensator (ARE and FPRE) "
      "follows the command and rejects the disturbance",
      _following, test=T3 + "test_command_following_error_tends_to_zero_for_are_and_fpre")
claim("3.2b", "3.2", "Figs. 3.4 (b), 3.9 (b)",
      "ln|z_k| spans [-20, 10] with output feedback (Fig. 3.9) and reaches below -20 with full "
      "state (Fig. 3.4), for one plant",
      _levels, verdict="inconsistent",
      why="no one B gives both figures: with (3.64)'s B = 1/m2 Fig. 3.4's level is reached "
          "(-22.9) but output feedback undercuts Fig. 3.9's axis (-22.9 < -20); with the printed "
          "B = 1 output feedback fits Fig. 3.9 (-17.3, -18.5) but full state stays above -20 "
          "(-18.9) (docs/examples.md, 3.1)",
      test=T3 + "test_error_levels_of_figs_3_4_and_3_9")

#: Figs. 3.4 and 3.9: (summary key, index, axis, tick) of each state panel and the input's.
FIG_3_4_PANELS = {"x1": ("x_ranges", 0, (-1.0, 1.0), 1.0), "x2": ("x_ranges", 1, (-2.0, 2.0), 2.0),
                  "x3": ("x_ranges", 2, (-2.0, 2.0), 2.0),
                  "x4": ("x_ranges", 3, (-10.0, 10.0), 10.0),
                  "u": ("u_ranges", 0, (-50.0, 50.0), 50.0)}
FIG_3_9_PANELS = {"x1": ("x_ranges", 0, (-1.0, 2.0), 1.0), "x2": ("x_ranges", 1, (-5.0, 5.0), 5.0),
                  "x3": ("x_ranges", 2, (-5.0, 5.0), 5.0),
                  "x4": ("x_ranges", 3, (-20.0, 20.0), 20.0),
                  "u": ("u_ranges", 0, (-50.0, 50.0), 50.0)}
SCALE_TEST = T3 + "test_state_and_input_scales_of_figs_3_4_and_3_9"
scale_claim(
    "3.1d", "Fig. 3.4 (a), (b)", FIG_3_4_PANELS, ("ARE", "FPRE"), SCALE_TEST,
    "x1, x2 and u fill their axes, x3 and x4 leave them: x3 reaches 2.39 (FPRE) and 2.24 (ARE) "
    "above the axis's 2, x4 spans [-12.7, 10.3] with FPRE beyond +-10 (ARE's [-7.46, 8.46] "
    "fits). With the printed B = 1 x4 fits ([-7.96, 6.88]) but x3 still reaches 2.18 (ARE), "
    "so neither B gives the figure's x3 axis")
scale_claim(
    "3.2c", "Fig. 3.9 (a), (b)", FIG_3_9_PANELS, ("ARE", "FPRE"), SCALE_TEST,
    "x1, x2 and x3 fill their axes, x4 and u leave them: FPRE's x4 falls to -23.8 below the "
    "axis's -20 (ARE's [-16.3, 16.2] fits) and its u reaches 50.1, just above 50. With the "
    "printed B = 1 x4 fits ([-18.0, 14.8]) but u spans [-62.1, 59.1] (FPRE), further out")
