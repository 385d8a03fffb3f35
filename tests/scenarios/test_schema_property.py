"""Any TOML value at any key of a scenario: either a ScenarioError of one line, or a scenario
that validates (and, for a few examples a run, flies its first second).  Never another
exception.

Each example starts from a scenario that flies (one of each maneuver kind, of each leg kind,
with gusts, in turbulence) and changes one to three of its keys, or its sections, to values
of every TOML type: ints up to TOML's 64 bits, floats with nan, inf and extremes, strings
(the keys' own words among them), booleans, dates and times, arrays and tables.
"""

from __future__ import annotations

import copy
import datetime as dt
import math

from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from flightfaux import scenarios
from flightfaux.apps.flight import fly
from flightfaux.scenarios import ScenarioError
from flightfaux.scenarios.legs import KINDS as LEG_KINDS
from flightfaux.scenarios.schema import Atmosphere, Controller, Flight, Gust

FLIGHT = {"duration_s": 1.0, "airspeed_mps": 40.0, "altitude_m": 1000.0, "heading_deg": 30.0,
          "latitude_deg": 39.9, "longitude_deg": 32.8, "settle_s": 0.5, "telemetry_hz": 20.0}
UNIFORM = {"kind": "uniform", "severity": "light", "seed": 1, "wind_north_mps": 0.0,
           "wind_east_mps": 2.0, "wind_down_mps": 0.0}
GUST = {"start_s": 0.2, "duration_s": 0.3, "north_mps": 0.0, "east_mps": 3.0, "down_mps": 0.0}
CONTROLLER = {"kind": "sdre", "gain_update_hz": 120.0}
LEGS = {
    "straight": {"kind": "straight", "duration_s": 0.4, "airspeed_mps": 41.0,
                 "altitude_m": 1001.0, "climb_rate_mps": 3.0},
    "turn": {"kind": "turn", "radius_m": 300.0, "direction": "right", "angle_deg": 90.0},
    "orbit": {"kind": "orbit", "center_north_m": 0.0, "center_east_m": 300.0, "radius_m": 300.0,
              "direction": "left", "turns": 1.0},
    "orbit-lat": {"kind": "orbit", "center_lat_deg": 39.9, "center_lon_deg": 32.81,
                  "radius_m": 400.0, "duration_s": 30.0},
    "waypoint": {"kind": "waypoint", "north_m": 500.0, "east_m": 500.0, "acceptance_m": 30.0},
    "waypoint-lat": {"kind": "waypoint", "lat_deg": 39.91, "lon_deg": 32.8},
}


def _doc(maneuver=None, legs=None, atmosphere=UNIFORM, gusts=()):
    doc = {"flight": dict(FLIGHT), "atmosphere": dict(atmosphere), "controller": dict(CONTROLLER)}
    if gusts:
        doc["atmosphere"]["gusts"] = [dict(g) for g in gusts]
    if maneuver is not None:
        doc["maneuver"] = dict(maneuver)
    if legs is not None:
        doc["legs"] = [dict(leg) for leg in legs]
    return doc


BASES = {
    "turn": _doc({"kind": "coordinated-turn", "radius_m": 300.0, "direction": "right",
                  "start_s": 0.2}),
    "straight": _doc({"kind": "straight"}),
    "turbulent": _doc({"kind": "straight"}, atmosphere={**UNIFORM, "kind": "turbulent",
                                                        "severity": "moderate", "seed": 7}),
    "gusts": _doc({"kind": "straight"}, gusts=(GUST, {**GUST, "start_s": 0.6, "east_mps": 0.0,
                                                      "down_mps": -2.0})),
    **{f"legs-{name}": _doc(legs=[{"kind": "straight", "duration_s": 0.3}, leg])
       for name, leg in LEGS.items()},
}

# Every key a section may hold, by where it is in the document (a leg's by its kind).
KEYS = {
    ("flight",): Flight.__struct_fields__,
    ("atmosphere",): tuple(k for k in Atmosphere.__struct_fields__ if k != "gusts") + ("gusts",),
    ("controller",): Controller.__struct_fields__,
    ("atmosphere", "gusts", 0): Gust.__struct_fields__,
}
for kind, cls in scenarios.kinds().items():
    KEYS[("maneuver", kind)] = ("kind", *cls.__struct_fields__)
for kind, cls in LEG_KINDS.items():
    KEYS[("legs", kind)] = ("kind", *cls.__struct_fields__)

WORDS = ["", "left", "right", "uniform", "turbulent", "none", "light", "moderate", "severe",
         "extreme", "sdre", "fpre", "lqr", "pid", "straight", "turn", "orbit", "waypoint",
         "coordinated-turn", "mission", "kind", "Right", "1", "nan", "a\nb", "é", "\x7f",
         "\U0001f6e9"]
NUMBERS = [0, 1, -1, 2, 0.5, -0.0, 1 / 120, 0.008, 18, 18.5, 20, 21.6, 25, 40, 60, 83, 84, 90,
           -90, 89.999999, 100, 119, 120, 121, 180, -180, 360, 720, 1000, 3600, 6000, 6001,
           21600, 1e9, 2 ** 31 - 2, 2 ** 31 - 1, 2 ** 31, 2 ** 53 + 1, 2 ** 63 - 1, -2 ** 63,
           1e-300, 5e-324, 1e300, 1.7976931348623157e308]

