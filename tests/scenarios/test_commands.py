"""Commands to a mission flight: refused in one line when the aircraft cannot fly them, flown
from the step they are applied at, logged, and replayed from the log to the bit."""

import math
import subprocess
import sys

import numpy as np
import pytest

from flightfaux import scenarios
from flightfaux.apps.flight import fly
from flightfaux.apps.replay import read_telemetry
from flightfaux.autopilot import guidance
from flightfaux.scenarios.build import build
from flightfaux.scenarios.commands import (Command, CommandLog, Commander, check, read_log)
from flightfaux.scenarios.maneuvers.base import ScenarioError
from flightfaux.sim.sink import Sink

ORBIT = Command("orbit", north_m=900.0, east_m=300.0, radius_m=300.0, direction=-1.0,
                altitude_m=1080.0)
SPEED = Command("speed", airspeed_mps=45.0)


def racetrack(duration_s=70.0):
    return scenarios.load("racetrack").with_overrides(duration_s=duration_s)  # 10 m/s east wind


@pytest.mark.parametrize("command, words", [
    (Command("orbit", north_m=0.0, east_m=0.0, radius_m=20.0),
     "radius_m = 20 at 50 m/s over the ground (40 m/s airspeed + 10 m/s wind) needs 86 deg"),
    (Command("orbit", north_m=200e3, east_m=0.0, radius_m=300.0), "200 km from the start"),
    (Command("orbit", north_m=0.0, east_m=0.0, radius_m=300.0, altitude_m=30.0),
     "altitude 30 m is outside 50 m above the start to 6000 m"),
    (Command("orbit", north_m=math.nan, east_m=0.0, radius_m=300.0), "needs its centre"),
    (Command("speed", airspeed_mps=15.0), "airspeed 15 m/s is outside 25 (stall 18 m/s with "
                                          "margin) to 83 m/s"),
    (Command("speed", airspeed_mps=math.inf), "not finite"),
    (Command("altitude", altitude_m=7000.0), "altitude 7000 m is outside"),
    (Command("jump"), "unknown command 'jump'"),
])
def test_a_command_the_aircraft_cannot_fly_is_refused_in_one_line(command, words):
    with pytest.raises(ScenarioError) as err:
        check(command, racetrack(), 40.0)
    assert words in str(err.value) and "\n" not in str(err.value)


def test_a_speed_that_the_circle_flown_cannot_take_is_refused():
    setup = build(racetrack(), commanded=True)
    c = Commander(setup.scenario, setup.reference)
    assert c.submit(Command("orbit", north_m=0.0, east_m=0.0, radius_m=260.0)) is None
    # 260 m at 40 m/s + 10 m/s wind: 44 deg; at 45 m/s + 10: 50 deg (the limit is 50).
    reason = c.submit(Command("speed", airspeed_mps=46.0))
    assert reason is not None and "at that airspeed the circle flown" in reason
    assert c.submit(Command("speed", airspeed_mps=42.0)) is None
    assert [q.kind for q in c.due(1)] == ["orbit", "speed"]


def test_a_fixed_maneuver_takes_no_command():
    setup = build(scenarios.load("coordinated-turn"), commanded=True)
    reason = Commander(setup.scenario, setup.reference).submit(SPEED)
    assert "fixed maneuver" in reason


class GroundStation(Sink):
    """A ground station in this process: gives its commands once the flight passes their time
    (a stand-in for the MAVLink link, which tests/telemetry flies against a real one)."""

    def __init__(self, plan):
        self.plan, self.answers = list(plan), []

    def bind_commands(self, commander):
        self.commander = commander

    def samples(self, t_s, rows):
        while self.plan and t_s[-1] >= self.plan[0][0]:
            self.answers.append(self.commander.submit(self.plan.pop(0)[1]))


