"""[[legs]]: missions parse into their legs, and what cannot be flown is refused before flying,
in one line naming the leg and the key."""

import math
import subprocess
import sys
from pathlib import Path

import pytest

from flightfaux import scenarios
from flightfaux.autopilot import guidance
from flightfaux.geodesy import metres_per_degree
from flightfaux.scenarios import ScenarioError
from flightfaux.scenarios.legs import Orbit, Waypoint, leg_table, min_turn_radius_m
from flightfaux.scenarios.maneuvers.mission import Mission

SHIPPED = Path(__file__).resolve().parents[2] / "scenarios"
FLIGHT = "[flight]\nduration_s = 100\nairspeed_mps = 40\naltitude_m = 1000\n"


def legs(*tables, extra=""):
    return FLIGHT + extra + "".join(
        "[[legs]]\n" + "".join(f"{k} = {v!r}\n" if isinstance(v, str) else f"{k} = {v}\n"
                               for k, v in t.items()) for t in tables)


def parse(text):
    return scenarios.parse(text, "m.toml")


def test_every_shipped_mission_parses_into_its_legs():
    missions = [p for p in sorted(SHIPPED.glob("*.toml")) if "[[legs]]" in p.read_text()]
    assert {p.stem for p in missions} >= {"racetrack", "survey", "orbit-crosswind",
                                          "climbing-turn", "gust-encounter"}
    for path in missions:
        s = scenarios.load(str(path))
        assert isinstance(s.maneuver, Mission) and s.maneuver.legs
        # Every shipped mission says what it shows in its opening comment.
        assert path.read_text().startswith("# ")


def test_the_thesis_maneuver_files_still_fly_a_maneuver():
    s = scenarios.load("coordinated-turn")
    assert s.maneuver.kind == "coordinated-turn"


def test_a_point_given_in_degrees_is_the_same_point_in_metres():
    f = scenarios.load("orbit-crosswind").flight
    north, east = 600.0, -350.0
    m_per_deg = metres_per_degree(f.latitude_deg, f.altitude_m)
    by_degrees = parse(legs(dict(kind="orbit", radius_m=250,
                                 center_lat_deg=f.latitude_deg + north / m_per_deg[0],
                                 center_lon_deg=f.longitude_deg + east / m_per_deg[1])))
    by_metres = parse(legs(dict(kind="orbit", radius_m=250, center_north_m=north,
                                center_east_m=east)))
    a = leg_table(by_degrees, by_degrees.maneuver.legs)[0]
    b = leg_table(by_metres, by_metres.maneuver.legs)[0]
    # Degrees to metres and back through one linear map: round-off of a 1e3 m number.
    assert a[guidance.L_NORTH] == pytest.approx(b[guidance.L_NORTH], abs=1e-9)
    assert a[guidance.L_EAST] == pytest.approx(b[guidance.L_EAST], abs=1e-9)


def test_metres_per_degree_is_the_wgs84_arc_length():
    # At the equator a degree of longitude is 2 pi a / 360 (a = 6378137 m), and a degree of
    # latitude the meridian's radius of curvature there, a (1 - e^2), times pi / 180.
    north, east = metres_per_degree(0.0, 0.0)
    assert east == pytest.approx(2 * math.pi * 6378137.0 / 360.0, rel=1e-12)
    assert north == pytest.approx(math.radians(6378137.0 * (1 - 6.69437999014e-3)), rel=1e-12)


def test_the_leg_table_holds_what_the_guidance_reads():
    s = parse(legs(dict(kind="straight", duration_s=20, altitude_m=1100),
                   dict(kind="turn", radius_m=300, direction="left", angle_deg=90),
                   dict(kind="orbit", center_north_m=1000, center_east_m=0, radius_m=300,
                        turns=2),
                   dict(kind="waypoint", north_m=3000, east_m=500, acceptance_m=40)))
    t = leg_table(s, s.maneuver.legs)
    assert t[:, guidance.L_KIND].tolist() == [guidance.STRAIGHT, guidance.TURN, guidance.ORBIT,
                                             guidance.WAYPOINT]
    assert t[0, guidance.L_DURATION] == 20 and t[0, guidance.L_ALTITUDE] == 1100
    assert math.isnan(t[1, guidance.L_ALTITUDE])  # omitted: the last target is kept
    assert t[1, guidance.L_LAM] == -1 and t[1, guidance.L_ANGLE] == pytest.approx(math.pi / 2)
    assert t[2, guidance.L_ANGLE] == pytest.approx(4 * math.pi)
    assert math.isinf(t[2, guidance.L_DURATION])
    assert t[3, guidance.L_ACCEPT] == 40


R_MIN = min_turn_radius_m(40.0)  # at the guidance's 50 deg: about 137 m


