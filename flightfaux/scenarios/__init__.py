"""Flight scenarios: TOML files parsed into frozen, validated structures, and built into flights.

``[flight]``, ``[atmosphere]`` and ``[controller]`` are the same for every flight;
``[maneuver]`` is one of the registered maneuver kinds (:mod:`.maneuvers`).  A bad file
raises :class:`ScenarioError` with one line naming the key.  The shipped scenarios live
in the repository's ``scenarios/`` folder and are found by name;
:func:`flightfaux.scenarios.build.build` turns a scenario into the plant, policy,
reference and recorders of its flight.
"""

from __future__ import annotations

from pathlib import Path

from flightfaux.scenarios.maneuvers import Maneuver, ScenarioError, kinds, register
from flightfaux.scenarios.schema import (
    CONTROL_HZ,
    SEVERITIES,
    Atmosphere,
    Controller,
    Flight,
    Scenario,
    parse,
    validate,
)

SCENARIO_DIR = Path(__file__).resolve().parents[2] / "scenarios"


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


__all__ = ["CONTROL_HZ", "SCENARIO_DIR", "SEVERITIES", "Atmosphere", "Controller", "Flight",
           "Maneuver", "Scenario", "ScenarioError", "kinds", "load", "parse", "register",
           "resolve", "validate"]
