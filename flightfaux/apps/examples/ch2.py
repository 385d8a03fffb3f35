"""Examples 2.1-2.6: BPRE and FPRE control of LTI plants (Chapter 2).

Every closed loop here is StateFeedback on an LTI model with one RiccatiLaw:
"schedule" for BPRE (P(t) of (2.20) tabulated on the sample grid),
"fpre" for FPRE (2.46) integrated by the core over each control step, "fixed"
for LQ.  Closed forms (2.20), (2.48) give the log||P(t) - P|| curves; the tests
check them against an independent integration of (2.5) and (2.46).

Values the thesis leaves open, chosen here (also in each example's notes):

- Examples 2.1-2.4 give no initial state; the closed loops that produce Js
  and Jc start from x0 = [1, 1] (``X0_CHOSEN``).  Their ``converged`` is that
  of a Riccati solution (:data:`~flightfaux.apps.claims.RICCATI_GAP`): the
  relative gap ||P(t*) - P|| / ||P|| at t* = 0 for BPRE (the end that
  converges as tf grows) and at the end of the horizon for FPRE.
- Examples 2.5 and 2.6 are judged in the regulation sense
  (:data:`~flightfaux.apps.claims.REGULATION_FRACTION`): ||x(t_end)|| below 1 %
  of ||x0||.
- The thesis gives no integration step.  The control step is 0.01 s, halved
  until the held input keeps up with the fastest closed-loop pole the run
  meets (:func:`~flightfaux.apps.examples.riccati_curves.sampled_loop_step`): with
  R2 = 0.1 and P0 = P + I the pendulum's FPRE starts with a pole at -262 1/s
  and gets 0.0025 s.  All variants of one R2 share its step.
- "log" in the thesis's figures is the natural logarithm: the extremes of every
  ln||P(t) - P|| curve fall in the first and last tick intervals of the
  thesis's axes (Fig. 2.1 (b): minimum -39.5 on an axis from -40, Fig. 2.3 (a):
  -14.2 on one from -15), which log10 would miss by a factor 2.3.
- A figure's axis is read as Matlab draws it by default: limits on the ticks
  just outside the data, so the data's extremes lie in the outer tick intervals
  (:func:`fills_axis`).

What Example 2.5 finds (``pendulum_pareto``): the BPRE curves (Pf = 0 and
Pf = I) coincide with LQ to about six digits (2.5e-6 relative), because P(t) departs from P
only in the last seconds before tf = 15 s, when the state has already
decayed.  BPRE, being optimal for (2.2), has the least weighted cost
Js + R2 Jc at every R2: no FPRE point lies below its supporting lines, as the
thesis states.  The FPRE curves are not tradeoffs in the usual sense: for
P0 = I and P0 = 0 both Js and Jc grow with R2 (a heavier R2 slows the
transient of P(t) during which A_cl is unstable).  Every point of those two
curves is dominated (both costs larger) by a point of P0 = P + I, as the
thesis states.  Vdot > 0 at the start for every P0 (to 1.56 s for P0 = 0,
0.86 s for P0 = I, briefly 0.02-0.06 s for P0 = P + I): FPRE gives no
Lyapunov decrease at first, as Fig. 2.9 (b) illustrates.

The other examples: Proposition 2 (2.2) fails for Pf = (2.44) on
[3.24, 5) s, the thesis's [3.2, 5]; Proposition 4 (2.4) fails for P0 = (2.66)
on (0, 2.27] s, where the thesis reads [0, 2.4] (an adaptive integration agrees
with the closed form); in 2.6 A_cl is unstable on
[1.38, 3] s for BPRE tf = 3 s ([1.4, 3] in the thesis), from 8.38 s for tf =
10 s, and on [0, 1.62] s for FPRE (the thesis: [0, 2]); the FPRE transient
peaks at |x| ~ 16, confirmed by an adaptive integration of the coupled
(x, P) equations, while the axis of Fig. 2.11 (a) spans +-300: that scale
needs R2 = 10 (peak 251), which Fig. 2.10's BPRE onset at 1.4 s rules out.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from flightfaux import riccati
from flightfaux.apps.claims import REGULATION_FRACTION, RICCATI_GAP, claim
from flightfaux.apps.examples.readings import finite_range, number, span
from flightfaux.apps.examples.registry import (
    ExampleOutput,
    example,
    regulation_variant,
    variant,
)
from flightfaux.apps.examples.riccati_curves import bpre_schedule, sampled_loop_step
from flightfaux.control import RiccatiLaw, StateFeedback
from flightfaux.models import lti
from flightfaux.models.base import PseudoLinearModel
from flightfaux.sim import Trajectory, simulate
from flightfaux.telemetry import plots

#: Control step of every Chapter 2 run, before halving for fast closed-loop poles [s].
DT_S = 0.01
#: Initial state chosen for the closed loops of Examples 2.1-2.4 (the thesis gives none).
X0_CHOSEN = np.array([1.0, 1.0])
#: R2 values of the Pareto sweep of Fig. 2.8: the thesis's range [0.1, 10], R2 = 1 among them.
PARETO_R2 = tuple(np.logspace(-1.0, 1.0, 9))






# ---- quantities the figures plot --------------------------------------------------------

def log_gap(Ps: np.ndarray, P: np.ndarray) -> np.ndarray:
    """ln ||P(t) - P||_2 (largest singular value) for a stack of P(t)."""
    with np.errstate(divide="ignore"):  # an exact zero gap plots as -inf, i.e. not at all
        return np.log(np.linalg.norm(Ps - P, 2, axis=(1, 2)))


def lambda_min(M: np.ndarray) -> np.ndarray:
    """Smallest eigenvalue of each symmetric matrix in a stack (or of one matrix)."""
    return np.linalg.eigvalsh(M)[..., 0]


def spectral_abscissa(A, B, R2, Ps) -> np.ndarray:
    """max Re eig(A_cl(t)) with A_cl = A - S P(t) of (2.6), for a stack of P(t)."""
    S = B @ np.linalg.solve(np.atleast_2d(R2), B.T)
    return np.array([np.max(np.linalg.eigvals(A - S @ P).real) for P in Ps])


def riccati_operator(A, B, R1, R2, X) -> np.ndarray:
    """A^T X + X A - X S X + R1: the left side of (2.35) (X = Pf) and (2.58) (X = P0)."""
    S = B @ np.linalg.solve(np.atleast_2d(R2), B.T)
    return riccati.riccati_rhs(np.asarray(X, dtype=float), A, S, R1)


def intervals(t: np.ndarray, mask: np.ndarray) -> list[list[float]]:
    """[first, last] sample time of each run of consecutive True entries of ``mask``."""
    out, start = [], None
    for i, flag in enumerate(mask):
        if flag and start is None:
            start = i
        if start is not None and (not flag or i == len(mask) - 1):
            end = i if flag else i - 1
            out.append([float(t[start]), float(t[end])])
            start = None
    return out


def lyapunov(traj: Trajectory, A, B, R1, R2, P0) -> tuple[np.ndarray, np.ndarray]:
    """V = x^T P(t) x of (2.76) and its derivative (2.81) along an FPRE run's samples.

    Along u = -R2^-1 B^T P x, Vdot = x^T [2 A^T P + 2 P A - 3 P S P + R1] x, with
    P(t) from the closed form (2.48).
    """
    Ps = riccati.fpre_closed_form(A, B, R1, R2, P0, traj.t)
    S = B @ np.linalg.solve(np.atleast_2d(R2), B.T)
    M = 2 * (A.T @ Ps) + 2 * (Ps @ A) - 3 * Ps @ S @ Ps + R1
    X = traj.x
    return (np.einsum("ki,kij,kj->k", X, Ps, X), np.einsum("ki,kij,kj->k", X, M, X))


def supports(optimal: dict, other: dict, js: str) -> bool:
    """True if no point of ``other`` beats ``optimal`` in the weighted cost Js + R2 Jc.

    For every R2_i of ``optimal``'s sweep and every point j of ``other``:
    Js_i + R2_i Jc_i <= Js_j + R2_i Jc_j.  A controller optimal for the
    weighted cost (BPRE for (2.2)) satisfies this against any controller: its
    points are the lower-left boundary of what is achievable.  ``js`` names the
    state-cost entry (e.g. "Js_Pf=I").
    """
    R2 = np.asarray(optimal["R2"])[:, None]
    best = np.asarray(optimal[js])[:, None] + R2 * np.asarray(optimal["Jc"])[:, None]
    theirs = np.asarray(other[js])[None, :] + R2 * np.asarray(other["Jc"])[None, :]
    return bool(np.all(best <= theirs))


def dominates(better: dict, worse: dict, js: str) -> bool:
    """True if each point of ``worse`` has a point of ``better`` with Jc and Js both no larger."""
    c1, s1 = np.asarray(better["Jc"]), np.asarray(better[js])
    return all(np.any((c1 <= c) & (s1 <= s)) for c, s in zip(worse["Jc"], worse[js]))


# ---- closed loops -------------------------------------------------------------------------

def _matrices(model: PseudoLinearModel):
    return model.A(None), model.B(None)


def bpre_law(model, R1, R2, Pf, tf: float, dt: float) -> RiccatiLaw:
    """BPRE as a scheduled law: P(t) of (2.20) for the final weight Pf at tf."""
    A, B = _matrices(model)
    return RiccatiLaw("schedule", R1, R2, schedule=bpre_schedule(A, B, R1, R2, Pf, tf, dt))


def run(model, law: RiccatiLaw, x0, horizon_s: float, dt: float) -> Trajectory:
    """The closed loop u = K(t) x of (2.3) over ``horizon_s``."""
    return simulate(model, StateFeedback(model, law), x0, steps=round(horizon_s / dt), dt=dt)


def _p_gap(P_at, P) -> float:
    return float(np.linalg.norm(P_at - P, 2) / np.linalg.norm(P, 2))


def _grid(horizon_s: float, dt: float) -> np.ndarray:
    return dt * np.arange(round(horizon_s / dt) + 1)


_NOTE_X0 = (f"x0 = {X0_CHOSEN.tolist()} chosen for the closed loops (the thesis gives none); "
            f"'converged' means ||P(t*) - P|| / ||P|| < {RICCATI_GAP:g}, t* = 0 for BPRE and the end "
            "of the horizon for FPRE; 'log' is the natural logarithm")


# ---- Examples 2.1 and 2.3: Theorems 1 and 2 -------------------------------------------

def theorem_curves(kind: str, plants=("2.30", "2.31"), horizons=(5.0, 10.0, 15.0),
                   dt: float = DT_S):
    """ln||P(t) - P||: BPRE (2.20) for each tf in ``horizons``, or FPRE (2.48) over the longest.

    P(tf) = Pf = 5 I (2.34) for BPRE; P(0) = P0 = 5 I for FPRE.  Returns
    (variants, figures, trajectories, ranges): ranges[plant] is [min, max] of its
    finite ln||P(t) - P|| values over every curve.
    """
    if kind not in ("bpre", "fpre"):
        raise ValueError(f"kind must be 'bpre' or 'fpre', got {kind!r}")
    R1, R2, P_end = np.eye(2), np.eye(1), lti.THESIS_PF["2.34"]
    variants, figures, trajs, ranges = {}, {}, {}, {}
    for eq in plants:
        model = lti.plant(eq)
        A, B = _matrices(model)
        P = riccati.care(A, B, R1, R2)
        curves = {}
        if kind == "bpre":
            for tf in horizons:
                Ps = riccati.bpre_closed_form(A, B, R1, R2, P_end, _grid(tf, dt), tf)
                curves[f"tf = {tf:g} s"] = log_gap(Ps, P)
                tr = run(model, bpre_law(model, R1, R2, P_end, tf, dt), X0_CHOSEN, tf, dt)
                gap = _p_gap(Ps[0], P)
                name = f"{eq} tf={tf:g}"
                trajs[name] = tr
                variants[name] = variant(tr, R1, converged=gap < RICCATI_GAP, final_error=gap,
                                         Pf=P_end, P_gap_at_t0=gap)
            title = f"BPRE, plant ({eq}): Theorem 1"
        else:
            horizon = max(horizons)
            Ps = riccati.fpre_closed_form(A, B, R1, R2, P_end, _grid(horizon, dt))
            curves["P0 = 5I"] = log_gap(Ps, P)
            tr = run(model, RiccatiLaw("fpre", R1, R2, dt=dt, P0=P_end), X0_CHOSEN, horizon, dt)
            # The law's P after step k is P(t_{k+1}); the run records its Frobenius norm.
            closed = np.linalg.norm(Ps[1:], "fro", axis=(1, 2))
            law_vs_closed = float(np.max(np.abs(tr.diagnostics["P_norm"] - closed) / closed))
            gap = _p_gap(Ps[-1], P)
            trajs[eq] = tr
            variants[eq] = variant(tr, R1, converged=gap < RICCATI_GAP, final_error=gap,
                                   P_gap_at_end=gap, law_vs_closed_form=law_vs_closed)
            title = f"FPRE, plant ({eq}): Theorem 2"
        figures[f"{eq}_log_gap"] = plots.series(_grid(max(horizons), dt), curves, title,
                                                "ln ||P(t) - P||")
        ranges[eq] = finite_range(*curves.values())
    return variants, figures, trajs, ranges


@example("2.1", "BPRE solution P(t) converges to the ARE solution as tf grows (Theorem 1)")
def example_2_1() -> ExampleOutput:
    variants, figures, trajs, ranges = theorem_curves("bpre")
    return ExampleOutput(variants=variants, figures=figures, trajectories=trajs,
                         notes=[_NOTE_X0, "Pf = 5 I (2.34); tf = 5, 10, 15 s"],
                         extra={"ln_gap_range": ranges})


def mirror_gap(plants, horizon_s: float, dt: float = DT_S) -> dict[str, float]:
    """max_t ||P_FPRE(t) - P_BPRE(horizon - t)|| / ||P||, P0 = Pf = 5 I: Example 2.3's mirror image."""
    out = {}
    for eq in plants:
        A, B = _matrices(lti.plant(eq))
        R1, R2, P_end = np.eye(2), np.eye(1), lti.THESIS_PF["2.34"]
        t = _grid(horizon_s, dt)
        forward = riccati.fpre_closed_form(A, B, R1, R2, P_end, t)
        backward = riccati.bpre_closed_form(A, B, R1, R2, P_end, t, horizon_s)
        out[eq] = float(np.max(np.linalg.norm(forward - backward[::-1], 2, axis=(1, 2)))
                        / np.linalg.norm(riccati.care(A, B, R1, R2), 2))
    return out


