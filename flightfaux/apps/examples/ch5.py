"""Chapter 5: SDRE control of the Van der Pol oscillator and the RTAC, Examples 5.1-5.5.

Examples 5.1-5.4 stabilise the Euler-discretised plants (3.62) with the
discrete SDRE: full-state feedback (5.22)-(5.24) and the observer-based
compensator (5.43)-(5.46), each SDC and the Jacobian model AJ in turn.
Example 5.5 is the continuous tracking law (5.58)-(5.61).  The runners here,
:func:`stabilise` and :func:`pareto_sweep`, take the Riccati law's kind, so
Chapter 6's FPRE counterparts (``ch6_stabilisation``) reuse them unchanged.

Choices where the thesis is silent or differs from what we find:

* Js and Jc of (2.94)-(2.95) are sums over k in the discrete examples (the
  thesis's Pareto axes say "normalized" without saying by what) and integrals
  in the continuous Example 5.5; there Js uses the tracking state weight
  V = H^T R1 H of (5.57), and ``Jz`` = int z^T R1 z dt is reported too.
* ``converged``: ||x_N|| < VDP_TOL for the Van der Pol oscillator, and
  ||x_N|| < RTAC_TOL (a fifth of ||x0||) for the RTAC at the end of the
  thesis's 10 s horizon, in which the lightly weighted arm is still settling.
* Our SDRE Van der Pol inputs peak near 45 (5.1) where Fig. 5.1 shows about
  250; the costs are correspondingly lower.  We follow (3.62) with Ts = 0.01.
* 5.4, cart position only: the thesis gives no weights or estimate; we use
  those of Example 6.4's cart case and xhat0 = 0.  The SDRE fails at k = 0, as
  the thesis says, and we find why: at the zero estimate (and at the origin)
  the arm (x3, x4) is unobservable from the cart in every model (in A1-A4
  wherever x4 = 0; in A1 everywhere, as x3 enters no equation), so the
  estimator DARE (5.46) has no stabilising solution.  With the arm angle
  measured, AJ (whose R1 = I4 weights the cart lightly) still has the cart
  swinging at 10 s and misses RTAC_TOL; every other variant converges.
* 5.5: dt = 0.01 s (the thesis gives none; 0.001 s changes max|z| by < 1 %).
  The law's u = K x + Kr r + Kd d has no integral action: for a constant r
  and d its equilibrium is the optimum of the static problem
  min z^T R1 z + u^T R2 u subject to A(x) x + B u + D1 d = 0, which leaves
  z = R2 / (R1 + R2) r here (about 0.0099), before and after the disturbance.
  For the harmonic command the law's constant-r assumption costs an error
  proportional to the command's rate (max|z| about 0.07 at 0.5 rad/s), which
  is the frequency response of the LQ loop frozen at the origin; it exceeds
  the 5 % tolerance, so that variant is reported as not converged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
# Pareto sweeps: R2 over the thesis's range [0.01, 10], half a decade apart.
PARETO_R2 = (0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0)
VDP_TOL = 1e-2
RTAC_TOL = 0.2 * float(np.linalg.norm(rtac.X0))
CART_TOL = 0.2 * float(np.linalg.norm(rtac.X0[:2]))  # the cart-only case's, on (x1, x2)
# Horizons in steps, read off the thesis's figures (Figs. 5.1, 5.5, 5.4-5.8).
VDP_FULL_STEPS = 1000
VDP_OUTPUT_STEPS = 1500
RTAC_STEPS = 10000
# Example 5.5 (continuous): the sample time of the loop and the horizons in seconds.
TRACKING_DT_S = 0.01
# Converged: max|z| over the last 10 % below 5 % of the unit command, as Example 6.5
# judges the FPRE on the same runs.
TRACKING_TOL = 0.05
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
            steps: int, *, x0, tol: float, judge=None):
    """Run each variant ``label -> (sdc, weights)``; return (variants, trajectories).

    ``judge(traj, R1)`` makes the summary entry; by default the regulation
    sense of :func:`regulation_variant` with ``tol``.  Each entry also counts
    the steps at which an SDRE kept its last P because the ARE had no
    stabilising solution (``riccati_failures``).
    """
    judge = judge or (lambda tr, R1: regulation_variant(tr, R1, tol))
    trajs, variants = {}, {}
    for label, (sdc, w) in weights.items():
        trajs[label] = stabilise(truth, sdc, kind, w, steps, x0=x0)
        failures = sum(d[-1] for name, d in trajs[label].diagnostics.items()
                       if name.endswith("_failures") and d.size)
        variants[label] = {**judge(trajs[label], w.R1), "riccati_failures": int(failures)}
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
    return ExampleOutput(variants, figures, trajs, notes=[*notes, f"Pareto over R2 in {PARETO_R2}."],
                         extra={"pareto": table})


def rtac_full_state(kind: str, R2_AJ: float, fig: str, title: str, notes: list[str]) -> ExampleOutput:
    """Examples 5.2/6.2: A1-A4 with R1 = diag(1e3 I2, I2), R2 = 1; AJ with diag(100 I2, I2), R2_AJ."""
    truth = rtac.model().euler(rtac.TS_S)
    weights = {s: (s, rtac_weights(1e3, 1.0)) for s in RTAC_SDCS[:4]}
    weights["AJ"] = ("AJ", rtac_weights(100.0, R2_AJ))
    variants, trajs = compare(truth, kind, weights, RTAC_STEPS, x0=rtac.X0, tol=RTAC_TOL)
    return ExampleOutput(variants, time_figures(trajs, fig, title), trajs, notes=[
        *notes, f"converged: ||x_N|| < {RTAC_TOL:.3g}, a fifth of ||x0||."])


@example("5.1", "Full-state-feedback SDRE stabilisation of the Van der Pol oscillator")
def example_5_1() -> ExampleOutput:
    return vdp_stabilisation("sdre", 0.1, VDP_FULL_STEPS, output=False,
                             figs=("fig5_1", "fig5_2_pareto"),
                             title="Example 5.1, SDRE full-state, Van der Pol", notes=[
        "Ts = 0.01 (Euler, 3.62), R1 = 10 I, R2 = 0.1, x0 = [3, 2], 1000 steps.",
        "Js, Jc are sums over k; the thesis's 'normalized' costs are not defined in the text.",
        "Our inputs peak near 45, the thesis's Fig. 5.1 near 250."])


@example("5.2", "Full-state-feedback SDRE stabilisation of the RTAC")
def example_5_2() -> ExampleOutput:
    return rtac_full_state("sdre", 5.0, "fig5_4", "Example 5.2, SDRE full-state, RTAC", notes=[
        "Ts = 0.001, 10000 steps; R1 = diag(1e3 I2, I2), R2 = 1 (A1-A4); "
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
                        tol=RTAC_TOL, judge=judge)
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
        "xhat0 = 0, 10000 steps. Cart case: weights not in the thesis; Example 6.4's are used "
        "(R1 = diag(100 I2, I2), R2 = 0.01, V1 = I4, V2 = 0.01).",
        "Cart case: the estimator DARE has no stabilising solution at k = 0 for every model, "
        "as the thesis reports: at the zero estimate the arm is unobservable from the cart "
        "(for A1 everywhere).",
        "Cart case is judged on the cart (x1, x2): every arm angle at rest is an equilibrium.",
        f"converged: ||x_N|| < {RTAC_TOL:.3g} (cart case: ||(x1, x2)_N|| < {CART_TOL:.3g})."])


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
        f"converged: max|z| over the last 10 % below {TRACKING_TOL} (as Example 6.5).",
        "step: R1 = 1, R2 = 0.01; no integral action: z settles at about R2/(R1+R2) = 0.0099, "
        "the static optimum of the frozen SDC problem, before and after the disturbance.",
        "harmonic: R1 = 100, R2 = 0.01; the law assumes a constant r and lags the command: "
        "max|z| about 0.07, proportional to its rate, so it does not go to zero."])
