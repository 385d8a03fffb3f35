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

from flightfaux.scenarios.maneuvers import coordinated_turn, straight  # noqa: F401 - they register
from flightfaux.scenarios.maneuvers.base import Maneuver, ScenarioError
from flightfaux.scenarios.maneuvers.registry import kinds, register

__all__ = ["Maneuver", "ScenarioError", "kinds", "register"]
