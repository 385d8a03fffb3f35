"""A run folder holds one run: what an earlier run left there goes before the new one writes,
summary.json comes last and whole, and signals (a second one too) leave its files valid."""

import json
import os
import signal
import socket
import subprocess
import sys
import textwrap
import time

import numpy as np

from flightfaux import scenarios
from flightfaux.apps.flight import fly
from flightfaux.apps.replay import read_telemetry
from flightfaux.sim.sink import Sink
from flightfaux.telemetry.columns import FLIGHT_COLUMNS
from flightfaux.telemetry.figures_sink import FiguresSink
from flightfaux.telemetry.flight_figures import write_flight_figures


# The figures a flight draws (figures_sink.FIGURES, checked below).
FIGURES = ("xy_track.png", "altitude.png", "euler_angles.png", "alpha_beta.png",
           "velocities.png", "rates.png", "surfaces_thrust.png", "wind.png")


def short():
    return scenarios.load("coordinated-turn").replace(flight={"duration_s": 8.0, "settle_s": 1.0},
                                                      maneuver={"start_s": 2.0})


class Look(Sink):
    """What the run folder holds at each call this sink gets."""

    def __init__(self, folder):
        self.folder, self.seen = folder, {}

    def _look(self, when):
        self.seen.setdefault(when, sorted(os.listdir(self.folder)))

    def open(self, meta):
        super().open(meta)
        self._look("open")

    def samples(self, t_s, rows):
        self._look("samples")

    def close(self, summary):
        self._look("close")

    def finish(self):
        self._look("finish")


EARLIER = {"summary.json": '{"scenario": "another flight", "completed": true}\n',
           "commands.csv": "step,kind\n1,speed\n", "xy_track.png": "an earlier run's figure",
           "altitude.png": "an earlier run's figure", "earlier.rrd": "an earlier recording",
           ".summary.json.tmp": "", "notes.txt": "the user's own"}


