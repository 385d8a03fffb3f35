#!/usr/bin/env python3
"""Wall time of the Example 6.10 sweep on a small and a large grid, and their ratio.

    python benchmarks/sweep_scaling.py [--small 5] [--large 41] [--steps 1000] [--workers N]
                                       [--executor local|dask] [--repeat 3]

Issue 5 asks the 41 x 41 grid to cost at most 4x the 5 x 5 one.  The sweep runs its
points in batches (about two chunks per worker, each one simulation of stacked arrays),
so the cost grows with the points far more slowly than their count (67x for 41 vs 5):
a step of a batch costs the Python overhead of one run plus a little per point.  Also
printed: how many points of each grid converged (Example 6.10: all of them).

On a shared machine other jobs slow a run down by up to 2x, and not both grids alike:
the two grids are run --repeat times in turn and the fastest of each, the least
disturbed, is reported (with the slowest, to show the spread).
"""

from __future__ import annotations

import argparse
import tempfile
import time

from flightfaux.apps import sweeps


def timed(grid: int, args) -> tuple[float, int]:
    """(wall s, converged points) of the 6.10 sweep on a grid x grid grid."""
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        result = sweeps.run_sweep("6.10", grid=grid, steps=args.steps, workers=args.workers,
                                  executor=args.executor, out_dir=out)
        return time.perf_counter() - t0, result["summary"]["converged"]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--small", type=int, default=5)
    p.add_argument("--large", type=int, default=41)
    p.add_argument("--steps", type=int, default=None, help="horizon (default Example 6.10's)")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--executor", choices=sweeps.EXECUTORS, default="local")
    p.add_argument("--repeat", type=int, default=3, help="runs of each grid, in turn (default 3)")
    args = p.parse_args()
    runs = {args.small: [], args.large: []}
    for _ in range(args.repeat):
        for n, out in runs.items():
            out.append(timed(n, args))
    print("| grid | points | converged | fastest wall s | slowest wall s | s per point |\n"
          "|---|---|---|---|---|---|")
    for n, out in runs.items():
        walls = [wall for wall, _ in out]
        print(f"| {n} x {n} | {n * n} | {min(ok for _, ok in out)} | {min(walls):.1f} | "
              f"{max(walls):.1f} | {min(walls) / (n * n):.4f} |")
    small, large = (min(wall for wall, _ in out) for out in runs.values())
    print(f"ratio {large / small:.1f} (target <= 4; point-count ratio "
          f"{args.large ** 2 / args.small ** 2:.1f})")


if __name__ == "__main__":
    main()
