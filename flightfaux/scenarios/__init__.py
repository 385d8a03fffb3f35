"""Flight scenarios: TOML files parsed into frozen, validated structures, and built into flights.

``[flight]``, ``[atmosphere]`` and ``[controller]`` are the same for every flight;
``[maneuver]`` is one of the registered maneuver kinds (:mod:`.maneuvers`).  A bad file
raises :class:`ScenarioError` with one line naming the key.  The shipped scenarios live
in the repository's ``scenarios/`` folder and are found by a bare name (no folder in it);
:func:`flightfaux.scenarios.build.build` turns a scenario into the plant, policy,
reference and recorders of its flight.
"""

from __future__ import annotations

import codecs
import os
from pathlib import Path

from flightfaux.scenarios.maneuvers import Maneuver, ScenarioError, kinds, register
from flightfaux.scenarios.schema import (
    CONTROL_HZ,
    SEVERITIES,
    shown,
    Atmosphere,
    Controller,
    Flight,
    Scenario,
    parse,
    validate,
)

SCENARIO_DIR = Path(__file__).resolve().parents[2] / "scenarios"
# The largest scenario file read: the shipped ones are about 1 kB, a mission of a thousand
# waypoints 100 kB.  A bigger file is a mistake, refused before it is read whole.
MAX_FILE_BYTES = 1 << 20


def _bare(name: str) -> bool:
    """A name with no folder in it: ``coordinated-turn`` or ``coordinated-turn.toml``."""
    return not any(sep and sep in name for sep in (os.sep, os.altsep))


def resolve(name_or_path: str) -> Path:
    """A scenario's file: a path that exists, or a bare name (no folder) in the repository's
    scenarios/ folder.  A path with a folder in it is that file or an error, never a shipped
    scenario of its name."""
    p = Path(name_or_path)
    if p.is_dir():
        raise ScenarioError(f"{shown(name_or_path)}: is a folder, not a scenario file")
    if p.exists():
        return p
    if not _bare(name_or_path):
        raise ScenarioError(f"{shown(name_or_path)}: no such file")
    shipped = SCENARIO_DIR / (p.name if p.suffix == ".toml" else f"{p.name}.toml")
    if shipped.is_file():
        return shipped
    names = sorted(q.stem for q in SCENARIO_DIR.glob("*.toml"))
    raise ScenarioError(f"no scenario {name_or_path!r}: not a file, and not one of "
                        f"{', '.join(names) or '(none shipped)'}")


def read_text(path: Path) -> str:
    """A scenario file's text: UTF-8 (a byte-order mark allowed), at most MAX_FILE_BYTES;
    anything else is a ScenarioError of one line."""
    name = shown(path.name)
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ScenarioError(f"{name}: cannot read it ({exc.strerror or exc})") from None
    if len(data) > MAX_FILE_BYTES:
        raise ScenarioError(f"{name}: is {os.path.getsize(path) / 1e6:.1f} MB; a scenario file "
                            f"is at most {MAX_FILE_BYTES / 1e6:.1f} MB")
    for bom, encoding in ((codecs.BOM_UTF32_LE, "UTF-32"), (codecs.BOM_UTF32_BE, "UTF-32"),
                          (codecs.BOM_UTF16_LE, "UTF-16"), (codecs.BOM_UTF16_BE, "UTF-16")):
        if data.startswith(bom):
            raise ScenarioError(f"{name}: is {encoding} text, not UTF-8 text; save it as UTF-8")
    nul = data.find(b"\x00")
    if nul >= 0:
        raise ScenarioError(f"{name}: is not UTF-8 text (it holds NUL bytes, from byte {nul} "
                            "on: binary, or UTF-16 without its byte-order mark?)")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise ScenarioError(f"{name}: is not UTF-8 text (byte 0x{data[exc.start]:02x} on line "
                            f"{line}); save it as UTF-8") from None


def load(name_or_path: str) -> Scenario:
    path = resolve(name_or_path)
    return parse(read_text(path), shown(path.name))


__all__ = ["CONTROL_HZ", "SCENARIO_DIR", "SEVERITIES", "Atmosphere", "Controller", "Flight",
           "Maneuver", "Scenario", "ScenarioError", "kinds", "load", "parse", "read_text",
           "register", "resolve", "validate"]
