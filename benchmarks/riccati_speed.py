"""The Riccati solver the SDRE loop uses, against scipy, on the problems a flight meets.

    python benchmarks/riccati_speed.py [--passes 5] [--duration 20]

Flies coordinated-turn with SDRE gains every step and keeps every step's (A, B) of both
loops, one control step (1/120 s) apart, as the loop meets them: 6x6 inner and 4x4 outer
problems, half of them in the roll-in and the turn.  Each is then solved, interleaved and
timed over --passes passes (medians):

- by the loop's solver: Newton-Kleinman from the previous step's P with its Lyapunov
  certificate (``riccati.care_from_guess``), and ``riccati.care`` from scratch where Newton
  cannot vouch for its answer (the first step);
- by ``riccati.care`` from scratch, for every problem;
- by ``scipy.linalg.solve_continuous_are``.

with the largest relative residual (``riccati.care_residual``) of each.  Targets (issue 5):
the loop's solver >= 10x faster than scipy, residual <= 1e-9.  scipy runs on one BLAS thread
(OPENBLAS_NUM_THREADS=1 unless set), as flightfaux does: OpenBLAS's threads make these tiny
problems several times slower on a busy two-core machine, which would flatter the comparison.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import datetime  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import scipy  # noqa: E402
import scipy.linalg as sla  # noqa: E402

from flightfaux import riccati, scenarios  # noqa: E402
from flightfaux.apps.flight import fly_setup  # noqa: E402
from flightfaux.control.tracking import A_, B_, block  # noqa: E402
from flightfaux.plants.base import OK  # noqa: E402
from flightfaux.scenarios.build import build  # noqa: E402

SPEEDUP_TARGET = 10.0
RESIDUAL_TARGET = 1e-9


def recorded_problems(duration_s: float) -> dict[str, list[tuple]]:
    """(A, B, R1, R2) of each loop at every step of a flight with gains every step.

    The plant runs one step per block so that the loops' A and B blocks, which hold the
    step's matrices, can be read after each step the loop took.
    """
    setup = build(scenarios.load("coordinated-turn").replace(
        flight={"duration_s": duration_s}, controller={"kind": "sdre", "gain_update_hz": 120.0}))
    loops = {"inner 6x6": setup.policy.inner, "outer 4x4": setup.policy.outer}
    seen: dict[str, list[tuple]] = {name: [] for name in loops}
    run_block = setup.plant.run_block

    def one_at_a_time(step, parts, k0, k1):
        for k in range(k0, k1):
            k_next, status = run_block(step, parts, k, k + 1)
            if status != OK:
                return k_next, status
            for name, loop in loops.items():
                law = loop.law
                seen[name].append((block(loop.state, A_).copy(), block(loop.state, B_).copy(),
                                   law.R1, law.R2))
        return k1, OK

    setup.plant.run_block = one_at_a_time
    summary = fly_setup(setup, None)
    if not summary["completed"]:
        raise SystemExit(f"the flight did not complete: {summary['failure']}")
    return seen


def in_loop_solutions(problems) -> tuple[list[np.ndarray], int]:
    """What the loop computes: Newton from the previous P, ``care`` where Newton cannot vouch
    for its answer.  Returns the P's and the number of solves from scratch."""
    P = riccati.care(*problems[0])
    Ps, cold = [P], 1
    for A, B, R1, R2 in problems[1:]:
        P_new = riccati.care_from_guess(A, B, R1, np.linalg.inv(R2), P)
        if P_new is None:
            P_new, cold = riccati.care(A, B, R1, R2), cold + 1
        Ps.append(P := P_new)
    return Ps, cold


def per_problem_us(fn, count: int) -> float:
    t0 = time.perf_counter()
    fn()
    return 1e6 * (time.perf_counter() - t0) / count


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--passes", type=int, default=5, help="interleaved passes (default 5)")
    ap.add_argument("--duration", type=float, default=20.0, metavar="S",
                    help="the flight whose problems are solved, s (default 20: the turn starts at 10 s)")
    args = ap.parse_args()
    if args.passes < 1:
        ap.error("--passes must be at least 1")
    if not args.duration > 0:
        ap.error("--duration must be positive")
    print(f"machine: {platform.machine()}, nproc {len(os.sched_getaffinity(0))}, python "
          f"{platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
          f"{datetime.date.today().isoformat()}, load average {os.getloadavg()[0]:.2f}\n")
    print("| problem | count | scipy us | care() from scratch us | the loop's solver us | "
          "solves from scratch in the loop | speed-up of the loop's solver | max relative "
          "residual: loop / care / scipy | verdict |")
    print("|---|---|---|---|---|---|---|---|---|")
    failed = False
    for name, problems in recorded_problems(args.duration).items():
        in_loop_solutions(problems[:3])  # compile or load the kernels before timing
        t_scipy, t_care, t_loop = [], [], []
        n = len(problems)
        for _ in range(args.passes):
            t_scipy.append(per_problem_us(lambda: [sla.solve_continuous_are(*p) for p in problems], n))
            t_care.append(per_problem_us(lambda: [riccati.care(*p) for p in problems], n))
            t_loop.append(per_problem_us(lambda: in_loop_solutions(problems), n))
        s, c, lo = (statistics.median(t) for t in (t_scipy, t_care, t_loop))
        Ps, cold = in_loop_solutions(problems)
        res_loop = max(riccati.care_residual(P, *p) for P, p in zip(Ps, problems))
        res_care = max(riccati.care_residual(riccati.care(*p), *p) for p in problems)
        res_scipy = max(riccati.care_residual(sla.solve_continuous_are(*p), *p) for p in problems)
        ok = s / lo >= SPEEDUP_TARGET and res_loop <= RESIDUAL_TARGET
        failed |= not ok
        print(f"| {name} | {n} | {s:.0f} | {c:.0f} | {lo:.1f} | {cold} | {s / lo:.0f}x "
              f"| {res_loop:.1e} / {res_care:.1e} / {res_scipy:.1e} | {'PASS' if ok else 'FAIL'} |")
    raise SystemExit(1 if failed else 0)


if __name__ == "__main__":
    main()
