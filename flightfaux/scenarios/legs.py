"""A mission's legs: the ``[[legs]]`` tables of a scenario, their checks, and the guidance's
leg table (:mod:`flightfaux.autopilot.guidance`).

Each leg has a ``kind`` and the common targets ``airspeed_mps`` and ``altitude_m``
(reached at ``climb_rate_mps``; omitted, the last ones are kept).  Points are metres
north and east of the start point, or latitude and longitude.
"""

from __future__ import annotations

import math

import msgspec
import numpy as np

from flightfaux.autopilot import guidance
from flightfaux.geodesy import metres_per_degree
from flightfaux.scenarios.maneuvers.base import UAV, ScenarioError
from flightfaux.scenarios.maneuvers.coordinated_turn import STALL_MARGIN, turn_bank_rad

MAX_RANGE_M = 100e3  # a point further from the start than this is a mistake, not a mission
MAX_CLIMB_RATE_MPS = 8.0  # the UAV's climb at full thrust at cruise is about this


class Leg(msgspec.Struct, frozen=True, forbid_unknown_fields=True, tag_field="kind", kw_only=True):
    airspeed_mps: float | None = None
    altitude_m: float | None = None
    climb_rate_mps: float = 3.0

    @property
    def kind(self) -> str:
        return self.__struct_config__.tag

    def point(self, scenario, w, north, east, lat, lon, names) -> tuple[float, float] | None:
        """(north_m, east_m) given in metres or degrees (one pair, not both), or None."""
        metres, degrees = (north, east), (lat, lon)
        given_m, given_deg = [v is not None for v in metres], [v is not None for v in degrees]
        if any(given_m) and any(given_deg):
            raise ScenarioError(f"{w}: give {names[0]}/{names[1]} or {names[2]}/{names[3]}, "
                                "not both")
        if any(given_deg):
            if not all(given_deg):
                raise ScenarioError(f"{w}: {names[2]} and {names[3]} go together")
            f = scenario.flight
            m_per_deg = metres_per_degree(f.latitude_deg, f.altitude_m)
            east_deg = (lon - f.longitude_deg + 180.0) % 360.0 - 180.0
            return (lat - f.latitude_deg) * m_per_deg[0], east_deg * m_per_deg[1]
        if any(given_m):
            if not all(given_m):
                raise ScenarioError(f"{w}: {names[0]} and {names[1]} go together")
            return float(north), float(east)
        return None

    def row(self, scenario) -> np.ndarray:
        """The leg as a row of the guidance's leg table."""
        row = np.full(guidance.LEG_COLUMNS, np.nan)
        row[guidance.L_KIND] = guidance.LEG_KINDS[self.kind]
        row[guidance.L_AIRSPEED] = np.nan if self.airspeed_mps is None else self.airspeed_mps
        row[guidance.L_ALTITUDE] = np.nan if self.altitude_m is None else self.altitude_m
        row[guidance.L_CLIMB] = self.climb_rate_mps
        row[guidance.L_DURATION] = math.inf
        row[guidance.L_ANGLE] = math.inf
        return row

    def check(self, scenario, w: str, airspeed_mps: float) -> None:
        """Refuse what this leg cannot fly, in one line starting ``w`` (which leg);
        ``airspeed_mps`` is the one the leg flies at."""
        if self.airspeed_mps is not None and not (
                UAV.stall_speed_mps * STALL_MARGIN <= self.airspeed_mps <= UAV.max_speed_mps):
            raise ScenarioError(f"{w}: airspeed_mps = {self.airspeed_mps} is outside "
                                f"{UAV.stall_speed_mps * STALL_MARGIN:g}-{UAV.max_speed_mps:g} m/s")
        if self.altitude_m is not None and not 100.0 <= self.altitude_m <= 6000.0:
            raise ScenarioError(f"{w}: altitude_m = {self.altitude_m} is outside 100-6000 m")
        if not 0 < self.climb_rate_mps <= MAX_CLIMB_RATE_MPS:
            raise ScenarioError(f"{w}: climb_rate_mps = {self.climb_rate_mps} must be in "
                                f"(0, {MAX_CLIMB_RATE_MPS:g}]")

    def ends(self) -> bool:
        """Whether the leg has an end of its own (the last leg need not)."""
        return True


def _duration(leg, w):
    if leg.duration_s is not None and not leg.duration_s > 0:
        raise ScenarioError(f"{w}: duration_s must be positive, got {leg.duration_s}")


