"""Command line: ``flightfaux example``, ``fly``, ``replay``, ``compare``, ``sweep``, ``reproduce``.

Thin on purpose: every command is one call of the library.  Bad input is one
line on stderr and exit code 2; no traceback.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from flightfaux.sim.signals import Stopped

EXIT_USAGE = 2


class UsageError(Exception):
    """Bad input from the user: reported as one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, not usage + message
        raise UsageError(f"{self.prog}: {message}")


def _example(args) -> int:
    from flightfaux.apps.examples.registry import NothingToRecord, available, run_example

    examples = available()
    if args.list or args.id is None:
        if args.id is None and not args.list:
            raise UsageError("flightfaux example: give an example ID or --list")
        width = max((len(i) for i in examples), default=0)
        for ex in examples.values():
            print(f"{ex.id:<{width}}  {ex.title}")
        return 0
    if args.id not in examples:
        raise UsageError(f"flightfaux example: unknown example {args.id!r}; "
                         f"known: {', '.join(examples)}")
    out = _run_folder("example", Path(args.out or f"out/example-{args.id}"))
    sinks = _sinks(args, out)
    try:
        summary = run_example(args.id, out, sinks=list(sinks.values()))
    except NothingToRecord as exc:
        raise UsageError(f"flightfaux example: {exc}") from None
    for name, v in summary["variants"].items():
        status = "converged" if v["converged"] else "did not converge"
        print(f"  {name:<16} {status:<17} final error {v['final_error']:.3g}  "
              f"Js {v['Js']:.4g}  Jc {v['Jc']:.4g}")
    for note in summary.get("notes", []):
        print(f"  note: {note}")
    print(f"wrote {out}/summary.json and {len(summary['figures'])} figures")
    return 0


def _run_folder(command: str, out: Path) -> Path:
    """``out``, made if need be, once it is known to be a folder that can be written: a file
    there, or a place where nothing can be written, is a usage error before anything runs."""
    if out.exists() and not out.is_dir():
        raise UsageError(f"flightfaux {command}: --out {out} is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        raise UsageError(f"flightfaux {command}: cannot write to --out {out} "
                         f"({exc.strerror or exc})") from None
    return out


def _fly(args) -> int:
    from flightfaux import scenarios

    try:
        scenario = scenarios.load(args.scenario).with_overrides(
            controller=args.controller, atmosphere=args.atmosphere, duration_s=args.duration,
            seed=args.seed, weights=args.weights, control_hz=args.control_hz)
    except scenarios.ScenarioError as exc:
        raise UsageError(f"flightfaux fly: {exc}") from None
    if args.seed is not None and scenario.atmosphere.kind != "turbulent":
        # Uniform air draws nothing (gusts are deterministic): a seed would change nothing.
        raise UsageError(f"flightfaux fly: --seed applies to turbulent air; {scenario.name} flies "
                         "uniform air (give --atmosphere turbulent too)")
    if args.commands is not None:
        from flightfaux.scenarios.commands import check_log

        try:
            check_log(args.commands, scenario)
        except ValueError as exc:
            raise UsageError(f"flightfaux fly: {exc}") from None
    from flightfaux.apps.flight import fly

    out = _run_folder("fly", Path(args.out or f"out/{Path(scenario.name).stem}-"
                                           f"{scenario.controller.kind}"))
    sinks = _sinks(args, out)
    print(f"flying {scenario.name}: {scenario.controller.kind.upper()} ({scenario.controller.weights} "
          f"weights, {scenario.control_hz:g} Hz), {scenario.atmosphere.kind} air, {scenario.flight.duration_s:g} s -> {out}", flush=True)
    from flightfaux.sim.sink import FileError

    try:  # the loop says when this flight's step must be compiled first
        summary = fly(scenario, out, sinks=list(sinks.values()), commands=args.commands)
    except FileError as exc:  # a full disk, say: one line, what each file kept
        print(f"flightfaux fly: {exc}", file=sys.stderr)
        return 1
    _print_summary(summary)
    return 0 if summary["completed"] else 1


