"""Command line: ``flightfaux example ...`` (and later ``fly``, ``replay``, ``sweep``).

Thin on purpose: every command is one call of the library.  Bad input is one
line on stderr and exit code 2; no traceback.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

EXIT_USAGE = 2


class UsageError(Exception):
    """Bad input from the user: reported as one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, not usage + message
        raise UsageError(f"{self.prog}: {message}")


def _example(args) -> int:
    from flightfaux.examples.registry import available, run_example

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
    out = Path(args.out or f"out/example-{args.id}")
    summary = run_example(args.id, out)
    for name, v in summary["variants"].items():
        status = "converged" if v["converged"] else "did not converge"
        print(f"  {name:<16} {status:<17} final error {v['final_error']:.3g}  "
              f"Js {v['Js']:.4g}  Jc {v['Jc']:.4g}")
    for note in summary.get("notes", []):
        print(f"  note: {note}")
    print(f"wrote {out}/summary.json and {len(summary['figures'])} figures")
    return 0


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
    ex.set_defaults(func=_example)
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


if __name__ == "__main__":
    sys.exit(main())
