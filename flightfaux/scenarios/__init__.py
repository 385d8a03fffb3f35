"""Flight scenarios: TOML files parsed into frozen, validated dataclasses.

Every key is known, typed and range-checked before anything flies; a bad file
raises :class:`ScenarioError` with one line naming the key.  The shipped
scenarios live in the repository's ``scenarios/`` folder and are found by name.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields, replace
from pathlib import Path

G0_MPS2 = 9.80665
STALL_MPS = 18.0       # Table 7.1
MAX_SPEED_MPS = 83.0   # Table 7.1
MAX_BANK_DEG = 60.0    # load factor 2: the most this airframe is flown at here (see docs/decisions.md)
SEVERITIES = ("light", "moderate", "severe")
SCENARIO_DIR = Path(__file__).resolve().parents[2] / "scenarios"


class ScenarioError(ValueError):
    """A scenario that cannot be flown; the message is one line naming the key."""


@dataclass(frozen=True)
class Flight:
    duration_s: float = 120.0
    airspeed_mps: float = 40.0
    altitude_m: float = 1000.0
    heading_deg: float = 0.0
    latitude_deg: float = 39.9
    longitude_deg: float = 32.8
    settle_s: float | None = None  # default: 20 s after the turn begins
    telemetry_hz: float = 20.0


@dataclass(frozen=True)
class Maneuver:
    kind: str = "coordinated-turn"
    radius_m: float = 200.0
    direction: str = "right"
    start_s: float = 10.0


@dataclass(frozen=True)
class Atmosphere:
    kind: str = "uniform"
    severity: str = "light"
    seed: int = 1
    wind_north_mps: float = 0.0
    wind_east_mps: float = 0.0
    wind_down_mps: float = 0.0


@dataclass(frozen=True)
class Controller:
    kind: str = "sdre"
    gain_update_hz: float = 120.0


@dataclass(frozen=True)
class Scenario:
    name: str
    flight: Flight
    maneuver: Maneuver
    atmosphere: Atmosphere
    controller: Controller

    @property
    def bank_deg(self) -> float:
        """Bank of the level coordinated turn: tan(phi) = V^2 / (g R)."""
        if self.maneuver.kind != "coordinated-turn":
            return 0.0
        V = self.flight.airspeed_mps
        return math.degrees(math.atan(V * V / (G0_MPS2 * self.maneuver.radius_m)))

    @property
    def settle_s(self) -> float:
        f = self.flight
        if f.settle_s is not None:
            return f.settle_s
        return min(self.maneuver.start_s + 20.0, f.duration_s)

    def with_overrides(self, *, controller=None, atmosphere=None, duration_s=None, seed=None):
        """The scenario with command-line overrides applied and checked again."""
        s = self
        if controller is not None:
            s = replace(s, controller=replace(s.controller, kind=controller))
        if atmosphere is not None:
            s = replace(s, atmosphere=replace(s.atmosphere, kind=atmosphere))
        if duration_s is not None:
            s = replace(s, flight=replace(s.flight, duration_s=float(duration_s)))
        if seed is not None:
            s = replace(s, atmosphere=replace(s.atmosphere, seed=int(seed)))
        validate(s)
        return s


SECTIONS = {"flight": Flight, "maneuver": Maneuver, "atmosphere": Atmosphere, "controller": Controller}


def _typed(section: str, cls, table: dict, where: str):
    if not isinstance(table, dict):
        raise ScenarioError(f"{where}: [{section}] must be a table")
    known = {f.name: f for f in fields(cls)}
    values = {}
    for key, value in table.items():
        if key not in known:
            raise ScenarioError(f"{where}: unknown key [{section}] {key} "
                                f"(known: {', '.join(known)})")
        default = getattr(cls(), key)
        expected = type(default) if default is not None else float
        if expected is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if expected is int and isinstance(value, bool) or not isinstance(value, expected):
            raise ScenarioError(f"{where}: [{section}] {key} must be {expected.__name__}, "
                                f"got {type(value).__name__} {value!r}")
        values[key] = value
    return cls(**values)


def _check(cond: bool, where: str, message: str):
    if not cond:
        raise ScenarioError(f"{where}: {message}")


def validate(s: Scenario) -> None:
    """Refuse what the aircraft cannot fly or the program cannot honour; one line naming the key."""
    w = s.name
    f, m, a, c = s.flight, s.maneuver, s.atmosphere, s.controller
    _check(f.duration_s > 0, w, f"[flight] duration_s must be positive, got {f.duration_s}")
    _check(f.airspeed_mps >= STALL_MPS, w, f"[flight] airspeed_mps = {f.airspeed_mps} is below "
           f"the {STALL_MPS:g} m/s stall speed")
    _check(f.airspeed_mps <= MAX_SPEED_MPS, w, f"[flight] airspeed_mps = {f.airspeed_mps} is above "
           f"the {MAX_SPEED_MPS:g} m/s maximum speed")
    _check(100.0 <= f.altitude_m <= 6000.0, w, f"[flight] altitude_m = {f.altitude_m} is outside "
           f"100-6000 m")
    _check(-90.0 <= f.latitude_deg <= 90.0, w, f"[flight] latitude_deg = {f.latitude_deg} is not "
           f"a latitude")
    _check(-180.0 <= f.longitude_deg <= 180.0, w, f"[flight] longitude_deg = {f.longitude_deg} is "
           f"not a longitude")
    _check(f.settle_s is None or 0 <= f.settle_s < f.duration_s, w,
           f"[flight] settle_s = {f.settle_s} must lie within the flight (0 to duration_s)")
    _check(0 < f.telemetry_hz <= 120.0, w, f"[flight] telemetry_hz = {f.telemetry_hz} must be in "
           f"(0, 120] (at most every control step)")
    _check(m.kind in ("coordinated-turn", "straight"), w,
           f"[maneuver] kind = {m.kind!r}; choose 'coordinated-turn' or 'straight'")
    _check(m.direction in ("left", "right"), w,
           f"[maneuver] direction = {m.direction!r}; choose 'left' or 'right'")
    _check(m.radius_m > 0, w, f"[maneuver] radius_m must be positive, got {m.radius_m}")
    _check(0 <= m.start_s < f.duration_s, w, f"[maneuver] start_s = {m.start_s} must lie within "
           f"the flight")
    bank = s.bank_deg
    _check(bank <= MAX_BANK_DEG, w, f"[maneuver] radius_m = {m.radius_m} at {f.airspeed_mps} m/s "
           f"needs {bank:.0f} deg of bank, beyond the aircraft's {MAX_BANK_DEG:g} deg")
    n_load = 1.0 / math.cos(math.radians(bank))
    _check(f.airspeed_mps >= STALL_MPS * math.sqrt(n_load) * 1.2, w,
           f"[maneuver] radius_m = {m.radius_m} at {f.airspeed_mps} m/s: the {bank:.0f} deg bank "
           f"raises the stall speed to {STALL_MPS * math.sqrt(n_load):.1f} m/s, too close")
    _check(a.kind in ("uniform", "turbulent"), w,
           f"[atmosphere] kind = {a.kind!r}; choose 'uniform' or 'turbulent'")
    _check(a.severity in SEVERITIES, w,
           f"[atmosphere] severity = {a.severity!r}; choose one of {', '.join(SEVERITIES)}")
    _check(a.seed >= 0, w, f"[atmosphere] seed must be >= 0, got {a.seed}")
    for key in ("wind_north_mps", "wind_east_mps", "wind_down_mps"):
        _check(abs(getattr(a, key)) <= 20.0, w, f"[atmosphere] {key} = {getattr(a, key)} exceeds "
               f"20 m/s")
    _check(c.kind in ("sdre", "fpre"), w, f"[controller] kind = {c.kind!r}; choose 'sdre' or 'fpre'")
    _check(0 < c.gain_update_hz <= 120.0, w, f"[controller] gain_update_hz = {c.gain_update_hz} "
           f"must be in (0, 120]")
    _check(c.kind == "sdre" or c.gain_update_hz == 120.0, w,
           "[controller] gain_update_hz applies to SDRE only; FPRE propagates P every step")


def parse(text: str, name: str) -> Scenario:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{name}: not valid TOML ({exc})") from None
    unknown = set(data) - set(SECTIONS)
    if unknown:
        raise ScenarioError(f"{name}: unknown section [{sorted(unknown)[0]}] "
                            f"(known: {', '.join(SECTIONS)})")
    parts = {sec: _typed(sec, cls, data.get(sec, {}), name) for sec, cls in SECTIONS.items()}
    s = Scenario(name=name, **parts)
    validate(s)
    return s


def resolve(name_or_path: str) -> Path:
    """A scenario's file: a path that exists, or a name in the repository's scenarios/ folder."""
    p = Path(name_or_path)
    if p.is_file():
        return p
    shipped = SCENARIO_DIR / (p.name if p.suffix == ".toml" else f"{p.name}.toml")
    if shipped.is_file():
        return shipped
    names = sorted(q.stem for q in SCENARIO_DIR.glob("*.toml"))
    raise ScenarioError(f"no scenario {name_or_path!r}: not a file, and not one of "
                        f"{', '.join(names) or '(none shipped)'}")


def load(name_or_path: str) -> Scenario:
    path = resolve(name_or_path)
    return parse(path.read_text(), path.name)
