"""Chapter 5: SDRE control of the Van der Pol oscillator and the RTAC, Examples 5.1-5.5.

Examples 5.1-5.4 stabilise the Euler-discretised plants (3.62) with the
discrete SDRE: full-state feedback (5.22)-(5.24) and the observer-based
compensator (5.43)-(5.46), each SDC and the Jacobian model AJ in turn.
Example 5.5 is the continuous tracking law (5.58)-(5.61).  The runners here,
:func:`stabilise` and :func:`pareto_sweep`, take the Riccati law's kind, so
Chapter 6's FPRE counterparts (``ch6_stabilisation``) reuse them unchanged.
The thesis's claims for these examples are registered at the end of the module.

Choices where the thesis is silent or differs from what we find:

* Js and Jc of (2.94)-(2.95) are sums over k in the discrete examples (the
  thesis's Pareto axes say "normalized" without saying by what) and integrals
  in the continuous Example 5.5; there Js uses the tracking state weight
  V = H^T R1 H of (5.57), and ``Jz`` = int z^T R1 z dt is reported too.
* ``converged`` has the meanings of :mod:`flightfaux.apps.claims`: a
  regulator's ||x_N|| below REGULATION_FRACTION of ||x0||, a tracker's max |z|
  over the last TRACKING_WINDOW below TRACKING_FRACTION of the command.
* 5.1: the first input is fixed by the DARE at x0, u0 = K(x0) x0 = -44.3 for
  A1, and it is the run's largest; Fig. 5.1 shows inputs near -250 and x2 near
  -20, which no DARE gain with R1 = 10 I2, R2 = 0.1 gives (docs/examples.md, 5.1).
* 5.4, cart position only: the thesis gives no weights or estimate; we use
  those of Example 6.4's cart case and xhat0 = 0.  The SDRE fails at k = 0, as
  the thesis says, and we find why: at the zero estimate (and at the origin)
  the arm (x3, x4) is unobservable from the cart in every model (in A1-A4
  wherever x4 = 0; in A1 everywhere, as x3 enters no equation), so the
  estimator DARE (5.46) has no stabilising solution.
* 5.5: dt = 0.01 s (the thesis gives none; 0.001 s changes max|z| by < 1 %).
  The law's u = K x + Kr r + Kd d has no integral action: for a constant r
  and d its equilibrium is the optimum of the static problem
  min z^T R1 z + u^T R2 u subject to A(x) x + B u + D1 d = 0, which leaves
  z = R2 / (R1 + R2) r here (about 0.0099), before and after the disturbance.
  For the harmonic command the law's constant-r assumption costs an error
  proportional to the command's rate (max|z| about 0.07 at 0.5 rad/s), which
  is the frequency response of the LQ loop frozen at the origin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flightfaux.apps.claims import REGULATION_FRACTION, TRACKING_FRACTION, claim
from flightfaux.apps.examples.readings import number
from flightfaux.apps.examples.registry import (
    ExampleOutput,
    example,
    regulation_variant,
    tracking_variant,
    variant,
)
from flightfaux.control import ObserverCompensator, RiccatiLaw, StateFeedback, Tracking
from flightfaux.models import rtac
from flightfaux.models import van_der_pol as vdp
from flightfaux.models.base import PseudoLinearModel
from flightfaux.sim import Trajectory, simulate
from flightfaux.telemetry import plots

VDP_SDCS = ("A1", "A2", "AJ")
RTAC_SDCS = ("A1", "A2", "A3", "A4", "AJ")
# Pareto sweeps: ten values of R2 over the thesis's range [0.01, 10], 1-2-5 per decade.
PARETO_R2 = (0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0)
VDP_TOL = REGULATION_FRACTION * float(np.linalg.norm(vdp.X0))
RTAC_TOL = REGULATION_FRACTION * float(np.linalg.norm(rtac.X0))
CART_TOL = REGULATION_FRACTION * float(np.linalg.norm(rtac.X0[:2]))  # the cart-only case's, on (x1, x2)
# Horizons in steps, read off the thesis's figures (Figs. 5.1, 5.5, 5.4-5.8).
VDP_FULL_STEPS = 1000
VDP_OUTPUT_STEPS = 1500
RTAC_THESIS_STEPS = 10000
# The RTAC's lightly weighted cart settles slowly under AJ (below 1 % of ||x0|| after ~15000
# steps under full state, ~75000 under SDRE output feedback with R1 = I4): the runs go on to
# eight times the thesis's horizon, and report the state's norm at its end too
# ("x_norm_thesis_horizon").
RTAC_STEPS = 8 * RTAC_THESIS_STEPS
# Example 5.5 (continuous): the sample time of the loop and the horizons in seconds.
TRACKING_DT_S = 0.01
TRACKING_TOL = TRACKING_FRACTION  # of the unit command
STEP_HORIZON_S = 20.0
HARMONIC_HORIZON_S = 60.0


@dataclass(frozen=True)
class Weights:
    """The regulator's R1, R2 and, for output feedback, the estimator's V1, V2."""

    R1: np.ndarray
    R2: float | np.ndarray
    V1: np.ndarray | None = None
    V2: float | np.ndarray | None = None


def rtac_weights(q: float, R2, V1=None, V2=None) -> Weights:
    """The RTAC's R1 = diag(q I2, I2) (cart weighted by q, arm by 1), as the thesis writes it."""
    return Weights(np.diag([q, q, 1.0, 1.0]), R2, V1, V2)


