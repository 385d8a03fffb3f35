"""A ground station in the loop: real flights of shipped missions commanded over MAVLink by a
pymavlink ground station in another process (tests/telemetry/ground_station.py) and by
headless MAVProxy, and what the vehicle answers, flies, logs and counts."""

from __future__ import annotations

import json
import math
import queue
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from flightfaux import scenarios
from flightfaux.apps.flight import fly
from flightfaux.apps.replay import read_telemetry
from flightfaux.geodesy import metres_per_degree
from flightfaux.scenarios.commands import read_log
from flightfaux.sim.sink import Sink
from flightfaux.telemetry.mavlink_sink import MavlinkSink, mavlink, mavutil

STATION = Path(__file__).with_name("ground_station.py")
NAN = math.nan
R = mavlink  # result and command constants
ACCEPTED, DENIED, UNSUPPORTED = R.MAV_RESULT_ACCEPTED, R.MAV_RESULT_DENIED, R.MAV_RESULT_UNSUPPORTED
START_LAT, START_LON = 39.9, 32.8
DT_S = 1.0 / 120.0


class Pace(Sink):
    """Holds a flight to ``factor`` times real time, so that a ground station in another process
    has the wall time to talk to it (the flight itself is not changed)."""

    def __init__(self, factor: float):
        self.factor, self.origin = factor, None

    def samples(self, t_s, rows):
        t, now = float(t_s[-1]), time.monotonic()
        if self.origin is None:
            self.origin = (t, now)
        delay = self.origin[1] + (t - self.origin[0]) / self.factor - now
        if delay > 0:
            time.sleep(delay)


def degE7(north_m: float, east_m: float, altitude_m: float) -> tuple[int, int]:
    """Latitude and longitude (degE7) of a point north and east of the start, as the scenario
    code places it (metres per degree at the start's latitude and the flight's altitude)."""
    m = metres_per_degree(START_LAT, altitude_m)
    return round((START_LAT + north_m / m[0]) * 1e7), round((START_LON + east_m / m[1]) * 1e7)


