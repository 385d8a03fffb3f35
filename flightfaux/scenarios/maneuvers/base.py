"""What every maneuver kind provides: its keys, checks, commands, events and metrics."""

from __future__ import annotations

from typing import NamedTuple

import msgspec
import numpy as np

from flightfaux.models.tactical_uav.parameters import TacticalUAV

#: The aircraft every scenario flies: its limits bound what a scenario may ask.
UAV = TacticalUAV()


class ScenarioError(ValueError):
    """A scenario that cannot be flown; the message is one line naming the key."""


class Commands(NamedTuple):
    """What a maneuver asks for at each control step: bank, heading, altitude, airspeed.

    ``events``: (step, text) of the maneuver's moments (a turn's entry), for the sinks.
    """

    phi_rad: np.ndarray
    psi_rad: np.ndarray
    h_m: np.ndarray
    airspeed_mps: float
    events: tuple[tuple[int, str], ...] = ()


class Maneuver(msgspec.Struct, frozen=True, forbid_unknown_fields=True, tag_field="kind"):
    """Base of the maneuver kinds; a kind's fields are its ``[maneuver]`` keys."""

    #: When the metrics start by default (20 s after the maneuver's onset).
    @property
    def default_settle_s(self) -> float:
        return 20.0

    @property
    def kind(self) -> str:
        return self.__struct_config__.tag

    def check(self, scenario) -> None:
        """Raise ScenarioError (one line naming the key) for what cannot be flown."""

    def bank_deg(self, scenario) -> float:
        """The steepest bank this maneuver commands at the scenario's airspeed."""
        return 0.0

    def commands(self, scenario, uav: TacticalUAV, steps: int, dt_s: float) -> Commands:
        raise NotImplementedError(f"maneuver {self.kind!r} must implement commands")

    def metrics(self, monitor) -> dict:
        """The kind's own summary metrics from the flight's monitor (beyond the common ones)."""
        return {}

    def params(self) -> dict[str, float]:
        """Numbers a ground station shows as parameters."""
        return {}
