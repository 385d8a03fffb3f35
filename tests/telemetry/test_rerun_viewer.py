"""What a person sees in the viewer, read back from the recording: the aircraft model at its
scale with its axes and velocity, the followed 3D view, the map's points against the
telemetry's lat/lon, saturation per input and the events the telemetry shows, a mission's
planned path and waypoints."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rerun.chunk import RrdReader

from flightfaux.geodesy import metres_per_degree
from flightfaux.models.tactical_uav.parameters import TacticalUAV
from flightfaux.telemetry.flight_figures import path_points
from flightfaux.telemetry.rerun_sink import AIRCRAFT_SCALE, RerunSink

F32_EPS = float(np.finfo(np.float32).eps)
LANE_STEP = 1.5  # the lanes of the saturation panel (a specification: input j at 1.5 j, +1 at a limit)
INPUTS = (("aileron", "aileron_rad"), ("elevator", "elevator_rad"), ("rudder", "rudder_rad"), ("thrust", "thrust_n"))


def record(turn, path, summary=None, scale=None, block_s=1.0, meta=None):
    sink = RerunSink(str(path)) if scale is None else RerunSink(str(path), aircraft_scale=scale)
    sink.open({**turn.meta, **(meta or {})})
    n = int(round(block_s * 20))
    for i in range(0, len(turn.t_s), n):
        sink.samples(turn.t_s[i:i + n], turn.rows[i:i + n])
    sink.close(summary or {"completed": True})
    sink.finish()


@pytest.fixture(scope="module")
def flight_path(turn, tmp_path_factory):
    path = tmp_path_factory.mktemp("viewer") / "flight.rrd"
    record(turn, path)
    return path


@pytest.fixture(scope="module")
def flight(flight_path, read_rrd):
    return read_rrd(flight_path)


def _static(rec, entity, component):
    return [row for b in rec.static[entity] if component in b.schema.names for row in b.column(component).to_pylist()]


def test_the_aircraft_is_drawn_at_its_scale_with_a_span_of_4_3_m(flight):
    (scale,) = _static(flight, "/world/aircraft/model", "Transform3D:scale")
    assert scale == [[AIRCRAFT_SCALE] * 3] and AIRCRAFT_SCALE == 20.0
    half_sizes = np.array(_static(flight, "/world/aircraft/model", "Boxes3D:half_sizes")[0])
    # the widest box is the wing: Table 7.1's span, 4.3 m, before the scale
    assert 2 * half_sizes[:, 1].max() == pytest.approx(TacticalUAV().span_m, rel=F32_EPS)
    vectors = np.array(_static(flight, "/world/aircraft/model/axes", "Arrows3D:vectors")[0])
    # three body axes, orthogonal, along x, y, z of the body frame
    assert np.allclose(vectors / np.linalg.norm(vectors, axis=1)[:, None], np.eye(3))


def test_the_scale_is_an_option_of_the_sink(turn, tmp_path, read_rrd):
    record(turn, tmp_path / "x5.rrd", scale=5)
    rec = read_rrd(tmp_path / "x5.rrd")
    assert _static(rec, "/world/aircraft/model", "Transform3D:scale") == [[[5.0] * 3]]
    for bad in (0, -1, float("nan"), float("inf"), "big"):
        with pytest.raises(ValueError, match="rerun-aircraft-scale"):
            RerunSink(str(tmp_path / "y.rrd"), aircraft_scale=bad)


def test_the_velocity_arrow_is_the_body_velocity(turn, flight):
    _, vectors = flight.column("/world/aircraft/velocity", "Arrows3D:vectors")
    vectors = vectors.reshape(-1, 3)
    assert len(vectors) == len(turn.t_s)
    uvw = np.c_[turn.col("u_mps"), turn.col("v_mps"), turn.col("w_mps")]
    # 0.1 s of flight per unit of scale: at 20x, 40 m/s is an arrow of 80 m beside an 86 m wing
    want = uvw * 0.1 * AIRCRAFT_SCALE
    assert np.all(np.abs(vectors - want) <= np.abs(want) * F32_EPS / 2 + 1e-12)  # float32 storage


def test_the_map_shows_the_telemetry_s_lat_lon(turn, flight):
    _, points = flight.column("/map/aircraft", "GeoPoints:positions")
    points = points.reshape(-1, 2)
    # stored as float64 degrees: the telemetry's values exactly, one a sample
    assert np.array_equal(points, np.c_[turn.col("lat_deg"), turn.col("lon_deg")])
    (start,) = _static(flight, "/map/start", "GeoPoints:positions")
    assert start == [[turn.col("lat_deg")[0], turn.col("lon_deg")[0]]]
    last = flight.temporal["/map/track"][-1].column("GeoLineStrings:line_strings").to_pylist()[-1][0]
    assert np.array_equal(np.array(last), points)  # the whole track by the end


def test_a_view_follows_the_aircraft_and_one_shows_the_whole_track(flight_path, turn):
    eyes, spatial = {}, 0
    reader = RrdReader(flight_path)
    for bp in reader.blueprints():
        for chunk in reader.stream(store=bp):
            batch = chunk.to_record_batch()
            for name in batch.schema.names:
                if name.startswith("EyeControls3D:"):
                    eyes.setdefault(chunk.entity_path.rsplit("/", 1)[0], {})[name] = batch.column(name).to_pylist()[-1]
            if "ViewBlueprint:class_identifier" in batch.schema.names:
                spatial += batch.column("ViewBlueprint:class_identifier").to_pylist()[-1] == ["3D"]
    followed = [e for e in eyes.values() if "EyeControls3D:tracking_entity" in e]
    assert followed and all(e["EyeControls3D:tracking_entity"] == ["world/aircraft/model"] for e in followed)
    # once the first sample is known, the eye starts behind the aircraft (heading 0: south of it),
    # above it (NED: z smaller), looking at it, 3 spans of the model as drawn away (horizontally)
    placed = [e for e in followed if "EyeControls3D:position" in e]
    assert placed
    eye, target = np.array(placed[-1]["EyeControls3D:position"][0]), np.array(placed[-1]["EyeControls3D:look_target"][0])
    first = np.array([turn.col("north_m")[0], turn.col("east_m")[0], -turn.col("h_m")[0]])
    assert np.all(np.abs(target - first) <= np.abs(first) * F32_EPS / 2 + 1e-12)
    d = 3 * TacticalUAV().span_m * AIRCRAFT_SCALE
    psi = turn.col("psi_rad")[0]
    want = first + [-d * math.cos(psi), -d * math.sin(psi), -0.5 * d]
    assert np.all(np.abs(eye - want) <= np.abs(want) * F32_EPS / 2)  # stored as float32
    assert spatial >= 2


def _flags(turn, column, limit, thrust):
    v = turn.col(column)
    flag = np.abs(v) >= limit * (1 - 1e-9)
    return (flag | (v <= limit * 1e-9)) if thrust else flag


def test_saturation_is_a_lane_per_input(turn, flight):
    limits = turn.meta["limits"]
    for j, (name, column) in enumerate(INPUTS):
        _, lane = flight.scalars(f"/controller/saturation/{name}")
        flag = _flags(turn, column, limits[column], name == "thrust")
        assert np.array_equal(lane[:, 0], LANE_STEP * j + flag), name
    # the synthetic elevator (noise 0.2 rad about -0.05, limit 0.3 rad) goes past its limit
    assert _flags(turn, "elevator_rad", limits["elevator_rad"], False).any()


def _events(rec):
    rows = [(t, text, level) for b in rec.temporal["/events"]
            for t, text, level in zip(rec.times(b), rec.flat(b, "TextLog:text"), rec.flat(b, "TextLog:level"))]
    return sorted(rows, key=lambda e: e[0])


def test_each_saturation_episode_has_a_start_and_an_end(turn, flight):
    limits, t = turn.meta["limits"], turn.t_s
    events = _events(flight)
    for name, column in INPUTS:
        flag = _flags(turn, column, limits[column], name == "thrust").astype(int)
        edges = np.diff(np.r_[0, flag])
        starts, ends = t[edges == 1], t[edges == -1]
        got_starts = [e for e in events if e[1].startswith(f"{name} saturated at ")]
        got_ends = [e for e in events if e[1].startswith(f"{name} off its limit after ")]
        assert [e[0] for e in got_starts] == pytest.approx(starts, abs=1e-9), name
        assert [e[0] for e in got_ends] == pytest.approx(ends, abs=1e-9), name
        assert {e[2] for e in got_starts} <= {"WARN"}
        # each end says how long its episode lasted
        for (t_end, text, _), t_start in zip(got_ends, starts):
            assert float(text.rsplit(" after ", 1)[1].removesuffix(" s")) == pytest.approx(t_end - t_start, abs=5e-3)


def test_a_riccati_failure_is_an_event(flight):
    # the synthetic counter is floor(t / 7): it rises at t = 7 and t = 14 in 20 s
    failures = [e for e in _events(flight) if e[1].startswith("Riccati failure")]
    assert [e[0] for e in failures] == pytest.approx([7.0, 14.0], abs=1e-9)
    assert [e[1].endswith(f"({n} so far)") for e, n in zip(failures, (1, 2))] == [True, True]


# ---- a mission: its planned path and waypoints, from the summary -----------------------

def _mission_summary(turn):
    """Two legs over the synthetic circle: a line north from the start, then an orbit about
    the circle's centre (200 m east of the start), and a waypoint leg ending on a track point."""
    k = 60  # the waypoint: where the track is at t = 3 s
    wp = (turn.col("north_m")[k], turn.col("east_m")[k])
    return {"completed": True, "legs": [
        {"kind": "waypoint", "path": {"line": {"from_m": [0.0, 0.0], "course_rad": math.atan2(wp[1], wp[0]),
                                               "length_m": math.hypot(*wp)}}},
        {"kind": "orbit", "path": {"arc": {"centre_m": [0.0, 200.0], "radius_m": 200.0, "direction": 1.0,
                                           "start_rad": math.pi, "angle_rad": math.pi}}},
        {"kind": "straight", "path": None}]}, k