def stabilise(truth: PseudoLinearModel, sdc: str, kind: str, w: Weights, steps: int, *,
              x0) -> Trajectory:
    """One discrete stabilisation run of ``truth`` (an Euler model) with the SDC ``sdc``.

    Full-state feedback (5.22)-(5.24) / (6.1)-(6.3) when ``w.V1`` is None,
    otherwise the observer-based compensator (5.43)-(5.46) / (6.4)-(6.7) fed
    the measurement C x only, from xhat0 = 0.  ``kind`` is "sdre" or "fpre";
    FPRE starts from P0 = Q0 = I.  Both initial values are those of every
    output-feedback example of Sections 5.2 and 6.1 that gives them.
    """
    P0 = np.eye(truth.n) if kind == "fpre" else None
    law = RiccatiLaw(kind, w.R1, w.R2, discrete=True, P0=P0)
    controller_model = truth.using(sdc)
    if w.V1 is None:
        return simulate(truth, StateFeedback(controller_model, law), x0, steps=steps)
    estimator = RiccatiLaw(kind, w.V1, w.V2, discrete=True, P0=P0)
    policy = ObserverCompensator(controller_model, law, estimator, np.zeros(truth.n))
    return simulate(truth, policy, x0, steps=steps, full_state=False)


def compare(truth: PseudoLinearModel, kind: str, weights: dict[str, tuple[str, Weights]],
            steps: int, *, x0, tol: float, judge=None, thesis_steps: int | None = None):
    """Run each variant ``label -> (sdc, weights)``; return (variants, trajectories).

    ``judge(traj, R1)`` makes the summary entry; by default the regulation
    sense of :func:`regulation_variant` with ``tol``.  Each entry also counts
    the steps at which an SDRE kept its last P because the ARE had no
    stabilising solution (``riccati_failures``), the largest |u| (``u_peak``) and, given
    ``thesis_steps``, the state's norm at that step (``x_norm_thesis_horizon``).
    """
    judge = judge or (lambda tr, R1: regulation_variant(tr, R1, tol))
    trajs, variants = {}, {}
    for label, (sdc, w) in weights.items():
        trajs[label] = stabilise(truth, sdc, kind, w, steps, x0=x0)
        failures = sum(d[-1] for name, d in trajs[label].diagnostics.items()
                       if name.endswith("_failures") and d.size)
        tr = trajs[label]
        u_peak = float(np.max(np.abs(tr.u))) if tr.steps else float("nan")
        variants[label] = {**judge(tr, w.R1), "riccati_failures": int(failures), "u_peak": u_peak}
        if thesis_steps is not None and tr.steps >= thesis_steps:
            variants[label]["x_norm_thesis_horizon"] = float(np.linalg.norm(tr.x[thesis_steps]))
    return variants, trajs