@example("2.3", "FPRE solution P(t) converges to the ARE solution as t grows (Theorem 2)")
def example_2_3() -> ExampleOutput:
    variants, figures, trajs, ranges = theorem_curves("fpre", horizons=(10.0,))
    return ExampleOutput(variants=variants, figures=figures, trajectories=trajs,
                         extra={"ln_gap_range": ranges,
                                "mirror_of_bpre": mirror_gap(("2.30", "2.31"), 10.0)},
                         notes=[_NOTE_X0, "P0 = 5 I (2.34) over [0, 10] s; law_vs_closed_form "
                                "is the largest relative difference between ||P||_F of the "
                                "integrated law and of (2.48)"])


# ---- Examples 2.2 and 2.4: Propositions 2 and 4 -------------------------------------------

def proposition_margins(kind: str, eq: str, bound: np.ndarray, horizon_s: float = 5.0,
                        dt: float = DT_S) -> dict:
    """The three lambda_min curves of Figs. 2.2 / 2.4 and what they say.

    ``kind`` "bpre": Proposition 2 with Pf = ``bound`` and tf = horizon_s;
    "fpre": Proposition 4 with P0 = ``bound``.  The bound inequality P(t) >= bound
    is judged with a tolerance of 1e-9 ||P|| (at t = tf, resp. 0, P(t) = bound exactly).
    """
    R1, R2 = np.eye(2), np.eye(1)
    A, B = _matrices(lti.plant(eq))
    P = riccati.care(A, B, R1, R2)
    t = _grid(horizon_s, dt)
    if kind == "bpre":
        Ps = riccati.bpre_closed_form(A, B, R1, R2, bound, t, horizon_s)
        open_end = t < horizon_s - dt / 2  # Proposition 2 speaks of [0, tf)
    elif kind == "fpre":
        Ps = riccati.fpre_closed_form(A, B, R1, R2, bound, t)
        open_end = np.ones_like(t, dtype=bool)
    else:
        raise ValueError(f"kind must be 'bpre' or 'fpre', got {kind!r}")
    condition = float(lambda_min(riccati_operator(A, B, R1, R2, bound)))
    below_P = lambda_min(P - Ps)
    above_bound = lambda_min(Ps - bound)
    tol = 1e-9 * np.linalg.norm(P, 2)
    violated = above_bound < -tol
    return {
        "t": t, "P": P, "Ps": Ps, "condition_lambda_min": condition,
        "curves": {"riccati operator at the bound": np.full_like(t, condition),
                   "P - P(t)": below_P, "P(t) - bound": above_bound},
        "bound_below_P": bool(lambda_min(P - bound) > 0),
        "condition_holds": condition >= 0,
        "P_t_below_P": bool(np.all(below_P[open_end] > 0)),
        "bound_below_P_t": bool(not np.any(violated)),
        "violation_intervals_s": intervals(t, violated),
    }


