"""Chapter 7's flights with the thesis's own weights, and the claims of Sections 7.4-7.5.

The source "7" flies the thesis's two cases (coordinated-turn: uniform air;
coordinated-turn-turbulent: light turbulence) with both laws (SDRE, FPRE) and the weight set
"thesis" ((7.46)-(7.49) with R2,out's rate block read as 1.5e3 I3, :data:`READINGS`), at the
weight set's control rate, and the same four with flightfaux's weights for comparison.  Each
flight is reduced to the quantities of its figures (the ranges of h, the track, the Euler
angles, alpha, beta, u v w, p q r, the surfaces and thrust over the whole flight) and its
saturation per input.

It also linearises the dual loop (the laws' gains frozen at the trim of straight and level
flight at 40 m/s, 1000 m) about that trim, continuous or sampled with each loop's discrete
gains: :func:`cascade_eigenvalues`.  With the weights as printed the outer loop's poles
(-2.6e3 to -4.5e3 rad/s) lie far beyond the inner loop's roll and sideslip poles (-1 to
-190 rad/s), and the cascade has an eigenvalue near +308 rad/s: unstable before any sampling or
limit, so no control rate flies it, and a discrete design with the same weights is unstable
at every rate too (docs/decisions.md, "The thesis's weights").
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import NamedTuple

import numpy as np
import scipy.linalg

from flightfaux import riccati, scenarios
from flightfaux.apps import claims
from flightfaux.apps.flight import fly
from flightfaux.apps.replay import read_telemetry
from flightfaux.autopilot import dual_loop
from flightfaux.control.policy import Observation
from flightfaux.models.tactical_uav import eom, sdc
from flightfaux.models.tactical_uav.parameters import TacticalUAV, isa_density_kgpm3
from flightfaux.models.tactical_uav.state import STATE_SIZE, StateIndex
from flightfaux.models.tactical_uav.trim import level_turn_trim

CASES = {"uniform": "coordinated-turn", "turbulent": "coordinated-turn-turbulent"}
LAWS = ("sdre", "fpre")
WEIGHTS = tuple(dual_loop.WEIGHT_SETS)  # ("flightfaux", "thesis", "thesis-printed")
TRIM_AIRSPEED_MPS, TRIM_ALTITUDE_M = 40.0, 1000.0
# The figures' quantities: the telemetry column, its factor to the figure's unit.
DEG = math.degrees(1.0)
QUANTITIES = {"h_m": 1.0, "north_m": 1.0, "east_m": 1.0, "phi_deg": DEG, "theta_deg": DEG,
              "psi_deg": DEG, "alpha_deg": DEG, "beta_deg": DEG, "u_mps": 1.0, "v_mps": 1.0,
              "w_mps": 1.0, "p_degps": DEG, "q_degps": DEG, "r_degps": DEG,
              "aileron_deg": DEG, "elevator_deg": DEG, "rudder_deg": DEG, "thrust_n": 1.0,
              "wind_north_mps": 1.0, "wind_east_mps": 1.0, "wind_down_mps": 1.0}
_COLUMN = {"phi_deg": "phi_rad", "theta_deg": "theta_rad", "psi_deg": "psi_rad",
           "alpha_deg": "alpha_rad", "beta_deg": "beta_rad", "p_degps": "p_radps",
           "q_degps": "q_radps", "r_degps": "r_radps", "aileron_deg": "aileron_rad",
           "elevator_deg": "elevator_rad", "rudder_deg": "rudder_rad"}


def scenario(case: str, law: str, weights: str):
    """The thesis's case (``CASES``) flown by ``law`` with the weight set ``weights``."""
    return scenarios.load(CASES[case]).with_overrides(controller=law, weights=weights)


def figure_quantities(run_dir: Path) -> dict:
    """[min, max] of each figure quantity over the flight's telemetry rows (20 Hz, all flown)."""
    cols, rows = read_telemetry(Path(run_dir) / "telemetry.csv")
    out = {}
    for name, factor in QUANTITIES.items():
        col = rows[:, cols.index(_COLUMN.get(name, name))] * factor
        out[name] = [float(col.min()), float(col.max())]
    h_err = rows[:, cols.index("h_m")] - rows[:, cols.index("h_cmd_m")]
    out["altitude_error_max_m"] = float(np.abs(h_err).max())
    return out


