"""Bad input to ``flightfaux fly`` (and the options it shares) is one line and exit code 2,
before anything flies: scenario files and paths, --out, --realtime, --seed."""

import subprocess
import sys
from typing import NamedTuple

import pytest

from flightfaux import cli, scenarios


class Ran(NamedTuple):
    returncode: int
    stdout: str
    stderr: str


@pytest.fixture(autouse=True)
def _elsewhere(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # what a command writes by default lands in the test's folder


@pytest.fixture
def run(capsys):
    """``flightfaux ARGS`` in this process (quicker than a new one; main turns every usage
    error into its line and exit code, and anything else would fail the test)."""
    def go(*args):
        code = cli.main(list(args))
        out = capsys.readouterr()
        return Ran(code, out.out, out.err)
    return go


def run_process(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "flightfaux", *args], capture_output=True,
                          text=True, timeout=timeout)


def one_line(r, *needles):
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert lines[0].startswith("flightfaux "), lines[0]
    for needle in needles:
        assert needle in lines[0], lines[0]
    assert "flying" not in r.stdout
    return lines[0]


@pytest.mark.parametrize("name, data, needle", [
    ("latin1.toml", "[flight]\nduration_s = 10 # \xe9t\xe9\n".encode("latin-1"), "not UTF-8 text"),
    ("binary.toml", bytes(range(256)), "not UTF-8 text"),
    ("utf16.toml", "[flight]\nduration_s = 10\n".encode("utf-16"), "UTF-16"),
    ("empty.toml", b"", "nothing to fly"),
    ("pole.toml", b"[flight]\nlatitude_deg = 90\n", "latitude_deg"),
    ("long.toml", b"[flight]\nduration_s = 1e9\n", "duration_s"),
    ("short.toml", b"[flight]\nduration_s = 0.001\n", "duration_s"),
    ("hz.toml", b"[flight]\ntelemetry_hz = 50\n", "telemetry_hz"),
    ("heading.toml", b"[flight]\nheading_deg = nan\n", "heading_deg"),
])
def test_a_bad_scenario_file_is_one_line(run, tmp_path, name, data, needle):
    (tmp_path / name).write_bytes(data)
    one_line(run("fly", str(tmp_path / name), "--out", str(tmp_path / "out")),
             "flightfaux fly: ", needle)
    assert not (tmp_path / "out").exists()


def test_a_scenario_path_that_does_not_exist_is_not_the_shipped_one(run):
    one_line(run("fly", "/nonexistent/dir/coordinated-turn.toml"),
             "/nonexistent/dir/coordinated-turn.toml", "no such file")


@pytest.mark.parametrize("duration", ["1e9", "0.001", "inf", "nan"])
def test_a_bad_duration_option_is_one_line(run, duration):
    one_line(run("fly", "coordinated-turn", "--duration", duration), "duration_s")


def test_out_that_is_a_file_is_refused_before_flying(run, tmp_path):
    (tmp_path / "taken").write_text("mine")
    one_line(run("fly", "coordinated-turn", "--out", str(tmp_path / "taken")),
             str(tmp_path / "taken"), "not a folder")
    assert (tmp_path / "taken").read_text() == "mine"
    one_line(run("fly", "coordinated-turn", "--out", str(tmp_path / "taken" / "sub")),
             str(tmp_path / "taken" / "sub"))


def test_out_where_nothing_can_be_written_is_refused_before_flying(run):
    one_line(run("fly", "coordinated-turn", "--out", "/proc/x"), "/proc/x")


@pytest.mark.parametrize("command", [["fly", "coordinated-turn"], ["replay", "/nonexistent-run"]])
def test_realtime_without_mavlink_is_refused(run, command):
    one_line(run(*command, "--realtime", "--rerun", "x.rrd"),
             "--realtime paces a --mavlink stream; give --mavlink too")


def test_a_seed_in_uniform_air_is_refused(run):
    assert scenarios.load("coordinated-turn").atmosphere.kind == "uniform"
    one_line(run("fly", "coordinated-turn", "--seed", "5"), "--seed applies to turbulent air")
    assert scenarios.load("gust-encounter").atmosphere.gusts  # gusts: no seed either
    one_line(run("fly", "gust-encounter", "--seed", "5"), "--seed applies to turbulent air")


def test_a_seed_jsbsim_cannot_tell_apart_is_refused(run):
    one_line(run("fly", "coordinated-turn-turbulent", "--seed", "0"), "seed = 0")
    one_line(run("fly", "coordinated-turn", "--atmosphere", "turbulent", "--seed",
                 str(2 ** 31)), f"seed = {2 ** 31}")


def test_a_seed_with_turbulence_flies(run, tmp_path):
    (tmp_path / "straight.toml").write_text("[maneuver]\nkind = 'straight'\n")
    r = run("fly", str(tmp_path / "straight.toml"), "--atmosphere", "turbulent", "--seed", "5",
            "--duration", "0.5", "--no-figures", "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    assert '"jsbsim_seed": 5' in (tmp_path / "out" / "summary.json").read_text()


def test_a_flight_that_ends_before_the_settle_time_says_so(run, tmp_path):
    (tmp_path / "straight.toml").write_text("[maneuver]\nkind = 'straight'\n")
    r = run("fly", str(tmp_path / "straight.toml"), "--duration", "2", "--no-figures",
            "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    assert ("completed; no metrics: the flight ends at 2 s, before the settle time (30 s) they "
            "are measured from") in r.stdout, r.stdout


def test_a_file_that_is_not_utf8_is_one_line_from_a_new_process(tmp_path):
    (tmp_path / "latin1.toml").write_bytes("[flight] # \xe9t\xe9\n".encode("latin-1"))
    one_line(run_process("fly", str(tmp_path / "latin1.toml")), "not UTF-8 text")
