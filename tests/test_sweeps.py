"""Sweeps: local processes and Dask give the same rows, a sweep resumes, failures become rows.

The per-point tasks are checked against the examples' own loops
(``domain_of_attraction``, ``pareto_sweep``, ``rtac_amplitude_frequency_map``).
The domains of attraction run batches (chunks of points in one simulation) in the
sweep and the whole grid as one batch in the example, so these comparisons also
check that a point's row does not depend on the batch it was in.  Horizons are
shortened to keep the file fast; a horizon is chosen where the grid has both outcomes.
"""

import argparse
import csv
from pathlib import Path

import numpy as np
import pytest

from flightfaux.apps import sweeps
from flightfaux.apps.examples import ch5
from flightfaux.apps.examples import ch6_tracking as ch6
from flightfaux.models import van_der_pol
from flightfaux.telemetry import plots

# 300 samples: on the 2 x 2 grid one start of 6.10 converges and three have not yet.
VDP_STEPS = 300
# 5 s flights, turning from 1 s, measured from 2 s: the shortest flight with a turn to measure.


def turbulent_scenario(duration_s: float) -> str:
    """A scenario file's text: ``duration_s`` of light turbulence, as SHORT_TURBULENT's."""
    return f"""
[flight]
duration_s = {duration_s:g}
settle_s = 2
[maneuver]
start_s = 1
[atmosphere]
kind = "turbulent"
severity = "light"
"""


SHORT_TURBULENT = turbulent_scenario(5)


