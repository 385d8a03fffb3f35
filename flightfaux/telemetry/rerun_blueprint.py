"""The viewer's layout of each kind of recording, made by one function, :func:`blueprint_for`.

    blueprint_for("flight", entities=...)             one flight (rerun_flight's entities)
    blueprint_for("compare", runs=..., entities=...)  flights side by side, runs/<run>/...
    blueprint_for("example", plots=...)               a thesis example's runs (rerun_examples)

A panel holds one unit: a tracked state's command and response, surfaces in deg, thrust
in N, each norm on its own axis.  A flight's blueprint is sent when its recording starts
(a viewer shows the flight as it comes); the others when the last run has been handed over.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import rerun.blueprint as rrb

from flightfaux.geodesy import metres_per_degree
from flightfaux.telemetry.rerun_flight import INPUTS, LANE_STEP, SATURATION, TRACKED

TS = rrb.TimeSeriesView
FOLLOWED = "world/aircraft/model"
FOLLOW_SPANS = 3.0  # the followed view's eye: this many spans of the model (as drawn) away
MAP_ZOOM = 15.0     # before the track is known: about 1.6 km across 430 pixels at 40 deg latitude
MAP_FIT_PX = 350.0  # the track's extent fills this many pixels of the map view
MAP_MIN_EXTENT_M = 300.0  # a track shorter than this is shown as if it were this long
MAP_MAX_ZOOM = 19.0       # the tiles' deepest level
EQUATOR_M_PER_PX = 156543.03  # metres per pixel at zoom 0 on the equator (WGS84, 256-pixel tiles)
#: panels of the time series: (title, entity group below a run's base); tracked states first
PANELS = (
    *((f"{panel} ({unit})", f"plots/{panel}") for panel, _, _, _, unit in TRACKED),
    ("surfaces (deg)", "plots/surfaces"), ("thrust (N)", "plots/thrust"),
    ("alpha, beta (deg)", "plots/alpha_beta"), ("wind (m/s)", "plots/wind"), ("path error (m)", "plots/path_error"),
    ("||P|| (Frobenius)", "controller/P_norm"), ("||K|| (Frobenius)", "controller/K_norm"),
    ("Riccati failures (count)", "controller/riccati_failures"),
    ("saturation (lanes: " + ", ".join(f"{name} {LANE_STEP * j:g}" for j, (name, _) in enumerate(INPUTS))
     + "; +1 at a limit)", SATURATION),
)
SATURATION_RANGE = (-0.25, LANE_STEP * (len(INPUTS) - 1) + 1.25)  # every lane in view, nothing else


def blueprint_for(kind: str, *, entities: Iterable[str] = (), runs: Iterable[str] = (),
                  plots: Mapping[str, list[str]] | None = None, start=None, span_m: float = 86.0,
                  bounds=None) -> rrb.Blueprint:
    """The default layout of a recording of ``kind``.

    ``entities``: the scalar entities a flight logs below its base (a panel with none is left
    out); ``runs``: the bases ("runs/<run>/") of a comparison's flights; ``plots``: an
    example's panels, title -> entity paths, in the order of the thesis's figures.
    ``start``: a flight's first pose, ((north, east, down) m, heading rad), where the followed
    view's eye starts, behind the aircraft at a distance of a few spans of the model as drawn
    (``span_m``: its span times its scale).  ``bounds``: [[lat, lon] min, max] of the track(s),
    which the map's zoom fits (MAP_ZOOM without).
    """
    if kind == "flight":
        return _flight(set(entities), start, span_m, map_zoom(bounds))
    if kind == "compare":
        return _compare(list(runs), set(entities), map_zoom(bounds))
    if kind == "example":
        return _example(plots or {})
    raise ValueError(f"no blueprint for {kind!r}: use flight, compare or example")


def _panel(title: str, group: str, bases: list[str]) -> rrb.TimeSeriesView:
    axis = rrb.ScalarAxis(range=SATURATION_RANGE, zoom_lock=True) if group == SATURATION else None
    return TS(name=title, origin="/", contents=[f"{b}{group}/**" for b in bases], axis_y=axis)


def _panels(entities: set[str], bases: list[str]) -> dict[str, rrb.TimeSeriesView]:
    """The panels whose group holds an entity, by group."""
    return {group: _panel(title, group, bases) for title, group in PANELS
            if any(e == group or e.startswith(f"{group}/") for e in entities)}


def _tabs(panels: dict[str, rrb.TimeSeriesView], *groups: tuple[str, list[str]]):
    """Tabs of stacked panels, each tab (name, groups) present only if one of its panels is."""
    tabs = [rrb.Vertical(*(panels[g] for g in members if g in panels), name=name)
            for name, members in groups if any(g in panels for g in members)]
    return rrb.Tabs(*tabs)


def _follow_eye(start, span_m: float) -> rrb.EyeControls3D:
    """An orbital eye tracking the aircraft, from behind it and above, FOLLOW_SPANS spans away."""
    if start is None:
        return rrb.EyeControls3D(tracking_entity=FOLLOWED, eye_up=(0.0, 0.0, -1.0))
    (north, east, down), psi = start
    d = FOLLOW_SPANS * span_m
    eye = (north - d * math.cos(psi), east - d * math.sin(psi), down - 0.5 * d)
    return rrb.EyeControls3D(position=eye, look_target=(north, east, down), eye_up=(0.0, 0.0, -1.0),
                             tracking_entity=FOLLOWED)


def map_zoom(bounds) -> float:
    """The web-map zoom level at which ``bounds`` fill MAP_FIT_PX pixels: 2^z pixels of 256
    span the equator, so a pixel is 156543 cos(lat) / 2^z metres."""
    if bounds is None:
        return MAP_ZOOM
    (lat0, lon0), (lat1, lon1) = bounds
    m_lat, m_lon = metres_per_degree(0.5 * (lat0 + lat1), 0.0)
    extent_m = max((lat1 - lat0) * m_lat, (lon1 - lon0) * m_lon, MAP_MIN_EXTENT_M)
    return float(min(MAP_MAX_ZOOM, math.log2(EQUATOR_M_PER_PX * math.cos(math.radians(lat0)) * MAP_FIT_PX / extent_m)))


def _flight(entities: set[str], start, span_m: float, zoom: float) -> rrb.Blueprint:
    """Left: the aircraft followed, the whole track with the plan, the map and the events.
    Right: tabs of command against response, then the inputs, then the controller and the air."""
    p = _panels(entities, [""])
    follow = rrb.Spatial3DView(origin="world", name="aircraft (followed)", eye_controls=_follow_eye(start, span_m))
    whole = rrb.Spatial3DView(origin="world", name="track and plan (NED)")
    left = rrb.Vertical(rrb.Horizontal(follow, whole), rrb.Horizontal(
        rrb.MapView(origin="map", name="map", zoom=zoom), rrb.TextLogView(origin="events", name="events")), row_shares=[3, 2])
    right = rrb.Vertical(
        _tabs(p, ("altitude, airspeed", ["plots/altitude", "plots/airspeed"]),
              ("attitude", ["plots/phi", "plots/theta", "plots/psi"]),
              ("path", ["plots/course", "plots/path_error"]),
              ("velocities", ["plots/u", "plots/v", "plots/w"]), ("rates", ["plots/p", "plots/q", "plots/r"])),
        _tabs(p, ("inputs", ["plots/surfaces", "plots/thrust", SATURATION])),
        _tabs(p, ("Riccati", ["controller/P_norm", "controller/K_norm", "controller/riccati_failures"]),
              ("air", ["plots/alpha_beta", "plots/wind"])),
        row_shares=[3, 3, 2])
    return rrb.Blueprint(rrb.Horizontal(left, right, column_shares=[3, 2]), collapse_panels=True)


def _compare(runs: list[str], entities: set[str], zoom: float) -> rrb.Blueprint:
    """The runs' tracks in one 3D view and one map, their events, and a grid of panels in
    which each run is a colour: a tracked state's command and response, and each component
    of the other groups (aileron, elevator, ...) in a panel of its own."""
    tracked = {f"plots/{panel}" for panel, *_ in TRACKED}
    p = {}
    for title, group in PANELS:
        members = sorted(e for e in entities if e == group or e.startswith(f"{group}/"))
        if group in tracked or members == [group]:
            if members:
                p[group] = _panel(title, group, runs)
            continue
        for e in members:
            leaf = e.rsplit("/", 1)[-1]
            if group == SATURATION:
                name = f"{leaf} at a limit"
            elif group.startswith("controller/"):  # "||P|| (Frobenius)" -> "||P|| inner"
                name = f"{title.split(' (')[0]} {leaf}"
            else:  # "surfaces (deg)" -> "aileron (deg)"
                name = f"{leaf} {title[title.rfind('('):]}"
            p[e] = TS(name=name, origin="/", contents=[f"{b}{e}" for b in runs])
    left = rrb.Vertical(
        rrb.Spatial3DView(origin="runs", name="tracks (NED)"),
        rrb.MapView(origin="/", contents=[f"{r}map/**" for r in runs], name="map", zoom=zoom),
        rrb.TextLogView(origin="/", contents=[f"{r}events" for r in runs], name="events"), row_shares=[3, 3, 2])
    return rrb.Blueprint(rrb.Horizontal(left, rrb.Grid(*p.values()), column_shares=[2, 3]), collapse_panels=True)


def _example(plots: Mapping[str, list[str]]) -> rrb.Blueprint:
    """Columns as the thesis's figures: the states; the inputs and ln|z|; the Riccati norms."""
    columns: dict[str, list] = {}
    for title, paths in plots.items():
        column = "states" if title.startswith("x: ") else "norms" if title.startswith("||") else "inputs"
        columns.setdefault(column, []).append(TS(name=title, origin="/", contents=paths))
    order = [c for c in ("states", "inputs", "norms") if c in columns]
    return rrb.Blueprint(rrb.Horizontal(*(rrb.Vertical(*columns[c], name=c) for c in order)),
                         collapse_panels=True)
