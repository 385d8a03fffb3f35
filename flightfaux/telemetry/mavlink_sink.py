"""Live telemetry over MAVLink 2: a ground station (QGroundControl, MAVProxy, Mission
Planner) sees the simulated UAV as a fixed-wing vehicle while it flies or replays.

What is sent, and how often (rates on *sim* time, so a fast run sends the same
messages as a real-time one, only sooner):

    HEARTBEAT, SYS_STATUS       1 Hz, and at least once per *wall* second (a worker thread)
    ATTITUDE, GLOBAL_POSITION_INT, VFR_HUD, SERVO_OUTPUT_RAW    rate_hz
    GPS_RAW_INT                 min(GPS_RATE_HZ, rate_hz), fix 3
    NAMED_VALUE_FLOAT           min(NAMED_RATE_HZ, rate_hz), the names of NAMED_VALUES
    STATUSTEXT                  every event(), "end of run" at close(), and the reason of
                                each command refused
    HOME_POSITION               1 Hz: the start point, on the ground (altitude 0)
    EXTENDED_SYS_STATE          1 Hz: in the air, no VTOL
    MISSION_CURRENT             1 Hz and on change, while a mission the ground station has the
                                items of is flown; MISSION_ITEM_REACHED each waypoint reached
    PARAM_VALUE                 in answer to PARAM_REQUEST_LIST / _READ / _SET (meta["params"])

What the ground station sends is answered by :mod:`flightfaux.telemetry.mavlink_commands`
(commands, the mission protocol, parameters): with a flight's Commander bound
(:meth:`MavlinkSink.bind_commands`, which ``fly`` calls) the commands of the ground
station ``gcs_sysid`` change the flight; without one (a replay) they are refused.

``time_boot_ms`` is sim time.  SERVO_OUTPUT_RAW follows the AETR channel order:
servo1 aileron, servo2 elevator, servo3 throttle, servo4 rudder; a surface maps
linearly from -limit..+limit rad to 1000..2000 us (1500 us centred), thrust from
0..max N to 1000..2000 us, clipped (limits from meta["limits"], else the
:class:`~flightfaux.models.tactical_uav.parameters.TacticalUAV` ones).

A ground station that is missing, stopped or restarted never stalls or ends the
flight: sends that fail are dropped (reported once through ``logging``), and a
TCP link that is refused or lost is retried every RETRY_S seconds by the worker.
"""

from __future__ import annotations

import logging
import math
import re
import select
import threading
import time
from collections import Counter

import numpy as np

from flightfaux.models.tactical_uav.parameters import TacticalUAV
from flightfaux.sim.sink import Sink
# pymavlink, set up for MAVLink 2 there (the wire protocol is fixed at its first import)
from flightfaux.telemetry.mavlink_commands import (GCS_SYSID, PARAM_ID_LEN, CommandLink, Text,
                                                   mavlink, mavutil)

log = logging.getLogger(__name__)

DEFAULT_URL = "udpout:127.0.0.1:14550"
HEARTBEAT_PERIOD_S = 1.0
GPS_RATE_HZ = 2.0
NAMED_RATE_HZ = 2.0
RETRY_S = 2.0
POLL_S = 0.05  # the worker's longest wait, and its time window ...
WORK_PER_POLL_S = 0.01  # ... in which it works at most this long on what arrived (a flood)
STATUS_PERIOD_S = 1.0  # HOME_POSITION and EXTENDED_SYS_STATE
FINAL_HEARTBEATS = 3
STATUSTEXT_LEN = 50
F32_MAX = 3.4028234663852886e38
LIMIT_KEYS = ("aileron_rad", "elevator_rad", "rudder_rad", "thrust_n")

SEVERITY = {"info": mavlink.MAV_SEVERITY_INFO, "warning": mavlink.MAV_SEVERITY_WARNING,
            "error": mavlink.MAV_SEVERITY_ERROR}