def test_a_mission_s_plan_and_waypoints_are_drawn(turn, tmp_path, read_rrd):
    summary, k = _mission_summary(turn)
    record(turn, tmp_path / "mission.rrd", summary=summary)
    rec = read_rrd(tmp_path / "mission.rrd")
    (strips,) = _static(rec, "/world/plan", "LineStrips3D:strips")
    for strip, leg in zip(strips, summary["legs"]):
        north, east = path_points(leg["path"])
        assert np.allclose(np.array(strip)[:, :2], np.c_[north, east], rtol=F32_EPS, atol=1e-9)
    (labels,) = _static(rec, "/world/waypoints", "Points3D:labels")
    assert labels == ["waypoint 1", "leg 2 centre"]
    (points,) = _static(rec, "/map/waypoints", "GeoPoints:positions")
    # the waypoint lies on the track: its lat/lon is the telemetry's there, to the difference between
    # the synthetic telemetry's sphere and WGS84's radii at 40 deg (under 0.5 %), of a 130 m offset
    want = np.array([turn.col("lat_deg")[k], turn.col("lon_deg")[k]])
    offset_deg = want - [turn.col("lat_deg")[0], turn.col("lon_deg")[0]]
    assert np.all(np.abs(np.array(points[0]) - want) <= 0.005 * np.abs(offset_deg) + 1e-12)
    # the orbit's centre, 200 m east of the start, by WGS84's metres per degree there
    m_lat, m_lon = metres_per_degree(turn.col("lat_deg")[0], turn.col("h_m")[0])
    assert points[1] == pytest.approx([turn.col("lat_deg")[0], turn.col("lon_deg")[0] + 200.0 / m_lon], abs=1e-12)
    (lines,) = _static(rec, "/map/plan", "GeoLineStrings:line_strings")
    assert len(lines) == 2 and len(lines[1]) == 181  # the leg never begun has no path


