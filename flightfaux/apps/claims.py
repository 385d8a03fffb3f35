"""The thesis's claims, one record each, and the reproduction report built from their runs.

A claim is one thing the thesis asserts (an example's figure, a sentence, a Chapter 7
comparison).  Each names the run that measures it (``source``: an example id such as
"5.2", or a run registered with :func:`source` such as "7"), a function ``finds`` that
reads that run's summary and says what flightfaux measures, in numbers, a verdict, and
the test that asserts it.  A test asserts the thesis's claim unless the verdict is
``differs`` or ``inconsistent``, whose ``why`` gives the derivation or computation (or
the place in docs that has it) proving the claim cannot hold as printed.

``flightfaux reproduce`` runs every source and writes ``docs/reproduction.md`` from
these records (:func:`report`), so the report says what the runs found, not what was
typed into it.

What "converged" means, one meaning per kind of claim (and the constants that hold it):

- a Riccati solution converges when ||P(t) - P|| / ||P|| < :data:`RICCATI_GAP` at the
  time the claim is about (``P`` the ARE solution);
- a regulator converges when the state's norm at the end of the run is below
  :data:`REGULATION_FRACTION` of its initial norm;
- a tracker converges when max |z| over the last :data:`TRACKING_WINDOW` of the run is
  below :data:`TRACKING_FRACTION` of the command's amplitude.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

VERDICTS = ("reproduced", "differs", "inconsistent")  # "inconsistent": the thesis contradicts itself
VERDICT_TEXT = {"reproduced": "reproduced", "differs": "differs because",
                "inconsistent": "thesis inconsistent because"}

RICCATI_GAP = 1e-3
REGULATION_FRACTION = 0.01
TRACKING_FRACTION = 0.01
TRACKING_WINDOW = 0.1


@dataclass(frozen=True)
class Claim:
    """One claim of the thesis, what measures it and what the test asserts.

    ``id`` is unique ("5.2a"); ``where`` the figure, table, equation or page ("Fig. 5.3",
    "p. 112"); ``thesis`` what it says, in the project's words; ``finds(summary) -> str``
    what the run measured; ``test`` a pytest node id ("tests/examples/test_ch5.py::test_x").
    """

    id: str
    source: str
    where: str
    thesis: str
    finds: Callable[[dict], str]
    verdict: str
    test: str
    why: str = ""


CLAIMS: dict[str, Claim] = {}
SOURCES: dict[str, Callable[[Path], dict]] = {}  # runs other than the examples: name -> run(out_dir)
SOURCE_MODULES = ("flightfaux.apps.thesis_flights",)  # where the runs other than the examples live


def claim(id: str, source: str, where: str, thesis: str, finds: Callable[[dict], str], *,
          verdict: str = "reproduced", test: str, why: str = "") -> Claim:
    """Register one claim; a bad verdict, a repeated id, or a reason missing where a
    verdict needs one is a ValueError (at import: the report cannot be built wrong)."""
    if id in CLAIMS:
        raise ValueError(f"claim {id} registered twice")
    if verdict not in VERDICTS:
        raise ValueError(f"claim {id}: verdict {verdict!r} is not one of {', '.join(VERDICTS)}")
    if (verdict != "reproduced") != bool(why):
        raise ValueError(f"claim {id}: a 'why' is needed exactly when the verdict is not 'reproduced'")
    if not re.fullmatch(r"tests/[\w/]+\.py::\w+(\[.*\])?", test):
        raise ValueError(f"claim {id}: test {test!r} is not a node id like tests/x/test_y.py::test_z")
    CLAIMS[id] = c = Claim(id, source, where, thesis, finds, verdict, test, why)
    return c


def source(name: str):
    """Register ``fn(out_dir) -> summary`` as the run that claims with ``source=name`` read;
    like an example, it writes its summary to ``out_dir/summary.json`` as well."""
    def register(fn):
        if name in SOURCES:
            raise ValueError(f"source {name} registered twice")
        SOURCES[name] = fn
        return fn
    return register


def load_all() -> dict[str, Claim]:
    """Every claim: importing the examples and the modules of SOURCE_MODULES registers theirs."""
    import importlib

    from flightfaux.apps.examples import registry

    for module in SOURCE_MODULES:  # by name: they import this module, which must not import them
        importlib.import_module(module)

    registry.available()
    return dict(CLAIMS)


def order(source_name: str) -> tuple:
    """Sort key of a source: thesis order ("2.6" before "2.10", "7" after "6.11")."""
    return tuple(int(p) if p.isdigit() else 0 for p in source_name.split("."))


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def report(summaries: dict[str, dict], header: str = "") -> str:
    """The reproduction report: one table per source, one row per claim, in thesis order."""
    claims = load_all()
    lines = ["# The thesis reproduced, claim by claim", "", header.strip(), ""] if header else \
        ["# The thesis reproduced, claim by claim", ""]
    counts = {v: sum(c.verdict == v for c in claims.values()) for v in VERDICTS}
    lines += [f"{len(claims)} claims: " + ", ".join(f"{n} {v}" for v, n in counts.items()), ""]
    for name in sorted({c.source for c in claims.values()}, key=order):
        title = summaries.get(name, {}).get("title", "")
        lines += [f"## {name}: {title}" if title else f"## {name}", "",
                  "| claim | where | the thesis | flightfaux finds | verdict | test |",
                  "|---|---|---|---|---|---|"]
        for c in (c for c in claims.values() if c.source == name):
            try:
                found = c.finds(summaries[name])
            except Exception as exc:  # noqa: BLE001 - a row says what broke, the report goes on
                found = f"not measured ({type(exc).__name__}: {exc})"
            verdict = VERDICT_TEXT[c.verdict] + (f" {c.why}" if c.why else "")
            lines.append("| " + " | ".join(_cell(s) for s in (
                c.id, c.where, c.thesis, found, verdict, f"`{c.test}`")) + " |")
        lines.append("")
    return "\n".join(lines)


def run_sources(out_dir: Path, names: list[str] | None = None, *, reuse: bool = False,
                progress: Callable[[str], None] = lambda line: None) -> dict[str, dict]:
    """Run every source (every example and the registered runs), each into out_dir/NAME;
    with ``reuse``, a source whose out_dir/NAME/summary.json exists is read, not run again."""
    import json

    from flightfaux.apps.examples import registry

    claims = load_all()
    wanted = sorted({c.source for c in claims.values()} if names is None else set(names), key=order)
    summaries = {}
    for name in wanted:
        where = Path(out_dir) / name
        if reuse and (where / "summary.json").is_file():
            summaries[name] = json.loads((where / "summary.json").read_text())
            progress(f"{name}: read {where / 'summary.json'}")
            continue
        progress(f"{name}: running into {where}")
        if name in SOURCES:
            summaries[name] = SOURCES[name](where)
        else:
            summaries[name] = registry.run_example(name, where)
    return summaries