@pytest.fixture(scope="module")
def scheduler():
    """One Dask cluster on loopback for the module: its address is what --scheduler takes."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        yield cluster.scheduler_address


def _csv(path):
    return path.read_text()


def _same_inputs(made: Path, part: Path) -> None:
    """The record of what the rows of ``made`` were made from, beside rows taken from them."""
    (part / sweeps.INPUTS_NAME).write_text((made / sweeps.INPUTS_NAME).read_text())


def test_vdp_sweep_matches_domain_of_attraction(tmp_path):
    result = sweeps.run_sweep("6.10", grid=2, steps=VDP_STEPS, workers=2, out_dir=tmp_path)
    X1, X2, ok, metrics = ch6.domain_of_attraction("6.10", 2, steps=VDP_STEPS)
    rows = result["rows"]
    assert [r["x1_0"] for r in rows] == list(X1.ravel())
    assert [r["x2_0"] for r in rows] == list(X2.ravel())
    assert [r["converged"] for r in rows] == list(ok.ravel())
    assert 0 < ok.sum() < ok.size  # both outcomes, so the comparison can fail either way
    # Same arithmetic in another process, and repr round-trips floats: equal to the bit.
    assert [r["final_error"] for r in rows] == list(metrics["final_error"].ravel())
    assert all(r["failure"] for r in rows if not r["converged"])
    assert result["figure"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert result["summary"]["converged"] == int(ok.sum())


def test_dask_local_cluster_gives_the_local_rows(tmp_path):
    local = sweeps.run_sweep("6.10", grid=2, steps=VDP_STEPS, workers=2, out_dir=tmp_path / "l")
    # Without --scheduler the dask executor starts (and stops) its own LocalCluster.
    dask = sweeps.run_sweep("6.10", grid=2, steps=VDP_STEPS, workers=1, executor="dask",
                            out_dir=tmp_path / "d")
    assert _csv(local["csv"]) == _csv(dask["csv"])


def test_ball_beam_points_match_domain_of_attraction():
    for feedback in ("full-state", "output"):
        sweep = sweeps.build("6.11", 2, steps=200, feedback=feedback)
        X1, X2, ok, metrics = ch6.domain_of_attraction("6.11", 2, feedback=feedback, steps=200)
        rows = [sweeps.run_point(sweep.task, p) for p in sweep.points]
        assert sweeps.run_chunk(sweep.batch, sweep.task, list(sweep.points)) == rows
        assert [(r["x1_0_m"], r["x2_0_mps"]) for r in rows] == list(zip(X1.ravel(), X2.ravel(), strict=True))
        assert [r["converged"] for r in rows] == list(ok.ravel())
        assert [r["final_error"] for r in rows] == list(metrics["final_error"].ravel())


def test_pareto_points_match_pareto_sweep():
    sweep = sweeps.build("pareto-5.1", 2, steps=400)
    _, table = ch5.pareto_sweep(van_der_pol.model().euler(van_der_pol.TS_S), "sdre", ("A1",),
                                ch5.VDP_R1, 400, x0=van_der_pol.X0, tol=ch5.VDP_TOL,
                                R2_values=np.geomspace(0.01, 10.0, 2))
    rows = [sweeps.run_point(sweep.task, p) for p in sweep.points if p["sdc"] == "A1"]
    assert [(r["R2"], r["Js"], r["Jc"], r["converged"]) for r in rows] == \
        [(t["R2"], t["Js"], t["Jc"], t["converged"]) for t in table["A1"]]
    # A larger R2 penalises control more: less control effort, more state cost (Pareto front).
    assert rows[1]["Jc"] < rows[0]["Jc"] and rows[1]["Js"] > rows[0]["Js"]


def test_rtac_map_matches_amplitude_frequency_map(tmp_path):
    result = sweeps.run_sweep("rtac-map", grid=2, steps=300, workers=2, out_dir=tmp_path)
    amps, omegas, _, metrics = ch6.rtac_amplitude_frequency_map(2, 2, steps=300)
    rows = result["rows"]
    assert [(r["amplitude_m"], r["omega_rad_per_sample"]) for r in rows] == \
        [(a, w) for a in amps for w in omegas]
    assert [r["final_error"] for r in rows] == list(metrics["final_error_m"].ravel())
    assert [r["arm_demand"] for r in rows] == list(metrics["arm_demand"].ravel())


@pytest.fixture(scope="module")
def monte_carlo(tmp_path_factory):
    """A 2-seed Monte Carlo of 5 s turbulent flights on local processes, and its settings."""
    tmp = tmp_path_factory.mktemp("monte-carlo")
    scenario = tmp / "short.toml"
    scenario.write_text(SHORT_TURBULENT)
    kw = {"grid": 2, "duration_s": 5.0, "scenario": str(scenario), "workers": 2}
    return sweeps.run_sweep("monte-carlo", out_dir=tmp / "local", **kw), kw, tmp


def test_monte_carlo_on_dask_gives_the_local_rows(monte_carlo, scheduler):
    local, kw, tmp = monte_carlo
    dask = sweeps.run_sweep("monte-carlo", out_dir=tmp / "dask", executor="dask",
                            scheduler=scheduler, **kw)
    assert _csv(local["csv"]) == _csv(dask["csv"])


@pytest.mark.parametrize("sweep_id, kw", [
    ("6.11", {"grid": 2, "steps": 40}),
    ("rtac-map", {"grid": 2, "steps": 40}),
    *[(p, {"grid": 2, "steps": 40}) for p in sweeps.PARETO],
])
def test_every_other_sweep_on_dask_gives_the_local_rows(sweep_id, kw, tmp_path, scheduler):
    # Short horizons: the point is that the same tasks run on both executors, row for row.
    local = sweeps.run_sweep(sweep_id, out_dir=tmp_path / "local", workers=2, **kw)
    dask = sweeps.run_sweep(sweep_id, out_dir=tmp_path / "dask", executor="dask",
                            scheduler=scheduler, **kw)
    assert len(local["rows"]) >= 2 and _csv(local["csv"]) == _csv(dask["csv"])


def test_monte_carlo_rows_and_percentiles(monte_carlo):
    local, _, _ = monte_carlo
    rows = local["rows"]
    assert [r["seed"] for r in rows] == [1, 2]
    assert all(r["completed"] and r["converged"] and r["failure"] is None for r in rows)
    # Two seeds are two turbulence realisations: the errors they cause differ.
    assert rows[0]["altitude_error_rms_m"] != rows[1]["altitude_error_rms_m"]
    stats = local["summary"]["statistics"]["altitude_error_rms_m"]
    lo, hi = sorted(r["altitude_error_rms_m"] for r in rows)
    # Linear-interpolation percentiles of two values: lo + q (hi - lo); the median is the mean.
    # 1e-12 relative: a few roundings of numbers of order 1.
    assert stats["n"] == 2
    assert stats["mean"] == pytest.approx((lo + hi) / 2, rel=1e-12)
    assert stats["p50"] == pytest.approx(stats["mean"], rel=1e-12)
    assert stats["p5"] == pytest.approx(lo + 0.05 * (hi - lo), rel=1e-12)
    assert stats["p95"] == pytest.approx(lo + 0.95 * (hi - lo), rel=1e-12)
    assert local["figure"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_resume_after_losing_rows_reproduces_the_file(tmp_path):
    full = sweeps.run_sweep("6.10", grid=3, steps=50, workers=2, out_dir=tmp_path / "full")
    part = tmp_path / "part"
    part.mkdir()
    lines = _csv(full["csv"]).splitlines(keepends=True)
    # Three rows lost, and the row being written when the run stopped torn in half.
    (part / sweeps.CSV_NAME).write_text("".join(lines[:-4]) + lines[-4][: len(lines[-4]) // 2])
    _same_inputs(full["csv"].parent, part)
    resumed = sweeps.run_sweep("6.10", grid=3, steps=50, workers=2, out_dir=part)
    assert (resumed["computed"], resumed["skipped"]) == (4, 5)
    assert _csv(resumed["csv"]) == _csv(full["csv"])
    again = sweeps.run_sweep("6.10", grid=3, steps=50, workers=2, out_dir=part)
    assert (again["computed"], again["skipped"]) == (0, 9)
    assert _csv(again["csv"]) == _csv(full["csv"])


def test_resume_from_rows_out_of_order_writes_grid_order(tmp_path):
    full = sweeps.run_sweep("6.10", grid=2, steps=20, workers=1, out_dir=tmp_path / "full")
    header, *rows = _csv(full["csv"]).splitlines(keepends=True)
    part = tmp_path / "part"
    part.mkdir()
    (part / sweeps.CSV_NAME).write_text(header + rows[2] + rows[0])  # as finished, not grid order
    _same_inputs(full["csv"].parent, part)
    resumed = sweeps.run_sweep("6.10", grid=2, steps=20, workers=1, out_dir=part)
    assert resumed["computed"] == 2
    assert _csv(resumed["csv"]) == _csv(full["csv"])


def test_a_finer_grid_reuses_shared_points_and_a_coarser_one_is_refused(tmp_path):
    sweeps.run_sweep("6.10", grid=2, steps=20, workers=1, out_dir=tmp_path / "d")
    # linspace(-10, 10, 3) holds the 2 x 2 grid's corners: those four are not run again.
    finer = sweeps.run_sweep("6.10", grid=3, steps=20, workers=2, out_dir=tmp_path / "d")
    fresh = sweeps.run_sweep("6.10", grid=3, steps=20, workers=2, out_dir=tmp_path / "f")
    assert (finer["computed"], finer["skipped"]) == (5, 4)
    assert _csv(finer["csv"]) == _csv(fresh["csv"])
    for kw in ({"grid": 2, "steps": 20}, {"grid": 3, "steps": 30}):
        with pytest.raises(ValueError, match="not in this sweep"):
            sweeps.run_sweep("6.10", workers=1, out_dir=tmp_path / "d", **kw)
    with pytest.raises(ValueError, match="another sweep"):
        sweeps.run_sweep("rtac-map", grid=2, steps=20, workers=1, out_dir=tmp_path / "d")
    assert _csv(finer["csv"]) == _csv(fresh["csv"])  # a refused rerun leaves the file as it was


def test_a_points_row_does_not_depend_on_its_chunk(tmp_path):
    sweep = sweeps.build("6.10", 3, steps=100)  # short: the arithmetic, not the outcome, is compared
    csvs = [_csv(sweeps.run(sweep, tmp_path / str(size), workers=2, chunk_points=size)["csv"])
            for size in (1, 4, 9)]  # nine batches of one, chunks of 4, 4 and 1, one of nine
    assert csvs[0] == csvs[1] == csvs[2]
    # A batch's rows are those of the task run point by point, to the bit.
    assert sweeps.run_chunk(sweep.batch, sweep.task, list(sweep.points)) == \
        [sweeps.run_point(sweep.task, p) for p in sweep.points]


def flaky(point):
    """A task failing on one point: 1 / (x - 2)."""
    return {"converged": True, "inverse": 1.0 / (point["x"] - 2), "failure": None}


def flaky_batch(points):
    """``flaky`` of a chunk of points at once: the chunk holding x = 2 raises as a whole."""
    return [flaky(p) for p in points]


def _flaky_sweep(batch=None):
    return sweeps.Sweep("flaky", "a task that fails at x = 2", flaky,
                        tuple({"x": x} for x in range(4)), ("x",), ("inverse",),
                        lambda rows: plots.outcome_grid(
                            [r["x"] for r in rows], [0] * len(rows),
                            [r["converged"] for r in rows], "flaky", "x", "-"), batch=batch)


def test_a_batch_that_raises_is_rerun_point_by_point(tmp_path):
    # Chunks {0, 1} and {2, 3}: x = 3 shares the failing chunk and keeps its own row.
    batched = sweeps.run(_flaky_sweep(flaky_batch), tmp_path / "b", workers=2, chunk_points=2)
    single = sweeps.run(_flaky_sweep(), tmp_path / "s", workers=2)
    assert _csv(batched["csv"]) == _csv(single["csv"])
    assert [r["converged"] for r in batched["rows"]] == [True, True, False, True]


def test_a_task_that_raises_becomes_a_failed_row(tmp_path, scheduler):
    sweep = _flaky_sweep()
    local = sweeps.run(sweep, tmp_path / "l", workers=2)
    dask = sweeps.run(sweep, tmp_path / "d", executor="dask", scheduler=scheduler)
    assert _csv(local["csv"]) == _csv(dask["csv"])
    rows = local["rows"]
    assert [r["x"] for r in rows] == [0, 1, 2, 3]
    assert rows[2]["converged"] is False and rows[2]["inverse"] is None
    assert rows[2]["failure"].startswith("ZeroDivisionError")
    assert [r["inverse"] for r in rows if r["x"] != 2] == [1 / (x - 2) for x in (0, 1, 3)]
    assert local["summary"]["converged"] == 3
    with open(local["csv"], newline="") as f:
        assert len(list(csv.reader(f))) == 1 + 4  # header and every point, none dropped


@pytest.mark.parametrize("kw,needle", [
    ({"sweep_id": "6.99"}, "unknown sweep"),
    ({"sweep_id": "6.10", "grid": 1}, "grid"),
    ({"sweep_id": "6.10", "grid": 2, "workers": 0}, "workers"),
    ({"sweep_id": "6.10", "grid": 2, "executor": "mpi"}, "executor"),
    ({"sweep_id": "6.10", "grid": 2, "executor": "dask", "scheduler": "not an address"},
     "tcp://HOST:PORT"),
    ({"sweep_id": "6.10", "grid": 2, "scheduler": "127.0.0.1:8786"}, "dask executor"),
    ({"sweep_id": "6.10", "grid": 2, "steps": 0}, "steps"),
    ({"sweep_id": "6.11", "grid": 2, "feedback": "none"}, "feedback"),
    ({"sweep_id": "monte-carlo", "grid": 2, "scenario": "no-such-scenario"}, "no scenario"),
    ({"sweep_id": "monte-carlo", "grid": 2, "duration_s": 5.0}, "start_s"),
])
def test_bad_input_is_one_line_value_error(tmp_path, kw, needle):
    with pytest.raises(ValueError, match=needle) as info:
        sweeps.run_sweep(out_dir=tmp_path, **kw)
    assert "\n" not in str(info.value)
    assert not (tmp_path / sweeps.CSV_NAME).exists()  # refused before anything ran


def test_unreachable_scheduler_is_a_value_error(tmp_path):
    # Port 9 (discard) on loopback has no scheduler; 1 s is enough to be refused.
    with pytest.raises(ValueError, match="cannot reach the Dask scheduler") as info:
        sweeps.run(sweeps.build("6.10", 2, steps=10), tmp_path, executor="dask",
                   scheduler="127.0.0.1:9", scheduler_timeout_s=1.0)
    assert "\n" not in str(info.value)


def test_command_line_arguments_run_a_sweep(tmp_path, capsys):
    parser = argparse.ArgumentParser(prog="flightfaux sweep")
    sweeps.add_sweep_arguments(parser)
    out = tmp_path / "cli"
    args = parser.parse_args(["6.10", "--grid", "2", "--workers", "1", "--steps", "20",
                              "--out", str(out)])
    assert sweeps.command(args) == 0
    printed = capsys.readouterr().out
    with open(out / sweeps.CSV_NAME, newline="") as f:
        rows = list(csv.DictReader(f))
    n_ok = sum(r["converged"] == "true" for r in rows)
    assert f"{n_ok} of {len(rows)} converged" in printed and len(rows) == 4