def check_radius(w: str, radius_m, airspeed_mps: float, wind_mps: float) -> None:
    """A circle the aircraft can hold over the ground: its bank at the highest ground speed
    (airspeed plus the steady wind) within the guidance's bank limit, and the turn's stall speed
    (raised by the bank) at least STALL_MARGIN below the airspeed."""
    if radius_m is None or not radius_m > 0:
        raise ScenarioError(f"{w}: radius_m must be given and positive, got {radius_m}")
    ground = airspeed_mps + wind_mps
    bank = math.degrees(turn_bank_rad(UAV, ground, radius_m))
    limit = math.degrees(guidance.BANK_LIMIT_RAD)
    if bank > limit:
        raise ScenarioError(f"{w}: radius_m = {radius_m:g} at {ground:g} m/s over the ground "
                            f"({airspeed_mps:g} m/s airspeed + {wind_mps:g} m/s wind) needs "
                            f"{bank:.0f} deg of bank, beyond the {limit:g} deg the guidance "
                            "commands")
    stall = UAV.stall_speed_mps / math.sqrt(math.cos(math.radians(bank)))
    if airspeed_mps < stall * STALL_MARGIN:
        raise ScenarioError(f"{w}: radius_m = {radius_m:g} at {airspeed_mps:g} m/s: the "
                            f"{bank:.0f} deg bank raises the stall speed to {stall:.1f} m/s, "
                            "too close")


def _direction(leg, w):
    if leg.direction not in ("left", "right"):
        raise ScenarioError(f"{w}: direction = {leg.direction!r}; choose 'left' or 'right'")
    return 1.0 if leg.direction == "right" else -1.0


class Straight(Leg, tag="straight"):
    """Hold the course the leg starts on, over the ground, for ``duration_s``."""

    duration_s: float | None = None

    def ends(self) -> bool:
        return self.duration_s is not None

    def check(self, scenario, w, airspeed_mps):
        super().check(scenario, w, airspeed_mps)
        _duration(self, w)

    def row(self, scenario):
        row = super().row(scenario)
        if self.duration_s is not None:
            row[guidance.L_DURATION] = self.duration_s
        return row


class Turn(Leg, tag="turn"):
    """The thesis's coordinated turn: a circle of ``radius_m`` tangent to the course it starts
    on, flown until the course has changed by ``angle_deg``."""

    radius_m: float | None = None
    direction: str = "right"
    angle_deg: float | None = None

    def check(self, scenario, w, airspeed_mps):
        super().check(scenario, w, airspeed_mps)
        _direction(self, w)
        check_radius(w, self.radius_m, airspeed_mps, scenario.atmosphere_wind_mps)
        if self.angle_deg is None or not 0 < self.angle_deg <= 3600:
            raise ScenarioError(f"{w}: angle_deg (the heading change) must be given, in "
                                f"(0, 3600], got {self.angle_deg}")

    def row(self, scenario):
        row = super().row(scenario)
        row[guidance.L_RADIUS] = self.radius_m
        row[guidance.L_LAM] = 1.0 if self.direction == "right" else -1.0
        row[guidance.L_ANGLE] = math.radians(self.angle_deg)
        return row


class Orbit(Leg, tag="orbit"):
    """A circle held over the ground about a centre, for ``duration_s`` or ``turns``."""

    center_north_m: float | None = None
    center_east_m: float | None = None
    center_lat_deg: float | None = None
    center_lon_deg: float | None = None
    radius_m: float | None = None
    direction: str = "right"
    duration_s: float | None = None
    turns: float | None = None

    def centre(self, scenario, w=""):
        return self.point(scenario, w, self.center_north_m, self.center_east_m, self.center_lat_deg,
                          self.center_lon_deg, ("center_north_m", "center_east_m",
                                                "center_lat_deg", "center_lon_deg"))

    def ends(self) -> bool:
        return self.duration_s is not None or self.turns is not None

    def check(self, scenario, w, airspeed_mps):
        super().check(scenario, w, airspeed_mps)
        _direction(self, w)
        check_radius(w, self.radius_m, airspeed_mps, scenario.atmosphere_wind_mps)
        if self.centre(scenario, w) is None:
            raise ScenarioError(f"{w}: the centre is missing: give center_north_m and "
                                "center_east_m, or center_lat_deg and center_lon_deg")
        _duration(self, w)
        if self.turns is not None and not self.turns > 0:
            raise ScenarioError(f"{w}: turns must be positive, got {self.turns}")
        if self.turns is not None and self.duration_s is not None:
            raise ScenarioError(f"{w}: give duration_s or turns, not both")

    def row(self, scenario):
        row = super().row(scenario)
        row[guidance.L_NORTH], row[guidance.L_EAST] = self.centre(scenario)
        row[guidance.L_RADIUS] = self.radius_m
        row[guidance.L_LAM] = 1.0 if self.direction == "right" else -1.0
        if self.duration_s is not None:
            row[guidance.L_DURATION] = self.duration_s
        if self.turns is not None:
            row[guidance.L_ANGLE] = 2.0 * math.pi * self.turns
        return row


