"""How a replay ends, and the files it takes (issue 14): a signal ends it as it ends a flight,
a gap in t_s is jumped in real time, an unknown event level and a byte-order mark."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from flightfaux.apps.replay import read_telemetry
from flightfaux.telemetry.columns import FLIGHT_COLUMNS


def write_run(run_dir, rows, events=(), bom=False):
    run_dir.mkdir(parents=True, exist_ok=True)
    header = ",".join(FLIGHT_COLUMNS)
    text = header + "\n" + "".join(",".join("%.17g" % v for v in row) + "\n" for row in rows)
    (run_dir / "telemetry.csv").write_bytes((b"\xef\xbb\xbf" if bom else b"") + text.encode())
    (run_dir / "summary.json").write_text(json.dumps({"completed": True, "events": list(events)}))
    return run_dir


def cli(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "flightfaux", *args], capture_output=True,
                          text=True, timeout=timeout)


def test_an_unknown_event_level_is_one_line_and_exit_2(turn, tmp_path):
    run = write_run(tmp_path / "run", turn.rows,
                    events=[{"t_s": 1.0, "text": "turn entry", "level": "critical"}])
    r = cli("replay", str(run), "--rerun", str(tmp_path / "r.rrd"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert "'critical'" in r.stderr and "info, warning, error" in r.stderr


def test_a_telemetry_file_with_a_byte_order_mark_is_read(turn, tmp_path):
    run = write_run(tmp_path / "run", turn.rows, bom=True)
    cols, rows = read_telemetry(run / "telemetry.csv")
    assert cols == FLIGHT_COLUMNS and np.array_equal(rows, turn.rows)


def test_a_realtime_replay_jumps_a_gap_in_t_s(turn, tmp_path, free_port):
    # 2 s of rows, an hour without, 2 s more: in real time, about 4 s of replay.
    first, second = turn.rows[:40].copy(), turn.rows[:40].copy()
    second[:, 0] += 3600.0
    run = write_run(tmp_path / "run", np.r_[first, second])
    started = time.monotonic()
    r = cli("replay", str(run), "--mavlink", f"udpout:127.0.0.1:{free_port()}", "--realtime",
            timeout=90)
    assert r.returncode == 0, r.stderr
    assert time.monotonic() - started < 30.0
    gaps = [line for line in r.stderr.splitlines() if "gap" in line]
    assert len(gaps) == 1 and "1.95" in gaps[0] and "3600.00" in gaps[0]
    assert "replayed 80 telemetry rows" in r.stdout


def test_a_signal_ends_a_replay_with_the_rows_sent_and_a_whole_recording(
        make_turn, tmp_path, free_port, read_rrd):
    long = make_turn(duration_s=600.0)
    run = write_run(tmp_path / "run", long.rows)
    rrd = tmp_path / "replay.rrd"
    proc = subprocess.Popen([sys.executable, "-m", "flightfaux", "replay", str(run), "--realtime",
                             "--mavlink", f"udpout:127.0.0.1:{free_port()}", "--rerun", str(rrd)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(6.0)  # a few seconds of the replay, paced to the wall clock
        proc.send_signal(signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 1, stderr
    assert "Traceback" not in stderr
    assert "replay ended early (terminated by SIGTERM): sent" in stdout
    sent = int(stdout.split("sent ")[1].split(" ")[0])
    assert 0 < sent < len(long.rows)
    # The recording is complete and holds each row sent, once, in order.
    t, _ = read_rrd(rrd).scalars("/plots/altitude/actual")
    assert len(t) == sent and np.all(np.diff(t) > 0)
    assert np.allclose(t, long.t_s[:sent])


@pytest.mark.parametrize("level", ["info", "warning", "error"])
def test_the_known_levels_replay(turn, tmp_path, level):
    from flightfaux.apps.replay import replay

    run = write_run(tmp_path / "run", turn.rows,
                    events=[{"t_s": 1.0, "text": "an event", "level": level}])
    assert replay(run, rerun_target=str(tmp_path / "r.rrd")) == len(turn.rows)
