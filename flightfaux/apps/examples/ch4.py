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
- Steps: 0.01 s (Mathieu), 0.02 s (disc: its closed loops are slower than
  1 rad/s), 0.5 ms (beam: its fifth mode is at 1759 rad/s and with R2 = 1e-3
  the fastest closed-loop pole is ~1740 1/s).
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
- ``converged``: the state norm at the end below ``X_TOL`` = 1e-3 of ||x0||
  for the Mathieu equation, a tenfold decay (``DISC_X_TOL``) for the slower
  disc (R2 >= 10 over 60 s); for the beam (3 s) the modal amplitudes over the
  last 10 % below ``BEAM_X_TOL`` of f_1(0) (:func:`beam_variant`); tracking
  examples: max |z| over the last 10 % below ``Z_TOL``.

What the examples find (see the tests):
- FPRE stabilises the Mathieu equation, whose open loop diverges, and the disc.
- Example 4.5 with the printed positions: x_a = L/4 is a node of mode 4 and
  x_s = L/3 a node of mode 3, so mode 4 is uncontrollable and mode 3
  unobservable; the ARE has no stabilising solution, yet the FPRE runs (those
  modes are decoupled and start at rest; x_d = 3L/4 is also a node of mode 4).
  The open loop grows about 300-fold in 1 s from f_1(0), much faster than the
  +-0.4 m of Fig. 4.11, and the closed loop's first mode peaks at ~0.8 m while
  the FPRE builds up its gain from P0 = 0, then decays (about threefold per
  0.5 s); with R2 = 1e-3 it is still at 17 % of f_1(0) at 3 s, so the
  tenfold criterion reports "not converged", while R2 = 0.1 meets it.
- Example 4.7: with the integrator alone the error does not vanish: a residual
  oscillation at the stiffness frequency stays, for output feedback (|z| ~ 0.2)
  and also, smaller (|z| ~ 0.02), for full-state feedback, where the thesis
  reports none.  With the oscillator at the stiffness frequency in the internal
  model the residual falls by orders of magnitude, to the second harmonic
  (2 omega), which the internal model lacks; with R2 = 10^8 it stays at
  3e-3.  The harmonic case from Pa,0 = I6 starts with almost no gain: the
  unstable plant reaches |z| ~ 25 and u ~ 7e3 (Fig. 4.18 shows +-100) before
  the gain builds up; z then settles at 7e-4 (full state) and 2.4e-3 (output),
  the disturbance at 0.05 rad/sample being outside the internal model.
