"""A scenario built into its flight: the JSBSim aircraft, the autopilot, the reference, the
recorder of the telemetry and the monitor of its metrics, for :func:`flightfaux.sim.run`."""

from __future__ import annotations

from dataclasses import dataclass

from flightfaux.autopilot import dual_loop
from flightfaux.autopilot.dual_loop import Weights
from flightfaux.control.cascade import Cascade
from flightfaux.models.tactical_uav.parameters import isa_density_kgpm3
from flightfaux.plants.jsbsim import JSBSimAircraft
from flightfaux.scenarios.commands import COMMAND_AIRSPEEDS_MPS
from flightfaux.scenarios.metrics import FlightMonitor
from flightfaux.scenarios.schema import Scenario, control_steps
from flightfaux.sim.loop import Result
from flightfaux.sim.rows import RowRecorder


@dataclass
class FlightSetup:
    """Everything :func:`flightfaux.sim.run` needs to fly ``scenario``, and what its files say."""

    scenario: Scenario
    plant: JSBSimAircraft
    policy: Cascade
    reference: object  # TableReference or MissionReference
    recorder: RowRecorder
    monitor: FlightMonitor
    steps: int
    every: int      # control steps per telemetry row
    meta: dict      # what the sinks are opened with
    weights: Weights
    commander: object = None  # the Commander of a commanded flight, once it flies


def failure_text(result: Result, dt_s: float) -> str | None:
    """How a flight's summary words what ended it, e.g. "t = 12.34 s: stalled (...)"."""
    if result.completed:
        return None
    why = f"Riccati failure: {result.reason}" if result.cause == "riccati" else result.reason
    return f"t = {result.stopped_at * dt_s:.2f} s: {why}"


def build(scenario: Scenario, *, weights: Weights | None = None, compiled: bool = True,
          commanded: bool = False) -> FlightSetup:
    """The flight of ``scenario``: JSBSim trimmed at its initial condition, in its atmosphere,
    stepped at the control rate; the dual-loop autopilot with its controller and weights
    (``weights``: these instead of the scenario's named set, with that set's limits); the
    maneuver's commands completed by the autopilot's steady-turn feed-forward.
    ``commanded``: a ground station (or its log) may command the flight, so the guidance's
    trims cover every airspeed it may ask for."""
    f, m, a, c = scenario.flight, scenario.maneuver, scenario.atmosphere, scenario.controller
    hz = scenario.control_hz
    dt = 1.0 / hz
    steps = scenario.steps
    every = control_steps(f.telemetry_hz, hz)  # exact: the schema takes only hz/n Hz
    update_every = control_steps(c.update_hz, hz)
    weights = dual_loop.WEIGHT_SETS[c.weights] if weights is None else weights

    plant = JSBSimAircraft(dt, altitude_m=f.altitude_m, airspeed_mps=f.airspeed_mps,
                           heading_deg=f.heading_deg, latitude_deg=f.latitude_deg,
                           longitude_deg=f.longitude_deg,
                           params=dual_loop.limits(JSBSimAircraft.params, c.weights))
    plant.trim()
    if a.kind == "turbulent":
        plant.set_turbulence(a.severity, a.seed)
    plant.set_steady_wind(a.wind_north_mps, a.wind_east_mps, a.wind_down_mps)
    plant.set_gusts([(g.start_s, g.duration_s, g.north_mps, g.east_mps, g.down_mps)
                     for g in a.gusts])
    uav, rho = plant.params, isa_density_kgpm3(f.altitude_m)

    reference, events = m.reference(scenario, uav, rho, steps, dt,
                                    COMMAND_AIRSPEEDS_MPS if commanded else ())
    policy = dual_loop.autopilot(c.kind, uav, rho, dt, update_every=update_every,
                                 weights=weights, compiled=compiled)
    recorder = RowRecorder(m.columns, measurement=plant.names, reference=reference.names,
                           inputs=plant.input_names, diagnostics=policy.diagnostic_names)
    monitor = FlightMonitor(m.columns, dt, scenario.settle_s, events,
                            lambda result: failure_text(result, dt), keep=m.kept_columns,
                            watch=m.watcher(dt), limits=(uav.controls_min, uav.controls_max))
    meta = {
        "columns": m.columns, "scenario": scenario.name, "controller": c.kind,
        "limits": {"aileron_rad": uav.aileron_max_rad, "elevator_rad": uav.elevator_max_rad,
                   "rudder_rad": uav.rudder_max_rad, "thrust_n": uav.thrust_max_n},
        "params": {"gain_update_hz": c.update_hz, "control_hz": hz, "airspeed_mps": f.airspeed_mps,
                   "altitude_m": f.altitude_m, **m.params(),
                   **{f"R1_in_{i}": v for i, v in enumerate(weights.R1_in)},
                   **{f"R2_in_{i}": v for i, v in enumerate(weights.R2_in)},
                   **{f"R1_out_{i}": v for i, v in enumerate(weights.R1_out)},
                   **{f"R2_out_{i}": v for i, v in enumerate(weights.R2_out)}},
        "duration_s": f.duration_s, "telemetry_hz": f.telemetry_hz}
    return FlightSetup(scenario, plant, policy, reference, recorder, monitor, steps, every, meta,
                       weights)
