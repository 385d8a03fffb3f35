"""The command line: help on every command, the example list, one-line errors with exit code 2."""

import subprocess
import sys

import pytest

THESIS_EXAMPLES = ([f"2.{i}" for i in range(1, 7)] + ["3.1", "3.2"] + [f"4.{i}" for i in range(1, 8)]
                   + [f"5.{i}" for i in range(1, 6)] + [f"6.{i}" for i in range(1, 12)])


def run(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "flightfaux", *args], capture_output=True,
                          text=True, timeout=timeout)


@pytest.mark.parametrize("command", [[], ["example"], ["fly"], ["replay"]])
def test_help_on_every_command(command):
    r = run(*command, "--help")
    assert r.returncode == 0 and "usage:" in r.stdout and r.stderr == ""


def test_example_list_names_every_thesis_example():
    r = run("example", "--list")
    assert r.returncode == 0
    listed = [line.split()[0] for line in r.stdout.splitlines() if line.strip()]
    assert listed == THESIS_EXAMPLES


@pytest.mark.parametrize("args,needle", [
    (["example", "9.9"], "unknown example"),
    (["example"], "--list"),
    (["example", "5.1", "--bogus"], "--bogus"),
    (["example", "5.1", "--rerun", "ftp://nowhere"], "ftp"),
    (["replay", "/nonexistent-run"], "--mavlink"),
    (["replay", "/nonexistent-run", "--rerun", "x.rrd"], "telemetry.csv"),
    (["fly", "coordinated-turn", "--mavlink", "udpout:no-port"], "MAVLink URL"),
    (["fly", "coordinated-turn", "--duration", "abc"], "--duration"),
    (["nonsense"], "nonsense"),
])
def test_bad_input_is_one_line_and_exit_2(args, needle):
    r = run(*args)
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in r.stderr
