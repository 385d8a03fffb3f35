"""One flight: scenario -> JSBSim aircraft + dual-loop autopilot -> loop -> sinks.

The loop steps JSBSim at 120 Hz and runs the autopilot at every step; every
``telemetry_hz`` it hands a row (columns of :mod:`flightfaux.telemetry.columns`)
to the sinks in blocks.  Metrics are measured over every control step from the
scenario's settle time on.  A crash (h <= 0), a departure (|phi| > 80 deg,
airspeed below stall), non-finite values, a Riccati failure or Ctrl-C end the
flight early with ``completed: false`` and ``failure`` saying what and when;
what was flown up to then is written all the same.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from flightfaux.plants.jsbsim import X_IN, X_OUT, JSBSimAircraft
from flightfaux.plants.jsbsim import StateIndex as S
from flightfaux.models.tactical_uav.parameters import isa_density_kgpm3
from flightfaux.autopilot.commands import coordinated_turn
from flightfaux.autopilot.dual_loop import DualLoopAutopilot, Weights
from flightfaux.riccati import RiccatiError
from flightfaux.scenarios import Scenario
from flightfaux.telemetry.columns import FLIGHT_COLUMNS, INDEX
from flightfaux.telemetry.csv_sink import CsvSink
from flightfaux.sim.sink import Sink, SinkSet

CONTROL_HZ = 120.0
DEPARTURE_BANK_RAD = math.radians(80.0)
BLOCK_S = 5.0  # sim seconds of telemetry handed to the sinks at a time

# Telemetry column <- aircraft state index, for the columns copied straight across.
_FROM_STATE = {
    "t_s": S.t_s, "north_m": S.north_m, "east_m": S.east_m, "h_m": S.h_m,
    "lat_deg": S.lat_deg, "lon_deg": S.lon_deg, "u_mps": S.u, "v_mps": S.v, "w_mps": S.w,
    "p_radps": S.p, "q_radps": S.q, "r_radps": S.r, "phi_rad": S.phi, "theta_rad": S.theta,
    "psi_rad": S.psi, "alpha_rad": S.alpha_rad, "beta_rad": S.beta_rad,
    "airspeed_mps": S.airspeed_mps, "wind_north_mps": S.wind_north_mps,
    "wind_east_mps": S.wind_east_mps, "wind_down_mps": S.wind_down_mps, "thrust_n": S.thrust_n,
}
_DST = np.array([INDEX[c] for c in _FROM_STATE])
_SRC = np.array([int(i) for i in _FROM_STATE.values()])


def fit_circle_radius_m(north_m: np.ndarray, east_m: np.ndarray) -> float:
    """Least-squares (Kasa) circle through the track; inf for a (nearly) straight track."""
    if north_m.size < 3:
        return float("nan")
    M = np.column_stack([north_m, east_m, np.ones_like(north_m)])
    rhs = north_m ** 2 + east_m ** 2
    (a, b, c), *_ = np.linalg.lstsq(M, rhs, rcond=None)
    r2 = c + (a * a + b * b) / 4.0
    return float(math.sqrt(r2)) if r2 > 0 else float("inf")


class _Metrics:
    """Errors over every control step after the settle time.

    The turn radius is fitted to the air-relative track (ground track minus the
    integrated wind): the radius the autopilot flies; in wind the ground track of a
    steady turn is a trochoid, not a circle.
    """

    def __init__(self, settle_s: float, dt: float):
        self.settle_s, self.dt = settle_s, dt
        self.h_err, self.beta, self.bank_err, self.north, self.east = [], [], [], [], []
        self.steps = 0
        self.saturated = 0
        self.drift_n = self.drift_e = 0.0

    def add(self, t, s, r_out, saturated):
        self.steps += 1
        self.saturated += saturated
        self.drift_n += s[S.wind_north_mps] * self.dt
        self.drift_e += s[S.wind_east_mps] * self.dt
        if t >= self.settle_s:
            self.h_err.append(s[S.h_m] - r_out[3])
            self.beta.append(s[S.beta_rad])
            self.bank_err.append(s[S.phi] - r_out[0])
            self.north.append(s[S.north_m] - self.drift_n)
            self.east.append(s[S.east_m] - self.drift_e)

    def summary(self, turning: bool) -> dict:
        def stat(values, fn):
            return float(fn(np.asarray(values))) if values else None

        return {
            "altitude_error_max_m": stat(self.h_err, lambda a: np.max(np.abs(a))),
            "altitude_error_rms_m": stat(self.h_err, lambda a: np.sqrt(np.mean(a ** 2))),
            "sideslip_max_deg": stat(self.beta, lambda a: np.degrees(np.max(np.abs(a)))),
            "bank_error_rms_deg": stat(self.bank_err, lambda a: np.degrees(np.sqrt(np.mean(a ** 2)))),
            "turn_radius_m": (fit_circle_radius_m(np.array(self.north), np.array(self.east))
                              if turning and len(self.north) >= 3 else None),
            "saturation_fraction": self.saturated / self.steps if self.steps else 0.0,
        }


def _departure(s: np.ndarray, stall_mps: float) -> str | None:
    if not np.isfinite(s).all():
        return "state is not finite"
    if s[S.h_m] <= 0.0:
        return f"crashed (h = {s[S.h_m]:.1f} m)"
    if abs(s[S.phi]) > DEPARTURE_BANK_RAD:
        return f"departed (|phi| = {math.degrees(abs(s[S.phi])):.0f} deg > 80 deg)"
    if s[S.airspeed_mps] < stall_mps:
        return f"stalled (airspeed {s[S.airspeed_mps]:.1f} m/s < {stall_mps:g} m/s)"
    return None


def fly(scenario: Scenario, out_dir: Path | str | None = None, *, sinks: list[Sink] | None = None,
        weights: Weights = Weights(), progress=None) -> dict:
    """Fly ``scenario``; write telemetry.csv and summary.json to ``out_dir`` (if given); return the summary."""
    f, m, a, c = scenario.flight, scenario.maneuver, scenario.atmosphere, scenario.controller
    dt = 1.0 / CONTROL_HZ
    steps = int(round(f.duration_s * CONTROL_HZ))
    sample_every = max(1, int(round(CONTROL_HZ / f.telemetry_hz)))
    update_every = max(1, int(round(CONTROL_HZ / c.gain_update_hz)))

    aircraft = JSBSimAircraft(dt, altitude_m=f.altitude_m, airspeed_mps=f.airspeed_mps,
                              heading_deg=f.heading_deg, latitude_deg=f.latitude_deg,
                              longitude_deg=f.longitude_deg)
    aircraft.trim()
    if a.kind == "turbulent":
        aircraft.set_turbulence(a.severity, a.seed)
    aircraft.set_steady_wind(a.wind_north_mps, a.wind_east_mps, a.wind_down_mps)
    params = aircraft.params
    turning = m.kind == "coordinated-turn"
    cmd = coordinated_turn(params, steps=steps, dt_s=dt, airspeed_mps=f.airspeed_mps,
                           altitude_m=f.altitude_m, heading_rad=math.radians(f.heading_deg),
                           radius_m=m.radius_m if turning else None, direction=m.direction,
                           start_s=m.start_s)
    autopilot = DualLoopAutopilot(c.kind, params, isa_density_kgpm3(f.altitude_m), dt,
                                  update_every=update_every, weights=weights)

    all_sinks: list[Sink] = ([CsvSink(Path(out_dir) / "telemetry.csv")] if out_dir else []) + \
        list(sinks or [])
    meta = {"columns": FLIGHT_COLUMNS, "scenario": scenario.name, "controller": c.kind,
            "limits": {"aileron_rad": params.aileron_max_rad, "elevator_rad": params.elevator_max_rad,
                       "rudder_rad": params.rudder_max_rad, "thrust_n": params.thrust_max_n},
            "params": {"gain_update_hz": c.gain_update_hz, "airspeed_mps": f.airspeed_mps,
                       "altitude_m": f.altitude_m, "radius_m": m.radius_m if turning else 0.0,
                       **{f"R1_in_{i}": v for i, v in enumerate(weights.R1_in)},
                       **{f"R2_in_{i}": v for i, v in enumerate(weights.R2_in)},
                       **{f"R1_out_{i}": v for i, v in enumerate(weights.R1_out)},
                       **{f"R2_out_{i}": v for i, v in enumerate(weights.R2_out)}},
            "duration_s": f.duration_s, "telemetry_hz": f.telemetry_hz}
    live = SinkSet(all_sinks)
    live.open(meta)
    events: list[dict] = []

    def event(t_s: float, text: str, level: str = "info") -> None:
        events.append({"t_s": t_s, "text": text, "level": level})
        live.event(t_s, text, level)

    metrics = _Metrics(scenario.settle_s, dt)
    block: list[np.ndarray] = []
    block_len = max(1, int(BLOCK_S * CONTROL_HZ / sample_every))
    failure = None
    last_saturated_t = -math.inf
    t_fail = None
    wall0 = time.perf_counter()
    k = 0
    try:
        turn_entry_k = int(round(m.start_s * CONTROL_HZ)) if turning else -1
        for k in range(steps):
            t = k * dt
            s = aircraft.state()
            why = _departure(s, params.stall_speed_mps)
            if why:
                failure, t_fail = why, t
                break
            if k == turn_entry_k:
                event(t, f"turn entry: {m.direction}, radius {m.radius_m:g} m, "
                              f"bank {math.degrees(abs(cmd.bank_rad)):.0f} deg")
            r_out = cmd.r_out[k]
            controls, r_in, saturated = autopilot(
                k, t, s[X_IN], s[X_OUT], r_out, cmd.u_out_ref[k], cmd.u_in_ref[k],
                cmd.airspeed_mps[k], s[S.alpha_rad], s[S.beta_rad])
            applied = aircraft.apply(*controls)
            if saturated:
                if t - last_saturated_t > 1.0:  # one event per episode, not per step
                    event(t, "control saturated", "warning")
                last_saturated_t = t
            metrics.add(t, s, r_out, saturated)
            if k % sample_every == 0:
                block.append(_row(s, applied, r_out, r_in, cmd.airspeed_mps[k],
                                  autopilot.diagnostics(), saturated))
                if len(block) >= block_len:
                    _hand_over(live, block)
                    block = []
                if progress is not None:
                    progress.update(t, f.duration_s)
            aircraft.step()
    except RiccatiError as exc:
        failure, t_fail = f"Riccati failure: {exc}", k * dt
    except KeyboardInterrupt:
        failure, t_fail = "interrupted", k * dt
    except SystemError as exc:
        if not _interrupt_in(exc):
            raise
        failure, t_fail = "interrupted", k * dt
    finally:
        if block:
            _hand_over(live, block)
        wall = time.perf_counter() - wall0
        flown_s = (k + 1) * dt if failure is None else t_fail
        summary = {
            "scenario": scenario.name, "controller": c.kind, "atmosphere": a.kind,
            "severity": a.severity if a.kind == "turbulent" else None, "seed": a.seed,
            "duration_s": f.duration_s, "flown_s": flown_s, "settle_s": scenario.settle_s,
            "gain_update_hz": c.gain_update_hz, "completed": failure is None,
            "failure": None if failure is None else f"t = {t_fail:.2f} s: {failure}",
            **metrics.summary(turning),
            "radius_cmd_m": m.radius_m if turning else None,
            "riccati_failures": autopilot.diagnostics()["riccati_failures"],
            "wall_time_s": wall, "realtime_factor": flown_s / wall if wall > 0 else None,
            "weights": asdict(weights),
        }
        if failure is not None:
            event(t_fail, f"failure: {failure}", "error")
        summary.update(events=events, limits=meta["limits"], params=meta["params"])
        live.close(summary)
        if out_dir:
            Path(out_dir, "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def _interrupt_in(exc: BaseException | None) -> bool:
    """Ctrl-C while a compiled kernel hands its results back to Python reaches the loop as
    a SystemError caused by the KeyboardInterrupt (numba wraps it)."""
    while exc is not None:
        if isinstance(exc, KeyboardInterrupt):
            return True
        exc = exc.__cause__ or exc.__context__
    return False


def _hand_over(live: SinkSet, block: list[np.ndarray]) -> None:
    rows = np.array(block)
    live.samples(rows[:, INDEX["t_s"]], rows)


def _row(s, applied, r_out, r_in, airspeed_cmd, diag, saturated) -> np.ndarray:
    row = np.empty(len(FLIGHT_COLUMNS))
    row[_DST] = s[_SRC]
    row[INDEX["aileron_rad"]:INDEX["rudder_rad"] + 1] = applied[:3]
    row[INDEX["phi_cmd_rad"]:INDEX["h_cmd_m"] + 1] = r_out
    row[INDEX["u_cmd_mps"]:INDEX["r_cmd_radps"] + 1] = r_in
    row[INDEX["airspeed_cmd_mps"]] = airspeed_cmd
    for name in ("P_in_norm", "P_out_norm", "K_in_norm", "K_out_norm", "riccati_failures"):
        row[INDEX[name]] = diag[name]
    row[INDEX["saturated"]] = float(saturated)
    return row