def pareto_sweep(truth: PseudoLinearModel, kind: str, sdcs, R1, steps: int, *, x0, tol: float,
                 V1=None, V2=None, R2_values=None):
    """Js against Jc over R2 for each SDC (Figs. 5.2, 5.6, 6.2, 6.5).

    Returns ``curves`` for :func:`plots.pareto` (converged points only, SDCs
    with none left out) and a table ``{sdc: [{"R2", "Js", "Jc", "converged"}, ...]}``
    with every point.
    """
    R2_values = PARETO_R2 if R2_values is None else R2_values
    curves, table = {}, {}
    for sdc in sdcs:
        rows = []
        for R2 in R2_values:
            tr = stabilise(truth, sdc, kind, Weights(R1, R2, V1, V2), steps, x0=x0)
            v = regulation_variant(tr, R1, tol)
            rows.append({"R2": float(R2), "Js": v["Js"], "Jc": v["Jc"], "converged": v["converged"]})
        table[sdc] = rows
        ok = [r for r in rows if r["converged"]]
        if ok:
            curves[sdc] = (np.array([r["Jc"] for r in ok]), np.array([r["Js"] for r in ok]))
    return curves, table


def with_pareto(figures: dict, name: str, curves: dict, title: str) -> dict:
    """Add the Pareto figure ``name`` when at least one SDC has a converged point to draw."""
    if curves:
        figures[name] = plots.pareto(curves, title)
    return figures


def time_figures(trajs: dict[str, Trajectory], fig: str, title: str) -> dict:
    """The thesis's (a) states and (b) input panels, named after its figure number."""
    return {f"{fig}_states": plots.states(trajs, f"{title}: states"),
            f"{fig}_input": plots.inputs(trajs, f"{title}: input")}


def cart_variant(traj: Trajectory, R1, tol: float) -> dict:
    """Judge an RTAC run by its cart (x1, x2) only, reporting where the arm was left.

    Every arm angle with the cart and arm at rest is an equilibrium of the
    RTAC (f(0, 0, theta, 0) = 0), and the cart is what the RTAC is for.
    """
    cart = float(np.linalg.norm(traj.x[-1, :2])) if traj.completed else float("inf")
    return variant(traj, R1, converged=cart < tol, final_error=cart,
                   state_norm=traj.final_state_norm(), arm_angle_rad=float(traj.x[-1, 2]),
                   arm_rate_radps=float(traj.x[-1, 3]))


# ---- Van der Pol weights -------------------------------------------------
VDP_R1 = 10.0 * np.eye(2)
VDP_V1, VDP_V2 = np.eye(2), 0.1


def _vdp() -> PseudoLinearModel:
    """The Euler Van der Pol model (3.62), measuring q (the full-state runs ignore C)."""
    return vdp.model().euler(vdp.TS_S)


def vdp_stabilisation(kind: str, R2: float, steps: int, *, output: bool, figs: tuple[str, str],
                      title: str, notes: list[str]) -> ExampleOutput:
    """Examples 5.1/5.3/6.1/6.3: every VdP model, full state or output feedback, with its Pareto.

    ``figs`` names the time-history and Pareto figures, e.g. ("fig5_1", "fig5_2_pareto").
    """
    truth = _vdp()
    V = dict(V1=VDP_V1, V2=VDP_V2) if output else {}
    w = Weights(VDP_R1, R2, **V)
    variants, trajs = compare(truth, kind, {s: (s, w) for s in VDP_SDCS}, steps, x0=vdp.X0,
                              tol=VDP_TOL)
    curves, table = pareto_sweep(truth, kind, VDP_SDCS, VDP_R1, steps, x0=vdp.X0, tol=VDP_TOL,
                                 **V)
    figures = with_pareto(time_figures(trajs, figs[0], title), figs[1], curves,
                          title.replace(",", " Pareto:", 1))
    for label, tr in trajs.items():  # Fig. 5.1's levels: the first input and the lowest x2
        variants[label].update(u0=float(tr.u[0, 0]), x2_min=float(np.min(tr.x[:, 1])))
    return ExampleOutput(variants, figures, trajs, notes=[*notes, f"Pareto over R2 in {PARETO_R2}."],
                         extra={"pareto": table, "tolerance": VDP_TOL})


