"""Scenario files: every key typed and checked, a bad one refused in one line that names it."""

import pytest

from flightfaux import scenarios
from flightfaux.scenarios import ScenarioError


@pytest.mark.parametrize("body, words", [
    ("[flight]\nwingspan = 3\n", "unknown key [flight] wingspan (known: duration_s"),
    ("[maneuver]\nkind = 'straight'\nradius_m = 100\n", "unknown key [maneuver] radius_m"),
    ("[maneuver]\nkind = 'loop'\n", "[maneuver] kind = 'loop'; choose one of coordinated-turn"),
    ("[flight]\nduration_s = 'long'\n", "[flight] duration_s: expected `float`, got `str`"),
    ("[atmosphere]\nseed = true\n", "[atmosphere] seed: expected `int`, got `bool`"),
    ("[atmosphere]\nseed = 2.5\n", "[atmosphere] seed: expected `int`, got `float`"),
    ("[flight]\nduration_s = inf\n", "[flight] duration_s = inf is not a finite number"),
    ("[flight]\nairspeed_mps = 10\n", "below the 18 m/s stall speed"),
    ("[maneuver]\nradius_m = 100\n[flight]\nairspeed_mps = 60\n", "needs 75 deg of bank"),
    ("[weather]\nkind = 'rain'\n", "unknown section [weather]"),
    ("flight = 3\n", "[flight] must be a table"),
    ("[flight\n", "not valid TOML"),
])
def test_a_bad_file_is_one_line_naming_the_key(body, words):
    with pytest.raises(ScenarioError) as err:
        scenarios.parse(body, "bad.toml")
    message = str(err.value)
    assert words in message and "\n" not in message and message.startswith("bad.toml: ")


def test_defaults_and_ints_for_floats():
    s = scenarios.parse("[flight]\nduration_s = 60\n[maneuver]\nradius_m = 300\n", "ok.toml")
    assert s.flight.duration_s == 60.0 and isinstance(s.flight.duration_s, float)
    assert s.maneuver.kind == "coordinated-turn" and s.maneuver.radius_m == 300.0
    assert s.settle_s == 30.0  # 20 s after the turn begins at 10 s


def test_replace_checks_again():
    s = scenarios.load("coordinated-turn")
    assert s.replace(flight={"duration_s": 30.0}).flight.duration_s == 30.0
    with pytest.raises(ScenarioError, match="duration_s must be positive"):
        s.replace(flight={"duration_s": -1.0})
    with pytest.raises(ScenarioError, match="choose one of sdre, fpre, lqr"):
        s.with_overrides(controller="pid")
