"""The registered maneuver kinds, by the name a scenario's ``[maneuver] kind`` gives."""

from __future__ import annotations

from flightfaux.scenarios.maneuvers.base import Maneuver

_KINDS: dict[str, type[Maneuver]] = {}


def register(cls: type[Maneuver]) -> type[Maneuver]:
    """Make ``cls`` a maneuver kind under its tag (``class X(Maneuver, tag="x")``)."""
    tag = cls.__struct_config__.tag
    if not isinstance(tag, str) or not issubclass(cls, Maneuver):
        raise TypeError(f"{cls.__name__}: a maneuver kind subclasses Maneuver with tag='name'")
    if tag in _KINDS and _KINDS[tag] is not cls:
        raise ValueError(f"maneuver kind {tag!r} is registered twice")
    _KINDS[tag] = cls
    return cls


def kinds() -> dict[str, type[Maneuver]]:
    """The registered kinds, by name."""
    return dict(_KINDS)
