"""MavlinkSink against real receivers: a pymavlink ground station in another process,
MAVProxy, in-process sockets, and nobody at all."""

from __future__ import annotations

import logging
import math
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from flightfaux.telemetry.mavlink_sink import MavlinkSink, mavlink, mavutil, validate_url

DURATION_S, RATE_HZ = 20.0, 10.0
SHORT_TEXT = "turn entry"
LONG_TEXT = "saturation: elevator at its limit for 1.2 s while the outer loop asked for more pitch"
F32_EPS = float(np.finfo(np.float32).eps)


def wait_until(predicate, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


def stream(sink: MavlinkSink, turn, block_s: float = 1.0) -> None:
    """Feed the turn to the sink in blocks, like a flight loop."""
    n = int(round(block_s * 20))
    for i in range(0, len(turn.t_s), n):
        sink.samples(turn.t_s[i:i + n], turn.rows[i:i + n])


def wrap_pi(a):
    return np.angle(np.exp(1j * np.asarray(a)))


@pytest.fixture(scope="module")
def received(turn, ground_station, free_port):
    """One fast 20 s flight streamed to a ground station in another process."""
    port = free_port()
    with ground_station(port) as gcs:
        sink = MavlinkSink(f"udpout:127.0.0.1:{port}", rate_hz=RATE_HZ)
        sink.open(turn.meta)
        stream(sink, turn)
        sink.event(12.0, SHORT_TEXT)
        sink.event(15.0, LONG_TEXT, "warning")
        # the station asks for parameters on its first packet; the sink's worker answers
        assert wait_until(lambda: sink.sent["PARAM_VALUE"] >= len(turn.meta["params"]), 3.0)
        sink.close({"completed": True})
    return gcs


def by_time(turn, messages, stamp="time_boot_ms", scale=1e3):
    """Rows of the turn matching each message's timestamp (sim time)."""
    index = {int(round(t * scale)): i for i, t in enumerate(turn.t_s)}
    return np.array([index[m[stamp]] for m in messages])


def test_every_frame_is_mavlink2_from_vehicle_1_1(received):
    assert received.messages
    assert {(m["sys"], m["comp"], m["v2"]) for m in received.messages} == {(1, 1, True)}


def test_message_types_and_rates(received):
    kinds = {m["msg"] for m in received.messages}
    assert {"HEARTBEAT", "SYS_STATUS", "ATTITUDE", "GLOBAL_POSITION_INT", "VFR_HUD", "GPS_RAW_INT",
            "SERVO_OUTPUT_RAW", "NAMED_VALUE_FLOAT", "STATUSTEXT", "PARAM_VALUE"} <= kinds
    # A stream is due on the first sample of each of its periods: rate x duration
    # messages, +-1 for where the last period ends.  Loopback with a reader that only
    # stores datagrams loses nothing, so no allowance for loss.
    for kind in ("ATTITUDE", "GLOBAL_POSITION_INT", "VFR_HUD", "SERVO_OUTPUT_RAW"):
        assert abs(len(received.of(kind)) - RATE_HZ * DURATION_S) <= 1, kind
    assert abs(len(received.of("GPS_RAW_INT")) - 2.0 * DURATION_S) <= 1
    named = [m["name"] for m in received.of("NAMED_VALUE_FLOAT")]
    for name in ("Pin_norm", "Pout_norm", "Kin_norm", "Kout_norm", "h_err_m", "beta_deg", "ric_fail"):
        assert abs(named.count(name) - 2.0 * DURATION_S) <= 1, name
    # once per sim second at least (the worker adds wall-clock ones, close() a few more)
    assert len(received.of("HEARTBEAT")) >= DURATION_S
    assert len(received.of("SYS_STATUS")) >= DURATION_S


def test_heartbeat_and_health(received):
    beats = received.of("HEARTBEAT")
    flying, final = beats[:-3], beats[-3:]
    for hb in flying:
        assert hb["type"] == mavlink.MAV_TYPE_FIXED_WING and hb["autopilot"] == mavlink.MAV_AUTOPILOT_GENERIC
        assert hb["base_mode"] & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        assert hb["base_mode"] & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        assert hb["system_status"] == mavlink.MAV_STATE_ACTIVE
    for hb in final:  # after "end of run": disarmed, standing by
        assert not hb["base_mode"] & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    for st in received.of("SYS_STATUS"):
        assert st["onboard_control_sensors_health"] & mavlink.MAV_SYS_STATUS_GEOFENCE
        assert st["onboard_control_sensors_health"] & st["onboard_control_sensors_present"] == \
            st["onboard_control_sensors_present"]


def test_attitude_equals_rows_to_float32(turn, received):
    att = received.of("ATTITUDE")
    i = by_time(turn, att)
    got = np.array([[m[k] for k in ("roll", "pitch", "yaw", "rollspeed", "pitchspeed", "yawspeed")] for m in att])
    want = np.c_[turn.col("phi_rad")[i], turn.col("theta_rad")[i], turn.col("psi_rad")[i],
                 turn.col("p_radps")[i], turn.col("q_radps")[i], turn.col("r_radps")[i]]
    # float32 rounding: half an ulp, |x| eps/2; yaw is compared modulo 2 pi
    # (MAVLink's yaw is in [-pi, pi], the flight's psi keeps turning).
    tol = np.abs(want) * F32_EPS / 2 + 1e-15
    for k in (0, 1, 3, 4, 5):
        assert np.all(np.abs(got[:, k] - want[:, k]) <= tol[:, k])
    assert np.all(np.abs(wrap_pi(got[:, 2] - want[:, 2])) <= math.pi * F32_EPS)
    assert np.all(np.abs(got[:, 2]) <= math.pi)


def test_position_and_velocity_match_the_turn(turn, received):
    gpi = received.of("GLOBAL_POSITION_INT")
    i = by_time(turn, gpi)
    lat = np.array([m["lat"] for m in gpi]) * 1e-7
    lon = np.array([m["lon"] for m in gpi]) * 1e-7
    alt_m = np.array([m["alt"] for m in gpi]) * 1e-3
    # integer degE7 and mm: rounding errs by at most half a unit
    assert np.max(np.abs(lat - turn.col("lat_deg")[i])) <= 1e-7
    assert np.max(np.abs(lon - turn.col("lon_deg")[i])) <= 1e-7
    assert np.max(np.abs(alt_m - turn.col("h_m")[i])) <= 1e-3
    assert np.array_equal([m["relative_alt"] for m in gpi], [m["alt"] for m in gpi])
    # The sink rotates body velocities to NED itself; the closed-form ground velocity
    # V (cos psi, sin psi, 0) of the turn is the reference.  cm/s rounding: 0.5 cm/s.
    v_cms = np.array([[m["vx"], m["vy"], m["vz"]] for m in gpi])
    assert np.max(np.abs(v_cms / 100.0 - turn.v_ned_mps[i])) <= 0.01
    hdg = np.array([m["hdg"] for m in gpi]) / 100.0
    assert np.all((0 <= hdg) & (hdg < 360))
    assert np.max(np.abs(wrap_pi(np.radians(hdg) - turn.col("psi_rad")[i]))) <= np.radians(0.01)


def test_hud_and_gps(turn, received):
    hud = received.of("VFR_HUD")
    i = by_time(turn, received.of("ATTITUDE"))  # VFR_HUD has no stamp; it is sent with ATTITUDE
    assert len(hud) == len(i)
    # float32 of values near 1000 m and 40 m/s: relative eps/2
    assert np.allclose([m["alt"] for m in hud], turn.col("h_m")[i], rtol=F32_EPS, atol=0)
    assert np.allclose([m["airspeed"] for m in hud], turn.col("airspeed_mps")[i], rtol=F32_EPS, atol=0)
    assert np.allclose([m["groundspeed"] for m in hud], np.hypot(*turn.v_ned_mps[i, :2].T), rtol=1e-6)
    assert np.allclose([m["climb"] for m in hud], -turn.v_ned_mps[i, 2], atol=1e-5)
    throttle = np.clip(100 * turn.col("thrust_n")[i] / turn.meta["limits"]["thrust_n"], 0, 100)
    assert np.max(np.abs(np.array([m["throttle"] for m in hud]) - throttle)) <= 0.5
    gps = received.of("GPS_RAW_INT")
    j = by_time(turn, gps, "time_usec", 1e6)
    assert {m["fix_type"] for m in gps} == {3}
    assert np.max(np.abs(np.array([m["lat"] for m in gps]) * 1e-7 - turn.col("lat_deg")[j])) <= 1e-7
    assert np.max(np.abs(np.array([m["vel"] for m in gps]) / 100 - 40.0)) <= 0.01
    cog = np.radians([m["cog"] / 100 for m in gps])  # course = direction of the closed-form velocity
    assert np.max(np.abs(wrap_pi(cog - np.arctan2(turn.v_ned_mps[j, 1], turn.v_ned_mps[j, 0])))) <= np.radians(0.01)


def test_servo_outputs_map_limits_to_1000_2000_us(turn, received):
    servo = received.of("SERVO_OUTPUT_RAW")
    i = by_time(turn, servo, "time_usec", 1e6)
    lim = turn.meta["limits"]
    got = np.array([[m[f"servo{k}_raw"] for k in (1, 2, 3, 4)] for m in servo])
    want = np.c_[1500 + 500 * np.clip(turn.col("aileron_rad")[i] / lim["aileron_rad"], -1, 1),
                 1500 + 500 * np.clip(turn.col("elevator_rad")[i] / lim["elevator_rad"], -1, 1),
                 1000 + 1000 * np.clip(turn.col("thrust_n")[i] / lim["thrust_n"], 0, 1),
                 1500 + 500 * np.clip(turn.col("rudder_rad")[i] / lim["rudder_rad"], -1, 1)]
    assert np.max(np.abs(got - want)) <= 0.5  # whole microseconds
    assert got.min() >= 1000 and got.max() <= 2000
    # the synthetic elevator and thrust go beyond their limits, so the clip is exercised
    assert {1000, 2000} <= set(got[:, 1]) and {1000, 2000} <= set(got[:, 2])


def test_named_values(turn, received):
    named = [m for m in received.of("NAMED_VALUE_FLOAT") if m["name"] == "h_err_m"]
    i = by_time(turn, named)
    want = turn.col("h_cmd_m")[i] - turn.col("h_m")[i]
    assert np.allclose([m["value"] for m in named], want, rtol=F32_EPS, atol=1e-9)
    fails = [m for m in received.of("NAMED_VALUE_FLOAT") if m["name"] == "ric_fail"]
    assert [m["value"] for m in fails] == list(turn.col("riccati_failures")[by_time(turn, fails)])


def test_events_as_statustext(received):
    texts = received.of("STATUSTEXT")
    short = [m for m in texts if m["text"] == SHORT_TEXT]
    assert len(short) == 1 and short[0]["severity"] == mavlink.MAV_SEVERITY_INFO and short[0]["id"] == 0
    chunks = [m for m in texts if m["id"] != 0]
    assert [m["chunk_seq"] for m in chunks] == list(range(len(chunks))) and len(chunks) == 2
    assert "".join(m["text"] for m in chunks) == LONG_TEXT
    assert {m["severity"] for m in chunks} == {mavlink.MAV_SEVERITY_WARNING}
    assert texts[-1]["text"] == "end of run"


def test_parameter_list_answered(turn, received):
    values = received.of("PARAM_VALUE")
    params = turn.meta["params"]
    assert {m["param_id"]: m["param_value"] for m in values} == {k: float(np.float32(v)) for k, v in params.items()}
    assert {m["param_count"] for m in values} == {len(params)}
    assert sorted(m["param_index"] for m in values) == list(range(len(params)))
    assert {m["param_type"] for m in values} == {mavlink.MAV_PARAM_TYPE_REAL32}


def test_parameter_read_and_set(turn, free_port):
    port = free_port()
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255, source_component=190)
    sink = MavlinkSink(f"udpout:127.0.0.1:{port}")
    try:
        sink.open(turn.meta)
        sink.samples(turn.t_s[:1], turn.rows[:1])
        assert gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=3) is not None
        names = list(turn.meta["params"])

        def ask(send, timeout_s=2.0):
            send()
            return gcs.recv_match(type="PARAM_VALUE", blocking=True, timeout=timeout_s)

        by_name = ask(lambda: gcs.mav.param_request_read_send(1, 1, b"u0_mps", -1))
        assert (by_name.param_id, by_name.param_value, by_name.param_index) == ("u0_mps", 40.0, names.index("u0_mps"))
        by_index = ask(lambda: gcs.mav.param_request_read_send(1, 1, b"", 1))
        assert by_index.param_id == names[1]
        # the sink only reads: a PARAM_SET is answered with the value unchanged
        refused = ask(lambda: gcs.mav.param_set_send(1, 1, b"R1_h", 99.0, mavlink.MAV_PARAM_TYPE_REAL32))
        assert (refused.param_id, refused.param_value) == ("R1_h", 10.0)
        # a request for another vehicle is not ours to answer (answers above took one
        # worker poll, 50 ms; ten polls of silence is a clear no)
        assert ask(lambda: gcs.mav.param_request_list_send(7, 1), 0.5) is None
    finally:
        sink.close({})
        gcs.close()


