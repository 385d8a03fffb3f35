"""A flight's entities in a Rerun recording, on the ``sim_time`` (duration) timeline.

Paths below are a single flight's; a run of a comparison has the same ones under
``runs/<run>/``.

    world                       ViewCoordinates RIGHT_HAND_Z_DOWN: x north, y east, z down (NED)
    world/track                 LineStrips3D, the path flown so far (logged once per block)
    world/plan                  LineStrips3D, a mission's planned path (at close, from the summary)
    world/waypoints             Points3D, a mission's waypoints and orbit centres (likewise)
    world/aircraft              Transform3D per sample: (north, east, -h), attitude quaternion
    world/aircraft/model        Boxes3D in body axes (fuselage, wing of span 4.3 m, tails),
                                scaled by the sink's aircraft scale (static Transform3D)
    world/aircraft/model/axes   Arrows3D: the body axes x, y, z (static)
    world/aircraft/velocity     Arrows3D per sample: (u, v, w) in body axes, VELOCITY_ARROW_S
                                seconds of flight per unit of aircraft scale
    map/track, map/aircraft     GeoLineStrings of the track so far; GeoPoints, the position now
    map/start, map/plan,        GeoPoints of the start; the planned path (GeoLineStrings) and the
    map/waypoints               waypoints and orbit centres (GeoPoints) of a mission
    plots/<quantity>/{cmd,actual}  every tracked state's command and response (m, deg, m/s, deg/s)
    plots/...                   alpha_beta, surfaces (deg), thrust (N), wind (m/s), path_error (m)
    controller/P_norm/{inner,outer}, controller/K_norm/{inner,outer}, controller/riccati_failures
    controller/saturation/<input>  a lane per input: LANE_STEP * lane + 1 while at a limit
    events                      TextLog: the run's events, and those its telemetry shows
                                (:class:`TelemetryEvents`)

Samples are buffered and sent in bulk (``send_columns``) every FLUSH_EVERY_S of sim time
and at close, so a crash loses at most one block.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import rerun as rr

from flightfaux.geodesy import metres_per_degree
from flightfaux.models.tactical_uav.parameters import TacticalUAV

FLUSH_EVERY_S = 10.0
TIMELINE = "sim_time"
DEG = 180.0 / math.pi
POSE_COLUMNS = ("north_m", "east_m", "h_m", "phi_rad", "theta_rad", "psi_rad")  # what the 3D view needs
VELOCITY_ARROW_S = 0.1  # the velocity arrow's length: this many seconds of flight per unit of scale
AXIS_LENGTH_M = 2.5     # each body axis arrow, before scaling (about the half span)
LANE_STEP = 1.5         # saturation lanes: input j's 0/1 is drawn at LANE_STEP * j + (0 or 1)
AT_LIMIT = 1e-9         # relative: telemetry.csv keeps 12 digits, so a clipped input is within this

CMD_RGB, ACTUAL_RGB = (230, 120, 30), (30, 110, 220)
XYZ_RGB = ((220, 60, 60), (60, 170, 60), (60, 90, 220))
TEAL_RGB, PURPLE_RGB = (40, 170, 170), (170, 60, 170)
PLAN_RGB = (235, 225, 120)  # the planned path: light, on the viewer's dark background and on map tiles
PALETTE = (ACTUAL_RGB, CMD_RGB, *XYZ_RGB, TEAL_RGB, PURPLE_RGB)  # one colour per run, none grey (the viewer's own)


@dataclass(frozen=True)
class Series:
    """A scalar series: its entity (below the run's base), column, factor to the figures'
    unit, and its role: "cmd" or "actual" of a tracked state, else its colour."""

    entity: str
    column: str
    scale: float = 1.0
    role: str | tuple[int, int, int] = "actual"

    @property
    def label(self) -> str:
        return self.entity.rsplit("/", 1)[-1]


#: tracked states: (panel, column of the response, column of the command, factor, unit)
TRACKED = (("altitude", "h_m", "h_cmd_m", 1.0, "m"), ("airspeed", "airspeed_mps", "airspeed_cmd_mps", 1.0, "m/s"),
           ("phi", "phi_rad", "phi_cmd_rad", DEG, "deg"), ("theta", "theta_rad", "theta_cmd_rad", DEG, "deg"),
           ("psi", "psi_rad", "psi_cmd_rad", DEG, "deg"), ("course", "course_rad", "course_cmd_rad", DEG, "deg"),
           ("u", "u_mps", "u_cmd_mps", 1.0, "m/s"), ("v", "v_mps", "v_cmd_mps", 1.0, "m/s"),
           ("w", "w_mps", "w_cmd_mps", 1.0, "m/s"), ("p", "p_radps", "p_cmd_radps", DEG, "deg/s"),
           ("q", "q_radps", "q_cmd_radps", DEG, "deg/s"), ("r", "r_radps", "r_cmd_radps", DEG, "deg/s"))
#: the inputs, their telemetry columns and the limits' keys (as a flight's meta["limits"] has them)
INPUTS = (("aileron", "aileron_rad"), ("elevator", "elevator_rad"), ("rudder", "rudder_rad"), ("thrust", "thrust_n"))


def _triple(group: str, leaves, columns, scale: float = 1.0):
    return tuple(Series(f"{group}/{leaf}", col, scale, rgb) for leaf, col, rgb in zip(leaves, columns, XYZ_RGB))


SERIES = (
    *(s for panel, col, cmd, scale, _ in TRACKED
      for s in (Series(f"plots/{panel}/cmd", cmd, scale, "cmd"), Series(f"plots/{panel}/actual", col, scale))),
    Series("plots/alpha_beta/alpha", "alpha_rad", DEG, XYZ_RGB[0]),
    Series("plots/alpha_beta/beta", "beta_rad", DEG, XYZ_RGB[2]),
    *_triple("plots/surfaces", ("aileron", "elevator", "rudder"), ("aileron_rad", "elevator_rad", "rudder_rad"), DEG),
    Series("plots/thrust", "thrust_n"),
    *_triple("plots/wind", ("north", "east", "down"), ("wind_north_mps", "wind_east_mps", "wind_down_mps")),
    Series("plots/path_error", "path_error_m"),
    Series("controller/P_norm/inner", "P_in_norm", 1.0, XYZ_RGB[0]),
    Series("controller/P_norm/outer", "P_out_norm", 1.0, XYZ_RGB[2]),
    Series("controller/K_norm/inner", "K_in_norm", 1.0, XYZ_RGB[0]),
    Series("controller/K_norm/outer", "K_out_norm", 1.0, XYZ_RGB[2]),
    Series("controller/riccati_failures", "riccati_failures", 1.0, PURPLE_RGB),
)
SATURATION = "controller/saturation"


def quaternion_xyzw(phi, theta, psi) -> np.ndarray:
    """Unit quaternions (x, y, z, w; Rerun's order) of 3-2-1 Euler angles, body to NED; N x 4."""
    cf, sf = np.cos(np.asarray(phi) / 2), np.sin(np.asarray(phi) / 2)
    ct, st = np.cos(np.asarray(theta) / 2), np.sin(np.asarray(theta) / 2)
    cp, sp = np.cos(np.asarray(psi) / 2), np.sin(np.asarray(psi) / 2)
    return np.column_stack([sf * ct * cp - cf * st * sp, cf * st * cp + sf * ct * sp,
                            cf * ct * sp - sf * st * cp, cf * ct * cp + sf * st * sp])


def aircraft_shape(uav: TacticalUAV | None = None) -> rr.Boxes3D:
    """Fuselage, wing and tail as boxes in body axes (x forward, y right, z down), from Table 7.1."""
    uav = uav or TacticalUAV()
    L, b, c, d = uav.length_m, uav.span_m, uav.chord_m, uav.fuselage_width_m
    tail_x = -0.42 * L  # tail surfaces near the aft end; proportions of a typical tactical UAV
    centers = [(0, 0, 0), (0.05 * L, 0, -0.3 * d), (tail_x, 0, -0.3 * d), (tail_x, 0, -0.3 * d - 0.25 * b / 2)]
    half_sizes = [(L / 2, d / 2, d / 2), (c / 2, b / 2, 0.02), (0.8 * c / 2, 0.3 * b / 2, 0.015),
                  (0.8 * c / 2, 0.015, 0.25 * b / 2)]
    return rr.Boxes3D(centers=centers, half_sizes=half_sizes, colors=[(200, 200, 210), (90, 140, 220),
                                                                       (90, 140, 220), (220, 90, 60)],
                      fill_mode="solid")


def body_axes() -> rr.Arrows3D:
    return rr.Arrows3D(vectors=np.eye(3) * AXIS_LENGTH_M, colors=XYZ_RGB, labels=["x body", "y body", "z body"])


def planned(summary: dict):
    """(lines, points) of a mission's summary: each leg's planned path as north/east vertices,
    and the points a user looks for (waypoints, orbit and turn centres) as (north, east, label)."""
    from flightfaux.telemetry.flight_figures import path_points  # matplotlib is imported there

    lines, points = [], []
    for i, leg in enumerate(summary.get("legs") or (), 1):
        path = leg.get("path") if isinstance(leg, dict) else None
        if not path:
            continue
        north, east = path_points(path)
        lines.append(np.column_stack([north, east]))
        if "arc" in path:
            points.append((*path["arc"]["centre_m"], f"leg {i} centre"))
        elif leg.get("kind") == "waypoint":
            points.append((north[-1], east[-1], f"waypoint {i}"))
    return lines, points


class _Colours:
    """The colour of each role: a single flight's fixed ones, or one colour per run of a
    comparison (its command a lighter shade of it)."""

    def __init__(self, number: int | None):
        self.number = number

    def __call__(self, role) -> tuple[int, int, int]:
        if self.number is None:
            return {"cmd": CMD_RGB, "actual": ACTUAL_RGB}.get(role, role) if isinstance(role, str) else role
        rgb = np.array(PALETTE[self.number % len(PALETTE)])
        return tuple(int(v) for v in (rgb + (255 - rgb) * 0.55 if role == "cmd" else rgb))


class FlightRun:
    """A flight's entities (see the module docstring), sent in blocks of FLUSH_EVERY_S.

    ``base``: "" for a single flight, "runs/<run>/" in a comparison (``number`` then picks
    the run's colour and ``name`` heads its series); ``scale``: the aircraft model's scale;
    ``on_layout(final)``: called when the first sample has come (:attr:`start_pose` is known)
    and at close (``final``: :meth:`latlon_bounds` holds the whole track).
    """

    def __init__(self, columns, meta: dict, scale: float, base: str = "", number: int | None = None,
                 name: str | None = None, on_layout=None):
        index = {c: i for i, c in enumerate(columns)}
        for c in POSE_COLUMNS:
            if c not in index:
                raise ValueError(f"RerunSink: the telemetry has no {c!r} column; it needs {', '.join(POSE_COLUMNS)}")
        self.base, self.scale, self.name = base, float(scale), name
        self._index = index
        self._pose = [index[c] for c in POSE_COLUMNS]
        self._uvw = [index[c] for c in ("u_mps", "v_mps", "w_mps")] if {"u_mps", "v_mps", "w_mps"} <= set(index) else None
        self._latlon = [index["lat_deg"], index["lon_deg"]] if {"lat_deg", "lon_deg"} <= set(index) else None
        self._colour = _Colours(number)
        self.series = [s for s in SERIES if s.column in index]
        limits = {**_default_limits(), **(meta.get("limits") or {})}
        self.saturation = [(name, index[col], float(limits[col]), col == "thrust_n")
                           for name, col in INPUTS if col in index]
        self.events = TelemetryEvents(index, self.saturation)
        self._t, self._rows, self._track, self._geo = [], [], [], []
        self._flushed_s = -math.inf
        self._first: np.ndarray | None = None
        self._on_layout = on_layout

    def at(self, entity: str) -> str:
        return f"{self.base}{entity}"

    def entities(self) -> set[str]:
        """The scalar entities this run logs (below its base): what the blueprint's panels hold."""
        return {s.entity for s in self.series} | {f"{SATURATION}/{name}" for name, *_ in self.saturation}

    def start(self, rec) -> None:
        self._rec = rec
        at = self.at
        if not self.base:  # a comparison's runs share the coordinates of their parent, "runs"
            rec.log(at("world"), rr.ViewCoordinates.RIGHT_HAND_Z_DOWN, static=True)
        rec.log(at("world/aircraft/model"), rr.Transform3D(scale=self.scale), static=True)
        rec.log(at("world/aircraft/model"), aircraft_shape(), static=True)
        rec.log(at("world/aircraft/model/axes"), body_axes(), static=True)
        rec.log(at("world/aircraft/velocity"), rr.Arrows3D.from_fields(colors=[PURPLE_RGB]), static=True)
        head = f"{self.name} " if self.name else ""
        for s in self.series:
            rec.log(at(s.entity), rr.SeriesLines(names=[f"{head}{s.label}"], colors=[self._colour(s.role)]),
                    static=True)
        for j, (name, *_) in enumerate(self.saturation):
            rgb = PALETTE[j % len(PALETTE)] if self._colour.number is None else self._colour("actual")
            rec.log(at(f"{SATURATION}/{name}"), rr.SeriesLines(names=[f"{head}{name}"], colors=[rgb]), static=True)

    def samples(self, t_s, rows) -> None:
        t_s = np.asarray(t_s, dtype=float).reshape(-1)
        if t_s.size == 0:
            return
        self._t.append(t_s)
        self._rows.append(np.asarray(rows, dtype=float).reshape(t_s.size, -1))
        if self._first is None:
            self._first = self._rows[-1][0].copy()
            self._start_point()
            if self._on_layout is not None:
                self._on_layout(final=False)
        if math.isinf(self._flushed_s):
            self._flushed_s = float(t_s[0])
        if t_s[-1] - self._flushed_s >= FLUSH_EVERY_S:
            self._flush()

    def event(self, t_s: float, text: str, level) -> None:
        self._rec.set_time(TIMELINE, duration=duration(t_s))
        self._rec.log(self.at("events"), rr.TextLog(text, level=level))

    def close(self, summary: dict) -> None:
        self._flush()
        self._plan(summary)
        if self._on_layout is not None and self._first is not None:
            self._on_layout(final=True)

    @property
    def start_pose(self):
        """((north, east, down) m, heading rad) of the first sample; None before it."""
        if self._first is None:
            return None
        north, east, h, _, _, psi = self._first[self._pose]
        return (north, east, -h), psi

    def latlon_bounds(self) -> np.ndarray | None:
        """[[lat min, lon min], [lat max, lon max]] of the track sent so far; None without lat/lon."""
        if not self._geo:
            return None
        self._geo = [np.concatenate(self._geo)]
        return np.array([self._geo[0].min(axis=0), self._geo[0].max(axis=0)])

    def _flush(self) -> None:
        if not self._t:
            return
        t, rows = np.concatenate(self._t), np.concatenate(self._rows)
        self._t, self._rows = [], []
        self._flushed_s = float(t[-1])
        rec, at, times = self._rec, self.at, [rr.TimeColumn(TIMELINE, duration=duration(t))]
        north, east, h, phi, theta, psi = rows[:, self._pose].T
        position = np.column_stack([north, east, -h])
        rec.send_columns(at("world/aircraft"), indexes=times, columns=rr.Transform3D.columns(
            translation=position, quaternion=quaternion_xyzw(phi, theta, psi)))
        if self._uvw is not None:
            rec.send_columns(at("world/aircraft/velocity"), indexes=times, columns=rr.Arrows3D.columns(
                vectors=rows[:, self._uvw] * (VELOCITY_ARROW_S * self.scale)))
        self._track.append(position)
        rec.set_time(TIMELINE, duration=duration(t[-1]))
        rec.log(at("world/track"), rr.LineStrips3D([np.concatenate(self._track)], colors=[self._colour("actual")]))
        if self._latlon is not None:
            latlon = rows[:, self._latlon]
            rec.send_columns(at("map/aircraft"), indexes=times, columns=rr.GeoPoints.columns(positions=latlon))
            self._geo.append(latlon)
            rec.log(at("map/track"), rr.GeoLineStrings(lat_lon=[np.concatenate(self._geo)],
                                                       colors=[self._colour("actual")], radii=rr.Radius.ui_points(2.0)))
        for s in self.series:
            rec.send_columns(at(s.entity), indexes=times,
                             columns=rr.Scalars.columns(scalars=rows[:, self._index[s.column]] * s.scale))
        for j, (name, i, limit, thrust) in enumerate(self.saturation):
            flag = at_limit(rows[:, i], limit, thrust)
            rec.send_columns(at(f"{SATURATION}/{name}"), indexes=times,
                             columns=rr.Scalars.columns(scalars=LANE_STEP * j + flag))
        for when, text, level in self.events.block(t, rows):
            self.event(when, text, level)

    def _start_point(self) -> None:
        if self._latlon is not None:
            self._rec.log(self.at("map/start"), rr.GeoPoints(lat_lon=[self._first[self._latlon]],
                                                             colors=[(40, 160, 40)], radii=rr.Radius.ui_points(7.0)),
                          static=True)

    def _to_latlon(self, north_east: np.ndarray) -> np.ndarray:
        """Latitude and longitude of points north and east of the start (the flight's level frame,
        :func:`flightfaux.geodesy.metres_per_degree` at the first row, as the plant measures)."""
        first = self._first
        lat, lon = first[self._latlon]
        m_lat, m_lon = metres_per_degree(lat, first[self._index["h_m"]])
        origin = np.array([lat - first[self._pose[0]] / m_lat, lon - first[self._pose[1]] / m_lon])
        return origin + np.asarray(north_east, dtype=float) / [m_lat, m_lon]

    def _plan(self, summary: dict) -> None:
        lines, points = planned(summary or {})
        if not lines or self._first is None:
            return
        rec, at = self._rec, self.at
        h = self._first[self._index.get("h_cmd_m", self._pose[2])]
        rec.log(at("world/plan"), rr.LineStrips3D([np.column_stack([p, np.full(len(p), -h)]) for p in lines],
                                                  colors=[PLAN_RGB]), static=True)
        if points:
            ne = np.array([p[:2] for p in points], dtype=float)
            rec.log(at("world/waypoints"), rr.Points3D(np.column_stack([ne, np.full(len(ne), -h)]),
                                                       labels=[p[2] for p in points], colors=[(200, 30, 30)],
                                                       radii=rr.Radius.ui_points(6.0)), static=True)
        if self._latlon is None:
            return
        rec.log(at("map/plan"), rr.GeoLineStrings(lat_lon=[self._to_latlon(p) for p in lines],
                                                  colors=[PLAN_RGB], radii=rr.Radius.ui_points(1.5)), static=True)
        if points:
            rec.log(at("map/waypoints"), rr.GeoPoints(lat_lon=self._to_latlon(ne), colors=[(200, 30, 30)],
                                                      radii=rr.Radius.ui_points(6.0)), static=True)


def _default_limits() -> dict[str, float]:
    uav = TacticalUAV()
    return {"aileron_rad": uav.aileron_max_rad, "elevator_rad": uav.elevator_max_rad,
            "rudder_rad": uav.rudder_max_rad, "thrust_n": uav.thrust_max_n}


def at_limit(values: np.ndarray, limit: float, thrust: bool) -> np.ndarray:
    """1.0 where an input is at a limit (a surface at +-limit, thrust at 0 or its maximum), else 0.0."""
    v = np.asarray(values, dtype=float)
    high = np.abs(v) >= limit * (1 - AT_LIMIT)
    return (high | (v <= limit * AT_LIMIT) if thrust else high).astype(float)


def duration(t_s):
    """Sim time for Rerun, rounded to its nanoseconds (plain float seconds would be truncated)."""
    return np.round(np.asarray(t_s, dtype=float) * 1e9).astype(np.int64).astype("timedelta64[ns]")


class TelemetryEvents:
    """Events a flight's telemetry shows that its own events do not name: each input's
    saturation episode (start and end), a Riccati failure (the counter rising), a mission leg's
    path captured and a waypoint reached.  Fed block by block; state carries across blocks."""

    def __init__(self, index: dict[str, int], saturation):
        self._saturation = saturation
        self._watch = [(c, index[c]) for c in ("riccati_failures", "path_captured", "waypoints_reached", "leg")
                       if c in index]
        self._last: dict[str, float] = {}  # each input's flag and each watched column at the last row
        self._since: dict[str, float] = {}  # input -> when its episode began

    def block(self, t: np.ndarray, rows: np.ndarray) -> list[tuple[float, str, object]]:
        out = []
        for name, i, limit, thrust in self._saturation:
            flag = at_limit(rows[:, i], limit, thrust)
            for j in np.flatnonzero(np.diff(np.concatenate([[self._last.get(name, 0.0)], flag])) != 0):
                if flag[j]:
                    self._since[name] = float(t[j])
                    value = rows[j, i] * (1.0 if thrust else DEG)
                    out.append((float(t[j]), f"{name} saturated at {value:+.1f} {'N' if thrust else 'deg'}",
                                rr.TextLogLevel.WARN))
                else:
                    began = self._since.pop(name, float(t[j]))
                    out.append((float(t[j]), f"{name} off its limit after {t[j] - began:.2f} s",
                                rr.TextLogLevel.INFO))
            self._last[name] = float(flag[-1])
        columns = {c: rows[:, i] for c, i in self._watch}
        if "riccati_failures" in columns:
            for j, count in self._rises("riccati_failures", columns["riccati_failures"]):
                out.append((float(t[j]), f"Riccati failure: no stabilising solution, the last good P kept "
                                         f"({count:g} so far)", rr.TextLogLevel.WARN))
        leg = columns.get("leg")
        if "path_captured" in columns:
            for j, _ in self._rises("path_captured", columns["path_captured"]):
                which = f"leg {int(leg[j]) + 1}" if leg is not None else "the leg"
                out.append((float(t[j]), f"{which}: path captured", rr.TextLogLevel.INFO))
        if "waypoints_reached" in columns:
            # the row that reaches a point is already the next leg's: the leg reached is the row before's
            before = None if leg is None else np.concatenate([[self._last.get("leg", 0.0)], leg[:-1]])
            for j, count in self._rises("waypoints_reached", columns["waypoints_reached"]):
                which = "" if before is None else f"leg {int(before[j]) + 1}: "
                out.append((float(t[j]), f"{which}waypoint reached ({count:g} so far)", rr.TextLogLevel.INFO))
        if leg is not None:
            self._last["leg"] = float(leg[-1])
        return sorted(out, key=lambda e: e[0])

    def _rises(self, column: str, values: np.ndarray):
        """(row, value) where ``values`` rises above the one before (the last block's last, at first 0)."""
        before = np.concatenate([[self._last.get(column, 0.0)], values[:-1]])
        self._last[column] = float(values[-1])
        return [(j, values[j]) for j in np.flatnonzero(values > before)]
