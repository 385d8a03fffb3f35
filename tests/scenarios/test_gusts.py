"""[[atmosphere.gusts]]: a gust the flight cannot honour is refused in one line naming it."""

import subprocess
import sys

import pytest

from flightfaux import scenarios
from flightfaux.scenarios import ScenarioError

FLIGHT = "[flight]\nduration_s = 10\n[maneuver]\nkind = 'straight'\n"


def gust(**keys):
    return "[[atmosphere.gusts]]\n" + "".join(f"{k} = {v}\n" for k, v in keys.items())


ONE = dict(start_s=2, duration_s=2, east_mps=5)


@pytest.mark.parametrize("gusts, words", [
    (gust(**ONE, gale=3), "unknown key [[atmosphere.gusts]] 1 gale (known: start_s, duration_s, "
                          "north_mps, east_mps, down_mps)"),
    (gust(**ONE) + gust(start_s="'soon'", duration_s=1, east_mps=1),
     "[[atmosphere.gusts]] 2 start_s: expected `float`, got `str`"),
    (gust(start_s=2, east_mps=5), "[[atmosphere.gusts]] 1: object missing required field "
                                  "`duration_s`"),
    ("[atmosphere]\ngusts = [3]\n", "[[atmosphere.gusts]] 1 must be a table"),
    (gust(start_s=2, duration_s="nan", east_mps=5), "[[atmosphere.gusts]] 1: duration_s = nan is "
                                                    "not a finite number"),
    (gust(start_s=2, duration_s=0, east_mps=5), "[[atmosphere.gusts]] 1: duration_s = 0.0 must be "
                                                "positive"),
    (gust(start_s=-1, duration_s=2, east_mps=5), "[[atmosphere.gusts]] 1: start_s = -1.0 must be "
                                                 ">= 0"),
    (gust(start_s=9, duration_s=2, east_mps=5), "[[atmosphere.gusts]] 1: start_s + duration_s = "
                                                "11 s is beyond the flight's duration_s = 10 s"),
    (gust(start_s=2, duration_s=2), "[[atmosphere.gusts]] 1: north_mps, east_mps and down_mps are "
                                    "all 0"),
    (gust(start_s=2, duration_s=2, north_mps=15, east_mps=15),
     "[[atmosphere.gusts]] 1: its wind of 21.2132 m/s exceeds 20 m/s, half the UAV's 40 m/s cruise"),
    # Touching is overlapping: JSBSim's gust still samples its end when the next would start.
    (gust(start_s=6, duration_s=1, down_mps=2) + gust(**ONE) + gust(start_s=4, duration_s=1,
                                                                     north_mps=1),
     "[[atmosphere.gusts]] 3: start_s = 4 is within gust 2 (JSBSim flies one gust at a time); "
     "start it at 4.00833 s or later"),
])
def test_a_bad_gust_is_one_line_naming_it(gusts, words):
    with pytest.raises(ScenarioError) as err:
        scenarios.parse(FLIGHT + gusts, "bad.toml")
    message = str(err.value)
    assert words in message and "\n" not in message and message.startswith("bad.toml: ")


def test_gusts_in_any_order_one_step_apart():
    s = scenarios.parse(FLIGHT + gust(start_s=4.0084, duration_s=1, down_mps=-2) + gust(**ONE),
                        "ok.toml")
    assert [g.start_s for g in s.atmosphere.gusts] == [4.0084, 2.0]
    assert s.atmosphere.kind == "uniform" and s.atmosphere.gusts[1].north_mps == 0.0
    with pytest.raises(ScenarioError, match="beyond the flight's duration_s = 5 s"):
        s.with_overrides(duration_s=5)


@pytest.mark.parametrize("gusts, needle", [
    (gust(**ONE, gale=3), "unknown key [[atmosphere.gusts]] 1 gale"),
    (gust(**ONE) + gust(**ONE), "[[atmosphere.gusts]] 2: start_s = 2 is within gust 1"),
])
def test_the_command_line_refuses_a_bad_gust_in_one_line(tmp_path, gusts, needle):
    path = tmp_path / "bad.toml"
    path.write_text(FLIGHT + gusts)
    r = subprocess.run([sys.executable, "-m", "flightfaux", "fly", str(path), "--out",
                        str(tmp_path / "out")], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert needle in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists()