def test_values_beyond_their_fields_are_clamped_not_raised(turn, free_port):
    """A diverging run must not crash the sink: struct.pack raises on out-of-range values."""
    row = turn.rows[:1].copy()
    cols = list(turn.meta["columns"])
    for name, value in (("lat_deg", 1e9), ("lon_deg", -1e9), ("h_m", 1e12), ("u_mps", 1e6),
                        ("airspeed_mps", 1e40), ("P_in_norm", 1e300), ("h_cmd_m", np.nan), ("thrust_n", np.inf)):
        row[0, cols.index(name)] = value
    port = free_port()
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255, source_component=190)
    sink = MavlinkSink(f"udpout:127.0.0.1:{port}")
    try:
        sink.open(turn.meta)
        sink.samples(turn.t_s[:1], row)
        wanted, got = {"GLOBAL_POSITION_INT", "VFR_HUD", "SERVO_OUTPUT_RAW", "Pin_norm", "h_err_m"}, {}
        while not wanted <= set(got) and (m := gcs.recv_match(blocking=True, timeout=1)) is not None:
            got[m.name if m.get_type() == "NAMED_VALUE_FLOAT" else m.get_type()] = m
    finally:
        sink.close({})
        gcs.close()
    gpi = got["GLOBAL_POSITION_INT"]
    # the extremes of each field: lat +-90 deg, lon +-180 deg, int32 mm, int16 cm/s
    assert (gpi.lat, gpi.lon, gpi.alt, gpi.vx) == (900_000_000, -1_800_000_000, 2**31 - 1, 32767)
    assert got["VFR_HUD"].airspeed == math.inf and got["VFR_HUD"].throttle == 100
    assert got["SERVO_OUTPUT_RAW"].servo3_raw == 2000
    assert got["Pin_norm"].value == math.inf and math.isnan(got["h_err_m"].value)


