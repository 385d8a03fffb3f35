"""The sink registry: each kind's options on the right commands, sinks built from parsed options,
bad values as one-line errors, and a kind registered by a user that receives a real flight."""

from __future__ import annotations

import numpy as np
import pytest

from flightfaux import cli
from flightfaux.apps.replay import read_telemetry
from flightfaux.scenarios import SCENARIO_DIR
from flightfaux.sim.sink import Sink
from flightfaux.telemetry import registry
from flightfaux.telemetry.figures_sink import FiguresSink
from flightfaux.telemetry.mavlink_sink import DEFAULT_URL, MavlinkSink
from flightfaux.telemetry.progress_sink import ProgressSink
from flightfaux.telemetry.rerun_sink import RerunSink

# which commands offer which flag (a specification, written out here on purpose)
OFFERED = {"--mavlink": {"fly", "replay"}, "--realtime": {"fly", "replay"},
           "--rerun": {"fly", "replay", "example"}, "--no-figures": {"fly"}}


def help_of(command: str, capsys) -> str:
    with pytest.raises(SystemExit) as done:
        cli.main([command, "--help"])
    assert done.value.code == 0
    return " ".join(capsys.readouterr().out.split())  # unwrapped


@pytest.mark.parametrize("command", ["fly", "replay", "example"])
def test_each_kind_s_options_are_on_the_commands_that_offer_it(command, capsys):
    text = help_of(command, capsys)
    for flag, commands in OFFERED.items():
        assert (flag in text) == (command in commands), (flag, command)
    if command == "fly":
        assert "stream the flight over MAVLink 2" in text and f"default {DEFAULT_URL}" in text
        assert "record the flight for Rerun: a .rrd path, 'spawn'" in text
    if command == "example":
        assert "record each variant's states, inputs and errors for Rerun" in text


def parsed(*argv):
    args = cli.build_parser().parse_args(list(argv))
    return vars(args)


def test_sinks_built_from_parsed_options(tmp_path):
    sinks = registry.build("fly", parsed("fly", "coordinated-turn", "--mavlink", "--realtime",
                                         "--rerun", str(tmp_path / "r.rrd")),
                           registry.Context("fly", tmp_path))
    assert list(sinks) == ["progress", "mavlink", "rerun", "figures"]
    assert isinstance(sinks["mavlink"], MavlinkSink)
    assert sinks["mavlink"].url == DEFAULT_URL and sinks["mavlink"].realtime
    assert isinstance(sinks["rerun"], RerunSink) and sinks["rerun"].target == str(tmp_path / "r.rrd")
    assert isinstance(sinks["figures"], FiguresSink) and sinks["figures"].out_dir == tmp_path
    assert isinstance(sinks["progress"], ProgressSink) and sinks["progress"].label == "fly"
    plain = registry.build("fly", parsed("fly", "x", "--no-figures"), registry.Context("fly", tmp_path))
    assert list(plain) == ["progress"] and registry.outputs(plain) == []
    replayed = registry.build("replay", parsed("replay", "run", "--mavlink", "tcpin:0.0.0.0:5760"))
    assert replayed["mavlink"].url == "tcpin:0.0.0.0:5760" and not replayed["mavlink"].realtime
    assert registry.outputs(replayed) == ["mavlink"]


@pytest.mark.parametrize("values,words", [
    ({"mavlink": "udp:14550"}, "bad MAVLink URL 'udp:14550'"),
    ({"rerun": "flight.csv"}, "bad Rerun target 'flight.csv'"),
])
def test_a_bad_value_is_a_one_line_value_error(values, words):
    with pytest.raises(ValueError) as err:
        registry.build("replay", values)
    assert words in str(err.value) and "\n" not in str(err.value)


def test_a_kind_cannot_take_another_s_flag_or_name():
    make = lambda values, context: None  # noqa: E731
    with pytest.raises(ValueError, match="'rerun'"):
        registry.register("rerun", make)
    with pytest.raises(ValueError, match="--mavlink is sink kind 'mavlink'"):
        registry.register("other", make, registry.Option("--mavlink", help="x"))
    with pytest.raises(ValueError, match="unknown command 'sweep'"):
        registry.register("other", make, commands=("sweep",))
    assert "other" not in registry.KINDS


class Keep(Sink):
    """A user's sink: keeps what it is handed."""

    def __init__(self, tag: str):
        self.tag, self.rows, self.calls = tag, [], []

    def open(self, meta):
        super().open(meta)
        self.calls.append("open")

    def samples(self, t_s, rows):
        self.rows.extend(rows.tolist())

    def close(self, summary):
        self.calls.append("close")
        self.summary = summary

    def finish(self):
        self.calls.append("finish")


@pytest.fixture
def keep_kind():
    made = []

    def make(values, context):
        if values["keep"] is None:
            return None
        made.append(Keep(values["keep"]))
        return made[-1]

    registry.register("keep", make, registry.Option("--keep", metavar="TAG", help="keep {run}'s rows in memory"),
                      commands=("fly", "replay"))
    yield made
    del registry.KINDS["keep"]


def short_scenario(tmp_path):
    text = (SCENARIO_DIR / "coordinated-turn.toml").read_text()
    text = text.replace("duration_s = 120", "duration_s = 3\nsettle_s = 1").replace("start_s = 10 ", "start_s = 0.5 ")
    path = tmp_path / "short-turn.toml"
    path.write_text(text)
    return path


def test_a_registered_kind_is_a_flag_and_sees_the_flight(keep_kind, tmp_path, capsys):
    assert "--keep TAG keep the flight's rows in memory" in help_of("fly", capsys)
    assert registry.output_usage("replay") == "--mavlink [URL], --rerun TARGET, --keep TAG, or several"
    out = tmp_path / "out"
    code = cli.main(["fly", str(short_scenario(tmp_path)), "--out", str(out), "--keep", "mine"])
    printed = capsys.readouterr().out
    assert code == 0 and "flying short-turn.toml" in printed and "completed" in printed
    (sink,) = keep_kind
    assert sink.tag == "mine" and sink.calls == ["open", "close", "finish"]
    columns, rows = read_telemetry(out / "telemetry.csv")
    assert sink.columns == columns and len(sink.rows) == len(rows) == 60  # 3 s at 20 Hz
    np.testing.assert_allclose(rows, sink.rows, rtol=1e-11, atol=0)  # the CSV keeps 12 digits
    assert sink.summary["completed"] is True
    assert len(list(out.glob("*.png"))) == 8  # figures are on by default


def test_the_aircraft_scale_reaches_a_flights_recording_and_is_refused_for_an_example(tmp_path):
    target = str(tmp_path / "r.rrd")
    sinks = registry.build("fly", parsed("fly", "x", "--rerun", target, "--rerun-aircraft-scale", "5"))
    assert sinks["rerun"].aircraft_scale == 5.0
    assert registry.build("replay", parsed("replay", "run", "--rerun", target))["rerun"].aircraft_scale == 20.0
    with pytest.raises(ValueError, match="applies to flights"):
        registry.build("example", parsed("example", "2.2", "--rerun", target, "--rerun-aircraft-scale", "5"))
    with pytest.raises(ValueError, match="--rerun-aircraft-scale 'big'"):
        registry.build("fly", parsed("fly", "x", "--rerun", target, "--rerun-aircraft-scale", "big"))
