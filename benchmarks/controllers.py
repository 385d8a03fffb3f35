#!/usr/bin/env python3
"""The thesis's comparison: SDRE at its 2 Hz gain update, SDRE at every step, and FPRE.

    python benchmarks/controllers.py [--duration 120] [--seed 1]

Flies coordinated-turn and coordinated-turn-turbulent (same seed) with each and
prints a Markdown table of the metrics and the wall time (ratios against the
2 Hz SDRE run of the same scenario, flown side by side, since these machines
are noisy).
"""

from __future__ import annotations

import argparse
import platform

from flightfaux import scenarios
from flightfaux.apps.flight import fly

CASES = (("SDRE, gains at 2 Hz (thesis)", "sdre", 2.0), ("SDRE, gains every step", "sdre", 120.0),
         ("FPRE", "fpre", 120.0))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--duration", type=float, default=120.0)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {platform.processor() or 'cpu'}, "
          f"python {platform.python_version()}\n")
    print("| scenario | controller | max dh m | rms dh m | max beta deg | bank rms deg | radius m "
          "| sat % | wall s | wall / 2 Hz |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in ("coordinated-turn", "coordinated-turn-turbulent"):
        base = scenarios.load(name).with_overrides(duration_s=args.duration, seed=args.seed)
        wall_2hz = None
        for label, kind, hz in CASES:
            s = base.replace(controller={"kind": kind, "gain_update_hz": hz})
            r = fly(s)
            wall_2hz = wall_2hz or r["wall_time_s"]
            f = lambda v, spec=".2f": "n/a" if v is None else format(v, spec)  # noqa: E731
            print(f"| {name} | {label} | {f(r['altitude_error_max_m'])} | {f(r['altitude_error_rms_m'])} "
                  f"| {f(r['sideslip_max_deg'])} | {f(r['bank_error_rms_deg'])} "
                  f"| {f(r['turn_radius_m'], '.1f')} | {100 * r['saturation_fraction']:.1f} "
                  f"| {r['wall_time_s']:.1f} | {r['wall_time_s'] / wall_2hz:.2f} |"
                  + ("" if r["completed"] else f" ended: {r['failure']}"), flush=True)


if __name__ == "__main__":
    main()