def test_nobody_listening_neither_raises_nor_stalls(turn, free_port):
    sink = MavlinkSink(f"udpout:127.0.0.1:{free_port()}")
    start = time.monotonic()
    sink.open(turn.meta)
    stream(sink, turn)
    sink.event(1.0, SHORT_TEXT)
    sink.close({})
    # ~1500 messages at ~25 us each; 3 s leaves room for a loaded 2-core machine
    assert time.monotonic() - start < 3.0
    assert sink.sent["ATTITUDE"] == RATE_HZ * DURATION_S


def test_tcp_without_server_warns_once_and_carries_on(turn, free_port, caplog):
    url = f"tcp:127.0.0.1:{free_port(socket.SOCK_STREAM)}"
    sink = MavlinkSink(url)
    start = time.monotonic()
    with caplog.at_level(logging.WARNING, logger="flightfaux.telemetry.mavlink_sink"):
        sink.open(turn.meta)
        stream(sink, turn)
        time.sleep(0.2)  # the worker's first connect attempt is refused at once on loopback
        sink.event(1.0, SHORT_TEXT)
        sink.close({})
    assert time.monotonic() - start < 3.0
    warnings = [r.getMessage() for r in caplog.records]
    assert len(warnings) == 1 and url in warnings[0]
    assert sink.sent["ATTITUDE"] == 0