def flight(case: str, law: str, weights: str, out_dir: Path):
    """Fly one case and return its summary's numbers and its figure quantities."""
    s = fly(scenario(case, law, weights), out_dir)
    keep = ("completed", "failure", "flown_s", "control_hz", "altitude_error_max_m",
            "sideslip_max_deg", "bank_error_rms_deg", "turn_radius_m", "saturation_fraction",
            "saturation_percent")
    return {**{k: s.get(k) for k in keep}, "figures": figure_quantities(out_dir)}


def _observation(x: np.ndarray, reference: np.ndarray, k: int) -> Observation:
    """The measurement of x = [u v w p q r phi theta psi h] in still air."""
    y = np.zeros(STATE_SIZE)
    y[StateIndex.u:StateIndex.r + 1] = x[:6]
    y[[StateIndex.phi, StateIndex.theta, StateIndex.psi, StateIndex.h_m]] = x[6:]
    airspeed = float(np.linalg.norm(x[:3]))
    y[StateIndex.alpha_rad] = math.atan2(x[2], x[0])
    y[StateIndex.beta_rad] = math.asin(x[1] / airspeed)
    y[StateIndex.airspeed_mps] = airspeed
    return Observation(k, 0.0, y, y, reference, None, None)


class TrimPoint(NamedTuple):
    """Straight and level flight at 40 m/s, 1000 m: where the dual loop is linearised."""

    params: TacticalUAV
    rho_kgpm3: float
    x0: np.ndarray         # [u v w p q r phi theta psi h]
    reference: np.ndarray  # the autopilot's reference there (dual_loop.REFERENCE_NAMES)


def trim_point(params: TacticalUAV = TacticalUAV()) -> TrimPoint:
    rho = isa_density_kgpm3(TRIM_ALTITUDE_M)
    trim = level_turn_trim(params, TRIM_AIRSPEED_MPS, 0.0, rho)
    reference = dual_loop.reference_table(params, rho, [0.0], [0.0], [TRIM_ALTITUDE_M],
                                          TRIM_AIRSPEED_MPS)[0]
    x0 = np.concatenate([trim.x_in, [0.0, trim.theta_rad, 0.0, TRIM_ALTITUDE_M]])
    return TrimPoint(params, rho, x0, reference)


def jacobian(f, x0: np.ndarray) -> np.ndarray:
    """df/dx at x0 by central differences with steps of 1e-6 relative: truncation ~1e-12 and
    rounding ~1e-10 against eigenvalues from 1e-2 to 1e3 rad/s."""
    columns = []
    for i in range(x0.size):
        e = np.zeros(x0.size)
        e[i] = 1e-6 * max(1.0, abs(x0[i]))
        columns.append((f(x0 + e) - f(x0 - e)) / (2.0 * e[i]))
    return np.column_stack(columns)


def zero_order_hold(A: np.ndarray, B: np.ndarray, dt_s: float):
    """Ad = e^(A dt), Bd = int_0^dt e^(A s) ds B: x sampled every dt_s under an input held
    over the step (the exponential of the augmented matrix [[A, B], [0, 0]] dt)."""
    n = A.shape[0]
    M = np.zeros((n + B.shape[1],) * 2)
    M[:n, :n], M[:n, n:] = A, B
    E = scipy.linalg.expm(M * dt_s)
    return E[:n, :n], E[:n, n:]


