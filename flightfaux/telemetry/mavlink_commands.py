"""What a ground station may tell the vehicle over MAVLink, and how it is answered: the
receiving side of :class:`~flightfaux.telemetry.mavlink_sink.MavlinkSink` (which owns the
connection, the threads and the telemetry).

A ground station's message becomes, at most, one
:class:`~flightfaux.scenarios.commands.Command` handed to the flight's
:class:`~flightfaux.scenarios.commands.Commander` (``submit``), which checks it against the
aircraft's envelope and either queues it for the next 0.1 s of flight or gives the one
line that refuses it; that line is passed on in a STATUSTEXT.  docs/telemetry.md has the
table of what is accepted and what each answer means.

    COMMAND_LONG, COMMAND_INT   DO_ORBIT, DO_REPOSITION, DO_CHANGE_SPEED, DO_CHANGE_ALTITUDE,
                                NAV_RETURN_TO_LAUNCH, MISSION_START, DO_SET_MISSION_CURRENT
                                (flight commands); REQUEST_MESSAGE, REQUEST_AUTOPILOT_CAPABILITIES,
                                GET_HOME_POSITION (requests); COMPONENT_ARM_DISARM, DO_SET_MODE
                                (answered for the one state the vehicle is in); COMMAND_ACK each
    SET_MODE                    as DO_SET_MODE, COMMAND_ACK with command = 11 (ArduPilot's way)
    mission protocol            upload (MISSION_COUNT / _REQUEST_INT / _ITEM_INT or _ITEM /
                                _ACK), download (MISSION_REQUEST_LIST / _COUNT / _REQUEST_INT or
                                _REQUEST / _ITEM_INT / _ACK), MISSION_CLEAR_ALL,
                                MISSION_SET_CURRENT; MISSION_ITEM(_INT) with current = 2 is a
                                go-to, current = 3 an altitude change (MAVProxy's, ArduPilot's)
    parameters                  PARAM_REQUEST_LIST / _READ answered; PARAM_SET refused (the
                                value unchanged, and a STATUSTEXT)

Safety: only the ground station's system id (``gcs_sysid``) is obeyed, messages for
another target are ignored, each UDP datagram is parsed on its own (a bad one cannot eat
the next), the work of a poll is bounded in datagrams and time, and what changes the
flight or costs a burst of answers is rate-limited (a token bucket).  Counts of what was
accepted, refused and ignored go into the Commander's ``stats`` (summary.json,
"commands").

Threads: :meth:`CommandLink.poll` runs on the sink's worker and takes the sink's lock only
to read a stream transport (TCP, serial); :meth:`CommandLink.on_row` and
:meth:`CommandLink.status` run on the flight's thread, under the sink's lock.  What they
return (messages and :class:`Text`) the sink sends under its lock.
"""

from __future__ import annotations

import math
import os
import re
import threading
import time
from collections import Counter
from dataclasses import dataclass

# pymavlink picks the wire protocol when mavutil is first imported.
os.environ["MAVLINK20"] = "1"

from pymavlink import mavutil  # noqa: E402

if mavutil.mavlink.WIRE_PROTOCOL_VERSION != "2.0":  # mavutil was imported before this module
    mavutil.set_dialect(mavutil.current_dialect)
mavlink = mavutil.mavlink

from flightfaux import __version__  # noqa: E402
from flightfaux.autopilot import guidance  # noqa: E402
from flightfaux.geodesy import metres_per_degree  # noqa: E402
from flightfaux.scenarios import commands  # noqa: E402
from flightfaux.scenarios.commands import DEFAULT_ORBIT_RADIUS_M, Command  # noqa: E402
from flightfaux.scenarios.legs import Orbit, Waypoint  # noqa: E402
from flightfaux.scenarios.maneuvers.base import ScenarioError  # noqa: E402

GCS_SYSID = 255                 # QGroundControl's and MAVProxy's own system id
COMMAND_RATE_PER_S = 10.0       # the token bucket of commands: refilled at this rate ...
COMMAND_BURST = 10              # ... holding at most this many
TEXT_RATE_PER_S = 5.0           # STATUSTEXT answers (reasons), at most this many a second
ITEM_TIMEOUT_S = 0.25           # the devguide's mission item timeout ...
ITEM_RETRIES = 5                # ... and its retries before an upload is cancelled
MAX_DATAGRAMS_PER_POLL = 500
MAX_MESSAGES_PER_DATAGRAM = 64
STREAM_CHUNK = 4096             # a TCP or serial read, and at most STREAM_READS a poll
STREAM_READS = 16
MAX_ITEMS = 2 * guidance.MAX_LEGS   # a plan's legs plus a speed change before each
HOME_ITEM_RADIUS_M = 30.0       # item 0 this close to home is home (ArduPilot's convention)
INT32_MAX = 2**31 - 1           # COMMAND_INT's x / y "not given"
PARAM_ID_LEN = 16
STATS = ("accepted", "refused", "unsupported", "rate_limited", "malformed", "unknown",
         "ignored_other_sysid", "ignored_other_target")
CAPABILITIES = (mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT)
CUSTOM_MODE = 0                 # the vehicle's one mode: it flies its plan (HEARTBEAT custom_mode)
NO_FLIGHT = "no flight to command (this run replays telemetry)"

# Frames whose x / y are latitude / longitude: terrain is flat at sea level and home is the
# start point on the ground, so an altitude above home or above terrain is one above sea level.
GLOBAL_FRAMES = frozenset((mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                           mavlink.MAV_FRAME_GLOBAL_INT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                           mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT, mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT))
LOITERS = {mavlink.MAV_CMD_NAV_LOITER_UNLIM, mavlink.MAV_CMD_NAV_LOITER_TURNS, mavlink.MAV_CMD_NAV_LOITER_TIME}
ITEM_KINDS = LOITERS | {mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_DO_CHANGE_SPEED}
# Requests that change nothing and cost one answer: not rate-limited.
READ_ONLY = frozenset((mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
                       mavlink.MAV_CMD_GET_HOME_POSITION))
# What a ground station sends that this module reads; anything else is left alone.
HANDLED = frozenset(("COMMAND_LONG", "COMMAND_INT", "SET_MODE", "PARAM_REQUEST_LIST",
                     "PARAM_REQUEST_READ", "PARAM_SET", "MISSION_COUNT", "MISSION_ITEM_INT",
                     "MISSION_ITEM", "MISSION_REQUEST_LIST", "MISSION_REQUEST_INT", "MISSION_REQUEST",
                     "MISSION_ACK", "MISSION_SET_CURRENT", "MISSION_CLEAR_ALL"))