def test_tcp_server_restarted_mid_flight(turn, free_port):
    """The station drops the TCP link; the flight goes on and the sink reconnects."""
    server = socket.create_server(("127.0.0.1", free_port(socket.SOCK_STREAM)))
    server.settimeout(5)
    url = f"tcp:127.0.0.1:{server.getsockname()[1]}"
    sink = MavlinkSink(url)
    try:
        sink.open(turn.meta)
        first, _ = server.accept()
        sink.samples(turn.t_s[:20], turn.rows[:20])
        first.settimeout(2)
        assert first.recv(1)[0] == 0xFD  # a MAVLink 2 frame arrived
        first.close()
        start = time.monotonic()
        for k in range(20, 100):  # the flight goes on while the link is down
            sink.samples(turn.t_s[k:k + 1], turn.rows[k:k + 1])
        assert time.monotonic() - start < 1.0
        second, _ = server.accept()  # the worker retries every RETRY_S
        second.settimeout(3)
        assert second.recv(1)[0] == 0xFD  # heartbeats (wall clock) resume on the new link
        second.close()
    finally:
        sink.close({})
        server.close()


def test_heartbeats_keep_coming_in_wall_time(turn, free_port):
    sink = MavlinkSink(f"udpout:127.0.0.1:{free_port()}")
    sink.open(turn.meta)
    sink.samples(turn.t_s[:1], turn.rows[:1])  # sim time stands still at 0
    time.sleep(2.3)
    beats = sink.sent["HEARTBEAT"]
    sink.close({})
    # one for t = 0, then one per wall second (worker polls every 50 ms): >= 3 by 2.3 s
    assert beats >= 3


