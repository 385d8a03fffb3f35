"""Examples 4.1-4.7: FPRE control of linear time-varying plants (Chapter 4).

Section 4.1 stabilises three LTV plants with the FPRE (4.2)-(4.4), full state
(StateFeedback) or through the observer-based compensator (4.10)-(4.13)
(ObserverCompensator), for the initial conditions P0 = 0, I, 10 I:

    4.1  Mathieu equation (4.5)-(4.7), full state      R2 = 1,   Pareto R2 in [0.1, 10]
    4.2  rotating disc (4.8), full state                R2 = 10,  Pareto R2 in [10, 100]
    4.3  Mathieu equation, output q                     R2 = 1,   Pareto R2 in [0.1, 10]
    4.4  rotating disc, output x and y                  R2 = 10,  Pareto R2 in [10, 100]
    4.5  flexible beam (4.15)-(4.22), output v(x_s)     R2 = 1e-3, P0 = 0, with and without
                                                        a white-noise force; Pareto R2 1e-3..0.1

Section 4.2 follows commands on the Mathieu equation with the disturbance of (4.29):

    4.6  continuous tracking FPRE with the g-equation (4.26)-(4.28) (Tracking)
    4.7  discrete internal-model control (3.37)-(3.80) on the Euler model, Ts = 0.01 s
         (InternalModelControl), full state and output feedback

Choices where the thesis is silent or garbled (also in each example's notes):
- Steps: 0.01 s (Mathieu), 0.01 s (disc), 0.5 ms (beam: its fifth mode is at
  1759 rad/s).  The disc's B(t) turns at 1 rad/s, and the laws and the
  observer hold A, B at their values at the start of each step, so the
  controller's model lags the plant by half a step: an error of first order in
  the step.  For Example 4.4's P0 = 0 Js is 15.7, 14.4, 13.9 at 0.02, 0.01,
  0.005 s, extrapolating to 13.4, which an independent integration with B(t)
  inside each RK4 step gives; 0.01 s keeps the error to 7 % at half the cost
  of 0.005 s.
- "x(0) = 0" of Examples 4.3, 4.4 and 4.5 is read as the compensator's
  initial estimate; the plants start from Examples 4.1 and 4.2's states, and
  the beam from f_1(0) = 0.05 m (no value is printed).
- The rotation rate of the disc is the module's 1 rad/s (not printed).
- Example 4.6's "R1 = I03" is read as R1 = 10^3; Example 4.7's "R2 = 108" and
  "R2 = 102" as 10^8 and 10^2 (with 10^8 and the oscillator at the stiffness
  frequency the peak input is ~60, the scale of Fig. 4.17).  The ramp/step
  command rises from 0 to 1 over the first 10 s.  Step commands and
  disturbances start at k = 0 in Example 4.7.
- The white noise of Example 4.5 is drawn once per control step from a
  seeded generator (``NOISE_SEED``), so runs are reproducible.
- ``converged`` in the standard meanings of :mod:`flightfaux.apps.claims`:
  regulation, ||x(t_end)|| below 1 % of ||x0||; tracking, max |z| over the
  last 10 % of the run below 1 % of the command's amplitude (1 in every
  tracking case).  The disc's loops are slow (R2 >= 10): they need 120 s, twice
  the span of Figs. 4.4 and 4.8, to reach 1 %, so the disc runs 120 s.

What the examples find (their claims, at the end of this module, say it in numbers):
- FPRE stabilises the Mathieu equation, whose open loop diverges, and the disc
  (in 120 s), from P0 = 0, I and 10 I, full state and output feedback.  The
  Pareto curves leave the thesis's axes in 4.1, 4.3, 4.4 and 4.5 (4.2's stay).
- The state and input panels: Figs. 4.2 (a) and 4.4 are filled as drawn; in
  Fig. 4.6 x1 and x2 (P0 = 10 I) dip below their axes and u stops short of its
  top interval, in Fig. 4.8 u does (peak 1.13 on an axis to 2).
- Example 4.5 with the printed positions: x_a = L/4 is a node of mode 4 and
  x_s = L/3 a node of mode 3, so mode 4 is uncontrollable and mode 3
  unobservable; the ARE has no stabilising solution, yet the FPRE runs (those
  modes are decoupled and start at rest; x_d = 3L/4 is also a node of mode 4).
  With the printed B and D1 the nominal R2 = 1e-3 regulates the beam within
  3 s (5.8e-5 of ||x0||); the point-force scaling made that R2 876 times
  lighter, and its loop is still at 22 % then.
- Example 4.7: with the integrator alone a residual oscillation at the
  stiffness frequency stays, for output feedback (amplitude 0.22) and also,
  smaller (0.017), for full-state feedback, where the thesis reports none.
  The oscillator at the stiffness frequency removes it, leaving the second
  harmonic.  The harmonic case from Pa,0 = I6 starts with almost no gain: the
  unstable plant reaches |z| ~ 25 and u ~ 7e3 (Fig. 4.18 shows +-100) before
  the gain builds up; with Fig. 4.17's Pa,0 = Pa, R2 = 10^8 it keeps to the
  figure's scales.
- Example 4.6: the step command is followed to 5.5e-4 (periodic residual of
  the LTV loop); the harmonic command leaves |z| ~ 0.14, since the forward g
  of (4.27) is the causal response of a stable filter where the optimal g of
  (3.21) is the anti-causal one: the two agree only for constant commands.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from flightfaux.apps.claims import (
    REGULATION_FRACTION,
    TRACKING_FRACTION,
    TRACKING_WINDOW,
    claim,
)
from flightfaux.apps.examples.readings import (
    finite_range,
    number,
    panel_ranges,
    scale_claim,
    span,
)
from flightfaux.apps.examples.registry import (
    ExampleOutput,
    example,
    regulation_variant,
    tracking_variant,
)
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
from flightfaux.models import flexible_beam, mathieu, rotating_disc
from flightfaux.models.base import PseudoLinearModel
from flightfaux.sim import Trajectory, simulate
from flightfaux.telemetry import plots

MATHIEU_DT_S, MATHIEU_HORIZON_S = 0.01, 20.0
DISC_DT_S, DISC_HORIZON_S = 0.01, 120.0
#: Span of the disc's Figs. 4.4 and 4.8 [s] (the runs go on to DISC_HORIZON_S).
DISC_FIGURE_S = 60.0
BEAM_DT_S, BEAM_HORIZON_S = 5e-4, 3.0
#: Initial modal state of the beam (a choice): f_1 = 0.05 m, all else at rest.
BEAM_X0 = np.eye(10)[0] * 0.05
NOISE_SEED = 0
#: Amplitude of every command of Section 4.2 (unit steps, sin with amplitude 1).
COMMAND_AMPLITUDE = 1.0
#: P0 = scale * I for the three initial conditions of Section 4.1.
P0_SCALES = {"P0=0": 0.0, "P0=I": 1.0, "P0=10I": 10.0}
#: Points of each Pareto sweep, log-spaced; odd so that the nominal R2 (the middle or an
#: end of each range) is one of them and its runs are reused.
PARETO_SIZE = 9


# ---- Section 4.1: stabilisation -----------------------------------------------------------

def open_loop(model: PseudoLinearModel, x0, horizon_s: float, dt: float) -> Trajectory:
    """u = 0: a law whose P is held at zero gives K = 0."""
    zero = np.zeros((model.n, model.n))
    law = RiccatiLaw("schedule", np.eye(model.n), 1.0, schedule=lambda t: zero)
    return simulate(model, StateFeedback(model, law), x0, steps=round(horizon_s / dt), dt=dt)


def stabilisation_runs(model: PseudoLinearModel, x0, R2: float, *, dt: float, horizon_s: float,
                       P0_scales: dict[str, float] = P0_SCALES, estimator: dict | None = None,
                       disturbance: Callable | None = None) -> dict[str, Trajectory]:
    """FPRE from P0 = scale * I for each entry of ``P0_scales``, R1 = I.

    ``estimator`` = dict(V1=, V2=, Q0=) selects output feedback (4.10)-(4.13):
    y = C x from the model, estimate starting at zero.
    """
    n = model.n
    out = {}
    for label, scale in P0_scales.items():
        law = RiccatiLaw("fpre", np.eye(n), R2, dt=dt, P0=scale * np.eye(n))
        if estimator is None:
            policy = StateFeedback(model, law)
        else:
            est = RiccatiLaw("fpre", estimator["V1"], estimator["V2"], dt=dt, P0=estimator["Q0"])
            policy = ObserverCompensator(model, law, est, xhat0=np.zeros(n), dt=dt)
        out[label] = simulate(model, policy, x0, steps=round(horizon_s / dt), dt=dt,
                              disturbance=disturbance, full_state=estimator is None)
    return out


def pareto_sweep(runs: Callable[[float], dict[str, Trajectory]], R2_values, R1,
                 known: dict[float, dict[str, Trajectory]] | None = None) -> dict[str, dict]:
    """Js (2.94, no final weight) and Jc (2.95) of every variant ``runs(R2)`` returns, per R2.

    ``known`` maps an R2 to runs already made (the example's nominal weight).
    """
    known = known or {}
    out: dict[str, dict[str, list]] = {}
    for R2 in R2_values:
        R2 = float(R2)
        for label, tr in (known[R2] if R2 in known else runs(R2)).items():
            row = out.setdefault(label, {"R2": [], "Js": [], "Jc": [], "completed": []})
            row["R2"].append(float(R2))
            row["Js"].append(tr.state_cost(R1))
            row["Jc"].append(tr.control_cost())
            row["completed"].append(tr.completed)
    return out


def pareto_facts(pareto: dict) -> dict[str, dict]:
    """Per curve: its points, the ranges of Jc and Js, and whether it is a tradeoff (as R2
    falls, Jc rises and Js falls, point after point)."""
    out = {}
    for label, v in pareto.items():
        order = np.argsort(v["R2"])[::-1]  # R2 falling
        Jc, Js = np.asarray(v["Jc"])[order], np.asarray(v["Js"])[order]
        out[label] = {"points": int(np.sum(v["completed"])), "Jc_range": finite_range(Jc),
                      "Js_range": finite_range(Js),
                      "tradeoff": bool(np.all(np.diff(Jc) > 0) and np.all(np.diff(Js) < 0))}
    return out


def _pareto_figure(pareto: dict, title: str):
    curves = {k: (np.array(v["Jc"])[v["completed"]], np.array(v["Js"])[v["completed"]])
              for k, v in pareto.items()}
    return plots.pareto(curves, title)


def regulated(trajs: dict[str, Trajectory], figure_s: float | None = None) -> dict[str, dict]:
    """Each run judged as a regulator: ||x(t_end)|| < REGULATION_FRACTION ||x0||; with the
    ranges of its states and input over the figure's first ``figure_s`` (all by default)."""
    x0 = next(iter(trajs.values())).x[0]
    tol = REGULATION_FRACTION * np.linalg.norm(x0)
    return {k: regulation_variant(tr, np.eye(len(x0)), tol, u_range=finite_range(tr.u[:, 0]),
                                 **panel_ranges(tr, figure_s))
            for k, tr in trajs.items()}


def _stabilisation_output(name: str, trajs: dict[str, Trajectory], pareto: dict, notes: list,
                          phase: bool, figure_s: float | None = None) -> ExampleOutput:
    variants = regulated(trajs, figure_s)
    closed = {k: v for k, v in trajs.items() if k != "open loop"}
    figures = {"states": plots.phase(closed, f"{name}: phase portrait") if phase
               else plots.states(closed, f"{name}: states"),
               "input": plots.inputs(closed, f"{name}: control input"),
               "pareto": _pareto_figure(pareto, f"{name}: Pareto curves")}
    if "open loop" in trajs:
        figures["open_loop"] = plots.phase({"open loop": trajs["open loop"]},
                                           f"{name}: open loop")
    return ExampleOutput(variants=variants, figures=figures, trajectories=trajs, notes=notes,
                         extra={"pareto": pareto, "pareto_facts": pareto_facts(pareto)})


def _mathieu_runs(R2: float, output: bool, horizon_s: float = MATHIEU_HORIZON_S):
    estimator = dict(V1=np.eye(2), V2=1.0, Q0=np.eye(2)) if output else None
    return stabilisation_runs(mathieu.model(), mathieu.X0, R2, dt=MATHIEU_DT_S,
                              horizon_s=horizon_s, estimator=estimator)


def _disc_runs(R2: float, output: bool, horizon_s: float = DISC_HORIZON_S):
    estimator = dict(V1=np.eye(4), V2=np.eye(2), Q0=np.zeros((4, 4))) if output else None
    return stabilisation_runs(rotating_disc.model(), rotating_disc.X0, R2, dt=DISC_DT_S,
                              horizon_s=horizon_s, estimator=estimator)


def _mathieu_example(output: bool) -> ExampleOutput:
    trajs = _mathieu_runs(1.0, output)
    pareto = pareto_sweep(lambda R2: _mathieu_runs(R2, output), np.logspace(-1, 1, PARETO_SIZE),
                          np.eye(2), known={1.0: trajs})
    if not output:  # Fig. 4.1
        trajs["open loop"] = open_loop(mathieu.model(), mathieu.X0, MATHIEU_HORIZON_S,
                                       MATHIEU_DT_S)
    how = ("output q (C = [1 0]), V1 = I, V2 = 1, Q0 = I, estimate from 0" if output
           else "full state")
    notes = [f"alpha = beta = b = 1, omega = 2 rad/s, x0 = [2, 2], R1 = I, R2 = 1, {how}; "
             f"step {MATHIEU_DT_S} s over {MATHIEU_HORIZON_S:g} s (chosen)",
             f"'converged' means ||x(t_end)|| < {REGULATION_FRACTION:g} ||x0||; Pareto over "
             f"{PARETO_SIZE} R2 in [0.1, 10]"]
    return _stabilisation_output("Mathieu equation", trajs, pareto, notes, phase=True)


def _disc_example(output: bool) -> ExampleOutput:
    trajs = _disc_runs(10.0, output)
    pareto = pareto_sweep(lambda R2: _disc_runs(R2, output), np.logspace(1, 2, PARETO_SIZE),
                          np.eye(4), known={10.0: trajs})
    how = ("outputs x and y (the model's choice of C), V1 = I, V2 = I, Q0 = 0, estimate from 0"
           if output else "full state")
    notes = [f"omega = 1 rad/s (module default: not printed), x0 = [1, 0, 1, 0], R1 = I, R2 = 10, "
             f"{how}; step {DISC_DT_S} s over {DISC_HORIZON_S:g} s (chosen)",
             f"'converged' means ||x(t_end)|| < {REGULATION_FRACTION:g} ||x0||; Pareto over "
             f"{PARETO_SIZE} R2 in [10, 100]"]
    return _stabilisation_output("Rotating disc", trajs, pareto, notes, phase=False,
                                 figure_s=DISC_FIGURE_S)


@example("4.1", "Mathieu equation: FPRE full-state stabilisation, P0 = 0, I, 10I")
def example_4_1() -> ExampleOutput:
    return _mathieu_example(output=False)


@example("4.2", "Rotating disc: FPRE full-state stabilisation, P0 = 0, I, 10I")
def example_4_2() -> ExampleOutput:
    return _disc_example(output=False)


@example("4.3", "Mathieu equation: FPRE output-feedback stabilisation, P0 = 0, I, 10I")
def example_4_3() -> ExampleOutput:
    return _mathieu_example(output=True)


@example("4.4", "Rotating disc: FPRE output-feedback stabilisation, P0 = 0, I, 10I")
def example_4_4() -> ExampleOutput:
    return _disc_example(output=True)


def beam_noise(horizon_s: float = BEAM_HORIZON_S, dt: float = BEAM_DT_S) -> Callable:
    """The white noise d at x_d: one N(0, 2) sample per control step, seeded."""
    samples = np.random.default_rng(NOISE_SEED).normal(
        0.0, flexible_beam.DISTURBANCE_STD_N, round(horizon_s / dt) + 1)
    return lambda t: samples[round(t / dt)][None]


#: R2 of the beam's Pareto sweep, Fig. 4.13's range [1e-3, 0.1].
BEAM_PARETO_R2 = tuple(np.logspace(-3, -1, PARETO_SIZE))


def beam_runs(R2: float = 1e-3, horizon_s: float = BEAM_HORIZON_S, point_force: bool = False,
              disturbed: tuple[bool, ...] = (False, True)) -> dict[str, Trajectory]:
    """Output feedback from P0 = Q0 = 0 (R1 = V1 = I, V2 = 0.1), without and with the noise,
    on the printed model, or with ``point_force`` on the beam whose u and d are forces in N
    (B, D1 scaled by 2 / (m L))."""
    model = flexible_beam.model(printed_B=not point_force)
    estimator = dict(V1=np.eye(10), V2=0.1, Q0=np.zeros((10, 10)))
    out = {}
    for noisy in disturbed:
        label = "with disturbance" if noisy else "no disturbance"
        out[label] = stabilisation_runs(model, BEAM_X0, R2, dt=BEAM_DT_S, horizon_s=horizon_s,
                                        P0_scales={"P0=0": 0.0}, estimator=estimator,
                                        disturbance=beam_noise(horizon_s) if noisy else None
                                        )["P0=0"]
    return out


def beam_deflection(traj: Trajectory, position_m: float) -> np.ndarray:
    """v(position, t) = sum_i f_i(t) phi_i(position), (4.17)."""
    p = flexible_beam.model().params
    return traj.x[:, :p["n_modes"]] @ flexible_beam.mode_shapes(position_m, p["length_m"],
                                                                p["n_modes"])


def beam_levels(traj: Trajectory, position_m: float) -> dict:
    """The levels Figs. 4.11-4.12 draw: v(x_a)'s range and its rms over the last 10 %."""
    v = beam_deflection(traj, position_m)
    tail = v[-max(1, v.size // 10):]
    return {"v_xa_range_m": finite_range(v), "v_xa_tail_rms_m": float(np.sqrt(np.mean(tail**2)))}


@example("4.5", "Flexible beam under periodic axial load: FPRE output-feedback stabilisation")
def example_4_5() -> ExampleOutput:
    model = flexible_beam.model(printed_B=True)
    xa = model.params["xa_m"]
    trajs = beam_runs()
    opened = open_loop(model, BEAM_X0, 1.0, BEAM_DT_S)
    forces = beam_runs(point_force=True)
    pareto = pareto_sweep(beam_runs, BEAM_PARETO_R2, np.eye(10), known={1e-3: trajs})
    runs = {**trajs, "open loop": opened, **{f"{k}, point force": v for k, v in forces.items()}}
    variants = {k: {**v, **beam_levels(runs[k], xa)} for k, v in regulated(runs).items()}
    t = trajs["no disturbance"].t
    figures = {
        "Fig4.11_open_loop": plots.series(opened.t, {"open loop": beam_deflection(opened, xa)},
                                          "Beam, open loop", "v(x_a) (m)"),
        "Fig4.12a_deflection": plots.series(
            t, {k: beam_deflection(tr, xa) for k, tr in trajs.items()}, "Beam, output feedback",
            "v(x_a) (m)"),
        "Fig4.12b_input": plots.inputs(trajs, "Beam, output feedback: control input"),
        "Fig4.13_pareto": _pareto_figure(pareto, "Beam: Pareto curves, R2 in [1e-3, 0.1]"),
    }
    notes = ["aluminium, L = 1 m, 5 mm square, 5 modes, x_a = L/4, x_s = L/3, x_d = 3L/4, "
             "P1 = 30 N, P2 = 10 N, omega = 10 rad/s; B and D1 as printed (u, d act on the modal "
             "accelerations); the 'point force' variants scale both by 2/(m L) = 29.6 1/kg, so "
             "that u and d are forces in N",
             f"R1 = I, R2 = 1e-3, V1 = I, V2 = 0.1, P0 = Q0 = 0, estimate from 0, f_1(0) = 0.05 m "
             f"(chosen); step {BEAM_DT_S:g} s over {BEAM_HORIZON_S:g} s; noise seed {NOISE_SEED}",
             f"'converged' means ||x(t_end)|| < {REGULATION_FRACTION:g} ||x0|| (the noisy runs "
             "cannot: the noise keeps exciting the beam; v_xa_tail_rms_m is their level); Pareto "
             f"over {PARETO_SIZE} R2 in [1e-3, 0.1]",
             "mode 4 is uncontrollable (x_a, x_d are its nodes) and mode 3 unobservable (x_s is "
             "its node): no stabilising ARE exists; the FPRE laws still run"]
    return ExampleOutput(variants=variants, figures=figures, trajectories=runs, notes=notes,
                         extra={"pareto": pareto, "pareto_facts": pareto_facts(pareto)})


# ---- Section 4.2: command following -------------------------------------------------------

TRACKING_HORIZON_S = 60.0


def tracked(trajs: dict[str, Trajectory], R1) -> dict[str, dict]:
    """Each run judged as a tracker (max |z| over the last TRACKING_WINDOW below
    TRACKING_FRACTION of the amplitude 1), with the levels the figures draw: ln|z| and u."""
    tol = TRACKING_FRACTION * COMMAND_AMPLITUDE
    out = {}
    for k, tr in trajs.items():
        with np.errstate(divide="ignore"):
            ln_z = np.log(np.abs(tr.z[:, 0]))
        out[k] = tracking_variant(tr, R1, tol, TRACKING_WINDOW, ln_z_range=finite_range(ln_z),
                                  u_range=finite_range(tr.u[:, 0]),
                                  x_ranges=[finite_range(c) for c in tr.x.T])
    return out


def tracking_scenarios() -> dict[str, tuple[Callable, Callable]]:
    """(command, disturbance) of Example 4.6: steps at 5 s and 30 s; harmonics."""
    return {"step": (lambda t: np.array([1.0 if t >= 5.0 else 0.0]),
                     lambda t: np.array([1.0 if t >= 30.0 else 0.0])),
            "harmonic": (lambda t: np.array([np.sin(0.5 * t)]),
                         lambda t: np.array([0.1 * np.cos(0.05 * t)]))}


def tracking_runs(horizon_s: float = TRACKING_HORIZON_S) -> dict[str, Trajectory]:
    """Tracking FPRE (4.26)-(4.28): R1 = 10^3 on z, R2 = 0.1, P0 = I, g(0) = 0, x0 = [-1, -1]."""
    model = mathieu.model()
    out = {}
    for name, (r, d) in tracking_scenarios().items():
        policy = Tracking(model, "fpre", 1e3, 0.1, dt=MATHIEU_DT_S, P0=np.eye(2), g0=np.zeros(2))
        out[name] = simulate(model, policy, mathieu.X0_TRACKING,
                             steps=round(horizon_s / MATHIEU_DT_S), dt=MATHIEU_DT_S,
                             command=r, disturbance=d)
    return out


@example("4.6", "Mathieu equation: tracking FPRE with the g-equation, steps and harmonics")
def example_4_6() -> ExampleOutput:
    trajs = tracking_runs(TRACKING_HORIZON_S)
    variants = tracked(trajs, np.eye(2))
    figures = {}
    for k, tr in trajs.items():
        figures[f"{k}_states"] = plots.states({k: tr}, f"Tracking FPRE, {k}: states",
                                              command_row=0)
        figures[f"{k}_input_and_error"] = plots.inputs({k: tr}, f"Tracking FPRE, {k}", error=True)
    notes = ["R1 = 10^3 (printed 'I03'), R2 = 0.1, P0 = I, g(0) = 0, x0 = [-1, -1], D1 = [1, 0]^T, "
             f"step {MATHIEU_DT_S} s over {TRACKING_HORIZON_S:g} s",
             "step: unit command at 5 s, unit disturbance at 30 s; harmonic: r = sin(0.5 t), "
             "d = 0.1 cos(0.05 t)",
             f"'converged' means max |z| over the last 10 % < {TRACKING_FRACTION:g} (the "
             "commands' amplitude is 1); the g-equation has no integral action, so a residual "
             "error is expected"]
    return ExampleOutput(variants=variants, figures=figures, trajectories=trajs, notes=notes)


#: Stiffness frequency of the Mathieu equation in rad/sample at Ts = 0.01 s.
STIFFNESS_OMEGA = mathieu.model().params["omega_rad_s"] * mathieu.TS_S


def _ramp_step(t: float) -> np.ndarray:
    return np.array([min(t / 10.0, 1.0)])


def internal_model_cases() -> dict[str, dict]:
    """The scenarios of Example 4.7 (Figs. 4.16-4.18); R1 = None means the identity."""
    Ts = mathieu.TS_S
    one = lambda t: np.array([1.0])
    with_osc = in_series(integrator(), oscillator(STIFFNESS_OMEGA))
    harmonic = dict(im=in_series(oscillator(0.005), oscillator(STIFFNESS_OMEGA)),
                    R1=np.diag([1.0, 1.0, 0.1, 0.1, 0.1, 0.1]), R2=1e2, V2=0.1, P0="identity",
                    command=lambda t: np.array([np.sin(0.005 * round(t / Ts))]),
                    disturbance=lambda t: np.array([0.1 * np.cos(0.05 * round(t / Ts))]),
                    steps=6000)
    step = dict(im=integrator(), R1=None, R2=10.0, V2=1.0, P0="are", command=one,
                disturbance=one, steps=5000)
    slow = dict(im=with_osc, R1=None, R2=1e8, V2=1.0, P0="are", disturbance=one, steps=5000)
    return {
        "step, full state": {**step, "output": False},
        "step, output": {**step, "output": True},
        "step + oscillator, output": {**slow, "command": one, "output": True},
        "ramp/step + oscillator, output": {**slow, "command": _ramp_step, "output": True},
        "harmonic, full state": {**harmonic, "output": False},
        "harmonic, output": {**harmonic, "output": True},
        # Not printed: the settings of Fig. 4.17 (Pa,0 = Pa, R2 = 10^8) on the harmonic case,
        # the ones at which its loop stays on the scales of Fig. 4.18 (docs/examples.md, 4.7).
        "harmonic, full state, Pa,0 = Pa, R2 = 1e8": {**harmonic, "output": False, "P0": "are",
                                                      "R2": 1e8},
    }


def stiffness_residual(traj: Trajectory, steps: int = 1000, harmonics=(1, 2)) -> dict:
    """Least-squares mean and amplitudes of z at h times the stiffness frequency over the last
    ``steps`` samples: what an internal model without that frequency leaves."""
    omega = mathieu.model().params["omega_rad_s"]
    t = traj.t[:-1][-steps:]
    cols = [np.ones_like(t)]
    for h in harmonics:
        cols += [np.cos(h * omega * t), np.sin(h * omega * t)]
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), traj.z[-steps:, 0], rcond=None)
    return {"mean": float(coef[0]),
            "amplitudes": [float(np.hypot(*coef[1 + 2 * i:3 + 2 * i])) for i in range(len(harmonics))]}


def internal_model_run(case: dict, steps: int | None = None) -> Trajectory:
    """One case of :func:`internal_model_cases` on the Euler Mathieu model, x0 = [-1, -1]."""
    model = mathieu.model().euler(mathieu.TS_S)
    im = case["im"]
    na = model.n + im.n

    R1 = np.eye(na) if case["R1"] is None else case["R1"]

    def law(R2):
        P0 = np.eye(na) if case["P0"] == "identity" else "are"
        return RiccatiLaw("fpre", R1, R2, discrete=True, P0=P0)

    estimator = law(case["V2"]) if case["output"] else None  # V1 = R1
    policy = InternalModelControl(model, im, law(case["R2"]), estimator,
                                  xhat0=np.zeros(na), extra_measurement=False)
    return simulate(model, policy, mathieu.X0_TRACKING, steps=steps or case["steps"],
                    command=case["command"], disturbance=case["disturbance"],
                    measure=lambda x: model.H @ x, full_state=not case["output"])


@example("4.7", "Mathieu equation: internal-model command following and disturbance rejection")
def example_4_7() -> ExampleOutput:
    trajs = {name: internal_model_run(case) for name, case in internal_model_cases().items()}
    variants = tracked(trajs, np.eye(2))
    for k in ("step, full state", "step, output", "step + oscillator, output"):
        variants[k]["stiffness_residual"] = stiffness_residual(trajs[k])
    groups = {"Fig4.16_step": ("step, full state", "step, output"),
              "Fig4.17_ramp": ("step + oscillator, output", "ramp/step + oscillator, output"),
              "Fig4.18_harmonic": ("harmonic, full state", "harmonic, output")}
    figures = {}
    for fig, names in groups.items():
        sel = {k: trajs[k] for k in names}
        figures[f"{fig}_states"] = plots.states(sel, fig, command_row=0)
        figures[f"{fig}_input_and_error"] = plots.inputs(sel, fig, error=True)
    notes = ["Ts = 0.01 s Euler model, x0 = [-1, -1], estimate from 0, V1 = R1",
             "step cases: integrator IM, R1 = I, R2 = 10, V2 = 1, Pa,0 = Pa and Qa,0 = Qa (DARE "
             "at k = 0); with the oscillator at the stiffness frequency (0.02 rad/sample): "
             "R2 = 10^8 (printed '108'); ramp over the first 10 s (chosen)",
             "harmonic: r = sin(0.005 k), d = 0.1 cos(0.05 k), IM = oscillators at 0.005 and "
             "0.02 rad/sample, R1 = diag(I2, 0.1 I4), R2 = 10^2, V2 = 0.1, Pa,0 = Qa,0 = I6",
             f"'converged' means max |z| over the last 10 % < {TRACKING_FRACTION:g} (the "
             "commands' amplitude is 1); Js sums x^T x over the plant's 2 states",
             "stiffness_residual: mean and amplitudes at 1 and 2 times the stiffness frequency of "
             "z over the last 1000 steps (least squares)"]
    return ExampleOutput(variants=variants, figures=figures, trajectories=trajs, notes=notes)


# ---- the thesis's claims ------------------------------------------------------------------

T4 = "tests/examples/test_ch4.py::"


def _regulation(s, names=("P0=0", "P0=I", "P0=10I")) -> str:
    x0 = {"4.1": mathieu.X0, "4.3": mathieu.X0}.get(s["example"], rotating_disc.X0)
    return "||x(t_end)|| / ||x0||: " + ", ".join(
        f"{k} {number(s['variants'][k]['final_error'] / np.linalg.norm(x0))}" for k in names)


def _pareto(s) -> str:
    return "; ".join(f"{k}: {v['points']} points, Jc {span(v['Jc_range'])}, Js {span(v['Js_range'])}, "
                     f"tradeoff {v['tradeoff']}" for k, v in s["pareto_facts"].items())


for _id, _fig, _what in (("4.1", "Fig. 4.2", "full-state FPRE"),
                         ("4.2", "Fig. 4.4", "full-state FPRE"),
                         ("4.3", "Fig. 4.6", "the observer-based FPRE compensator"),
                         ("4.4", "Fig. 4.8", "the observer-based FPRE compensator")):
    _plant = "the Mathieu equation" if _id in ("4.1", "4.3") else "the rotating disc"
    claim(f"{_id}a", _id, _fig,
          f"{_what} stabilises {_plant} from P0 = 0, I and 10 I",
          _regulation, test=T4 + {
          "4.1": "test_example_4_1_open_loop_diverges_and_fpre_stabilises_from_every_P0",
          "4.3": "test_example_4_3_output_feedback_stabilises_the_mathieu_equation"}.get(
          _id, "test_examples_4_2_and_4_4_fpre_brings_the_rotating_disc_home"))

claim("4.1c", "4.1", "Fig. 4.1",
      "the uncontrolled Mathieu equation diverges from x0 = [2, 2] over 20 s",
      lambda s: "||x(20 s)|| / ||x0|| = "
                + number(s["variants"]["open loop"]["final_error"] / np.linalg.norm(mathieu.X0)),
      test=T4 + "test_example_4_1_open_loop_diverges_and_fpre_stabilises_from_every_P0")
claim("4.1d", "4.1", "Fig. 4.2 (b)",
      "the control input spans the axis [-20, 5] (ticks every 5)",
      lambda s: "u: " + ", ".join(f"{k} {span(s['variants'][k]['u_range'])}"
                                  for k in ("P0=0", "P0=I", "P0=10I")),
      test=T4 + "test_example_4_1_open_loop_diverges_and_fpre_stabilises_from_every_P0")
PARETO_TEST = T4 + "test_pareto_points_against_the_thesis_axes"


def _pareto_claim(id: str, fig: str, thesis: str, why: str = "", test: str = PARETO_TEST):
    """A claim on where a Pareto figure's curves lie; a ``why`` makes it one that differs."""
    claim(id, id[:-1], fig, thesis, _pareto, test=test,
          **(dict(verdict="differs", why=why) if why else {}))


_pareto_claim(
    "4.1b", "Fig. 4.3",
    "the Pareto curves of P0 = 0, I, 10 I for R2 in [0.1, 10] lie on Jc in [1, 100] (log axis)",
    "P0 = 10 I at R2 = 0.1 starts at u(0) = -R2^-1 b (P0 x0)_2 = -200 with an initial gain of "
    "100 1/s, so Jc ~ u(0)^2 / 200 = 200 (421 measured) exceeds the axis; P0 = 0 at R2 = 10 "
    "falls to Jc = 0.32, below it (docs/examples.md, 4.1)")
_pareto_claim(
    "4.2b", "Fig. 4.5",
    "the Pareto curves of P0 = 0, I, 10 I for R2 in [10, 100] span Jc over the decades "
    "[1e-2, 1e1] (log axis)")
_pareto_claim(
    "4.3b", "Fig. 4.7",
    "the Pareto curves for R2 in [0.1, 10] lie on Jc in [0, 4], Js in [9, 13.5]",
    "the data are printed (plant, weights, Q0, V1, V2; x0 = [2, 2] is Example 4.1's) and fix "
    "the costs: all three P0 at R2 >= 5.6 cost Js 13.6-15.0, above the axis (docs/examples.md, "
    "4.3)")
_pareto_claim(
    "4.4b", "Fig. 4.9",
    "the Pareto curves of the three P0 for R2 in [10, 100] lie on Jc in [0, 7], Js in [12, 28]",
    "computed over nine R2: P0 = 10 I at R2 = 10 lies at Js 45, Jc 18 (37.5, 13.9 in an "
    "independent integration that keeps B(t) inside each step), above the axes: with Q0 = 0 "
    "the estimate stays near 0 while Q(t) builds up, and P0 = 10 I's large initial gain acts "
    "on that wrong estimate; from R2 = 13 on all three curves fall below Js = 12 (to 9.2). The "
    "disc's C and spin rate, which the costs depend on, are not printed (docs/examples.md, 4.4)",
    test=T4 + "test_example_4_4_P0_10I_lies_outside_fig_4_9")

def _beam_decay(s, name: str) -> str:
    return number(s["variants"][name]["final_error"] / np.linalg.norm(BEAM_X0))


def _residual(s, name: str, harmonic: int = 0) -> str:
    """Amplitude of z at (harmonic + 1) times the stiffness frequency, as the example fits it."""
    return number(s["variants"][name]["stiffness_residual"]["amplitudes"][harmonic])


claim("4.5a", "4.5", "Fig. 4.11",
      "the uncontrolled beam under the periodic axial load is unstable: v(x_a) grows",
      lambda s: "v(x_a) over 1 s from f_1(0) = 0.05 m: "
                f"{span(s['variants']['open loop']['v_xa_range_m'])} m",
      test=T4 + "test_example_4_5_open_loop_grows")
claim("4.5b", "4.5", "Fig. 4.12 (a)",
      "FPRE output feedback with R2 = 1e-3, P0 = Q0 = 0 stabilises the beam (printed B, D1)",
      lambda s: (f"||x(3 s)|| / ||x0|| = {_beam_decay(s, 'no disturbance')}; "
                 f"point-force variant: {_beam_decay(s, 'no disturbance, point force')}"),
      test=T4 + "test_example_4_5_printed_model_nominal_case_converges")
claim("4.5c", "4.5", "Fig. 4.12 (a)",
      "with the white-noise disturbance at x_d the deflection stays near zero",
      lambda s: (lambda noisy, quiet: f"rms v(x_a) over the last 0.3 s: "
                 f"{number(noisy['v_xa_tail_rms_m'])} m with noise, "
                 f"{number(quiet['v_xa_tail_rms_m'])} m without; peak {span(noisy['v_xa_range_m'])} m")(
          s["variants"]["with disturbance"], s["variants"]["no disturbance"]),
      test=T4 + "test_example_4_5_noise_leaves_a_small_deflection")
_pareto_claim(
    "4.5d", "Fig. 4.13",
    "the Pareto curves lie on Jc in [0, 500], Js in [2.5, 5.5]",
    "without the noise the loop is linear with gains independent of x, so Js and Jc both scale "
    "with |x0|^2 and Jc / Js does not depend on the unprinted x(0): it is 2.6e3 at R2 = 1e-3, "
    "where the axes allow at most 500 / 2.5 = 200 (docs/examples.md, 4.5)",
    test=T4 + "test_example_4_5_printed_model_nominal_case_converges")
claim("4.6a", "4.6", "Fig. 4.14",
      "tracking FPRE follows a unit step command (5 s) and rejects a unit step disturbance (30 s)",
      lambda s: f"max |z| over the last 6 s: {number(s['variants']['step']['final_error'])}",
      test=T4 + "test_example_4_6_tracking_fpre_follows_the_step_command")
claim("4.6b", "4.6", "Fig. 4.15",
      "tracking FPRE follows the harmonic command sin(0.5 t) under the harmonic disturbance",
      lambda s: f"max |z| over the last 6 s: {number(s['variants']['harmonic']['final_error'])}",
      verdict="differs",
      why="the forward g of (4.27) is the causal response of the stable filter (A^T - P S); the "
          "optimal g of (3.21) is its anti-causal response, and the two agree only for constant "
          "commands: a harmonic command leaves a residual at its own frequency (docs/examples.md, 4.6)",
      test=T4 + "test_example_4_6_harmonic_command_leaves_a_residual")

def _joint_ln_z(s, names) -> list[float]:
    """[min, max] of ln|z| over the curves one figure draws together."""
    ranges = [s["variants"][k]["ln_z_range"] for k in names]
    return [min(r[0] for r in ranges), max(r[1] for r in ranges)]


#: The curves each error panel draws, its axis and tick spacing, as the thesis prints them.
ERROR_PANELS = {"4.6": {"Fig. 4.14 (b)": (("step",), (-40.0, 20.0), 20.0)},
                "4.7": {"Fig. 4.16 (b)": (("step, full state", "step, output"), (-20.0, 10.0), 10.0),
                        "Fig. 4.17 (b)": (("step + oscillator, output",
                                           "ramp/step + oscillator, output"), (-20.0, 10.0), 10.0)}}


def _error_panels(s) -> str:
    return "; ".join(f"{fig}: ln|z| {span(_joint_ln_z(s, names))} on {list(axis)}"
                     for fig, (names, axis, _) in ERROR_PANELS[s["example"]].items())


claim("4.6c", "4.6", "Fig. 4.14 (b)",
      "ln|z| of the step case spans the axis [-40, 20] (ticks every 20)",
      _error_panels, test=T4 + "test_error_panels_of_examples_4_6_and_4_7_fill_the_thesis_axes")
claim("4.7e", "4.7", "Figs. 4.16 (b), 4.17 (b)",
      "ln|z| of the step and ramp/step cases spans the axes [-20, 10] (ticks every 10)",
      _error_panels, test=T4 + "test_error_panels_of_examples_4_6_and_4_7_fill_the_thesis_axes")
claim("4.7a", "4.7", "Fig. 4.16",
      "integrator internal model, output feedback: a residual oscillation at the stiffness "
      "frequency stays in x1",
      lambda s: (f"amplitude at omega {_residual(s, 'step, output')}, at 2 omega "
                 f"{_residual(s, 'step, output', 1)}, mean "
                 f"{number(s['variants']['step, output']['stiffness_residual']['mean'])}"),
      test=T4 + "test_example_4_7_integrator_leaves_a_residual_at_the_stiffness_frequency")
claim("4.7b", "4.7", "Fig. 4.16",
      "integrator internal model, full-state feedback: no residual oscillation",
      lambda s: (f"amplitude at omega {_residual(s, 'step, full state')} (output feedback: "
                 f"{_residual(s, 'step, output')})"),
      verdict="differs",
      why="holding q = 1 needs u = (alpha + beta cos(omega t)) q, a harmonic at the stiffness "
          "frequency that an integrator does not generate; the periodic FPRE gain only "
          "approximates it, and the residual (1.7 % of the step, a tenth of output feedback's) is "
          "invisible on Fig. 4.16's x1 axis but above 1 % of the command; the oscillator removes "
          "it (docs/examples.md, 4.7)",
      test=T4 + "test_example_4_7_integrator_leaves_a_residual_at_the_stiffness_frequency")
claim("4.7c", "4.7", "Fig. 4.17",
      "an oscillator at the stiffness frequency in the internal model suppresses the residual "
      "oscillation, and the ramp/step command reduces the input's transient",
      lambda s: (f"residual at omega {_residual(s, 'step + oscillator, output')} (integrator "
                 f"only: {_residual(s, 'step, output')}); u step "
                 f"{span(s['variants']['step + oscillator, output']['u_range'])}, ramp/step "
                 f"{span(s['variants']['ramp/step + oscillator, output']['u_range'])}"),
      test=T4 + "test_example_4_7_oscillator_at_the_stiffness_frequency_removes_that_residual")
claim("4.7d", "4.7", "Fig. 4.18",
      "harmonic command and disturbance from Pa,0 = Qa,0 = I6: followed with |u| <= 100 and "
      "ln|z| within [-15, 0]",
      lambda s: "; ".join(f"{k}: u {span(v['u_range'])}, ln|z| {span(v['ln_z_range'])}, "
                          f"max |z| over the last 10 % {number(v['final_error'])}"
                          for k, v in s["variants"].items() if k.startswith("harmonic")),
      verdict="differs",
      why="from Pa,0 = I6 the gain starts near zero (Ba = Ts B = 0.01) and the Mathieu plant, "
          "unstable, runs open loop while Pa,k builds up: |z| reaches 18-25 (ln|z| ~ 3) and |u| "
          "550-7300 for every R2 from 1e2 to 1e8 (computed); the figure's scales need a gain "
          "from the start, e.g. Fig. 4.17's Pa,0 = Pa, R2 = 1e8 (docs/examples.md, 4.7)",
      test=T4 + "test_example_4_7_harmonic_case_from_identity_has_a_large_transient")

#: The state and input panels of Figs. 4.2 (a), 4.4, 4.6 and 4.8: (summary key, index, axis,
#: tick) as in :func:`~flightfaux.apps.examples.ch3.panel_fits`.
STATE_PANELS = {
    "4.1e": ("Fig. 4.2 (a)", {"x1": ("x_ranges", 0, (-0.5, 2.5), 0.5),
                              "x2": ("x_ranges", 1, (-2.0, 2.0), 0.5)}, ""),
    "4.2c": ("Fig. 4.4", {**{f"x{i + 1}": ("x_ranges", i, (-1.0, 1.0), 1.0) for i in range(4)},
                          "u": ("u_ranges", 0, (-0.8, 0.4), 0.6)}, ""),
    "4.3c": ("Fig. 4.6", {"x1": ("x_ranges", 0, (-0.5, 2.5), 0.5),
                          "x2": ("x_ranges", 1, (-1.5, 2.0), 0.5),
                          "u": ("u_ranges", 0, (-0.4, 1.2), 0.2)},
             "x1 dips below the axis's -0.5 for every P0 (to -0.565, -0.582, -0.619 for 0, I, "
             "10 I), x2 below its -1.5 for P0 = 10 I (-1.58; P0 = 0 and I's -1.33 and -1.44 "
             "fit), and u peaks at 0.995 (P0 = I), short of the top interval (1, 1.2]; u's "
             "lower end fits. The plant starts from Example 4.1's x0 = [2, 2] and the estimate "
             "from 0, a reading of the printed x(0) = 0 that these transients depend on"),
    "4.4c": ("Fig. 4.8", {"x1": ("x_ranges", 0, (-2.0, 2.0), 2.0),
                          "x2": ("x_ranges", 1, (-2.0, 2.0), 2.0),
                          "x3": ("x_ranges", 2, (-5.0, 5.0), 5.0),
                          "x4": ("x_ranges", 3, (-2.0, 2.0), 2.0),
                          "u": ("u_ranges", 0, (-0.5, 2.0), 0.5)},
             "the states fit their axes (x3 only loosely: its peak 1.5 would get +-2, not the "
             "figure's +-5), but u peaks at 1.13 (P0 = 10 I; 0.58 and 0.67 for 0 and I), below "
             "the top interval (1.5, 2]. The disc's C and spin rate, which the transient "
             "depends on, are not printed (docs/examples.md, 4.4)"),
}
for _id, (_fig, _panels, _why) in STATE_PANELS.items():
    scale_claim(_id, _fig, _panels, tuple(P0_SCALES), T4 + "test_state_and_input_scales_of_"
                "figs_4_2_4_4_4_6_and_4_8", _why)