def loop_gains(A, B, D1, R1, R2, dt_s: float | None = None):
    """K, Kr, Kd of a tracking loop with H = I on its model (A, B, D1) frozen at one point.

    ``dt_s`` None: the continuous law (5.59)-(5.61) on the CARE (2.10), as the
    autopilot's loops compute them.  Otherwise the discrete law on the model held over
    dt_s (:func:`zero_order_hold`), x+ = Ad x + Bd u + Dd d, with the sampled cost's
    weights R1 dt, R2 dt (the gains are the same for R1, R2: the DARE is homogeneous):
    K = -G Bd^T P Ad with G = (R2 + Bd^T P Bd)^-1 and P of the DARE (5.23)-(5.24), and
    u = K x + G Bd^T (g - P Dd d), where g is the steady state of the discrete
    g-recursion g = Acl^T (g - P Dd d) + W r, Acl = Ad + Bd K: so
    Kr = G Bd^T (I - Acl^T)^-1 W and Kd = -G Bd^T (I - Acl^T)^-1 P Dd.  As dt -> 0 they
    tend to the continuous Kr, Kd of (5.60)-(5.61).
    """
    R1, R2 = np.diag(R1), np.diag(R2)
    n = A.shape[0]
    if dt_s is None:
        P = riccati.care(A, B, R1, R2)
        K = riccati.continuous_gain(P, B, R2)
        M = np.linalg.inv((A + B @ K).T)  # (A^T - P S)^-1
        return K, -np.linalg.solve(R2, B.T @ M @ R1), np.linalg.solve(R2, B.T @ M @ P @ D1)
    Ad, BDd = zero_order_hold(A, np.hstack([B, D1]), dt_s)
    Bd, Dd = BDd[:, :B.shape[1]], BDd[:, B.shape[1]:]
    P = riccati.dare(Ad, Bd, R1 * dt_s, R2 * dt_s)
    K = riccati.discrete_gain(P, Ad, Bd, R2 * dt_s)
    GBt = np.linalg.solve(R2 * dt_s + Bd.T @ P @ Bd, Bd.T)
    N = np.linalg.inv(np.eye(n) - (Ad + Bd @ K).T)
    return K, GBt @ N @ (R1 * dt_s), -GBt @ N @ P @ Dd
def _times(gains, x, r, d) -> np.ndarray:
    K, Kr, Kd = gains
    return K @ x + Kr @ r + Kd @ d


def flightfaux_loop(weights: dual_loop.Weights, point: TrimPoint, dt_s: float | None = None):
    """u(x) of the dual loop as flown (:mod:`dual_loop`'s models and link), each loop's gains
    (:func:`loop_gains`) frozen at the trim ``point``: the LQR law of
    :func:`dual_loop.autopilot`."""
    params, rho, x0, ref = point
    link = dual_loop.link_state(params)
    x_out, _, _, w_out = dual_loop.outer_inputs(link, _observation(x0, ref, 0).x, ref)
    outer = loop_gains(*dual_loop.outer_matrices(x_out.copy(), w_out.copy(), np.zeros(0)),
                       weights.R1_out, weights.R2_out, dt_s)
    inner = loop_gains(*dual_loop.inner_matrices(x0[:6], np.zeros(0),
                                                 sdc.sdc_constants(params, rho)),
                       weights.R1_in, weights.R2_in, dt_s)

    def law(x):
        y = _observation(x, ref, 1).x
        du_out = _times(outer, *dual_loop.outer_inputs(link, y, ref)[:3])
        du_in = _times(inner, *dual_loop.inner_inputs(link, y, ref, du_out)[:3])
        return dual_loop.output(link, y, ref, du_in).copy()
    return law


def thesis_loop(weights: dual_loop.Weights, point: TrimPoint, dt_s: float | None = None, *,
                R2_out_u: float = dual_loop.THESIS_R2_OUT_U):
    """u(x) of the thesis's own dual loop (7.26)-(7.45), gains frozen at the trim ``point``:
    the outer loop's inputs are [u v w p q r] (u weighted ``R2_out_u``), A_out = 0, d_out =
    0, and its input is the inner loop's whole reference; the inner loop has D1 = I6 and d =
    the gravity terms (7.25); no trim feed-forward."""
    params, rho, x0, ref = point
    outer = loop_gains(np.zeros((4, 4)), sdc.outer_B(x0[6], x0[7]), np.zeros((4, 1)),
                       weights.R1_out, (R2_out_u, *weights.R2_out), dt_s)
    A_in, B_in = sdc.inner_sdc(sdc.sdc_constants(params, rho), x0[:6])
    inner = loop_gains(A_in, B_in, np.eye(6), weights.R1_in, weights.R2_in, dt_s)

    def law(x):
        d = np.zeros(6)
        eom.gravity_body_into(d, params.g_mps2, x[6], x[7])
        return _times(inner, x[:6], _times(outer, x[6:], ref[:4], np.zeros(1)), d)
    return law


LOOPS = {"flightfaux": flightfaux_loop, "thesis": thesis_loop}


