#!/usr/bin/env python3
"""Issue 5's speed targets, measured side by side on this machine.

    python benchmarks/speed.py [--repeats 3] [--quick] [--profile]

1. JSBSim alone: the trimmed UAV stepped with the reads and writes a controller
   needs (state(), apply(trim controls), step()) for the steps of 100 s.
2. fly() marginal time, a 120 s coordinated turn minus a 20 s one (start-up
   cancels), for SDRE with gains every step, SDRE at 2 Hz and FPRE; its ratio
   to (1).  Targets: <= 5x for SDRE (every step), <= 2x for FPRE.
3. flightfaux.riccati.care against scipy.linalg.solve_continuous_are on the
   inner (6x6) and outer (4x4) problems met along a real flight.  Targets:
   >= 10x faster, relative residual <= 1e-9.
4. Candidate fixes timed in isolation on the same problems (a Newton-Kleinman
   step warm-started from the previous P; the pieces of one care() call).
5. --profile: cProfile of a 20 s SDRE flight (and an FPRE one), top 15 functions by
   cumulative and by total time.

Runs are interleaved (A B A B ...) and medians reported, because the machine is
shared and noisy.  --quick flies 40 s - 20 s with one repeat, for a smoke test.
"""

from __future__ import annotations

import argparse
import cProfile
import datetime
import io
import os
import platform
import pstats
import statistics
import time
from dataclasses import replace

import jsbsim
import numpy as np
import scipy
import scipy.linalg as sla

from flightfaux import riccati, scenarios
from flightfaux.aircraft.jsbsim_plant import JSBSimAircraft
from flightfaux.flight import CONTROL_HZ, fly

SCENARIO = "coordinated-turn"
SHORT_S = 20.0       # the shortest flight the scenario allows (the turn starts at 10 s)
SDRE_TARGET = 5.0    # marginal fly() time / JSBSim alone
FPRE_TARGET = 2.0
CARE_SPEEDUP_TARGET = 10.0
CARE_RESIDUAL_TARGET = 1e-9
# (label, controller, gain_update_hz, target ratio or None)
CASES = (("SDRE, gains every step", "sdre", CONTROL_HZ, SDRE_TARGET),
         ("SDRE, gains at 2 Hz", "sdre", 2.0, None),
         ("FPRE", "fpre", CONTROL_HZ, FPRE_TARGET))


def scenario(kind: str, gain_update_hz: float, duration_s: float):
    s = scenarios.load(SCENARIO).with_overrides(controller=kind, duration_s=duration_s)
    s = replace(s, controller=replace(s.controller, gain_update_hz=gain_update_hz))
    scenarios.validate(s)
    return s


def jsbsim_alone_s(steps: int) -> float:
    """Wall time of ``steps`` controller-shaped JSBSim steps after trim (set-up not timed)."""
    f = scenarios.load(SCENARIO).flight
    ac = JSBSimAircraft(1.0 / CONTROL_HZ, altitude_m=f.altitude_m, airspeed_mps=f.airspeed_mps,
                        heading_deg=f.heading_deg, latitude_deg=f.latitude_deg,
                        longitude_deg=f.longitude_deg)
    u_trim = ac.trim().controls
    t0 = time.perf_counter()
    for _ in range(steps):
        ac.state()
        ac.apply(*u_trim)
        ac.step()
    return time.perf_counter() - t0


def fly_s(s) -> float:
    """Wall time of one whole fly() call (start-up included; it cancels in the difference)."""
    t0 = time.perf_counter()
    summary = fly(s)
    wall = time.perf_counter() - t0
    if not summary["completed"]:
        raise SystemExit(f"{s.name} ({s.controller.kind}) did not complete: {summary['failure']}; "
                         "a timing of a failed flight means nothing")
    return wall


