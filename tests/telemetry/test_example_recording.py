"""`flightfaux example ID --rerun FILE`: the example's summary, figures and a recording of its runs,
made by the same Rerun sink as a flight's."""

import json
import subprocess
import sys

import numpy as np
import pytest

from flightfaux.apps.examples import registry as examples
from flightfaux.sim.trajectory import Trajectory


def test_example_writes_summary_figures_and_a_recording(tmp_path, read_rrd):
    rrd = tmp_path / "ex.rrd"
    r = subprocess.run([sys.executable, "-m", "flightfaux", "example", "2.6", "--out", str(tmp_path),
                        "--rerun", str(rrd)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["example"] == "2.6" and summary["variants"]
    for v in summary["variants"].values():
        assert {"converged", "final_error", "Js", "Jc"} <= set(v)
    assert all((tmp_path / f).is_file() for f in summary["figures"]) and summary["figures"]
    rec = read_rrd(rrd)
    variants = {p.split("/")[2] for p in rec.temporal if p.startswith("/variants/")}
    assert len(variants) >= 2  # every run of the example, each with its states and input
    for v in variants:
        assert any(p.startswith(f"/variants/{v}/x/") for p in rec.temporal)
        assert any(p.startswith(f"/variants/{v}/u/") for p in rec.temporal)


def decay(a: float, steps: int = 20) -> Trajectory:
    """x_{k+1} = a x_k from x_0 = 1 with u = 0: x_k = a^k."""
    x = (a ** np.arange(steps + 1))[:, None]
    return Trajectory(t=np.arange(steps + 1) * 0.5, x=x, u=np.zeros((steps, 1)), y=x[:-1], dt=0.5,
                      discrete=True, state_names=("x",), input_names=("u",))


@pytest.fixture
def tiny_examples(monkeypatch):
    runs = {"slow": decay(0.9), "fast": decay(0.5)}
    monkeypatch.setitem(examples.EXAMPLES, "9.8", examples.Example(
        "9.8", "two decays", lambda: examples.ExampleOutput({n: {"converged": True} for n in runs},
                                                            trajectories=runs)))
    monkeypatch.setitem(examples.EXAMPLES, "9.9", examples.Example(
        "9.9", "no runs", lambda: examples.ExampleOutput({})))
    return runs


def test_run_example_records_each_variant(tiny_examples, tmp_path, read_rrd):
    examples.run_example("9.8", tmp_path, rerun=str(tmp_path / "ex.rrd"))
    rec = read_rrd(tmp_path / "ex.rrd")
    for name, traj in tiny_examples.items():
        k, x = rec.scalars(f"/variants/{name}/x/x", "step")
        assert np.array_equal(k, np.arange(21)) and np.array_equal(x[:, 0], traj.x[:, 0])
        k, _ = rec.scalars(f"/variants/{name}/u/u", "step")
        assert np.array_equal(k, np.arange(20))  # the final state has no input
    assert len(rec.recordings) == 1 and len(rec.views) == 2  # x and u, each with both variants
    assert sorted(rec.view_contents) == [["variants/slow/u/u", "variants/fast/u/u"],
                                         ["variants/slow/x/x", "variants/fast/x/x"]]


def test_a_recording_of_an_example_without_runs_is_an_error(tiny_examples, tmp_path):
    with pytest.raises(ValueError, match="example 9.9 produced no trajectories"):
        examples.run_example("9.9", tmp_path, rerun=str(tmp_path / "ex.rrd"))
    with pytest.raises(ValueError, match="bad Rerun target"):
        examples.run_example("9.8", tmp_path, rerun="ex.csv")