def cascade_eigenvalues(weights: dual_loop.Weights, params: TacticalUAV = TacticalUAV(), *,
                        dt_s: float | None = None, loop: str = "flightfaux", **options):
    """Eigenvalues of the dual loop ``loop`` (:data:`LOOPS`) closed about the trim of straight
    and level flight, the gains frozen there, on the equations of motion (7.1)-(7.10).

    ``dt_s`` None: the continuous loop, the Jacobian of xdot = f(x, u(x)).  Otherwise the
    sampled loop: the plant's linearisation held over dt_s (:func:`zero_order_hold`),
    x+ = Phi x + Gamma u, under the discrete gains of :func:`loop_gains`; the eigenvalues of
    Phi + Gamma du/dx, stable inside the unit circle.
    """
    point = trim_point(params)
    law = LOOPS[loop](weights, point, dt_s, **options)
    x0, u0 = point.x0, law(point.x0)
    J_x = jacobian(lambda x: eom.rhs(params, x, u0, point.rho_kgpm3), x0)
    J_u = jacobian(lambda u: eom.rhs(params, x0, u, point.rho_kgpm3), u0)
    C_x = jacobian(law, x0)
    if dt_s is None:
        return np.linalg.eigvals(J_x + J_u @ C_x)
    Phi, Gamma = zero_order_hold(J_x, J_u, dt_s)
    return np.linalg.eigvals(Phi + Gamma @ C_x)


def loop_poles(weights: dual_loop.Weights, params: TacticalUAV = TacticalUAV()) -> dict:
    """Each loop's own closed-loop poles at that trim, A - B K with K of the CARE (2.10)."""
    params, rho, x0, _ = trim_point(params)
    A_in, B_in = sdc.inner_sdc(sdc.sdc_constants(params, rho), x0[:6])
    A_out, B_out, _ = dual_loop.outer_matrices(x0[6:], x0[:1], np.zeros(0))
    out = {}
    for name, A, B, R1, R2 in (("inner", A_in, B_in, weights.R1_in, weights.R2_in),
                               ("outer", A_out, B_out, weights.R1_out, weights.R2_out)):
        P = riccati.care(A, B, np.diag(R1), np.diag(R2))
        out[name] = np.linalg.eigvals(A - B @ (np.diag(1.0 / np.array(R2)) @ B.T @ P))
    return out


#: The control steps at which the discrete design is measured (120 Hz to 6 kHz).
SAMPLED_HZ = (120.0, 240.0, 500.0, 1000.0, 6000.0)


def spectral_radii(weights: dual_loop.Weights, loop: str = "flightfaux") -> dict:
    """{"control Hz": the sampled dual loop's spectral radius at trim} over :data:`SAMPLED_HZ`."""
    return {f"{hz:g}": float(np.abs(cascade_eigenvalues(weights, dt_s=1.0 / hz, loop=loop)).max())
            for hz in SAMPLED_HZ}


_PRINTED = dual_loop.THESIS_WEIGHTS
#: Readings of (7.46)-(7.49) tried for a dual loop stable at trim: what each takes the printed
#: weights to mean, its weights, and (7.49)'s weight on u for the thesis's own outer loop.
#: "rates 1.5e3" is what weights = "thesis" flies (dual_loop.THESIS_READING_WEIGHTS).
READINGS = {
    "as printed": ("(7.46)-(7.49) as printed", _PRINTED, dual_loop.THESIS_R2_OUT_U),
    "rates 1.5e3": ("R2,out's block on p q r is 1.5e3 I3, not 1.5e-3 I3 (an exponent's sign)",
                    dual_loop.THESIS_READING_WEIGHTS, dual_loop.THESIS_R2_OUT_U),
    "inputs [p q r u v w]": ("R2,out's entries in the order [p q r u v w]: 1.5e-3 on u v w, "
                             "1e2, 1e2, 2e3 on p q r",
                             dataclasses.replace(_PRINTED, R2_out=(1.5e-3, 1.5e-3, 1e2, 1e2, 2e3)),
                             1.5e-3),
    "inverses": ("every entry the inverse of the printed one (a weight read as an allowed "
                 "error squared)",
                 dual_loop.Weights(*(tuple(1.0 / v for v in getattr(_PRINTED, f.name))
                                     for f in dataclasses.fields(_PRINTED))),
                 1.0 / dual_loop.THESIS_R2_OUT_U),
}


def readings() -> dict:
    """{reading: the continuous dual loop's largest eigenvalue real part at trim (rad/s), with
    flightfaux's loop and with the thesis's own}."""
    return {name: {"flightfaux": float(cascade_eigenvalues(w).real.max()),
                   "thesis": float(cascade_eigenvalues(w, loop="thesis", R2_out_u=u).real.max())}
            for name, (_, w, u) in READINGS.items()}


