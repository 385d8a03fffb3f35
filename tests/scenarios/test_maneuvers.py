"""Maneuver kinds: the registry, a user's own kind flown, and the shipped kinds' commands."""

import math

import numpy as np
import pytest

from flightfaux import scenarios
from flightfaux.apps.flight import fly
from flightfaux.models.tactical_uav.parameters import TacticalUAV
from flightfaux.scenarios.maneuvers import Maneuver, ScenarioError, kinds, register
from flightfaux.scenarios.maneuvers.base import Commands


@register
class Climb(Maneuver, tag="climb"):
    """docs/architecture.md's recipe, as written there."""

    rate_mps: float = 2.0
    start_s: float = 10.0

    def check(self, scenario):
        if not 0 < self.rate_mps <= 5:
            raise ScenarioError(f"{scenario.name}: [maneuver] rate_mps = {self.rate_mps} "
                                "must be in (0, 5]")

    def commands(self, scenario, uav, steps, dt_s):
        f = scenario.flight
        t = np.arange(steps) * dt_s
        h = f.altitude_m + self.rate_mps * np.clip(t - self.start_s, 0.0, None)
        return Commands(np.zeros(steps), np.full(steps, np.radians(f.heading_deg)), h,
                        f.airspeed_mps)


CLIMB = """
[flight]
duration_s = 30
settle_s = 20
[maneuver]
kind = "climb"
rate_mps = 2.0
start_s = 2
"""


def test_a_registered_kind_is_a_scenario_kind_and_flies(tmp_path):
    assert {"coordinated-turn", "straight", "climb"} <= set(kinds())
    s = scenarios.parse(CLIMB, "climb.toml")
    assert isinstance(s.maneuver, Climb) and s.maneuver.rate_mps == 2.0
    summary = fly(s, tmp_path)
    assert summary["completed"], summary["failure"]
    # 2 m/s from 2 s on: the command is 56 m up at 30 s; the autopilot follows it within a few
    # metres (the default weights' altitude loop lags a ramp by about its 2 s time constant).
    rows = np.loadtxt(tmp_path / "telemetry.csv", delimiter=",", skiprows=1)
    cols = (tmp_path / "telemetry.csv").read_text().splitlines()[0].split(",")
    h, h_cmd = rows[:, cols.index("h_m")], rows[:, cols.index("h_cmd_m")]
    assert h_cmd[-1] == pytest.approx(1000.0 + 2.0 * (30.0 - 2.0 - 1 / 20), abs=0.1)
    assert h[-1] - 1000.0 > 45.0 and summary["altitude_error_max_m"] < 10.0


def test_a_kinds_own_check_names_its_key():
    with pytest.raises(ScenarioError, match=r"\[maneuver\] rate_mps = 9.0"):
        scenarios.parse(CLIMB.replace("rate_mps = 2.0", "rate_mps = 9.0"), "climb.toml")


def test_a_kind_is_registered_once():
    class Other(Maneuver, tag="climb"):
        pass

    with pytest.raises(ValueError, match="registered twice"):
        register(Other)
    with pytest.raises(TypeError, match="tag="):
        register(Maneuver)


def test_the_turn_commands_are_the_coordinated_turn():
    s = scenarios.load("coordinated-turn")
    m = s.maneuver
    dt = 1 / 120
    c = m.commands(s, TacticalUAV(), int(30 / dt), dt)
    bank = math.atan(40 ** 2 / (TacticalUAV().g_mps2 * 200))
    assert c.phi_rad[0] == 0.0 and c.phi_rad[-1] == pytest.approx(bank)
    # A left turn banks the other way (a heading that decreases).
    left = s.replace(maneuver={"direction": "left"}).maneuver.commands(s, TacticalUAV(), int(30 / dt), dt)
    assert left.phi_rad[-1] == pytest.approx(-bank) and left.psi_rad[-1] < left.psi_rad[0]
    assert c.events == ((1200, "turn entry: right, radius 200 m, bank 39 deg"),)
    assert np.all(c.h_m == 1000.0) and c.airspeed_mps == 40.0
