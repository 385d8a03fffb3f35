#!/usr/bin/env python3
"""Fly the default autopilot over the envelope a user would try and print the metrics table.

    python benchmarks/envelope.py [--duration 60] [--controllers sdre,fpre] [--turbulent]

Radius 150-500 m, 25-60 m/s, 300-3000 m, left and right turns; a point whose
bank exceeds the aircraft's 60 deg is skipped (the scenario check refuses it).
Bounds (uniform air): max |h - h_cmd| <= 5 m, max |beta| <= 2 deg, bank error
rms <= 2 deg, radius within 10 %; light turbulence: 15 m, rms 5 m, 6 deg, 20 %.
"""

from __future__ import annotations

import argparse
import itertools

from flightfaux import scenarios
from flightfaux.apps.flight import fly


def within(s, turbulent):
    if not s["completed"]:
        return False
    r_err = abs(s["turn_radius_m"] - s["radius_cmd_m"]) / s["radius_cmd_m"]
    if turbulent:
        return (s["altitude_error_max_m"] <= 15 and s["altitude_error_rms_m"] <= 5
                and s["sideslip_max_deg"] <= 6 and r_err <= 0.20)
    return (s["altitude_error_max_m"] <= 5 and s["sideslip_max_deg"] <= 2
            and s["bank_error_rms_deg"] <= 2 and r_err <= 0.10 and s["saturation_fraction"] == 0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--controllers", default="sdre,fpre")
    ap.add_argument("--turbulent", action="store_true")
    args = ap.parse_args()
    base = scenarios.load("coordinated-turn-turbulent" if args.turbulent else "coordinated-turn")
    print("| controller | V m/s | R m | h m | dir | bank deg | max dh m | rms dh m | max beta deg "
          "| bank rms deg | radius m | sat % | ok |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    fails = 0
    for kind, V, R, h, d in itertools.product(args.controllers.split(","), (25, 40, 60),
                                             (150, 300, 500), (300, 1000, 3000), ("right", "left")):
        if (h, d) not in ((1000, "right"), (300, "left"), (3000, "right"), (1000, "left")):
            continue  # both directions at 1000 m; the altitude extremes once each
        try:
            s = base.replace(flight={"airspeed_mps": float(V), "altitude_m": float(h),
                                     "duration_s": args.duration},
                             maneuver={"radius_m": float(R), "direction": d},
                             controller={"kind": kind})
        except scenarios.ScenarioError:
            continue
        r = fly(s)
        ok = within(r, args.turbulent)
        fails += not ok
        f = lambda v, spec=".2f": "n/a" if v is None else format(v, spec)  # noqa: E731
        print(f"| {kind} | {V} | {R} | {h} | {d} | {s.bank_deg:.0f} | {f(r['altitude_error_max_m'])} "
              f"| {f(r['altitude_error_rms_m'])} | {f(r['sideslip_max_deg'])} "
              f"| {f(r['bank_error_rms_deg'])} | {f(r['turn_radius_m'], '.1f')} "
              f"| {100 * r['saturation_fraction']:.1f} | {'yes' if ok else 'NO: ' + str(r['failure'])} |",
              flush=True)
    print(f"\n{fails} point(s) outside the bounds")


if __name__ == "__main__":
    main()