def _proposition_example(kind: str, eq: str, bounds: dict[str, np.ndarray], label: str):
    R1, R2 = np.eye(2), np.eye(1)
    model = lti.plant(eq)
    variants, figures, trajs = {}, {}, {}
    for name, bound in bounds.items():
        res = proposition_margins(kind, eq, bound)
        horizon = float(res["t"][-1])
        if kind == "bpre":
            law, gap = bpre_law(model, R1, R2, bound, horizon, DT_S), _p_gap(res["Ps"][0], res["P"])
        else:
            law = RiccatiLaw("fpre", R1, R2, dt=DT_S, P0=bound)
            gap = _p_gap(res["Ps"][-1], res["P"])
        tr = run(model, law, X0_CHOSEN, horizon, DT_S)
        key = f"{label}={name}"
        trajs[key] = tr
        variants[key] = variant(
            tr, R1, converged=gap < RICCATI_GAP, final_error=gap, Pf=bound if kind == "bpre" else None,
            **{k: res[k] for k in ("condition_lambda_min", "condition_holds", "bound_below_P",
                                   "P_t_below_P", "bound_below_P_t", "violation_intervals_s")})
        figures[f"{name}_lambda_min"] = plots.series(
            res["t"], res["curves"], f"Plant ({eq}), {label} = {name}", "lambda_min")
    return variants, figures, trajs