class Waypoint(Leg, tag="waypoint"):
    """The straight line from the previous point to this one, held over the ground, until the
    aircraft is within ``acceptance_m`` of the point (reached) or has passed it (missed)."""

    north_m: float | None = None
    east_m: float | None = None
    lat_deg: float | None = None
    lon_deg: float | None = None
    acceptance_m: float = 25.0

    def target(self, scenario, w=""):
        return self.point(scenario, w, self.north_m, self.east_m, self.lat_deg, self.lon_deg,
                          ("north_m", "east_m", "lat_deg", "lon_deg"))

    def check(self, scenario, w, airspeed_mps):
        super().check(scenario, w, airspeed_mps)
        if self.target(scenario, w) is None:
            raise ScenarioError(f"{w}: the point is missing: give north_m and east_m, or lat_deg "
                                "and lon_deg")
        if not self.acceptance_m > 0:
            raise ScenarioError(f"{w}: acceptance_m must be positive, got {self.acceptance_m}")

    def row(self, scenario):
        row = super().row(scenario)
        row[guidance.L_NORTH], row[guidance.L_EAST] = self.target(scenario)
        row[guidance.L_ACCEPT] = self.acceptance_m
        return row


KINDS = {cls.__struct_config__.tag: cls for cls in (Straight, Turn, Orbit, Waypoint)}
AnyLeg = Straight | Turn | Orbit | Waypoint


def min_turn_radius_m(airspeed_mps: float) -> float:
    """The tightest circle at the guidance's bank limit: V^2 / (g tan(phi_max))."""
    return airspeed_mps ** 2 / (UAV.g_mps2 * math.tan(guidance.BANK_LIMIT_RAD))


def check_legs(scenario, legs) -> None:
    """Every leg's own checks at the airspeed it flies, then what concerns the whole mission:
    ends, distances from the start, waypoints far enough apart to turn between."""
    airspeed = scenario.flight.airspeed_mps
    previous = None  # the last waypoint: (north, east)
    for i, leg in enumerate(legs):
        airspeed = leg.airspeed_mps if leg.airspeed_mps is not None else airspeed
        w = f"{scenario.name}: [[legs]] {i + 1} ({leg.kind})"
        leg.check(scenario, w, airspeed)
        if not leg.ends() and i < len(legs) - 1:
            raise ScenarioError(f"{w}: only the last leg may run until the flight ends; give "
                                "this one an end (duration_s" + (" or turns)" if isinstance(leg, Orbit) else ")"))
        point = (leg.centre(scenario) if isinstance(leg, Orbit)
                 else leg.target(scenario) if isinstance(leg, Waypoint) else None)
        if point is not None and math.hypot(*point) > MAX_RANGE_M:
            raise ScenarioError(f"{w}: the point is {math.hypot(*point) / 1e3:.0f} km from the "
                                f"start, beyond {MAX_RANGE_M / 1e3:g} km")
        if isinstance(leg, Waypoint):
            if previous is not None:
                gap = math.hypot(point[0] - previous[0], point[1] - previous[1])
                need = 2.0 * min_turn_radius_m(airspeed)
                if gap < need:
                    raise ScenarioError(f"{w}: the point is {gap:.0f} m from the last waypoint, "
                                        f"closer than twice the {need / 2:.0f} m minimum turn "
                                        f"radius at {airspeed:g} m/s")
            previous = point
        else:
            previous = None


def leg_table(scenario, legs) -> np.ndarray:
    """The guidance's leg table: a row a leg."""
    return np.array([leg.row(scenario) for leg in legs]).reshape(-1, guidance.LEG_COLUMNS)
