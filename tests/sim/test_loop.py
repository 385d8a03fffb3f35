"""The one loop ends every run the same way: the rows flown reach the sinks, then the summary."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from flightfaux.apps.replay import read_telemetry
from flightfaux.sim.sink import Sink


class Keep(Sink):
    """Everything a run hands a sink, in order."""

    def __init__(self):
        self.calls = []

    def open(self, meta):
        super().open(meta)
        self.calls.append(("open",))

    def samples(self, t_s, rows):
        self.calls.append(("samples", len(rows)))

    def event(self, t_s, text, level="info"):
        self.calls.append(("event", text))

    def close(self, summary):
        self.calls.append(("close", summary.get("completed")))


def test_a_failing_flight_hands_over_what_it_flew_then_the_failure(tmp_path):
    from flightfaux import scenarios
    from flightfaux.apps.flight import fly
    from flightfaux.autopilot.dual_loop import THESIS_WEIGHTS

    keep = Keep()
    s = scenarios.load("coordinated-turn").replace(flight={"duration_s": 20.0, "settle_s": 1.0},
                                                   maneuver={"start_s": 0.5})
    summary = fly(s, tmp_path, sinks=[keep], weights=THESIS_WEIGHTS)  # departs (decisions.md)
    assert not summary["completed"]
    kinds = [c[0] for c in keep.calls]
    assert kinds[0] == "open" and kinds[-1] == "close" and keep.calls[-1][1] is False
    assert ("event", f"failure: {summary['failure']}") in keep.calls
    rows = sum(c[1] for c in keep.calls if c[0] == "samples")
    assert rows == read_telemetry(tmp_path / "telemetry.csv")[1].shape[0] > 0


class SignalledDuringSamples(Keep):
    """SIGTERM arrives while this sink takes its second block; telemetry.csv's sink comes
    after it, so that block must still reach the file."""

    def samples(self, t_s, rows):
        super().samples(t_s, rows)
        if sum(c[0] == "samples" for c in self.calls) == 2:
            os.kill(os.getpid(), signal.SIGTERM)


def test_a_signal_during_a_hand_over_ends_the_run_after_every_sink_has_the_block(tmp_path):
    from flightfaux import scenarios
    from flightfaux.apps.flight import fly_setup
    from flightfaux.scenarios.build import build
    from flightfaux.telemetry.files import CsvSink

    sink = SignalledDuringSamples()
    s = scenarios.load("coordinated-turn").replace(flight={"duration_s": 60.0})
    csv = CsvSink(tmp_path / "telemetry.csv")
    summary = fly_setup(build(s), None, sinks=[sink, csv])
    # The flight stops at the signal; no sink took it for a failure of its own and was dropped.
    assert summary["completed"] is False and "terminated by SIGTERM" in summary["failure"]
    assert summary["flown_s"] < 60.0
    assert sink.calls[-1] == ("close", False)
    # The block in flight when the signal came reached the sink after this one, whole.
    rows = sum(c[1] for c in sink.calls if c[0] == "samples")
    assert read_telemetry(tmp_path / "telemetry.csv")[1].shape[0] == rows >= 2 * 100


@pytest.mark.parametrize("signum, words", [(signal.SIGINT, "interrupted"),
                                            (signal.SIGTERM, "terminated by SIGTERM"),
                                            (signal.SIGHUP, "terminated by SIGHUP")])
def test_a_signal_ends_a_flight_with_its_files_whole(tmp_path, signum, words):
    # An hour of flight: far longer than the wait for the first blocks, however fast the loop.
    proc = subprocess.Popen([sys.executable, "-m", "flightfaux", "fly", "coordinated-turn",
                             "--duration", "3600", "--no-figures", "--out", str(tmp_path)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    csv_path = tmp_path / "telemetry.csv"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if csv_path.exists() and csv_path.read_text().count("\n") > 150:  # a few blocks flown
            break
        time.sleep(0.2)
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 1, err
    assert "Traceback" not in err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["completed"] is False and words in summary["failure"]
    _, rows = read_telemetry(csv_path)
    t = rows[:, 0]
    # Every row once, in order, all of them finite; the summary covers them.
    assert rows.shape[0] > 150 and np.all(np.isfinite(rows)) and np.all(np.diff(t) > 0)
    assert summary["flown_s"] >= t[-1]