@example("2.2", "Proposition 2: Pf <= P(t) < P on [0, tf) where (2.35) holds")
def example_2_2() -> ExampleOutput:
    bounds = {"(2.43)": lti.THESIS_PF["2.43"], "(2.44)": lti.THESIS_PF["2.44"]}
    variants, figures, trajs = _proposition_example("bpre", "2.41", bounds, "Pf")
    return ExampleOutput(variants=variants, figures=figures, trajectories=trajs,
                         notes=[_NOTE_X0, "tf = 5 s; the thesis reports Pf <= P(t) failing on "
                                "[3.2, 5] s for (2.44): see violation_intervals_s"])


@example("2.4", "Proposition 4: P0 <= P(t) < P on [0, inf) where (2.58) holds")
def example_2_4() -> ExampleOutput:
    bounds = {"(2.65)": lti.THESIS_P0["2.65"], "(2.66)": lti.THESIS_P0["2.66"]}
    variants, figures, trajs = _proposition_example("fpre", "2.63", bounds, "P0")
    return ExampleOutput(variants=variants, figures=figures, trajectories=trajs,
                         notes=[_NOTE_X0, "shown over [0, 5] s; the thesis reports P0 <= P(t) "
                                "failing on [0, 2.4] s for (2.66): see violation_intervals_s"])


# ---- Example 2.5: the inverted pendulum ---------------------------------------------------

PENDULUM_TF_S = 15.0


def pendulum_are(R2: float = 1.0) -> np.ndarray:
    """P of the ARE (2.10) for the pendulum (2.92) with R1 = I; R2 = 1 gives the thesis's (2.93)."""
    A, B = _matrices(lti.inverted_pendulum())
    return riccati.care(A, B, np.eye(4), np.atleast_2d(R2))


def pendulum_laws(R2: float, dt: float, tf: float = PENDULUM_TF_S) -> dict[str, RiccatiLaw]:
    """The six controllers Example 2.5 compares, for input weight R2 (R1 = I)."""
    model = lti.inverted_pendulum()
    I4 = np.eye(4)
    P = pendulum_are(R2)
    laws = {"LQ": RiccatiLaw("fixed", I4, R2)}
    for name, Pf in (("I", I4), ("0", 0 * I4)):
        laws[f"BPRE Pf={name}"] = bpre_law(model, I4, R2, Pf, tf, dt)
    for name, P0 in (("I", I4), ("0", 0 * I4), ("P+I", P + I4)):
        laws[f"FPRE P0={name}"] = RiccatiLaw("fpre", I4, R2, dt=dt, P0=P0)
    return laws


def pendulum_step(R2: float, dt_max: float = DT_S) -> float:
    """The control step for weight R2: DT_S, halved for the fastest pole any variant starts with."""
    A, B = _matrices(lti.inverted_pendulum())
    P = pendulum_are(R2)
    return sampled_loop_step(A, B, R2, (P, np.eye(4), np.zeros((4, 4)), P + np.eye(4)), dt_max)


def pendulum_runs(R2: float = 1.0, tf: float = PENDULUM_TF_S,
                  dt_max: float = DT_S) -> dict[str, Trajectory]:
    """Every controller of :func:`pendulum_laws` from the thesis's x0 over [0, tf]."""
    model = lti.inverted_pendulum()
    dt = pendulum_step(R2, dt_max)
    return {name: run(model, law, lti.X0["2.92"], tf, dt)
            for name, law in pendulum_laws(R2, dt, tf).items()}