- Example 4.6: the step command is followed to 5.5e-4 (periodic residual of
  the LTV loop); the harmonic command leaves |z| ~ 0.14, since the forward g
  of (4.27) is the causal response of a stable filter where the optimal g of
  (3.21) is the anti-causal one: the two agree only for constant commands.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from flightfaux.apps.examples.registry import (
    ExampleOutput,
    example,
    regulation_variant,
    tracking_variant,
    variant,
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
DISC_DT_S, DISC_HORIZON_S = 0.02, 60.0
BEAM_DT_S, BEAM_HORIZON_S = 5e-4, 3.0
#: Initial modal state of the beam (a choice): f_1 = 0.05 m, all else at rest.
BEAM_X0 = np.eye(10)[0] * 0.05
NOISE_SEED = 0
#: Final state norm, relative to ||x0||, counted as regulated (Mathieu equation).
X_TOL = 1e-3
#: The same for the slower loops of the disc (R2 >= 10) and the beam: a tenfold decay.
DISC_X_TOL = BEAM_X_TOL = 0.1
#: Largest |z| over the last 10 % of a tracking run counted as following the command.
Z_TOL = 1e-3
#: P0 = scale * I for the three initial conditions of Section 4.1.
P0_SCALES = {"P0=0": 0.0, "P0=I": 1.0, "P0=10I": 10.0}
#: Points of each Pareto sweep, log-spaced; odd so that the nominal R2 (the middle or an
#: end of each range) is one of them and its runs are reused.
PARETO_SIZE = 5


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


def _pareto_figure(pareto: dict, title: str):
    curves = {k: (np.array(v["Jc"])[v["completed"]], np.array(v["Js"])[v["completed"]])
              for k, v in pareto.items()}
    return plots.pareto(curves, title)


def _stabilisation_output(name: str, trajs: dict[str, Trajectory], pareto: dict, notes: list,
                          tol: float, phase: bool) -> ExampleOutput:
    x0 = next(iter(trajs.values())).x[0]
    R1 = np.eye(len(x0))
    variants = {k: regulation_variant(tr, R1, tol * np.linalg.norm(x0)) for k, tr in trajs.items()}
    closed = {k: v for k, v in trajs.items() if k != "open loop"}
    figures = {"states": plots.phase(closed, f"{name}: phase portrait") if phase
               else plots.states(closed, f"{name}: states"),
               "input": plots.inputs(closed, f"{name}: control input"),
               "pareto": _pareto_figure(pareto, f"{name}: Pareto curves")}
    if "open loop" in trajs:
        figures["open_loop"] = plots.phase({"open loop": trajs["open loop"]},
                                           f"{name}: open loop")
    return ExampleOutput(variants=variants, figures=figures, trajectories=trajs, notes=notes,
                         extra={"pareto": pareto})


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
             f"'converged' means ||x(t_end)|| < {X_TOL:g} ||x0||; Pareto over R2 in [0.1, 10]"]
    return _stabilisation_output("Mathieu equation", trajs, pareto, notes, X_TOL, phase=True)


def _disc_example(output: bool) -> ExampleOutput:
    trajs = _disc_runs(10.0, output)
    pareto = pareto_sweep(lambda R2: _disc_runs(R2, output), np.logspace(1, 2, PARETO_SIZE),
                          np.eye(4), known={10.0: trajs})
    how = ("outputs x and y (the model's choice of C), V1 = I, V2 = I, Q0 = 0, estimate from 0"
           if output else "full state")
    notes = [f"omega = 1 rad/s (module default: not printed), x0 = [1, 0, 1, 0], R1 = I, R2 = 10, "
             f"{how}; step {DISC_DT_S} s over {DISC_HORIZON_S:g} s (chosen)",
             f"'converged' means ||x(t_end)|| < {DISC_X_TOL:g} ||x0||; Pareto over R2 in [10, 100]"]
    return _stabilisation_output("Rotating disc", trajs, pareto, notes, DISC_X_TOL, phase=False)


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
    """The white-noise force at x_d: one N(0, 2 N) sample per control step, seeded."""
    samples = np.random.default_rng(NOISE_SEED).normal(
        0.0, flexible_beam.DISTURBANCE_STD_N, round(horizon_s / dt) + 1)
    return lambda t: samples[round(t / dt)][None]


def beam_runs(R2: float = 1e-3, horizon_s: float = BEAM_HORIZON_S) -> dict[str, Trajectory]:
    """Output feedback from P0 = Q0 = 0 (R1 = V1 = I, V2 = 0.1), without and with the noise."""
    model = flexible_beam.model()
    estimator = dict(V1=np.eye(10), V2=0.1, Q0=np.zeros((10, 10)))
    out = {}
    for label, d in (("no disturbance", None), ("with disturbance", beam_noise(horizon_s))):
        out[label] = stabilisation_runs(model, BEAM_X0, R2, dt=BEAM_DT_S, horizon_s=horizon_s,
                                        P0_scales={"P0=0": 0.0}, estimator=estimator,
                                        disturbance=d)["P0=0"]
    return out


def beam_deflection(traj: Trajectory, position_m: float) -> np.ndarray:
    """v(position, t) = sum_i f_i(t) phi_i(position), (4.17)."""
    p = flexible_beam.model().params
    return traj.x[:, :p["n_modes"]] @ flexible_beam.mode_shapes(position_m, p["length_m"],
                                                                p["n_modes"])