def _replay(args) -> int:
    from flightfaux.apps.replay import replay
    from flightfaux.telemetry import registry

    sinks = _sinks(args, Path(args.run_dir))
    if not registry.outputs(sinks):
        raise UsageError(f"flightfaux replay: give {registry.output_usage('replay')}")
    try:
        n = replay(args.run_dir, sinks=sinks)
    except ValueError as exc:
        raise UsageError(f"flightfaux replay: {exc}") from None
    if n.stopped is not None:  # a signal: the sinks have the rows sent, and their end
        print(f"replay ended early ({n.stopped}): sent {n} of {n.total} telemetry rows from "
              f"{args.run_dir}")
        return 1
    print(f"replayed {n} telemetry rows from {args.run_dir}")
    return 0


def _compare(args) -> int:
    from flightfaux.apps.compare import compare

    out = Path(args.out)  # made once the runs are read: a bad folder given leaves nothing behind
    try:
        result = compare(args.run_dirs, out, rerun_target=args.rerun, aircraft_scale=args.rerun_aircraft_scale)
    except ValueError as exc:
        raise UsageError(f"flightfaux compare: {exc}") from None
    print(result["markdown"], end="")
    recorded = f" and {args.rerun}" if args.rerun else ""
    print(f"wrote {out}/compare.md, compare.csv, {len(result['figures'])} figures{recorded}")
    return 0


def _add_sink_options(p, command: str) -> None:
    """The options of every sink kind that ``command`` offers (flightfaux.telemetry.registry)."""
    from flightfaux.telemetry import registry

    for kind in registry.offered(command):
        for option in kind.options:
            p.add_argument(option.flag, **option.arguments(command))


def _sinks(args, out_dir: Path) -> dict:
    """The sinks the parsed options ask for, by kind; a bad URL, target or value is a usage error."""
    from flightfaux.telemetry import registry

    try:
        return registry.build(args.command, vars(args), registry.Context(args.command, out_dir))
    except ValueError as exc:
        raise UsageError(f"flightfaux {args.command}: {exc}") from None


def _sweep(args) -> int:
    from flightfaux.apps import sweeps

    try:
        return sweeps.command(args)
    except ValueError as exc:
        raise UsageError(f"flightfaux sweep: {exc}") from None


def _report_header(args) -> str:
    import datetime
    import platform

    import numpy

    return (f"Generated by `flightfaux reproduce{' --only ' + ' '.join(args.only) if args.only else ''}` "
            f"on {datetime.date.today().isoformat()} ({platform.machine()}, Python "
            f"{platform.python_version()}, numpy {numpy.__version__}) from the runs it made; run it "
            "again to check. Each row is one claim of the thesis: where it is made, what it says, "
            "what the run measured (numbers read from the run's summary.json), the verdict, and "
            "the test that asserts the claim as the row states it. *reproduced*: the run shows "
            "what the thesis says and the test asserts it; *differs because*: the run and an "
            "independent derivation or computation, given in the row, show the claim cannot hold "
            "as printed, and the test asserts that; *thesis inconsistent because*: two statements "
            "of the thesis cannot both hold. \"converged\" has one meaning per kind of claim "
            "(docs/examples.md); ln is the natural logarithm, the thesis's log.")


def _reproduce(args) -> int:
    from flightfaux.apps import claims

    known = {c.source for c in claims.load_all().values()}
    unknown = sorted(set(args.only or ()) - known)
    if unknown:
        raise UsageError(f"flightfaux reproduce: no claims for {', '.join(unknown)}; "
                         f"known: {', '.join(sorted(known, key=claims.order))}")
    out = _run_folder("reproduce", Path(args.out))
    summaries = claims.run_sources(out, args.only, reuse=args.reuse,
                                   progress=lambda line: print(f"  {line}", flush=True))
    text = claims.report(summaries, header=_report_header(args))
    if args.report != "-":
        Path(args.report).write_text(text)
        print(f"wrote {args.report} from the runs in {out}")
    else:
        print(text)
    return 0