def rtac_full_state(kind: str, R2_AJ: float, fig: str, title: str, notes: list[str]) -> ExampleOutput:
    """Examples 5.2/6.2: A1-A4 with R1 = diag(1e3 I2, I2), R2 = 1; AJ with diag(100 I2, I2), R2_AJ."""
    truth = rtac.model().euler(rtac.TS_S)
    weights = {s: (s, rtac_weights(1e3, 1.0)) for s in RTAC_SDCS[:4]}
    weights["AJ"] = ("AJ", rtac_weights(100.0, R2_AJ))
    variants, trajs = compare(truth, kind, weights, RTAC_STEPS, x0=rtac.X0, tol=RTAC_TOL,
                              thesis_steps=RTAC_THESIS_STEPS)
    return ExampleOutput(variants, time_figures(trajs, fig, title), trajs, notes=[
        *notes, f"converged: ||x_N|| < {RTAC_TOL:.3g}, {REGULATION_FRACTION:g} of ||x0||."],
        extra={"tolerance": RTAC_TOL})


@example("5.1", "Full-state-feedback SDRE stabilisation of the Van der Pol oscillator")
def example_5_1() -> ExampleOutput:
    return vdp_stabilisation("sdre", 0.1, VDP_FULL_STEPS, output=False,
                             figs=("fig5_1", "fig5_2_pareto"),
                             title="Example 5.1, SDRE full-state, Van der Pol", notes=[
        "Ts = 0.01 (Euler, 3.62), R1 = 10 I, R2 = 0.1, x0 = [3, 2], 1000 steps.",
        "Js, Jc are sums over k; the thesis's 'normalized' costs are not defined in the text.",
        "The largest input is the first, u0 = K(x0) x0 of the DARE at x0 (Fig. 5.1: near -250)."])


@example("5.2", "Full-state-feedback SDRE stabilisation of the RTAC")
def example_5_2() -> ExampleOutput:
    return rtac_full_state("sdre", 5.0, "fig5_4", "Example 5.2, SDRE full-state, RTAC", notes=[
        f"Ts = 0.001, {RTAC_STEPS} steps (the thesis's {RTAC_THESIS_STEPS} too); "
        "R1 = diag(1e3 I2, I2), R2 = 1 (A1-A4); "
        "R1 = diag(100 I2, I2), R2 = 5 (AJ)."])


@example("5.3", "Output-feedback SDRE stabilisation of the Van der Pol oscillator")
def example_5_3() -> ExampleOutput:
    return vdp_stabilisation("sdre", 1.0, VDP_OUTPUT_STEPS, output=True,
                             figs=("fig5_5", "fig5_6_pareto"),
                             title="Example 5.3, SDRE output feedback, Van der Pol", notes=[
        "C = [1 0], xhat0 = 0, R1 = 10 I, R2 = 1, V1 = I, V2 = 0.1, 1500 steps.",
        "Js, Jc are sums over k."])


def rtac_output_cases(kind: str) -> dict[str, tuple[np.ndarray, dict[str, tuple[str, Weights]]]]:
    """The three measurement cases of Examples 5.4 / 6.4: C and each variant's weights."""
    I4 = np.eye(4)
    cart = {s: (s, rtac_weights(100.0, 0.01, I4, 0.01)) for s in RTAC_SDCS}
    both = {s: (s, rtac_weights(100.0, 1.0, I4, 0.1 * np.eye(2))) for s in RTAC_SDCS}
    if kind == "sdre":
        arm = {s: (s, rtac_weights(100.0, 1.0, I4, 0.1)) for s in RTAC_SDCS[:4]}
        arm["AJ"] = ("AJ", Weights(I4, 1.0, I4, 0.1))
    else:
        arm = {s: (s, rtac_weights(100.0, 0.1, I4, 0.1)) for s in RTAC_SDCS[:4]}
        arm["AJ"] = ("AJ", rtac_weights(10.0, 1.0, I4, 0.1))
    return {"cart": (rtac.C_CART, cart), "arm": (rtac.C_ARM, arm),
            "cart+arm": (rtac.C_CART_ARM, both)}


