"""One flight: a scenario built into its plant, policy and reference, flown by the one loop.

The loop steps JSBSim at the control rate ([controller] control_hz) and runs the
autopilot at every step; every ``telemetry_hz`` it hands a row (columns of
:mod:`flightfaux.telemetry.columns`) to the sinks in blocks.  Metrics are measured over every control step from the
scenario's settle time on.  A crash (h <= 0), a departure (|phi| > 80 deg, airspeed
below stall), non-finite values, a Riccati failure, Ctrl-C, SIGTERM or SIGHUP end
the flight early with ``completed: false`` and ``failure`` saying what and when;
what was flown up to then is written all the same.
"""

from __future__ import annotations

import os
import shutil
from dataclasses import asdict
from pathlib import Path

from flightfaux.autopilot.dual_loop import Weights
from flightfaux.scenarios import Scenario
from flightfaux.scenarios.build import FlightSetup, build, failure_text
from flightfaux.scenarios.commands import CommandLog, Commander, Replay
from flightfaux.sim import signals
from flightfaux.sim.loop import Result, run
from flightfaux.sim.sink import FileError, Sink, SinkSet
from flightfaux.telemetry.figures_sink import FIGURES, FIGURES_TMP
from flightfaux.telemetry.files import CsvSink, SummarySink


def fly(scenario: Scenario, out_dir: Path | str | None = None, *, sinks: list[Sink] | None = None,
        weights: Weights | None = None, compiled: bool = True,
        commands: Path | str | None = None) -> dict:
    """Fly ``scenario``; write telemetry.csv and summary.json to ``out_dir`` (if given); return the
    summary.  ``weights``: these instead of the scenario's named set.  ``sinks`` see the flight too; ``compiled=False`` runs each step from Python (the
    plain path the compiled one is held against).  A sink that takes commands (a ground
    station's link: ``bind_commands``) commands the flight; ``commands`` replays a
    commands.csv instead.  Either way the commands applied go to ``out_dir``/commands.csv."""
    commanded = commands is not None or any(hasattr(s, "bind_commands") for s in sinks or ())
    return fly_setup(build(scenario, weights=weights, compiled=compiled, commanded=commanded),
                     out_dir, sinks=sinks, commands=commands)


def fly_setup(setup: FlightSetup, out_dir: Path | str | None = None, *,
              sinks: list[Sink] | None = None, commands: Path | str | None = None) -> dict:
    """Fly a built flight (:func:`flightfaux.scenarios.build.build`, whose parts a caller may
    change first) as :func:`fly` does.

    ``out_dir`` is the run folder: the files an earlier run left there (:func:`clear_run`)
    go before this one writes, and summary.json comes last, whole, so a reader never sees
    the files of two runs side by side.  A file of the run that cannot be written (a full
    disk) ends the flight and raises :class:`~flightfaux.sim.sink.FileError` once every
    sink is finished: one line naming the file and what it kept.
    """
    out = Path(out_dir) if out_dir else None
    links = [s for s in sinks or () if hasattr(s, "bind_commands")]
    log = None
    # Signals end the flight from here to the last file (loop.run), never between two files.
    with signals.as_exceptions():
        commanded = bool(links) or commands is not None
        if commanded:
            # The log replayed is read before the folder is cleared and this flight's own log
            # is opened: it may be the same file.
            setup.commander = (Replay(setup.scenario, setup.reference, commands)
                               if commands is not None
                               else Commander(setup.scenario, setup.reference))
        if out is not None:
            clear_run(out)
        if commanded:
            if out is not None:
                setup.commander.log = log = _CommandFile(out / "commands.csv")
            for link in links:
                link.bind_commands(setup.commander)
        summary: dict = {}

        def summarise(result: Result) -> dict:
            summary.update(flight_summary(setup, result))
            return summary

        csv = [CsvSink(out / "telemetry.csv")] if out is not None else []
        last = [SummarySink(out / "summary.json")] if out is not None else []
        fan = SinkSet(csv + list(sinks or []) + last)
        result = None
        try:
            result = run(setup.plant, setup.policy, setup.reference, setup.recorder,
                         steps=setup.steps, sinks=fan, meta=setup.meta, monitor=setup.monitor,
                         every=setup.every, summarise=summarise, commands=setup.commander)
        finally:
            with signals.deferred():
                if log is not None:
                    log.close()
                fan.finish()  # summary.json's sink is the last one
    errors = ([result.reason] if result is not None and result.cause == "write" else []) \
        + [str(e) for e in fan.file_errors]
    if errors:
        raise FileError("; ".join(dict.fromkeys(errors)))
    return summary


