"""Chapter 6, Section 6.1: FPRE stabilisation of the Van der Pol oscillator and the RTAC, Examples 6.1-6.4.

The FPRE counterparts of Examples 5.1-5.4, run through the same runners
(:mod:`flightfaux.apps.examples.ch5`) with the forward difference Riccati equations
(6.3) and (6.7) in place of the algebraic ones, from P0 = Q0 = I.  The
choices on costs and convergence are those of ``ch5``.

What we find against the thesis (the claims at the end of the module; docs/examples.md):

* 6.1-6.3 stabilise with every model, as in the thesis, and the Van der Pol Pareto
  curves are tradeoffs (Js rises as Jc falls along R2).
* 6.4, cart position only: the SDRE fails (Example 5.4) and the FPRE runs to the end
  with finite P and Q, but it does not stabilise: the arm is unobservable from the cart
  at rest (also at the origin), the estimator's Q grows along that direction, and the
  arm keeps turning.  The cart case is judged on the cart
  (``ch5.cart_variant``); ``state_norm`` and the arm's final angle and rate go with it.
* 6.4, cart and arm measured: AJ has the largest state cost of the five models
  (about 28 % above A1-A4), the thesis's "poor performance".
"""

from __future__ import annotations

from flightfaux.apps.claims import claim
from flightfaux.apps.examples import ch5
from flightfaux.apps.examples.ch5 import (
    RTAC_TOL,
    pareto_finds,
    regulation_finds,
    rtac_full_state,
    rtac_output_feedback,
    vdp_stabilisation,
)
from flightfaux.apps.examples.readings import number
from flightfaux.apps.examples.registry import ExampleOutput, example

# Horizons in steps, read off Figs. 6.1 and 6.4.
VDP_FULL_STEPS = 1500
VDP_OUTPUT_STEPS = 2000


@example("6.1", "Full-state-feedback FPRE stabilisation of the Van der Pol oscillator")
def example_6_1() -> ExampleOutput:
    return vdp_stabilisation("fpre", 0.1, VDP_FULL_STEPS, output=False,
                             figs=("fig6_1", "fig6_2_pareto"),
                             title="Example 6.1, FPRE full-state, Van der Pol", notes=[
        "Ts = 0.01 (Euler, 3.62), R1 = 10 I, R2 = 0.1, P0 = I, x0 = [3, 2], 1500 steps.",
        "Js, Jc are sums over k; the thesis's 'normalized' costs are not defined in the text."])


@example("6.2", "Full-state-feedback FPRE stabilisation of the RTAC")
def example_6_2() -> ExampleOutput:
    return rtac_full_state("fpre", 1.0, "fig6_3", "Example 6.2, FPRE full-state, RTAC", notes=[
        f"Ts = 0.001, {ch5.RTAC_STEPS} steps (the thesis's {ch5.RTAC_THESIS_STEPS} too), P0 = I4; "
        "R1 = diag(1e3 I2, I2), R2 = 1 (A1-A4); "
        "R1 = diag(100 I2, I2), R2 = 1 (AJ)."])


@example("6.3", "Output-feedback FPRE stabilisation of the Van der Pol oscillator")
def example_6_3() -> ExampleOutput:
    return vdp_stabilisation("fpre", 1.0, VDP_OUTPUT_STEPS, output=True,
                             figs=("fig6_4", "fig6_5_pareto"),
                             title="Example 6.3, FPRE output feedback, Van der Pol", notes=[
        "C = [1 0], xhat0 = 0, P0 = Q0 = I, R1 = 10 I, R2 = 1, V1 = I, V2 = 0.1, 2000 steps.",
        "Js, Jc are sums over k."])


@example("6.4", "Output-feedback FPRE stabilisation of the RTAC (three measurement cases)")
def example_6_4() -> ExampleOutput:
    variants, trajs, figures = rtac_output_feedback(
        "fpre", {"cart": "fig6_6_cart", "arm": "fig6_7_arm", "cart+arm": "fig6_8_cart_arm"})
    return ExampleOutput(variants, figures, trajs, extra={"tolerance": RTAC_TOL}, notes=[
        f"xhat0 = 0, P0 = Q0 = I4, {ch5.RTAC_STEPS} steps (the thesis's {ch5.RTAC_THESIS_STEPS} "
        "too), weights as in the thesis for each case.",
        "Cart case: judged on the cart (x1, x2); the arm is not regulated (unobservable from "
        "the cart at rest): see state_norm, arm_angle_rad, arm_rate_radps.",
        f"converged: ||x_N|| < {RTAC_TOL:.3g} (cart case: ||(x1, x2)_N|| < {ch5.CART_TOL:.3g})."])


# ---- the thesis's claims (flightfaux.apps.claims) ------------------------------------

def _cart_only_finds(summary: dict) -> str:
    v = summary["variants"]
    return f"cart tolerance {number(ch5.CART_TOL)}; " + "; ".join(
        f"{s}: cart {number(v[f'cart/{s}']['final_error'])} "
        f"({'at rest' if v[f'cart/{s}']['converged'] else 'NOT at rest'}), ||x_N|| "
        f"{number(v[f'cart/{s}']['state_norm'])}, arm {number(v[f'cart/{s}']['arm_angle_rad'])} rad "
        f"turning at {number(v[f'cart/{s}']['arm_rate_radps'])} rad/s" for s in ch5.RTAC_SDCS)