def rtac_output_feedback(kind: str, figure_numbers: dict[str, str]):
    """Examples 5.4 / 6.4: each measurement case and variant, summary keys "case/sdc".

    ``figure_numbers`` names each case's figures after the thesis's (e.g. "fig5_7").
    """
    name = {"sdre": "SDRE", "fpre": "FPRE"}[kind]
    variants, trajs, figures = {}, {}, {}
    for case, (C, weights) in rtac_output_cases(kind).items():
        judge = (lambda tr, R1: cart_variant(tr, R1, CART_TOL)) if case == "cart" else None
        v, tr = compare(rtac.model(C=C).euler(rtac.TS_S), kind, weights, RTAC_STEPS, x0=rtac.X0,
                        tol=RTAC_TOL, judge=judge, thesis_steps=RTAC_THESIS_STEPS)
        variants.update({f"{case}/{k}": val for k, val in v.items()})
        trajs.update({f"{case}/{k}": val for k, val in tr.items()})
        ran = {k: val for k, val in tr.items() if val.steps > 0}  # a run failing at k = 0 has nothing to draw
        if ran:
            figures.update(time_figures(ran, figure_numbers[case],
                                        f"{name} output feedback, RTAC, {case} measured"))
    return variants, trajs, figures


@example("5.4", "Output-feedback SDRE stabilisation of the RTAC (three measurement cases)")
def example_5_4() -> ExampleOutput:
    variants, trajs, figures = rtac_output_feedback(
        "sdre", {"cart": "fig5_cart", "arm": "fig5_7_arm", "cart+arm": "fig5_8_cart_arm"})
    return ExampleOutput(variants, figures, trajs, notes=[
        f"xhat0 = 0, {RTAC_STEPS} steps (the thesis's {RTAC_THESIS_STEPS} too). Cart case: weights not in the thesis; Example 6.4's are used "
        "(R1 = diag(100 I2, I2), R2 = 0.01, V1 = I4, V2 = 0.01).",
        "Cart case: the estimator DARE has no stabilising solution at k = 0 for every model, "
        "as the thesis reports: at the zero estimate the arm is unobservable from the cart "
        "(for A1 everywhere).",
        "Cart case is judged on the cart (x1, x2): every arm angle at rest is an equilibrium.",
        f"converged: ||x_N|| < {RTAC_TOL:.3g} (cart case: ||(x1, x2)_N|| < {CART_TOL:.3g})."],
        extra={"tolerance": RTAC_TOL})


def tracking_run(command, disturbance, R1: float, R2: float, horizon_s: float,
                 dt: float = TRACKING_DT_S) -> Trajectory:
    """Example 5.5's continuous SDRE tracking law (5.58)-(5.61) on the Van der Pol oscillator, SDC A1."""
    plant = vdp.model().using("A1")
    policy = Tracking(plant, "sdre", R1, R2, dt=dt)
    return simulate(plant, policy, np.zeros(2), steps=round(horizon_s / dt), dt=dt,
                    command=command, disturbance=disturbance)


def step_command(t: float) -> list[float]:
    return [1.0 if t >= 1.0 else 0.0]


def step_disturbance(t: float) -> list[float]:
    return [1.0 if t >= 10.0 else 0.0]


def harmonic_command(omega_radps: float = 0.5):
    return lambda t: [np.sin(omega_radps * t)]


def harmonic_disturbance(t: float) -> list[float]:
    return [0.1 * np.cos(5.0 * t)]


def tracking_state_weight(R1: float) -> np.ndarray:
    """V = H^T R1 H of (5.57), the state weight Js uses in the tracking example."""
    return R1 * vdp.H.T @ vdp.H


def z_cost(traj: Trajectory, R1: float) -> float:
    """int z^T R1 z dt of (5.54)'s first term (without the 1/2)."""
    return float(R1 * np.sum(traj.z ** 2) * traj.dt)