def test_commands_are_flown_logged_and_replayed_to_the_bit(tmp_path):
    gcs = GroundStation([(10.0, ORBIT), (12.0, SPEED), (13.0, Command("orbit", north_m=0.0,
                                                                       east_m=0.0,
                                                                       radius_m=20.0))])
    live = fly(racetrack(), tmp_path / "live", sinks=[gcs])
    assert live["completed"], live["failure"]
    assert gcs.answers[:2] == [None, None] and "needs 86 deg" in gcs.answers[2]
    assert live["commands"]["applied"] == 2
    log = read_log(tmp_path / "live" / "commands.csv")
    assert [repr(c) for _, c in log] == [repr(ORBIT), repr(SPEED)]  # repr: NaN != NaN
    # Applied at the first 0.1 s boundary after the ground station gave them.
    steps = [k for k, _ in log]
    assert all(k % 12 == 0 for k in steps) and 10.0 <= steps[0] / 120 <= 10.3
    assert [e["text"] for e in live["events"] if e["text"].startswith("command: ")] == [
        f"command: {ORBIT.describe()}", f"command: {SPEED.describe()}"]
    # The new plan's legs are named as the commanded plan's, not the scenario's.
    assert "commanded plan 1: leg 1" in [e["text"] for e in live["events"]]
    # The same flight again from the log, no ground station: the same bytes.
    again = fly(racetrack(), tmp_path / "again", commands=tmp_path / "live" / "commands.csv")
    assert again["completed"] and again["commands"]["applied"] == 2
    assert (tmp_path / "live" / "telemetry.csv").read_bytes() == \
        (tmp_path / "again" / "telemetry.csv").read_bytes()
    # What was flown: the new plan from the orbit's step, about its centre at its radius once
    # round half a turn (30 s later), at its altitude, then at the commanded airspeed.
    cols, rows = read_telemetry(tmp_path / "live" / "telemetry.csv")
    c = {name: rows[:, i] for i, name in enumerate(cols)}
    t = c["t_s"]
    assert np.all(c["plan"][t < steps[0] / 120 - 0.05] == 0) and c["plan"][-1] == 1
    late = t > 50.0
    radial = np.hypot(c["north_m"][late] - ORBIT.north_m, c["east_m"][late] - ORBIT.east_m)
    assert np.max(np.abs(radial - ORBIT.radius_m)) <= 15.0  # the orbit bound, at 45 m/s in wind
    assert np.all(np.abs(c["h_m"][late] - 1080.0) <= 5.0)
    assert np.all(np.abs(c["airspeed_mps"][late] - 45.0) <= 1.0)


def test_step_zero_flies_the_scenarios_mission_again():
    setup = build(racetrack(), commanded=True)
    ref = setup.reference
    ref.fly(np.full((1, guidance.LEG_COLUMNS), 0.0))
    assert ref.plan == 1
    y = np.zeros(setup.plant.state.y.size)
    y[1] = 40.0
    ref(0, 0.0, y)
    assert ref.plan == 0 and int(ref.state.g[guidance.G_NLEGS]) == ref.state.mission.shape[0]
    assert np.array_equal(ref.state.legs[:ref.state.mission.shape[0]], ref.state.mission,
                          equal_nan=True)


@pytest.mark.parametrize("text, words", [
    ("t,kind\n1,orbit\n", "not a command log"),
    ("step,kind,north_m,east_m,radius_m,direction,altitude_m,airspeed_mps,first,legs\n"
     "12,orbit,1,2,x,1,nan,nan,0,[]\n", "line 2 is not a command"),
    ("step,kind,north_m,east_m,radius_m,direction,altitude_m,airspeed_mps,first,legs\n"
     "24,speed,nan,nan,nan,1,nan,45,0,[]\n12,speed,nan,nan,nan,1,nan,45,0,[]\n",
     "not in step order"),
])
def test_a_file_that_is_no_command_log_is_refused_in_one_line(tmp_path, text, words):
    path = tmp_path / "c.csv"
    path.write_text(text)
    with pytest.raises(ValueError) as err:
        read_log(path)
    assert words in str(err.value)
    r = subprocess.run([sys.executable, "-m", "flightfaux", "fly", "racetrack", "--commands",
                        str(path), "--out", str(tmp_path / "out")], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2 and words in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


def test_commands_for_a_fixed_maneuver_are_refused_before_flying(tmp_path):
    log = CommandLog(tmp_path / "c.csv")
    log.write(120, SPEED)
    log.close()
    r = subprocess.run([sys.executable, "-m", "flightfaux", "fly", "coordinated-turn",
                        "--commands", str(tmp_path / "c.csv"), "--out", str(tmp_path / "out")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "flies a fixed maneuver" in r.stderr
    assert not (tmp_path / "out").exists()