def _jacobian_finds(summary: dict) -> str:
    v = summary["variants"]
    return "cart+arm measured: " + "; ".join(
        f"{s}: Js {number(v[f'cart+arm/{s}']['Js'])}, ||x|| at 10000 steps "
        f"{number(v[f'cart+arm/{s}']['x_norm_thesis_horizon'])}, at the end "
        f"{number(v[f'cart+arm/{s}']['final_error'])}" for s in ch5.RTAC_SDCS)


T6 = "tests/examples/test_ch6_stabilisation.py::"
claim("6.1a", "6.1", "Fig. 6.1", "Full-state FPRE from P0 = I2 brings the Van der Pol oscillator from "
      "x0 = [3, 2] to the origin with A1, A2 and AJ within 1500 steps, with inputs within -25..15.",
      regulation_finds(keys=("u_peak",)), test=T6 + "test_6_1_fpre_stabilises_the_van_der_pol_oscillator")
claim("6.1b", "6.1", "Fig. 6.2", "Over R2 in [0.01, 10] each model traces a tradeoff: Js rises as Jc "
      "falls.", pareto_finds, test=T6 + "test_6_1_pareto_state_cost_rises_and_control_cost_falls_with_R2")
claim("6.2a", "6.2", "Fig. 6.3", "Full-state FPRE from P0 = I4 stabilises the RTAC with A1-A4 "
      "(R1 = diag(1e3 I2, I2), R2 = 1) and AJ (R1 = diag(100 I2, I2), R2 = 1).",
      regulation_finds(keys=("x_norm_thesis_horizon",)),
      test=T6 + "test_6_2_full_state_fpre_stabilises_the_rtac")
claim("6.3a", "6.3", "Fig. 6.4", "Output-feedback FPRE measuring q, from xhat0 = 0 and P0 = Q0 = I2, "
      "stabilises the Van der Pol oscillator with A1, A2 and AJ within 2000 steps.", regulation_finds(),
      test=T6 + "test_6_3_output_feedback_fpre_stabilises_from_a_zero_estimate")
claim("6.3b", "6.3", "Fig. 6.5", "Over R2 in [0.01, 10] each model traces a tradeoff: Js rises as Jc "
      "falls.", pareto_finds, verdict="differs",
      why="from P0 = Q0 = I and xhat0 = 0 the weight hardly reaches the run: over three decades of "
      "R2 Jc changes only twofold (A1: 774 to 382) and Js flattens and dips for R2 >= 1 (A1: "
      "22533, 22394, 22373), where the same loop with steady LQG gains (Lyapunov equations, "
      "independent of the runs) trades Js against Jc monotonically, Jc over 43-fold; "
      "docs/examples.md, 6.3",
      test=T6 + "test_6_3_output_feedback_costs_flatten_where_steady_lqg_costs_keep_trading")
claim("6.4a", "6.4", "Fig. 6.6", "With the cart position alone measured (where the SDRE fails), "
      "output-feedback FPRE stabilises the RTAC (Fig. 6.6 shows x3 drifting to -10 rad).",
      _cart_only_finds, verdict="differs",
      why="the FPRE runs (its difference equations need no detectability) but cannot stabilise: "
      "at the origin the arm is unobservable from the cart (PBH test), so no observer-based law "
      "stabilises it to first order; the estimator's Q grows without bound along the arm, the arm "
      "keeps turning (its angle and rate at the end are in the row) and under A1-A4 the cart is "
      "not within 1 % of its start either; "
      "docs/examples.md, 6.4",
      test=T6 + "test_6_4_contrast_cart_only_sdre_fails_and_fpre_runs_but_leaves_the_arm_unregulated")
claim("6.4b", "6.4", "Fig. 6.7", "With the arm angle measured, output-feedback FPRE stabilises the "
      "RTAC with every model.", regulation_finds([f"arm/{s}" for s in ch5.RTAC_SDCS],
                                                 ("x_norm_thesis_horizon",)),
      test=T6 + "test_6_4_output_feedback_fpre_with_the_arm_measured_stabilises")
claim("6.4c", "6.4", "Fig. 6.8", "With the cart position and the arm angle measured, output-feedback "
      "FPRE stabilises the RTAC with every model.",
      regulation_finds([f"cart+arm/{s}" for s in ch5.RTAC_SDCS], ("x_norm_thesis_horizon",)),
      test=T6 + "test_6_4_output_feedback_fpre_with_the_arm_measured_stabilises")
claim("6.4d", "6.4", "p. 99", "With the cart position and the arm angle measured, the Jacobian model "
      "AJ performs poorly in stabilising the plant.", _jacobian_finds,
      test=T6 + "test_6_4_the_jacobian_model_has_the_largest_state_cost_with_cart_and_arm_measured")
