"""A scripted MAVLink ground station for the command tests, run in a process of its own:

    python ground_station.py PORT SCRIPT.json OUT.json

It listens on udpin 127.0.0.1:PORT (system 255, component 190, as QGroundControl), records
every message the vehicle sends (decoded by pymavlink, one parser per datagram, with the
wall time it arrived), runs the steps of SCRIPT (a JSON list) in order once the vehicle's
first telemetry has arrived, and writes {"results": [one per step], "messages": [...]} to
OUT, with "marks": the number of messages received when each step began.  Steps
(``{"do": ...}``):

    sleep       s                              wait
    command     kind ("long"|"int"), command, params (7 numbers, NaN allowed), frame,
                sysid, target ([sys, comp]), timeout -> the COMMAND_ACK for it (or None)
                and the STATUSTEXT texts that came with it
    send        type, fields (the encoder's arguments), sysid, repeat; reply (a message type)
                and where ({field: value}) -> that reply (or None) and the texts with it
    raw         hex (bytes sent as one datagram), repeat
    upload      items ([frame, command, p1, p2, p3, p4, x, y, z] each), legacy (MISSION_ITEM)
                -> {"ack": MISSION_ACK type or None, "requested": [seq...], "texts": [...]}
    download    -> {"count": n, "items": [MISSION_ITEM_INT dicts]}
    until       type, count, timeout -> how many of that type arrived in all
    flood       n, seconds, seed -> datagrams sent (junk, truncated frames, other senders, ...)
    burst       n, command, params -> the COMMAND_ACK results of n copies sent back to back
    end         timeout: until the vehicle's "end of run" STATUSTEXT
"""

from __future__ import annotations

import json
import math
import os
import random
import socket
import sys
import threading
import time

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402

mavlink = mavutil.mavlink
SYSID, COMPID = 255, 190


