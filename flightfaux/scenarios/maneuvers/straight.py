"""Straight and level flight at the initial heading, altitude and airspeed."""

from __future__ import annotations

import math

import numpy as np

from flightfaux.models.tactical_uav.parameters import TacticalUAV
from flightfaux.scenarios.maneuvers.base import Commands, Maneuver
from flightfaux.scenarios.maneuvers.registry import register


@register
class Straight(Maneuver, tag="straight"):
    @property
    def default_settle_s(self) -> float:
        return 30.0  # as the thesis's turn: 20 s after the 10 s of straight flight

    def commands(self, scenario, uav: TacticalUAV, steps: int, dt_s: float) -> Commands:
        f = scenario.flight
        return Commands(np.zeros(steps), np.full(steps, math.radians(f.heading_deg)),
                        np.full(steps, f.altitude_m), f.airspeed_mps)

    def metrics(self, setup) -> dict:
        return {"turn_radius_m": None, "radius_cmd_m": None}