def test_a_run_clears_what_an_earlier_run_left_and_writes_its_summary_last(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    for name, text in EARLIER.items():
        (out / name).write_text(text)
    look = Look(out)
    summary = fly(short(), out, sinks=[look])  # no figures sink: a --no-figures run
    # From the start no file of the earlier run is beside the new telemetry; the user's stay.
    assert look.seen["open"] == ["notes.txt", "telemetry.csv"]
    assert look.seen["samples"] == ["notes.txt", "telemetry.csv"]
    # summary.json is written after every other sink has finished, whole, and is this run's.
    assert "summary.json" not in look.seen["finish"]
    assert sorted(os.listdir(out)) == ["notes.txt", "summary.json", "telemetry.csv"]
    assert json.loads((out / "summary.json").read_text()) == json.loads(json.dumps(summary))
    assert summary["completed"] is True and summary["scenario"] != "another flight"


def test_figures_are_renamed_into_place_and_are_every_figure_a_new_run_clears(tmp_path):
    from flightfaux.telemetry import figures_sink

    assert figures_sink.FIGURES == FIGURES
    figures = FiguresSink(tmp_path / "run")
    summary = fly(short(), tmp_path / "run", sinks=[figures])
    assert summary["completed"]
    assert sorted(figures.files) == sorted(FIGURES)  # FIGURES names every figure drawn
    assert sorted(os.listdir(tmp_path / "run")) == sorted([*FIGURES, "summary.json", "telemetry.csv"])
    for name in FIGURES:
        assert (tmp_path / "run" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # write_flight_figures draws nothing FIGURES does not name (a mission's path included)
    cols, rows = read_telemetry(tmp_path / "run" / "telemetry.csv")
    (tmp_path / "again").mkdir()
    drawn = write_flight_figures(rows[:, [cols.index(c) for c in FLIGHT_COLUMNS]],
                                 tmp_path / "again", "SDRE", [])
    assert set(drawn) <= set(FIGURES)


SIGNALLED_END = textwrap.dedent("""
    import os, signal, sys
    from pathlib import Path
    from flightfaux import scenarios
    from flightfaux.apps.flight import fly
    from flightfaux.sim.signals import Stopped
    from flightfaux.sim.sink import Sink

    class Signals(Sink):
        # SIGTERM in the second block: the flight ends; SIGTERM again while the run closes its
        # sinks, and again while it finishes them: the files must be whole all the same.
        blocks = 0
        def samples(self, t_s, rows):
            self.blocks += 1
            if self.blocks == 2:
                os.kill(os.getpid(), signal.SIGTERM)
        def close(self, summary):
            os.kill(os.getpid(), signal.SIGTERM)
        def finish(self):
            os.kill(os.getpid(), signal.SIGTERM)

    class Marker(Sink):  # after Signals: its finish() must still come
        def finish(self):
            Path(sys.argv[1], "finished").write_text("yes")

    s = scenarios.load("coordinated-turn").replace(flight={"duration_s": 600.0})
    try:
        fly(s, sys.argv[1], sinks=[Signals(), Marker()])
    except Stopped as exc:
        print("stopped:", exc.reason)
        sys.exit(3)
""")


def test_a_second_signal_while_the_run_writes_its_end_leaves_every_file_whole(tmp_path):
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-c", SIGNALLED_END, str(out)], capture_output=True,
                       text=True, timeout=300)
    # The later signals are raised once every file is written, never killing the process.
    assert r.returncode == 3, r.stderr
    assert "stopped: terminated by SIGTERM" in r.stdout and "Traceback" not in r.stderr
    assert (out / "finished").read_text() == "yes"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] is False and "terminated by SIGTERM" in summary["failure"]
    _, rows = read_telemetry(out / "telemetry.csv")
    assert rows.shape[0] >= 100 and np.all(np.diff(rows[:, 0]) > 0)
    assert summary["flown_s"] >= rows[-1, 0]
    assert not [p for p in os.listdir(out) if p.endswith(".tmp")]


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_ctrl_c_in_a_realtime_mavlink_flight_writes_each_row_once(tmp_path):
    # Issue 14 saw the last 5 s block written twice here (time running backwards, the figures
    # failing, replay refusing the file).  Ctrl-C lands while the MAVLink sink paces a block.
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "flightfaux", "fly", "coordinated-turn",
                             "--duration", "20", "--out", str(out), "--realtime",
                             "--mavlink", f"udpout:127.0.0.1:{free_udp_port()}"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    csv_path = out / "telemetry.csv"
    deadline = time.monotonic() + 240  # a first compile included
    while time.monotonic() < deadline:
        if csv_path.exists() and csv_path.read_text().count("\n") > 1:  # the first block is in
            break
        time.sleep(0.1)
    time.sleep(2.0)  # into the MAVLink sink's pacing of that block
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 1, stderr
    assert "Traceback" not in stderr
    _, rows = read_telemetry(csv_path)  # replay's reader takes the file
    t = rows[:, 0]
    assert len(t) >= 20 and np.all(np.diff(t) > 0)
    assert len(np.unique(t)) == len(t)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] is False and "interrupted" in summary["failure"]
    assert set(FIGURES) <= set(os.listdir(out))  # the figures were drawn from those rows


CLOSED_TERMINAL = textwrap.dedent("""
    import os, pty, select, sys, time
    out = sys.argv[1]
    pid, fd = pty.fork()
    if pid == 0:  # the flight, on a terminal of its own (its progress bar draws there)
        os.execv(sys.executable, [sys.executable, "-m", "flightfaux", "fly", "coordinated-turn",
                                  "--duration", "3600", "--out", out])
    csv = os.path.join(out, "telemetry.csv")
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:
        if select.select([fd], [], [], 0.1)[0]:
            try:
                os.read(fd, 65536)
            except OSError:
                break
        if os.path.exists(csv) and open(csv).read().count("\\n") > 300:
            break
    os.close(fd)  # the terminal is closed: the flight gets SIGHUP
    _, status = os.waitpid(pid, 0)
    print(os.waitstatus_to_exitcode(status))
""")


def test_a_closed_terminal_ends_the_flight_with_its_files_whole(tmp_path):
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-c", CLOSED_TERMINAL, str(out)], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert int(r.stdout.strip()) != -signal.SIGHUP  # the flight took the signal, not died of it
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] is False and "terminated by SIGHUP" in summary["failure"]
    _, rows = read_telemetry(out / "telemetry.csv")
    assert rows.shape[0] > 300 and np.all(np.diff(rows[:, 0]) > 0)
    assert summary["flown_s"] >= rows[-1, 0]
    assert set(FIGURES) <= set(os.listdir(out))
