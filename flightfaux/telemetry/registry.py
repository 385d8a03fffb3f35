"""The kinds of sink a command can hand its runs to, and the command-line options that ask for them.

One place says which sinks exist, so ``fly``, ``replay`` and ``example`` offer the
same ones, and the CLI makes its output flags in one loop over :data:`KINDS` instead
of option by option.  A kind has a name, the commands that offer it, its options (in
argparse's terms; ``{run}`` in a help text becomes what the command runs, "the
flight") and a factory::

    make(values, context) -> Sink | None

``values`` holds the kind's options by dest (``--no-figures`` -> ``no_figures``), each
at its default when not given; ``context`` says the command and the run folder.  The
factory returns None when the values ask for no sink, and raises ValueError (one
line) for a bad value.  Adding a kind is one call::

    register("jsonl", lambda values, context: JsonlSink(values["jsonl"]) if values["jsonl"] else None,
             Option("--jsonl", metavar="FILE", help="write {run} as JSON lines to FILE"),
             commands=("fly", "replay"))

Factories import their sink's module when called, so ``--help`` stays quick.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flightfaux.sim.sink import Sink

# the commands that hand runs to sinks, and what {run} reads as in their help
COMMANDS = {"fly": "the flight", "replay": "the replayed flight",
            "example": "each variant's states, inputs and errors"}
MAVLINK_URL = "udpout:127.0.0.1:14550"  # mavlink_sink.DEFAULT_URL, here so --help needs no pymavlink
GCS_SYSID = 255  # mavlink_commands.GCS_SYSID, likewise


@dataclass(frozen=True)
class Option:
    """A command-line option of a sink kind: the keywords of ``add_argument`` and its flag."""

    flag: str
    help: str
    metavar: str | None = None
    nargs: str | None = None
    const: Any = None
    default: Any = None
    action: str | None = None

    @property
    def dest(self) -> str:
        return self.flag.removeprefix("--").replace("-", "_")

    @property
    def usage(self) -> str:
        """How the option is written: "--mavlink [URL]", "--rerun TARGET", "--no-figures"."""
        if self.metavar is None:
            return self.flag
        return f"{self.flag} [{self.metavar}]" if self.nargs == "?" else f"{self.flag} {self.metavar}"

    def arguments(self, command: str) -> dict[str, Any]:
        """Keyword arguments of ``ArgumentParser.add_argument(self.flag, ...)`` on ``command``."""
        given = {"metavar": self.metavar, "nargs": self.nargs, "const": self.const,
                 "default": self.default, "action": self.action}
        return {"dest": self.dest, "help": self.help.format(run=COMMANDS[command]),
                **{k: v for k, v in given.items() if v is not None}}


@dataclass(frozen=True)
class Context:
    """What a factory may need besides its options."""

    command: str
    out_dir: Path | None = None  # the run folder (fly: --out; replay: the folder replayed)


Factory = Callable[[dict[str, Any], Context], Sink | None]


@dataclass(frozen=True)
class SinkKind:
    """``output`` is False for a sink that only shows a run go by (the progress bar): a
    replay with no output sink has nothing to do."""

    name: str
    make: Factory
    options: tuple[Option, ...]
    commands: tuple[str, ...]
    output: bool = True


KINDS: dict[str, SinkKind] = {}


def register(name: str, make: Factory, *options: Option, commands=("fly",), output: bool = True) -> SinkKind:
    """Add a sink kind; its options appear on ``commands`` in the order kinds were registered."""
    if name in KINDS:
        raise ValueError(f"sink kind {name!r} is registered already")
    unknown = [c for c in commands if c not in COMMANDS]
    if unknown:
        raise ValueError(f"sink kind {name!r}: unknown command {unknown[0]!r}; use {', '.join(COMMANDS)}")
    taken = {o.dest: k.name for k in KINDS.values() for o in k.options}
    for option in options:
        if not option.flag.startswith("--"):
            raise ValueError(f"sink kind {name!r}: option {option.flag!r} must start with --")
        if option.dest in taken:
            raise ValueError(f"sink kind {name!r}: {option.flag} is sink kind {taken[option.dest]!r}'s")
    KINDS[name] = kind = SinkKind(name, make, tuple(options), tuple(commands), output)
    return kind


def offered(command: str) -> list[SinkKind]:
    if command not in COMMANDS:
        raise ValueError(f"no sinks for command {command!r}; the commands are {', '.join(COMMANDS)}")
    return [kind for kind in KINDS.values() if command in kind.commands]


def build(command: str, values: Mapping[str, Any], context: Context | None = None) -> dict[str, Sink]:
    """The sinks ``values`` (parsed options by dest, e.g. ``vars(args)``) ask for, by kind name.

    A bad value is a ValueError of one line (the CLI's exit code 2).
    """
    context = context or Context(command)
    sinks = {}
    for kind in offered(command):
        sink = kind.make({o.dest: values.get(o.dest, o.default) for o in kind.options}, context)
        if sink is not None:
            sinks[kind.name] = sink
    return sinks


def outputs(sinks: Mapping[str, Sink]) -> list[str]:
    """The names among ``sinks`` (by kind) that keep or send the run: not the progress bar.
    A name that is no registered kind counts as an output."""
    return [name for name in sinks if name not in KINDS or KINDS[name].output]


def output_usage(command: str) -> str:
    """The options that ask for an output on ``command``: "--mavlink [URL], --rerun TARGET, or both"."""
    flags = [kind.options[0].usage for kind in offered(command) if kind.output and kind.options]
    if len(flags) < 2:
        return "".join(flags)
    return ", ".join(flags) + (", or both" if len(flags) == 2 else ", or several")


# ---- the kinds flightfaux ships --------------------------------------------------

def _mavlink(values, context):
    if values["mavlink"] is None:
        if values["realtime"]:  # nothing else is paced: refused, not ignored
            raise ValueError("--realtime paces a --mavlink stream; give --mavlink too")
        return None
    from flightfaux.telemetry.mavlink_sink import MavlinkSink

    sysid = values["gcs_sysid"]
    try:
        sysid = int(sysid)
    except (TypeError, ValueError):
        raise ValueError(f"--gcs-sysid {sysid!r}: give a system id 1-255") from None
    if not 1 <= sysid <= 255:
        raise ValueError(f"--gcs-sysid {sysid}: give a system id 1-255")
    return MavlinkSink(values["mavlink"], realtime=values["realtime"], gcs_sysid=sysid)


def _rerun(values, context):
    if values["rerun"] is None:
        return None
    from flightfaux.telemetry.rerun_sink import AIRCRAFT_SCALE, RerunSink  # validates the target

    scale = values["rerun_aircraft_scale"]
    if scale is not None and context.command == "example":
        raise ValueError("--rerun-aircraft-scale applies to flights (fly, replay): an example "
                         "draws no aircraft")
    return RerunSink(values["rerun"], AIRCRAFT_SCALE if scale is None else scale)


def _figures(values, context):
    if values["no_figures"] or context.out_dir is None:
        return None
    from flightfaux.telemetry.figures_sink import FiguresSink

    return FiguresSink(context.out_dir)


def _progress(values, context):
    from flightfaux.telemetry.progress_sink import ProgressSink

    return ProgressSink(context.command)


register("progress", _progress, commands=("fly", "replay"), output=False)
register("mavlink", _mavlink,
         Option("--mavlink", nargs="?", const=MAVLINK_URL, metavar="URL",
                help="stream {run} over MAVLink 2 (pymavlink connection string: udpout:HOST:PORT, "
                     f"tcpin:0.0.0.0:PORT, tcp:HOST:PORT or a serial device; default {MAVLINK_URL}, "
                     "where QGroundControl and MAVProxy listen)"),
         Option("--realtime", action="store_true", default=False,
                help="pace the run to the wall clock so a ground station shows it live"),
         Option("--gcs-sysid", metavar="ID", default=GCS_SYSID,
                help="the system id of the ground station whose commands the vehicle obeys "
                     f"(default {GCS_SYSID}, QGroundControl's and MAVProxy's); others are ignored"),
         commands=("fly", "replay"))
register("rerun", _rerun,
         Option("--rerun", metavar="TARGET",
                help="record {run} for Rerun: a .rrd path, 'spawn' (open the viewer) or a viewer "
                     "URL (rerun+http://HOST:PORT/proxy)"),
         Option("--rerun-aircraft-scale", metavar="S",
                help="with --rerun, draw a flight's aircraft S times its size so that it shows at "
                     "the scale of the track (default 20: an 86 m span on a 400 m turn)"),
         commands=("fly", "replay", "example"))
register("figures", _figures,
         Option("--no-figures", action="store_true", default=False,
                help="write no PNG figures (by default, when {run} ends, figures like the thesis's "
                     "Figs. 7.3-7.19 are drawn into --out from what was flown)"),
         commands=("fly",))
