"""The robustness study: flights over turbulence seeds for each severity, controller and
flight condition, and the success rate of each cell with its 95 % confidence interval.

A flight succeeds when it completes: no stall (airspeed below 18 m/s), departure (bank
beyond 80 deg), crash or Riccati failure, the same criteria as every flight.  The rate
of a cell is k successes of n flights with Wilson's score interval (Wilson 1927), which
stays inside [0, 1] and keeps its coverage near 0 and 1 where the normal approximation
fails (a 100 % rate over 30 flights is [88.6, 100] %, not [100, 100] %).

Published figures the study is read against: Bohn, Coates, Moe and Johansen, "Deep
reinforcement learning attitude control of fixed-wing UAVs using proximal policy
optimization" (ICUAS 2019; PyFly / fixed-wing-gym), success over turbulence severities:
a PID controller 93 % in moderate and 83 % in severe turbulence, their best learned
controller 100 % and 97 %.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from flightfaux import scenarios
from flightfaux.scenarios.schema import CONTROLLERS, SEVERITIES
from flightfaux.telemetry.plots import plt

LEVELS = ("none", *SEVERITIES)  # "none": uniform air
Z_95 = 1.959963984540054  # the standard normal's 97.5 % point
ERRORS = ("altitude_error_max_m", "path_error_max_m", "sideslip_max_deg")
PERCENTILES = (50, 95)
SUMMARY_CSV = "summary.csv"
PUBLISHED = {"moderate": {"PID (Bohn et al. 2019)": 0.93, "PPO (Bohn et al. 2019)": 1.00},
             "severe": {"PID (Bohn et al. 2019)": 0.83, "PPO (Bohn et al. 2019)": 0.97}}
CELL = ("severity", "controller", "altitude_m", "airspeed_mps")


def wilson(k: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson's score interval for k successes in n trials (two-sided, z = 1.96: 95 %)."""
    if n <= 0:
        return 0.0, 1.0
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    # At k = 0 or n one end is exactly 0 or 1 (centre -+ half cancel, up to round-off).
    return (0.0 if k == 0 else max(0.0, centre - half)), (1.0 if k == n else min(1.0, centre + half))


def flight_scenario(p: dict):
    """The scenario of a study point: its severity ("none": uniform air), controller,
    altitude, airspeed, seed and duration (checked as a scenario file's keys are)."""
    s = scenarios.load(p["scenario"])
    level = p["severity"]
    atmosphere = ({"kind": "uniform"} if level == "none"
                  else {"kind": "turbulent", "severity": level, "seed": p["seed"]})
    return s.replace(flight={"duration_s": p["duration_s"], "altitude_m": p["altitude_m"],
                             "airspeed_mps": p["airspeed_mps"]},
                     atmosphere=atmosphere, controller={"kind": p["controller"]})


def path_error_max_m(summary: dict) -> float | None:
    """A flight's worst path error: a mission's worst leg's, or a turn's radius error."""
    legs = [leg["path_error_m_max"] for leg in summary.get("legs", ())
            if leg.get("path_error_m_max") is not None]
    if legs:
        return max(legs)
    r, cmd = summary.get("turn_radius_m"), summary.get("radius_cmd_m")
    return abs(r - cmd) if r is not None and cmd is not None and math.isfinite(r) else None


def flight(p: dict) -> dict:
    """One flight of the study; converged = it completed."""
    from flightfaux.apps.flight import fly  # JSBSim: imported only by the workers that fly

    s = fly(flight_scenario(p))
    return {"converged": s["completed"], "altitude_error_max_m": s["altitude_error_max_m"],
            "path_error_max_m": path_error_max_m(s), "sideslip_max_deg": s["sideslip_max_deg"],
            "failure": s["failure"]}


def points(scenario: str, seeds: int, duration_s: float, severities=LEVELS,
           controllers=CONTROLLERS, altitudes_m=None, airspeeds_mps=None) -> tuple[dict, ...]:
    """Every (severity, controller, altitude, airspeed, seed) of the study, each checked once
    before anything flies (ValueError, one line)."""
    base = scenarios.load(scenario)
    altitudes_m = altitudes_m or (base.flight.altitude_m,)
    airspeeds_mps = airspeeds_mps or (base.flight.airspeed_mps,)
    bad = [v for v in severities if v not in LEVELS] + [v for v in controllers
                                                          if v not in CONTROLLERS]
    if bad:
        raise ValueError(f"unknown severity or controller {bad[0]!r}: severities "
                         f"{', '.join(LEVELS)}; controllers {', '.join(CONTROLLERS)}")
    if seeds < 1:
        raise ValueError(f"seeds per cell must be >= 1, got {seeds}")
    # Uniform air has no seed: one flight stands for its cell (the others would repeat it).
    pts = tuple({"scenario": scenario, "duration_s": float(duration_s), "severity": level,
                 "controller": c, "altitude_m": float(h), "airspeed_mps": float(v), "seed": k}
                for level in severities for c in controllers for h in altitudes_m
                for v in airspeeds_mps for k in range(1, (1 if level == "none" else seeds) + 1))
    for p in {tuple((key, p[key]) for key in (*CELL, "scenario", "duration_s")): p
              for p in pts}.values():
        try:
            flight_scenario(p)
        except scenarios.ScenarioError as exc:
            raise ValueError(str(exc)) from None
    return pts


