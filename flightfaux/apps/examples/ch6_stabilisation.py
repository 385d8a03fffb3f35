"""Chapter 6, Section 6.1: FPRE stabilisation of the Van der Pol oscillator and the RTAC, Examples 6.1-6.4.

The FPRE counterparts of Examples 5.1-5.4, run through the same runners
(:mod:`flightfaux.apps.examples.ch5`) with the forward difference Riccati equations
(6.3) and (6.7) in place of the algebraic ones, from P0 = Q0 = I.  The
choices on costs and convergence are those of ``ch5``.

What we find against the thesis:

* 6.1-6.3 stabilise with every model, as in the thesis; the Van der Pol
  Pareto curves are monotone for full-state feedback (6.1).  For output
  feedback (6.3) Jc hardly changes between R2 = 0.01 and 0.03 and Js is not
  monotone at the large-R2 end for A1, A2.
* 6.4, cart position only: the thesis's contrast holds in part.  The SDRE
  fails (Example 5.4) and the FPRE runs to the end with finite P and Q and
  brings the cart to rest, but it does not regulate the arm: the arm is
  unobservable from the cart when it is at rest, the estimator's Q grows
  along that direction, and the arm is still turning (x4 about 0.27 rad/s)
  after the thesis's 10 s.  The thesis's Fig. 6.6 also shows the arm angle
  far from zero.  The cart case is judged on the cart (``ch5.cart_variant``);
  ``state_norm`` and the arm's final angle and rate are reported with it.
* 6.4, arm angle, AJ (R1 = diag(10 I2, I2)): still settling at 10 s, so it
  misses the RTAC_TOL criterion.
"""

from __future__ import annotations

from flightfaux.apps.examples import ch5
from flightfaux.apps.examples.ch5 import (
    RTAC_TOL,
    rtac_full_state,
    rtac_output_feedback,
    vdp_stabilisation,
)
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
        "Ts = 0.001, 10000 steps, P0 = I4; R1 = diag(1e3 I2, I2), R2 = 1 (A1-A4); "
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
    return ExampleOutput(variants, figures, trajs, notes=[
        "xhat0 = 0, P0 = Q0 = I4, 10000 steps, weights as in the thesis for each case.",
        "Cart case: judged on the cart (x1, x2); the arm is not regulated (unobservable from "
        "the cart at rest): see state_norm, arm_angle_rad, arm_rate_radps.",
        f"converged: ||x_N|| < {RTAC_TOL:.3g} (cart case: ||(x1, x2)_N|| < {ch5.CART_TOL:.3g})."])
