"""A thesis example's runs in a Rerun recording, laid out like the thesis's figures.

Each run (a variant: columns as :mod:`~flightfaux.telemetry.trajectory_runs` lays them
out) goes under ``variants/<run>``: ``x/<state>`` and ``u/<input>`` (one entity each),
``z`` (every component of the tracking error), ``ln_abs_z`` (ln|z|, natural log, the
thesis's log-error plots; NaN where z is exactly 0) and ``norm/<name>`` (the Riccati
solution's and gain's norms the policy reported, ``P_norm``, ``K_norm``, ...).  A discrete
run is on the ``step`` sequence timeline, a continuous one on ``sim_time``.  The runs of
one state, input, error or norm share its panel (:func:`rerun_blueprint.blueprint_for`).
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from flightfaux.telemetry import trajectory_runs
from flightfaux.telemetry.rerun_flight import PALETTE, TIMELINE, duration


def part(name: str) -> str:
    return rr.escape_entity_path_part(str(name))


class ExampleRun:
    """One model run under variants/<run>, sent whole at close, in the colour of the
    ``number``-th run.  ``plots``: (panel title, entity, column indices, series names,
    colours, transform) of each of its entities."""

    def __init__(self, meta: dict, number: int):
        self.name, self.discrete, self.number = str(meta["run"]), bool(meta.get("discrete")), number
        self.base = f"variants/{part(self.name)}"
        groups: dict[str, list[tuple[int, str]]] = {}
        for i, column in enumerate(meta["columns"]):
            group, name = trajectory_runs.split(column)
            groups.setdefault(group, []).append((i, name))
        self.plots = tuple(self._plots(groups))
        self._t, self._rows = [], []

    def _plots(self, groups):
        rgb = PALETTE[self.number % len(PALETTE)]
        for group in ("x", "u"):
            for i, name in groups.get(group, []):
                yield f"{group}: {name}", f"{self.base}/{group}/{part(name)}", [i], [self.name], [rgb], None
        z = groups.get("z", [])
        if z:
            names = [self.name] if len(z) == 1 else [f"{self.name} {name}" for _, name in z]
            colors = [PALETTE[(self.number + j) % len(PALETTE)] for j in range(len(z))]
            cols = [i for i, _ in z]
            yield "z", f"{self.base}/z", cols, names, colors, None
            yield "ln|z|", f"{self.base}/ln_abs_z", cols, names, colors, _ln_abs
        for i, name in groups.get("norm", []):
            yield f"||{name.removesuffix('_norm')}||", f"{self.base}/norm/{part(name)}", [i], [self.name], [rgb], None

    def start(self, rec) -> None:
        self._rec = rec
        for _, entity, _, names, colors, _ in self.plots:
            rec.log(entity, rr.SeriesLines(names=names, colors=colors), static=True)

    def samples(self, t_s, rows) -> None:
        t_s = np.asarray(t_s).reshape(-1)
        self._t.append(t_s)
        self._rows.append(np.asarray(rows, dtype=float).reshape(t_s.size, -1))

    def _time(self, t):
        if self.discrete:
            return rr.TimeColumn("step", sequence=np.asarray(t).astype(np.int64))
        return rr.TimeColumn(TIMELINE, duration=duration(t))

    def event(self, t_s: float, text: str, level) -> None:
        if self.discrete:
            self._rec.set_time("step", sequence=int(t_s))
        else:
            self._rec.set_time(TIMELINE, duration=duration(t_s))
        self._rec.log(f"{self.base}/events", rr.TextLog(text, level=level))

    def close(self, summary: dict) -> None:
        if not self._t:
            return
        t, rows = np.concatenate(self._t), np.concatenate(self._rows)
        for _, entity, cols, _, _, transform in self.plots:
            values = rows[:, cols]
            kept = ~np.all(np.isnan(values), axis=1)  # the final state has no input (nor z, nor norms)
            if transform is not None:
                values = transform(values)
            self._rec.send_columns(entity, indexes=[self._time(t[kept])],
                                   columns=rr.Scalars.columns(scalars=values[kept]))


def _ln_abs(z: np.ndarray) -> np.ndarray:
    """ln|z|; NaN where z is 0 (a gap in the line, where the log has no value)."""
    a = np.abs(z)
    return np.log(np.where(a > 0, a, np.nan))