def pendulum_pareto(R2_values=PARETO_R2, tf: float = PENDULUM_TF_S, dt_max: float = DT_S,
                    known: dict[float, dict[str, Trajectory]] | None = None) -> dict[str, dict]:
    """Js (with Pf = I and Pf = 0 in (2.94)) and Jc (2.95) of each controller over R2_values.

    ``known`` maps an R2 to the runs :func:`pendulum_runs` already made for it.
    """
    I4 = np.eye(4)
    known = known or {}
    out: dict[str, dict[str, list]] = {}
    for R2 in map(float, R2_values):
        runs = known[R2] if R2 in known else pendulum_runs(R2, tf, dt_max)
        for name, tr in runs.items():
            row = out.setdefault(name, {"R2": [], "Jc": [], "Js_Pf=I": [], "Js_Pf=0": [],
                                        "completed": []})
            row["R2"].append(float(R2))
            row["Jc"].append(tr.control_cost())
            row["Js_Pf=I"].append(tr.state_cost(I4, I4))
            row["Js_Pf=0"].append(tr.state_cost(I4))
            row["completed"].append(tr.completed)
    return out


def pareto_claims(pareto: dict) -> dict:
    """The thesis's two Fig. 2.8 claims, judged for each final weight in (2.94).

    "BPRE provides more efficient tradeoff curves than FPRE": no FPRE point has
    a lower weighted cost than BPRE at any R2 of the sweep (:func:`supports`).
    "P0 = P + I yields a better Pareto curve than P0 = I and P0 = 0": every
    point of those curves is dominated by a point of P0 = P + I (:func:`dominates`).
    Also reported: the largest relative difference between the BPRE and LQ costs.
    """
    claims = {}
    fpre = [k for k in pareto if k.startswith("FPRE")]
    for pf in ("I", "0"):
        js, bpre = f"Js_Pf={pf}", pareto[f"BPRE Pf={pf}"]
        claims[f"Pf={pf}: BPRE more efficient than every FPRE"] = all(
            supports(bpre, pareto[k], js) for k in fpre)
        for other in ("FPRE P0=I", "FPRE P0=0"):
            claims[f"Pf={pf}: FPRE P0=P+I dominates {other}"] = dominates(
                pareto["FPRE P0=P+I"], pareto[other], js)
        claims[f"Pf={pf}: largest relative BPRE-LQ cost difference"] = float(max(
            np.max(np.abs(np.subtract(bpre[k], pareto["LQ"][k])) / np.abs(pareto["LQ"][k]))
            for k in (js, "Jc")))
    return claims


@example("2.5", "Inverted pendulum: BPRE, FPRE and LQ compared (Pareto curves, Lyapunov candidate)")
def example_2_5() -> ExampleOutput:
    model = lti.inverted_pendulum()
    A, B = _matrices(model)
    I4 = np.eye(4)
    P = pendulum_are()
    x0 = lti.X0["2.92"]
    trajs = pendulum_runs()
    tol = REGULATION_FRACTION * np.linalg.norm(x0)
    variants = {name: regulation_variant(tr, I4, tol, Pf=I4 if name == "BPRE Pf=I" else None)
                for name, tr in trajs.items()}
    figures = {
        "Fig2.5_BPRE_states": plots.states({k: trajs[k] for k in ("BPRE Pf=I", "BPRE Pf=0")},
                                           "BPRE, tf = 15 s"),
        "Fig2.6_FPRE_states": plots.states({k: v for k, v in trajs.items() if k.startswith("FPRE")},
                                           "FPRE"),
    }
    dt = trajs["LQ"].dt
    t = _grid(PENDULUM_TF_S, dt)
    bpre_gaps = {f"Pf = {pn}, tf = {tf:g} s":
                 log_gap(riccati.bpre_closed_form(A, B, I4, 1.0, Pf, _grid(tf, dt), tf), P)
                 for pn, Pf in (("I", I4), ("0", 0 * I4)) for tf in (5.0, 10.0, 15.0)}
    P0s = {"P0 = I": I4, "P0 = 0": 0 * I4, "P0 = P + I": P + I4}
    fpre_gaps = {k: log_gap(riccati.fpre_closed_form(A, B, I4, 1.0, P0, t), P) for k, P0 in P0s.items()}
    gap_ranges = {"BPRE": finite_range(*bpre_gaps.values()), "FPRE": finite_range(*fpre_gaps.values())}
    figures["Fig2.7a_BPRE_log_gap"] = plots.series(t, bpre_gaps, "BPRE", "ln ||P(t) - P||")
    figures["Fig2.7b_FPRE_log_gap"] = plots.series(t, fpre_gaps, "FPRE", "ln ||P(t) - P||")

    pareto = pendulum_pareto(known={1.0: trajs})
    for pf in ("I", "0"):
        curves = {k: (np.array(v["Jc"])[v["completed"]], np.array(v[f"Js_Pf={pf}"])[v["completed"]])
                  for k, v in pareto.items() if not (k.startswith("BPRE") and k != f"BPRE Pf={pf}")}
        figures[f"Fig2.8{'a' if pf == 'I' else 'b'}_pareto_Pf={pf}"] = plots.pareto(
            curves, f"Pareto curves, Pf = {pf} in Js, R2 in [0.1, 10]")

    steps_10s = round(10.0 / dt) + 1
    V, Vdot, rising = {}, {}, {}
    for label, P0 in P0s.items():
        name = "FPRE " + label.replace(" ", "")
        tr = trajs[name]
        v, vd = lyapunov(tr, A, B, I4, 1.0, P0)
        V[name], Vdot[name] = v[:steps_10s], vd[:steps_10s]
        rising[name] = intervals(tr.t[:steps_10s], vd[:steps_10s] > 0)
    figures["Fig2.9a_V"] = plots.series(t, V, "Lyapunov candidate, FPRE", "V(t, x)")
    figures["Fig2.9b_Vdot"] = plots.series(t, Vdot, "Its derivative, FPRE", "dV/dt")
    return ExampleOutput(
        variants=variants, figures=figures, trajectories=trajs,
        notes=[f"R1 = I, R2 = 1, tf = 15 s, control step {dt:g} s (chosen: the thesis gives "
               "none); the Pareto sweep halves the step where an FPRE variant starts with a "
               "fast closed-loop pole",
               f"'converged' means ||x(15 s)|| < {REGULATION_FRACTION:g} ||x0||; Js of BPRE Pf=I includes "
               "x_f^T x_f, the others have no final weight",
               "BPRE and LQ agree to about six digits in Js and Jc: P(t) leaves P only near tf"],
        extra={"P_are": P, "P_are_printed_2_93": lti.THESIS_P["2.92"], "pareto": pareto,
               "pareto_claims": pareto_claims(pareto), "Vdot_positive_intervals_s": rising,
               "ln_gap_range": gap_ranges})


