#!/usr/bin/env python3
"""Fly every shipped mission with each controller, in uniform air and light turbulence, and
print the path-following table and the issue's bounds.

    python benchmarks/missions.py [--controllers sdre,fpre,lqr] [--missions racetrack,survey]
                                  [--atmospheres uniform,light] [--seeds 1]

The missions are the scenarios/*.toml files with [[legs]], found by parsing them.  Each is
flown as shipped (its wind, gusts, altitude), once in uniform air and once per seed 1..N in
light turbulence (uniform air has no seed, so it is flown once whatever --seeds says).  The
errors are counted per leg once its path is captured (a line 200 m after it is joined, a
circle after half a turn), as summary.json's `legs` count them:

- line xt: cross-track error over the line legs (straight and waypoint), worst leg's max and rms;
- circle radial: distance from the circle over the orbit and turn legs, worst leg's max and rms;
- max dh: max |h - h_cmd| over the legs; max beta: max |sideslip| over the legs.

With --seeds N > 1 a cell of the light-turbulence rows is the mean over the seeds and, in
brackets, their range.  Bounds (issue 10; lines = straight and waypoint legs, orbits = orbit
legs; turn legs are reported but not bounded): uniform air, line cross-track max <= 10 m,
orbit radial max <= 10 m and rms <= 5 m, every waypoint reached in order; light turbulence,
line cross-track rms <= 10 m and max <= 30 m, orbit radial rms <= 10 m; every flight
completes.  The bounds were set for the thesis aircraft at 40 m/s and 1000 m in a 10 m/s
steady wind; they are checked on every mission as shipped.  The exit code is 0 whatever
fails: this is a report.
"""

from __future__ import annotations

import argparse
import time
import tomllib

from flightfaux import scenarios
from flightfaux.apps.flight import fly

LINES = ("straight", "waypoint")
CIRCLES = ("orbit", "turn")
ATMOSPHERES = ("uniform", "light")


def shipped_missions() -> list[str]:
    """The shipped scenarios that hold [[legs]], by name."""
    return [p.stem for p in sorted(scenarios.SCENARIO_DIR.glob("*.toml"))
            if tomllib.loads(p.read_text()).get("legs")]


def _worst(legs, kinds, key):
    values = [leg[key] for leg in legs if leg["kind"] in kinds and leg.get(key) is not None]
    return max(values) if values else None


def metrics(summary: dict) -> dict:
    """The table's numbers for one flight (None where no leg of the kind was captured)."""
    legs = summary.get("legs", [])
    waypoints = [leg.get("reached") for leg in legs if leg["kind"] == "waypoint"]
    return {
        "completed": summary["completed"],
        "reached": sum(r is True for r in waypoints) if waypoints else None,
        "waypoints": len(waypoints),
        "line_max": _worst(legs, LINES, "path_error_m_max"),
        "line_rms": _worst(legs, LINES, "path_error_m_rms"),
        "circle_max": _worst(legs, CIRCLES, "path_error_m_max"),
        "circle_rms": _worst(legs, CIRCLES, "path_error_m_rms"),
        "dh_max": _worst(legs, LINES + CIRCLES, "altitude_error_m_max"),
        "beta_max": _worst(legs, LINES + CIRCLES, "sideslip_max_deg"),
        "wall": summary["wall_time_s"],
    }


def within(summary: dict, atmosphere: str) -> list[str]:
    """The issue's bounds this flight misses, one line each (empty: all hold).  ``atmosphere``
    is "uniform" or "light" ("turbulent" is taken for light)."""
    light = atmosphere in ("light", "turbulent")
    failed = []
    if not summary["completed"]:
        failed.append(f"did not complete: {summary['failure']}")
    # (leg kinds, which error, bound m, uniform air or light turbulence)
    bounds = ((("orbit",), "max", 10.0, False), (("orbit",), "rms", 5.0, False),
              (LINES, "max", 10.0, False),
              (("orbit",), "rms", 10.0, True), (LINES, "rms", 10.0, True),
              (LINES, "max", 30.0, True))
    for n, leg in enumerate(summary.get("legs", []), 1):
        for kinds, stat, limit, for_light in bounds:
            value = leg.get(f"path_error_m_{stat}")
            if for_light == light and leg["kind"] in kinds and value is not None and value > limit:
                what = "orbit radial" if leg["kind"] == "orbit" else "line cross-track"
                failed.append(f"leg {n} ({leg['kind']}) {what} {stat} {value:.1f} m > {limit:g} m")
        if not light and leg["kind"] == "waypoint" and leg.get("reached") is not True:
            failed.append(f"leg {n} waypoint " + ("missed" if leg.get("reached") is False
                                                  else "still ahead when the flight ended"))
    return failed


