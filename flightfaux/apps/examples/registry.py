"""The thesis's examples: a registry, the summary each one writes, and the runner.

An example is a function decorated with :func:`example` that takes no
arguments and returns an :class:`ExampleOutput`.  The runner writes its
figures as PNG and its summary as ``summary.json``, and hands each variant's run
to the sinks asked for (:mod:`flightfaux.telemetry.trajectory_runs`), such as the
Rerun sink of :mod:`flightfaux.telemetry.registry`.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flightfaux.sim.sink import Sink, SinkSet
from flightfaux.sim.trajectory import Trajectory
from flightfaux.telemetry import registry, trajectory_runs


class NothingToRecord(ValueError):
    """Sinks were asked for, but the example has no runs to give them (e.g. a table)."""


@dataclass
class ExampleOutput:
    """What an example produced: its summary (``variants`` etc.), figures and runs."""

    variants: dict[str, dict]
    figures: dict = field(default_factory=dict)
    trajectories: dict[str, Trajectory] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    extra: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Example:
    id: str
    title: str
    run: Callable[[], ExampleOutput]


EXAMPLES: dict[str, Example] = {}


def example(id: str, title: str):
    """Register ``fn`` as the thesis's Example ``id`` (e.g. "5.2")."""
    def register(fn):
        if id in EXAMPLES:
            raise ValueError(f"example {id} registered twice")
        EXAMPLES[id] = Example(id, title, fn)
        return fn
    return register


def variant(traj: Trajectory, R1, *, converged: bool, final_error: float, Pf=None,
            **extra) -> dict:
    """One entry of ``summary["variants"]``: converged, final_error, Js and Jc of (2.94)-(2.95)."""
    return {"converged": bool(converged and traj.completed), "final_error": float(final_error),
            "Js": traj.state_cost(R1, Pf), "Jc": traj.control_cost(),
            "failure": traj.failure, **extra}


def regulation_variant(traj: Trajectory, R1, tol: float, Pf=None, **extra) -> dict:
    """A variant judged in the regulation sense: the state goes to zero (||x_final|| < tol)."""
    err = traj.final_state_norm() if traj.completed else float("inf")
    return variant(traj, R1, converged=err < tol, final_error=err, Pf=Pf, **extra)


def tracking_variant(traj: Trajectory, R1, tol: float, fraction: float = 0.1, **extra) -> dict:
    """A variant judged in the command-following sense: max |z| over the last part < tol."""
    err = traj.final_error(fraction) if traj.completed and traj.z is not None else float("inf")
    return variant(traj, R1, converged=err < tol, final_error=err, **extra)


def _load_all() -> None:
    # Importing the chapter modules registers their examples.
    import importlib
    import pkgutil

    import flightfaux.apps.examples as pkg

    for info in pkgutil.iter_modules(pkg.__path__):
        if info.name.startswith("ch"):
            importlib.import_module(f"{pkg.__name__}.{info.name}")


def available() -> dict[str, Example]:
    _load_all()
    return dict(sorted(EXAMPLES.items(), key=lambda kv: tuple(int(p) for p in kv[0].split("."))))


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None if np.isnan(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    return value


def run_example(id: str, out_dir: Path | str, rerun: str | None = None, *,
                sinks: list[Sink] | None = None) -> dict:
    """Run Example ``id``, write its PNG figures and summary.json into ``out_dir``; return the summary.

    ``rerun`` (a .rrd path, "spawn" or a viewer URL) also records every variant's run;
    ``sinks`` are handed every variant's run as well.  A bad ``rerun`` target, or sinks
    for an example that makes no runs, is a ValueError.
    """
    examples = available()
    if id not in examples:
        raise KeyError(id)
    ex = examples[id]
    out = Path(out_dir)
    sinks = [*(sinks or []), *registry.build("example", {"rerun": rerun},
                                             registry.Context("example", out)).values()]
    out.mkdir(parents=True, exist_ok=True)
    result = ex.run()
    import matplotlib.pyplot as plt

    figure_files = []
    for name, fig in result.figures.items():
        fname = re.sub(r"[^A-Za-z0-9_.-]+", "_", name) + ".png"
        fig.savefig(out / fname, dpi=110)
        plt.close(fig)
        figure_files.append(fname)
    summary = {"example": ex.id, "title": ex.title, "variants": result.variants,
               "notes": result.notes, "figures": figure_files, **result.extra}
    (out / "summary.json").write_text(json.dumps(_jsonable(summary), indent=2) + "\n")
    if sinks:
        fan = SinkSet(sinks)
        try:
            if not result.trajectories:
                raise NothingToRecord(f"example {ex.id} produced no trajectories to record")
            trajectory_runs.send(fan, result.trajectories, result.variants, recording=f"example {ex.id}")
        finally:
            fan.finish()
    return summary