# ---- Example 2.6: transients of BPRE and FPRE on an unstable plant -----------------------

def transient_runs(dt: float = DT_S) -> dict[str, dict]:
    """Plant (2.96), x0 = [3, 2]: BPRE Pf = 0 with tf = 3 and 10 s, FPRE P0 = 0 over 10 s."""
    R1, R2 = np.eye(2), np.eye(1)
    model = lti.plant("2.96")
    A, B = _matrices(model)
    P = riccati.care(A, B, R1, R2)
    Z = np.zeros((2, 2))
    out = {}
    for name, tf in (("BPRE tf=3", 3.0), ("BPRE tf=10", 10.0), ("FPRE P0=0", 10.0)):
        t = _grid(tf, dt)
        if name.startswith("BPRE"):
            Ps, law = riccati.bpre_closed_form(A, B, R1, R2, Z, t, tf), bpre_law(model, R1, R2, Z, tf, dt)
        else:
            Ps, law = riccati.fpre_closed_form(A, B, R1, R2, Z, t), RiccatiLaw("fpre", R1, R2, dt=dt, P0=Z)
        alpha = spectral_abscissa(A, B, R2, Ps)
        out[name] = {"t": t, "traj": run(model, law, lti.X0["2.96"], tf, dt),
                     "log_gap": log_gap(Ps, P), "spectral_abscissa": alpha,
                     "unstable_intervals_s": intervals(t, alpha > 0)}
    return out


def fpre_transient_peak(R2: float, horizon_s: float = 10.0) -> float:
    """max_t max_i |x_i(t)| of plant (2.96) under continuous FPRE from P0 = 0, x0 = [3, 2].

    The coupled system xdot = (A - S P) x, Pdot = (2.46) integrated by DOP853 at
    rtol 1e-10, independently of the sampled loop: its solution is unique (the
    right-hand side is smooth), so this is the transient the printed data imply.
    """
    A, B = _matrices(lti.plant("2.96"))
    S = B @ B.T / R2

    def f(t, z):
        x, P = z[:2], z[2:].reshape(2, 2)
        return np.concatenate([(A - S @ P) @ x, riccati.riccati_rhs(P, A, S, np.eye(2)).ravel()])

    sol = solve_ivp(f, (0.0, horizon_s), np.concatenate([lti.X0["2.96"], np.zeros(4)]),
                    method="DOP853", rtol=1e-10, atol=1e-10, max_step=0.01)
    return float(np.max(np.abs(sol.y[:2])))


#: Input weights at which the FPRE transient of Example 2.6 is recomputed: the printed 1, and
#: 10, at which it reaches the scale of Fig. 2.11 (a).
TRANSIENT_R2 = (1.0, 10.0)


@example("2.6", "Unstable plant: BPRE with Pf = 0 and FPRE with P0 = 0, closed-loop transients")
def example_2_6() -> ExampleOutput:
    runs = transient_runs()
    x0 = lti.X0["2.96"]
    variants, figures = {}, {}
    for name, res in runs.items():
        tr = res["traj"]
        variants[name] = regulation_variant(
            tr, np.eye(2), REGULATION_FRACTION * np.linalg.norm(x0),
            unstable_intervals_s=res["unstable_intervals_s"],
            peak_state=float(np.max(np.abs(tr.x))),
            ln_gap_range=finite_range(res["log_gap"]),
            spectral_abscissa_range=finite_range(res["spectral_abscissa"]))
        tag = name.replace(" ", "_").replace("=", "")
        figures[f"{tag}_states"] = plots.states({name: tr}, f"{name}: state trajectories")
        figures[f"{tag}_log_gap"] = plots.series(res["t"], {name: res["log_gap"]}, name,
                                                 "ln ||P(t) - P||")
        figures[f"{tag}_spectral_abscissa"] = plots.series(
            res["t"], {name: res["spectral_abscissa"]}, name, "spectral abscissa of A_cl(t)")
    return ExampleOutput(
        variants=variants, figures=figures, trajectories={k: v["traj"] for k, v in runs.items()},
        notes=[f"R1 = I, R2 = 1, x0 = [3, 2], control step {DT_S:g} s (chosen); 'converged' "
               f"means ||x(t_end)|| < {REGULATION_FRACTION:g} ||x0|| (t_end = tf for BPRE)",
               "the thesis reports A_cl unstable on [1.4, 3] s (BPRE tf = 3), stable on [0, 8] s "
               "(BPRE tf = 10) and unstable on [0, 2] s (FPRE): see unstable_intervals_s",
               "fpre_peak_by_R2: the FPRE transient's peak |x_i| from an adaptive integration "
               "of the coupled (x, P) equations, for the printed R2 = 1 and for R2 = 10"],
        extra={"fpre_peak_by_R2": {f"{r:g}": fpre_transient_peak(r) for r in TRANSIENT_R2}})


# ---- the thesis's claims ------------------------------------------------------------------

