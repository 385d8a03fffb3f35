"""The registered maneuver kinds, by the name a scenario's ``[maneuver] kind`` gives."""

from __future__ import annotations

from flightfaux.scenarios.maneuvers.base import Maneuver

_KINDS: dict[str, type[Maneuver]] = {}


def register(cls: type[Maneuver]) -> type[Maneuver]:
    """Make ``cls`` a maneuver kind under its tag (``class X(Maneuver, tag="x")``)."""
    tag = getattr(getattr(cls, "__struct_config__", None), "tag", None)
    # Without tag=, msgspec names the tag after the class: a kind must be given its name.
    if (not isinstance(cls, type) or not issubclass(cls, Maneuver) or cls is Maneuver
            or not isinstance(tag, str) or tag == cls.__name__):
        raise TypeError(f"{getattr(cls, '__name__', cls)}: a maneuver kind subclasses Maneuver "
                        "with tag='name'")
    if tag in _KINDS and _KINDS[tag] is not cls:
        raise ValueError(f"maneuver kind {tag!r} is registered twice")
    _KINDS[tag] = cls
    return cls


def kinds() -> dict[str, type[Maneuver]]:
    """The registered kinds, by name."""
    return dict(_KINDS)