class Station:
    def __init__(self, port: int):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
        self.sock.bind(("127.0.0.1", port))
        self.sock.settimeout(0.05)
        self.peer = None
        self.messages: list[dict] = []
        self.cond = threading.Condition()
        self.stop = False
        self.encoders = {}
        threading.Thread(target=self._receive, daemon=True).start()

    def _receive(self) -> None:
        while not self.stop:
            try:
                data, addr = self.sock.recvfrom(65535)
            except socket.timeout:
                continue
            except OSError:
                return
            parser = mavlink.MAVLink(None)
            parser.robust_parsing = True
            msgs = parser.parse_buffer(data) or []
            now = time.monotonic()
            with self.cond:
                self.peer = self.peer or addr
                for m in msgs:
                    if m.get_type() == "BAD_DATA":
                        continue
                    d = {k: v for k, v in m.to_dict().items() if k != "mavpackettype"}
                    for k, v in d.items():
                        if isinstance(v, (bytes, bytearray)):
                            d[k] = list(v)
                    self.messages.append({"msg": m.get_type(), "sys": m.get_srcSystem(),
                                          "comp": m.get_srcComponent(), "wall": now, **d})
                self.cond.notify_all()

    # ---- sending --------------------------------------------------------------------
    def encoder(self, sysid: int = SYSID):
        if sysid not in self.encoders:
            self.encoders[sysid] = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=COMPID)
        return self.encoders[sysid]

    def send(self, msg_type: str, *fields, sysid: int = SYSID) -> None:
        enc = self.encoder(sysid)
        fields = [f.encode() if isinstance(f, str) else f for f in fields]  # char arrays, from JSON
        msg = getattr(enc, msg_type.lower() + "_encode")(*fields)
        self.sock.sendto(msg.pack(enc), self.peer)

    def raw(self, data: bytes) -> None:
        self.sock.sendto(data, self.peer)

    # ---- waiting ----------------------------------------------------------------------
    def mark(self) -> int:
        with self.cond:
            return len(self.messages)

    def wait(self, match, timeout: float, since: int = 0):
        """The first message from `since` on for which match(m) holds, or None."""
        deadline = time.monotonic() + timeout
        with self.cond:
            i = since
            while True:
                while i < len(self.messages):
                    if match(self.messages[i]):
                        return self.messages[i]
                    i += 1
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self.cond.wait(left)

    def texts(self, since: int) -> list[str]:
        with self.cond:
            return [m["text"] for m in self.messages[since:] if m["msg"] == "STATUSTEXT"]

    # ---- steps ------------------------------------------------------------------------
    def command(self, step: dict):
        cmd, p = step["command"], [float(v) for v in step.get("params", [0] * 7)]
        sysid = step.get("sysid", SYSID)
        target = step.get("target", [1, 1])
        since = self.mark()
        if step.get("kind", "long") == "long":
            self.send("COMMAND_LONG", target[0], target[1], cmd, 0, *p, sysid=sysid)
        else:
            xy = [mavlink_int(v) for v in p[4:6]]
            self.send("COMMAND_INT", target[0], target[1], step.get("frame", mavlink.MAV_FRAME_GLOBAL_INT), cmd,
                      0, 0, *p[:4], *xy, p[6], sysid=sysid)
        ack = self.wait(lambda m: m["msg"] == "COMMAND_ACK" and m["command"] == cmd, step.get("timeout", 2.0),
                        since)
        time.sleep(step.get("settle", 0.15))  # the STATUSTEXT that may follow the ACK
        return {"ack": ack, "texts": self.texts(since), "sim_ms": self.sim_ms(since)}

    def sim_ms(self, before: int):
        """The vehicle's time (time_boot_ms) in the last GLOBAL_POSITION_INT before message `before`."""
        with self.cond:
            for m in reversed(self.messages[:before]):
                if m["msg"] == "GLOBAL_POSITION_INT":
                    return m["time_boot_ms"]
        return None

    def send_step(self, step: dict):
        since = self.mark()
        for _ in range(step.get("repeat", 1)):
            self.send(step["type"], *step["fields"], sysid=step.get("sysid", SYSID))
        if "reply" not in step:
            return None
        where = step.get("where", {})
        reply = self.wait(lambda m: m["msg"] == step["reply"] and all(m.get(k) == v for k, v in where.items()),
                          step.get("timeout", 2.0), since)
        time.sleep(0.15)
        return {"reply": reply, "texts": self.texts(since)}

    def upload(self, step: dict):
        items, since = step["items"], self.mark()
        self.send("MISSION_COUNT", 1, 1, len(items), 0)
        requested, ack, i = [], None, since
        deadline = time.monotonic() + step.get("timeout", 10.0)
        while time.monotonic() < deadline:
            m = self.wait(lambda m: m["msg"] in ("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"),
                          deadline - time.monotonic(), i)
            if m is None:
                break
            i = self.messages.index(m) + 1
            if m["msg"] == "MISSION_ACK":
                ack = m["type"]
                break
            seq = m["seq"]
            requested.append(seq)
            frame, command, p1, p2, p3, p4, x, y, z = items[seq]
            if step.get("legacy"):
                self.send("MISSION_ITEM", 1, 1, seq, frame, command, 0, 1, p1, p2, p3, p4, x / 1e7, y / 1e7, z, 0)
            else:
                self.send("MISSION_ITEM_INT", 1, 1, seq, frame, command, 0, 1, p1, p2, p3, p4, x, y, z, 0)
        time.sleep(0.15)
        return {"ack": ack, "requested": requested, "texts": self.texts(since)}

    def download(self, step: dict):
        since = self.mark()
        self.send("MISSION_REQUEST_LIST", 1, 1, 0)
        count = self.wait(lambda m: m["msg"] == "MISSION_COUNT", 2.0, since)
        if count is None:
            return None
        items = []
        for seq in range(count["count"]):
            mark = self.mark()
            self.send("MISSION_REQUEST_INT", 1, 1, seq, 0)
            item = self.wait(lambda m: m["msg"] == "MISSION_ITEM_INT" and m["seq"] == seq, 2.0, mark)
            items.append(item)
        self.send("MISSION_ACK", 1, 1, mavlink.MAV_MISSION_ACCEPTED, 0)
        return {"count": count["count"], "items": items}

    def until(self, step: dict):
        kind, want = step["type"], step["count"]
        deadline = time.monotonic() + step.get("timeout", 60.0)
        while time.monotonic() < deadline:
            with self.cond:
                n = sum(1 for m in self.messages if m["msg"] == kind)
                if n >= want:
                    return n
                self.cond.wait(0.1)
        with self.cond:
            return sum(1 for m in self.messages if m["msg"] == kind)

    def flood(self, step: dict):
        """Junk and valid packets mixed, as fast as `n` in `seconds`."""
        rng = random.Random(step.get("seed", 1))
        n, seconds = step["n"], step.get("seconds", 1.0)
        other, ours = self.encoder(42), self.encoder(SYSID)
        valid = [
            other.command_long_encode(1, 1, mavlink.MAV_CMD_DO_ORBIT, 0, 333, 0, 0, 0, math.nan, math.nan,
                                      math.nan).pack(other),
            other.param_request_list_encode(1, 1).pack(other),
            ours.heartbeat_encode(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0).pack(ours),
            ours.param_request_read_encode(7, 1, b"", 0).pack(ours),   # for another vehicle
            ours.command_long_encode(1, 1, mavlink.MAV_CMD_DO_CHANGE_SPEED, 0, 0, 40, -1, 0, 0, 0,
                                     0).pack(ours),
        ]
        sent, start = 0, time.monotonic()
        for i in range(n):
            kind = i % 6
            if kind == 0:
                data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40)))
            elif kind == 1:
                data = b"\xfd" + bytes([rng.randrange(256)])   # a v2 header claiming a length
            elif kind == 2:
                frame = rng.choice(valid)
                data = frame[:rng.randrange(1, len(frame))]    # truncated
            elif kind == 3:                                    # an unknown message id, CRC not checked
                data = bytes([0xFD, 4, 0, 0, i % 256, SYSID, COMPID, 0x39, 0x30, 0x00, 1, 2, 3, 4, 0, 0])
            else:
                data = rng.choice(valid)
            self.raw(data)
            sent += 1
            ahead = start + seconds * (i + 1) / n - time.monotonic()
            if ahead > 0:
                time.sleep(ahead)
        return {"sent": sent, "seconds": time.monotonic() - start}

    def burst(self, step: dict):
        cmd, p, n = step["command"], [float(v) for v in step["params"]], step["n"]
        since = self.mark()
        for _ in range(n):
            self.send("COMMAND_LONG", 1, 1, cmd, 0, *p)
        deadline = time.monotonic() + 3.0
        while time.monotonic() < deadline:
            with self.cond:
                acks = [m["result"] for m in self.messages[since:]
                        if m["msg"] == "COMMAND_ACK" and m["command"] == cmd]
            if len(acks) >= n:
                break
            time.sleep(0.05)
        return acks

    def run(self, steps: list[dict]) -> list:
        first = self.wait(lambda m: m["msg"] == "GLOBAL_POSITION_INT", 300.0)  # the flight flies
        results = [first is not None]
        self.marks = [self.mark()]
        for step in steps:
            self.marks.append(self.mark())
            do = step["do"]
            if do == "sleep":
                time.sleep(step["s"])
                results.append(None)
            elif do == "send":
                results.append(self.send_step(step))
            elif do == "raw":
                for _ in range(step.get("repeat", 1)):
                    self.raw(bytes.fromhex(step["hex"]))
                results.append(None)
            elif do == "end":
                results.append(self.wait(lambda m: m["msg"] == "STATUSTEXT" and m["text"] == "end of run",
                                         step.get("timeout", 120.0)) is not None)
            else:
                results.append(getattr(self, do)(step))
        self.marks.append(self.mark())
        return results


def mavlink_int(v: float) -> int:
    """COMMAND_INT's x / y: NaN is INT32_MAX (not given); a number is sent as it is."""
    return 2**31 - 1 if math.isnan(v) else int(v)


def main() -> None:
    port, script, out = int(sys.argv[1]), sys.argv[2], sys.argv[3]
    station = Station(port)
    print("ready", flush=True)
    with open(script) as f:
        steps = json.load(f)
    results = station.run(steps)
    time.sleep(0.3)
    station.stop = True
    with station.cond:
        messages = list(station.messages)
    with open(out, "w") as f:
        json.dump({"results": results, "marks": station.marks, "messages": messages}, f)


if __name__ == "__main__":
    main()