def test_realtime_paces_to_the_wall_clock(turn, free_port):
    sink = MavlinkSink(f"udpout:127.0.0.1:{free_port()}", realtime=True)
    sink.open(turn.meta)
    start = time.monotonic()
    sink.samples(turn.t_s[:21], turn.rows[:21])  # 0 .. 1.0 s of sim time
    elapsed = time.monotonic() - start
    sink.close({})
    # sleep() never returns early; 0.3 s covers scheduling delays on a busy machine
    assert 1.0 - 1e-3 <= elapsed < 1.3


@pytest.mark.parametrize("url", ["udpout:127.0.0.1:14550", "udpin:0.0.0.0:14550", "udp:localhost:14550",
                                 "tcp:127.0.0.1:5760", "tcpin:0.0.0.0:5760", "/dev/ttyUSB0", "/dev/ttyACM0,57600"])
def test_good_urls(url):
    assert validate_url(url) == url


@pytest.mark.parametrize("url", ["", "udpout:127.0.0.1", "udpout::14550", "udpout:127.0.0.1:0",
                                 "udpout:127.0.0.1:70000", "udpout:127.0.0.1:port", "http://127.0.0.1:14550",
                                 "127.0.0.1:14550", "tcp:127.0.0.1:5760:1", "/dev/", "/dev/ttyUSB0,fast",
                                 "/dev/ttyUSB0,0", "udpout:host name:14550"])
def test_malformed_urls_raise_value_error_naming_them(url):
    with pytest.raises(ValueError) as err:
        validate_url(url)
    assert repr(url) in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(ValueError):
        MavlinkSink(url)


def _mavproxy() -> Path | None:
    exe = Path(sys.executable).parent / "mavproxy.py"
    return exe if exe.exists() else None


@pytest.mark.skipif(_mavproxy() is None,
                    reason="MAVProxy is not installed: pip install --no-deps MAVProxy pyserial")
def test_mavproxy_detects_the_vehicle(turn, free_port, tmp_path):
    port = free_port()
    proc = subprocess.Popen([sys.executable, str(_mavproxy()), f"--master=udpin:127.0.0.1:{port}", "--daemon",
                             f"--state-basedir={tmp_path}", f"--logfile={tmp_path / 'flight.tlog'}"],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines: queue.Queue[str] = queue.Queue()
    threading.Thread(target=lambda: [lines.put(line) for line in proc.stdout], daemon=True).start()
    seen: list[str] = []

    def wait_for(text: str, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                seen.append(lines.get(timeout=0.1))
            except queue.Empty:
                continue
            if text in seen[-1]:
                return True
        return False

    try:
        assert wait_for("Waiting for heartbeat", 15), "".join(seen)
        sink = MavlinkSink(f"udpout:127.0.0.1:{port}", realtime=True)
        sink.open(turn.meta)
        sink.samples(turn.t_s[:41], turn.rows[:41])  # 2 s in real time, as a user would watch it
        sink.close({})
        assert wait_for("Detected vehicle 1:1", 5), "".join(seen)
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()
    tlog = mavutil.mavlink_connection(str(tmp_path / "flight.tlog"))
    beats = []
    while (msg := tlog.recv_match(type="HEARTBEAT")) is not None:
        if (msg.get_srcSystem(), msg.get_srcComponent()) == (1, 1):
            beats.append(msg)
    assert beats and all(b.type == mavlink.MAV_TYPE_FIXED_WING for b in beats)


@pytest.mark.parametrize("meta, words", [
    ({"limits": {"aileron_rad": -0.3}}, "aileron_rad"),
    ({"limits": {"flaps_rad": 0.3}}, "flaps_rad"),
    ({"params": {"a_name_of_17_char": 1.0}}, "a_name_of_17_char"),
    ({"params": {"R1": "ten"}}, "R1"),
])
def test_bad_meta_is_a_value_error_naming_the_key(turn, meta, words):
    sink = MavlinkSink("udpout:127.0.0.1:9")
    with pytest.raises(ValueError, match=words):
        sink.open({**turn.meta, **meta})
    sink.close({})