@pytest.mark.parametrize("text, words", [
    (legs(dict(kind="spiral")), "[[legs]] 1 kind = 'spiral'; choose one of straight, turn, "
                                "orbit, waypoint"),
    (legs(dict(kind="straight", duration_s=10, speed=3)),
     "unknown key [[legs]] 1 speed (known: duration_s, airspeed_mps, altitude_m, climb_rate_mps)"),
    (legs(dict(kind="orbit", center_north_m=0, center_east_m=0, radius_m=100)),
     "[[legs]] 1 (orbit): radius_m = 100 at 40 m/s over the ground (40 m/s airspeed + 0 m/s "
     "wind) needs 58 deg of bank, beyond the 50 deg the guidance commands"),
    (legs(dict(kind="orbit", center_north_m=0, center_east_m=0, radius_m=180),
          extra="[atmosphere]\nwind_east_mps = 10\n"),
     "needs 55 deg of bank"),  # 10 m/s of wind: 50 m/s over the ground downwind
    (legs(dict(kind="waypoint", north_m=1000, east_m=0),
          dict(kind="waypoint", north_m=1000, east_m=200)),
     f"[[legs]] 2 (waypoint): the point is 200 m from the last waypoint, closer than twice the "
     f"{R_MIN:.0f} m minimum turn radius at 40 m/s"),
    (legs(dict(kind="straight"), dict(kind="turn", radius_m=300, angle_deg=90)),
     "[[legs]] 1 (straight): only the last leg may run until the flight ends; give this one an "
     "end (duration_s)"),
    (legs(dict(kind="orbit", center_north_m=0, center_east_m=500, radius_m=300),
          dict(kind="straight")),
     "give this one an end (duration_s or turns)"),
    (legs(dict(kind="waypoint", north_m=120e3, east_m=0)),
     "[[legs]] 1 (waypoint): the point is 120 km from the start, beyond 100 km"),
    (legs(dict(kind="waypoint", lat_deg=41.0, lon_deg=32.8)), "km from the start, beyond 100 km"),
    (legs(dict(kind="turn", radius_m=300)), "[[legs]] 1 (turn): angle_deg (the heading change) "
                                            "must be given"),
    (legs(dict(kind="orbit", radius_m=300)), "[[legs]] 1 (orbit): the centre is missing"),
    (legs(dict(kind="orbit", center_north_m=0, center_east_m=0, center_lat_deg=39.9,
               center_lon_deg=32.8, radius_m=300)), "give center_north_m/center_east_m or "
                                                    "center_lat_deg/center_lon_deg, not both"),
    (legs(dict(kind="waypoint", north_m=500)), "[[legs]] 1 (waypoint): north_m and east_m go "
                                               "together"),
    (legs(dict(kind="orbit", center_north_m=0, center_east_m=600, radius_m=300, turns=1,
               duration_s=60)), "give duration_s or turns, not both"),
    (legs(dict(kind="straight", duration_s=math.inf)), "[[legs]] 1 duration_s = inf is not a "
                                                    "finite number"),
    (legs(dict(kind="straight", duration_s=10, airspeed_mps=20)),
     "[[legs]] 1 (straight): airspeed_mps = 20.0 is outside 21.6-83 m/s"),
    (legs(dict(kind="straight", duration_s=10, altitude_m=50)), "altitude_m = 50.0 is outside "
                                                                "100-6000 m"),
    (legs(dict(kind="straight", duration_s=10, climb_rate_mps=20)), "climb_rate_mps = 20.0 "
                                                                    "must be in (0, 8]"),
    (legs(dict(kind="turn", radius_m=300, angle_deg=90, direction="up")),
     "direction = 'up'; choose 'left' or 'right'"),
    (FLIGHT + "[maneuver]\nkind = 'straight'\n[[legs]]\nkind = 'straight'\n",
     "give [maneuver] or [[legs]], not both"),
    ("legs = [1]\n" + FLIGHT, "[[legs]] 1 must be a table"),
])
def test_a_mission_that_cannot_be_flown_is_refused_in_one_line(text, words):
    with pytest.raises(ScenarioError) as err:
        parse(text)
    message = str(err.value)
    assert words in message, message
    assert "\n" not in message


def test_the_command_line_refuses_a_bad_mission_in_one_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(legs(dict(kind="waypoint", north_m=1000, east_m=0),
                         dict(kind="waypoint", north_m=1000, east_m=100)))
    r = subprocess.run([sys.executable, "-m", "flightfaux", "fly", str(path), "--out",
                        str(tmp_path / "out")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert "closer than twice" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists()


def test_an_orbit_and_a_waypoint_know_their_points():
    s = parse(legs(dict(kind="orbit", center_north_m=10, center_east_m=20, radius_m=300,
                        duration_s=30),
                   dict(kind="waypoint", north_m=-500, east_m=700)))
    orbit, waypoint = s.maneuver.legs
    assert isinstance(orbit, Orbit) and orbit.centre(s) == (10.0, 20.0)
    assert isinstance(waypoint, Waypoint) and waypoint.target(s) == (-500.0, 700.0)