def _print_summary(s: dict) -> None:
    def fmt(v, spec):
        return "n/a" if v is None else format(v, spec)

    state = "completed" if s["completed"] else f"ended early: {s['failure']}"
    radius = (f", turn radius {fmt(s['turn_radius_m'], '.1f')} m (command "
              f"{fmt(s['radius_cmd_m'], 'g')})" if "turn_radius_m" in s else "")
    if s["metrics_from_s"] is None:
        ends = "ends" if s["completed"] else "ended"
        print(f"  {state}; no metrics: the flight {ends} at {s['flown_s']:g} s, before the "
              f"settle time ({s['settle_s']:g} s) they are measured from")
    else:
        saturated = s["saturation_fraction"]
        print(f"  {state}; from t = {s['settle_s']:g} s: max |h - h_cmd| "
              f"{fmt(s['altitude_error_max_m'], '.2f')} m (rms "
              f"{fmt(s['altitude_error_rms_m'], '.2f')}), max |beta| "
              f"{fmt(s['sideslip_max_deg'], '.2f')} deg, bank error rms "
              f"{fmt(s['bank_error_rms_deg'], '.2f')} deg{radius}, saturated "
              f"{fmt(None if saturated is None else 100 * saturated, '.1f')} %")
    for i, leg in enumerate(s.get("legs", ()), 1):
        if leg["start_s"] is None:
            print(f"  leg {i} {leg['kind']}: not begun")
            continue
        reached = {True: ", reached", False: ", MISSED"}.get(leg.get("reached"), "")
        if leg["kind"] == "waypoint" and leg.get("reached") is None:
            reached = ", not reached by the end of the flight"
        print(f"  leg {i} {leg['kind']}: {fmt(leg['start_s'], '.1f')}-{fmt(leg['end_s'], '.1f')} s"
              f"{reached}; path error max {fmt(leg['path_error_m_max'], '.1f')} m (rms "
              f"{fmt(leg['path_error_m_rms'], '.1f')}) from {fmt(leg['captured_s'], '.1f')} s")
    print(f"  wall time {s['wall_time_s']:.1f} s ({fmt(s['realtime_factor'], '.1f')}x real time)")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="flightfaux", description=(
        "Faux-Riccati (SDRE and FPRE) control of nonlinear and time-varying systems: "
        "the thesis's examples, and a dual-loop autopilot flown in JSBSim."))
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    ex = sub.add_parser("example", help="run one of the thesis's examples (or --list them)",
                        description="Run a thesis example: writes PNG figures like the thesis's "
                                    "and summary.json (variants: converged, final_error, Js, Jc).")
    ex.add_argument("id", nargs="?", help="example number as in the thesis, e.g. 2.5 or 6.10")
    ex.add_argument("--list", action="store_true", help="list the examples and exit")
    ex.add_argument("--out", metavar="DIR", help="output folder (default out/example-ID)")
    _add_sink_options(ex, "example")
    ex.set_defaults(func=_example)

    fl = sub.add_parser("fly", help="fly a scenario in JSBSim with the dual-loop SDRE/FPRE autopilot",
                        description="Fly a scenario (a name in scenarios/ or a TOML file). Writes "
                                    "telemetry.csv, summary.json and figures like the thesis's "
                                    "Figs. 7.3-7.19 to --out. Exit code 0 when the flight "
                                    "completed, 1 when it ended early, 2 on bad input.")
    fl.add_argument("scenario", help="scenario name (e.g. coordinated-turn) or path to a .toml file")
    fl.add_argument("--controller", metavar="KIND", help="override [controller] kind: sdre, fpre or lqr")
    fl.add_argument("--atmosphere", choices=("uniform", "turbulent"),
                    help="override [atmosphere] kind")
    fl.add_argument("--duration", type=float, metavar="S", help="override [flight] duration_s")
    fl.add_argument("--seed", type=int, metavar="N", help="override [atmosphere] seed")
    fl.add_argument("--weights", metavar="SET",
                    help="override [controller] weights: flightfaux; thesis ((7.46)-(7.49) with the "
                         "rate weights of R2,out read as 1.5e3, which flies); or thesis-printed "
                         "(as printed: the dual loop is unstable and departs)")
    fl.add_argument("--control-hz", type=float, metavar="HZ",
                    help="override [controller] control_hz, the autopilot's and JSBSim's rate "
                         "(default: the weights' own, 120 Hz for flightfaux's, 6000 for the thesis's)")
    fl.add_argument("--commands", metavar="CSV",
                    help="replay a ground station's commands (a run's commands.csv) at the steps "
                         "they were flown: the same flight again, no ground station needed")
    fl.add_argument("--out", metavar="DIR", help="output folder (default out/SCENARIO-CONTROLLER)")
    _add_sink_options(fl, "fly")
    fl.set_defaults(func=_fly)

    rp = sub.add_parser("replay", help="stream a finished run to a ground station or re-create its "
                                       "Rerun recording",
                        description="Replay DIR/telemetry.csv (and the events in DIR/summary.json) "
                                    "through the same sinks as a live flight.")
    rp.add_argument("run_dir", metavar="DIR", help="a folder written by flightfaux fly")
    _add_sink_options(rp, "replay")
    rp.set_defaults(func=_replay)

    cp = sub.add_parser("compare", help="put two or more finished runs side by side: one Rerun recording, "
                                         "figures and a table of metrics",
                        description="Overlay run folders written by flightfaux fly: each run named by its "
                                    "controller and seed. Writes compare.md, compare.csv and compare_*.png "
                                    "to --out and prints the table; --rerun records them all in one recording.")
    cp.add_argument("run_dirs", metavar="RUN_DIR", nargs="+", help="folders written by flightfaux fly")
    cp.add_argument("--rerun", metavar="TARGET",
                    help="record the runs for Rerun: a .rrd path, 'spawn' or a viewer URL")
    cp.add_argument("--rerun-aircraft-scale", metavar="S", type=float, default=None,
                    help="draw the aircraft S times its size (default 20: visible on a 400 m turn)")
    cp.add_argument("--out", metavar="DIR", default="out/compare",
                    help="folder for the table and figures (default out/compare)")
    cp.set_defaults(func=_compare)

    from flightfaux.apps.sweeps import add_sweep_arguments

    sw = sub.add_parser("sweep", help="run one of the thesis's studies over a grid, on local "
                                      "processes or a Dask cluster",
                        description="Domain of attraction (6.10, 6.11), the RTAC amplitude/frequency "
                                    "map, Pareto curves, Monte Carlo flights over turbulence seeds. "
                                    "Writes DIR/sweep.csv (one row per point, appended as points "
                                    "finish; a rerun resumes), DIR/sweep.png and DIR/summary.json.")
    add_sweep_arguments(sw)
    sw.set_defaults(func=_sweep)

    rr = sub.add_parser("reproduce", help="run every example and flight the thesis's claims rest on "
                                          "and write the reproduction report",
                        description="Run the runs behind each of the thesis's claims (its examples "
                                    "and Chapter 7's flights) into --out, then write the report: one "
                                    "row per claim with what the thesis says, what the run measured, "
                                    "the verdict and the test that asserts it.")
    rr.add_argument("--out", metavar="DIR", default="out/reproduction",
                    help="folder for the runs (default out/reproduction)")
    rr.add_argument("--report", metavar="FILE", default="docs/reproduction.md",
                    help="where the report goes, - for standard output (default docs/reproduction.md)")
    rr.add_argument("--only", nargs="+", metavar="ID",
                    help="run only these sources (example ids such as 5.2, or 7 for Chapter 7); "
                         "the report then covers only them")
    rr.add_argument("--reuse", action="store_true",
                    help="read the summary.json a source already has in --out instead of running "
                         "it again (after an interrupted run, or to rebuild the report)")
    rr.set_defaults(func=_reproduce)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return EXIT_USAGE
        return args.func(args)
    except UsageError as exc:
        print(str(exc), file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("flightfaux: interrupted", file=sys.stderr)
        return 130
    except Stopped as exc:  # a second signal while a run wrote its files: they are whole
        print(f"flightfaux: {exc.reason}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