def measure_loop(repeats: int, long_s: float) -> None:
    steps = int(round((long_s - SHORT_S) * CONTROL_HZ))
    jsb: list[float] = []
    marginal = {label: [] for label, *_ in CASES}
    for i in range(repeats):  # interleaved: every quantity once per pass
        jsb.append(jsbsim_alone_s(steps))
        for label, kind, hz, _ in CASES:
            long_wall = fly_s(scenario(kind, hz, long_s))
            short_wall = fly_s(scenario(kind, hz, SHORT_S))
            marginal[label].append(long_wall - short_wall)
        print(f"  pass {i + 1}/{repeats}: JSBSim {jsb[-1]:.2f} s, "
              + ", ".join(f"{k} {v[-1]:.2f} s" for k, v in marginal.items()), flush=True)
    base = statistics.median(jsb)
    print(f"\n### Flight loop: {steps} steps ({long_s:g} s - {SHORT_S:g} s flights), "
          f"median of {repeats}\n")
    print("| run | wall s (median) | per step us | ratio to JSBSim alone | target | verdict |")
    print("|---|---|---|---|---|---|")
    print(f"| JSBSim alone (state + apply + step) | {base:.2f} | {1e6 * base / steps:.0f} | 1.00 "
          f"| | |")
    for label, kind, hz, target in CASES:
        m = statistics.median(marginal[label])
        ratio = m / base
        verdict = ("" if target is None else
                   f"{'PASS' if ratio <= target else 'FAIL'} ({ratio / target:.1f}x the target)")
        print(f"| fly() marginal, {label} | {m:.2f} | {1e6 * m / steps:.0f} | {ratio:.2f} "
              f"| {'' if target is None else f'<= {target:g}x'} | {verdict} |")


def recorded_problems(duration_s: float, gain_update_hz: float):
    """The (A, B, R1, R2) every care() call of an SDRE flight received, split by size."""
    seen: list[tuple] = []
    care = riccati.care

    def recording(A, B, R1, R2):
        seen.append(tuple(np.array(M, dtype=float) for M in (A, B, R1, R2)))
        return care(A, B, R1, R2)

    riccati.care = recording  # gains.RiccatiLaw looks riccati.care up at every call
    try:
        fly_s(scenario("sdre", gain_update_hz, duration_s))
    finally:
        riccati.care = care
    return {n: [p for p in seen if p[0].shape[0] == n] for n in (6, 4)}


def per_solve_us(solve, problems, passes: int) -> float:
    times = []
    for _ in range(passes):
        t0 = time.perf_counter()
        for A, B, R1, R2 in problems:
            solve(A, B, R1, R2)
        times.append(time.perf_counter() - t0)
    return 1e6 * statistics.median(times) / len(problems)


def newton_kleinman_step(P, A, B, R1, R2):
    """One Newton-Kleinman step from P: solve (A - S P)^T X + X (A - S P) = -(R1 + P S P).

    The Lyapunov equation is solved as its n^2 x n^2 Kronecker system, which for
    n <= 6 is one small dense solve (no Schur form).
    """
    n = A.shape[0]
    S = B @ np.linalg.solve(R2, B.T)
    Ac = A - S @ P
    I = np.eye(n)
    L = np.kron(I, Ac.T) + np.kron(Ac.T, I)
    X = np.linalg.solve(L, -(R1 + P @ S @ P).reshape(-1)).reshape(n, n)
    return 0.5 * (X + X.T)


def scipy_fallbacks(probs) -> int:
    """How many of ``probs`` care() hands to scipy (its fast path could not vouch for P)."""
    calls = 0
    solve = sla.solve_continuous_are

    def counting(*args):
        nonlocal calls
        calls += 1
        return solve(*args)

    sla.solve_continuous_are = counting  # riccati looks it up on the scipy.linalg module
    try:
        for p in probs:
            riccati.care(*p)
    finally:
        sla.solve_continuous_are = solve
    return calls