#: The weight sets analysed at trim: those a scenario names and (7.46)-(7.49) as printed.
ANALYSED = dual_loop.WEIGHT_SETS


@claims.source("7")
def run(out_dir) -> dict:
    """The four thesis flights with each weight set; the dual loop's poles and the sampled
    loop's spectral radii at trim with those sets and the printed one; the readings."""
    out_dir = Path(out_dir)
    summary = {"title": "Chapter 7: dual-loop SDRE/FPRE autopilot, thesis weights",
               "flights": {}, "poles": {}, "sampled": {}}
    for w, ws in ANALYSED.items():
        cascade = cascade_eigenvalues(ws)
        poles = loop_poles(ws)
        summary["poles"][w] = {
            "cascade_max_real": float(cascade.real.max()),
            "inner_fastest": float(np.abs(poles["inner"]).max()),
            "inner_slowest": float(np.abs(poles["inner"]).min()),
            "outer_fastest": float(np.abs(poles["outer"]).max()),
            "outer_slowest": float(np.abs(poles["outer"]).min())}
        summary["sampled"][w] = spectral_radii(ws)
    summary["sampled"]["printed-own-loop"] = spectral_radii(ANALYSED["thesis-printed"], "thesis")
    for w in WEIGHTS:
        summary["flights"][w] = {f"{case}-{law}": flight(case, law, w, out_dir / f"{w}-{case}-{law}")
                                 for case in CASES for law in LAWS}
    summary["readings"] = readings()
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary


# ---- the claims -------------------------------------------------------------------------

TEST = "tests/autopilot/test_thesis_weights.py"
UNSTABLE = (f"{TEST}::test_the_thesis_weights_make_the_dual_loop_unstable_at_trim")
READING_TEST = "tests/autopilot/test_thesis_weights_reading.py"
PRINTED_WHY = ("(7.46)-(7.49) as printed make the dual loop unstable at trim: outer poles to "
               "-4.5e3 rad/s over inner roll and sideslip poles of -1 to -190 rad/s give the "
               "linearised cascade an eigenvalue near +308 rad/s, so it departs at every control "
               "rate tried (120 Hz-20 kHz), and a discrete design is unstable too")
READ = "flown with R2,out's rate block read as 1.5e3 I3 (weights = 'thesis'),"


def _flies(case: str, law: str) -> str:
    return (f"{READING_TEST}::test_the_reading_flies_the_turns_with_the_rudder_at_its_limits"
            f"[{case}-{law}]")


def _range(f: dict, name: str, fmt: str = ".1f") -> str:
    lo, hi = f["figures"][name]
    return f"{lo:{fmt}} to {hi:{fmt}}"


def _ending(f: dict) -> str:
    return ("completed 120 s" if f["completed"] else
            f"ended at {f['flown_s']:.1f} s ({f['failure']})")


def _both(quantities):
    """finds(summary) for a figure: the thesis weights' ending and the quantities, and the
    flightfaux weights' quantities, of one case and law."""
    def finds(case_law: str):
        def text(summary):
            th, ff = (summary["flights"][w][case_law] for w in ("thesis", "flightfaux"))
            return (f"thesis weights (1.5e3 on p q r) at {th['control_hz']:g} Hz: {_ending(th)}; "
                    + ", ".join(f"{n} {_range(th, n)}" for n in quantities)
                    + f". flightfaux weights: {_ending(ff)}; "
                    + ", ".join(f"{n} {_range(ff, n)}" for n in quantities))
        return text
    return finds