@example("5.5", "Command following and disturbance rejection SDRE control of the Van der Pol oscillator")
def example_5_5() -> ExampleOutput:
    step = tracking_run(step_command, step_disturbance, 1.0, 0.01, STEP_HORIZON_S)
    harmonic = tracking_run(harmonic_command(), harmonic_disturbance, 100.0, 0.01, HARMONIC_HORIZON_S)
    variants = {
        "step": tracking_variant(step, tracking_state_weight(1.0), TRACKING_TOL,
                                 Jz=z_cost(step, 1.0)),
        "harmonic": tracking_variant(harmonic, tracking_state_weight(100.0), TRACKING_TOL,
                                     Jz=z_cost(harmonic, 100.0)),
    }
    figures = {}
    for label, tr, fig in (("step", step, "fig5_9"), ("harmonic", harmonic, "fig5_10")):
        title = f"Example 5.5, SDRE tracking, Van der Pol, {label}"
        figures[f"{fig}_states"] = plots.states({"Response": tr}, title, command_row=0)
        figures[f"{fig}_input"] = plots.inputs({"Response": tr}, title, error=True)
    return ExampleOutput(variants, figures, {"step": step, "harmonic": harmonic}, notes=[
        f"Continuous, dt = {TRACKING_DT_S} s (not given in the thesis), SDC A1, x0 = 0.",
        "Js = int x^T (H^T R1 H) x dt, Jz = int z^T R1 z dt.",
        f"converged: max|z| over the last 10 % below {TRACKING_TOL} of the unit command.",
        "step: R1 = 1, R2 = 0.01; no integral action: z settles at about R2/(R1+R2) = 0.0099, "
        "the static optimum of the frozen SDC problem, before and after the disturbance.",
        "harmonic: R1 = 100, R2 = 0.01; the law assumes a constant r and lags the command: "
        "max|z| about 0.07, proportional to its rate, so it does not go to zero."],
        extra={"tolerance": TRACKING_TOL})


# ---- the thesis's claims (flightfaux.apps.claims) ------------------------------------



def regulation_finds(labels=None, keys: tuple[str, ...] = ()):
    """``finds`` of a regulation claim: each variant's ||x_N|| against the summary's tolerance."""
    def finds(summary: dict) -> str:
        v, tol = summary["variants"], summary["tolerance"]
        rows = []
        for label in labels or list(v):
            e = v[label]
            more = "".join(f", {k} {number(e[k])}" for k in keys)
            rows.append(f"{label}: {'converged' if e['converged'] else 'NOT converged'} "
                        f"(||x_N|| {number(e['final_error'])}{more})" + (f" [{e['failure']}]" if e["failure"] else ""))
        return f"tolerance {number(tol)}; " + "; ".join(rows)
    return finds


def pareto_finds(summary: dict) -> str:
    """``finds`` of a Pareto claim: per model the points, and whether Js rises and Jc falls with R2."""
    rows = []
    for sdc, points in summary["pareto"].items():
        ok = [p for p in points if p["converged"]]
        Js, Jc = np.array([p["Js"] for p in ok]), np.array([p["Jc"] for p in ok])
        trade = bool(np.all(np.diff(Js) > 0) and np.all(np.diff(Jc) < 0))
        rows.append(f"{sdc}: {len(ok)}/{len(points)} converged points, Js {number(Js.min())}-{number(Js.max())}, "
                    f"Jc {number(Jc.min())}-{number(Jc.max())}, "
                    + ("Js rises as Jc falls" if trade else "NOT a monotone tradeoff"))
    return "; ".join(rows)


def _first_input_finds(summary: dict) -> str:
    v = summary["variants"]
    return "; ".join(f"{s}: u0 {number(v[s]['u0'])}, max|u| {number(v[s]['u_peak'])}, min x2 {number(v[s]['x2_min'])}, "
                     f"Js {number(v[s]['Js'])}" for s in v)


def tracking_finds(summary: dict) -> str:
    """``finds`` of a tracking claim: max |z| over the last part of each run against the tolerance."""
    v, tol = summary["variants"], summary["tolerance"]
    return f"tolerance {number(tol)} of the amplitude; " + "; ".join(
        f"{k}: max|z| {number(e['final_error'])} ({'converged' if e['converged'] else 'NOT converged'})"
        for k, e in v.items())


T5 = "tests/examples/test_ch5.py::"
claim("5.1a", "5.1", "Fig. 5.1(a)", "Full-state SDRE with A1, A2 and the Jacobian AJ brings the "
      "Van der Pol oscillator from x0 = [3, 2] to the origin within 1000 steps.",
      regulation_finds(), test=T5 + "test_5_1_sdre_stabilises_the_van_der_pol_oscillator")
