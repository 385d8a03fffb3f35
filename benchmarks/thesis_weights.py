#!/usr/bin/env python3
"""The thesis's weights (7.46)-(7.49), as printed and as weights = "thesis" reads them (1.5e3 on
p q r in R2,out), flown at control rates from 120 Hz to 20 kHz.

    python benchmarks/thesis_weights.py [--duration 120] [--rates 120 1000 6000 20000]

Flies both of the thesis's cases with SDRE (gains every step, and at the thesis's 2 Hz) and
FPRE at each rate (JSBSim steps at the same rate) and prints a Markdown table: how long each
flew, why it ended, and what a control step cost in wall time.  A continuous design is
realised by sampling when |lambda| dt is well below 1; the thesis's fastest pole is 4.5e3
rad/s, 0.75 at 6 kHz and 0.22 at 20 kHz, and each flight of the printed set still departs,
as the linearised dual loop (flightfaux/apps/thesis_flights.py: cascade_eigenvalues) says it
must.  The reading's fastest pole is the inner loop's -1645 rad/s.
"""

from __future__ import annotations

import argparse
import itertools
import platform

from flightfaux.apps import thesis_flights
from flightfaux.apps.flight import fly
from flightfaux.autopilot import dual_loop

LAWS = (("SDRE, gains every step", "sdre", None), ("SDRE, gains at 2 Hz (thesis)", "sdre", 2.0),
        ("FPRE", "fpre", None))
SETS = {"printed": dual_loop.THESIS_WEIGHTS, "thesis": dual_loop.THESIS_READING_WEIGHTS}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--duration", type=float, default=120.0)
    ap.add_argument("--rates", type=float, nargs="+", default=[120.0, 1000.0, 6000.0, 20000.0])
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {platform.processor() or 'cpu'}, "
          f"python {platform.python_version()}\n")
    print("| weights | case | law | control Hz | flown s | ended | us a step |")
    print("|---|---|---|---|---|---|---|")
    for (name, weights), case in itertools.product(SETS.items(), thesis_flights.CASES):
        for label, law, update_hz in LAWS:
            for hz in args.rates:
                s = thesis_flights.scenario(case, law, "thesis").with_overrides(
                    control_hz=hz, duration_s=min(args.duration, 2592000 / hz))
                s = s.replace(controller={"gain_update_hz": update_hz})
                r = fly(s, weights=weights)
                us = 1e6 * r["wall_time_s"] / max(1, round(r["flown_s"] * hz))
                print(f"| {name} | {case} | {label} | {hz:g} | {r['flown_s']:.2f} | "
                      f"{r['failure'] or 'completed'} | {us:.1f} |", flush=True)


if __name__ == "__main__":
    main()
