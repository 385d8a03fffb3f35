"""What the examples' claims read from their runs and how the report prints it: numbers, spans,
the extent of a figure's curves, and whether they would get the thesis's axes.

Shared by the chapter modules' claims (:mod:`flightfaux.apps.claims`), so that every row
prints its numbers alike.
"""

from __future__ import annotations

import numpy as np

from flightfaux.apps.claims import claim
from flightfaux.sim.trajectory import Trajectory


def number(value) -> str:
    """A summary number in a report row: three significant digits, or what the run wrote."""
    return f"{value:.3g}" if isinstance(value, (int, float)) and not isinstance(value, bool) else str(value)


def span(r) -> str:
    """[min, max] as the claims print it."""
    return f"[{number(r[0])}, {number(r[1])}]"


def fills_axis(lo: float, hi: float, axis: tuple[float, float], tick: float) -> bool:
    """True if data spanning [lo, hi] would get the thesis's axis from Matlab's default limits.

    Those limits are the ticks just outside the data, so the data's minimum lies in
    the lowest tick interval [axis[0], axis[0] + tick) and its maximum in the
    highest, (axis[1] - tick, axis[1]].
    """
    a, b = axis
    return bool(a <= lo < a + tick and b - tick < hi <= b)


def finite_range(*curves) -> list[float]:
    """[min, max] over the finite values of the curves (an exact zero gap plots nothing)."""
    values = np.concatenate([np.ravel(c) for c in curves])
    values = values[np.isfinite(values)]
    return [float(values.min()), float(values.max())]


def panel_ranges(tr: Trajectory, span_s: float | None = None) -> dict:
    """[min, max] of each state and each input over the first ``span_s`` of the run (all of
    it by default): what a figure's state and input panels draw."""
    n = tr.steps if span_s is None else min(tr.steps, round(span_s / tr.dt))
    return {"x_ranges": [finite_range(x) for x in tr.x[:n + 1].T],
            "u_ranges": [finite_range(u) for u in tr.u[:n].T]}


def panel_fits(s: dict, panels: dict, names) -> dict[str, tuple[list[float], bool]]:
    """Per figure panel: the joint [min, max] of the curves ``names`` draw on it, and whether
    it gets the thesis's axis (:func:`fills_axis`).

    ``panels`` maps a panel's label to (key, index, axis, tick): key "x_ranges" or "u_ranges"
    of the variants' summaries, index the state or input.
    """
    out = {}
    for label, (key, i, axis, tick) in panels.items():
        lo = min(s["variants"][k][key][i][0] for k in names)
        hi = max(s["variants"][k][key][i][1] for k in names)
        out[label] = ([lo, hi], fills_axis(lo, hi, axis, tick))
    return out


def scale_claim(id: str, where: str, panels: dict, names, test: str, why: str = ""):
    """A claim on a figure's state and input axes: each panel's axis (from ``panels``, as in
    :func:`panel_fits`) against the peaks of the curves ``names``; a ``why`` makes it differ."""
    def axes(p):
        return ", ".join(f"{label} [{a:g}, {b:g}]" for label, (_, _, (a, b), _) in p.items())

    def finds(s):
        def curve(k, key, i):
            return f"{k} {span(s['variants'][k][key][i])}"
        return "; ".join(
            f"{label} {span(r)} {'fills it' if ok else 'does not'} ("
            + ", ".join(curve(k, *panels[label][:2]) for k in names) + ")"
            for label, (r, ok) in panel_fits(s, panels, names).items())

    claim(id, id[:3], where, "the curves fill the axes " + axes(panels)
          + " (data extremes in the outer tick intervals)", finds, test=test,
          **(dict(verdict="differs", why=why) if why else {}))