scalars = st.one_of(
    st.integers(min_value=-2 ** 63, max_value=2 ** 63 - 1),
    st.integers(min_value=-100, max_value=10_000),
    st.floats(),
    st.floats(min_value=-1e4, max_value=1e4),
    st.sampled_from(NUMBERS),
    st.sampled_from([float(n) for n in NUMBERS]),
    st.sampled_from([math.nan, math.inf, -math.inf]),
    st.sampled_from(WORDS),
    st.text(max_size=12),
    st.booleans(),
    st.dates(),
    st.times(),
    st.datetimes(),
    st.datetimes(timezones=st.just(dt.timezone.utc)),
)
values = st.recursive(
    scalars, lambda inner: st.lists(inner, max_size=3)
    | st.dictionaries(st.sampled_from(["kind", "start_s", "duration_s", "x", "", "a b"])
                      | st.text(max_size=6), inner, max_size=3),
    max_leaves=5)


def _toml_str(s: str) -> str:
    out = []
    for ch in s:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        return ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return _toml_str(v)
    if isinstance(v, (dt.datetime, dt.date, dt.time)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_str(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def to_toml(doc: dict) -> str:
    """The document as TOML: top-level values first (the legs, inline), then each table's keys
    inline (gusts as an array of inline tables)."""
    tables = {k: v for k, v in doc.items() if isinstance(v, dict)}
    lines = [f"{_toml_str(k)} = {_toml_value(v)}" for k, v in doc.items() if k not in tables]
    for name, table in tables.items():
        lines.append(f"[{_toml_str(name)}]")
        lines += [f"{_toml_str(k)} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


@st.composite
def documents(draw, value_strategy=values):
    """A base scenario with one to three keys (or whole sections) changed or removed."""
    doc = copy.deepcopy(BASES[draw(st.sampled_from(sorted(BASES)))])
    for _ in range(draw(st.integers(1, 3))):
        where = draw(st.sampled_from(["key"] * 8 + ["section", "extra"]))
        if where == "section":  # a whole section (or the legs) replaced or removed
            name = draw(st.sampled_from(["flight", "maneuver", "atmosphere", "controller",
                                         "legs", "weather"]))
            if draw(st.booleans()):
                doc.pop(name, None)
            else:
                doc[name] = draw(value_strategy)
            continue
        tables = _tables(doc)
        if not tables:
            continue
        place, table = draw(st.sampled_from(tables))
        if where == "extra":
            table[draw(st.text(max_size=8))] = draw(value_strategy)
            continue
        key = draw(st.sampled_from(KEYS[place]))
        if draw(st.integers(0, 5)) == 0:
            table.pop(key, None)
        else:
            table[key] = draw(value_strategy)
    return doc


def _tables(doc):
    """(place in KEYS, the table) of each table in the document that is still a table."""
    out = []
    for name in ("flight", "atmosphere", "controller"):
        if isinstance(doc.get(name), dict):
            out.append(((name,), doc[name]))
    maneuver = doc.get("maneuver")
    if isinstance(maneuver, dict) and _kind(maneuver) in scenarios.kinds():
        out.append((("maneuver", maneuver["kind"]), maneuver))
    for leg in doc.get("legs", []) if isinstance(doc.get("legs"), list) else []:
        if isinstance(leg, dict) and _kind(leg) in LEG_KINDS:
            out.append((("legs", leg["kind"]), leg))
    atmosphere = doc.get("atmosphere")
    gusts = atmosphere.get("gusts") if isinstance(atmosphere, dict) else None
    for gust in gusts if isinstance(gusts, list) else []:
        if isinstance(gust, dict):
            out.append((("atmosphere", "gusts", 0), gust))
    return out


def _kind(table: dict):
    kind = table.get("kind")
    return kind if isinstance(kind, str) else None


def parsed(doc):
    """The scenario of ``doc``, or None when refused in one line; any other exception fails."""
    text = to_toml(doc)
    try:
        s = scenarios.parse(text, "p.toml")
    except ScenarioError as exc:
        message = str(exc)
        assert message.startswith("p.toml: ") and len(message.splitlines()) == 1, (message, text)
        assert "\r" not in message and "\n" not in message, (message, text)
        return None
    scenarios.validate(s)  # what parse returns validates again
    assert 0.0 <= s.flight.heading_deg < 360.0
    return s


def test_the_bases_parse_and_their_keys_are_all_known():
    for name, doc in BASES.items():
        assert parsed(doc) is not None, name


@settings(max_examples=3000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(documents())
def test_any_value_at_any_key_is_a_scenario_or_one_line(doc):
    parsed(doc)


# Values a scenario may well hold: more of these parse, so that some fly.
plausible = st.one_of(st.sampled_from(NUMBERS), st.sampled_from([float(n) for n in NUMBERS]),
                      st.floats(min_value=-100, max_value=1000), st.sampled_from(WORDS))


@settings(max_examples=20, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(documents(plausible))
def test_a_scenario_that_validates_flies_its_first_second(doc):
    s = parsed(doc)
    assume(s is not None)
    try:
        s = s.replace(flight={"duration_s": 1.0})
    except ScenarioError as exc:  # something that lies beyond the first second
        assert len(str(exc).splitlines()) == 1
        assume(False)
    summary = fly(s)
    if not summary["completed"]:
        # Turbulence or a gust may take an airspeed near the stall below it: the aircraft's
        # own failure, reported as such.  In still air a scenario that validates flies.
        air = s.atmosphere.kind == "turbulent" or s.atmosphere.gusts
        assert air and summary["failure"].split(": ", 1)[1].startswith(("stalled", "departed")), (
            summary["failure"], to_toml(doc))
