"""The thesis's maneuver (Section 7.4.1): straight and level, then a level coordinated turn.

The aircraft flies straight and level until ``start_s``, then rolls smoothly into a
turn of radius R at airspeed V (tan(phi) = V^2 / (g R), psidot = g tan(phi) / V,
= V / R once the bank is reached) and holds altitude.  The heading command
integrates psidot through the roll-in, so every command is consistent with the
kinematics (7.7)-(7.10) at every instant.  Commands are tabulated once per flight
at the control rate (no work in the loop).

Metric: the turn radius, a least-squares circle through the air-relative track
(ground track minus the integrated wind): the radius the autopilot flies; in wind
the ground track of a steady turn is a trochoid, not a circle.
"""

from __future__ import annotations

import math

import numpy as np

from flightfaux.models.tactical_uav.parameters import TacticalUAV
from flightfaux.scenarios.maneuvers.base import UAV, Commands, Maneuver, ScenarioError
from flightfaux.scenarios.maneuvers.registry import register

ROLL_RATE_CMD_RADPS = math.radians(15.0)  # a gentle roll-in, well inside the aileron's authority
STALL_MARGIN = 1.2  # the turn's stall speed at least 20 % below the airspeed


def turn_bank_rad(uav: TacticalUAV, airspeed_mps: float, radius_m: float) -> float:
    """Bank of the level coordinated turn: tan(phi) = V^2 / (g R)."""
    return math.atan(airspeed_mps ** 2 / (uav.g_mps2 * radius_m))


def fit_circle_radius_m(north_m: np.ndarray, east_m: np.ndarray) -> float:
    """Least-squares (Kasa) circle through the track; inf for a (nearly) straight track."""
    if north_m.size < 3:
        return float("nan")
    M = np.column_stack([north_m, east_m, np.ones_like(north_m)])
    rhs = north_m ** 2 + east_m ** 2
    (a, b, c), *_ = np.linalg.lstsq(M, rhs, rcond=None)
    r2 = c + (a * a + b * b) / 4.0
    return float(math.sqrt(r2)) if r2 > 0 else float("inf")


def roll_in(uav: TacticalUAV, steps: int, dt_s: float, airspeed_mps: float, heading_rad: float,
            bank_rad: float, start_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(phi, psi) at each control step of a smooth roll into ``bank_rad`` from ``start_s``,
    psi integrating g tan(phi) / V (trapezoids over the steps)."""
    t_s = np.arange(steps) * dt_s
    roll_in_s = max(2.0, abs(bank_rad) / ROLL_RATE_CMD_RADPS)
    tau = np.clip((t_s - start_s) / roll_in_s, 0.0, 1.0)
    phi = bank_rad * 0.5 * (1.0 - np.cos(np.pi * tau))
    psidot = uav.g_mps2 * np.tan(phi) / airspeed_mps
    psi = heading_rad + np.concatenate([[0.0], np.cumsum(0.5 * (psidot[1:] + psidot[:-1]) * dt_s)])
    return phi, psi


@register
class CoordinatedTurn(Maneuver, tag="coordinated-turn"):
    radius_m: float = 200.0
    direction: str = "right"
    start_s: float = 10.0  # straight and level before the turn

    @property
    def default_settle_s(self) -> float:
        return self.start_s + 20.0

    @property
    def sign(self) -> float:
        return 1.0 if self.direction == "right" else -1.0

    def bank_deg(self, scenario) -> float:
        return math.degrees(turn_bank_rad(UAV, scenario.flight.airspeed_mps, self.radius_m))

    def check(self, scenario) -> None:
        w, V, uav = scenario.name, scenario.flight.airspeed_mps, UAV
        if self.direction not in ("left", "right"):
            raise ScenarioError(f"{w}: [maneuver] direction = {self.direction!r}; choose 'left' "
                                "or 'right'")
        if not self.radius_m > 0:
            raise ScenarioError(f"{w}: [maneuver] radius_m must be positive, got {self.radius_m}")
        if not 0 <= self.start_s < scenario.flight.duration_s:
            raise ScenarioError(f"{w}: [maneuver] start_s = {self.start_s} must lie within the "
                                "flight")
        bank = self.bank_deg(scenario)
        if bank > math.degrees(uav.max_bank_rad):
            raise ScenarioError(f"{w}: [maneuver] radius_m = {self.radius_m} at {V} m/s needs "
                                f"{bank:.0f} deg of bank, beyond the aircraft's "
                                f"{math.degrees(uav.max_bank_rad):g} deg")
        turn_stall = uav.stall_speed_mps * math.sqrt(1.0 / math.cos(math.radians(bank)))
        if V < turn_stall * STALL_MARGIN:
            raise ScenarioError(f"{w}: [maneuver] radius_m = {self.radius_m} at {V} m/s: the "
                                f"{bank:.0f} deg bank raises the stall speed to {turn_stall:.1f} "
                                "m/s, too close")

    def commands(self, scenario, uav: TacticalUAV, steps: int, dt_s: float) -> Commands:
        f = scenario.flight
        bank = self.sign * turn_bank_rad(uav, f.airspeed_mps, self.radius_m)
        phi, psi = roll_in(uav, steps, dt_s, f.airspeed_mps, math.radians(f.heading_deg), bank,
                           self.start_s)
        entry = (int(round(self.start_s / dt_s)),
                 f"turn entry: {self.direction}, radius {self.radius_m:g} m, "
                 f"bank {math.degrees(abs(bank)):.0f} deg")
        return Commands(phi, psi, np.full(steps, f.altitude_m), f.airspeed_mps, (entry,))

    def metrics(self, setup) -> dict:
        north, east = setup.monitor.air_track()
        return {"turn_radius_m": fit_circle_radius_m(north, east) if north.size >= 3 else None,
                "radius_cmd_m": self.radius_m}

    def params(self) -> dict[str, float]:
        return {"radius_m": self.radius_m}
