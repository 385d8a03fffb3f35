#!/usr/bin/env python3
"""Wall time of the Example 6.10 sweep on a small and a large grid, and their ratio.

    python benchmarks/sweep_scaling.py [--small 5] [--large 41] [--steps 1000] [--workers N]
                                       [--executor local|dask]

Issue 5 asks the 41 x 41 grid to cost at most 4x the 5 x 5 one.  Every point is one
task of its own here, so the ratio is the ratio of point counts (67 for 41 vs 5) less
whatever fixed start-up cost (process pool, Dask cluster) the small grid pays too.
"""

from __future__ import annotations

import argparse
import tempfile
import time

from flightfaux import sweeps


def timed(grid: int, args) -> float:
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        sweeps.run_sweep("6.10", grid=grid, steps=args.steps, workers=args.workers,
                         executor=args.executor, out_dir=out)
        return time.perf_counter() - t0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--small", type=int, default=5)
    p.add_argument("--large", type=int, default=41)
    p.add_argument("--steps", type=int, default=None, help="horizon (default Example 6.10's)")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--executor", choices=sweeps.EXECUTORS, default="local")
    args = p.parse_args()
    small, large = timed(args.small, args), timed(args.large, args)
    print("| grid | points | wall s | s per point |\n|---|---|---|---|")
    for n, wall in ((args.small, small), (args.large, large)):
        print(f"| {n} x {n} | {n * n} | {wall:.1f} | {wall / (n * n):.3f} |")
    print(f"ratio {large / small:.1f} (target <= 4; point-count ratio "
          f"{args.large ** 2 / args.small ** 2:.1f})")


if __name__ == "__main__":
    main()