# What the SYS_STATUS bitmasks claim: the sensors a simulated autopilot has, the
# control loops it closes, and the geofence bit in health only (MAVProxy reports a
# fence breach when that bit is clear).
_SENSORS = (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
            | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
            | mavlink.MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE | mavlink.MAV_SYS_STATUS_SENSOR_GPS
            | mavlink.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
            | mavlink.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
            | mavlink.MAV_SYS_STATUS_SENSOR_YAW_POSITION | mavlink.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
            | mavlink.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
            | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | mavlink.MAV_SYS_STATUS_AHRS)
_HEALTH = _SENSORS | mavlink.MAV_SYS_STATUS_GEOFENCE

# Controller internals as NAMED_VALUE_FLOAT (MAVLink names are at most 10 characters).
NAMED_VALUES = (
    ("Pin_norm", lambda g: g("P_in_norm")),
    ("Pout_norm", lambda g: g("P_out_norm")),
    ("Kin_norm", lambda g: g("K_in_norm")),
    ("Kout_norm", lambda g: g("K_out_norm")),
    ("h_err_m", lambda g: g("h_cmd_m") - g("h_m")),
    ("phi_e_deg", lambda g: math.degrees(g("phi_cmd_rad") - g("phi_rad"))),
    ("beta_deg", lambda g: math.degrees(g("beta_rad"))),
    ("ric_fail", lambda g: g("riccati_failures")),
    ("saturated", lambda g: g("saturated")),
)

_HOST = r"[A-Za-z0-9_.\-]+"
_NET_URL = re.compile(rf"^(udpout|udpin|udp|tcp|tcpin):({_HOST}):(\d+)$")
_SERIAL_URL = re.compile(r"^/dev/[^,\s]+(,(\d+))?$")


def validate_url(url: str) -> str:
    """Check a MAVLink URL; return it, or raise ValueError with one line saying what is wrong.

    Accepted: ``udpout:HOST:PORT`` (send to a ground station), ``udpin:HOST:PORT`` and
    ``udp:HOST:PORT`` (listen; answer whoever talks to us), ``tcp:HOST:PORT`` (connect to
    a TCP server), ``tcpin:HOST:PORT`` (be a TCP server), ``/dev/DEVICE[,BAUD]`` (serial).
    """
    if not isinstance(url, str):
        raise ValueError(f"MAVLink URL must be a string, got {url!r}")
    m = _NET_URL.match(url)
    if m:
        if not 1 <= int(m.group(3)) <= 65535:
            raise ValueError(f"MAVLink URL {url!r}: port {m.group(3)} is outside 1-65535")
        return url
    m = _SERIAL_URL.match(url)
    if m:
        if m.group(2) is not None and int(m.group(2)) == 0:
            raise ValueError(f"MAVLink URL {url!r}: baud rate must be positive")
        return url
    raise ValueError(f"bad MAVLink URL {url!r}: expected udpout:HOST:PORT, udpin:HOST:PORT, "
                     "udp:HOST:PORT, tcp:HOST:PORT, tcpin:HOST:PORT or /dev/DEVICE[,BAUD]")