def test_a_flight_without_lat_lon_has_no_map_but_its_3d_view(turn, tmp_path, read_rrd):
    keep = [c for c in turn.meta["columns"] if c not in ("lat_deg", "lon_deg")]
    idx = [list(turn.meta["columns"]).index(c) for c in keep]
    sink = RerunSink(str(tmp_path / "nomap.rrd"))
    sink.open({**turn.meta, "columns": keep})
    sink.samples(turn.t_s, turn.rows[:, idx])
    sink.close(_mission_summary(turn)[0])
    sink.finish()
    rec = read_rrd(tmp_path / "nomap.rrd")
    assert not any(p.startswith("/map") for p in (*rec.temporal, *rec.static))
    assert "/world/plan" in rec.static and "/world/aircraft" in rec.temporal


def test_a_mission_s_leg_events_and_course_come_from_its_columns(turn, tmp_path, read_rrd):
    """Guidance columns as a mission's telemetry has them: leg 0 until t = 5 s (when its point is
    reached, the row is already leg 1's), the path captured from 2 s and again from 8 s."""
    t = turn.t_s
    leg = (t >= 5.0).astype(float)
    captured = (((t >= 2.0) & (t < 5.0)) | (t >= 8.0)).astype(float)
    reached = (t >= 5.0).astype(float)
    course, course_cmd = turn.col("psi_rad") + 0.01, turn.col("psi_cmd_rad")
    columns = [*turn.meta["columns"], "leg", "path_captured", "waypoints_reached", "course_rad", "course_cmd_rad"]
    rows = np.c_[turn.rows, leg, captured, reached, course, course_cmd]
    sink = RerunSink(str(tmp_path / "legs.rrd"))
    sink.open({**turn.meta, "columns": columns})
    for i in range(0, len(t), 20):  # 1 s blocks: the episodes cross blocks
        sink.samples(t[i:i + 20], rows[i:i + 20])
    sink.close({})
    sink.finish()
    rec = read_rrd(tmp_path / "legs.rrd")
    legs = [(e[0], e[1]) for e in _events(rec) if e[1].startswith("leg ")]
    assert legs == [(pytest.approx(2.0), "leg 1: path captured"),
                    (pytest.approx(5.0), "leg 1: waypoint reached (1 so far)"),
                    (pytest.approx(8.0), "leg 2: path captured")]
    _, got = rec.scalars("/plots/course/actual")
    assert np.allclose(got[:, 0], np.degrees(course), rtol=4e-16, atol=0)  # one rounding of x * 180/pi
