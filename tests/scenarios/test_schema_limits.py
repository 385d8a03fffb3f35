"""The limits of a scenario's keys: what is refused in one line naming the key, and what a
value that is accepted is taken as (a heading normalised, a rate in whole control steps)."""

import math

import pytest

from flightfaux import scenarios
from flightfaux.scenarios import ScenarioError
from flightfaux.scenarios.schema import MAX_DURATION_S, SEED_MAX, control_steps

STRAIGHT = "[maneuver]\nkind = 'straight'\n"


def parse(flight="", rest=STRAIGHT):
    return scenarios.parse(f"[flight]\n{flight}\n{rest}", "t.toml")


def refused(flight="", rest=STRAIGHT) -> str:
    with pytest.raises(ScenarioError) as err:
        parse(flight, rest)
    message = str(err.value)
    assert "\n" not in message and message.startswith("t.toml: ")
    return message


@pytest.mark.parametrize("value, words", [
    ("inf", "duration_s = inf is not a finite number"),
    ("nan", "duration_s = nan is not a finite number"),
    ("1e9", "duration_s = 1000000000.0 is beyond"),
    (str(MAX_DURATION_S + 1), "is beyond"),
    ("0.001", "shorter than one control step"),
    ("0.008", "shorter than one control step"),
    ("0", "duration_s must be positive"),
    ("-1", "duration_s must be positive"),
])
def test_a_duration_outside_one_step_to_the_longest_flight_is_refused(value, words):
    assert words in refused(f"duration_s = {value}")


@pytest.mark.parametrize("value", [1 / 120, 0.5, MAX_DURATION_S])
def test_a_duration_from_one_step_to_the_longest_flight_is_accepted(value):
    assert parse(f"duration_s = {value!r}").flight.duration_s == value


def test_a_command_line_duration_is_checked_alike():
    s = scenarios.load("coordinated-turn")
    for value in (1e9, 0.001, math.inf, math.nan):
        with pytest.raises(ScenarioError, match="duration_s"):
            s.with_overrides(duration_s=value)


@pytest.mark.parametrize("value", ["inf", "-inf", "nan"])
def test_a_heading_that_is_not_finite_is_refused(value):
    assert "[flight] heading_deg" in refused(f"heading_deg = {value}")


@pytest.mark.parametrize("given, flown", [
    (0, 0.0), (250, 250.0), (360, 0.0), (720, 0.0), (-90, 270.0), (1e6, 280.0),
    (-0.0, 0.0), (-1e-20, 0.0), (359.5, 359.5), (-720.5, 359.5), (1e300, 1e300 % 360.0),
])
def test_any_finite_heading_is_flown_normalised_into_0_to_360(given, flown):
    h = parse(f"heading_deg = {given!r}").flight.heading_deg
    assert h == flown and 0.0 <= h < 360.0 and math.copysign(1.0, h) == 1.0
    s = scenarios.load("coordinated-turn").replace(flight={"heading_deg": float(given)})
    assert s.flight.heading_deg == flown


@pytest.mark.parametrize("value", [90, -90, 90.0001, -1000])
def test_a_pole_or_beyond_is_refused_with_its_reason(value):
    message = refused(f"latitude_deg = {value}")
    assert f"[flight] latitude_deg = {float(value)}" in message
    assert "-90 < latitude_deg < 90" in message


def test_a_latitude_near_a_pole_is_accepted():
    assert parse("latitude_deg = 89.9").flight.latitude_deg == 89.9


@pytest.mark.parametrize("hz", [50, 7, 0.7, 119, 100])
def test_a_telemetry_rate_not_in_whole_control_steps_is_refused_listing_the_allowed(hz):
    message = refused(f"telemetry_hz = {hz}")
    assert f"[flight] telemetry_hz = {float(hz):g}" in message
    assert "120, 60, 40, 30, 24, 20, 15, 12, 10, 8, 6, 5, 4, 3, 2, 1" in message


@pytest.mark.parametrize("hz, every", [(120, 1), (60, 2), (40, 3), (24, 5), (20, 6), (1, 120),
                                       (0.5, 240), (120 / 7, 7)])
def test_a_telemetry_rate_of_120_over_n_is_a_row_every_n_steps(hz, every):
    s = parse(f"telemetry_hz = {hz!r}")
    assert control_steps(s.flight.telemetry_hz) == every


def test_a_gain_update_rate_not_in_whole_control_steps_is_refused():
    with pytest.raises(ScenarioError, match=r"\[controller\] gain_update_hz = 50 .* 120/n"):
        scenarios.load("coordinated-turn").replace(controller={"gain_update_hz": 50.0})
    s = scenarios.load("coordinated-turn").replace(controller={"gain_update_hz": 2.0})
    assert control_steps(s.controller.gain_update_hz) == 60


@pytest.mark.parametrize("seed", [-1, 0, SEED_MAX + 1, 2 ** 31 - 1, 2 ** 31, 2 ** 40, 2 ** 63 - 1])
def test_a_seed_jsbsim_cannot_tell_apart_is_refused(seed):
    message = refused("", STRAIGHT + f"[atmosphere]\nkind = 'turbulent'\nseed = {seed}\n")
    assert f"[atmosphere] seed = {seed} is outside 1-{SEED_MAX}" in message
    with pytest.raises(ScenarioError, match="seed"):
        scenarios.load("coordinated-turn-turbulent").with_overrides(seed=seed)


@pytest.mark.parametrize("seed", [1, 2, SEED_MAX])
def test_a_seed_jsbsim_tells_apart_is_accepted(seed):
    s = parse("", STRAIGHT + f"[atmosphere]\nkind = 'turbulent'\nseed = {seed}\n")
    assert s.atmosphere.seed == seed


@pytest.mark.parametrize("rest", [
    "[maneuver]\nradius_m = inf\n",
    "[maneuver]\nradius_m = -inf\n",
    "[maneuver]\nradius_m = nan\n",
    "[[legs]]\nkind = 'turn'\nradius_m = inf\nangle_deg = 90\n",
    "[[legs]]\nkind = 'orbit'\ncenter_north_m = 0\ncenter_east_m = 300\nradius_m = inf\n",
])
def test_an_infinite_radius_is_refused_not_written_as_infinity(rest):
    assert "radius_m = " in refused("", rest) and "finite" in refused("", rest)


@pytest.mark.parametrize("airspeed, altitude", [(18, 1000), (18.5, 6000), (24, 6000)])
def test_an_airspeed_below_the_stall_speed_at_its_altitude_is_refused(airspeed, altitude):
    message = refused(f"airspeed_mps = {airspeed}\naltitude_m = {altitude}")
    assert f"[flight] airspeed_mps = {float(airspeed)}" in message and "stall" in message


@pytest.mark.parametrize("airspeed, altitude", [(19, 100), (25, 6000), (83, 6000), (83, 100)])
def test_an_airspeed_above_the_stall_speed_at_its_altitude_is_accepted(airspeed, altitude):
    s = parse(f"airspeed_mps = {airspeed}\naltitude_m = {altitude}")
    assert s.flight.airspeed_mps == airspeed