T2 = "tests/examples/test_ch2.py::"






def _spans(intervals_s) -> str:
    return ", ".join(map(span, intervals_s)) or "nowhere"


claim("2.1a", "2.1", "Fig. 2.1, Theorem 1",
      "for each fixed t, the BPRE P(t) converges to P as tf grows, for the stable plant (2.30) "
      "and the unstable (2.31)",
      lambda s: "; ".join(f"({eq}) ||P(0) - P|| / ||P|| at tf = 5, 10, 15 s: " + ", ".join(
          number(s["variants"][f"{eq} tf={tf}"]["P_gap_at_t0"]) for tf in (5, 10, 15))
          for eq in ("2.30", "2.31")),
      test=T2 + "test_example_2_1_theorem_1_gap_shrinks_as_tf_grows")
claim("2.1b", "2.1", "Fig. 2.1 (a), (b)",
      "ln||P(t) - P|| over tf = 5, 10, 15 s spans the axes [-30, 10] for (2.30) and [-40, 10] "
      "for (2.31) (ticks every 10)",
      lambda s: f"(2.30) {span(s['ln_gap_range']['2.30'])}, (2.31) {span(s['ln_gap_range']['2.31'])}",
      test=T2 + "test_examples_2_1_and_2_3_ln_gap_fills_the_thesis_axes")
claim("2.3a", "2.3", "Fig. 2.3, Theorem 2",
      "the FPRE P(t) from P0 = 5 I converges to P as t grows, for (2.30) and (2.31)",
      lambda s: "; ".join(f"({eq}) ||P(10 s) - P|| / ||P|| = {number(s['variants'][eq]['P_gap_at_end'])}, "
                          f"integrated law against (2.48): {number(s['variants'][eq]['law_vs_closed_form'])}"
                          for eq in ("2.30", "2.31")),
      test=T2 + "test_example_2_3_fpre_law_follows_the_closed_form_and_converges")
claim("2.3b", "2.3", "p. 28 (Example 2.3)",
      "on [0, 10] s the FPRE solution is the mirror image of the BPRE solution with tf = 10 s",
      lambda s: "max ||P_FPRE(t) - P_BPRE(10 - t)|| / ||P||: " + ", ".join(
          f"({eq}) {number(v)}" for eq, v in s["mirror_of_bpre"].items()),
      test=T2 + "test_closed_forms_2_20_and_2_48_match_integration_and_each_other")
claim("2.3c", "2.3", "Fig. 2.3 (a), (b)",
      "ln||P(t) - P|| spans the axes [-15, 5] for (2.30) (ticks every 5) and [-40, 10] for (2.31)",
      lambda s: f"(2.30) {span(s['ln_gap_range']['2.30'])}, (2.31) {span(s['ln_gap_range']['2.31'])}",
      test=T2 + "test_examples_2_1_and_2_3_ln_gap_fills_the_thesis_axes")
def _proposition(v: dict, bound: str, condition: str) -> str:
    fails = v["violation_intervals_s"]
    return (f"lambda_min of {condition} = {number(v['condition_lambda_min'])}; P(t) < P: "
            f"{v['P_t_below_P']}; {bound} <= P(t) "
            + (f"fails on {_spans(fails)} s" if fails else "holds throughout"))


# Propositions 2 and 4, each with the bound that meets its condition and the one that does not.
for _ex, _fig, _bound, _cond, _holds, _fails, _interval in (
        ("2.2", "2.2", "Pf", "(2.35)", "(2.43)", "(2.44)", "[3.2, 5]"),
        ("2.4", "2.4", "P0", "(2.58)", "(2.65)", "(2.66)", "[0, 2.4]")):
    _test = T2 + ("test_example_2_2_proposition_2_as_the_thesis_states" if _ex == "2.2"
                  else "test_example_2_4_proposition_4_as_found")
    claim(f"{_ex}a", _ex, f"Fig. {_fig} (a)",
          f"{_bound} = {_holds} satisfies {_cond}, and {_bound} <= P(t) < P on [0, 5] s",
          lambda s, b=_bound, c=_cond, k=f"{_bound}={_holds}": _proposition(s["variants"][k], b, c),
          test=_test)
    claim(f"{_ex}b", _ex, f"Fig. {_fig} (b)",
          f"{_bound} = {_fails} violates {_cond}; P(t) < P on [0, 5] s, and {_bound} <= P(t) fails "
          f"on {_interval} s",
          lambda s, b=_bound, c=_cond, k=f"{_bound}={_fails}": _proposition(s["variants"][k], b, c),
          test=_test, **({} if _ex == "2.2" else dict(
              verdict="differs",
              why="the violation ends at 2.27 s, not 2.4 s: lambda_min(P(t) - P0) of the closed "
                  "form (2.48), confirmed by an adaptive integration of (2.46), changes sign "
                  "there, so P0 <= P(t) holds on (2.27, 2.4] s; the other statements hold "
                  "(docs/examples.md, 2.4)")))
def _relative(v: dict, x0) -> str:
    """||x(t_end)|| / ||x0|| of one variant."""
    return number(v["final_error"] / np.linalg.norm(x0))


def _pendulum_costs(s) -> str:
    v = s["variants"]
    return "Js / Jc: " + ", ".join(f"{k} {number(v[k]['Js'])} / {number(v[k]['Jc'])}"
                                   for k in ("FPRE P0=P+I", "FPRE P0=I", "FPRE P0=0"))


def _dominance(s) -> str:
    c = s["pareto_claims"]
    return "every point of P0 = I and P0 = 0 dominated by one of P0 = P + I: " + ", ".join(
        f"Pf={pf} {all(c[f'Pf={pf}: FPRE P0=P+I dominates FPRE P0={o}'] for o in ('I', '0'))}"
        for pf in ("I", "0"))