def measure_riccati(problems: dict, passes: int) -> None:
    print(f"\n### Riccati solver, problems recorded along an SDRE flight, median of {passes} "
          "interleaved passes\n")
    print("| problem | count | scipy fallbacks | care us | scipy us | speed-up | "
          "max rel. residual care | max rel. residual scipy | verdict |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n, probs in problems.items():
        care_t, scipy_t = [], []
        for _ in range(passes):  # interleave the two solvers
            care_t.append(per_solve_us(riccati.care, probs, 1))
            scipy_t.append(per_solve_us(sla.solve_continuous_are, probs, 1))
        c, s = statistics.median(care_t), statistics.median(scipy_t)
        res_c = max(riccati.care_residual(riccati.care(*p), *p) for p in probs)
        res_s = max(riccati.care_residual(sla.solve_continuous_are(*p), *p) for p in probs)
        ok = s / c >= CARE_SPEEDUP_TARGET and res_c <= CARE_RESIDUAL_TARGET
        print(f"| {'inner' if n == 6 else 'outer'} {n}x{n} | {len(probs)} | {scipy_fallbacks(probs)} "
              f"| {c:.0f} | {s:.0f} "
              f"| {s / c:.1f}x | {res_c:.1e} | {res_s:.1e} | {'PASS' if ok else 'FAIL'} "
              f"(speed-up {s / c / CARE_SPEEDUP_TARGET:.2f} of the 10x target) |")


def care_bare(A, B, R1, R2):
    """The Hamiltonian eigenvector solution with no checks: the floor of care()'s fast path in numpy.

    Same mathematics as riccati._care_hamiltonian (stable eigenvectors [X1; X2], P = X2 X1^-1),
    without shape checks, np.block, the residual check and the symmetrisation.
    """
    n = A.shape[0]
    H = np.empty((2 * n, 2 * n))
    H[:n, :n] = A
    H[:n, n:] = -(B @ np.linalg.solve(R2, B.T))
    H[n:, :n] = -R1
    H[n:, n:] = -A.T
    w, V = np.linalg.eig(H)
    stable = w.real < 0
    return np.linalg.solve(V[:n, stable].T, V[n:, stable].T).T.real


def measure_candidates(problems: dict, passes: int) -> None:
    """Costs of the pieces of care() and of a warm-started Newton-Kleinman step, per call."""
    print("\n### Candidate fixes timed in isolation (per call, us)\n")
    print("| problem | care() | bare eig path | its max residual | eig of the 2n Hamiltonian "
          "| care_residual | NK step from previous P | NK residual, 1 step | NK residual, 2 steps "
          "| FPRE step (RK4) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n, probs in problems.items():
        Ps = [riccati.care(*p) for p in probs]
        Hs = []
        for A, B, R1, R2 in probs:
            S = B @ np.linalg.solve(R2, B.T)
            Hs.append(np.block([[A, -S], [-R1, -A.T]]))
        # Warm start: problem k from the solution of problem k-1 (what the loop would keep).
        warm = list(zip(Ps[:-1], probs[1:]))

        def nk_all():
            for P, (A, B, R1, R2) in warm:
                newton_kleinman_step(P, A, B, R1, R2)

        def timed(fn, count):
            out = []
            for _ in range(passes):
                t0 = time.perf_counter()
                fn()
                out.append(time.perf_counter() - t0)
            return 1e6 * statistics.median(out) / count

        t_care = per_solve_us(riccati.care, probs, passes)
        t_bare = per_solve_us(care_bare, probs, passes)
        res_bare = max(riccati.care_residual(care_bare(*p), *p) for p in probs)
        Ss = [B @ np.linalg.solve(R2, B.T) for _, B, _, R2 in probs]
        t_fpre = timed(lambda: [riccati.fpre_continuous_step(P, A, S, R1, 1.0 / CONTROL_HZ)
                                for P, S, (A, _, R1, _) in zip(Ps, Ss, probs)], len(probs))
        t_eig = timed(lambda: [np.linalg.eig(H) for H in Hs], len(Hs))
        t_res = timed(lambda: [riccati.care_residual(P, *p) for P, p in zip(Ps, probs)], len(Ps))
        t_nk = timed(nk_all, len(warm))
        res1 = res2 = 0.0
        for P, p in warm:
            X1 = newton_kleinman_step(P, *p)
            X2 = newton_kleinman_step(X1, *p)
            res1 = max(res1, riccati.care_residual(X1, *p))
            res2 = max(res2, riccati.care_residual(X2, *p))
        print(f"| {'inner' if n == 6 else 'outer'} {n}x{n} | {t_care:.0f} | {t_bare:.0f} "
              f"| {res_bare:.1e} | {t_eig:.0f} | {t_res:.0f} | {t_nk:.0f} | {res1:.1e} "
              f"| {res2:.1e} | {t_fpre:.0f} |")


def profile(kind: str, duration_s: float) -> None:
    s = scenario(kind, CONTROL_HZ, duration_s)
    prof = cProfile.Profile()
    prof.enable()
    fly(s)
    prof.disable()
    steps = int(round(duration_s * CONTROL_HZ))
    stats = pstats.Stats(prof)
    total = stats.total_tt
    print(f"\n### Profile: one {duration_s:g} s {kind.upper()} flight, every step ({steps} steps), "
          f"{total:.2f} s under cProfile\n")
    # Share of the profiled time inside a few functions (cumulative, so nested calls count).
    watch = {"riccati.care": ("riccati.py", "care"),
             "  of which care_residual": ("riccati.py", "care_residual"),
             "  of which _care_hamiltonian": ("riccati.py", "_care_hamiltonian"),
             "riccati.fpre_continuous_step": ("riccati.py", "fpre_continuous_step"),
             "Tracking.__call__ (both loops)": ("tracking.py", "__call__"),
             "sdc.inner_matrices": ("sdc.py", "inner_matrices"),
             "sdc.outer_B": ("sdc.py", "outer_B"),
             "JSBSimAircraft.step": ("jsbsim_plant.py", "step"),
             "JSBSimAircraft.state": ("jsbsim_plant.py", "state"),
             "flight._row (telemetry)": ("flight.py", "_row")}
    print("| function | cumulative s | share | us per step | calls |")
    print("|---|---|---|---|---|")
    for label, (file, name) in watch.items():
        cum, calls = 0.0, 0
        for (f, _, fn), (cc, nc, tt, ct, callers) in stats.stats.items():
            if f.endswith(file) and fn == name:
                cum += ct
                calls += nc
        print(f"| {label} | {cum:.2f} | {100 * cum / total:.0f} % | {1e6 * cum / steps:.0f} "
              f"| {calls} |")
    for key in ("cumulative", "tottime"):
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).strip_dirs().sort_stats(key).print_stats(15)
        text = buf.getvalue()
        print(f"\nTop 15 by {key}:\n```\n{text[text.index('ncalls'):].rstrip()}\n```")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3, help="interleaved passes (default 3)")
    ap.add_argument("--quick", action="store_true",
                    help="40 s - 20 s flights, one pass, fewer Riccati problems (smoke test)")
    ap.add_argument("--profile", action="store_true", help="also profile a 20 s SDRE and a 20 s FPRE flight")
    args = ap.parse_args()
    if args.repeats < 1:
        ap.error("--repeats must be at least 1")
    repeats = 1 if args.quick else args.repeats
    long_s = 40.0 if args.quick else 120.0
    print(f"machine: {platform.machine()}, {platform.processor() or 'cpu'}, nproc "
          f"{len(os.sched_getaffinity(0))}, python {platform.python_version()}, "
          f"numpy {np.__version__}, scipy {scipy.__version__}, jsbsim {jsbsim.__version__}, "
          f"{datetime.date.today().isoformat()}")
    # scipy's ordered-QZ solver slows down several-fold with OpenBLAS threads on a busy machine.
    print(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset (one per core)')}")
    print("(shared machine: wall times are noisy; compare the ratios, measured side by side)\n")
    measure_loop(repeats, long_s)
    # Gains at 10 Hz over 20 s: 200 problems per loop, half of them in the turn.
    problems = recorded_problems(SHORT_S, 2.0 if args.quick else 10.0)
    passes = 3 if args.quick else 5 * repeats
    measure_riccati(problems, passes)
    measure_candidates(problems, passes)
    if args.profile:
        for kind in ("sdre", "fpre"):
            profile(kind, SHORT_S)


if __name__ == "__main__":
    main()