FIGURES = (  # (first figure number for SDRE uniform, what the figure's axes show, quantities,
    #          where the flights with weights = "thesis" leave those axes)
    (3, "h held at 1000 m on a 990-1010 m axis; the XY track a circle within X -100 to 200 m, "
        "Y -100 to 500 m", ("h_m", "north_m", "east_m"),
     "h stays within 1.2 m of 1000 m, but the track spans north 0 to 617-696 m and east -52 to "
     "441 m: the turn is entered after 10 s of straight flight north, and the thesis's X axis "
     "is narrower than a 200 m turn's 400 m diameter"),
    (4, "phi 0-40 deg, theta 0-5 deg, psi growing to 1000-2000 deg; alpha 0-5 deg, beta "
        "within +-5 deg", ("phi_deg", "theta_deg", "psi_deg", "alpha_deg", "beta_deg"),
     "the bank reaches 42-45 deg in still air and 53-54 deg in turbulence, SDRE's alpha 6.9 deg "
     "in still air; beta stays within +-5 deg"),
    (5, "u 20-50 m/s, v within +-5, w 0-5 (+-10 in turbulence) m/s; p 0-40 (FPRE 0-20) "
        "deg/s, q and r 0-10 deg/s", ("u_mps", "v_mps", "w_mps", "p_degps", "q_degps",
                                       "r_degps"),
     "p reaches 47 deg/s (SDRE) and 21 deg/s (FPRE) in still air, 66-72 deg/s in turbulence, "
     "and q or r 11-37 deg/s; u v w stay within the axes"),
    (6, "surfaces within +-10 deg but the rudder (SDRE +-50 deg, FPRE +-5 deg); thrust 0-150 "
        "N, reaching its limit in turbulence", ("aileron_deg", "elevator_deg", "rudder_deg",
                                                "thrust_n"),
     "the rudder is at its +-25 deg limits on 18-49 % of the steps and SDRE's aileron reaches "
     "21 deg in still air, both laws' 25 deg in turbulence; thrust reaches 150 N"),
)
# The figure numbers of each case and law: SDRE 7.3-7.6 (uniform), 7.8-7.11 (turbulent);
# FPRE 7.12-7.15, 7.16-7.19.
FIRST = {("uniform", "sdre"): 3, ("turbulent", "sdre"): 8, ("uniform", "fpre"): 12,
         ("turbulent", "fpre"): 16}

for (case, law), first in FIRST.items():
    for offset, (base, said, names, leaves) in enumerate(FIGURES):
        number = first + offset
        claims.claim(f"7.{number}", "7", f"Fig. 7.{number}",
                     f"{law.upper()}, {case} air: {said}", _both(names)(f"{case}-{law}"),
                     verdict="differs", test=_flies(case, law), why=f"{PRINTED_WHY}; {READ} "
                     f"{leaves} (docs/decisions.md, 'The thesis's weights')")


def _wind(summary):
    f = summary["flights"]["flightfaux"]["turbulent-sdre"]
    return "wind " + ", ".join(f"{n} {_range(f, n)} m/s" for n in
                               ("wind_north_mps", "wind_east_mps", "wind_down_mps"))


claims.claim("7.7", "7", "Fig. 7.7", "light turbulence: wind components within -3 to 2 m/s",
             _wind, verdict="differs", test=f"{TEST}::test_light_turbulence_exceeds_the_thesis_wind",
             why="JSBSim's light Milspec (Dryden) turbulence at 1000 m has components to 5-6 m/s "
                 "within 120 s, twice the thesis's; the thesis names neither its turbulence model "
                 "nor its intensity (docs/decisions.md, 'The thesis's weights')")


def _poles(summary):
    p = summary["poles"]
    return "; ".join(
        f"{w}: inner poles {-p[w]['inner_fastest']:.4g} to {-p[w]['inner_slowest']:.3g}, outer "
        f"{-p[w]['outer_fastest']:.4g} to {-p[w]['outer_slowest']:.3g} rad/s, the cascade's "
        f"largest real part {p[w]['cascade_max_real']:+.3g} rad/s"
        for w in ("thesis-printed", "thesis", "flightfaux"))


claims.claim("7.w", "7", "(7.46)-(7.49)", "these weights make the dual loop fly the turn",
             _poles, verdict="differs", test=UNSTABLE,
             why=PRINTED_WHY + "; with R2,out's rate block read as 1.5e3 I3 the outer poles are "
                               "-2.6 to -10 rad/s and the cascade is stable (-0.087 rad/s): "
                               "that reading is what weights = 'thesis' flies")


def _sampled(summary):
    def radii(key):
        return ", ".join(f"{hz} Hz {rho:.4f}" for hz, rho in summary["sampled"][key].items())
    return (f"spectral radius of the sampled dual loop at trim, thesis weights as printed: "
            f"{radii('thesis-printed')}; with the thesis's own outer loop: {radii('printed-own-loop')}; "
            f"read with 1.5e3 on p q r: {radii('thesis')}; flightfaux weights: "
            f"{radii('flightfaux')}")


