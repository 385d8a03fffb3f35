"""Flights at the edges of what a scenario may say: any heading, the turbulence seeds JSBSim
tells apart, the shortest flights, and metrics (saturation too) counted from the settle time."""

import json
import math

import numpy as np
import pytest

from flightfaux import scenarios
from flightfaux.apps.flight import fly
from flightfaux.apps.replay import read_telemetry
from flightfaux.plants.jsbsim import JSBSimAircraft
from flightfaux.scenarios import ScenarioError

WIND = ("wind_north_mps", "wind_east_mps", "wind_down_mps")


def straight(flight="", atmosphere=""):
    return scenarios.parse(f"[flight]\ntelemetry_hz = 120\n{flight}\n[maneuver]\n"
                           f"kind = 'straight'\n[atmosphere]\n{atmosphere}\n", "t.toml")


def rows_of(out_dir):
    cols, rows = read_telemetry(out_dir / "telemetry.csv")
    return {name: rows[:, i] for i, name in enumerate(cols)}


@pytest.mark.parametrize("maneuver", [
    "[maneuver]\nkind = 'straight'", "[maneuver]\nkind = 'coordinated-turn'\nstart_s = 0.5",
    "[[legs]]\nkind = 'straight'"], ids=["straight", "turn", "mission"])
def test_any_heading_flies_its_first_seconds_as_its_normalised_heading(maneuver, tmp_path):
    flown = {}
    for heading in (0.0, 250.0, 720.0, -90.0, 1e6, 1e20):
        s = scenarios.parse(f"[flight]\nduration_s = 3\nsettle_s = 1\ntelemetry_hz = 120\n"
                            f"heading_deg = {heading!r}\n{maneuver}\n", "t.toml")
        out = tmp_path / str(heading)
        summary = fly(s, out)
        assert summary["completed"], (heading, summary["failure"])
        r = flown[heading] = rows_of(out)
        psi0 = math.radians(heading % 360.0)
        # The command and the plant agree on psi from the first step, in [0, 2 pi) (the
        # telemetry's 12 digits).
        assert r["psi_cmd_rad"][0] == pytest.approx(psi0, abs=1e-10)
        assert r["psi_rad"][0] == pytest.approx(psi0, abs=1e-10)
        # ... and it flies as heading 0 does: the same bank, step by step, to 0.01 deg.
        assert np.max(np.abs(r["phi_rad"] - flown[0.0]["phi_rad"])) < math.radians(0.01)
        assert np.max(np.abs(r["psi_rad"] - r["psi_cmd_rad"])) < 0.2
    assert np.array_equal(flown[720.0]["phi_rad"], flown[0.0]["phi_rad"])


CANDIDATE_SEEDS = (0, 1, 2, 2 ** 30 - 1, 2 ** 30, 2 ** 31 - 2, 2 ** 31 - 1, 2 ** 31, 2 ** 40)


def turbulent(seed):
    return straight("duration_s = 2", f"kind = 'turbulent'\nseverity = 'moderate'\nseed = {seed}")


def test_every_accepted_seed_flies_turbulence_of_its_own_and_the_same_seed_the_same(tmp_path):
    winds, accepted = {}, []
    for seed in CANDIDATE_SEEDS:
        try:
            s = turbulent(seed)
        except ScenarioError:
            continue
        accepted.append(seed)
        summary = fly(s, tmp_path / str(seed))
        assert summary["seed"] == seed and summary["jsbsim_seed"] == seed
        saved = json.loads((tmp_path / str(seed) / "summary.json").read_text())
        assert saved["jsbsim_seed"] == seed
        r = rows_of(tmp_path / str(seed))
        winds[seed] = np.column_stack([r[c] for c in WIND])
    assert accepted == [1, 2, 2 ** 30 - 1]
    for i, a in enumerate(accepted):
        assert np.std(winds[a]) > 0.1  # there is turbulence
        for b in accepted[i + 1:]:
            assert not np.allclose(winds[a], winds[b], atol=1e-3), (a, b)
    fly(turbulent(2), tmp_path / "again")
    assert np.array_equal(np.column_stack([rows_of(tmp_path / "again")[c] for c in WIND]),
                          winds[2])


