"""One flight: a scenario built into its plant, policy and reference, flown by the one loop.

The loop steps JSBSim at 120 Hz and runs the autopilot at every step; every
``telemetry_hz`` it hands a row (columns of :mod:`flightfaux.telemetry.columns`) to
the sinks in blocks.  Metrics are measured over every control step from the
scenario's settle time on.  A crash (h <= 0), a departure (|phi| > 80 deg, airspeed
below stall), non-finite values, a Riccati failure, Ctrl-C, SIGTERM or SIGHUP end
the flight early with ``completed: false`` and ``failure`` saying what and when;
what was flown up to then is written all the same.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

from flightfaux.autopilot.dual_loop import Weights
from flightfaux.scenarios import Scenario
from flightfaux.scenarios.build import FlightSetup, build, failure_text
from flightfaux.scenarios.commands import CommandLog, Commander, Replay
from flightfaux.sim.loop import Result, run
from flightfaux.sim.sink import Sink, SinkSet
from flightfaux.telemetry.files import CsvSink, SummarySink


def fly(scenario: Scenario, out_dir: Path | str | None = None, *, sinks: list[Sink] | None = None,
        weights: Weights = Weights(), compiled: bool = True,
        commands: Path | str | None = None) -> dict:
    """Fly ``scenario``; write telemetry.csv and summary.json to ``out_dir`` (if given); return the
    summary.  ``sinks`` see the flight too; ``compiled=False`` runs each step from Python (the
    plain path the compiled one is held against).  A sink that takes commands (a ground
    station's link: ``bind_commands``) commands the flight; ``commands`` replays a
    commands.csv instead.  Either way the commands applied go to ``out_dir``/commands.csv."""
    commanded = commands is not None or any(hasattr(s, "bind_commands") for s in sinks or ())
    return fly_setup(build(scenario, weights=weights, compiled=compiled, commanded=commanded),
                     out_dir, sinks=sinks, commands=commands)


def fly_setup(setup: FlightSetup, out_dir: Path | str | None = None, *,
              sinks: list[Sink] | None = None, commands: Path | str | None = None) -> dict:
    """Fly a built flight (:func:`flightfaux.scenarios.build.build`, whose parts a caller may
    change first) as :func:`fly` does."""
    files: list[Sink] = ([CsvSink(Path(out_dir) / "telemetry.csv"),
                          SummarySink(Path(out_dir) / "summary.json")] if out_dir else [])
    links = [s for s in sinks or () if hasattr(s, "bind_commands")]
    log = None
    if links or commands is not None:
        # The log replayed is read before this flight's own is opened: it may be the same file.
        setup.commander = (Replay(setup.scenario, setup.reference, commands)
                           if commands is not None else Commander(setup.scenario, setup.reference))
        if out_dir:
            setup.commander.log = log = CommandLog(Path(out_dir) / "commands.csv")
        for link in links:
            link.bind_commands(setup.commander)
    summary: dict = {}

    def summarise(result: Result) -> dict:
        summary.update(flight_summary(setup, result))
        return summary

    fan = SinkSet(files + list(sinks or []))
    try:
        run(setup.plant, setup.policy, setup.reference, setup.recorder, steps=setup.steps,
            sinks=fan, meta=setup.meta, monitor=setup.monitor, every=setup.every,
            summarise=summarise, commands=setup.commander)
    finally:
        fan.finish()
        if log is not None:
            log.close()
    return summary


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
        "gain_update_hz": c.gain_update_hz, "completed": result.completed,
        "failure": failure_text(result, dt),
        **setup.monitor.summary(), **s.maneuver.metrics(setup),
        "riccati_failures": float(setup.policy.failures),
        "wall_time_s": wall, "realtime_factor": flown_s / wall if wall > 0 else None,
        "weights": asdict(setup.weights), "events": setup.monitor.emitted,
        "limits": setup.meta["limits"], "params": setup.meta["params"],
        **({"commands": {"applied": len(setup.commander.applied), **setup.commander.stats}}
           if setup.commander is not None else {}),
    }
