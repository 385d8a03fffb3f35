"""What every maneuver kind provides: its keys, checks, commands, events and metrics."""

from __future__ import annotations

from typing import ClassVar, NamedTuple

import msgspec
import numpy as np

from flightfaux.autopilot import dual_loop
from flightfaux.models.tactical_uav.parameters import TacticalUAV
from flightfaux.sim.references import TableReference
from flightfaux.telemetry.columns import FLIGHT_COLUMNS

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

    #: The telemetry's columns for this maneuver; the monitor keeps ``kept_columns`` whole.
    columns = FLIGHT_COLUMNS
    kept_columns: ClassVar[tuple[str, ...]] = ()  # ClassVar: not a [maneuver] key

    def reference(self, scenario, uav: TacticalUAV, rho_kgpm3: float, steps: int, dt_s: float,
                  airspeeds_mps=()):
        """The autopilot's reference for this maneuver and its events: by default the
        :meth:`commands` tabulated with the steady-turn feed-forward of each step.
        ``airspeeds_mps``: those a ground station may command (a table takes no command)."""
        c = self.commands(scenario, uav, steps, dt_s)
        table = dual_loop.reference_table(uav, rho_kgpm3, c.phi_rad, c.psi_rad, c.h_m,
                                          c.airspeed_mps)
        return TableReference(table, dual_loop.REFERENCE_NAMES), c.events

    def metrics(self, setup) -> dict:
        """The kind's own summary metrics from the flight (its :class:`FlightSetup` after the
        run: the monitor, the reference), beyond the common ones."""
        return {}

    def watcher(self, dt_s: float):
        """(columns, fn) for events the rows show as the flight goes, fn(k0, *columns' values)
        -> [(t_s, text, level)]; or None."""

    def params(self) -> dict[str, float]:
        """Numbers a ground station shows as parameters."""
        return {}
