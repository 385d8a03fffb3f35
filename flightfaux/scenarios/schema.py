"""A flight scenario: TOML sections decoded into frozen, typed structures, then checked.

Every key is known, typed and range-checked before anything flies; a bad file
raises :class:`ScenarioError` with one line naming the key.  ``[maneuver]`` is one of
the registered maneuver kinds (:mod:`flightfaux.scenarios.maneuvers`), chosen by its
``kind``; the other sections are the same for every kind.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from typing import Union, get_type_hints

import msgspec

from flightfaux.models.tactical_uav.parameters import isa_density_kgpm3
from flightfaux.scenarios import maneuvers
from flightfaux.scenarios.legs import KINDS as LEG_KINDS
from flightfaux.scenarios.legs import AnyLeg
from flightfaux.scenarios.maneuvers.base import UAV, Maneuver, ScenarioError
from flightfaux.scenarios.maneuvers.mission import Mission

CONTROL_HZ = 120.0  # the autopilot's default rate and JSBSim's step
# The weight sets a scenario may name (flightfaux.autopilot.dual_loop.WEIGHT_SETS) and the
# control rate each flies at unless [controller] control_hz says otherwise.  "thesis" is
# (7.46)-(7.49) with R2,out's block on p q r read as 1.5e3 I3: its fastest pole, the inner
# loop's -1645 rad/s, needs |lambda| dt well below 1 in a sampled loop, 0.27 at 6 kHz, and it
# flies.  "thesis-printed" is the set as printed (outer poles to -4.5e3 rad/s), with which the
# dual loop itself is unstable and departs at any rate (docs/decisions.md, "The thesis's weights").
DEFAULT_CONTROL_HZ = {"flightfaux": CONTROL_HZ, "thesis": 6000.0, "thesis-printed": 6000.0}
WEIGHT_SETS = tuple(DEFAULT_CONTROL_HZ)
# The fastest control rate: JSBSim steps once a control step, and a flight keeps every
# step's commands and metrics in memory (MAX_STEPS below).
MAX_CONTROL_HZ = 20000.0
# The longest flight: 6 h.  A flight holds its commands and its metrics' samples for every
# control step in memory, about 65 kB per second flown (230 MB an hour, measured), and writes
# about 11 kB of telemetry.csv per second at 20 Hz: 6 h is 1.4 GB and 230 MB; a day would be
# 5.6 GB, more than many machines have.  1e9 s is a mistake, refused.
MAX_DURATION_S = 6 * 3600.0
# Turbulence seeds, each flying turbulence of its own.  JSBSim hands the seed (a double) to
# an int property and seeds std::default_random_engine (minstd_rand0, x <- 16807 x mod
# 2^31 - 1) with it: 0 and 2^31 - 1 seed as 1 does, and every seed from 2^31 up overflows the
# int to -2^31, which seeds as 1 again (JSBSIM_SEED_MIN to _MAX are the seeds it tells
# apart).  Of those, s and 2^31 - 1 - s start the generator at x and -x: their turbulence is
# the same, mirrored (correlation -1, tested).  1 to 2^30 - 1 holds no such pair.
SEED_MIN, SEED_MAX = 1, 2 ** 30 - 1
# lqr: the SDRE law with its gains solved once, at the trim of the initial condition.
CONTROLLERS = ("sdre", "fpre", "lqr")
SEVERITIES = ("light", "moderate", "severe")
# A gust's wind at most half the UAV's 40 m/s cruise (20 m/s, as the steady wind's): one from
# behind leaves 20 m/s of airspeed, just above the 18 m/s stall.
GUST_MAX_MPS = 0.5 * UAV.cruise_speed_mps
DEFAULT_MANEUVER = "coordinated-turn"


class Section(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    pass


class Flight(Section):
    duration_s: float = 120.0
    airspeed_mps: float = 40.0
    altitude_m: float = 1000.0
    heading_deg: float = 0.0
    latitude_deg: float = 39.9
    longitude_deg: float = 32.8
    settle_s: float | None = None  # default: the maneuver's (20 s after a turn begins)
    telemetry_hz: float = 20.0


class Gust(Section):
    """One [[atmosphere.gusts]] table: the wind vector (NED, towards) as one 1-cosine pulse from
    start_s over duration_s, strongest at its middle (MIL-F-8785C's discrete gust)."""

    start_s: float
    duration_s: float
    north_mps: float = 0.0
    east_mps: float = 0.0
    down_mps: float = 0.0


class Atmosphere(Section):
    kind: str = "uniform"
    severity: str = "light"
    seed: int = 1
    wind_north_mps: float = 0.0
    wind_east_mps: float = 0.0
    wind_down_mps: float = 0.0
    gusts: tuple[Gust, ...] = ()  # in uniform air too: a gust is not turbulence


class Controller(Section):
    kind: str = "sdre"
    gain_update_hz: float | None = None  # default: every control step
    weights: str = "flightfaux"
    control_hz: float | None = None      # default: the weight set's, DEFAULT_CONTROL_HZ

    @property
    def rate_hz(self) -> float:
        """The control rate flown: control_hz, or the weight set's default."""
        return self.control_hz if self.control_hz is not None else DEFAULT_CONTROL_HZ.get(
            self.weights, CONTROL_HZ)

    @property
    def update_hz(self) -> float:
        """The SDRE gains' update rate flown: gain_update_hz, or every control step."""
        return self.gain_update_hz if self.gain_update_hz is not None else self.rate_hz


SECTIONS = {"flight": Flight, "maneuver": Maneuver, "atmosphere": Atmosphere,
            "controller": Controller}


class Scenario(msgspec.Struct, frozen=True):
    name: str
    flight: Flight
    maneuver: Maneuver
    atmosphere: Atmosphere
    controller: Controller

    @property
    def bank_deg(self) -> float:
        """The steepest bank the maneuver asks for at the flight's airspeed."""
        return self.maneuver.bank_deg(self)

    @property
    def atmosphere_wind_mps(self) -> float:
        """The steady wind's speed over the ground (horizontal), m/s."""
        return math.hypot(self.atmosphere.wind_north_mps, self.atmosphere.wind_east_mps)

    @property
    def settle_s(self) -> float:
        """When the metrics start: [flight] settle_s (within the flight), or the maneuver's
        default, which a short flight may end before (then it has no metrics, and says so)."""
        f = self.flight
        return f.settle_s if f.settle_s is not None else self.maneuver.default_settle_s

    def replace(self, **sections) -> Scenario:
        """This scenario with some keys changed, ``section={key: value}``, and checked again."""
        changed = {name: msgspec.structs.replace(getattr(self, name), **keys)
                   for name, keys in sections.items()}
        s = msgspec.structs.replace(self, **changed)
        validate(s)
        return _normalised(s)

    def with_overrides(self, *, controller=None, atmosphere=None, duration_s=None, seed=None,
                       weights=None, control_hz=None):
        """The scenario with command-line overrides applied and checked again.  A gain update
        every control step stays every step when the weights or control_hz change the rate."""
        sections: dict[str, dict] = {}
        c = self.controller
        keys = {k: v for k, v in (("kind", controller), ("weights", weights),
                                  ("control_hz", control_hz)) if v is not None}
        if keys:
            sections["controller"] = keys
            if weights is not None or control_hz is not None:
                rate = msgspec.structs.replace(c, **keys).rate_hz
                if c.gain_update_hz == c.rate_hz and rate != c.rate_hz:
                    keys["gain_update_hz"] = None
        if atmosphere is not None or seed is not None:
            sections["atmosphere"] = {k: v for k, v in (("kind", atmosphere), ("seed", seed))
                                      if v is not None}
        if duration_s is not None:
            sections["flight"] = {"duration_s": float(duration_s)}
        return self.replace(**sections)

    @property
    def control_hz(self) -> float:
        """The control rate, and JSBSim's: [controller] control_hz or the weights' default."""
        return self.controller.rate_hz

    @property
    def steps(self) -> int:
        """Control steps of the flight."""
        return int(round(self.flight.duration_s * self.control_hz))


def control_steps(hz: float, control_hz: float = CONTROL_HZ) -> int:
    """Control steps per period of a rate that validates (control_hz / n Hz: n)."""
    return int(round(control_hz / hz))


def _whole_steps(hz: float, control_hz: float) -> bool:
    """Whether ``hz`` is the control rate over a whole number n of steps, control_hz / n, with
    n at most the steps of the longest flight (a row, or an update, at least once a flight)."""
    if not 0 < hz <= control_hz:
        return False
    n = control_hz / hz
    return n <= MAX_STEPS and abs(n - round(n)) <= 1e-9 * n


# A flight's memory goes with its steps (see MAX_DURATION_S): the longest flight at 120 Hz.
MAX_STEPS = int(MAX_DURATION_S * CONTROL_HZ)


def _rates(control_hz: float) -> str:
    """The rates of a whole number of control steps that are whole numbers of hertz."""
    whole = ", ".join(f"{control_hz / n:g}" for n in range(1, int(control_hz) + 1)
                      if control_hz % n == 0)
    return f"choose {control_hz:g}/n Hz for a whole n up to {MAX_STEPS}: {whole}, ..."


def _normalised(s: Scenario) -> Scenario:
    """``s`` with a finite heading as its equivalent in [0, 360) (720 flies as 0, -90 as 270)."""
    h = s.flight.heading_deg
    if not math.isfinite(h):
        return s  # validate refuses it
    h = h % 360.0 + 0.0  # + 0.0: -0.0 is 0.0
    if h >= 360.0:  # a tiny negative heading: -1e-20 % 360 = 360.0
        h = 0.0
    return msgspec.structs.replace(s, flight=msgspec.structs.replace(s.flight, heading_deg=h))


def _check(cond: bool, where: str, message: str):
    if not cond:
        raise ScenarioError(f"{where}: {message}")


def validate(s: Scenario) -> None:
    """Refuse what the aircraft cannot fly or the program cannot honour; one line naming the key."""
    w = s.name
    f, a, c = s.flight, s.atmosphere, s.controller
    legs = getattr(s.maneuver, "legs", ())
    for label, section in ((None, f), (None, s.maneuver), (None, a), (None, c),
                           *((f"[[legs]] {i + 1}", leg) for i, leg in enumerate(legs))):
        for key in section.__struct_fields__:
            value = getattr(section, key)
            _check(not isinstance(value, float) or math.isfinite(value), w,
                   f"{label or '[' + _section_name(section) + ']'} {key} = {value} is not a "
                   "finite number")
    _check(c.weights in WEIGHT_SETS, w, f"[controller] weights = {c.weights!r}; choose one of "
           f"{', '.join(WEIGHT_SETS)}")
    _check(c.control_hz is None or 1.0 <= c.control_hz <= MAX_CONTROL_HZ, w,
           f"[controller] control_hz = {c.control_hz} is outside 1-{MAX_CONTROL_HZ:g} Hz")
    hz = c.rate_hz
    _check(f.duration_s > 0, w, f"[flight] duration_s must be positive, got {f.duration_s}")
    _check(f.duration_s >= 1.0 / hz, w, f"[flight] duration_s = {f.duration_s} is "
           f"shorter than one control step (1/{hz:g} s)")
    _check(f.duration_s <= MAX_DURATION_S, w, f"[flight] duration_s = {f.duration_s} is beyond "
           f"the longest flight, {MAX_DURATION_S:g} s ({MAX_DURATION_S / 3600:g} h)")
    _check(f.duration_s * hz <= MAX_STEPS, w, f"[flight] duration_s = {f.duration_s} at "
           f"{hz:g} Hz is {f.duration_s * hz:.0f} control steps, beyond the longest flight's "
           f"{MAX_STEPS} (each step is kept in memory): at most {MAX_STEPS / hz:g} s")
    _check(100.0 <= f.altitude_m <= 6000.0, w, f"[flight] altitude_m = {f.altitude_m} is outside "
           f"100-6000 m")
    stall = _stall_speed_mps(f.altitude_m)
    _check(f.airspeed_mps > stall, w, f"[flight] airspeed_mps = {f.airspeed_mps} is at or below "
           f"the {UAV.stall_speed_mps:g} m/s stall speed (at sea level; {stall:.1f} m/s true "
           f"airspeed at {f.altitude_m:g} m, in thinner air)")
    _check(f.airspeed_mps <= UAV.max_speed_mps, w, f"[flight] airspeed_mps = {f.airspeed_mps} is "
           f"above the {UAV.max_speed_mps:g} m/s maximum speed")
    _check(-90.0 < f.latitude_deg < 90.0, w, f"[flight] latitude_deg = {f.latitude_deg} is not "
           "a latitude off the poles (at a pole north, east and the heading are undefined, and "
           "JSBSim refuses it): give -90 < latitude_deg < 90")
    _check(-180.0 <= f.longitude_deg <= 180.0, w, f"[flight] longitude_deg = {f.longitude_deg} is "
           f"not a longitude")
    _check(f.settle_s is None or 0 <= f.settle_s < f.duration_s, w,
           f"[flight] settle_s = {f.settle_s} must lie within the flight (0 to duration_s)")
    _check(_whole_steps(f.telemetry_hz, hz), w, f"[flight] telemetry_hz = {f.telemetry_hz:g} is "
           f"not a row every whole number of {hz:g} Hz control steps; {_rates(hz)}")
    _check(a.kind in ("uniform", "turbulent"), w,
           f"[atmosphere] kind = {a.kind!r}; choose 'uniform' or 'turbulent'")
    _check(a.severity in SEVERITIES, w,
           f"[atmosphere] severity = {a.severity!r}; choose one of {', '.join(SEVERITIES)}")
    _check(SEED_MIN <= a.seed <= SEED_MAX, w, f"[atmosphere] seed = {a.seed} is outside "
           f"{SEED_MIN}-{SEED_MAX} (2^30 - 1): JSBSim flies 0, and every seed from 2^31 - 1 up, "
           "as seed 1, and a seed s from 2^30 on as seed 2^31 - 1 - s mirrored")
    for key in ("wind_north_mps", "wind_east_mps", "wind_down_mps"):
        _check(abs(getattr(a, key)) <= 20.0, w, f"[atmosphere] {key} = {getattr(a, key)} exceeds "
               f"20 m/s")
    _check_gusts(s)
    _check(c.kind in CONTROLLERS, w, f"[controller] kind = {c.kind!r}; choose one of "
           f"{', '.join(CONTROLLERS)}")
    _check(c.gain_update_hz is None or _whole_steps(c.gain_update_hz, hz), w,
           f"[controller] gain_update_hz = {c.update_hz:g} is not an update every whole "
           f"number of {hz:g} Hz control steps; {_rates(hz)}")
    _check(c.kind == "sdre" or c.update_hz == hz, w,
           "[controller] gain_update_hz applies to SDRE only; FPRE propagates P every step "
           "and LQR solves it once")
    s.maneuver.check(s)  # last: a maneuver's checks take the rest as checked (the wind)


def _stall_speed_mps(altitude_m: float) -> float:
    """The true airspeed of the UAV's stall at ``altitude_m``: its stall speed at sea level,
    an equivalent airspeed, in air of the altitude's ISA density (JSBSim cannot trim below)."""
    rho = isa_density_kgpm3(altitude_m)
    return UAV.stall_speed_mps * math.sqrt(isa_density_kgpm3(0.0) / rho)


def _check_gusts(s: Scenario) -> None:
    """Each [[atmosphere.gusts]] within the flight and below GUST_MAX_MPS, and one at a time:
    JSBSim flies one cosine gust at a time and samples it up to its end, so the next starts
    at least one control step later (as JSBSimAircraft.set_gusts counts steps)."""
    w, dt, flight_s = s.name, 1.0 / s.control_hz, s.flight.duration_s
    gusts = s.atmosphere.gusts
    for n, g in enumerate(gusts, 1):
        at = f"[[atmosphere.gusts]] {n}:"
        for key in g.__struct_fields__:
            value = getattr(g, key)
            _check(math.isfinite(value), w, f"{at} {key} = {value} is not a finite number")
        _check(g.duration_s > 0, w, f"{at} duration_s = {g.duration_s} must be positive")
        _check(g.start_s >= 0, w, f"{at} start_s = {g.start_s} must be >= 0")
        _check(g.start_s + g.duration_s <= flight_s, w, f"{at} start_s + duration_s = "
               f"{g.start_s + g.duration_s:g} s is beyond the flight's duration_s = {flight_s:g} s")
        magnitude = math.hypot(g.north_mps, g.east_mps, g.down_mps)
        _check(magnitude > 0, w, f"{at} north_mps, east_mps and down_mps are all 0: no gust")
        _check(magnitude <= GUST_MAX_MPS, w, f"{at} its wind of {magnitude:g} m/s exceeds "
               f"{GUST_MAX_MPS:g} m/s, half the UAV's {UAV.cruise_speed_mps:g} m/s cruise (from "
               "behind, a gust takes that much airspeed away)")
    by_start = sorted(enumerate(gusts, 1), key=lambda item: item[1].start_s)
    for (m, a), (n, b) in zip(by_start, by_start[1:]):
        end_k = round(a.start_s / dt) + round(a.duration_s / dt)
        _check(round(b.start_s / dt) > end_k, w, f"[[atmosphere.gusts]] {n}: start_s = "
               f"{b.start_s:g} is within gust {m} (JSBSim flies one gust at a time); start it at "
               f"{(end_k + 1) * dt:g} s or later")


def _section_name(section) -> str:
    return next(name for name, cls in SECTIONS.items() if isinstance(section, cls))


_AT = re.compile(r" - at `\$\.?([\w.\[\]]*)`$")
_ITEM = re.compile(r" - at `\$\.(\w+)\[(\d+)\]")  # e.g. gusts[1].start_s: in [[atmosphere.gusts]]


def _decode(section: str, cls, table, where: str, label: str | None = None, kinds=None):
    """A TOML table as the section's structure; msgspec's complaint rephrased to name the key
    (``label``: how messages name the table, "[section]" by default; ``kinds``: the names
    its ``kind`` may take, the maneuvers' by default)."""
    label = label or f"[{section}]"
    if not isinstance(table, dict):
        raise ScenarioError(f"{where}: {label} must be a table")
    try:
        return msgspec.convert(table, cls)
    except msgspec.ValidationError as exc:
        text = str(exc)
        item = _ITEM.search(text)
        inner = (getattr(get_type_hints(cls).get(item.group(1)), "__args__", (None,))[0]
                 if item and isinstance(cls, type) else None)
        if isinstance(inner, type) and issubclass(inner, msgspec.Struct):
            # in a table of an array of tables: that table's own complaint, by its place
            name, i = item.group(1), int(item.group(2))
            _decode(f"{section}.{name}", inner, table[name][i], where,
                    f"[[{section}.{name}]] {i + 1}")
        if text.startswith("Object contains unknown field"):
            kinds = cls.__args__ if hasattr(cls, "__args__") else (cls,)
            known = [k for kind in kinds if table.get("kind", kind_tag(kind)) == kind_tag(kind)
                     for k in kind.__struct_fields__]
            # Named from the table, not from msgspec's text: a key may hold any character.
            extra = next((k for k in table if k not in known and k != "kind"), "")
            raise ScenarioError(f"{where}: unknown key {label} {toml_key(extra)} "
                                f"(known: {', '.join(known)})") from None
        at = _AT.search(text)
        key = at.group(1) if at else ""
        message = shown(text[:at.start()] if at else text)
        if key == "kind":
            raise ScenarioError(f"{where}: {label} kind = {table.get('kind')!r}; choose one of "
                                f"{', '.join(kinds or maneuvers.kinds())}") from None
        place = f"{label} {key}" if key else label  # no key: the table's own (a missing key)
        raise ScenarioError(f"{where}: {place}: {message[0].lower()}{message[1:]}") from None


def toml_key(key: str) -> str:
    """A key as TOML writes it: bare, or quoted (escaped: one line whatever it holds)."""
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key)


