"""A model run (a :class:`~flightfaux.sim.trajectory.Trajectory`) handed to sinks as a run,
so a thesis example's variants reach the same sinks as a flight.

The run's meta: ``kind`` "trajectory", ``run`` (the variant's name), ``columns``,
``discrete`` (time is then the step index k) and whatever the caller adds (such as
``recording``, the name a Rerun recording takes).  Columns are ``x/<state>``,
``u/<input>``, for a run that followed a command ``z/z1 ...``, and ``norm/<name>``, the
norms the policy reported at each step (``P_norm``, ``K_norm``, ...: its diagnostics
whose names end in ``_norm``).  There is one row per sample of x; x has one row more
than u, z and the norms (the state after the last input), so that last row's are NaN.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from flightfaux.sim.sink import SinkSet
from flightfaux.sim.trajectory import Trajectory

KIND = "trajectory"
GROUPS = ("x", "u", "z", "norm")


def columns(traj: Trajectory) -> tuple[str, ...]:
    z = () if traj.z is None else tuple(f"z/z{j + 1}" for j in range(_z(traj).shape[1]))
    return (*(f"x/{n}" for n in traj.state_names), *(f"u/{n}" for n in traj.input_names), *z,
            *(f"norm/{n}" for n in _norms(traj)))


def split(column: str) -> tuple[str, str]:
    """("x", "q_m") of "x/q_m": the group and the name within it (which may hold "/")."""
    group, _, name = column.partition("/")
    if group not in GROUPS or not name:
        raise ValueError(f"trajectory column {column!r}: expected x/<state>, u/<input>, z/<name> or norm/<name>")
    return group, name


def rows(traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """(time, rows): t in seconds, or the step index k for a discrete run."""
    n = traj.x.shape[0]
    blocks = [traj.x, traj.u] + ([] if traj.z is None else [_z(traj)]) + [
        np.asarray(v, dtype=float).reshape(-1, 1)[:n] for v in _norms(traj).values()]
    padded = [np.vstack([b, np.full((n - b.shape[0], b.shape[1]), np.nan)]) for b in blocks]
    t = np.arange(n) if traj.discrete else np.asarray(traj.t, dtype=float)[:n]
    return t, np.hstack(padded)


def send(sinks: SinkSet, runs: Mapping[str, Trajectory], summaries: Mapping[str, dict] | None = None,
         **meta) -> None:
    """Hand each run to ``sinks`` (open, samples, close with its summary); ``meta`` goes to every open."""
    for name, traj in runs.items():
        sinks.open({**meta, "kind": KIND, "run": name, "columns": columns(traj), "discrete": traj.discrete})
        sinks.samples(*rows(traj))
        sinks.close((summaries or {}).get(name, {}))


def _norms(traj: Trajectory) -> dict[str, np.ndarray]:
    """The diagnostics that are norms, one value per step (a batch's runs report none)."""
    return {name: v for name, v in traj.diagnostics.items()
            if name.endswith("_norm") and np.ndim(v) == 1 and len(v)}


def _z(traj: Trajectory) -> np.ndarray:
    return np.asarray(traj.z, dtype=float).reshape(traj.z.shape[0], -1)