def beam_variant(traj: Trajectory) -> dict:
    """Judged by the modal amplitudes: max |f_i| over the last 10 % against BEAM_X_TOL max |f_i(0)|.

    Positions only: the beam starts at rest, so a norm mixing in the modal
    velocities (~Omega_i f_i) would compare unlike quantities.
    """
    r = flexible_beam.model().params["n_modes"]
    tail = max(1, traj.x.shape[0] // 10)
    amplitude = float(np.abs(traj.x[-tail:, :r]).max()) if traj.completed else float("inf")
    return variant(traj, np.eye(traj.x.shape[1]), final_error=amplitude,
                   converged=amplitude < BEAM_X_TOL * np.abs(traj.x[0, :r]).max())


@example("4.5", "Flexible beam under periodic axial load: FPRE output-feedback stabilisation")
def example_4_5() -> ExampleOutput:
    model = flexible_beam.model()
    xa = model.params["xa_m"]
    trajs = beam_runs()
    opened = open_loop(model, BEAM_X0, 1.0, BEAM_DT_S)
    pareto = pareto_sweep(beam_runs, np.logspace(-3, -1, 3), np.eye(10), known={1e-3: trajs})
    variants = {k: beam_variant(tr) for k, tr in {**trajs, "open loop": opened}.items()}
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
             "P1 = 30 N, P2 = 10 N, omega = 10 rad/s; u and d are forces in N (the model keeps "
             "the modal factor 2/(m L) the printed B omits)",
             f"R1 = I, R2 = 1e-3, V1 = I, V2 = 0.1, P0 = Q0 = 0, estimate from 0, f_1(0) = 0.05 m "
             f"(chosen); step {BEAM_DT_S:g} s over {BEAM_HORIZON_S:g} s; noise seed {NOISE_SEED}",
             f"'converged' means max |f_i| over the last 10 % < {BEAM_X_TOL:g} f_1(0) "
             "(final_error: that maximum, m); Pareto over R2 = 1e-3, 1e-2, 1e-1 (three "
             "values: each run costs seconds)",
             "mode 4 is uncontrollable (x_a, x_d are its nodes) and mode 3 unobservable (x_s is "
             "its node): no stabilising ARE exists; the FPRE laws still run"]
    return ExampleOutput(variants=variants, figures=figures,
                         trajectories={**trajs, "open loop": opened}, notes=notes,
                         extra={"pareto": pareto})


# ---- Section 4.2: command following -------------------------------------------------------

TRACKING_HORIZON_S = 60.0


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
    variants = {k: tracking_variant(tr, np.eye(2), Z_TOL) for k, tr in trajs.items()}
    figures = {}
    for k, tr in trajs.items():
        figures[f"{k}_states"] = plots.states({k: tr}, f"Tracking FPRE, {k}: states",
                                              command_row=0)
        figures[f"{k}_input_and_error"] = plots.inputs({k: tr}, f"Tracking FPRE, {k}", error=True)
    notes = ["R1 = 10^3 (printed 'I03'), R2 = 0.1, P0 = I, g(0) = 0, x0 = [-1, -1], D1 = [1, 0]^T, "
             f"step {MATHIEU_DT_S} s over {TRACKING_HORIZON_S:g} s",
             "step: unit command at 5 s, unit disturbance at 30 s; harmonic: r = sin(0.5 t), "
             "d = 0.1 cos(0.05 t)",
             f"'converged' means max |z| over the last 10 % < {Z_TOL:g}; the g-equation has no "
             "integral action, so a residual error is expected"]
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
    }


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
    variants = {k: tracking_variant(tr, np.eye(2), Z_TOL) for k, tr in trajs.items()}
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
             f"'converged' means max |z| over the last 10 % < {Z_TOL:g}; Js sums x^T x over "
             "the plant's 2 states"]
    return ExampleOutput(variants=variants, figures=figures, trajectories=trajs, notes=notes)
