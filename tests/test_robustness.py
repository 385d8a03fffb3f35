"""The robustness study: Wilson's interval against its definition, the cells of a study, and a
small study run on local processes and on Dask, row for row the same."""

import csv

import numpy as np
import pytest

from flightfaux.apps import robustness, sweeps

SHORT = """
[flight]
duration_s = 8
settle_s = 2
[maneuver]
start_s = 1
[atmosphere]
kind = "turbulent"
"""


@pytest.mark.parametrize("k, n", [(0, 10), (5, 10), (10, 10), (29, 30), (97, 100), (1, 1)])
def test_wilsons_interval_is_where_the_score_test_accepts(k, n):
    # Wilson's interval is the set of p with |k/n - p| <= z sqrt(p (1 - p) / n): its ends are the
    # roots of (1 + z^2/n) p^2 - (2 k/n + z^2/n) p + (k/n)^2 = 0, found here by numpy.
    z, phat = robustness.Z_95, k / n
    roots = np.sort(np.roots([1 + z * z / n, -(2 * phat + z * z / n), phat * phat]).real)
    low, high = robustness.wilson(k, n)
    assert low == pytest.approx(max(0.0, roots[0]), abs=1e-12)
    assert high == pytest.approx(min(1.0, roots[1]), abs=1e-12)


def test_a_perfect_small_sample_is_not_called_certain():
    low, high = robustness.wilson(30, 30)
    assert high == 1.0 and low == pytest.approx(0.8865, abs=1e-4)  # 30/30: [88.6, 100] %


def test_cells_count_each_condition_and_the_errors_of_completed_flights():
    rows = [{"severity": "severe", "controller": "sdre", "altitude_m": 1000.0,
             "airspeed_mps": 40.0, "seed": k, "converged": k != 3,
             "altitude_error_max_m": float(k), "path_error_max_m": None,
             "sideslip_max_deg": 2.0 * k} for k in range(1, 5)]
    (cell,) = robustness.cells(rows)
    assert (cell["flights"], cell["completed"], cell["success_rate"]) == (4, 3, 0.75)
    assert (cell["ci95_low"], cell["ci95_high"]) == robustness.wilson(3, 4)
    assert cell["altitude_error_max_m_p50"] == 2.0  # the median of 1, 2 and 4 (3 failed)
    assert cell["path_error_max_m_p50"] is None


def test_a_bad_condition_is_refused_before_anything_flies(tmp_path):
    with pytest.raises(ValueError, match="unknown severity or controller 'gale'"):
        sweeps.build("robustness", 2, severities=["gale"])
    with pytest.raises(ValueError, match="altitude_m = 7000.0 is outside"):
        sweeps.build("robustness", 2, altitudes_m=[7000.0])
    with pytest.raises(ValueError, match="monte-carlo flies one severity"):
        sweeps.build("monte-carlo", 2, controllers=["sdre", "fpre"])
    with pytest.raises(ValueError, match="flight sweeps"):
        sweeps.build("6.10", 2, severities=["light"])


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("robustness")
    (tmp / "short.toml").write_text(SHORT)
    kw = {"grid": 2, "duration_s": 8.0, "scenario": str(tmp / "short.toml"),
          "severities": ["none", "severe"], "controllers": ["sdre", "lqr"], "altitudes_m": [150.0]}
    return sweeps.run_sweep("robustness", out_dir=tmp / "local", workers=2, **kw), kw, tmp


def test_a_study_writes_a_row_a_flight_and_a_cell_a_condition(study):
    result, _, tmp = study
    rows = result["rows"]
    # Uniform air has no seed: one flight a controller; severe: two seeds a controller.
    assert [(r["severity"], r["controller"], r["seed"]) for r in rows] == [
        ("none", "sdre", 1), ("none", "lqr", 1), ("severe", "sdre", 1), ("severe", "sdre", 2),
        ("severe", "lqr", 1), ("severe", "lqr", 2)]
    assert all(r["altitude_m"] == 150.0 for r in rows)
    with (tmp / "local" / "summary.csv").open() as f:
        table = list(csv.DictReader(f))
    assert [(c["severity"], c["controller"], c["flights"]) for c in table] == [
        ("none", "sdre", "1"), ("none", "lqr", "1"), ("severe", "sdre", "2"), ("severe", "lqr", "2")]
    for c in table:
        k, n = int(c["completed"]), int(c["flights"])
        assert float(c["success_rate"]) == k / n
        assert (float(c["ci95_low"]), float(c["ci95_high"])) == robustness.wilson(k, n)
    assert (tmp / "local" / "sweep.png").stat().st_size > 10_000


def test_a_study_on_dask_gives_the_local_rows(study, tmp_path):
    from distributed import LocalCluster

    local, kw, _ = study
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        dask = sweeps.run_sweep("robustness", out_dir=tmp_path, executor="dask",
                                scheduler=cluster.scheduler_address, **kw)
    assert local["csv"].read_text() == dask["csv"].read_text()
    assert len(dask["rows"]) == 6


def test_monte_carlo_takes_one_condition_checked_as_the_scenarios_keys():
    sweep = sweeps.build("monte-carlo", 3, severities=["severe"], controllers=["fpre"],
                         altitudes_m=[150.0])
    assert [(p["severity"], p["controller"], p["altitude_m"], p["seed"]) for p in sweep.points] \
        == [("severe", "fpre", 150.0, k) for k in (1, 2, 3)]
    with pytest.raises(ValueError, match="altitude_m = 50.0 is outside 100-6000 m"):
        sweeps.build("monte-carlo", 2, altitudes_m=[50.0])
    with pytest.raises(ValueError, match="not uniform air"):
        sweeps.build("monte-carlo", 2, severities=["none"])