@dataclass(frozen=True)
class Text:
    """A STATUSTEXT to send (the sink splits long ones into chunks)."""

    text: str
    severity: int = mavlink.MAV_SEVERITY_WARNING


class TokenBucket:
    """``take()`` is True while tokens are left: ``burst`` at first, refilled at ``rate_per_s``."""

    def __init__(self, rate_per_s: float, burst: float, clock=time.monotonic):
        self.rate_per_s, self.burst, self.clock = rate_per_s, burst, clock
        self.tokens, self.last = float(burst), None

    def take(self) -> bool:
        now = self.clock()
        if self.last is not None:
            self.tokens = min(self.burst, self.tokens + (now - self.last) * self.rate_per_s)
        self.last = now
        if self.tokens >= 1.0:
            self.tokens -= 1.0
            return True
        return False


class Refused(Exception):
    """A mission item that cannot be flown: ``result`` (MAV_MISSION_RESULT) and one line why."""

    def __init__(self, result: int, text: str):
        super().__init__(text)
        self.result = result


def _name(enum: str, value: int) -> str:
    entry = mavlink.enums.get(enum, {}).get(value)
    return entry.name if entry is not None else f"{enum} {value}"


def _finite(v: float) -> bool:
    return isinstance(v, (int, float)) and math.isfinite(v)


def _north_east(lat: float, lon: float, origin: tuple[float, float], m_per_deg) -> tuple[float, float]:
    """(north_m, east_m) of a latitude and longitude from ``origin`` (lat, lon), the short way round."""
    return (lat - origin[0]) * m_per_deg[0], ((lon - origin[1] + 180.0) % 360.0 - 180.0) * m_per_deg[1]


def _speed_type(v: float) -> str:
    return f"{v:g} ({_name('SPEED_TYPE', int(v))})" if _finite(v) else f"{v}"


@dataclass
class Plan:
    """A mission as the ground station sees it: its items (MISSION_ITEM_INT fields) and the
    leg each item flies.  ``command`` is the "mission" Command that stores it (None for the
    scenario's own mission)."""

    items: list[dict]
    leg_of_item: list[int | None]   # the leg an item flies (None: home, or a speed change)
    waypoints: frozenset[int]       # the legs that are waypoints
    legs: int
    command: Command | None = None

    def __post_init__(self):
        self.item_of_leg = {}
        for seq, leg in enumerate(self.leg_of_item):
            if leg is not None and leg not in self.item_of_leg:
                self.item_of_leg[leg] = seq

    def first_leg(self, seq: int) -> int | None:
        """The leg a mission started at item ``seq`` flies first (a speed change or home item:
        the leg after it); None if there is none."""
        for i in range(max(seq, 0), len(self.leg_of_item)):
            if self.leg_of_item[i] is not None:
                return self.leg_of_item[i]
        return None


def item_fields(seq_frame_command, params, x: int, y: int, z: float) -> dict:
    frame, command = seq_frame_command
    return {"frame": frame, "command": command, "current": 0, "autocontinue": 1,
            "param1": params[0], "param2": params[1], "param3": params[2], "param4": params[3],
            "x": x, "y": y, "z": z}


def legs_of_items(items: list[dict], scenario, home: tuple[float, float]) -> tuple[list, list]:
    """The scenario legs (:mod:`flightfaux.scenarios.legs`) a mission's items fly, and the leg
    of each item; raises :class:`Refused` for an item this vehicle cannot take.

    Item 0, a NAV_WAYPOINT within HOME_ITEM_RADIUS_M of home, is home (the ArduPilot
    convention that MAVProxy's and Mission Planner's waypoint files follow): kept, not flown.
    An altitude above home (or terrain) is one above sea level here."""
    legs, leg_of_item, airspeed = [], [], None
    m_per_deg = metres_per_degree(scenario.flight.latitude_deg, scenario.flight.altitude_m)
    for seq, it in enumerate(items):
        cmd, where = it["command"], f"item {seq}"
        if cmd not in ITEM_KINDS:
            raise Refused(mavlink.MAV_MISSION_UNSUPPORTED,
                          f"{where}: {_name('MAV_CMD', cmd)} is not supported (NAV_WAYPOINT, "
                          "NAV_LOITER_UNLIM, _TURNS, _TIME and DO_CHANGE_SPEED are)")
        if cmd == mavlink.MAV_CMD_DO_CHANGE_SPEED:
            kind, speed = it["param1"], it["param2"]
            if kind != mavlink.SPEED_TYPE_AIRSPEED:
                raise Refused(mavlink.MAV_MISSION_INVALID_PARAM1,
                              f"{where}: speed type {_speed_type(kind)} is not "
                              "supported: this autopilot holds an airspeed (type 0)")
            if speed == -2.0:
                airspeed = scenario.flight.airspeed_mps
            elif speed != -1.0:
                if not _finite(speed):
                    raise Refused(mavlink.MAV_MISSION_INVALID_PARAM2, f"{where}: the speed is not finite")
                airspeed = float(speed)
            leg_of_item.append(None)
            continue
        if it["frame"] not in GLOBAL_FRAMES:
            raise Refused(mavlink.MAV_MISSION_UNSUPPORTED_FRAME,
                          f"{where}: frame {_name('MAV_FRAME', it['frame'])} is not supported: "
                          "give latitude and longitude (a MAV_FRAME_GLOBAL_* frame)")
        lat, lon, z = it["x"] / 1e7, it["y"] / 1e7, it["z"]
        if seq == 0 and cmd == mavlink.MAV_CMD_NAV_WAYPOINT:
            if math.hypot(*_north_east(lat, lon, home, m_per_deg)) <= HOME_ITEM_RADIUS_M:
                leg_of_item.append(None)
                continue
        common = {"altitude_m": float(z) if _finite(z) else None,
                  "airspeed_mps": airspeed}
        if cmd == mavlink.MAV_CMD_NAV_WAYPOINT:
            accept = it["param2"]
            leg = Waypoint(lat_deg=lat, lon_deg=lon, acceptance_m=float(accept) if _finite(accept) and accept > 0
                           else Waypoint.acceptance_m, **common)
        else:
            radius = it["param3"]
            radius = abs(float(radius)) if _finite(radius) and radius != 0 else DEFAULT_ORBIT_RADIUS_M
            end = {}
            if cmd == mavlink.MAV_CMD_NAV_LOITER_TURNS:
                end = {"turns": float(it["param1"])}
            elif cmd == mavlink.MAV_CMD_NAV_LOITER_TIME:
                end = {"duration_s": float(it["param1"])}
            leg = Orbit(center_lat_deg=lat, center_lon_deg=lon, radius_m=radius,
                        direction="left" if _finite(it["param3"]) and it["param3"] < 0 else "right",
                        **end, **common)
        leg_of_item.append(len(legs))
        legs.append(leg)
    if not legs:
        raise Refused(mavlink.MAV_MISSION_INVALID, "the mission has no waypoint or loiter to fly")
    return legs, leg_of_item


