"""FiguresSink: a short JSBSim flight's figures drawn from the rows it was handed, not from telemetry.csv."""

from __future__ import annotations

from flightfaux import scenarios
from flightfaux.apps.flight import fly
from flightfaux.telemetry.figures_sink import FiguresSink

PNG = b"\x89PNG\r\n\x1a\n"
FIGURES = ["xy_track.png", "altitude.png", "euler_angles.png", "alpha_beta.png", "velocities.png",
           "rates.png", "surfaces_thrust.png", "wind.png"]


def test_a_flight_s_figures_come_from_its_rows(tmp_path):
    short = scenarios.load("coordinated-turn").replace(flight={"duration_s": 3.0, "settle_s": 1.0},
                                                       maneuver={"start_s": 0.5})
    sink = FiguresSink(tmp_path / "figures")
    summary = fly(short, None, sinks=[sink])  # no run folder: no telemetry.csv to read back
    assert summary["completed"]
    assert sink.files == FIGURES
    assert sorted(p.name for p in (tmp_path / "figures").iterdir()) == sorted(FIGURES)
    assert all((tmp_path / "figures" / f).read_bytes()[:8] == PNG for f in FIGURES)


def test_a_run_without_rows_draws_nothing(tmp_path):
    from flightfaux.telemetry.columns import FLIGHT_COLUMNS

    sink = FiguresSink(tmp_path)
    sink.open({"columns": FLIGHT_COLUMNS, "controller": "sdre"})
    sink.close({"completed": False})
    assert sink.files == [] and list(tmp_path.iterdir()) == []
