"""replay() and read_telemetry() on run folders written here, and the Progress bar replay draws."""

from __future__ import annotations

import io
import json
import logging
import os

import numpy as np
import pytest

from flightfaux.apps.replay import read_telemetry, replay
from flightfaux.telemetry.columns import FLIGHT_COLUMNS
from flightfaux.telemetry.mavlink_sink import MavlinkSink
from flightfaux.telemetry.progress import Progress

EVENTS = [{"t_s": 3.0, "text": "turn entry", "level": "info"},
          {"t_s": 14.02, "text": "thrust saturated", "level": "warning"}]
# what a flight sends from its rows; heartbeats, health and parameter answers are wall-clock driven
ROW_MESSAGES = ("ATTITUDE", "GLOBAL_POSITION_INT", "VFR_HUD", "GPS_RAW_INT", "SERVO_OUTPUT_RAW",
                "NAMED_VALUE_FLOAT", "STATUSTEXT")


def write_run(run_dir, turn, columns=None, extra=None, summary=True):
    """A run folder as a flight leaves it; ``%.17g`` round-trips every float exactly."""
    run_dir.mkdir(parents=True, exist_ok=True)
    columns = list(columns or FLIGHT_COLUMNS)
    data = turn.rows[:, [FLIGHT_COLUMNS.index(c) for c in columns]]
    for name, value in (extra or {}).items():
        columns.append(name)
        data = np.c_[data, np.full(len(data), value)]
    np.savetxt(run_dir / "telemetry.csv", data, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")
    if summary:
        (run_dir / "summary.json").write_text(json.dumps(
            {"completed": True, "limits": turn.meta["limits"], "params": turn.meta["params"],
             "scenario": turn.meta["scenario"], "events": EVENTS}))
    return run_dir


def live(sink, turn):
    """The calls a flight loop makes: blocks of 1 s of samples, events between them."""
    sink.open(turn.meta)
    pending = list(EVENTS)
    for i in range(0, len(turn.t_s), 20):
        sink.samples(turn.t_s[i:i + 20], turn.rows[i:i + 20])
        while pending and pending[0]["t_s"] <= turn.t_s[min(i + 20, len(turn.t_s)) - 1]:
            e = pending.pop(0)
            sink.event(e["t_s"], e["text"], e["level"])
    sink.close({"completed": True})


def fields(messages):
    return [{k: v for k, v in m.items() if k not in ("sys", "comp", "v2")} for m in messages]


def test_read_telemetry_round_trips(turn, tmp_path):
    run = write_run(tmp_path / "run", turn)
    columns, rows = read_telemetry(run / "telemetry.csv")
    assert columns == FLIGHT_COLUMNS
    assert np.array_equal(rows, turn.rows)
    (run / "telemetry.csv").write_text(",".join(FLIGHT_COLUMNS) + "\n")  # a run that failed at once
    columns, rows = read_telemetry(run / "telemetry.csv")
    assert columns == FLIGHT_COLUMNS and rows.shape == (0, len(FLIGHT_COLUMNS))


def test_replay_reproduces_the_live_stream(turn, ground_station, free_port, tmp_path, read_rrd):
    run = write_run(tmp_path / "run", turn)
    port_live, port_replay = free_port(), free_port()
    with ground_station(port_live) as live_gcs:
        live(MavlinkSink(f"udpout:127.0.0.1:{port_live}"), turn)
    with ground_station(port_replay) as replay_gcs:
        n = replay(run, mavlink_url=f"udpout:127.0.0.1:{port_replay}", rerun_target=str(tmp_path / "replay.rrd"))
    assert n == len(turn.t_s)
    for kind in ROW_MESSAGES:
        assert fields(replay_gcs.of(kind)) == fields(live_gcs.of(kind)), kind
        assert replay_gcs.of(kind), kind
    texts = [m["text"] for m in replay_gcs.of("STATUSTEXT")]
    assert texts == [e["text"] for e in EVENTS] + ["end of run"]
    rec = read_rrd(tmp_path / "replay.rrd")
    t, h = rec.scalars("/plots/altitude/actual")
    assert np.array_equal(h[:, 0], turn.col("h_m")) and len(t) == len(turn.t_s)
    events = [x for b in rec.temporal["/events"] for x in rec.flat(b, "TextLog:text")]
    # the summary's events, in order, among those the recording adds from the telemetry (saturation
    # episodes, Riccati failures)
    assert [x for x in events if x in {e["text"] for e in EVENTS}] == [e["text"] for e in EVENTS]


def test_extra_and_missing_optional_columns_and_no_summary(turn, tmp_path, read_rrd, free_port):
    optional = [c for c in FLIGHT_COLUMNS if not c.startswith(("wind_", "P_", "K_", "riccati"))]
    run = write_run(tmp_path / "run", turn, columns=optional, extra={"battery_v": 24.5}, summary=False)
    n = replay(run, mavlink_url=f"udpout:127.0.0.1:{free_port()}", rerun_target=str(tmp_path / "r.rrd"))
    assert n == len(turn.t_s)
    rec = read_rrd(tmp_path / "r.rrd")
    assert np.array_equal(rec.scalars("/plots/thrust")[1][:, 0], turn.col("thrust_n"))
    assert "/plots/wind/north" not in rec.temporal and "/controller/P_norm/inner" not in rec.temporal


def test_a_failing_sink_is_reported_and_the_other_carries_on(turn, tmp_path, ground_station, free_port, caplog):
    run = write_run(tmp_path / "run", turn)
    (tmp_path / "blocker").write_text("a file where the recording's folder should be")
    port = free_port()
    with caplog.at_level(logging.ERROR, logger="flightfaux.sim.sink"), ground_station(port) as gcs:
        replay(run, mavlink_url=f"udpout:127.0.0.1:{port}", rerun_target=str(tmp_path / "blocker" / "x.rrd"))
    assert len(caplog.records) == 1 and "RerunSink.open" in caplog.records[0].getMessage()
    assert len(gcs.of("ATTITUDE")) >= 199  # 10 Hz x 20 s, +-1 (see test_mavlink)


def _csv(tmp_path, text):
    run = tmp_path / "bad"
    run.mkdir()
    (run / "telemetry.csv").write_text(text)
    return run


HEADER = ",".join(FLIGHT_COLUMNS)
ROW = ",".join(["1"] * len(FLIGHT_COLUMNS))
WITHOUT_H = ",".join(c for c in FLIGHT_COLUMNS if c != "h_m")
RENAMED_T = ",".join("time" if c == "t_s" else c for c in FLIGHT_COLUMNS)


@pytest.mark.parametrize("text, words", [
    (WITHOUT_H + "\n" + ROW[2:] + "\n", "lacks h_m"),
    (RENAMED_T + "\n" + ROW + "\n", "lacks t_s"),
    (HEADER + ",h_m\n" + ROW + ",1\n", "h_m more than once"),
    (HEADER + "\n", "no rows"),
    (HEADER + "\n" + ROW.replace("1", "x", 1) + "\n", "cannot read the rows"),
    (HEADER + "\n" + ROW + ",2\n", "the header names 42 columns"),
    (HEADER + "\n" + ROW + "\n" + ROW + ",2\n", "cannot read the rows"),
    (HEADER + "\n" + ROW.replace("1", "2", 1) + "\n" + ROW + "\n", "non-decreasing"),
    ("", "lacks t_s"),
])
def test_unreadable_telemetry_is_one_line_naming_the_problem(tmp_path, text, words):
    run = _csv(tmp_path, text)
    with pytest.raises(ValueError) as err:
        replay(run, rerun_target=str(tmp_path / "x.rrd"))
    message = str(err.value)
    assert words in message and "telemetry.csv" in message and "\n" not in message


def test_missing_folder_or_sinks_is_a_value_error(tmp_path, turn):
    with pytest.raises(ValueError, match="no such telemetry file"):
        replay(tmp_path / "nowhere", rerun_target=str(tmp_path / "x.rrd"))
    with pytest.raises(ValueError, match="MAVLink URL, a Rerun target"):
        replay(write_run(tmp_path / "run", turn))
    with pytest.raises(ValueError, match="bad MAVLink URL"):
        replay(tmp_path / "run", mavlink_url="udp:14550")


# ---- the progress bar ------------------------------------------------------------
def test_progress_draws_on_a_terminal_only():
    master, slave = os.openpty()
    tty = os.fdopen(slave, "w")
    with Progress("fly", stream=tty, min_wall_s=0.0) as bar:
        bar.update(0.0, 60.0)
        bar.update(30.0, 60.0)
    tty.close()
    chunks = []
    while True:  # a pty hands over what was written in pieces: read to its end
        try:
            chunk = os.read(master, 4096)
        except OSError:  # EIO: the other end is closed and all it wrote has been read
            break
        if not chunk:
            break
        chunks.append(chunk)
    drawn = b"".join(chunks).decode()
    os.close(master)
    assert drawn.startswith("\rfly [") and drawn.endswith("\n")
    assert "t = 0.0/60.0 s" in drawn  # the first update draws; the second comes within REDRAW_S
    piped = io.StringIO()  # not a TTY: stays silent, so piped output stays clean
    with Progress("fly", stream=piped, min_wall_s=0.0) as bar:
        bar.update(30.0, 60.0)
    assert piped.getvalue() == ""


def test_progress_waits_for_a_long_run():
    master, slave = os.openpty()
    tty = os.fdopen(slave, "w")
    with Progress("fly", stream=tty) as bar:  # default: nothing during the first seconds
        for t in np.linspace(0, 60, 50):
            bar.update(float(t), 60.0)
    tty.close()
    os.set_blocking(master, False)
    try:
        drawn = os.read(master, 4096)
    except OSError:  # nothing was written: EAGAIN, or EIO once the terminal side is closed
        drawn = b""
    os.close(master)
    assert drawn == b"" and not bar.drawn