def _cell(values, spec=".1f"):
    values = [v for v in values if v is not None]
    if not values:
        return "-"
    if len(values) == 1 or max(values) == min(values):
        return format(values[0], spec)
    mean = sum(values) / len(values)
    return f"{mean:{spec}} ({min(values):{spec}}-{max(values):{spec}})"


def row(mission, atmosphere, kind, runs) -> str:
    m = [metrics(r) for r in runs]
    done = sum(x["completed"] for x in m)
    completed = "yes" if done == len(m) else ("NO" if len(m) == 1 else f"{done}/{len(m)}")
    if m[0]["reached"] is None:
        reached = "-"
    else:
        lo, hi = min(x["reached"] for x in m), max(x["reached"] for x in m)
        reached = f"{lo}/{m[0]['waypoints']}" if lo == hi else f"{lo}-{hi}/{m[0]['waypoints']}"
    cells = [_cell([x[k] for x in m]) for k in ("line_max", "line_rms", "circle_max",
                                                 "circle_rms", "dh_max")]
    return (f"| {mission} | {atmosphere} | {kind} | {completed} | {reached} | "
            + " | ".join(cells) + f" | {_cell([x['beta_max'] for x in m], '.2f')} "
            f"| {_cell([x['wall'] for x in m])} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--controllers", default="sdre,fpre,lqr")
    ap.add_argument("--missions", default=None,
                    help="comma-separated scenario names (default: every shipped one with [[legs]])")
    ap.add_argument("--atmospheres", default="uniform,light", help="uniform, light or both")
    ap.add_argument("--seeds", type=int, default=1,
                    help="light turbulence over seeds 1..N (default 1)")
    args = ap.parse_args()
    missions = args.missions.split(",") if args.missions else shipped_missions()
    atmospheres = args.atmospheres.split(",")
    for a in atmospheres:
        if a not in ATMOSPHERES:
            ap.error(f"--atmospheres: {a!r} is not one of {', '.join(ATMOSPHERES)}")
    start = time.perf_counter()
    print("| mission | atmosphere | controller | completed | waypoints | line xt max m "
          "| line xt rms m | circle max m | circle rms m | max dh m | max beta deg | wall s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    failures, rows = [], 0
    for mission in missions:
        base = scenarios.load(mission)
        for atmosphere in atmospheres:
            seeds = range(1, args.seeds + 1) if atmosphere == "light" else (None,)
            for kind in args.controllers.split(","):
                runs = []
                for seed in seeds:
                    s = base.with_overrides(controller=kind, seed=seed, atmosphere=(
                        "turbulent" if atmosphere == "light" else "uniform"))
                    if atmosphere == "light":
                        s = s.replace(atmosphere={"severity": "light"})
                    r = fly(s)
                    runs.append(r)
                    for f in within(r, atmosphere):
                        failures.append(f"{mission}, {atmosphere}, {kind}"
                                        + (f", seed {seed}" if seed is not None else "")
                                        + f": {f}")
                rows += 1
                print(row(mission, atmosphere, kind, runs), flush=True)
    print()
    failed_rows = {f.split(": ")[0].rsplit(", seed", 1)[0] for f in failures}
    if failures:
        print(f"Bounds hold for {rows - len(failed_rows)} of {rows} rows; FAILED in "
              f"{len(failed_rows)}:")
        for f in failures:
            print(f"- FAILED {f}")
    else:
        print(f"Bounds hold for all {rows} rows.")
    print(f"\nwall time {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
