"""Scenario files as the command line names them: which file is read, and what is refused in
one line before anything flies (bytes that are not UTF-8 text, a file too big, a file with
nothing to fly, a path that does not exist)."""

import os
import time

import pytest

from flightfaux import scenarios
from flightfaux.scenarios import SCENARIO_DIR, ScenarioError


def refused(name_or_path) -> str:
    with pytest.raises(ScenarioError) as err:
        scenarios.load(str(name_or_path))
    message = str(err.value)
    assert "\n" not in message
    return message


@pytest.mark.parametrize("data, words", [
    (b"[flight]\nduration_s = 10\n\xff\n", "not UTF-8 text"),
    (bytes(range(256)) * 8, "not UTF-8 text"),
    ("[flight]\nduration_s = 10\n".encode("utf-16"), "UTF-16"),
    ("[flight]\nduration_s = 10\n".encode("utf-16-be"), "not UTF-8 text"),
    ("[flight]\nduration_s = 10\n".encode("utf-32"), "UTF-32"),
    (b"[flight]\x00\n", "NUL"),
])
def test_bytes_that_are_not_utf8_text_are_one_line(tmp_path, data, words):
    path = tmp_path / "bad.toml"
    path.write_bytes(data)
    message = refused(path)
    assert message.startswith("bad.toml: ") and words in message, message


def test_a_utf8_byte_order_mark_is_text(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf[flight]\nduration_s = 10\n[maneuver]\nkind = 'straight'\n")
    assert scenarios.load(str(path)).flight.duration_s == 10.0


def test_a_14_mb_file_is_refused_quickly(tmp_path):
    path = tmp_path / "huge.toml"
    path.write_text("[flight]\nduration_s = 10\n" + "# padding\n" * 1_400_000)
    assert path.stat().st_size > 14e6
    t0 = time.perf_counter()
    message = refused(path)
    assert time.perf_counter() - t0 < 1.0
    assert "huge.toml" in message and "MB" in message, message


@pytest.mark.parametrize("body", ["", "\n\n", "# only a comment\n# and another\n",
                                  "[atmosphere]\nkind = 'turbulent'\n",
                                  "[controller]\nkind = 'fpre'\n"])
def test_a_file_with_nothing_to_fly_is_refused(tmp_path, body):
    path = tmp_path / "empty.toml"
    path.write_text(body)
    message = refused(path)
    assert message == "empty.toml: has no [flight], [maneuver] or [[legs]]: nothing to fly"


def test_a_path_that_does_not_exist_is_refused_though_a_shipped_scenario_has_its_name():
    assert (SCENARIO_DIR / "coordinated-turn.toml").is_file()
    message = refused("/nonexistent/dir/coordinated-turn.toml")
    assert "/nonexistent/dir/coordinated-turn.toml" in message and "no such file" in message


def test_a_relative_path_is_a_file_not_a_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert "no such file" in refused(os.path.join(".", "coordinated-turn.toml"))
    assert "no such file" in refused(os.path.join("sub", "coordinated-turn"))


@pytest.mark.parametrize("name", ["coordinated-turn", "coordinated-turn.toml"])
def test_a_bare_name_is_a_shipped_scenario(tmp_path, monkeypatch, name):
    monkeypatch.chdir(tmp_path)  # no file of that name here
    assert scenarios.resolve(name) == SCENARIO_DIR / "coordinated-turn.toml"
    assert scenarios.load(name).name == "coordinated-turn.toml"


def test_a_bare_name_that_is_a_file_here_is_that_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "coordinated-turn.toml").write_text("[maneuver]\nkind = 'straight'\n")
    assert scenarios.load("coordinated-turn.toml").maneuver.kind == "straight"


def test_an_unknown_bare_name_lists_the_shipped_ones(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    message = refused("no-such-scenario")
    assert "'no-such-scenario'" in message and "coordinated-turn" in message


def test_a_folder_is_not_a_scenario_file(tmp_path):
    assert "is a folder" in refused(tmp_path)
