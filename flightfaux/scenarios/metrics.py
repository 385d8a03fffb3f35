"""What a flight's summary says, measured over every control step from the settle time on,
and the events the sinks see (the maneuver's moments, saturation episodes, the failure).

The monitor reads the rows the loop records at the control rate, block by block, by
column name, so it works on whatever layout the rows have that holds these columns.
"""

from __future__ import annotations

import math

import numpy as np

SATURATION_GAP_S = 1.0  # one "control saturated" event per episode, not per step
# The inputs as the rows hold them, in the order of the limits [da de dr thrust_n].  Thrust is
# JSBSim's, read at the step: the input applied one step before (the engine has no dynamics).
INPUTS = ("aileron_rad", "elevator_rad", "rudder_rad", "thrust_n")
# An input within this fraction of its limit's size is at it: the surfaces are clipped to the
# limit exactly, and thrust comes back through JSBSim's lbf with rounding near 1e-15.
AT_LIMIT = 1e-9
NEEDS = ("h_m", "h_cmd_m", "beta_rad", "phi_rad", "phi_cmd_rad", "north_m", "east_m",
         "wind_north_mps", "wind_east_mps", "saturated", *INPUTS)


class FlightMonitor:
    """Errors over every control step after ``settle_s``; events by block (:func:`sim.loop.run`).

    ``events``: the maneuver's (step, text).  ``failure_text(result)`` words a failure.
    ``limits``: (lo, hi) of [da de dr thrust_n], to count the steps each input spends at each.
    ``keep``: columns kept whole, every control step from the start (:meth:`column`), for a
    maneuver's own metrics.  ``watch``: (columns, fn), fn(k0, *values) -> events the columns'
    values show (a mission's leg and plan changes).
    """

    def __init__(self, columns, dt_s: float, settle_s: float, events=(), failure_text=None,
                 keep=(), watch=None, limits=None):
        watched = tuple(watch[0]) if watch else ()
        missing = [c for c in (*NEEDS, *keep, *watched) if c not in columns]
        if missing:
            raise ValueError(f"FlightMonitor: the rows lack {', '.join(missing)}")
        self.col = {name: columns.index(name) for name in (*NEEDS, *keep, *watched)}
        self.watch = watch
        self.keep = tuple(keep)
        self._whole: dict[str, list[np.ndarray]] = {name: [] for name in keep}
        self.dt_s, self.settle_s = dt_s, settle_s
        self.events = sorted(events)
        self.failure_text = failure_text
        self.steps = self.saturated = 0  # steps from the settle time on, and saturated ones
        self.limits = None if limits is None else np.array(limits, dtype=float)
        self.at_limit = np.zeros((2, len(INPUTS)), dtype=np.int64)  # steps at lo, at hi
        self.flown = 0  # every step flown
        self._drift = np.zeros(2)  # the wind integrated so far: north, east
        self._last_saturated_s = -math.inf
        self._kept: dict[str, list[np.ndarray]] = {k: [] for k in ("h", "beta", "bank", "n", "e")}
        self.emitted: list[dict] = []  # every event handed to the sinks, for the summary

    def block(self, k0: int, rows: np.ndarray) -> list[tuple[float, str, str]]:
        c, dt = self.col, self.dt_s
        k = np.arange(k0, k0 + len(rows))
        t = k * dt
        sat = rows[:, c["saturated"]] != 0.0
        late = t >= self.settle_s
        self.steps += int(late.sum())  # the steps measured: from the settle time on
        self.saturated += int(sat[late].sum())
        self.flown += len(rows)
        if self.limits is not None:  # every step flown: a flight that ends early has its record
            u = rows[:, [c[name] for name in INPUTS]]
            tol = AT_LIMIT * (self.limits[1] - self.limits[0])
            self.at_limit[0] += (u <= self.limits[0] + tol).sum(axis=0)
            self.at_limit[1] += (u >= self.limits[1] - tol).sum(axis=0)
        for name in self.keep:
            self._whole[name].append(rows[:, c[name]].copy())
        # The wind integrated step by step (a running sum from the last block's), so that the
        # air-relative track is the ground track less the drift.
        drift = [np.cumsum(np.concatenate([[carry], rows[:, c[w]] * dt]))[1:]
                 for carry, w in zip(self._drift, ("wind_north_mps", "wind_east_mps"))]
        self._drift = np.array([drift[0][-1], drift[1][-1]])
        if late.any():
            r = rows[late]
            self._kept["h"].append(r[:, c["h_m"]] - r[:, c["h_cmd_m"]])
            self._kept["beta"].append(r[:, c["beta_rad"]])
            self._kept["bank"].append(r[:, c["phi_rad"]] - r[:, c["phi_cmd_rad"]])
            self._kept["n"].append(r[:, c["north_m"]] - drift[0][late])
            self._kept["e"].append(r[:, c["east_m"]] - drift[1][late])
        out = [(step * dt, text, "info") for step, text in self.events
               if k0 <= step < k0 + len(rows)]
        if self.watch is not None:
            out += self.watch[1](k0, *(rows[:, c[name]] for name in self.watch[0]))
        for ts in t[sat]:
            if ts - self._last_saturated_s > SATURATION_GAP_S:
                out.append((float(ts), "control saturated", "warning"))
            self._last_saturated_s = ts
        return self.emit(sorted(out, key=lambda e: e[0]))

    def end(self, result) -> list[tuple[float, str, str]]:
        if result.completed or self.failure_text is None:
            return []
        return self.emit([(result.stopped_at * self.dt_s,
                            f"failure: {self.failure_text(result)}", "error")])

    def emit(self, events):
        """Keep ``events`` (t_s, text, level) for the summary and return them for the sinks."""
        self.emitted += [{"t_s": t, "text": text, "level": level} for t, text, level in events]
        return events

    def kept(self, name: str) -> np.ndarray:
        parts = self._kept[name]
        return np.concatenate(parts) if parts else np.zeros(0)

    def column(self, name: str) -> np.ndarray:
        """A kept column, every control step flown."""
        parts = self._whole[name]
        return np.concatenate(parts) if parts else np.zeros(0)

    def air_track(self) -> tuple[np.ndarray, np.ndarray]:
        """North and east of the air-relative track after the settle time."""
        return self.kept("n"), self.kept("e")

    def summary(self) -> dict:
        def stat(name, fn):
            a = self.kept(name)
            return float(fn(a)) if a.size else None

        return {
            "altitude_error_max_m": stat("h", lambda a: np.max(np.abs(a))),
            "altitude_error_rms_m": stat("h", lambda a: np.sqrt(np.mean(a ** 2))),
            "sideslip_max_deg": stat("beta", lambda a: np.degrees(np.max(np.abs(a)))),
            "bank_error_rms_deg": stat("bank", lambda a: np.degrees(np.sqrt(np.mean(a ** 2)))),
            # of the steps from the settle time on, as the errors; None when there are none
            "saturation_fraction": self.saturated / self.steps if self.steps else None,
            # per input, the percentage of every step flown at its lower and its upper limit
            **({"saturation_percent": {
                name: {"at_min": 100.0 * lo / self.flown, "at_max": 100.0 * hi / self.flown}
                for name, lo, hi in zip(INPUTS, *self.at_limit.tolist())}}
               if self.limits is not None and self.flown else {}),
        }