def converse(tmp: Path, port: int, steps: list[dict], flight) -> tuple[object, dict]:
    """Run ``steps`` in a ground station process while ``flight()`` flies; (its value, what the
    station recorded)."""
    script, out = tmp / "station-script.json", tmp / "station.json"
    script.write_text(json.dumps(steps))
    proc = subprocess.Popen([sys.executable, str(STATION), str(port), str(script), str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        assert line.strip() == "ready", proc.stderr.read()
        value = flight()
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    recorded = json.loads(out.read_text())
    return value, recorded


def fly_paced(name: str, duration_s: float, out: Path, port: int, factor: float, **sink) -> dict:
    scenario = scenarios.load(name).with_overrides(duration_s=duration_s)
    return fly(scenario, out, sinks=[MavlinkSink(f"udpout:127.0.0.1:{port}", **sink), Pace(factor)])


def messages(recorded: dict, kind: str, start: int = 0, stop: int | None = None) -> list[dict]:
    return [m for m in recorded["messages"][start:stop] if m["msg"] == kind]


def step(recorded: dict, i: int):
    """Step i's result and the messages that arrived while it ran."""
    marks = recorded["marks"]
    return recorded["results"][i + 1], recorded["messages"][marks[i + 1]:marks[i + 2]]


def column(cols, rows, name):
    return rows[:, cols.index(name)]


def commands_of(run: Path) -> list:
    return read_log(run / "commands.csv")


# ---- an orbit and a speed change, and what is refused or ignored ------------------------------

CENTRE_N, CENTRE_E, ORBIT_R, ORBIT_ALT, SPEED = 1500.0, 500.0, 350.0, 1100.0, 45.0
COMMANDED_S = 150.0


def _commanded_steps():
    lat, lon = degE7(CENTRE_N, CENTRE_E, 1000.0)
    orbit = R.MAV_CMD_DO_ORBIT
    speed = R.MAV_CMD_DO_CHANGE_SPEED
    return [
        # 0: a left orbit (negative radius) about a point, in COMMAND_INT's degE7
        {"do": "command", "kind": "int", "command": orbit, "frame": R.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
         "params": [-ORBIT_R, NAN, NAN, 0, lat, lon, ORBIT_ALT]},
        # 1: a faster airspeed
        {"do": "command", "command": speed, "params": [0, SPEED, -1, 0, 0, 0, 0]},
        # 2-4: refused by the envelope: a 20 m circle, a ground speed, a stall speed
        {"do": "command", "command": orbit, "params": [20, NAN, 0, 0, NAN, NAN, NAN]},
        {"do": "command", "command": speed, "params": [1, 30, -1, 0, 0, 0, 0]},
        {"do": "command", "command": speed, "params": [0, 15, -1, 0, 0, 0, 0]},
        # 5, 6: another system's command, and one for another vehicle: no answer
        {"do": "command", "command": orbit, "sysid": 42, "timeout": 0.5,
         "params": [777, NAN, 0, 0, NAN, NAN, NAN]},
        {"do": "command", "command": speed, "target": [7, 1], "timeout": 0.5, "params": [0, 30, -1, 0, 0, 0, 0]},
        # 7-9: requests
        {"do": "command", "command": R.MAV_CMD_REQUEST_MESSAGE, "params": [148, 0, 0, 0, 0, 0, 0]},
        {"do": "command", "command": R.MAV_CMD_REQUEST_MESSAGE, "params": [242, 0, 0, 0, 0, 0, 0]},
        {"do": "command", "command": R.MAV_CMD_REQUEST_MESSAGE, "params": [9999, 0, 0, 0, 0, 0, 0]},
        {"do": "sleep", "s": 1.0},  # 10: the bucket refills
        # 11-15: arming and modes: the state the vehicle is in is accepted, nothing else
        {"do": "command", "command": R.MAV_CMD_COMPONENT_ARM_DISARM, "params": [1, 0, 0, 0, 0, 0, 0]},
        {"do": "command", "command": R.MAV_CMD_COMPONENT_ARM_DISARM, "params": [0, 21196, 0, 0, 0, 0, 0]},
        {"do": "command", "command": R.MAV_CMD_DO_SET_MODE, "params": [1, 15, 0, 0, 0, 0, 0]},
        {"do": "command", "command": R.MAV_CMD_DO_SET_MODE, "params": [1, 0, 0, 0, 0, 0, 0]},
        {"do": "send", "type": "SET_MODE", "fields": [1, 1, 0], "reply": "COMMAND_ACK",
         "where": {"command": R.MAVLINK_MSG_ID_SET_MODE}},
        # 16: a command this vehicle does not know
        {"do": "command", "command": 31000, "params": [0] * 7},
        # 17: parameters are read-only
        {"do": "send", "type": "PARAM_SET", "fields": [1, 1, "R1_in_0", 99.0, R.MAV_PARAM_TYPE_REAL32],
         "reply": "PARAM_VALUE", "where": {"param_id": "R1_in_0"}},
        # 18: the scenario's own mission, as items
        {"do": "download"},
        {"do": "end"},
    ]


@pytest.fixture(scope="module")
def commanded(tmp_path_factory, free_port):
    out = tmp_path_factory.mktemp("commanded")
    p = free_port()
    summary, recorded = converse(out, p, _commanded_steps(),
                                 lambda: fly_paced("orbit-crosswind", COMMANDED_S, out / "run", p, 15.0))
    return out / "run", summary, recorded


def test_accepted_commands_are_acked_to_the_sender(commanded):
    _, _, recorded = commanded
    assert recorded["results"][0], "the flight's telemetry never arrived"
    for i in (0, 1):
        ack = step(recorded, i)[0]["ack"]
        assert ack is not None and ack["result"] == ACCEPTED, ack
        assert (ack["target_system"], ack["target_component"]) == (255, 190)
        assert (ack["sys"], ack["comp"]) == (1, 1)


@pytest.mark.parametrize("i, words", [
    (2, "radius_m = 20 at 55 m/s over the ground (45 m/s airspeed + 10 m/s wind) needs 86 deg of bank"),
    (3, "speed type 1 (SPEED_TYPE_GROUNDSPEED) is not supported"),
    (4, "airspeed 15 m/s is outside 25 (stall"),
])
def test_what_the_envelope_refuses_is_denied_with_the_reason(commanded, i, words):
    result = step(commanded[2], i)[0]
    assert result["ack"] is not None and result["ack"]["result"] == DENIED
    assert any(words in t for t in _joined(result["texts"])), result["texts"]


def _joined(texts: list[str]) -> list[str]:
    """STATUSTEXT chunks (50 characters each) joined back into the lines they were cut from."""
    out, line = [], ""
    for t in texts:
        line += t
        if len(t) < 50:
            out.append(line)
            line = ""
    return out + ([line] if line else [])


def test_the_orbit_and_the_speed_are_flown(commanded):
    run, summary, _ = commanded
    assert summary["completed"]
    cols, rows = read_telemetry(run / "telemetry.csv")
    t = column(cols, rows, "t_s")
    late = t >= COMMANDED_S - 40.0
    n, e = column(cols, rows, "north_m")[late], column(cols, rows, "east_m")[late]
    distance = np.hypot(n - CENTRE_N, e - CENTRE_E)
    assert abs(distance.mean() - ORBIT_R) < 15.0 and np.abs(distance - ORBIT_R).max() < 40.0
    bearing = np.unwrap(np.arctan2(e - CENTRE_E, n - CENTRE_N))
    assert bearing[-1] < bearing[0] - 1.0  # counter-clockwise seen from above: a left orbit
    assert np.abs(column(cols, rows, "airspeed_mps")[late] - SPEED).max() < 1.5
    assert np.abs(column(cols, rows, "h_m")[late] - ORBIT_ALT).max() < 10.0


def test_commands_csv_holds_what_was_accepted_and_nothing_else(commanded):
    run, summary, _ = commanded
    log = commands_of(run)
    assert [c.kind for _, c in log] == ["orbit", "speed"]
    orbit, speed = log[0][1], log[1][1]
    assert (orbit.radius_m, orbit.direction, orbit.altitude_m) == (ORBIT_R, -1.0, ORBIT_ALT)
    assert abs(orbit.north_m - CENTRE_N) < 0.02 and abs(orbit.east_m - CENTRE_E) < 0.02  # degE7
    assert speed.airspeed_mps == SPEED
    assert all(step * DT_S < 20.0 for step, _ in log)  # applied early in the flight


def test_another_system_or_target_is_ignored_and_counted(commanded):
    run, summary, recorded = commanded
    for i in (5, 6):
        assert step(recorded, i)[0]["ack"] is None
    stats = json.loads((run / "summary.json").read_text())["commands"]
    assert stats["ignored_other_sysid"] >= 1 and stats["ignored_other_target"] >= 1
    assert stats["applied"] == 2 and stats["accepted"] >= 2 and stats["refused"] >= 3
    assert summary["commands"] == stats


def test_requests_are_answered(commanded):
    recorded = commanded[2]
    (version, seen), (home, seen_home), (unknown, _) = (step(recorded, i) for i in (7, 8, 9))
    assert version["ack"]["result"] == ACCEPTED and unknown["ack"]["result"] == UNSUPPORTED
    [v] = [m for m in seen if m["msg"] == "AUTOPILOT_VERSION"]
    want = R.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | R.MAV_PROTOCOL_CAPABILITY_COMMAND_INT | R.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    assert v["capabilities"] == want
    ack = next(i for i, m in enumerate(seen_home) if m["msg"] == "COMMAND_ACK")
    assert seen_home[ack + 1]["msg"] == "HOME_POSITION"  # right after its ACK (and at 1 Hz too)
    h = seen_home[ack + 1]
    assert (h["latitude"], h["longitude"], h["altitude"]) == (399000000, 328000000, 0)


def test_home_and_in_the_air_stream_at_1_hz(commanded):
    recorded = commanded[2]
    homes, states = messages(recorded, "HOME_POSITION"), messages(recorded, "EXTENDED_SYS_STATE")
    assert len(homes) >= COMMANDED_S - 5 and len(states) >= COMMANDED_S - 5  # 1 Hz of sim time
    assert {(h["latitude"], h["longitude"], h["altitude"]) for h in homes} == {(399000000, 328000000, 0)}
    assert {(s["landed_state"], s["vtol_state"]) for s in states} == {
        (R.MAV_LANDED_STATE_IN_AIR, R.MAV_VTOL_STATE_UNDEFINED)}


def test_arming_and_modes_are_answered_for_the_one_state(commanded):
    recorded = commanded[2]
    results = [step(recorded, i)[0]["ack"]["result"] for i in (11, 12, 13, 14)]
    assert results == [ACCEPTED, DENIED, DENIED, ACCEPTED]
    assert any("cannot disarm in the air" in t for t in _joined(step(recorded, 12)[0]["texts"]))
    assert any("the vehicle has one mode" in t for t in _joined(step(recorded, 13)[0]["texts"]))
    set_mode = step(recorded, 15)[0]["reply"]
    assert set_mode is not None and set_mode["result"] == ACCEPTED
    assert step(recorded, 16)[0]["ack"]["result"] == UNSUPPORTED


def test_parameters_are_read_only(commanded):
    result = step(commanded[2], 17)[0]
    assert result["reply"]["param_value"] == 1.0  # R1_in_0 as flown, unchanged
    assert any("parameters are read-only" in t for t in _joined(result["texts"]))


def test_the_scenario_s_mission_downloads_as_items(commanded):
    download = step(commanded[2], 18)[0]
    assert download["count"] == 1
    [item] = download["items"]
    lat, lon = degE7(600.0, 0.0, 1000.0)
    assert item["command"] == R.MAV_CMD_NAV_LOITER_UNLIM and item["param3"] == 250.0
    assert (item["x"], item["y"], item["z"]) == (lat, lon, 1000.0)


def test_a_replay_of_commands_csv_flies_the_same_telemetry(commanded, tmp_path):
    run, _, _ = commanded
    r = subprocess.run([sys.executable, "-m", "flightfaux", "fly", "orbit-crosswind", "--duration",
                        f"{COMMANDED_S:g}", "--commands", str(run / "commands.csv"), "--out", str(tmp_path),
                        "--no-figures"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "telemetry.csv").read_bytes() == (run / "telemetry.csv").read_bytes()
    assert (tmp_path / "commands.csv").read_bytes() == (run / "commands.csv").read_bytes()


# ---- a mission uploaded, started and flown -----------------------------------------------------

MISSION_S = 150.0
POINTS = ((1200.0, 0.0), (1200.0, 900.0), (300.0, 900.0), (300.0, 1800.0))


def _mission_items():
    """Six items: a speed change, a waypoint, a speed change, three waypoints."""
    wp = [degE7(n, e, 800.0) for n, e in POINTS]
    glob, misn = R.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, R.MAV_FRAME_MISSION
    waypoint, speed = R.MAV_CMD_NAV_WAYPOINT, R.MAV_CMD_DO_CHANGE_SPEED
    return [[misn, speed, 0, 42.0, -1, 0, 0, 0, 0],
            [glob, waypoint, 0, 30.0, 0, NAN, *wp[0], 850.0],
            [misn, speed, 0, 45.0, -1, 0, 0, 0, 0],
            [glob, waypoint, 0, 30.0, 0, NAN, *wp[1], 850.0],
            [glob, waypoint, 0, 30.0, 0, NAN, *wp[2], 850.0],
            [glob, waypoint, 0, 30.0, 0, NAN, *wp[3], 850.0]]


def _mission_steps():
    items = _mission_items()
    low = [list(items[1])]
    low[0][-1] = 30.0  # a waypoint at 30 m
    land = [[R.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, R.MAV_CMD_NAV_LAND, 0, 0, 0, 0, *degE7(500, 0, 800), 0]]
    return [
        {"do": "upload", "items": low},                     # 0: refused, the reason says which item
        {"do": "upload", "items": land},                    # 1: an item this vehicle cannot fly
        {"do": "upload", "items": items, "legacy": True},   # 2: MISSION_ITEM, float lat/lon
        {"do": "upload", "items": items},                   # 3: MISSION_ITEM_INT: the one flown
        {"do": "download"},                                 # 4
        {"do": "command", "command": R.MAV_CMD_MISSION_START, "params": [0, 0, 0, 0, 0, 0, 0]},  # 5
        {"do": "until", "type": "MISSION_ITEM_REACHED", "count": 4, "timeout": 60},  # 6
        {"do": "end"},
    ]


@pytest.fixture(scope="module")
def mission(tmp_path_factory, free_port):
    out = tmp_path_factory.mktemp("mission")
    p = free_port()
    summary, recorded = converse(out, p, _mission_steps(),
                                 lambda: fly_paced("survey", MISSION_S, out / "run", p, 15.0))
    return out / "run", summary, recorded


def test_a_refused_mission_gets_an_error_and_the_reason(mission):
    recorded = mission[2]
    low, land = step(recorded, 0)[0], step(recorded, 1)[0]
    assert low["ack"] == R.MAV_MISSION_INVALID
    assert any("altitude_m = 30.0 is outside 100-6000 m" in t and "is mission item 0" in t
               for t in _joined(low["texts"])), low["texts"]
    assert land["ack"] == R.MAV_MISSION_UNSUPPORTED
    assert any("MAV_CMD_NAV_LAND is not supported" in t for t in _joined(land["texts"]))


def test_an_upload_requests_every_item_in_order_and_is_accepted(mission):
    recorded = mission[2]
    for i in (2, 3):
        result = step(recorded, i)[0]
        assert result["ack"] == R.MAV_MISSION_ACCEPTED and result["requested"] == list(range(6))
    requests = [m for m in step(recorded, 3)[1] if m["msg"] == "MISSION_REQUEST_INT"]
    assert {(m["target_system"], m["target_component"]) for m in requests} == {(255, 190)}


def test_the_download_returns_the_upload(mission):
    download = step(mission[2], 4)[0]
    assert download["count"] == 6
    for sent, got in zip(_mission_items(), download["items"]):
        frame, command, p1, p2, p3, p4, x, y, z = sent
        assert (got["frame"], got["command"], got["x"], got["y"], got["z"]) == (frame, command, x, y, z)
        assert (got["param1"], got["param2"], got["param3"]) == (p1, p2, p3)


def test_the_mission_is_started_and_each_waypoint_reached_in_order(mission):
    run, summary, recorded = mission
    assert summary["completed"]
    assert step(recorded, 5)[0]["ack"]["result"] == ACCEPTED
    assert step(recorded, 6)[0] == 4
    assert [m["seq"] for m in messages(recorded, "MISSION_ITEM_REACHED")] == [1, 3, 4, 5]
    ours = [m for m in messages(recorded, "MISSION_CURRENT") if m["total"] == 6]
    seqs = [m["seq"] for i, m in enumerate(ours) if i == 0 or m["seq"] != ours[i - 1]["seq"]]
    assert seqs == [1, 3, 4, 5] and ours[-1]["mission_state"] == R.MISSION_STATE_COMPLETE
    assert len(ours) >= 40  # 1 Hz of sim time while the mission flies
    log = commands_of(run)
    assert [c.kind for _, c in log] == ["mission", "mission", "start"] and log[-1][1].first == 0


def test_the_telemetry_flies_the_uploaded_mission(mission):
    run = mission[0]
    cols, rows = read_telemetry(run / "telemetry.csv")
    n, e = column(cols, rows, "north_m"), column(cols, rows, "east_m")
    distance = np.array([np.hypot(n - pn, e - pe) for pn, pe in POINTS])
    # in order; the corners cut by the guidance's fillets (a 90 deg turn of radius r passes
    # r (sqrt 2 - 1) inside its point), the last point passed within its acceptance radius
    assert np.all(np.diff(distance.argmin(axis=1)) > 0)
    assert np.all(distance[:-1].min(axis=1) < 200.0) and distance[-1].min() <= 30.0
    plan, leg = column(cols, rows, "plan"), column(cols, rows, "leg")
    cmd = column(cols, rows, "airspeed_cmd_mps")
    assert cmd[(plan == 1) & (leg == 0)].max() == pytest.approx(42.0)
    assert cmd[(plan == 1) & (leg == 3)].max() == pytest.approx(45.0)
    assert np.abs(column(cols, rows, "h_m")[(plan == 1) & (leg >= 2)] - 850.0).max() < 10.0


# ---- junk, floods and the rate limit ----------------------------------------------------------

JUNK_REQUESTS = 30


def _flood_steps():
    read = lambda index: {"do": "send", "type": "PARAM_REQUEST_READ", "fields": [1, 1, "", index]}  # noqa: E731
    return [
        {"do": "raw", "hex": "fdff"},                    # 0: a 2-byte junk datagram ...
        {**read(1), "repeat": JUNK_REQUESTS},            # 1: ... then 30 requests of 16 bytes each
        {"do": "sleep", "s": 0.7},                       # 2
        {"do": "flood", "n": 5000, "seconds": 1.0},      # 3
        {"do": "sleep", "s": 0.5},                       # 4
        *[read(i) for i in range(10)],                   # 5-14: a batch after the flood
        {"do": "command", "command": R.MAV_CMD_REQUEST_MESSAGE, "params": [148, 0, 0, 0, 0, 0, 0]},  # 15
        {"do": "sleep", "s": 1.2},                       # 16
        {"do": "burst", "n": 30, "command": R.MAV_CMD_DO_CHANGE_SPEED, "params": [0, 40, -1, 0, 0, 0, 0]},
        {"do": "end"},                                   # 18
    ]


@pytest.fixture(scope="module")
def flooded(tmp_path_factory, free_port):
    out = tmp_path_factory.mktemp("flood")
    p = free_port()
    summary, recorded = converse(out, p, _flood_steps(),
                                 lambda: fly_paced("racetrack", 80.0, out / "run", p, 10.0))
    return out / "run", summary, recorded


def test_a_junk_datagram_does_not_swallow_the_requests_after_it(flooded):
    """The defect of issue 11: pymavlink's parser keeps a partial frame across datagrams, so the
    2-byte datagram FD FF (a MAVLink 2 marker and a payload length of 255) made the old sink
    wait for a 267-byte frame and eat the 16-byte requests that followed as its body.  Measured
    with the sink of commit d14953e: of 30 PARAM_REQUEST_READ by index sent after it, 12 were
    answered (18 lost; by name, 22-byte frames, 17 of 30).  Each datagram is parsed on its own
    now: all 30 are answered."""
    recorded = flooded[2]
    marks = recorded["marks"]
    answers = [m for m in recorded["messages"][marks[1]:marks[4]] if m["msg"] == "PARAM_VALUE"]
    assert len(answers) == JUNK_REQUESTS and {m["param_index"] for m in answers} == {1}


def test_a_flood_neither_stalls_the_flight_nor_the_answers_after_it(flooded):
    run, summary, recorded = flooded
    assert summary["completed"] and summary["flown_s"] == 80.0
    assert step(recorded, 3)[0]["sent"] == 5000
    marks = recorded["marks"]
    after = recorded["messages"][marks[6]:marks[17]]
    assert sorted({m["param_index"] for m in after if m["msg"] == "PARAM_VALUE"}) == list(range(10))
    assert step(recorded, 15)[0]["ack"]["result"] == ACCEPTED
    stats = summary["commands"]
    # counted, of the 5000 (what the kernel dropped beyond the worker's budget is not):
    # ~2500 junk, ~830 unknown ids, ~670 from system 42, ~330 for system 7
    assert stats["malformed"] >= 500 and stats["unknown"] >= 100
    assert stats["ignored_other_sysid"] >= 100 and stats["ignored_other_target"] >= 50
    assert all(c.kind == "speed" for _, c in commands_of(run))  # the other system's orbit: never


def test_commands_beyond_ten_a_second_are_rejected_for_now(flooded):
    run, summary, recorded = flooded
    results = step(recorded, 17)[0]
    assert len(results) == 30
    accepted = results.count(ACCEPTED)
    assert 10 <= accepted <= 12 and results.count(R.MAV_RESULT_TEMPORARILY_REJECTED) == 30 - accepted
    assert summary["commands"]["rate_limited"] >= 30 - accepted
    texts = [m["text"] for m in step(recorded, 17)[1] if m["msg"] == "STATUSTEXT"]
    assert "rate limited: at most 10 commands a second" in texts


# ---- a real-time flight ---------------------------------------------------------------------

def test_a_command_is_applied_within_a_tenth_of_a_second_in_real_time(tmp_path, free_port):
    p = free_port()
    steps = [{"do": "sleep", "s": 2.0},
             {"do": "command", "command": R.MAV_CMD_DO_CHANGE_SPEED, "params": [0, 42, -1, 0, 0, 0, 0]},
             {"do": "end", "timeout": 60}]

    def flight():
        return subprocess.run([sys.executable, "-m", "flightfaux", "fly", "orbit-crosswind", "--duration", "7",
                               "--realtime", "--no-figures", "--out", str(tmp_path / "run"), "--mavlink",
                               f"udpout:127.0.0.1:{p}"], capture_output=True, text=True, timeout=300)

    r, recorded = converse(tmp_path, p, steps, flight)
    assert r.returncode == 0, r.stderr
    result = step(recorded, 1)[0]
    assert result["ack"]["result"] == ACCEPTED
    [(k, speed)] = commands_of(tmp_path / "run")
    assert speed.kind == "speed" and speed.airspeed_mps == 42.0
    # sent when the last position seen said sim_ms; in real time the sim clock is the wall
    # clock, and the loop takes commands every 0.1 s of flight
    late = k * DT_S - result["sim_ms"] / 1e3
    assert 0.0 <= late <= 0.35, late


# ---- MAVProxy --------------------------------------------------------------------------------

def test_mavproxy_uploads_a_waypoint_file_and_flies_guided(tmp_path, free_port):
    """Headless MAVProxy: ``wp load`` of a QGC WPL 110 file (home first, as MAVProxy writes
    them), ``wp set 1`` (DO_SET_MISSION_CURRENT), ``guided LAT LON ALT`` (DO_REPOSITION) and,
    with guided_use_reposition off, ``guided`` again (MISSION_ITEM_INT with current = 2)."""
    p = free_port()
    m = metres_per_degree(START_LAT, 1000.0)
    point = lambda n, e: (START_LAT + n / m[0], START_LON + e / m[1])  # noqa: E731
    wp1, wp2, go1, go2 = point(1000, 0), point(1000, 1000), point(700, 600), point(900, 300)
    (tmp_path / "mission.txt").write_text(
        "QGC WPL 110\n"
        f"0\t1\t0\t16\t0\t0\t0\t0\t{START_LAT:.8f}\t{START_LON:.8f}\t0.000000\t1\n"
        f"1\t0\t3\t16\t0\t30\t0\t0\t{wp1[0]:.8f}\t{wp1[1]:.8f}\t1000.000000\t1\n"
        f"2\t0\t3\t16\t0\t30\t0\t0\t{wp2[0]:.8f}\t{wp2[1]:.8f}\t1000.000000\t1\n")
    typed = [(0.0, f"wp load {tmp_path / 'mission.txt'}"), (2.0, "wp list"), (2.0, "wp set 1"),
             (3.0, f"guided {go1[0]:.7f} {go1[1]:.7f} 900"), (2.0, "set guided_use_reposition 0"),
             (0.5, f"guided {go2[0]:.7f} {go2[1]:.7f} 950"), (2.0, "disarm")]
    proc = subprocess.Popen([sys.executable, str(Path(sys.executable).parent / "mavproxy.py"),
                             f"--master=udpin:127.0.0.1:{p}", f"--state-basedir={tmp_path}",
                             f"--logfile={tmp_path / 'mavproxy.tlog'}"], cwd=tmp_path,
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines: queue.Queue[str] = queue.Queue()
    seen: list[str] = []
    threading.Thread(target=lambda: [lines.put(line) for line in proc.stdout], daemon=True).start()

    def read_until(text: str | None, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                seen.append(lines.get(timeout=0.05))
            except queue.Empty:
                continue
            if text is not None and text in seen[-1]:
                return True
        return False

    def operator():  # types into MAVProxy while the flight flies on the main thread
        if not read_until("Detected vehicle", 120):
            return
        for wait_s, command in typed:
            read_until(None, wait_s)
            proc.stdin.write(command + "\n")
            proc.stdin.flush()
        read_until(None, 2.0)

    typist = threading.Thread(target=operator, daemon=True)
    typist.start()
    try:
        summary = fly_paced("orbit-crosswind", 130.0, tmp_path / "run", p, 5.0)
        typist.join(timeout=60)
    finally:
        proc.kill()
        proc.wait()
    output = "".join(seen)
    assert summary["completed"]
    for text in ("Loaded 3 waypoints", "Sent all 3 waypoints", "Got MISSION_ACK: TYPE_MISSION: ACCEPTED",
                 "Requesting 3 waypoints", "DO_SET_MISSION_CURRENT: ACCEPTED", "DO_REPOSITION: ACCEPTED",
                 "COMPONENT_ARM_DISARM: DENIED"):
        assert text in output, (text, output)
    log = commands_of(tmp_path / "run")
    assert [c.kind for _, c in log] == ["mission", "start", "orbit", "orbit"], log
    mission, start, orbit1, orbit2 = (c for _, c in log)
    assert len(mission.legs) == 2 and start.first == 0  # item 0 is home: item 1 is leg 0
    for orbit, (n, e), alt in ((orbit1, (700, 600), 900.0), (orbit2, (900, 300), 950.0)):
        assert abs(orbit.north_m - n) < 0.05 and abs(orbit.east_m - e) < 0.05
        assert (orbit.radius_m, orbit.direction, orbit.altitude_m) == (250.0, 1.0, alt)
    cols, rows = read_telemetry(tmp_path / "run" / "telemetry.csv")
    t = column(cols, rows, "t_s")
    last = t >= t[-1] - 15.0
    d = np.hypot(column(cols, rows, "north_m") - 900.0, column(cols, rows, "east_m") - 300.0)[last]
    assert np.abs(d - 250.0).max() < 40.0, d  # orbiting the guided point


# ---- links without a flight, and other transports ------------------------------------------

def _wait(predicate, timeout_s: float = 3.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.02)
    return None


def test_a_listening_vehicle_streams_to_stations_that_spoke_mavlink_not_to_junk(turn, free_port):
    """udpin: the vehicle sends to every address that sent it MAVLink; a sender of junk is
    not one of them."""
    p = free_port()
    sink = MavlinkSink(f"udpin:127.0.0.1:{p}")
    junk, gcs = (socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2))
    try:
        sink.open(turn.meta)
        for s in (junk, gcs):
            s.bind(("127.0.0.1", 0))
            s.setblocking(False)
        junk.sendto(b"\xfd\xff", ("127.0.0.1", p))
        enc = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
        gcs.sendto(enc.heartbeat_encode(R.MAV_TYPE_GCS, R.MAV_AUTOPILOT_INVALID, 0, 0, 0).pack(enc), ("127.0.0.1", p))
        assert _wait(lambda: len(sink._conn.clients) == 1)
        sink.samples(turn.t_s[:20], turn.rows[:20])

        def received(s):
            try:
                return s.recvfrom(65535)
            except BlockingIOError:
                return None
        assert _wait(lambda: received(gcs)) is not None
        time.sleep(0.2)
        assert received(junk) is None
    finally:
        sink.close({})
        junk.close()
        gcs.close()


def test_over_tcp_without_a_flight_commands_are_refused_and_requests_answered(turn, free_port):
    """A replay's link (no Commander bound), as a TCP server: a flight command is DENIED with
    "no flight to command", an unknown one UNSUPPORTED, a request answered."""
    p = free_port(socket.SOCK_STREAM)
    sink = MavlinkSink(f"tcpin:127.0.0.1:{p}")
    sink.open(turn.meta)
    try:
        gcs = _wait(lambda: _tcp_client(p))
        sink.samples(turn.t_s[:2], turn.rows[:2])

        def ask(command, *params):
            gcs.mav.command_long_send(1, 1, command, 0, *params)
            return gcs.recv_match(type="COMMAND_ACK", condition=f"COMMAND_ACK.command=={command}", blocking=True,
                                  timeout=3)

        orbit = ask(R.MAV_CMD_DO_ORBIT, 300, NAN, 0, 0, NAN, NAN, NAN)
        assert orbit is not None and orbit.result == DENIED
        text = gcs.recv_match(type="STATUSTEXT", blocking=True, timeout=3)
        assert text is not None and "no flight to command" in text.text
        assert ask(31000, 0, 0, 0, 0, 0, 0, 0).result == UNSUPPORTED
        assert ask(R.MAV_CMD_REQUEST_MESSAGE, 148, 0, 0, 0, 0, 0, 0).result == ACCEPTED
        assert gcs.recv_match(type="AUTOPILOT_VERSION", blocking=True, timeout=3) is not None
        gcs.close()
    finally:
        sink.close({})


def _tcp_client(port: int):
    try:
        return mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=255, source_component=190,
                                          retries=0)
    except OSError:
        return None