claims.claim("7.wd", "7", "(7.46)-(7.49)", "these weights make the dual loop fly the turn (in a "
             "discrete-time design with the same weights)", _sampled, verdict="differs",
             test="tests/autopilot/test_thesis_weights_discrete.py::"
                  "test_the_discrete_design_with_the_thesis_weights_is_unstable_at_every_rate",
             why="each loop's discrete tracking law (the DARE on its zero-order-hold model, the "
                 "discrete Kr, Kd) on the sampled aircraft has a spectral radius of 1.33 at 120 Hz "
                 "falling to 1.046 at 6 kHz, exp(308 rad/s dt) as dt -> 0: the continuous "
                 "cascade's unstable root, not the sampling (docs/decisions.md, 'The thesis's "
                 "weights'); read with 1.5e3 on p q r it is stable at every rate, 0.99923 at "
                 "120 Hz")


def _numbers(f: dict) -> str:
    """A flight's ending and the numbers the sentences of Sections 7.4-7.5 are about."""
    if not f["completed"]:
        return _ending(f)
    sat = f["saturation_percent"]
    return (f"{_ending(f)}, max |h - h_cmd| {f['altitude_error_max_m']:.2f} m, max |beta| "
            f"{f['sideslip_max_deg']:.2f} deg, radius {f['turn_radius_m']:.1f} m, rudder at a "
            f"limit {sat['rudder_rad']['at_min'] + sat['rudder_rad']['at_max']:.1f} %, thrust at "
            f"idle {sat['thrust_n']['at_min']:.1f} % / full {sat['thrust_n']['at_max']:.1f} % of "
            "the steps")


def _sentence(case: str, law: str):
    def text(summary):
        th, ff = (summary["flights"][w][f"{case}-{law}"] for w in ("thesis", "flightfaux"))
        return (f"thesis weights (1.5e3 on p q r): {_numbers(th)}. flightfaux weights: "
                f"{_numbers(ff)}")
    return text


for sid, (case, law, said) in enumerate((
        ("uniform", "sdre", "SDRE makes the aircraft fly coordinated turns of the given radius "
         "at constant altitude and zero sideslip, the actuators within their limits"),
        ("turbulent", "sdre", "turbulence makes SDRE's responses oscillate, thrust reaches "
         "saturation, yet the turn, the altitude and nearly zero sideslip are held"),
        ("uniform", "fpre", "FPRE flies the maneuver at constant altitude and zero sideslip, "
         "the actuators within their limits"),
        ("turbulent", "fpre", "turbulence makes FPRE's responses oscillate, yet the turn, the "
         "altitude and nearly zero sideslip are held")), 1):
    # In turbulence the sentences say nothing of the actuators, and the reading holds them.
    reproduced = case == "turbulent"
    claims.claim(f"7.s{sid}", "7", "Section 7.5.2" if law == "fpre" else "Section 7.4.1", said,
                 _sentence(case, law), verdict="reproduced" if reproduced else "differs",
                 test=_flies(case, law),
                 why="" if reproduced else f"{PRINTED_WHY}; {READ} the turn, the altitude and "
                 "the sideslip are held, but the rudder is at its +-25 deg limits on 18 % (FPRE) "
                 "and 49 % (SDRE) of the steps (docs/decisions.md, 'The thesis's weights')")


def _thrust(summary):
    parts = []
    for w in ("thesis", "flightfaux"):
        s, f = (summary["flights"][w][f"turbulent-{law}"]["saturation_percent"]["thrust_n"]
                for law in LAWS)
        parts.append(f"{w} weights: thrust at a limit SDRE {s['at_min'] + s['at_max']:.1f} %, "
                     f"FPRE {f['at_min'] + f['at_max']:.1f} % of the steps")
    return "; ".join(parts)


claims.claim("7.s5", "7", "Section 7.5.2.2", "in turbulence FPRE saturates thrust less than SDRE",
             _thrust, verdict="differs",
             test=f"{READING_TEST}::test_in_turbulence_fpre_and_sdre_saturate_thrust_alike",
             why=PRINTED_WHY + "; read with 1.5e3 on p q r both laws have thrust at a limit on "
                               "93.5 % of the steps, within a tenth of a point of each other, and "
                               "with flightfaux's weights FPRE idles thrust more often than SDRE")
