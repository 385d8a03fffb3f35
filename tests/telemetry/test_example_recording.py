"""`flightfaux example ID --rerun FILE`: the example's summary, figures and a recording of its runs."""

import json
import subprocess
import sys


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
