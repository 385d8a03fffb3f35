"""RerunSink, for flights and for a thesis example's runs, read back headless with rerun.chunk.RrdReader."""

from __future__ import annotations

import os
import signal
import socket
import time

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader
from rerun.error_utils import RerunWarning
from scipy.spatial.transform import Rotation

from flightfaux.sim.sink import SinkSet
from flightfaux.sim.trajectory import Trajectory
from flightfaux.telemetry import trajectory_runs
from flightfaux.telemetry.rerun_sink import RerunSink

F32_EPS = float(np.finfo(np.float32).eps)
EVENTS = [(2.5, "turn entry", "info"), (11.0, "elevator saturated", "warning"), (19.0, "riccati failed", "error")]

# The entity layout the issue asks for (a specification, written out here on purpose)
PAIRED = ["altitude", "airspeed", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r"]
SCALAR_PATHS = ([f"/plots/{q}/{s}" for q in PAIRED for s in ("cmd", "actual")]
                + ["/plots/alpha_beta/alpha", "/plots/alpha_beta/beta", "/plots/surfaces/aileron",
                   "/plots/surfaces/elevator", "/plots/surfaces/rudder", "/plots/thrust",
                   "/plots/wind/north", "/plots/wind/east", "/plots/wind/down"]
                + [f"/controller/{c}" for c in ("P_norm/inner", "P_norm/outer", "K_norm/inner", "K_norm/outer",
                                                 "riccati_failures")]
                + [f"/controller/saturation/{i}" for i in ("aileron", "elevator", "rudder", "thrust")])


def record(turn, path, block_s: float = 1.0):
    sink = RerunSink(str(path))
    sink.open(turn.meta)
    n = int(round(block_s * 20))
    pending = list(EVENTS)
    for i in range(0, len(turn.t_s), n):
        sink.samples(turn.t_s[i:i + n], turn.rows[i:i + n])
        while pending and pending[0][0] <= turn.t_s[min(i + n, len(turn.t_s)) - 1]:
            sink.event(*pending.pop(0))
    sink.close({"completed": True})
    sink.finish()


@pytest.fixture(scope="module")
def flight(turn, tmp_path_factory, read_rrd):
    path = tmp_path_factory.mktemp("rerun") / "flight.rrd"
    record(turn, path)
    return read_rrd(path)


def test_entity_paths_present(flight):
    assert set(SCALAR_PATHS) <= set(flight.temporal)
    assert {"/world/aircraft", "/world/track", "/events"} <= set(flight.temporal)
    assert {"/world", "/world/aircraft/model", "/world/aircraft/model/axes", "/map/start"} <= set(flight.static)
    view_coordinates = flight.flat(flight.static["/world"][0], "ViewCoordinates:xyz")[0]
    assert view_coordinates == list(rr.ViewCoordinates.RIGHT_HAND_Z_DOWN.as_arrow_array()[0].as_py())


def test_every_series_has_one_row_per_sample(turn, flight):
    for entity in SCALAR_PATHS:
        t, _ = flight.scalars(entity)
        assert len(t) == len(turn.t_s), entity
        # durations are stored in whole nanoseconds (rounded: 0.5 ns, plus the float of t / 1e9)
        assert np.max(np.abs(t - turn.t_s)) <= 1e-9, entity


def test_values_equal_the_rows_in_the_figures_units(turn, flight):
    # metres, m/s and newtons pass through untouched: exactly equal
    for entity, col in (("/plots/altitude/actual", "h_m"), ("/plots/altitude/cmd", "h_cmd_m"),
                        ("/plots/u/actual", "u_mps"), ("/plots/thrust", "thrust_n"),
                        ("/plots/wind/down", "wind_down_mps"), ("/controller/P_norm/inner", "P_in_norm"),
                        ("/controller/K_norm/outer", "K_out_norm")):
        assert np.array_equal(flight.scalars(entity)[1][:, 0], turn.col(col)), entity
    # angles are in degrees, like the thesis's figures: one rounding of x * 180/pi
    for entity, col in (("/plots/phi/actual", "phi_rad"), ("/plots/psi/cmd", "psi_cmd_rad"),
                        ("/plots/q/actual", "q_radps"), ("/plots/surfaces/elevator", "elevator_rad"),
                        ("/plots/alpha_beta/beta", "beta_rad")):
        np.testing.assert_allclose(flight.scalars(entity)[1][:, 0], np.degrees(turn.col(col)), rtol=4e-16, atol=0,
                                   err_msg=entity)


def test_pose_is_ned_position_and_attitude_quaternion(turn, flight):
    _, translation = flight.column("/world/aircraft", "Transform3D:translation")
    _, quaternion = flight.column("/world/aircraft", "Transform3D:quaternion")
    translation, quaternion = translation.reshape(-1, 3), quaternion.reshape(-1, 4)
    ned = np.c_[turn.col("north_m"), turn.col("east_m"), -turn.col("h_m")]
    # stored as float32: relative half-ulp
    assert np.all(np.abs(translation - ned) <= np.abs(ned) * F32_EPS / 2 + 1e-12)
    # scipy's body-to-NED rotation (intrinsic z-y-x), quaternion xyzw; q and -q are the same attitude
    want = Rotation.from_euler("ZYX", np.c_[turn.col("psi_rad"), turn.col("theta_rad"), turn.col("phi_rad")]).as_quat()
    sign = np.sign(np.sum(want * quaternion, axis=1))[:, None]
    assert np.max(np.abs(quaternion - sign * want)) <= 2 * F32_EPS


def test_track_is_logged_once_per_block_in_bulk(turn, flight):
    t, strips = [], []
    for batch in flight.temporal["/world/track"]:
        t += list(flight.times(batch))
        strips += flight.flat(batch, "LineStrips3D:strips")
    # 20 s in 10 s blocks: once when 10 s have gathered, once at close
    assert len(strips) == 2
    assert len(flight.temporal["/map/track"]) <= 2
    last = np.array(strips[-1], dtype=float)
    assert t[-1] == pytest.approx(turn.t_s[-1], abs=1e-9) and last.shape == (len(turn.t_s), 3)
    assert np.allclose(last, np.c_[turn.col("north_m"), turn.col("east_m"), -turn.col("h_m")], rtol=F32_EPS)
    # bulk: one chunk per series per block, not one per sample
    for entity in SCALAR_PATHS:
        assert len(flight.temporal[entity]) <= 2, entity


def events_of(rec):
    """(t, text, level) of every event, in time order."""
    batches = rec.temporal["/events"]
    rows = [(t, text, level) for b in batches for t, text, level in
            zip(rec.times(b), rec.flat(b, "TextLog:text"), rec.flat(b, "TextLog:level"))]
    return sorted(rows, key=lambda e: e[0])


def test_events_are_text_logs_on_sim_time(flight):
    given = [e for e in events_of(flight) if e[1] in {text for _, text, _ in EVENTS}]
    assert [e[1] for e in given] == [e[1] for e in EVENTS]
    assert [e[2] for e in given] == ["INFO", "WARN", "ERROR"]
    assert [e[0] for e in given] == pytest.approx([e[0] for e in EVENTS], abs=1e-9)


def test_default_blueprint(flight):
    origins = {origin for _, origin in flight.views}
    kinds = [kind for kind, _ in flight.views]
    assert kinds.count("3D") >= 2 and "Map" in kinds and "TextLog" in kinds  # followed + whole, map
    assert {"world", "map", "events"} <= origins
    # one unit per panel: P and K norms, surfaces and thrust each in a view of their own
    contents = [q for q in flight.view_contents if len(q) == 1]
    for group in ("controller/P_norm", "controller/K_norm", "plots/surfaces", "plots/thrust",
                  "controller/saturation", "plots/altitude", "plots/phi", "plots/wind"):
        assert [f"{group}/**"] in contents, group


def test_runs_in_one_process_do_not_mix(turn, make_turn, tmp_path, read_rrd):
    other = make_turn(duration_s=5.0, seed=1)
    other.rows[:, list(other.meta["columns"]).index("h_m")] += 500.0
    a, b = RerunSink(str(tmp_path / "a.rrd")), RerunSink(str(tmp_path / "b.rrd"))
    a.open(turn.meta)
    b.open(other.meta)
    for i in range(0, 100, 20):  # interleaved
        a.samples(turn.t_s[i:i + 20], turn.rows[i:i + 20])
        b.samples(other.t_s[i:i + 20], other.rows[i:i + 20])
    for sink in (a, b):
        sink.close({})
        sink.finish()
    ra, rb = read_rrd(tmp_path / "a.rrd"), read_rrd(tmp_path / "b.rrd")
    assert np.array_equal(ra.scalars("/plots/altitude/actual")[1][:, 0], turn.col("h_m")[:100])
    assert np.array_equal(rb.scalars("/plots/altitude/actual")[1][:, 0], other.col("h_m"))
    assert ra.recordings[0].recording_id != rb.recordings[0].recording_id


def test_missing_optional_columns_are_left_out(turn, tmp_path, read_rrd):
    keep = [c for c in turn.meta["columns"] if not c.startswith(("wind_", "P_", "K_"))]
    idx = [list(turn.meta["columns"]).index(c) for c in keep]
    sink = RerunSink(str(tmp_path / "part.rrd"))
    sink.open({**turn.meta, "columns": keep})
    sink.samples(turn.t_s, turn.rows[:, idx])
    sink.close({})
    sink.finish()
    rec = read_rrd(tmp_path / "part.rrd")
    assert "/plots/wind/north" not in rec.temporal and "/controller/P_in_norm" not in rec.temporal
    assert np.array_equal(rec.scalars("/plots/altitude/actual")[1][:, 0], turn.col("h_m"))


def test_a_pose_column_missing_is_an_error_naming_it(turn, tmp_path):
    sink = RerunSink(str(tmp_path / "x.rrd"))
    with pytest.raises(ValueError, match="'north_m'"):
        sink.open({"columns": [c for c in turn.meta["columns"] if c != "north_m"]})


@pytest.mark.parametrize("target", ["flight.csv", "http://127.0.0.1:9876", "", "viewer"])
def test_bad_target_is_a_value_error_naming_it(target):
    with pytest.raises(ValueError) as err:
        RerunSink(target)
    assert repr(target) in str(err.value) and "\n" not in str(err.value)


def test_streams_to_a_viewer_at_a_url(turn, free_port, tmp_path, read_rrd, rerun_server):
    """A real viewer-side process: `rerun --port P --save FILE` takes the stream and saves it."""
    port = free_port(socket.SOCK_STREAM)
    saved = tmp_path / "viewer.rrd"
    server = rerun_server(port, saved)
    try:
        record(turn, f"rerun+http://127.0.0.1:{port}/proxy")
    finally:
        os.killpg(server.pid, signal.SIGINT)  # its "Abort with Ctrl-C" ends the saved file
        server.wait(30)  # it writes the file out first: over 10 s on two busy cores
    with pytest.warns(RerunWarning, match="no footer"):  # a streamed file has no manifest
        rec = read_rrd(saved)
    assert np.array_equal(rec.scalars("/plots/altitude/actual")[1][:, 0], turn.col("h_m"))
    assert ("3D", "world") in rec.views


def test_a_url_with_no_viewer_fails_fast_naming_it(turn, free_port):
    url = f"rerun+http://127.0.0.1:{free_port(socket.SOCK_STREAM)}/proxy"
    sink = RerunSink(url)
    start = time.monotonic()
    with pytest.raises(ConnectionError, match=url.replace("+", r"\+")):
        sink.open(turn.meta)
    assert time.monotonic() - start < 2.0  # refused at once on loopback; Rerun alone would block 5 s


# ---- a thesis example's runs -------------------------------------------------------
def _discrete_run(steps=30, a=0.9, b=0.5):
    """x_{k+1} = a x_k + b u_k with u_k = -0.2 x_k: a closed-form geometric decay."""
    k = np.arange(steps + 1)
    x = np.c_[(a - 0.2 * b) ** k, 2.0 * (a - 0.2 * b) ** k]
    u = -0.2 * x[:-1, :1]
    return Trajectory(t=k * 0.1, x=x, u=u, y=x[:-1], dt=0.1, discrete=True, state_names=("x1", "x2 (m)"),
                      input_names=("u",))


def _continuous_run(steps=50, dt=0.02):
    t = np.arange(steps + 1) * dt
    x = np.c_[np.cos(t), -np.sin(t)]  # a harmonic oscillator's exact solution
    u = np.zeros((steps, 1))
    z = np.c_[1.0 - x[:-1, 0], -x[:-1, 1]]
    return Trajectory(t=t, x=x, u=u, y=x[:-1], dt=dt, discrete=False, state_names=("x1", "x2 (m)"),
                      input_names=("u",), z=z)


def test_an_example_s_runs_make_one_recording(tmp_path, read_rrd):
    runs = {"SDRE": _discrete_run(), "FPRE tracking": _continuous_run()}
    path = tmp_path / "example.rrd"
    sink = RerunSink(str(path))
    trajectory_runs.send(SinkSet([sink]), runs, recording="example 9.9")  # one run after another
    sink.finish()
    rec = read_rrd(path)
    for name, traj in runs.items():
        base = f"/variants/{rr.escape_entity_path_part(name)}"
        timeline = "step" if traj.discrete else "sim_time"
        for j, state in enumerate(traj.state_names):
            t, v = rec.scalars(f"{base}/x/{rr.escape_entity_path_part(state)}", timeline)
            assert np.array_equal(v[:, 0], traj.x[:, j])
            want_t = np.arange(len(traj.x)) if traj.discrete else traj.t
            assert np.allclose(t, want_t, rtol=0, atol=1e-9)  # durations in whole ns
        t, v = rec.scalars(f"{base}/u/u", timeline)
        assert np.array_equal(v[:, 0], traj.u[:, 0]) and len(t) == traj.steps
    z_t, z = rec.scalars(f"/variants/{rr.escape_entity_path_part('FPRE tracking')}/z")
    assert np.array_equal(z, runs["FPRE tracking"].z) and len(z_t) == runs["FPRE tracking"].steps
    assert not any(p.endswith("/z") for p in rec.temporal if p.startswith("/variants/SDRE"))
    # the discrete run is on the step sequence only
    assert "sim_time" not in rec.temporal["/variants/SDRE/x/x1"][0].schema.names
    assert rec.views and {kind for kind, _ in rec.views} == {"TimeSeries"}
    assert len(rec.views) == 5  # one plot each for x1, x2 (m), u, z and ln|z|, with every run in it
    contents = sorted(rec.view_contents, key=len)
    assert [len(c) for c in contents] == [1, 1, 2, 2, 2]
    assert sorted(contents[:2]) == [[r"variants/FPRE\ tracking/ln_abs_z"], [r"variants/FPRE\ tracking/z"]]
    # the thesis's log-error, the natural log of |z| (scalars are float64: exact); z = 0 at t = 0
    # has no log, and is a gap (NaN) rather than -inf
    _, ln_z = rec.scalars(r"/variants/FPRE\ tracking/ln_abs_z")
    z = runs["FPRE tracking"].z
    assert np.array_equal(ln_z[z != 0], np.log(np.abs(z[z != 0]))) and np.all(np.isnan(ln_z[z == 0]))
    assert len(rec.recordings) == 1



def test_an_example_is_laid_out_like_the_thesis_s_figures(tmp_path, read_rrd):
    """States in one column; inputs, z and ln|z| in the next; the Riccati norms the policy reported
    in the last, one per norm, each step's value as it was reported."""
    run = _continuous_run()
    steps = run.steps
    # what a policy reports each step (Policy.diagnostics): norms, and a failure count that is no norm
    run.diagnostics = {"P_norm": np.linspace(2.0, 1.0, steps), "K_norm": np.linspace(5.0, 4.0, steps),
                       "P_failures": np.zeros(steps)}
    sink = RerunSink(str(tmp_path / "ex.rrd"))
    trajectory_runs.send(SinkSet([sink]), {"FPRE": run}, recording="example 9.7")
    sink.finish()
    rec = read_rrd(tmp_path / "ex.rrd")
    for name in ("P_norm", "K_norm"):
        t, v = rec.scalars(f"/variants/FPRE/norm/{name}")
        assert len(t) == steps and np.array_equal(v[:, 0], run.diagnostics[name])  # one a step, no final row
    assert "/variants/FPRE/norm/P_failures" not in rec.temporal  # a count, not a norm
    reader = RrdReader(tmp_path / "ex.rrd")

    def named(component):
        return {x[0] for bp in reader.blueprints() for c in reader.stream(store=bp)
                for b in [c.to_record_batch()] if component in b.schema.names for x in b.column(component).to_pylist()}

    assert {"states", "inputs", "norms"} <= named("ContainerBlueprint:display_name")
    assert {"x: x1", "u: u", "z", "ln|z|", "||P||", "||K||"} <= named("ViewBlueprint:display_name")