def items_of_legs(scenario) -> Plan | None:
    """The scenario's own mission as items (waypoints and orbits only), or None if it has none
    or has straight or turn legs, which no MAVLink mission item describes."""
    legs = getattr(scenario.maneuver, "legs", None)
    if not isinstance(legs, tuple) or not legs or not all(isinstance(g, (Waypoint, Orbit)) for g in legs):
        return None
    f = scenario.flight
    m_per_deg = metres_per_degree(f.latitude_deg, f.altitude_m)
    airspeed, altitude = f.airspeed_mps, f.altitude_m
    items, leg_of_item, waypoints = [], [], set()

    def degE7(north: float, east: float) -> tuple[int, int]:
        lat = f.latitude_deg + north / m_per_deg[0]
        lon = (f.longitude_deg + east / m_per_deg[1] + 180.0) % 360.0 - 180.0
        return round(lat * 1e7), round(lon * 1e7)

    for i, leg in enumerate(legs):
        if leg.airspeed_mps is not None and leg.airspeed_mps != airspeed:
            airspeed = leg.airspeed_mps
            items.append(item_fields((mavlink.MAV_FRAME_MISSION, mavlink.MAV_CMD_DO_CHANGE_SPEED),
                                     (mavlink.SPEED_TYPE_AIRSPEED, airspeed, -1.0, 0.0), 0, 0, 0.0))
            leg_of_item.append(None)
        altitude = leg.altitude_m if leg.altitude_m is not None else altitude
        if isinstance(leg, Waypoint):
            x, y = degE7(*leg.target(scenario))
            items.append(item_fields((mavlink.MAV_FRAME_GLOBAL_INT, mavlink.MAV_CMD_NAV_WAYPOINT),
                                     (0.0, leg.acceptance_m, 0.0, math.nan), x, y, altitude))
            waypoints.add(i)
        else:
            x, y = degE7(*leg.centre(scenario))
            radius = leg.radius_m if leg.direction == "right" else -leg.radius_m
            command, p1 = mavlink.MAV_CMD_NAV_LOITER_UNLIM, 0.0
            if leg.turns is not None:
                command, p1 = mavlink.MAV_CMD_NAV_LOITER_TURNS, leg.turns
            elif leg.duration_s is not None:
                command, p1 = mavlink.MAV_CMD_NAV_LOITER_TIME, leg.duration_s
            items.append(item_fields((mavlink.MAV_FRAME_GLOBAL_INT, command), (p1, 0.0, radius, math.nan),
                                     x, y, altitude))
        leg_of_item.append(i)
    return Plan(items, leg_of_item, frozenset(waypoints), len(legs))


class _Upload:
    """A mission upload in progress: who sends it, the items so far, the request's timer."""

    def __init__(self, peer: tuple[int, int], count: int, now: float):
        self.peer, self.count, self.items = peer, count, []
        self.deadline, self.retries = now + ITEM_TIMEOUT_S, 0