claim("5.1b", "5.1", "Fig. 5.1(b), Fig. 5.2", "The input reaches about -250 (axis -250..150) and x2 "
      "about -20; the Pareto costs reach Js 1.2e5 and Jc 1e6.", _first_input_finds, verdict="differs",
      why="the largest input is the first, u0 = K(x0) x0, fixed by the DARE at x0 (scipy's solver "
      "gives -44.3 for A1): a peak of 250 needs a gain 5.6 times larger than these weights give; "
      "even R2 = 0.1 Ts (100 times smaller) gives only -306 with x2 above -2.9. The thesis's own "
      "FPRE run with the same weights (Fig. 6.1) stays within -25..15 and x2 within -4..2, as here; "
      "docs/examples.md, 5.1",
      test=T5 + "test_5_1_the_largest_input_is_the_first_set_by_the_dare_at_x0")
claim("5.1c", "5.1", "Fig. 5.2", "Over R2 in [0.01, 10] (R1 = 10 I2) each model traces a tradeoff: "
      "the state cost Js rises as the control cost Jc falls.", pareto_finds,
      test=T5 + "test_5_1_pareto_state_cost_rises_and_control_cost_falls_with_R2")
claim("5.2a", "5.2", "Fig. 5.4", "Full-state SDRE stabilises the RTAC from x0 = [0.05, 0.1, pi/6, 0] "
      "with A1-A4 (R1 = diag(1e3 I2, I2), R2 = 1) and AJ (R1 = diag(100 I2, I2), R2 = 5).",
      regulation_finds(keys=("x_norm_thesis_horizon",)), test=T5 + "test_5_2_full_state_sdre_stabilises_the_rtac")
claim("5.3a", "5.3", "Fig. 5.5", "Output-feedback SDRE measuring q only, from xhat0 = 0, stabilises "
      "the Van der Pol oscillator with A1, A2 and AJ within 1500 steps.", regulation_finds(),
      test=T5 + "test_5_3_output_feedback_sdre_stabilises_from_a_zero_estimate")
claim("5.3b", "5.3", "Fig. 5.6", "Over R2 in [0.01, 10] each model traces a tradeoff: Js rises as "
      "Jc falls.", pareto_finds, test=T5 + "test_5_3_pareto_state_cost_rises_and_control_cost_falls")
claim("5.4a", "5.4", "p. 88", "With the cart position alone measured, output-feedback SDRE fails to "
      "stabilise the RTAC for every model A1-A4 and AJ.",
      regulation_finds([f"cart/{s}" for s in RTAC_SDCS]),
      test=T5 + "test_5_4_cart_only_output_feedback_sdre_fails_for_every_model")
claim("5.4b", "5.4", "Fig. 5.7", "With the arm angle measured, output-feedback SDRE stabilises the "
      "RTAC with every model.", regulation_finds([f"arm/{s}" for s in RTAC_SDCS], ("x_norm_thesis_horizon",)),
      test=T5 + "test_5_4_output_feedback_sdre_with_the_arm_measured_stabilises_the_rtac")
claim("5.4c", "5.4", "Fig. 5.8", "With the cart position and the arm angle measured, output-feedback "
      "SDRE stabilises the RTAC with every model.", regulation_finds([f"cart+arm/{s}" for s in RTAC_SDCS], ("x_norm_thesis_horizon",)),
      test=T5 + "test_5_4_output_feedback_sdre_with_the_arm_measured_stabilises_the_rtac")
claim("5.5a", "5.5", "Fig. 5.9", "Tracking SDRE follows a unit step command (t = 1 s) and rejects a "
      "unit step disturbance (t = 10 s).", tracking_finds,
      test=T5 + "test_5_5_step_tracking_settles_on_the_static_optimum_not_on_zero_error")
claim("5.5b", "5.5", "Fig. 5.10", "Tracking SDRE follows r = sin(0.5 t) against d = 0.1 cos(5 t).",
      tracking_finds, verdict="differs",
      why="the law (5.58)-(5.61) is derived for a constant r (the thesis: 'for slow varying "
      "command'); its error is the frequency response of the LQ loop frozen at the origin, "
      "|Z(j 0.5)| = 0.07 computed independently (scipy CARE, (5.60)), matching the run to 1 %: "
      "7 % of the amplitude remains; docs/examples.md, 5.5",
      test=T5 + "test_5_5_harmonic_error_is_the_frequency_response_of_the_quasi_static_law")