def cells(rows: list[dict]) -> list[dict]:
    """The success rate of each cell with its Wilson interval, and percentiles of the errors
    over the flights that completed."""
    out = []
    for key in dict.fromkeys(tuple(r[c] for c in CELL) for r in rows):
        group = [r for r in rows if tuple(r[c] for c in CELL) == key]
        ok = [r for r in group if r["converged"] is True]
        low, high = wilson(len(ok), len(group))
        cell = {**dict(zip(CELL, key)), "flights": len(group), "completed": len(ok),
                "success_rate": len(ok) / len(group), "ci95_low": low, "ci95_high": high}
        for m in ERRORS:
            vals = np.array([r[m] for r in ok if isinstance(r.get(m), float)
                             and math.isfinite(r[m])])
            for q in PERCENTILES:
                cell[f"{m}_p{q}"] = float(np.percentile(vals, q)) if vals.size else None
        out.append(cell)
    return out


def lines(rows: list[dict]) -> list[str]:
    """A line a cell: its rate with the interval, for the command line."""
    return [f"  {c['severity']:<8} {c['controller'].upper():<4} {c['altitude_m']:6g} m "
            f"{c['airspeed_mps']:4g} m/s: {c['completed']}/{c['flights']} = "
            f"{100 * c['success_rate']:5.1f} % [{100 * c['ci95_low']:.1f}, "
            f"{100 * c['ci95_high']:.1f}]" for c in cells(rows)]


def write_summary_csv(rows: list[dict], out_dir: Path | str) -> Path:
    table = cells(rows)
    path = Path(out_dir) / SUMMARY_CSV
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=list(table[0]) if table else list(CELL))
        w.writeheader()
        for cell in table:
            w.writerow({k: ("" if v is None else repr(v) if isinstance(v, float) else v)
                        for k, v in cell.items()})
    return path


def figure(rows: list[dict]):
    """Success rate against severity, a line per controller (and condition), with the 95 %
    intervals and the published figures."""
    table = cells(rows)
    fig, ax = plt.subplots(figsize=(8.5, 4.2))
    x = {level: i for i, level in enumerate(LEVELS)}
    series = list(dict.fromkeys((c["controller"], c["altitude_m"], c["airspeed_mps"])
                                for c in table))
    for j, key in enumerate(series):
        mine = [c for c in table if (c["controller"], c["altitude_m"], c["airspeed_mps"]) == key]
        mine.sort(key=lambda c: x[c["severity"]])
        # Side by side around each severity, so that equal rates do not hide each other.
        xs = np.array([x[c["severity"]] for c in mine]) + 0.06 * (j - (len(series) - 1) / 2)
        rate = np.array([c["success_rate"] for c in mine])
        # A cell of one flight (uniform air has no seed) is a fact, not a sample: no interval.
        err = np.array([[0.0 if c["flights"] == 1 else r - c["ci95_low"] for r, c in zip(rate, mine)],
                        [0.0 if c["flights"] == 1 else c["ci95_high"] - r
                         for r, c in zip(rate, mine)]])
        ax.errorbar(xs, 100 * rate, yerr=100 * err, marker="o", ms=4, capsize=3, lw=1,
                    label=f"{key[0].upper()}, {key[1]:g} m, {key[2]:g} m/s")
    for level, published in PUBLISHED.items():
        for (name, rate), marker in zip(published.items(), ("s", "^")):
            ax.plot(x[level], 100 * rate, marker, color="gray", mfc="none",
                    label=name if level == "severe" else None)
    ax.set_xticks(range(len(LEVELS)), LEVELS)
    ax.set_xlabel("Turbulence (MIL-F-8785C severity)")
    ax.set_ylabel("Flights completed (%)")
    lowest = min([c["ci95_low"] for c in table if c["flights"] > 1] + [0.8])
    ax.set_ylim(100 * lowest - 5, 101)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    n = max((c["flights"] for c in table), default=0)
    ax.set_title(f"Robustness: success rate with 95 % Wilson intervals ({n} seeds a cell)")
    fig.tight_layout()
    return fig
