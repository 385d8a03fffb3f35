"""`flightfaux compare`: run folders side by side in one recording, figures and a metrics table;
its refusals; replay and compare of a folder from an earlier version (fewer columns)."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest
import rerun as rr

from flightfaux.apps.compare import compare
from flightfaux.telemetry.columns import FLIGHT_COLUMNS

SETTLE_S = 5.0


def write_run(folder, turn, controller, seed, columns=None, summary=True):
    """A run folder as `flightfaux fly` leaves it (``%.17g``: every float read back exactly)."""
    folder.mkdir(parents=True, exist_ok=True)
    columns = list(columns or FLIGHT_COLUMNS)
    data = turn.rows[:, [FLIGHT_COLUMNS.index(c) for c in columns]]
    np.savetxt(folder / "telemetry.csv", data, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")
    if summary:
        (folder / "summary.json").write_text(json.dumps({
            "scenario": "synthetic", "controller": controller, "atmosphere": "turbulent", "seed": seed,
            "settle_s": SETTLE_S, "completed": True, "limits": turn.meta["limits"],
            "events": [{"t_s": 2.5, "text": f"turn entry ({controller})", "level": "info"}]}))
    return folder


@pytest.fixture(scope="module")
def runs(turn, make_turn, tmp_path_factory):
    base = tmp_path_factory.mktemp("compare")
    other = make_turn(seed=7)
    other.rows[:, FLIGHT_COLUMNS.index("h_m")] += 3.0  # 3 m high throughout: a known altitude error
    return [write_run(base / "sdre", turn, "sdre", 1), write_run(base / "fpre", other, "fpre", 7)], (turn, other)


@pytest.fixture(scope="module")
def compared(runs, tmp_path_factory, read_rrd):
    folders, _ = runs
    out = tmp_path_factory.mktemp("compare-out")
    result = compare(folders, out, rerun_target=str(out / "compare.rrd"))
    return result, out, read_rrd(out / "compare.rrd")


def test_each_run_is_named_by_controller_and_seed_in_one_recording(runs, compared):
    (_, (a, b)), (result, _, rec) = runs, compared
    assert result["runs"] == ["SDRE seed 1", "FPRE seed 7"]
    assert len(rec.recordings) == 1
    for name, turn in zip(result["runs"], (a, b)):
        base = f"/runs/{rr.escape_entity_path_part(name)}"
        _, h = rec.scalars(f"{base}/plots/altitude/actual")
        assert np.array_equal(h[:, 0], turn.col("h_m"))  # %.17g and float64 scalars: exact
        _, thrust = rec.scalars(f"{base}/plots/thrust")
        assert np.array_equal(thrust[:, 0], turn.col("thrust_n"))
        _, aileron = rec.scalars(f"{base}/plots/surfaces/aileron")
        assert np.allclose(aileron[:, 0], np.degrees(turn.col("aileron_rad")), rtol=4e-16, atol=0)
        texts = [x for bt in rec.temporal[f"{base}/events"] for x in rec.flat(bt, "TextLog:text")]
        assert f"turn entry ({name.split()[0].lower()})" in texts
    # one panel overlays the runs: the altitude view holds both runs' altitude
    assert ["runs/SDRE\\ seed\\ 1/plots/altitude/**", "runs/FPRE\\ seed\\ 7/plots/altitude/**"] in rec.view_contents
    kinds = [k for k, _ in rec.views]
    assert "3D" in kinds and "Map" in kinds


def test_the_metrics_table_is_measured_from_the_telemetry(runs, compared):
    (_, (a, b)), (result, out, _) = runs, compared
    table = {row["run"]: row for row in result["table"]}
    late = a.t_s >= SETTLE_S
    err_a = a.col("h_m")[late] - a.col("h_cmd_m")[late]
    assert table["SDRE seed 1"]["altitude error rms (m)"] == pytest.approx(np.sqrt(np.mean(err_a ** 2)), rel=1e-12)
    # the second run's altitude is the first's noise + 3 m of offset, from its own seed
    err_b = b.col("h_m")[late] - b.col("h_cmd_m")[late]
    assert table["FPRE seed 7"]["altitude error max (m)"] == pytest.approx(np.max(np.abs(err_b)), rel=1e-12)
    rms_b = table["FPRE seed 7"]["altitude error rms (m)"]
    assert rms_b == pytest.approx(np.sqrt(np.mean(err_b ** 2)), rel=1e-12)
    # the 3 m offset dominates: the drift of the synthetic altitude is centimetres over 20 s
    assert rms_b - table["SDRE seed 1"]["altitude error rms (m)"] > 2.5
    assert table["SDRE seed 1"]["saturated (%)"] == pytest.approx(100 * np.mean(a.col("saturated")[late] != 0))
    assert table["SDRE seed 1"]["Riccati failures"] == a.col("riccati_failures")[-1]
    assert table["SDRE seed 1"]["path error rms (m)"] is None  # not a mission: no such column
    with open(out / "compare.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["run"] for r in rows] == ["SDRE seed 1", "FPRE seed 7"]
    assert float(rows[0]["altitude error rms (m)"]) == table["SDRE seed 1"]["altitude error rms (m)"]
    md = (out / "compare.md").read_text()
    assert md == result["markdown"] and "| SDRE seed 1 |" in md and "n/a" in md
    assert sorted(result["figures"]) == sorted(p.name for p in out.glob("compare_*.png"))
    assert "compare_xy_track.png" in result["figures"] and len(result["figures"]) == 6


def test_the_cli_prints_the_table_and_writes_the_files(runs, tmp_path):
    folders, _ = runs
    r = subprocess.run([sys.executable, "-m", "flightfaux", "compare", *map(str, folders), "--out", str(tmp_path),
                        "--rerun", str(tmp_path / "c.rrd")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "| SDRE seed 1 |" in r.stdout and "| FPRE seed 7 |" in r.stdout
    assert (tmp_path / "c.rrd").is_file() and (tmp_path / "compare.md").is_file()


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "flightfaux", "compare", *map(str, args)],
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("case", ["one folder", "not a run", "no such folder", "bad target", "empty run",
                                  "bad scale", "out is a file"])
def test_bad_input_is_one_line_and_exit_2(case, runs, tmp_path):
    folders, (turn, _) = runs
    not_a_run = tmp_path / "notes"
    not_a_run.mkdir()
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "telemetry.csv").write_text(",".join(FLIGHT_COLUMNS) + "\n")
    args, words = {
        "one folder": ((folders[0],), "two or more"),
        "not a run": ((folders[0], not_a_run), "not a run folder"),
        "no such folder": ((folders[0], tmp_path / "gone"), "no such folder"),
        "bad target": ((*folders, "--rerun", "x.csv"), "bad Rerun target"),
        "empty run": ((folders[0], empty), "no rows"),
        "bad scale": ((*folders, "--rerun", tmp_path / "c.rrd", "--rerun-aircraft-scale", "0"), "rerun-aircraft-scale"),
        "out is a file": ((*folders, "--out", folders[0] / "telemetry.csv"), "cannot write to"),
    }[case]
    r = _cli(*args, "--out", tmp_path / "out") if case != "out is a file" else _cli(*args)
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and words in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()  # nothing written for a refused comparison


def test_an_earlier_version_s_folder_compares_and_replays(runs, turn, tmp_path, read_rrd):
    """A folder with only the columns of an earlier version (no lat/lon, no controller internals,
    no summary) is compared and replayed: what it lacks is left out, not an error."""
    folders, _ = runs
    old_columns = [c for c in FLIGHT_COLUMNS if not c.startswith(("lat_", "lon_", "P_", "K_", "riccati", "saturated"))]
    old = write_run(tmp_path / "old-run", turn, None, None, columns=old_columns, summary=False)
    result = compare([folders[0], old], tmp_path / "out", rerun_target=str(tmp_path / "c.rrd"))
    assert result["runs"] == ["SDRE seed 1", "old-run"]  # no summary: named by its folder
    row = result["table"][1]
    assert row["saturated (%)"] is None and row["Riccati failures"] is None
    assert row["altitude error rms (m)"] is not None
    rec = read_rrd(tmp_path / "c.rrd")
    assert "/runs/old-run/plots/altitude/actual" in rec.temporal
    assert not any(p.startswith("/runs/old-run/map") or p.startswith("/runs/old-run/controller/P_norm")
                   for p in rec.temporal)
    r = subprocess.run([sys.executable, "-m", "flightfaux", "replay", str(old), "--rerun", str(tmp_path / "r.rrd")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert np.array_equal(read_rrd(tmp_path / "r.rrd").scalars("/plots/altitude/actual")[1][:, 0], turn.col("h_m"))


def test_replay_of_a_folder_that_is_not_a_run_is_one_line_and_exit_2(tmp_path):
    r = subprocess.run([sys.executable, "-m", "flightfaux", "replay", str(tmp_path), "--rerun", str(tmp_path / "r.rrd")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "telemetry" in r.stderr, r.stderr