def shown(text: str) -> str:
    """``text`` fit for a one-line message: as it is when printable, else quoted and escaped."""
    return text if text.isprintable() else json.dumps(text)


def kind_tag(cls) -> str | None:
    return cls.__struct_config__.tag


def parse(text: str, name: str) -> Scenario:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{name}: not valid TOML ({exc})") from None
    unknown = set(data) - set(SECTIONS) - {"legs"}
    if unknown:
        raise ScenarioError(f"{name}: unknown section [{toml_key(sorted(unknown)[0])}] "
                            f"(known: {', '.join(SECTIONS)}, [[legs]])")
    table = data.get("maneuver", {})
    if isinstance(table, dict):
        table = {"kind": DEFAULT_MANEUVER, **table}
    parts = {sec: _decode(sec, cls, data.get(sec, {}), name) for sec, cls in SECTIONS.items()
             if sec != "maneuver"}
    kinds = tuple(maneuvers.kinds().values())
    if "legs" in data:
        parts["maneuver"] = _mission(data, name)
    else:
        parts["maneuver"] = _decode("maneuver", Union[kinds] if len(kinds) > 1 else kinds[0],
                                    table, name)
    s = Scenario(name=name, **parts)
    validate(s)
    # After the checks, so that what is wrong in the sections given is said first.
    if not {"flight", "maneuver", "legs"} & set(data):
        raise ScenarioError(f"{name}: has no [flight], [maneuver] or [[legs]]: nothing to fly")
    return _normalised(s)


def _mission(data: dict, name: str) -> Mission:
    """The ``[[legs]]`` of a scenario as its mission."""
    tables = data["legs"]
    if "maneuver" in data:
        raise ScenarioError(f"{name}: give [maneuver] or [[legs]], not both")
    if not isinstance(tables, list) or not tables:
        raise ScenarioError(f"{name}: [[legs]] must be one or more tables")
    return Mission(legs=tuple(
        _decode("legs", AnyLeg, table, name, f"[[legs]] {i + 1}", tuple(LEG_KINDS))
        for i, table in enumerate(tables)))