def plant_wind(seed, steps=1200):
    ac = JSBSimAircraft()
    ac.trim()
    ac.set_turbulence("moderate", seed)
    assert ac.jsbsim_seed == seed
    out = []
    for _ in range(steps):
        ac.fdm.run()
        out.append([ac.fdm[f"atmosphere/total-wind-{c}-fps"] for c in ("north", "east", "down")])
    return np.array(out)[steps // 6:]


def test_why_seeds_stop_at_2_to_the_30th():
    # JSBSim's generator (minstd, modulus 2^31 - 1) started from s and from 2^31 - 1 - s draws
    # mirror images: turbulence of correlation -1.  The schema takes seeds up to 2^30 - 1.
    a, b, c = plant_wind(7), plant_wind(2 ** 31 - 1 - 7), plant_wind(8)
    for i in range(3):
        assert np.corrcoef(a[:, i], b[:, i])[0, 1] < -0.99
        assert abs(np.corrcoef(a[:, i], c[:, i])[0, 1]) < 0.9
    with pytest.raises(ValueError, match="seed"):
        JSBSimAircraft().set_turbulence("light", 2 ** 31 - 1)  # JSBSim flies it as seed 1


def test_uniform_air_records_no_jsbsim_seed(tmp_path):
    summary = fly(straight("duration_s = 0.5"), tmp_path)
    assert summary["jsbsim_seed"] is None


def test_saturation_counts_from_the_settle_time(tmp_path):
    # A 20 m/s head-on gust from 0.5 s to 1.5 s saturates the controls from 0.58 s to 1.4 s
    # and not after: from settle_s = 3 s on, nothing saturates.
    s = straight("duration_s = 6\nsettle_s = 3",
                 "[[atmosphere.gusts]]\nstart_s = 0.5\nduration_s = 1\nnorth_mps = -20")
    summary = fly(s, tmp_path)
    assert summary["completed"], summary["failure"]
    r = rows_of(tmp_path)
    saturated = r["saturated"] != 0
    assert saturated.any() and r["t_s"][saturated].max() < 3.0  # the flight saturated, early
    assert any(e["text"] == "control saturated" for e in summary["events"])
    assert summary["saturation_fraction"] == 0.0
    assert summary["metrics_from_s"] == 3.0


def test_saturation_fraction_is_the_share_of_steps_from_the_settle_time(tmp_path):
    s = straight("duration_s = 6\nsettle_s = 1",
                 "[[atmosphere.gusts]]\nstart_s = 0.5\nduration_s = 1\nnorth_mps = -20")
    summary = fly(s, tmp_path)
    r = rows_of(tmp_path)
    late = r["t_s"] >= 1.0
    assert summary["saturation_fraction"] == pytest.approx(np.mean(r["saturated"][late] != 0))
    assert summary["saturation_fraction"] > 0


def test_a_flight_that_ends_before_its_default_settle_time_says_its_metrics_are_empty(tmp_path):
    summary = fly(straight("duration_s = 2"), tmp_path)  # a straight flight settles at 30 s
    assert summary["completed"]
    assert summary["settle_s"] == 30.0 and summary["metrics_from_s"] is None
    assert summary["altitude_error_max_m"] is None and summary["saturation_fraction"] is None


@pytest.mark.parametrize("duration", [1 / 120, 2 / 120, 0.05])
def test_the_shortest_flights_fly(duration, tmp_path):
    summary = fly(straight(f"duration_s = {duration!r}\nsettle_s = 0"), tmp_path)
    assert summary["completed"], summary["failure"]
    assert summary["flown_s"] == pytest.approx(round(duration * 120) / 120)
    assert summary["metrics_from_s"] == 0.0 and summary["altitude_error_max_m"] is not None
    assert rows_of(tmp_path)["t_s"][0] == 0.0
