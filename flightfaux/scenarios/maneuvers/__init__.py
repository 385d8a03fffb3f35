"""Maneuver kinds: what a scenario's ``[maneuver]`` asks the aircraft to fly.

A kind is one module holding one :class:`~flightfaux.scenarios.maneuvers.base.Maneuver`
subclass: its keys (the class's fields), their checks, the commands it flies and its
metrics.  :func:`register` makes a kind known by its ``kind`` name; the shipped kinds
register themselves when this package is imported, and a user's own kind does the
same from their code::

    from flightfaux.scenarios.maneuvers import Maneuver, register

    @register
    class Climb(Maneuver, tag="climb"):
        rate_mps: float = 2.0
        ...
"""

from __future__ import annotations

from flightfaux.scenarios.maneuvers.base import Maneuver, ScenarioError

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


from flightfaux.scenarios.maneuvers import coordinated_turn, straight  # noqa: E402,F401

__all__ = ["Maneuver", "ScenarioError", "kinds", "register"]