def body_to_ned(phi: float, theta: float, psi: float) -> np.ndarray:
    """Rotation matrix from body to NED axes for the 3-2-1 Euler angles (psi, theta, phi)."""
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    sp, cp = math.sin(psi), math.cos(psi)
    return np.array([[ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
                     [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
                     [-st, sf * ct, cf * ct]])


def _int(value: float, lo: int, hi: int, missing: int = 0) -> int:
    """An integer field: rounded and clipped to [lo, hi]; NaN becomes ``missing``."""
    if not math.isfinite(value):
        return missing if math.isnan(value) else (hi if value > 0 else lo)
    return int(min(max(round(value), lo), hi))


def _f32(value: float) -> float:
    """A float field: beyond float32's range it is +-inf (struct would raise); NaN stays NaN."""
    return math.copysign(math.inf, value) if math.isfinite(value) and abs(value) > F32_MAX else value


def _stamp(value: float, bits: int) -> int:
    """A timestamp field: rounded, wrapping like an autopilot's counter does."""
    return int(round(value)) % (1 << bits) if math.isfinite(value) and value > 0 else 0


def _cdeg(angle_deg: float) -> int:
    """An angle as 0..35999 centidegrees; UINT16_MAX (MAVLink's "unknown") when not finite."""
    return int(round(angle_deg * 100)) % 36000 if math.isfinite(angle_deg) else 65535


def _wrap_pi(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def pwm_us(value: float, limit: float, signed: bool = True) -> int:
    """SERVO_OUTPUT_RAW value: -limit..limit (or 0..limit unsigned) to 1000..2000 us, clipped."""
    if signed:
        return _int(1500.0 + 500.0 * min(max(value / limit, -1.0), 1.0), 1000, 2000)
    return _int(1000.0 + 1000.0 * min(max(value / limit, 0.0), 1.0), 1000, 2000)


def _number(value, where: str) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{where} must be a number, got {value!r}") from None


def _limits(given) -> dict[str, float]:
    uav = TacticalUAV()
    limits = {"aileron_rad": uav.aileron_max_rad, "elevator_rad": uav.elevator_max_rad,
              "rudder_rad": uav.rudder_max_rad, "thrust_n": uav.thrust_max_n}
    for key, value in (given or {}).items():
        if key not in limits:
            raise ValueError(f"meta['limits'] has unknown key {key!r}; known: {', '.join(LIMIT_KEYS)}")
        limits[key] = _number(value, f"meta['limits'][{key!r}]")
        if not limits[key] > 0:
            raise ValueError(f"meta['limits'][{key!r}] must be positive, got {value!r}")
    return limits


def _params(given) -> dict[bytes, float]:
    params = {}
    for name, value in (given or {}).items():
        if not (isinstance(name, str) and name.isascii() and 0 < len(name) <= PARAM_ID_LEN):
            raise ValueError(f"meta['params'] name {name!r}: MAVLink needs 1-{PARAM_ID_LEN} ASCII characters")
        params[name.encode()] = _f32(_number(value, f"meta['params'][{name!r}]"))
    return params


def _text_chunks(text: str) -> list[bytes]:
    """STATUSTEXT pieces of at most 50 bytes; a full last piece needs an empty one after it."""
    data = text.encode("ascii", errors="replace")
    chunks = [data[i:i + STATUSTEXT_LEN] for i in range(0, len(data), STATUSTEXT_LEN)] or [b""]
    if len(chunks) > 1 and len(chunks[-1]) == STATUSTEXT_LEN:
        chunks.append(b"")
    return chunks


class _Every:
    """Due once per ``period_s`` of sim time; never bursts to catch up."""

    def __init__(self, period_s: float):
        self.period_s = period_s
        self.next_s: float | None = None

    def due(self, t_s: float) -> bool:
        if self.next_s is not None and t_s < self.next_s - 1e-9:  # 1e-9 s: float rounding of k*dt
            return False
        self.next_s = t_s + self.period_s if self.next_s is None else self.next_s + self.period_s
        if self.next_s <= t_s:  # samples sparser than the stream: restart from now
            self.next_s = t_s + self.period_s
        return True


class _TcpClient(mavutil.mavtcp):
    """pymavlink's TCP client, made quiet: a lost server marks the link lost (the sink
    reconnects later) instead of printing and retrying inside a send."""

    lost = False

    def handle_disconnect(self):
        self.lost = True

    def handle_eof(self):
        self.lost = True


def _connect(url: str, system_id: int, component_id: int):
    ids = {"source_system": system_id, "source_component": component_id}
    if url.startswith("tcp:"):
        return _TcpClient(url[4:], retries=0, **ids)  # one attempt; the worker retries
    if url.startswith("/dev/"):
        device, _, baud = url.partition(",")
        return mavutil.mavlink_connection(device, baud=int(baud or 57600), **ids)
    return mavutil.mavlink_connection(url, **ids)


class MavlinkSink(Sink):
    """Stream a flight to a MAVLink ground station (see the module docstring).

    ``realtime=True`` paces samples to the wall clock (a sample at sim time t is sent
    t - t0 after the first one); otherwise the run goes as fast as it can.
    ``gcs_sysid``: the system id of the ground station whose commands are obeyed.
    ``sent`` counts the messages sent, by type.
    """

    def __init__(self, url: str = DEFAULT_URL, system_id: int = 1, component_id: int = 1,
                 rate_hz: float = 10.0, realtime: bool = False, gcs_sysid: int = GCS_SYSID):
        self.url = validate_url(url)
        for name, value in (("system_id", system_id), ("component_id", component_id)):
            if not (isinstance(value, int) and 1 <= value <= 255):
                raise ValueError(f"MavlinkSink: {name} must be an integer 1-255, got {value!r}")
        if not (math.isfinite(rate_hz) and rate_hz > 0):
            raise ValueError(f"MavlinkSink: rate_hz must be positive, got {rate_hz!r}")
        self.system_id, self.component_id = system_id, component_id
        self.rate_hz, self.realtime = float(rate_hz), bool(realtime)
        self.link = CommandLink(system_id, component_id, gcs_sysid)  # ValueError for a bad id
        self.sent: Counter[str] = Counter()
        self._conn = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._worker: threading.Thread | None = None
        self._warned: set[str] = set()
        self._next_attempt = 0.0
        self._last_heartbeat_wall = -math.inf
        self._origin: tuple[float, float] | None = None  # (first sample's t_s, its wall time)
        self._text_id = 0

    # ---- commands -----------------------------------------------------------
    def bind_commands(self, commander) -> None:
        """Obey the ground station's commands through ``commander`` (the flight's
        :class:`~flightfaux.scenarios.commands.Commander`); called before ``open``."""
        self.link.bind(commander)

    # ---- the Sink contract ------------------------------------------------
    def open(self, meta: dict) -> None:
        super().open(meta)
        self._index = {name: i for i, name in enumerate(self.columns)}
        self._limits = _limits(meta.get("limits"))
        self.link.open(_params(meta.get("params")))
        fast, gps, named = (1.0 / self.rate_hz, 1.0 / min(GPS_RATE_HZ, self.rate_hz),
                            1.0 / min(NAMED_RATE_HZ, self.rate_hz))
        self._streams = [(_Every(HEARTBEAT_PERIOD_S), lambda t, g: self._send_heartbeat()),
                         (_Every(fast), self._send_state), (_Every(gps), self._send_gps),
                         (_Every(named), self._send_named),
                         (_Every(STATUS_PERIOD_S), lambda t, g: self._deliver(self.link.status(t)))]
        if not self.url.startswith("tcp:"):  # a TCP connect may block: the worker makes it
            self._try_connect()
        self._worker = threading.Thread(target=self._serve, name=f"mavlink {self.url}", daemon=True)
        self._worker.start()

    def samples(self, t_s, rows) -> None:
        t_s = np.asarray(t_s, dtype=float).reshape(-1)
        if t_s.size == 0:
            return
        rows = np.asarray(rows, dtype=float).reshape(len(t_s), -1)
        for t, row in zip(t_s.tolist(), rows):
            if self.realtime:
                self._pace(t)
            get = self._getter(row)
            with self._lock:
                for every, send in self._streams:
                    if every.due(t):
                        send(t, get)
                self._deliver(self.link.on_row(t, get))  # mission progress; the position "here"

    def event(self, t_s: float, text: str, level: str = "info") -> None:
        if level not in SEVERITY:
            raise ValueError(f"event level {level!r}: use one of {', '.join(SEVERITY)}")
        with self._lock:
            self._send_text(str(text), SEVERITY[level])

    def close(self, summary: dict) -> None:
        self._stop.set()
        if self._worker is not None:
            self._worker.join(timeout=1.0)  # a worker stuck in a TCP connect is a daemon
        with self._lock:
            if self._conn is None:
                return
            self._send_text("end of run", mavlink.MAV_SEVERITY_INFO)
            for _ in range(FINAL_HEARTBEATS):  # disarmed and standing by: the run is over
                self._send_heartbeat(armed=False)
            self._conn.close()
            self._conn = None

    # ---- connection and worker -------------------------------------------
    def _warn_once(self, key: str, message: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            log.warning(message)

    def _try_connect(self) -> None:
        self._next_attempt = time.monotonic() + RETRY_S
        try:
            conn = _connect(self.url, self.system_id, self.component_id)
        except (OSError, ImportError) as exc:
            self._warn_once("connect", f"MAVLink: cannot open {self.url} ({exc}); the flight goes on, "
                                       f"retrying every {RETRY_S:g} s")
            return
        with self._lock:
            if self._stop.is_set():  # closed while connecting
                conn.close()
            else:
                self._conn = conn

    def _serve(self) -> None:
        """Worker: (re)connect, answer the ground station (off the lock but for the sends),
        keep heartbeats going in wall time.  Its work on what arrives takes at most
        WORK_PER_POLL_S in each POLL_S, however much arrives."""
        window_end, worked = -math.inf, 0.0
        while not self._stop.is_set():
            with self._lock:
                if getattr(self._conn, "lost", False):
                    self._conn.close()
                    self._conn = None
                    self._warn_once("lost", f"MAVLink: lost {self.url}; reconnecting every {RETRY_S:g} s")
            conn = self._conn
            if conn is None:
                if time.monotonic() >= self._next_attempt:
                    self._try_connect()
                self._stop.wait(POLL_S)
                continue
            started = time.monotonic()
            if started >= window_end:
                window_end, worked = started + POLL_S, 0.0
            try:
                out, clients = self.link.poll(conn, self._lock, WORK_PER_POLL_S - worked)
            except Exception as exc:  # never the worker's end: the link goes on unanswered
                self._warn_once("poll", f"MAVLink: reading {self.url} failed ({exc!r}); the flight goes on")
                out, clients = [], set()
            with self._lock:
                if self._conn is conn:
                    for addr in clients:  # a udpin link sends to every station that spoke MAVLink
                        conn.clients.add(addr)
                        conn.clients_last_alive[addr] = time.time()
                    self._deliver(out)
                    if time.monotonic() - self._last_heartbeat_wall >= HEARTBEAT_PERIOD_S:
                        self._send_heartbeat()
            worked += time.monotonic() - started
            if worked >= WORK_PER_POLL_S:  # flooded: the flight has the rest of the window
                self._stop.wait(max(0.0, window_end - time.monotonic()))
            else:
                self._wait_readable(conn)

    def _wait_readable(self, conn) -> None:
        """Until a datagram arrives (UDP) or POLL_S has passed."""
        port = getattr(conn, "port", None) if isinstance(conn, mavutil.mavudp) else None
        if port is None:
            self._stop.wait(POLL_S)
            return
        try:
            select.select([port], [], [], POLL_S)
        except (OSError, ValueError):  # closed under us
            self._stop.wait(POLL_S)

    def _pace(self, t: float) -> None:
        now = time.monotonic()
        if self._origin is None:
            self._origin = (t, now)
        delay = self._origin[1] + (t - self._origin[0]) - now
        if delay > 0:
            time.sleep(delay)

    def _getter(self, row):
        index = self._index

        def get(name: str) -> float:
            i = index.get(name)
            return float(row[i]) if i is not None else math.nan
        return get

    # ---- messages (called with the lock held) ------------------------------
    def _deliver(self, out) -> None:
        """Send what the command link made: messages, and texts as STATUSTEXT."""
        for item in out:
            if isinstance(item, Text):
                self._send_text(item.text, item.severity)
            else:
                self._send(item)

    def _send(self, msg) -> None:
        if self._conn is None:
            return
        try:
            self._conn.mav.send(msg)
        except OSError as exc:
            self._warn_once("send", f"MAVLink: sending to {self.url} failed ({exc}); the flight goes on")
            return
        self.sent[msg.get_type()] += 1

    def _send_heartbeat(self, armed: bool = True) -> None:
        if self._conn is None:
            return
        mav = self._conn.mav
        base_mode = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)
        state = mavlink.MAV_STATE_ACTIVE if armed else mavlink.MAV_STATE_STANDBY
        self._send(mav.heartbeat_encode(mavlink.MAV_TYPE_FIXED_WING, mavlink.MAV_AUTOPILOT_GENERIC,
                                        base_mode, 0, state))
        self._send(mav.sys_status_encode(_SENSORS, _SENSORS, _HEALTH, 0, 65535, -1, -1,
                                         0, 0, 0, 0, 0, 0))
        self._last_heartbeat_wall = time.monotonic()

    @staticmethod
    def _ground_velocity(g) -> np.ndarray:
        """NED velocity (m/s): the body velocity rotated by the attitude."""
        return body_to_ned(g("phi_rad"), g("theta_rad"), g("psi_rad")) @ [g("u_mps"), g("v_mps"), g("w_mps")]

    def _send_state(self, t: float, g) -> None:
        if self._conn is None:
            return
        mav, ms = self._conn.mav, _stamp(t * 1e3, 32)
        phi, theta, psi = g("phi_rad"), g("theta_rad"), g("psi_rad")
        vn, ve, vd = self._ground_velocity(g)
        h_m, heading_deg = g("h_m"), math.degrees(psi)
        self._send(mav.attitude_encode(ms, *(_f32(a) for a in (phi, theta, _wrap_pi(psi), g("p_radps"),
                                                                 g("q_radps"), g("r_radps")))))
        self._send(mav.global_position_int_encode(
            ms, _int(g("lat_deg") * 1e7, -900_000_000, 900_000_000),
            _int(g("lon_deg") * 1e7, -1_800_000_000, 1_800_000_000),
            # flat terrain at sea level: height above home = height above mean sea level
            _int(h_m * 1e3, -2**31, 2**31 - 1), _int(h_m * 1e3, -2**31, 2**31 - 1),
            _int(vn * 100, -32768, 32767), _int(ve * 100, -32768, 32767), _int(vd * 100, -32768, 32767),
            _cdeg(heading_deg)))
        self._send(mav.vfr_hud_encode(_f32(g("airspeed_mps")), _f32(math.hypot(vn, ve)),
                                      _int(heading_deg % 360.0, 0, 360) % 360,
                                      _int(100.0 * g("thrust_n") / self._limits["thrust_n"], 0, 100),
                                      _f32(h_m), _f32(-vd)))
        lim = self._limits
        self._send(mav.servo_output_raw_encode(
            _stamp(t * 1e6, 32), 0,
            pwm_us(g("aileron_rad"), lim["aileron_rad"]), pwm_us(g("elevator_rad"), lim["elevator_rad"]),
            pwm_us(g("thrust_n"), lim["thrust_n"], signed=False), pwm_us(g("rudder_rad"), lim["rudder_rad"]),
            0, 0, 0, 0))

    def _send_gps(self, t: float, g) -> None:
        if self._conn is None:
            return
        vn, ve, _ = self._ground_velocity(g)
        ground_mps = math.hypot(vn, ve)
        # course over ground is undefined when (nearly) still: UINT16_MAX means unknown
        course_deg = math.degrees(math.atan2(ve, vn)) if ground_mps > 0.1 else math.nan
        self._send(self._conn.mav.gps_raw_int_encode(
            _stamp(t * 1e6, 64), mavlink.GPS_FIX_TYPE_3D_FIX,
            _int(g("lat_deg") * 1e7, -900_000_000, 900_000_000),
            _int(g("lon_deg") * 1e7, -1_800_000_000, 1_800_000_000),
            _int(g("h_m") * 1e3, -2**31, 2**31 - 1), 100, 100,  # HDOP, VDOP 1.0: a perfect simulated fix
            _int(ground_mps * 100, 0, 65534), _cdeg(course_deg), 12))

    def _send_named(self, t: float, g) -> None:
        if self._conn is None:
            return
        ms = _stamp(t * 1e3, 32)
        for name, value in NAMED_VALUES:
            self._send(self._conn.mav.named_value_float_encode(ms, name.encode(), _f32(value(g))))

    def _send_text(self, text: str, severity: int) -> None:
        if self._conn is None:
            return
        chunks = _text_chunks(text)
        text_id = 0
        if len(chunks) > 1:  # a long text: chunks share a nonzero id and count up
            self._text_id = self._text_id % 65535 + 1
            text_id = self._text_id
        for seq, chunk in enumerate(chunks):
            self._send(self._conn.mav.statustext_encode(severity, chunk, text_id, seq))