#: The files a run writes into its folder besides the figures and Rerun recordings.
RUN_FILES = ("telemetry.csv", "summary.json", "commands.csv")


def clear_run(out: Path) -> None:
    """Remove what an earlier run left in the run folder ``out``: its RUN_FILES, its figures
    (FIGURES), any .rrd recording and the temporary files of a write cut short.  Nothing
    else in the folder is touched."""
    try:
        if not out.is_dir():
            out.mkdir(parents=True, exist_ok=True)
            return
        names = {*RUN_FILES, *FIGURES, *(f".{n}.tmp" for n in RUN_FILES)}
        for path in out.iterdir():
            if path.is_dir() and path.name.startswith(FIGURES_TMP):
                shutil.rmtree(path, ignore_errors=True)
            elif path.name in names or (path.suffix == ".rrd" and path.is_file()):
                path.unlink(missing_ok=True)
    except OSError as exc:
        raise FileError(f"cannot clear the run folder {out} of an earlier run's files "
                        f"({exc.strerror or exc})") from exc


class _CommandFile(CommandLog):
    """commands.csv, whose write errors end the flight as telemetry.csv's do: the row that
    failed is cut (the file keeps whole rows) and the error is a FileError."""

    def __init__(self, path: Path):
        try:
            super().__init__(path)
        except OSError as exc:
            raise FileError(f"cannot write {path} ({exc.strerror or exc})") from exc
        self.count = 0
        self._failed = False

    def write(self, k, c) -> None:
        if self._failed:
            return
        size = os.stat(self.path).st_size  # every row before is flushed: the whole rows
        try:
            super().write(k, c)
        except OSError as exc:
            self._failed = True
            self.close()
            try:
                os.truncate(self.path, size)
            except OSError:
                pass
            raise FileError(f"cannot write {self.path} ({exc.strerror or exc}): it keeps "
                            f"{self.count} commands") from exc
        self.count += 1

    def close(self) -> None:
        try:
            super().close()
        except OSError:  # the rows that could be written are; the error was raised already
            pass


def flight_summary(setup: FlightSetup, result: Result) -> dict:
    """summary.json of a flight: what was flown, how it ended, its metrics and events."""
    s, dt = setup.scenario, setup.plant.dt_s
    f, a, c = s.flight, s.atmosphere, s.controller
    flown_s = setup.steps * dt if result.completed else result.stopped_at * dt
    wall = result.wall_s
    return {
        "scenario": s.name, "controller": c.kind, "atmosphere": a.kind,
        "severity": a.severity if a.kind == "turbulent" else None, "seed": a.seed,
        "jsbsim_seed": setup.plant.jsbsim_seed,  # the seed JSBSim drew from; None: no turbulence
        "duration_s": f.duration_s, "flown_s": flown_s, "settle_s": s.settle_s,
        # None: the flight ended before the settle time, so the metrics below are empty
        "metrics_from_s": s.settle_s if s.settle_s < flown_s else None,
        "gain_update_hz": c.update_hz, "control_hz": s.control_hz,
        "completed": result.completed,
        "failure": failure_text(result, dt),
        **setup.monitor.summary(), **s.maneuver.metrics(setup),
        "riccati_failures": float(setup.policy.failures),
        "wall_time_s": wall, "realtime_factor": flown_s / wall if wall > 0 else None,
        "weight_set": c.weights, "weights": asdict(setup.weights), "events": setup.monitor.emitted,
        "limits": setup.meta["limits"], "params": setup.meta["params"],
        **({"commands": {"applied": len(setup.commander.applied), **setup.commander.stats}}
           if setup.commander is not None else {}),
    }