def _transient(v: dict, t_end: str) -> str:
    return (f"unstable on {_spans(v['unstable_intervals_s'])} s, ln gap {span(v['ln_gap_range'])}, "
            f"||x({t_end})|| / ||x0|| = {_relative(v, lti.X0['2.96'])}")


claim("2.5a", "2.5", "Figs. 2.5, 2.6",
      "LQ, BPRE (Pf = I, 0, tf = 15 s) and FPRE (P0 = I, 0, P + I) bring the pendulum upright",
      lambda s: "||x(15 s)|| / ||x0||: " + ", ".join(
          f"{k} {_relative(v, lti.X0['2.92'])}" for k, v in s["variants"].items()),
      test=T2 + "test_example_2_5_every_controller_regulates_and_P_plus_I_is_the_best_fpre")
claim("2.5b", "2.5", "p. 38",
      "FPRE with P0 = P + I gives a better response than P0 = I and P0 = 0",
      _pendulum_costs,
      test=T2 + "test_example_2_5_every_controller_regulates_and_P_plus_I_is_the_best_fpre")
claim("2.5c", "2.5", "(2.93)",
      "the ARE solution P of the pendulum is the printed (2.93)",
      lambda s: "largest entry difference from (2.93): " + number(np.max(np.abs(
          np.subtract(s["P_are"], s["P_are_printed_2_93"])))),
      test=T2 + "test_example_2_5_are_is_the_printed_2_93")
claim("2.5d", "2.5", "Fig. 2.7 (a), (b)",
      "ln||P(t) - P|| of BPRE and FPRE falls to the bottom of the axes, -30 (ticks every 10)",
      lambda s: f"BPRE {span(s['ln_gap_range']['BPRE'])}, FPRE {span(s['ln_gap_range']['FPRE'])}",
      test=T2 + "test_example_2_5_ln_gap_reaches_the_bottom_of_fig_2_7")
claim("2.5e", "2.5", "Fig. 2.8",
      "BPRE gives more efficient Pareto curves than FPRE (for Pf = I and Pf = 0 in Js)",
      lambda s: f"{len(s['pareto']['LQ']['R2'])} R2 values in [0.1, 10]; no FPRE point below "
                "BPRE's supporting lines: " + ", ".join(
          f"Pf={pf} {s['pareto_claims'][f'Pf={pf}: BPRE more efficient than every FPRE']}"
          for pf in ("I", "0")),
      test=T2 + "test_example_2_5_pareto_claims")
claim("2.5f", "2.5", "Fig. 2.8",
      "for FPRE, P0 = P + I gives a better Pareto curve than P0 = I and P0 = 0",
      _dominance, test=T2 + "test_example_2_5_pareto_claims")
claim("2.5g", "2.5", "Fig. 2.9 (b)",
      "dV/dt of the Lyapunov candidate (2.76) is positive in an initial interval: FPRE does not "
      "guarantee Lyapunov stability",
      lambda s: "dV/dt > 0 on: " + ", ".join(
          f"{k} {_spans(v[:1])} s" for k, v in s["Vdot_positive_intervals_s"].items()),
      test=T2 + "test_example_2_5_lyapunov_derivative_formula_and_its_initial_sign")
claim("2.6a", "2.6", "Fig. 2.10 (a), (e)",
      "BPRE, Pf = 0, tf = 3 s: A_cl is unstable on [1.4, 3] s and the state diverges at tf",
      lambda s: _transient(s["variants"]["BPRE tf=3"], "3 s"),
      test=T2 + "test_example_2_6_bpre_tf_3_diverges_at_tf_and_fpre_recovers")
claim("2.6b", "2.6", "Fig. 2.10 (b), (d), (f)",
      "BPRE, tf = 10 s: A_cl is stable on [0, 8] s, the state goes to the origin and P(t) is "
      "close to P (ln gap down to the axis's -30); for tf = 3 s P(t) stays far from P (axis "
      "[-2, 6])",
      lambda s: f"tf = 10 s: {_transient(s['variants']['BPRE tf=10'], '10 s')}; tf = 3 s: ln gap "
                f"{span(s['variants']['BPRE tf=3']['ln_gap_range'])}",
      test=T2 + "test_example_2_6_bpre_tf_3_diverges_at_tf_and_fpre_recovers")
claim("2.6c", "2.6", "Fig. 2.11 (b), (c)",
      "FPRE, P0 = 0: A_cl is unstable on [0, 2] s, then P(t) approaches P and the state decays",
      lambda s: _transient(s["variants"]["FPRE P0=0"], "10 s"),
      test=T2 + "test_example_2_6_bpre_tf_3_diverges_at_tf_and_fpre_recovers")
claim("2.6d", "2.6", "Fig. 2.11 (a)",
      "the FPRE state has a large transient, drawn on an axis of +-300",
      lambda s: f"peak |x_i| {number(s['variants']['FPRE P0=0']['peak_state'])} (sampled loop), "
                f"{number(s['fpre_peak_by_R2']['1'])} (adaptive integration); with R2 = 10: "
                f"{number(s['fpre_peak_by_R2']['10'])}",
      verdict="differs",
      why="with the printed R1 = I, R2 = 1, x0 = [3, 2] the coupled (x, P) equations have one "
          "solution, and two independent integrations of it (the sampled loop, DOP853) peak at "
          "|x_i| = 16-17; a peak on the scale of +-300 (251) needs R2 = 10, which would move "
          "Fig. 2.10's instability onset for tf = 3 s from 1.4 s to 0.8 s (docs/examples.md, 2.6)",
      test=T2 + "test_example_2_6_fpre_transient_matches_an_adaptive_integration")
