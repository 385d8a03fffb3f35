"""A mission: the scenario's ``[[legs]]`` flown in order by the path-following guidance
(:mod:`flightfaux.autopilot.guidance`), and each leg's metrics.

A mission is what a scenario flies when it has legs; it is not a ``[maneuver] kind``.
Its metrics are per leg, from the step its path is captured (a line after its first
200 m, a circle after half a turn) to its end: the path error (cross-track for lines,
distance from the circle for orbits and turns), the altitude error, the airspeed error
and the sideslip; a waypoint leg says whether its point was reached.
"""

from __future__ import annotations

import math

import numpy as np

from flightfaux.autopilot import guidance
from flightfaux.models.tactical_uav.parameters import TacticalUAV
from flightfaux.scenarios import legs as mission_legs
from flightfaux.scenarios.maneuvers.base import UAV, Maneuver
from flightfaux.scenarios.maneuvers.coordinated_turn import turn_bank_rad
from flightfaux.telemetry.columns import FLIGHT_COLUMNS

KEPT = ("t_s", "leg", "path_error_m", "path_captured", "h_m", "h_cmd_m", "airspeed_mps",
        "airspeed_cmd_mps", "beta_rad", "north_m", "east_m", "waypoints_reached", "plan")


class LegEvents:
    """An event at each leg's start, as the rows show the active leg (or the plan) change:
    the scenario's legs by their kind, a commanded plan's by their number in it."""

    def __init__(self, legs, dt_s: float):
        self.legs, self.dt_s, self.last = legs, dt_s, (-1.0, -1.0)

    def __call__(self, k0: int, leg: np.ndarray, plan: np.ndarray):
        out = []
        pairs = np.column_stack([leg, plan])
        changed = np.any(np.diff(np.vstack([self.last, pairs]), axis=0) != 0, axis=1)
        for j in np.flatnonzero(changed):
            i, p = int(leg[j]), int(plan[j])
            if p > 0:
                text = f"commanded plan {p}: leg {i + 1}"
            elif i < len(self.legs):
                text = f"leg {i + 1}: {self.legs[i].kind}"
            else:
                text = "mission complete: holding the last course"
            out.append(((k0 + j) * self.dt_s, text, "info"))
        if leg.size:
            self.last = (leg[-1], plan[-1])
        return out


class Mission(Maneuver, tag="mission"):
    legs: tuple[mission_legs.AnyLeg, ...] = ()

    columns = FLIGHT_COLUMNS + guidance.GUIDANCE_NAMES
    kept_columns = KEPT

    def check(self, scenario) -> None:
        mission_legs.check_legs(scenario, self.legs)

    def bank_deg(self, scenario) -> float:
        radii = [leg.radius_m for leg in self.legs if getattr(leg, "radius_m", None)]
        V = max([scenario.flight.airspeed_mps] + [leg.airspeed_mps for leg in self.legs
                                                  if leg.airspeed_mps is not None])
        return max([0.0] + [math.degrees(turn_bank_rad(UAV, V, R)) for R in radii])

    def reference(self, scenario, uav: TacticalUAV, rho_kgpm3: float, steps: int, dt_s: float,
                  airspeeds_mps=()):
        f = scenario.flight
        ref = guidance.MissionReference(
            mission_legs.leg_table(scenario, self.legs), uav, rho_kgpm3, dt_s,
            heading_rad=math.radians(f.heading_deg), altitude_m=f.altitude_m,
            airspeed_mps=f.airspeed_mps, airspeeds_mps=airspeeds_mps)
        return ref, ()

    def watcher(self, dt_s: float):
        return ("leg", "plan"), LegEvents(self.legs, dt_s)

    def metrics(self, setup) -> dict:
        monitor, scenario = setup.monitor, setup.scenario
        paths = setup.reference.mission_paths()
        cols = {name: monitor.column(name) for name in KEPT}
        table = mission_legs.leg_table(scenario, self.legs)
        dt = monitor.dt_s
        out = []
        for i, leg in enumerate(self.legs):
            on = (cols["leg"] == i) & (cols["plan"] == 0)  # while the scenario's own plan flies
            entry = {"kind": leg.kind, "start_s": None, "end_s": None, "path": paths[i],
                     "captured_s": None, **_errors(cols, on & False)}
            if leg.kind == "waypoint":
                entry["reached"] = None  # not begun
            if on.any():
                idx = np.flatnonzero(on)
                entry["start_s"] = float(cols["t_s"][idx[0]])
                entry["end_s"] = float(cols["t_s"][idx[-1]] + dt)
                if leg.kind == "waypoint":
                    # The guidance counts the points reached; the step that reaches one is
                    # already the next leg's (it switches before the row is recorded).
                    after = min(idx[-1] + 1, on.size - 1)
                    entry["reached"] = (bool(cols["waypoints_reached"][after]
                                             > cols["waypoints_reached"][idx[0]])
                                        if idx[-1] + 1 < on.size else None)  # None: still on
                    near = slice(idx[0], after + 1)
                    entry["closest_m"] = float(np.min(np.hypot(
                        cols["north_m"][near] - table[i, guidance.L_NORTH],
                        cols["east_m"][near] - table[i, guidance.L_EAST])))
                late = on & (cols["path_captured"] != 0)
                entry["captured_s"] = (float(cols["t_s"][np.flatnonzero(late)[0]])
                                       if late.any() else None)
                entry.update(_errors(cols, late))
            out.append(entry)
        return {"legs": out}


def _errors(cols, rows) -> dict:
    def pair(name, a):
        if not a.size:
            return {f"{name}_max": None, f"{name}_rms": None}
        return {f"{name}_max": float(np.max(np.abs(a))),
                f"{name}_rms": float(np.sqrt(np.mean(a ** 2)))}

    return {**pair("path_error_m", cols["path_error_m"][rows]),
            **pair("altitude_error_m", cols["h_m"][rows] - cols["h_cmd_m"][rows]),
            "airspeed_error_rms_mps": (float(np.sqrt(np.mean(
                (cols["airspeed_mps"][rows] - cols["airspeed_cmd_mps"][rows]) ** 2)))
                if rows.any() else None),
            "sideslip_max_deg": (float(np.degrees(np.max(np.abs(cols["beta_rad"][rows]))))
                                 if rows.any() else None)}
