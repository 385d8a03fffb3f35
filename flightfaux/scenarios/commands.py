"""Commands a ground station gives a mission flight: what they are, the checks they must
pass, how the flight takes them, and their log (commands.csv) that replays them.

A :class:`Command` is a change of what the guidance flies, with every number resolved
(an orbit "here" holds the point where the aircraft was), so that a replay of the log
flies the same flight without a ground station.  Kinds:

    orbit         circle (north_m, east_m) at radius_m, direction +1 (right) or -1, and
                  altitude_m if not NaN: DO_ORBIT, DO_REPOSITION, return to launch, go-to
    speed         the airspeed target airspeed_mps
    altitude      the altitude target altitude_m
    mission       store the plan ``legs`` (rows of the guidance's leg table), not flown yet
    start         fly the stored plan (else the scenario's mission) from its leg ``first``

:class:`Commander` is the flight's side: :meth:`Commander.submit` checks a command
(from any thread) and queues it, or says in one line why not; the loop takes what is
queued between steps (:meth:`Commander.due`) and :meth:`Commander.apply` makes it so.
:class:`Replay` is the same for the commands of a log, each at its step.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import threading
from collections import Counter, deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flightfaux.autopilot import guidance
from flightfaux.scenarios.legs import MAX_RANGE_M, Orbit, check_legs, check_radius, leg_table
from flightfaux.scenarios.maneuvers.base import UAV, ScenarioError
from flightfaux.scenarios.maneuvers.coordinated_turn import STALL_MARGIN

KINDS = ("orbit", "speed", "altitude", "mission", "start")
DEFAULT_ORBIT_RADIUS_M = 250.0  # a go-to's loiter: 29 deg of bank at 40 m/s
MIN_HEIGHT_M = 50.0             # above the start point's ground (sea level here)
MAX_ALTITUDE_M = 6000.0
COMMAND_AIRSPEEDS_MPS = (25.0, 30.0, 40.0, 50.0, 60.0, 70.0, 83.0)  # trims for commanded speeds
MIN_AIRSPEED_MPS = COMMAND_AIRSPEEDS_MPS[0]
FIELDS = ("step", "kind", "north_m", "east_m", "radius_m", "direction", "altitude_m",
          "airspeed_mps", "first", "legs")


@dataclass(frozen=True)
class Command:
    kind: str
    north_m: float = math.nan
    east_m: float = math.nan
    radius_m: float = math.nan
    direction: float = 1.0
    altitude_m: float = math.nan
    airspeed_mps: float = math.nan
    first: int = 0
    legs: tuple[tuple[float, ...], ...] = ()

    def describe(self) -> str:
        """One line for events and STATUSTEXT."""
        if self.kind == "orbit":
            side = "right" if self.direction > 0 else "left"
            alt = "" if math.isnan(self.altitude_m) else f" at {self.altitude_m:.0f} m"
            return (f"orbit {self.radius_m:.0f} m {side} about ({self.north_m:.0f} m N, "
                    f"{self.east_m:.0f} m E){alt}")
        if self.kind == "speed":
            return f"airspeed {self.airspeed_mps:.1f} m/s"
        if self.kind == "altitude":
            return f"altitude {self.altitude_m:.0f} m"
        if self.kind == "mission":
            return f"mission of {len(self.legs)} legs stored"
        return f"mission from leg {self.first + 1}"


def check(command: Command, scenario, airspeed_mps: float) -> None:
    """Raise ScenarioError, one line saying why, for a command the aircraft cannot fly now
    (``airspeed_mps``: the airspeed it flies at or is commanded to)."""
    c, w = command, "refused"
    if c.kind not in KINDS:
        raise ScenarioError(f"{w}: unknown command {c.kind!r}")
    numbers = [c.north_m, c.east_m, c.radius_m, c.altitude_m, c.airspeed_mps, c.direction]
    if any(math.isinf(v) for v in numbers) or math.isnan(c.direction):
        raise ScenarioError(f"{w}: a value is not finite")
    if c.kind == "orbit":
        if math.isnan(c.north_m) or math.isnan(c.east_m) or math.isnan(c.radius_m):
            raise ScenarioError(f"{w}: an orbit needs its centre and radius")
        check_radius(w, c.radius_m, airspeed_mps, scenario.atmosphere_wind_mps)
        if math.hypot(c.north_m, c.east_m) > MAX_RANGE_M:
            raise ScenarioError(f"{w}: the point is {math.hypot(c.north_m, c.east_m) / 1e3:.0f} "
                                f"km from the start, beyond {MAX_RANGE_M / 1e3:g} km")
    if not math.isnan(c.altitude_m) or c.kind == "altitude":
        if not MIN_HEIGHT_M <= c.altitude_m <= MAX_ALTITUDE_M:
            raise ScenarioError(f"{w}: altitude {c.altitude_m:g} m is outside {MIN_HEIGHT_M:g} m "
                                f"above the start to {MAX_ALTITUDE_M:g} m")
    if c.kind == "speed":
        top = UAV.max_speed_mps
        low = max(MIN_AIRSPEED_MPS, UAV.stall_speed_mps * STALL_MARGIN)
        if not low <= c.airspeed_mps <= top:
            raise ScenarioError(f"{w}: airspeed {c.airspeed_mps:g} m/s is outside {low:g} (stall "
                                f"{UAV.stall_speed_mps:g} m/s with margin) to {top:g} m/s")
    if c.kind == "mission" and not 0 < len(c.legs) <= guidance.MAX_LEGS:
        raise ScenarioError(f"{w}: a mission of 1-{guidance.MAX_LEGS} legs, got {len(c.legs)}")


def mission(scenario, legs) -> Command:
    """The command that stores a plan of leg structures (:mod:`flightfaux.scenarios.legs`, e.g.
    from a ground station's mission items), checked as a scenario's legs are (ScenarioError)."""
    check_legs(scenario, legs)
    return Command("mission", legs=tuple(map(tuple, leg_table(scenario, legs).tolist())))


class Commander:
    """The commands of a flight: checked when given, applied between steps (see the module
    docstring).  ``log``: a :class:`CommandLog` of those applied."""

    def __init__(self, scenario, reference, log: CommandLog | None = None):
        self.scenario, self.reference, self.log = scenario, reference, log
        self.commandable = isinstance(reference, guidance.MissionReference)
        # Commands arrive at any time: the loop asks for them often, where any can be taken.
        self.live = self.commandable
        self._queue: deque[Command] = deque()
        self._lock = threading.Lock()
        self._stored: tuple[tuple[float, ...], ...] = ()
        self.applied: list[tuple[int, Command]] = []
        # What a link counts (refused, ignored, ...), for the summary.
        self.stats: Counter[str] = Counter()

    def submit(self, command: Command) -> str | None:
        """Queue ``command`` for the next step; None, or the one line that refuses it."""
        if not self.commandable:
            return ("refused: this flight flies a fixed maneuver; fly a mission ([[legs]]) to "
                    "command it")
        with self._lock:
            airspeed = command.airspeed_mps if command.kind == "speed" else self._airspeed()
            try:
                check(command, self.scenario, airspeed)
                radius = self._radius()
                if command.kind == "speed" and radius is not None:  # the circle flown now
                    check_radius("refused: at that airspeed the circle flown", radius, airspeed,
                                 self.scenario.atmosphere_wind_mps)
            except ScenarioError as exc:
                return str(exc)
            self._queue.append(command)
        return None

    def _radius(self) -> float | None:
        """The radius of the circle flown now, or of the orbit last commanded; None on a line."""
        orbits = [c.radius_m for c in self._queue if c.kind == "orbit"]
        if orbits:
            return orbits[-1]
        g = self.reference.state.g
        flying_circle = g[guidance.G_K] >= 0 and g[guidance.G_LINE] == 0.0
        return float(g[guidance.G_A2]) if flying_circle else None

    def _airspeed(self) -> float:
        """The airspeed the guidance flies to now, or the one last commanded and not applied."""
        speeds = [c.airspeed_mps for c in self._queue if c.kind == "speed"]
        g = self.reference.state.g
        if speeds:
            return speeds[-1]
        return float(g[guidance.G_V_TARGET]) if g[guidance.G_K] >= 0 else \
            self.scenario.flight.airspeed_mps  # not flying yet

    def due(self, k: int) -> list[Command]:
        with self._lock:
            taken = list(self._queue)
            self._queue.clear()
        return taken

    def next_step(self, k: int) -> int | None:
        """The next step a command is due at, if known (a log's); None for a live link."""
        return None

    def apply(self, k: int, command: Command) -> str:
        """Make ``command`` so from step k on; returns what the event says."""
        ref, c = self.reference, command
        if c.kind == "orbit":  # an orbit leg without end, as a scenario's would be
            leg = Orbit(center_north_m=c.north_m, center_east_m=c.east_m, radius_m=c.radius_m,
                        direction="right" if c.direction > 0 else "left",
                        altitude_m=None if math.isnan(c.altitude_m) else c.altitude_m)
            ref.fly(leg.row(self.scenario)[None, :])
        elif c.kind == "speed":
            ref.set_targets(airspeed_mps=c.airspeed_mps)
        elif c.kind == "altitude":
            ref.set_targets(altitude_m=c.altitude_m)
        elif c.kind == "mission":
            self._stored = c.legs
        else:
            plan = np.array(self._stored) if self._stored else ref.state.mission
            ref.fly(plan, min(c.first, len(plan) - 1))
        self.applied.append((k, c))
        if self.log is not None:
            self.log.write(k, c)
        return f"command: {c.describe()}"


def check_log(path: Path | str, scenario) -> list[tuple[int, Command]]:
    """The commands of a log for ``scenario``'s flight; ValueError (one line) if the file is no
    command log, or has commands for a flight that takes none (a fixed maneuver)."""
    schedule = read_log(path)
    if schedule and not isinstance(getattr(scenario.maneuver, "legs", None), tuple):
        raise ValueError(f"{path}: commands for {scenario.name}, which flies a fixed maneuver; "
                         "only a mission ([[legs]]) takes commands")
    return schedule


class Replay(Commander):
    """The commands of a log (commands.csv), each applied at the step it was flown at."""

    def __init__(self, scenario, reference, path: Path | str):
        super().__init__(scenario, reference)
        self.live = False
        self.schedule = check_log(path, scenario)
        self._next = 0

    def submit(self, command: Command) -> str | None:
        return "refused: this flight replays a command log"

    def due(self, k: int) -> list[Command]:
        out = []
        while self._next < len(self.schedule) and self.schedule[self._next][0] <= k:
            out.append(self.schedule[self._next][1])
            self._next += 1
        return out

    def next_step(self, k: int) -> int | None:
        return self.schedule[self._next][0] if self._next < len(self.schedule) else None


class CommandLog:
    """commands.csv: a row per command applied, written and flushed as it is applied."""

    def __init__(self, path: Path | str):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = self.path.open("w", newline="", encoding="utf-8")
        self._writer = csv.writer(self._file)
        self._writer.writerow(FIELDS)
        self._file.flush()

    def write(self, k: int, c: Command) -> None:
        fields = dataclasses.asdict(c)
        fields["legs"] = json.dumps([list(map(_finite_or_name, row)) for row in c.legs])
        self._writer.writerow([k] + [_cell(fields[name]) for name in FIELDS[1:]])
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def _finite_or_name(v: float):
    return v if math.isfinite(v) else repr(v)  # JSON has no NaN or inf: "nan", "inf"


def _cell(v) -> str:
    return repr(v) if isinstance(v, float) else str(v)


def read_log(path: Path | str) -> list[tuple[int, Command]]:
    """The (step, command) rows of a commands.csv, in step order; ValueError (one line) if it
    is not one."""
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot read a command log ({exc})") from None
    if not rows or tuple(rows[0]) != FIELDS:
        raise ValueError(f"{path}: not a command log (its header must be {','.join(FIELDS)})")
    out = []
    for n, row in enumerate(rows[1:], start=2):
        try:
            values = dict(zip(FIELDS, row, strict=True))
            legs = tuple(tuple(float(v) for v in leg) for leg in json.loads(values["legs"]))
            command = Command(
                kind=values["kind"], first=int(values["first"]), legs=legs,
                **{name: float(values[name]) for name in ("north_m", "east_m", "radius_m",
                                                          "direction", "altitude_m",
                                                          "airspeed_mps")})
            step = int(values["step"])
        except (ValueError, TypeError, json.JSONDecodeError) as exc:
            raise ValueError(f"{path}: line {n} is not a command ({exc})") from None
        if command.kind not in KINDS or step < 0:
            raise ValueError(f"{path}: line {n}: unknown command {command.kind!r} or step {step}")
        out.append((step, command))
    steps = [s for s, _ in out]
    if steps != sorted(steps):
        raise ValueError(f"{path}: the commands are not in step order")
    return out
