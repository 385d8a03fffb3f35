#!/usr/bin/env python3
"""Issue 5's speed targets, measured side by side on this machine.

    python benchmarks/speed.py [--repeats 3] [--quick] [--profile]

1. JSBSim alone: the trimmed UAV stepped with the reads and writes a controller
   needs (state(), apply(trim controls), step()) for the steps of 100 s.
2. fly() marginal time, a 120 s coordinated turn minus a 20 s one (start-up
   cancels), for SDRE with gains every step, SDRE at 2 Hz and FPRE; its ratio
   to (1).  Targets: <= 5x for SDRE (every step), <= 2x for FPRE.
3. The Riccati solver used in the loop (Newton-Kleinman from the previous
   step's P, riccati.care_from_guess, with riccati.care from scratch where it
   cannot vouch for its answer) and riccati.care alone, against
   scipy.linalg.solve_continuous_are, on the inner (6x6) and outer (4x4)
   problems of a 20 s flight with gains every step.  Targets: >= 10x faster,
   relative residual <= 1e-9.
4. --profile: cProfile of a 20 s SDRE flight (and an FPRE one), top 15 functions by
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

# scipy's baseline single-threaded, as flightfaux itself runs: with one OpenBLAS thread per
# core, solve_continuous_are on these tiny problems is 7-17x slower on a busy machine.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import jsbsim  # noqa: E402  (after the thread setting, which numpy reads on import)
import numpy as np  # noqa: E402
import scipy  # noqa: E402
import scipy.linalg as sla  # noqa: E402

from flightfaux import kernels, riccati, scenarios  # noqa: E402
from flightfaux.autopilot import dual_loop  # noqa: E402
from flightfaux.plants.jsbsim import JSBSimAircraft  # noqa: E402
from flightfaux.apps.flight import CONTROL_HZ, fly  # noqa: E402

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


def trim_only(self, k, t, x_in, x_out, r_out, u_out_ref, u_in_ref, *_):
    """An autopilot that costs nothing: the steady-turn controls, open loop."""
    return u_in_ref, np.concatenate([[x_in[0]], u_out_ref]), False


def marginal_s(kind: str, hz: float, long_s: float, autopilot=None) -> float:
    call = dual_loop.DualLoopAutopilot.__call__
    if autopilot is not None:
        dual_loop.DualLoopAutopilot.__call__ = autopilot
    try:
        return fly_s(scenario(kind, hz, long_s)) - fly_s(scenario(kind, hz, SHORT_S))
    finally:
        dual_loop.DualLoopAutopilot.__call__ = call


FLOOR = "fly() loop alone (open-loop trim controls, no autopilot work)"


def measure_loop(repeats: int, long_s: float) -> None:
    steps = int(round((long_s - SHORT_S) * CONTROL_HZ))
    jsb: list[float] = []
    marginal = {label: [] for label, *_ in CASES}
    marginal[FLOOR] = []
    for _, kind, hz, _ in CASES:  # compile or load the kernels before anything is timed
        fly_s(scenario(kind, hz, SHORT_S))
    for i in range(repeats):  # interleaved: every quantity once per pass
        jsb.append(jsbsim_alone_s(steps))
        marginal[FLOOR].append(marginal_s("sdre", CONTROL_HZ, long_s, trim_only))
        for label, kind, hz, _ in CASES:
            marginal[label].append(marginal_s(kind, hz, long_s))
        print(f"  pass {i + 1}/{repeats}: JSBSim {jsb[-1]:.2f} s, "
              + ", ".join(f"{k} {v[-1]:.2f} s" for k, v in marginal.items()), flush=True)
    base = statistics.median(jsb)
    print(f"\n### Flight loop: {steps} steps ({long_s:g} s - {SHORT_S:g} s flights), "
          f"median of {repeats}\n")
    print("| run | wall s (median) | per step us | ratio to JSBSim alone | target | verdict |")
    print("|---|---|---|---|---|---|")
    print(f"| JSBSim alone (state + apply + step) | {base:.2f} | {1e6 * base / steps:.0f} | 1.00 "
          f"| | |")
    for label, kind, hz, target in ((FLOOR, "", 0.0, None), *CASES):
        m = statistics.median(marginal[label])
        ratio = m / base
        verdict = ("" if target is None else
                   f"{'PASS' if ratio <= target else 'FAIL'} ({ratio / target:.1f}x the target)")
        print(f"| fly() marginal, {label} | {m:.2f} | {1e6 * m / steps:.0f} | {ratio:.2f} "
              f"| {'' if target is None else f'<= {target:g}x'} | {verdict} |")


def recorded_problems(duration_s: float):
    """The (A, B, R1, R2) of every SDRE solve of a flight with gains every step, per loop size.

    The autopilot's compiled step is switched off so that each solve passes through
    ``kernels.sdre_tracking_step`` from Python, where it is recorded; consecutive
    problems are one control step (1/120 s) apart, as the loop meets them.
    """
    seen: list[tuple] = []
    step = kernels.sdre_tracking_step
    init = dual_loop.DualLoopAutopilot.__init__

    def recording(A, B, D1, W, R1, R2inv, *rest):
        seen.append(tuple(np.array(M, dtype=float) for M in (A, B, R1, np.linalg.inv(R2inv))))
        return step(A, B, D1, W, R1, R2inv, *rest)

    def uncompiled(self, *args, **kwargs):
        init(self, *args, **kwargs)
        self._compiled = False

    kernels.sdre_tracking_step = recording  # Tracking looks it up on the module at every call
    dual_loop.DualLoopAutopilot.__init__ = uncompiled
    try:
        fly_s(scenario("sdre", CONTROL_HZ, duration_s))
    finally:
        kernels.sdre_tracking_step = step
        dual_loop.DualLoopAutopilot.__init__ = init
    return {n: [p for p in seen if p[0].shape[0] == n] for n in (6, 4)}


def in_loop_solutions(probs):
    """What the loop computes: problem k by Newton from problem k-1's P (riccati.care for the
    first, and wherever Newton cannot vouch for its answer).  Returns (Ps, cold solves)."""
    P = riccati.care(*probs[0])
    Ps, cold = [P], 1
    for A, B, R1, R2 in probs[1:]:
        P_new = riccati.care_from_guess(A, B, R1, np.linalg.inv(R2), P)
        if P_new is None:
            P_new, cold = riccati.care(A, B, R1, R2), cold + 1
        Ps.append(P := P_new)
    return Ps, cold


def timed_us(fn, count: int) -> float:
    t0 = time.perf_counter()
    fn()
    return 1e6 * (time.perf_counter() - t0) / count


def measure_riccati(problems: dict, passes: int) -> None:
    print(f"\n### Riccati solvers on the problems of a {SHORT_S:g} s SDRE flight with gains every "
          f"step, median of {passes} interleaved passes\n")
    print("| problem | count | scipy us | care() us (from scratch) | in-loop solver us "
          "(Newton from the last P) | cold solves in the loop | speed-up in the loop "
          "| speed-up from scratch | max rel. residual in the loop / care / scipy | verdict |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n, probs in problems.items():
        in_loop_solutions(probs[:3])  # compile or load the kernels first
        t_scipy, t_care, t_loop = [], [], []
        for _ in range(passes):  # interleaved
            t_scipy.append(timed_us(lambda: [sla.solve_continuous_are(*p) for p in probs],
                                    len(probs)))
            t_care.append(timed_us(lambda: [riccati.care(*p) for p in probs], len(probs)))
            t_loop.append(timed_us(lambda: in_loop_solutions(probs), len(probs)))
        s, c, lo = (statistics.median(t) for t in (t_scipy, t_care, t_loop))
        Ps, cold = in_loop_solutions(probs)
        res_l = max(riccati.care_residual(P, *p) for P, p in zip(Ps, probs))
        res_c = max(riccati.care_residual(riccati.care(*p), *p) for p in probs)
        res_s = max(riccati.care_residual(sla.solve_continuous_are(*p), *p) for p in probs)
        ok = s / lo >= CARE_SPEEDUP_TARGET and res_l <= CARE_RESIDUAL_TARGET
        print(f"| {'inner' if n == 6 else 'outer'} {n}x{n} | {len(probs)} | {s:.0f} | {c:.0f} "
              f"| {lo:.1f} | {cold} | {s / lo:.0f}x | {s / c:.1f}x "
              f"| {res_l:.1e} / {res_c:.1e} / {res_s:.1e} | {'PASS' if ok else 'FAIL'} |")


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
    watch = {"DualLoopAutopilot.__call__ (both loops)": ("dual_loop.py", "__call__"),
             "  of which the compiled SDRE step": ("dual_loop.py", "_sdre_step"),
             "  of which the compiled FPRE step": ("dual_loop.py", "_fpre_step"),
             "  of which Tracking.__call__ (first step)": ("tracking.py", "__call__"),
             "JSBSimAircraft.step": ("jsbsim_plant.py", "step"),
             "JSBSimAircraft.state": ("jsbsim_plant.py", "state"),
             "JSBSimAircraft.apply": ("jsbsim_plant.py", "apply"),
             "flight._departure": ("flight.py", "_departure"),
             "flight._Metrics.add": ("flight.py", "add"),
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
    problems = recorded_problems(SHORT_S)  # 2400 problems per loop, half of them in the turn
    if args.quick:
        problems = {n: p[:240] for n, p in problems.items()}
    measure_riccati(problems, 1 if args.quick else 2 * repeats + 1)
    if args.profile:
        for kind in ("sdre", "fpre"):
            profile(kind, SHORT_S)


if __name__ == "__main__":
    main()
