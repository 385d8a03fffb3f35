"""How a sweep ends and when it resumes (issue 14).

A signal ends a sweep as it ends a flight, and its worker processes (local ones, or a
Dask cluster of its own) end with it; a sweep resumes only rows made from the same
inputs: an edited scenario file, other code, or rows with no record of their inputs are
refused unless ``restart`` starts afresh.
"""

import csv
import json
import os
import signal
import subprocess
import sys
import time

import psutil
import pytest
from test_sweeps import SHORT_TURBULENT, turbulent_scenario

from flightfaux.apps import sweeps
from flightfaux.sim import signals

# Flights far longer than the test waits: a signal always finds the workers flying.
LONG_TURBULENT = turbulent_scenario(600)


def _descendants(pid):
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def _alive(procs):
    out = []
    for p in procs:
        try:
            if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                out.append(p)
        except psutil.NoSuchProcess:
            pass
    return out


@pytest.mark.parametrize("executor, workers, wait_for", [("local", 2, 2), ("dask", 2, 3)])
def test_sigterm_stops_a_monte_carlo_sweep_and_its_workers(tmp_path, executor, workers, wait_for):
    scenario = tmp_path / "long.toml"
    scenario.write_text(LONG_TURBULENT)
    out = tmp_path / "sweep"
    proc = subprocess.Popen([sys.executable, "-m", "flightfaux", "sweep", "monte-carlo",
                             "--grid", "4", "--workers", str(workers), "--executor", executor,
                             "--scenario", str(scenario), "--duration", "600", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    children = []
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and len(children) < wait_for:
            children = _descendants(proc.pid)
            time.sleep(0.2)
        assert len(children) >= wait_for, "the sweep started no workers"
        time.sleep(3.0)  # the workers are busy with their first flights
        children = _descendants(proc.pid)
        proc.send_signal(signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=120)
        gone = time.monotonic() + 15
        while _alive(children) and time.monotonic() < gone:
            time.sleep(0.2)
        left = _alive(children)
    finally:
        proc.kill()
        for p in _alive(children):
            p.kill()
    assert not left, f"worker processes still running: {[p.pid for p in left]}"
    assert proc.returncode == 1, stderr
    assert "Traceback" not in stderr
    assert "sweep ended early (terminated by SIGTERM)" in stdout
    summary = json.loads((out / sweeps.SUMMARY_NAME).read_text())
    assert summary["completed"] is False and "terminated by SIGTERM" in summary["failure"]
    assert summary["points"] == 4
    with open(out / sweeps.CSV_NAME, newline="") as f:
        rows = list(csv.DictReader(f))
    seeds = [int(r["seed"]) for r in rows]
    assert seeds == sorted(set(seeds))  # each point once, in grid order
    assert not (out / sweeps.FIGURE_NAME).exists()


def test_an_edited_scenario_file_is_not_resumed_without_restart(tmp_path):
    scenario = tmp_path / "short.toml"
    scenario.write_text(SHORT_TURBULENT)
    kw = dict(grid=2, workers=2, scenario=str(scenario), duration_s=5.0, out_dir=tmp_path / "d")
    first = sweeps.run_sweep("monte-carlo", **kw)
    assert (first["computed"], first["skipped"]) == (2, 0)
    again = sweeps.run_sweep("monte-carlo", **kw)  # the same inputs: resumed, nothing to run
    assert (again["computed"], again["skipped"]) == (0, 2)
    before = (tmp_path / "d" / sweeps.CSV_NAME).read_text()
    scenario.write_text(SHORT_TURBULENT.replace('"light"', '"moderate"'))
    with pytest.raises(ValueError, match="short.toml changed since.*--restart") as info:
        sweeps.run_sweep("monte-carlo", **kw)
    assert "\n" not in str(info.value)
    assert (tmp_path / "d" / sweeps.CSV_NAME).read_text() == before  # refused: left as it was
    fresh = sweeps.run_sweep("monte-carlo", restart=True, **kw)
    assert (fresh["computed"], fresh["skipped"]) == (2, 0)
    assert fresh["summary"]["statistics"] != first["summary"]["statistics"]


def test_rows_from_other_code_or_with_no_record_are_not_resumed(tmp_path, monkeypatch):
    kw = dict(grid=2, steps=20, workers=1, out_dir=tmp_path / "d")
    sweeps.run_sweep("6.10", **kw)
    monkeypatch.setattr(sweeps.jit, "SOURCE_HASH", "0123456789abcdef")
    with pytest.raises(ValueError, match="the code changed since"):
        sweeps.run_sweep("6.10", **kw)
    monkeypatch.undo()
    (tmp_path / "d" / sweeps.INPUTS_NAME).unlink()  # rows made before the record existed
    with pytest.raises(ValueError, match="no record of the inputs"):
        sweeps.run_sweep("6.10", **kw)
    assert sweeps.run_sweep("6.10", restart=True, **kw)["computed"] == 4


def signalled(point):
    """A task whose run a signal ends early, as a flight's loop does: it returns its partial
    result (which must not become the point's row)."""
    with signals.as_exceptions():
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)
        except signals.Stopped:
            return {"converged": False, "failure": "ended early"}
    return {"converged": True, "failure": None}


def test_a_point_a_signal_ended_is_no_row():
    with pytest.raises(signals.Stopped, match="terminated by SIGTERM"):
        sweeps.run_point(signalled, {"x": 1})