class CommandLink:
    """The ground station's side of a flight over MAVLink (see the module docstring)."""

    def __init__(self, system_id: int = 1, component_id: int = 1, gcs_sysid: int = GCS_SYSID):
        if not (isinstance(gcs_sysid, int) and 1 <= gcs_sysid <= 255):
            raise ValueError(f"the ground station's system id must be an integer 1-255, got {gcs_sysid!r}")
        self.system_id, self.component_id, self.gcs_sysid = system_id, component_id, gcs_sysid
        self.commander = None
        self.stats: Counter[str] = Counter({key: 0 for key in STATS})
        self._params: dict[bytes, float] = {}
        self._names: list[bytes] = []
        self._reset()

    # ---- set up ------------------------------------------------------------------
    def bind(self, commander) -> None:
        """Obey ``commander`` (a flight's :class:`~flightfaux.scenarios.commands.Commander`);
        its ``stats`` take this link's counts."""
        self.commander = commander
        for key in STATS:
            commander.stats.setdefault(key, 0)  # every key there before the worker counts
        commander.stats.update(self.stats)
        self.stats = commander.stats

    def open(self, params: dict[bytes, float]) -> None:
        """A new run: its parameters (PARAM_ID -> value), nothing uploaded, nothing flown yet."""
        self._params = dict(params)
        self._names = list(self._params)
        self._reset()

    def _reset(self) -> None:
        self._bucket = TokenBucket(COMMAND_RATE_PER_S, COMMAND_BURST)
        self._texts = TokenBucket(TEXT_RATE_PER_S, TEXT_RATE_PER_S)
        self._limited_said = TokenBucket(1.0, 1.0)
        self._upload: _Upload | None = None
        self._last_upload: tuple[tuple[int, int], int, int] | None = None  # (peer, count, result)
        self._download: Plan | None = None      # the mission a download is reading
        self._stream_parser = None
        self._latest: Plan | None = None        # the last mission uploaded and accepted
        self._records: dict[int, tuple[Command, Plan]] = {}  # id(mission Command) -> its plan
        self._here: tuple[float, float, float] | None = None  # north, east, h of the last row
        self._home: tuple[float, float] | None = None
        self._flown: list[Plan | None] = []     # by the telemetry's `plan`: the mission flown
        self._stored: Plan | None = None        # what a start flies, as the flight applies them
        self._seen = 0                          # commands of commander.applied looked at
        self._scenario_plan: Plan | None = None
        self._row_plan = None                   # the `plan` of the last row
        self._reached = 0.0
        self._leg = 0
        self._current: tuple | None = None      # the last MISSION_CURRENT's (plan, seq, state)
        self._next_current_s = -math.inf
        self.current: tuple[Plan | None, int] = (None, -1)  # the mission flown, its item now
        if self.commander is not None:
            self._home = (self.commander.scenario.flight.latitude_deg,
                          self.commander.scenario.flight.longitude_deg)
            self._scenario_plan = items_of_legs(self.commander.scenario)
            self._flown = [self._scenario_plan]
            self._stored = self._scenario_plan

    # ---- the worker's side ---------------------------------------------------------
    def poll(self, conn, lock: threading.Lock, budget_s: float) -> tuple[list, set]:
        """Read what arrived (at most MAX_DATAGRAMS_PER_POLL datagrams or STREAM_READS reads,
        for about ``budget_s``), answer it; returns what to send and the UDP addresses that
        sent MAVLink (the clients of a udpin link)."""
        out: list = []
        clients: set = set()
        deadline = time.monotonic() + budget_s
        if isinstance(conn, mavutil.mavudp):
            for _ in range(MAX_DATAGRAMS_PER_POLL):
                if time.monotonic() > deadline:
                    break
                try:
                    data, addr = conn.port.recvfrom(65535)
                except (BlockingIOError, InterruptedError):
                    break
                except ConnectionRefusedError:  # the ICMP answer to an earlier send
                    continue
                except OSError:  # the socket is closed
                    break
                if self._datagram(data, out, deadline):
                    clients.add(addr)
        else:
            if self._stream_parser is None:
                self._stream_parser = self._parser()
            for _ in range(STREAM_READS):
                with lock:  # a TCP server's recv may accept a client: not beside a send
                    try:
                        data = conn.recv(STREAM_CHUNK)
                    except (OSError, ValueError):
                        data = b""
                if not data:
                    break
                self._stream(data.encode("latin-1") if isinstance(data, str) else bytes(data), out)
                if time.monotonic() > deadline:
                    break
        out += self._tick(time.monotonic())
        return out, clients

    def _parser(self):
        parser = mavlink.MAVLink(None, self.system_id, self.component_id)
        parser.robust_parsing = True  # bad bytes come back as BAD_DATA, not as exceptions
        return parser

    @staticmethod
    def _parse(parser, data: bytes, most: int) -> list:
        """Up to ``most`` messages from ``data`` and what the parser holds."""
        msgs = []
        m = parser.parse_char(data)
        while m is not None:
            msgs.append(m)
            if len(msgs) >= most:
                break
            m = parser.parse_char(b"")
        return msgs

    def _datagram(self, data: bytes, out: list, deadline: float) -> bool:
        """One datagram, parsed on its own: a fresh parser, so that a junk or truncated
        datagram leaves nothing behind to swallow the next ones; True if it held MAVLink."""
        parser = self._parser()
        try:
            msgs = self._parse(parser, data, MAX_MESSAGES_PER_DATAGRAM)
        except Exception:  # a decoder's error on crafted bytes: the datagram is dropped
            self.stats["malformed"] += 1
            return False
        bad = [m for m in msgs if m.get_type() == "BAD_DATA"]
        if bad or (len(msgs) < MAX_MESSAGES_PER_DATAGRAM and parser.buf_len() > 0):
            self.stats["malformed"] += 1  # once a datagram
        good = False
        for msg in msgs:
            if msg.get_type() != "BAD_DATA":
                good = True
                self._message(msg, out)
            if time.monotonic() > deadline:
                break
        return good

    def _stream(self, data: bytes, out: list) -> None:
        """Bytes of a TCP or serial link: one parser for the stream, new after an error."""
        try:
            msgs = self._parse(self._stream_parser, data, 4 * MAX_MESSAGES_PER_DATAGRAM)
        except Exception:
            self.stats["malformed"] += 1
            self._stream_parser = self._parser()
            return
        for msg in msgs:
            if msg.get_type() == "BAD_DATA":
                self.stats["malformed"] += 1
            else:
                self._message(msg, out)

    def _message(self, msg, out: list) -> None:
        kind = msg.get_type()
        if kind.startswith("UNKNOWN"):
            self.stats["unknown"] += 1
            return
        if kind not in HANDLED:
            return
        if msg.get_srcSystem() != self.gcs_sysid:
            self.stats["ignored_other_sysid"] += 1
            return
        if getattr(msg, "target_system", 0) not in (0, self.system_id) or \
                getattr(msg, "target_component", 0) not in (0, self.component_id):
            self.stats["ignored_other_target"] += 1
            return
        sender = (msg.get_srcSystem(), msg.get_srcComponent())
        try:
            out += getattr(self, "_on_" + kind.lower())(msg, sender)
        except Exception as exc:  # a field no handler expected: this message only goes unanswered
            self.stats["malformed"] += 1
            said = self._say(f"{kind} not understood: {exc}")
            out += [said] if said is not None else []

    def _say(self, text: str, severity: int = mavlink.MAV_SEVERITY_WARNING) -> Text | None:
        return Text(text, severity) if self._texts.take() else None

    # ---- commands ----------------------------------------------------------------
    def _ack(self, command: int, result: int, sender, text: str | None = None) -> list:
        """COMMAND_ACK to the sender, counted, and the reason (if any) as a STATUSTEXT."""
        self.stats[{mavlink.MAV_RESULT_ACCEPTED: "accepted",
                    mavlink.MAV_RESULT_UNSUPPORTED: "unsupported"}.get(result, "refused")] += 1
        out = [mavlink.MAVLink_command_ack_message(command, result, 0, 0, sender[0], sender[1])]
        said = self._say(text) if text else None
        return out + ([said] if said is not None else [])

    def _limited(self) -> list | None:
        """None while the bucket has a token; else what to say (once a second: rate limited)."""
        if self._bucket.take():
            return None
        self.stats["rate_limited"] += 1
        return ([Text(f"rate limited: at most {COMMAND_RATE_PER_S:g} commands a second")]
                if self._limited_said.take() else [])

    def _on_command_long(self, msg, sender) -> list:
        p = [msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7]
        return self._command(msg.command, p, None, sender)

    def _on_command_int(self, msg, sender) -> list:
        p = [msg.param1, msg.param2, msg.param3, msg.param4,
             math.nan if msg.x == INT32_MAX else msg.x, math.nan if msg.y == INT32_MAX else msg.y, msg.z]
        return self._command(msg.command, p, msg.frame, sender)

    def _on_set_mode(self, msg, sender) -> list:
        if (limited := self._limited()) is not None:
            return self._rate_limited(mavlink.MAVLINK_MSG_ID_SET_MODE, sender, limited)
        result, text = self._mode(msg.base_mode, msg.custom_mode)
        return self._ack(mavlink.MAVLINK_MSG_ID_SET_MODE, result, sender, text)

    @staticmethod
    def _rate_limited(command: int, sender, said: list) -> list:
        """TEMPORARILY_REJECTED: MAVLink's answer for a valid command to be retried later."""
        return [mavlink.MAVLink_command_ack_message(command, mavlink.MAV_RESULT_TEMPORARILY_REJECTED,
                                                    0, 0, sender[0], sender[1])] + said

    def _command(self, command: int, p: list, frame: int | None, sender) -> list:
        """A COMMAND_LONG (frame None: lat/lon in degrees) or COMMAND_INT (lat/lon degE7)."""
        if command not in READ_ONLY and (limited := self._limited()) is not None:
            return self._rate_limited(command, sender, limited)
        name = _name("MAV_CMD", command).removeprefix("MAV_CMD_")
        if command in READ_ONLY:
            return self._request(command, p, sender)
        if command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            if p[0] == 1.0:
                return self._ack(command, mavlink.MAV_RESULT_ACCEPTED, sender)
            why = ("the vehicle is flying its plan and cannot disarm in the air; it disarms when "
                   "the flight ends") if p[0] == 0.0 else f"param1 must be 0 or 1, got {p[0]:g}"
            return self._ack(command, mavlink.MAV_RESULT_DENIED, sender, f"{name} refused: {why}")
        if command == mavlink.MAV_CMD_DO_SET_MODE:
            result, text = self._mode(p[0], p[1])
            return self._ack(command, result, sender, text)
        try:
            made = self._flight_command(command, p, frame)
        except Refused as exc:
            return self._ack(command, exc.result, sender, f"{name} refused: {exc}")
        if made is None:
            return self._ack(command, mavlink.MAV_RESULT_UNSUPPORTED, sender)
        reason = self._submit(made)
        if reason is not None:
            return self._ack(command, mavlink.MAV_RESULT_DENIED, sender, f"{name} {reason}")
        return self._ack(command, mavlink.MAV_RESULT_ACCEPTED, sender)

    def _submit(self, command: Command) -> str | None:
        if self.commander is None:
            return f"refused: {NO_FLIGHT}"
        return self.commander.submit(command)

    def _mode(self, base_mode: float, custom_mode: float) -> tuple[int, str | None]:
        """DO_SET_MODE and SET_MODE: the vehicle has one mode (custom mode 0 with the custom
        mode flag: it flies its plan); asking for it is accepted, anything else is not.  The
        armed bit is not read: arming is COMPONENT_ARM_DISARM's."""
        if not (_finite(base_mode) and _finite(custom_mode)):
            return mavlink.MAV_RESULT_DENIED, "mode refused: the mode is not a number"
        base, custom = int(base_mode), int(custom_mode)
        if base & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED and custom == CUSTOM_MODE:
            return mavlink.MAV_RESULT_ACCEPTED, None
        return mavlink.MAV_RESULT_DENIED, (
            f"mode {base}/{custom} refused: the vehicle has one mode, custom mode {CUSTOM_MODE} "
            "(flying its plan); command it with DO_ORBIT, DO_REPOSITION, DO_CHANGE_SPEED, "
            "DO_CHANGE_ALTITUDE, a mission and MISSION_START")

    def _point(self, lat: float, lon: float, frame: int | None) -> tuple[float, float] | None:
        """(north_m, east_m) of a command's latitude and longitude (degrees; degE7 from
        COMMAND_INT); None when not given (NaN, INT32_MAX)."""
        if not (_finite(lat) and _finite(lon)):
            return None
        if frame is not None and frame not in GLOBAL_FRAMES:
            raise Refused(mavlink.MAV_RESULT_DENIED,
                          f"frame {_name('MAV_FRAME', frame)} is not supported: give latitude and "
                          "longitude (a MAV_FRAME_GLOBAL_* frame)")
        if frame is not None:
            lat, lon = lat / 1e7, lon / 1e7
        if self.commander is None:
            raise Refused(mavlink.MAV_RESULT_DENIED, NO_FLIGHT)
        f = self.commander.scenario.flight
        return _north_east(lat, lon, (f.latitude_deg, f.longitude_deg),
                           metres_per_degree(f.latitude_deg, f.altitude_m))

    def _position(self) -> tuple[float, float]:
        here = self._here
        if here is None or not (_finite(here[0]) and _finite(here[1])):
            raise Refused(mavlink.MAV_RESULT_TEMPORARILY_REJECTED, "no position yet")
        return here[0], here[1]

    def _flight_command(self, command: int, p: list, frame: int | None) -> Command | None:
        """The Command a flight command asks for; None for one this vehicle does not know."""
        alt = float(p[6]) if _finite(p[6]) else math.nan
        if command == mavlink.MAV_CMD_DO_ORBIT:
            # param2 (speed), param3 (yaw) and param4 (how far round) are not read: the orbit
            # is flown at the airspeed commanded, until the next command.
            radius = DEFAULT_ORBIT_RADIUS_M if math.isnan(p[0]) else abs(float(p[0]))
            centre = self._point(p[4], p[5], frame) or self._position()
            return Command("orbit", north_m=centre[0], east_m=centre[1], radius_m=radius,
                           direction=-1.0 if p[0] < 0 else 1.0, altitude_m=alt)
        if command == mavlink.MAV_CMD_DO_REPOSITION:
            # param1 (ground speed), param2 (flags) and param4 (yaw) are not read.
            point = self._point(p[4], p[5], frame)
            if point is None:
                if math.isnan(alt):
                    raise Refused(mavlink.MAV_RESULT_DENIED, "no point and no altitude: nothing to do")
                return Command("altitude", altitude_m=alt)
            radius = float(p[2]) if _finite(p[2]) and p[2] > 0 else DEFAULT_ORBIT_RADIUS_M
            return Command("orbit", north_m=point[0], east_m=point[1], radius_m=radius, direction=1.0,
                           altitude_m=alt)
        if command == mavlink.MAV_CMD_DO_CHANGE_SPEED:
            if p[0] != mavlink.SPEED_TYPE_AIRSPEED:
                raise Refused(mavlink.MAV_RESULT_DENIED,
                              f"speed type {_speed_type(p[0])} is not supported: "
                              "this autopilot holds an airspeed (type 0)")
            if p[1] == -1.0:
                raise Refused(mavlink.MAV_RESULT_DENIED, "speed -1 (no change): nothing to do")
            speed = self.commander.scenario.flight.airspeed_mps if p[1] == -2.0 and self.commander else p[1]
            return Command("speed", airspeed_mps=float(speed))
        if command == mavlink.MAV_CMD_DO_CHANGE_ALTITUDE:
            return Command("altitude", altitude_m=float(p[0]))
        if command == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return Command("orbit", north_m=0.0, east_m=0.0, radius_m=DEFAULT_ORBIT_RADIUS_M, direction=1.0)
        if command in (mavlink.MAV_CMD_MISSION_START, mavlink.MAV_CMD_DO_SET_MISSION_CURRENT):
            seq = 0 if not _finite(p[0]) else int(p[0])
            if command == mavlink.MAV_CMD_DO_SET_MISSION_CURRENT and seq == -1:
                seq = max(self.current[1], 0) if self.current[0] is (self._latest or self._scenario_plan) else 0
            return self._start(seq)
        return None

    def _start(self, seq: int) -> Command:
        """A "start" Command from mission item ``seq`` of the mission a start flies."""
        plan = self._latest or self._scenario_plan
        if plan is None:  # the scenario's legs have no items: the item number is the leg's
            return Command("start", first=max(seq, 0))
        if not 0 <= seq < len(plan.items):
            raise Refused(mavlink.MAV_RESULT_DENIED,
                          f"item {seq} is not in the mission (items 0-{len(plan.items) - 1})")
        first = plan.first_leg(seq)
        if first is None:
            raise Refused(mavlink.MAV_RESULT_DENIED, f"item {seq} has nothing to fly after it")
        return Command("start", first=first)

    def _request(self, command: int, p: list, sender) -> list:
        wanted = {mavlink.MAV_CMD_GET_HOME_POSITION: mavlink.MAVLINK_MSG_ID_HOME_POSITION,
                  mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
                  }.get(command, int(p[0]) if _finite(p[0]) else -1)
        if command == mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES and p[0] != 1.0:
            return self._ack(command, mavlink.MAV_RESULT_DENIED, sender)
        if wanted == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            reply = self.autopilot_version()
        elif wanted == mavlink.MAVLINK_MSG_ID_HOME_POSITION:
            reply = self.home_position(0.0)
            if reply is None:
                return self._ack(command, mavlink.MAV_RESULT_TEMPORARILY_REJECTED, sender)
        elif wanted == mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE:
            reply = self.extended_sys_state()
        else:
            return self._ack(command, mavlink.MAV_RESULT_UNSUPPORTED, sender)
        return self._ack(command, mavlink.MAV_RESULT_ACCEPTED, sender) + [reply]

    # ---- what the vehicle says about itself -------------------------------------------
    def autopilot_version(self):
        major, minor, patch = (int(v) for v in (__version__.split(".") + ["0", "0"])[:3])
        version = (major << 24) | (minor << 16) | (patch << 8) | mavlink.FIRMWARE_VERSION_TYPE_DEV
        return mavlink.MAVLink_autopilot_version_message(
            CAPABILITIES, version, 0, 0, 0, b"\0" * 8, b"\0" * 8, b"\0" * 8, 0, 0, 0, b"\0" * 18)

    def home_position(self, t_s: float):
        """HOME_POSITION: the start point, on the ground (altitude 0); None before it is known."""
        if self._home is None:
            return None
        lat, lon = self._home
        return mavlink.MAVLink_home_position_message(
            int(round(lat * 1e7)), int(round(lon * 1e7)), 0, 0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0],
            0.0, 0.0, 0.0, int(max(t_s, 0.0) * 1e6) % (1 << 64))

    @staticmethod
    def extended_sys_state():
        return mavlink.MAVLink_extended_sys_state_message(mavlink.MAV_VTOL_STATE_UNDEFINED,
                                                          mavlink.MAV_LANDED_STATE_IN_AIR)

    def status(self, t_s: float) -> list:
        """The 1 Hz stream: HOME_POSITION (once home is known) and EXTENDED_SYS_STATE."""
        home = self.home_position(t_s)
        return ([home] if home is not None else []) + [self.extended_sys_state()]

    # ---- parameters --------------------------------------------------------------
    def param_value(self, index: int):
        names = self._names
        return mavlink.MAVLink_param_value_message(names[index], self._params[names[index]],
                                                   mavlink.MAV_PARAM_TYPE_REAL32, len(names), index)

    def _param_index(self, param_id: str, index: int) -> int:
        names = self._names
        if index < 0:
            pid = param_id.encode("ascii", errors="replace")[:PARAM_ID_LEN]
            index = names.index(pid) if pid in self._params else -1
        return index if 0 <= index < len(names) else -1

    def _on_param_request_list(self, msg, sender) -> list:
        if (limited := self._limited()) is not None:
            return limited
        return [self.param_value(i) for i in range(len(self._params))]

    def _on_param_request_read(self, msg, sender) -> list:
        index = self._param_index(msg.param_id, msg.param_index)
        return [self.param_value(index)] if index >= 0 else []

    def _on_param_set(self, msg, sender) -> list:
        """Refused: the value unchanged, and a STATUSTEXT saying so."""
        index = self._param_index(msg.param_id, -1)
        self.stats["refused"] += 1
        text = self._say(f"PARAM_SET {msg.param_id} refused: parameters are read-only")
        return ([self.param_value(index)] if index >= 0 else []) + ([text] if text else [])

    # ---- the mission protocol ------------------------------------------------------
    def _mission_ack(self, sender, result: int, text: str | None = None, mission_type: int = 0) -> list:
        out = [mavlink.MAVLink_mission_ack_message(sender[0], sender[1], result, mission_type)]
        if text and (said := self._say(text)) is not None:
            out.append(said)
        return out

    def _request_item(self, up: _Upload) -> list:
        return [mavlink.MAVLink_mission_request_int_message(up.peer[0], up.peer[1], len(up.items),
                                                            mavlink.MAV_MISSION_TYPE_MISSION)]

    def _refusal(self) -> str | None:
        """Why no mission can be taken now (no flight, a replay, a fixed maneuver), or None."""
        c = self.commander
        if c is None:
            return f"refused: {NO_FLIGHT}"
        if not c.live or not c.commandable:  # these refuse every command, queueing nothing
            return c.submit(Command("speed", airspeed_mps=math.nan))
        return None

    def _on_mission_count(self, msg, sender) -> list:
        mission_type = getattr(msg, "mission_type", 0)
        if mission_type != mavlink.MAV_MISSION_TYPE_MISSION:
            return self._mission_ack(sender, mavlink.MAV_MISSION_UNSUPPORTED,
                                     "only flight plans: no geofence or rally points", mission_type)
        if (limited := self._limited()) is not None:
            return self._mission_ack(sender, mavlink.MAV_MISSION_DENIED) + limited
        if (reason := self._refusal()) is not None:
            self.stats["refused"] += 1
            return self._mission_ack(sender, mavlink.MAV_MISSION_DENIED, f"mission {reason}")
        if msg.count == 0:
            return self._clear(sender)
        if msg.count > MAX_ITEMS:
            self.stats["refused"] += 1
            return self._mission_ack(sender, mavlink.MAV_MISSION_NO_SPACE,
                                     f"mission refused: {msg.count} items, at most {MAX_ITEMS}")
        self._upload = up = _Upload(sender, msg.count, time.monotonic())
        return self._request_item(up)

    def _on_mission_item_int(self, msg, sender) -> list:
        return self._item(msg, sender, msg.x, msg.y)

    def _on_mission_item(self, msg, sender) -> list:
        """MISSION_ITEM (deprecated, float latitude and longitude): taken as MISSION_ITEM_INT."""
        if msg.frame in GLOBAL_FRAMES:
            if not (_finite(msg.x) and _finite(msg.y)):
                return self._mission_ack(sender, mavlink.MAV_MISSION_INVALID_PARAM5_X,
                                         f"item {msg.seq}: latitude and longitude must be finite")
            return self._item(msg, sender, int(round(msg.x * 1e7)), int(round(msg.y * 1e7)))
        return self._item(msg, sender, int(msg.x) if _finite(msg.x) else 0, int(msg.y) if _finite(msg.y) else 0)

    def _item(self, msg, sender, x: int, y: int) -> list:
        if msg.current in (2, 3):  # a guided go-to or altitude change, not part of an upload
            return self._guided(msg, sender, x, y)
        if getattr(msg, "mission_type", 0) != mavlink.MAV_MISSION_TYPE_MISSION:
            return []
        up = self._upload
        if up is None or sender != up.peer:
            last = self._last_upload
            if last is not None and last[0] == sender and msg.seq == last[1] - 1:
                return self._mission_ack(sender, last[2])  # our ACK was lost: say it again
            return []
        if msg.seq != len(up.items):  # out of order: dropped, the one expected asked for again
            return self._request_item(up)
        up.items.append(item_fields((msg.frame, msg.command),
                                    (msg.param1, msg.param2, msg.param3, msg.param4), x, y, msg.z))
        up.deadline, up.retries = time.monotonic() + ITEM_TIMEOUT_S, 0
        if len(up.items) < up.count:
            return self._request_item(up)
        self._upload = None
        return self._store(up)

    def _store(self, up: _Upload) -> list:
        """The items of a finished upload, checked and handed to the Commander as a mission."""
        c = self.commander
        try:
            legs, leg_of_item = legs_of_items(up.items, c.scenario, self._home)
            command = commands.mission(c.scenario, legs)
        except Refused as exc:
            return self._stored_result(up, exc.result, f"mission refused: {exc}")
        except ScenarioError as exc:
            text = str(exc)
            leg = re.search(r"\[\[legs\]\] (\d+)", text)
            if leg is not None:
                seq = leg_of_item.index(int(leg.group(1)) - 1)
                text += f" ([[legs]] {leg.group(1)} is mission item {seq})"
            return self._stored_result(up, mavlink.MAV_MISSION_INVALID, f"mission refused: {text}")
        plan = Plan(up.items, leg_of_item, frozenset(i for i, g in enumerate(legs) if isinstance(g, Waypoint)),
                    len(legs), command)
        self._records[id(command)] = (command, plan)  # before submit: the flight may apply it at once
        reason = c.submit(command)
        if reason is not None:
            del self._records[id(command)]
            return self._stored_result(up, mavlink.MAV_MISSION_INVALID, f"mission {reason}")
        self._latest = plan
        return self._stored_result(up, mavlink.MAV_MISSION_ACCEPTED)

    def _stored_result(self, up: _Upload, result: int, text: str | None = None) -> list:
        self._last_upload = (up.peer, up.count, result)
        self.stats["accepted" if result == mavlink.MAV_MISSION_ACCEPTED else "refused"] += 1
        return self._mission_ack(up.peer, result, text)

    def _clear(self, sender) -> list:
        """An empty mission or MISSION_CLEAR_ALL: what a start flies is the scenario's mission
        again (a "mission" Command of its legs, when something had been uploaded)."""
        if self._latest is not None:
            c = self.commander
            legs = getattr(c.scenario.maneuver, "legs", ())
            command = commands.mission(c.scenario, legs)
            if self._scenario_plan is not None:
                self._records[id(command)] = (command, self._scenario_plan)
            reason = c.submit(command)
            if reason is not None:
                self.stats["refused"] += 1
                return self._mission_ack(sender, mavlink.MAV_MISSION_DENIED, f"mission clear {reason}")
            self._latest = None
        self.stats["accepted"] += 1
        return self._mission_ack(sender, mavlink.MAV_MISSION_ACCEPTED)

    def _on_mission_clear_all(self, msg, sender) -> list:
        mission_type = getattr(msg, "mission_type", 0)
        if mission_type not in (mavlink.MAV_MISSION_TYPE_MISSION, mavlink.MAV_MISSION_TYPE_ALL):
            return self._mission_ack(sender, mavlink.MAV_MISSION_ACCEPTED, mission_type=mission_type)
        if (limited := self._limited()) is not None:
            return self._mission_ack(sender, mavlink.MAV_MISSION_DENIED) + limited
        if (reason := self._refusal()) is not None:
            self.stats["refused"] += 1
            return self._mission_ack(sender, mavlink.MAV_MISSION_DENIED, f"mission clear {reason}")
        self._upload = None
        return self._clear(sender)

    def _guided(self, msg, sender, x: int, y: int) -> list:
        """MISSION_ITEM(_INT) with current = 2: fly to the point and orbit it; current = 3: change
        altitude only (ArduPilot's convention, MAVProxy's ``guided`` and ``changealt``)."""
        if (limited := self._limited()) is not None:
            return self._mission_ack(sender, mavlink.MAV_MISSION_DENIED) + limited
        alt = float(msg.z) if _finite(msg.z) else math.nan
        try:
            if msg.current == 3:
                command = Command("altitude", altitude_m=alt)
            else:
                point = self._point(x, y, msg.frame if msg.frame in GLOBAL_FRAMES else mavlink.MAV_FRAME_MISSION)
                if point is None:
                    raise Refused(mavlink.MAV_RESULT_DENIED, "a go-to needs a point")
                command = Command("orbit", north_m=point[0], east_m=point[1], radius_m=DEFAULT_ORBIT_RADIUS_M,
                                  direction=1.0, altitude_m=alt)
        except Refused as exc:
            self.stats["refused"] += 1
            return self._mission_ack(sender, mavlink.MAV_MISSION_UNSUPPORTED_FRAME
                                     if "frame" in str(exc) else mavlink.MAV_MISSION_DENIED, f"go-to refused: {exc}")
        reason = self._submit(command)
        if reason is not None:
            self.stats["refused"] += 1
            return self._mission_ack(sender, mavlink.MAV_MISSION_INVALID, f"go-to {reason}")
        self.stats["accepted"] += 1
        return self._mission_ack(sender, mavlink.MAV_MISSION_ACCEPTED)

    def _plan(self) -> Plan:
        """The mission a download reads and a start flies: the last one uploaded, else the
        scenario's (none if items cannot describe it)."""
        return self._latest or self._scenario_plan or Plan([], [], frozenset(), 0)

    def _on_mission_request_list(self, msg, sender) -> list:
        mission_type = getattr(msg, "mission_type", 0)
        if mission_type != mavlink.MAV_MISSION_TYPE_MISSION:  # no geofence, no rally points
            return [mavlink.MAVLink_mission_count_message(sender[0], sender[1], 0, mission_type)]
        if (limited := self._limited()) is not None:
            return limited
        self._download = self._plan()
        return [mavlink.MAVLink_mission_count_message(sender[0], sender[1], len(self._download.items),
                                                      mission_type)]

    def _on_mission_request_int(self, msg, sender) -> list:
        if getattr(msg, "mission_type", 0) != mavlink.MAV_MISSION_TYPE_MISSION:
            return self._mission_ack(sender, mavlink.MAV_MISSION_INVALID_SEQUENCE,
                                     mission_type=msg.mission_type)
        plan = self._download if self._download is not None else self._plan()
        if not 0 <= msg.seq < len(plan.items):
            return self._mission_ack(sender, mavlink.MAV_MISSION_INVALID_SEQUENCE)
        it, current = plan.items[msg.seq], self.current
        return [mavlink.MAVLink_mission_item_int_message(
            sender[0], sender[1], msg.seq, it["frame"], it["command"],
            int(current[0] is plan and current[1] == msg.seq),
            it["autocontinue"], it["param1"], it["param2"], it["param3"], it["param4"], it["x"], it["y"],
            it["z"], mavlink.MAV_MISSION_TYPE_MISSION)]

    # A MISSION_REQUEST (deprecated) is answered as MISSION_REQUEST_INT is (the devguide's rule).
    _on_mission_request = _on_mission_request_int

    def _on_mission_ack(self, msg, sender) -> list:
        self._download = None  # the ground station has the mission (or gave up)
        return []

    def _on_mission_set_current(self, msg, sender) -> list:
        """A start from item ``seq``: MISSION_CURRENT follows once it flies, a STATUSTEXT if not."""
        if (limited := self._limited()) is not None:
            return limited
        try:
            reason = self._submit(self._start(msg.seq))
        except Refused as exc:
            reason = f"refused: {exc}"
        self.stats["refused" if reason else "accepted"] += 1
        text = self._say(f"MISSION_SET_CURRENT {reason}") if reason else None
        return [text] if text else []

    def _tick(self, now: float) -> list:
        """An upload's timer: the item asked for again, or the upload given up."""
        up = self._upload
        if up is None or now < up.deadline:
            return []
        if up.retries >= ITEM_RETRIES:
            self._upload = None
            return self._mission_ack(up.peer, mavlink.MAV_MISSION_OPERATION_CANCELLED,
                                     f"mission upload cancelled: no item {len(up.items)} after "
                                     f"{ITEM_RETRIES} requests")
        up.retries += 1
        up.deadline = now + ITEM_TIMEOUT_S
        return self._request_item(up)

    # ---- the flight's side: progress from the telemetry rows --------------------------
    def _sync(self) -> None:
        """Follow the commands the flight applied: which mission each new plan flies."""
        applied = self.commander.applied if self.commander is not None else ()
        for _, c in applied[self._seen:]:
            if c.kind == "mission":
                record = self._records.get(id(c))
                self._stored = record[1] if record is not None and record[0] is c else None
            elif c.kind == "orbit":
                self._flown.append(None)
            elif c.kind == "start":
                self._flown.append(self._stored)
        self._seen = len(applied)

    def on_row(self, t_s: float, get) -> list:
        """A telemetry row (``get(column)``, NaN if absent): the position a command "here"
        uses, and, while an uploaded mission (or the scenario's, if items describe it) is the
        plan flown, MISSION_CURRENT (1 Hz and on change) and MISSION_ITEM_REACHED (each
        waypoint reached, in order)."""
        here = (get("north_m"), get("east_m"), get("h_m"))
        self._here = here
        if self._home is None:  # no flight bound (a replay): home is where the first row is
            lat, lon = get("lat_deg"), get("lon_deg")
            if _finite(lat) and _finite(lon):
                self._home = (lat, lon)
        plan_no, leg, reached = get("plan"), get("leg"), get("waypoints_reached")
        if not (_finite(plan_no) and _finite(leg) and _finite(reached)):
            return []  # a fixed maneuver, or a replay: no mission columns
        self._sync()
        p, leg = int(plan_no), int(leg)
        flown = self._flown[p] if 0 <= p < len(self._flown) else None
        out = []
        if p != self._row_plan:
            self._row_plan, self._reached, self._leg = p, reached, leg
        elif reached > self._reached and flown is not None:
            ended = [i for i in range(self._leg, min(leg, flown.legs)) if i in flown.waypoints]
            for i in ended[-int(reached - self._reached):]:
                out.append(mavlink.MAVLink_mission_item_reached_message(flown.item_of_leg[i]))
        self._reached, self._leg = reached, leg
        if flown is None or not flown.items:
            self.current = (None, -1)
            return out
        done = leg >= flown.legs
        seq = len(flown.items) - 1 if done else flown.item_of_leg[leg]
        state = mavlink.MISSION_STATE_COMPLETE if done else mavlink.MISSION_STATE_ACTIVE
        self.current = (flown, seq)
        if (p, seq, state) != self._current or t_s >= self._next_current_s - 1e-9:
            self._current = (p, seq, state)
            if t_s >= self._next_current_s - 1e-9:
                self._next_current_s = t_s + 1.0
            out.append(mavlink.MAVLink_mission_current_message(seq, len(flown.items), state, 1))
        return out
