"""The thesis UAV flown in JSBSim (aircraft/tactical_uav), as a plant of the one loop.

One :class:`JSBSimAircraft` owns one ``jsbsim.FGFDMExec``.  Property nodes are
looked up once, at construction, and every name is checked then, because JSBSim
silently creates a misspelled property on write and reads it as 0.  The
measurement (:meth:`JSBSimAircraft.observe`) is the UAV's state vector of
:mod:`flightfaux.models.tactical_uav.state`.

A step reads the properties into an array (:meth:`pull`), converts them
(:func:`observe`), checks the flight (:func:`check`: crashed, departed, stalled),
clips the input to the limits (:func:`apply`), and writes the commands and runs
JSBSim (:meth:`push`).  The three middle parts are compiled kernels on a
:class:`AircraftState`, so a compiled loop runs them inside its one call a step.

Typical use::

    ac = JSBSimAircraft(altitude_m=1000.0, airspeed_mps=40.0)
    trim = ac.trim()
    ac.set_turbulence("light", seed=1)
    for _ in range(120):
        ac.apply(trim.controls)
        ac.advance()
    y = ac.observe().y
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import jsbsim
import numpy as np

from flightfaux.geodesy import metres_per_degree
from flightfaux.jit import kernel
from flightfaux.models.tactical_uav.parameters import TacticalUAV
from flightfaux.models.tactical_uav.state import STATE_NAMES, STATE_SIZE, StateIndex
from flightfaux.plants.base import OK, Observed, Plant

MODEL_NAME = "tactical_uav"
FT_M = 0.3048
LBF_N = 4.4482216152605
# Milspec (Dryden) turbulence, JSBSim's atmosphere/turb-type 3, by severity name.
TURBULENCE_SEVERITY = {"none": 0, "light": 3, "moderate": 4, "severe": 6}
# Below 2000 ft the Milspec intensity comes from the wind speed at 20 ft, W20 (MIL-F-8785C's
# low-altitude model, sigma_w = 0.1 W20): 15, 30 and 45 knots for light, moderate and severe,
# in JSBSim's round ft/s.  JSBSim's W20 is 0 unless set: no turbulence at all below 1000 ft.
TURBULENCE_W20_FPS = {"none": 0.0, "light": 25.0, "moderate": 50.0, "severe": 75.0}
_TURB_TYPE_MILSPEC = 3
# JSBSim's turbulence seeds: it hands the double it is set to to an int property and seeds
# minstd_rand0 (modulus 2^31 - 1) with that int, so 0 and 2^31 - 1 seed as 1 does, and a
# seed from 2^31 up overflows the int (to -2^31, seeding as 1 again).  These are the seeds it
# tells apart, each its own.
JSBSIM_SEED_MIN, JSBSIM_SEED_MAX = 1, 2 ** 31 - 2
_TRIM_FULL = 1


# (field, JSBSim property, factor to SI); north_m and east_m are derived from lat/lon.
_STATE_PROPERTIES = (
    (StateIndex.t_s, "simulation/sim-time-sec", 1.0),
    (StateIndex.u, "velocities/u-aero-fps", FT_M),
    (StateIndex.v, "velocities/v-aero-fps", FT_M),
    (StateIndex.w, "velocities/w-aero-fps", FT_M),
    (StateIndex.p, "velocities/p-rad_sec", 1.0),
    (StateIndex.q, "velocities/q-rad_sec", 1.0),
    (StateIndex.r, "velocities/r-rad_sec", 1.0),
    (StateIndex.phi, "attitude/phi-rad", 1.0),
    (StateIndex.theta, "attitude/theta-rad", 1.0),
    (StateIndex.psi, "attitude/psi-rad", 1.0),
    (StateIndex.h_m, "position/h-sl-meters", 1.0),
    (StateIndex.lat_deg, "position/lat-geod-deg", 1.0),
    (StateIndex.lon_deg, "position/long-gc-deg", 1.0),
    (StateIndex.alpha_rad, "aero/alpha-rad", 1.0),
    (StateIndex.beta_rad, "aero/beta-rad", 1.0),
    (StateIndex.airspeed_mps, "velocities/vt-fps", FT_M),
    (StateIndex.wind_north_mps, "atmosphere/total-wind-north-fps", FT_M),
    (StateIndex.wind_east_mps, "atmosphere/total-wind-east-fps", FT_M),
    (StateIndex.wind_down_mps, "atmosphere/total-wind-down-fps", FT_M),
    (StateIndex.thrust_n, "propulsion/engine/thrust-lbs", LBF_N),
)
_COMMAND_PROPERTIES = ("fcs/aileron-cmd-norm", "fcs/elevator-cmd-norm", "fcs/rudder-cmd-norm",
                       "fcs/throttle-cmd-norm")
# What a snapshot holds, and the initial-condition property that sets each again.
_SNAPSHOT_PROPERTIES = (
    ("position/lat-geod-deg", "ic/lat-geod-deg"), ("position/long-gc-deg", "ic/long-gc-deg"),
    ("position/h-sl-ft", "ic/h-sl-ft"), ("attitude/phi-rad", "ic/phi-rad"),
    ("attitude/theta-rad", "ic/theta-rad"), ("attitude/psi-rad", "ic/psi-true-rad"),
    ("velocities/u-fps", "ic/u-fps"), ("velocities/v-fps", "ic/v-fps"),
    ("velocities/w-fps", "ic/w-fps"), ("velocities/p-rad_sec", "ic/p-rad_sec"),
    ("velocities/q-rad_sec", "ic/q-rad_sec"), ("velocities/r-rad_sec", "ic/r-rad_sec"))
_OTHER_PROPERTIES = ("fcs/pitch-trim-cmd-norm", "fcs/aileron-pos-rad", "fcs/elevator-pos-rad",
                     "fcs/rudder-pos-rad", "atmosphere/turb-type",
                     "atmosphere/turbulence/milspec/severity", "simulation/randomseed",
                     "atmosphere/randomseed", "atmosphere/wind-north-fps",
                     "atmosphere/wind-east-fps", "atmosphere/wind-down-fps",
                     "atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps")
# JSBSim's cosine gust, in the order a gust writes them: the last one starts it.
_GUST_PROPERTIES = tuple(f"atmosphere/cosine-gust/{name}" for name in (
    "startup-duration-sec", "steady-duration-sec", "end-duration-sec", "magnitude-ft_sec", "frame",
    "X-velocity-ft_sec", "Y-velocity-ft_sec", "Z-velocity-ft_sec", "start"))
_GUST_FRAME_NED = 3  # JSBSim's gfLocal: the gust's X, Y, Z are north, east, down


def default_root() -> Path:
    """The folder holding aircraft/tactical_uav/tactical_uav.xml: the repository of this package."""
    root = Path(__file__).resolve().parents[2]
    if not (root / "aircraft" / MODEL_NAME / f"{MODEL_NAME}.xml").is_file():
        raise FileNotFoundError(
            f"aircraft/{MODEL_NAME}/{MODEL_NAME}.xml is not under {root}; pass root= the folder "
            "that holds aircraft/ (the flightfaux repository)")
    return root


@dataclass(frozen=True)
class TrimPoint:
    """A trimmed flight condition: angles in rad, surfaces in rad, thrust in N."""

    alpha_rad: float
    theta_rad: float
    da_rad: float
    de_rad: float
    dr_rad: float
    thrust_n: float

    @property
    def controls(self) -> np.ndarray:
        """[da_rad, de_rad, dr_rad, thrust_n], the order of :meth:`JSBSimAircraft.apply`."""
        return np.array([self.da_rad, self.de_rad, self.dr_rad, self.thrust_n])


# The limits aircraft/tactical_uav is written for: its normalised commands are these (the
# surfaces' +-1 and full throttle).  A flight may fly within narrower ones (``params``).
MODEL_LIMITS = TacticalUAV()
DEPARTURE_BANK_RAD = math.radians(80.0)
# The state's indices as module constants: compiled code reads ints, not class attributes.
_NORTH, _EAST, _LAT, _LON = StateIndex.north_m, StateIndex.east_m, StateIndex.lat_deg, StateIndex.lon_deg
_PSI, _PHI, _H, _V = StateIndex.psi, StateIndex.phi, StateIndex.h_m, StateIndex.airspeed_mps
# Statuses of the plant: why a flight cannot go on.
NOT_FINITE, CRASHED, DEPARTED, STALLED, STOPPED = range(1, 6)
_TWO_PI = 2.0 * math.pi


class AircraftState(NamedTuple):
    """The arrays the compiled parts of a step read and write."""

    raw: np.ndarray          # the property values of _STATE_PROPERTIES as read
    index: np.ndarray        # their places in the state vector
    scale: np.ndarray        # their factors to SI
    origin_deg: np.ndarray   # latitude, longitude of the start
    m_per_deg: np.ndarray    # metres per degree north and east there
    psi: np.ndarray          # [the unwrapped heading of the last observation]
    y: np.ndarray            # the last observation
    lo: np.ndarray           # limits of [da de dr thrust_n]
    hi: np.ndarray
    command_scale: np.ndarray  # SI input to JSBSim's normalised command
    command: np.ndarray      # the commands to write, normalised
    applied: np.ndarray      # the last input applied, SI
    stall_mps: float
    departure_bank_rad: float


@kernel(inline=True)
def remainder(x, y):
    """IEEE remainder, as math.remainder: x - n y, n the integer nearest x / y (exact)."""
    r = np.fmod(x, y)
    if abs(r) > 0.5 * y:
        r -= math.copysign(y, r)
    return r


@kernel(inline=True)
def observe(s):
    """The state vector from the properties read: SI units, psi continuous, north and east."""
    y = s.y
    for i in range(s.raw.size):
        y[s.index[i]] = s.scale[i] * s.raw[i]
    y[_NORTH] = (y[_LAT] - s.origin_deg[0]) * s.m_per_deg[0]
    y[_EAST] = (y[_LON] - s.origin_deg[1]) * s.m_per_deg[1]
    # JSBSim's psi lives in [0, 2 pi); a heading controller needs it continuous.
    s.psi[0] += remainder(y[_PSI] - s.psi[0], _TWO_PI)
    y[_PSI] = s.psi[0]
    return y  # the state's own array: the next observation overwrites it, not this step


@kernel(inline=True)
def check(s, y):
    """0, or why the flight cannot go on: not finite, crashed, departed (bank), stalled."""
    for v in y:
        if not math.isfinite(v):
            return NOT_FINITE
    if y[_H] <= 0.0:
        return CRASHED
    if abs(y[_PHI]) > s.departure_bank_rad:
        return DEPARTED
    if y[_V] < s.stall_mps:
        return STALLED
    return OK


@kernel(inline=True)
def apply(s, u, d):
    """The input within the limits (the state's own array: the next step overwrites it), and
    JSBSim's normalised commands for it."""
    applied = s.applied
    for i in range(u.size):
        applied[i] = np.minimum(np.maximum(u[i], s.lo[i]), s.hi[i])  # NaN stays NaN
        s.command[i] = applied[i] * s.command_scale[i]
    return applied, OK


class JSBSimAircraft(Plant):
    """The tactical UAV in JSBSim at a fixed step, still air until told otherwise.

    The constructor loads the model and sets the initial condition (level flight
    at ``airspeed_mps`` true airspeed, ``altitude_m`` above sea level, heading
    ``heading_deg``, over METU, Ankara unless ``latitude_deg``, ``longitude_deg``
    say otherwise); call :meth:`trim` before flying.  ``params`` are the
    :class:`TacticalUAV` values the model file is written for; a flight's own ``params``
    may narrow the limits the inputs are clipped to (MODEL_LIMITS' at most), as the
    thesis's weight set flies with 150 N of thrust.
    """

    params = TacticalUAV()

    names = STATE_NAMES
    input_names = ("aileron_rad", "elevator_rad", "rudder_rad", "thrust_cmd_n")

    def __init__(self, dt_s: float = 1.0 / 120.0, altitude_m: float = 1000.0,
                 airspeed_mps: float = 40.0, heading_deg: float = 0.0,
                 latitude_deg: float = 39.89, longitude_deg: float = 32.78,
                 root: str | os.PathLike | None = None, params: TacticalUAV | None = None):
        if not dt_s > 0:
            raise ValueError(f"JSBSimAircraft: dt_s must be positive, got {dt_s}")
        uav = self.params = self.params if params is None else params
        model = MODEL_LIMITS.controls_max
        if np.any(uav.controls_max > model):
            raise ValueError(f"JSBSimAircraft: limits {uav.controls_max.tolist()} beyond the model "
                             f"file's {model.tolist()} (aircraft/{MODEL_NAME} clips its commands "
                             "there)")
        if not uav.stall_speed_mps <= airspeed_mps <= uav.max_speed_mps:
            raise ValueError(f"JSBSimAircraft: airspeed_mps must be within the UAV's "
                             f"{uav.stall_speed_mps}-{uav.max_speed_mps} m/s, got {airspeed_mps}")
        if not -90.0 < latitude_deg < 90.0:
            raise ValueError(f"JSBSimAircraft: latitude_deg must be in (-90, 90), got {latitude_deg}")
        self._root = default_root() if root is None else Path(root)
        self.dt_s = float(dt_s)
        self._ic = (("ic/h-sl-ft", altitude_m / FT_M), ("ic/vt-fps", airspeed_mps / FT_M),
                    ("ic/gamma-deg", 0.0), ("ic/psi-true-deg", heading_deg),
                    ("ic/lat-geod-deg", latitude_deg), ("ic/long-gc-deg", longitude_deg))
        self._load()
        m_per_deg = metres_per_degree(latitude_deg, altitude_m)  # the level plane at the start
        # The unwrapped heading starts where the commands do (a heading of 250 deg is not -110).
        self._psi0_rad = math.radians(heading_deg)
        self.state = AircraftState(
            raw=np.zeros(len(_STATE_PROPERTIES)),
            index=np.array([i for i, _, _ in _STATE_PROPERTIES]),
            scale=np.array([k for _, _, k in _STATE_PROPERTIES]),
            origin_deg=np.array([latitude_deg, longitude_deg]), m_per_deg=np.array(m_per_deg),
            psi=np.array([self._psi0_rad]), y=np.zeros(STATE_SIZE),
            lo=np.array(uav.controls_min), hi=np.array(uav.controls_max),
            command_scale=1.0 / model, command=np.zeros(len(_COMMAND_PROPERTIES)),
            applied=np.zeros(len(_COMMAND_PROPERTIES)),
            stall_mps=uav.stall_speed_mps, departure_bank_rad=DEPARTURE_BANK_RAD)
        self.trim_point: TrimPoint | None = None
        self._turbulence: tuple[str, int] | None = None
        self._wind_ned_mps: tuple[float, float, float] | None = None
        self._gusts: tuple[tuple[int, tuple[float, ...]], ...] = ()  # (start step, values)
        self._gust_next = 0  # the index of the next gust to start

    def _load(self) -> None:
        """A fresh FGFDMExec of the model at the initial condition (nothing kept of an earlier one)."""
        root = self._root
        jsbsim.FGJSBBase().debug_lvl = 0   # before the FDM exists, or its banner prints
        fdm = jsbsim.FGFDMExec(str(root))
        if not fdm.load_model(MODEL_NAME):
            raise RuntimeError(f"JSBSim could not load aircraft/{MODEL_NAME}/{MODEL_NAME}.xml "
                               f"under {root}")
        fdm.disable_output()
        fdm.set_dt(self.dt_s)
        pm = fdm.get_property_manager()
        names = [name for _, name, _ in _STATE_PROPERTIES] + list(_COMMAND_PROPERTIES) + list(
            _OTHER_PROPERTIES) + list(_GUST_PROPERTIES) + [name for name, _ in _SNAPSHOT_PROPERTIES]
        missing = [name for name in names if pm.get_node(name) is None]
        if missing:
            raise RuntimeError(f"aircraft/{MODEL_NAME} lacks the JSBSim properties {missing}; "
                               "the model file and this wrapper disagree")
        self._fdm = fdm
        self._node = {name: pm.get_node(name) for name in names}
        self._getters = [self._node[name].get_double_value for _, name, _ in _STATE_PROPERTIES]
        self._setters = [self._node[name].set_double_value for name in _COMMAND_PROPERTIES]
        self._gust_setters = [self._node[name].set_double_value for name in _GUST_PROPERTIES]
        for name, value in self._ic:
            fdm[name] = value
        if not fdm.run_ic():
            raise RuntimeError(f"JSBSim rejected the initial condition {dict(self._ic)}")

    # ---- set-up ------------------------------------------------------------
    def trim(self) -> TrimPoint:
        """Trim in steady level flight (JSBSim's full trim) and hold the trim controls.

        Raises RuntimeError if JSBSim cannot trim.  Steady wind is reset by the
        trim: set it afterwards.
        """
        try:
            self._fdm["simulation/do_simple_trim"] = _TRIM_FULL
        except jsbsim.TrimFailureError as err:
            raise RuntimeError(
                "JSBSim could not trim the UAV at this airspeed and altitude; stay inside "
                f"{self.params.stall_speed_mps}-{self.params.max_speed_mps} m/s and check that "
                "the thrust and elevator limits allow level flight") from err
        node = self._node
        self.trim_point = TrimPoint(
            alpha_rad=self._fdm["aero/alpha-rad"], theta_rad=self._fdm["attitude/theta-rad"],
            da_rad=node["fcs/aileron-pos-rad"].get_double_value(),
            de_rad=node["fcs/elevator-pos-rad"].get_double_value(),
            dr_rad=node["fcs/rudder-pos-rad"].get_double_value(),
            thrust_n=node["propulsion/engine/thrust-lbs"].get_double_value() * LBF_N)
        # Hold the trim through the elevator command instead of the pitch-trim input.
        node["fcs/pitch-trim-cmd-norm"].set_double_value(0.0)
        self.apply(self.trim_point.controls)
        self._write_commands()
        return self.trim_point

    def set_turbulence(self, severity: str, seed: int) -> None:
        """Milspec (Dryden) turbulence: "none", "light", "moderate" or "severe", from ``seed``.

        The same seed gives the same turbulence history, and each seed from JSBSIM_SEED_MIN
        to JSBSIM_SEED_MAX its own (JSBSim takes others as one of these: refused); call after
        :meth:`trim`.
        """
        if severity not in TURBULENCE_SEVERITY:
            raise ValueError(f"set_turbulence: severity must be one of {list(TURBULENCE_SEVERITY)}, "
                             f"got {severity!r}")
        if (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))
                or not JSBSIM_SEED_MIN <= seed <= JSBSIM_SEED_MAX):
            raise ValueError(f"set_turbulence: seed must be an int from {JSBSIM_SEED_MIN} to "
                             f"{JSBSIM_SEED_MAX} (JSBSim flies others as one of these), "
                             f"got {seed!r}")
        self._turbulence = (severity, int(seed))
        node = self._node
        node["simulation/randomseed"].set_double_value(float(seed))
        node["atmosphere/randomseed"].set_double_value(float(seed))
        if self.jsbsim_seed != seed:  # as JSBSim holds it, read back
            raise RuntimeError(f"set_turbulence: JSBSim holds the seed {seed} as "
                               f"{self.jsbsim_seed}; this wrapper and JSBSim disagree")
        level = TURBULENCE_SEVERITY[severity]
        node["atmosphere/turb-type"].set_double_value(_TURB_TYPE_MILSPEC if level else 0)
        node["atmosphere/turbulence/milspec/severity"].set_double_value(level)
        node["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"].set_double_value(
            TURBULENCE_W20_FPS[severity])

    @property
    def jsbsim_seed(self) -> int | None:
        """The seed JSBSim's turbulence draws from, read back from JSBSim (None: no turbulence
        set, so nothing is drawn)."""
        if self._turbulence is None:
            return None
        return int(self._node["atmosphere/randomseed"].get_double_value())

    def set_steady_wind(self, north_mps: float, east_mps: float, down_mps: float) -> None:
        """Steady wind (the direction it blows towards, NED), in addition to any turbulence."""
        self._wind_ned_mps = (north_mps, east_mps, down_mps)
        for name, value in (("atmosphere/wind-north-fps", north_mps),
                            ("atmosphere/wind-east-fps", east_mps),
                            ("atmosphere/wind-down-fps", down_mps)):
            self._node[name].set_double_value(value / FT_M)

    def set_gusts(self, gusts) -> None:
        """Discrete gusts, each (start_s, duration_s, north_mps, east_mps, down_mps): the wind
        vector (NED, towards) as one 1-cosine pulse, MIL-F-8785C's discrete gust, in addition
        to any steady wind and turbulence.

        Each is JSBSim's cosine gust, rising over the first half of duration_s and falling
        over the second: tau after its start it adds 0.5 (1 - cos(2 pi tau / duration_s))
        times the vector.  A gust starts at step round(start_s / dt_s); JSBSim samples its
        profile from that step's run on, so the wind observed at t is the profile's at
        t - dt_s.  JSBSim flies one gust at a time and samples it up to duration_s, so a gust
        must start after the step where the one before ends.  Call before flying;
        :meth:`reset` keeps them.
        """
        dt, planned, end_k = self.dt_s, [], -1
        for gust in sorted(tuple(map(float, g)) for g in gusts):
            if len(gust) != 5 or not all(map(math.isfinite, gust)):
                raise ValueError("set_gusts: a gust is finite (start_s, duration_s, north_mps, "
                                 f"east_mps, down_mps), got {gust}")
            start_s, duration_s, *ned_mps = gust
            magnitude_mps = math.hypot(*ned_mps)
            if not (start_s >= 0 and duration_s > 0 and magnitude_mps > 0):
                raise ValueError("set_gusts: a gust needs start_s >= 0, duration_s > 0 and a "
                                 f"nonzero wind, got {gust}")
            k = round(start_s / dt)
            if k <= end_k:
                raise ValueError(f"set_gusts: the gust at {start_s:g} s starts before the one "
                                 "before it ends (JSBSim flies one gust at a time)")
            end_k = k + round(duration_s / dt)
            half_s = duration_s / 2.0
            planned.append((k, (half_s, 0.0, half_s, magnitude_mps / FT_M, _GUST_FRAME_NED,
                                *(v / FT_M for v in ned_mps), 1.0)))
        self._gusts, self._gust_next = tuple(planned), 0

    def _start_gusts(self, k: int, k_end: int) -> int:
        """Start the gust due at step k, before JSBSim runs the step; returns where the steps
        from k must stop for the next one: its start step, or k_end."""
        gusts, i = self._gusts, self._gust_next
        if i < len(gusts) and gusts[i][0] <= k:
            for set_value, value in zip(self._gust_setters, gusts[i][1]):
                set_value(value)
            i = self._gust_next = i + 1
        return min(k_end, gusts[i][0]) if i < len(gusts) else k_end

    # ---- the plant contract ----------------------------------------------------
    def observe(self) -> Observed:
        """The state vector (:mod:`flightfaux.models.tactical_uav.state`) after the last step.

        psi is unwrapped against the previous observation, so observe at least once per
        half turn (every step, in a flight loop).
        """
        self.pull()
        y = observe(self.state).copy()  # this observation's own: the next one reuses the array
        return Observed(y, y)

    def check(self, y: Observed) -> int:
        return check(self.state, y.y)

    def apply(self, u, d=None):
        """Take [da_rad, de_rad, dr_rad, thrust_n], clipped to the limits, for the next step;
        returns what is applied (and OK)."""
        applied, status = apply(self.state, np.asarray(u, dtype=float), d)
        return applied.copy(), status

    def advance(self) -> None:
        """JSBSim runs one step of dt_s with the inputs last applied, starting the gust due at
        this step (JSBSim's time over dt_s: the loop's step, as :meth:`run_block` counts)."""
        k = round(self._fdm.get_sim_time() / self.dt_s)
        self._start_gusts(k, k + 1)
        if self.push() != OK:
            raise RuntimeError("JSBSim stopped the simulation (fdm.run() returned False)")

    def failure(self, status: int) -> str:
        y = self.state.y
        return {NOT_FINITE: "state is not finite",
                CRASHED: f"crashed (h = {y[StateIndex.h_m]:.1f} m)",
                DEPARTED: f"departed (|phi| = {math.degrees(abs(y[StateIndex.phi])):.0f} deg > "
                          f"{math.degrees(DEPARTURE_BANK_RAD):.0f} deg)",
                STALLED: f"stalled (airspeed {y[StateIndex.airspeed_mps]:.1f} m/s < "
                         f"{self.params.stall_speed_mps:g} m/s)",
                STOPPED: "JSBSim stopped the simulation"}.get(status, super().failure(status))

    def kernels(self):
        return observe, check, apply, self.state

    def pull(self) -> int:
        self.state.raw[:] = [get() for get in self._getters]
        return OK

    def push(self) -> int:
        self._write_commands()
        return OK if self._fdm.run() else STOPPED

    def _write_commands(self) -> None:
        for set_value, value in zip(self._setters, self.state.command.tolist()):
            set_value(value)

    def run_block(self, step, parts, k0: int, k1: int) -> tuple[int, int]:
        """:meth:`Plant.run_block` in pieces that end where a gust starts: the gust is started
        between two pieces, so the inner loop (:meth:`_run_steps`) does nothing more a step."""
        k, status = k0, OK
        while k < k1 and status == OK:
            k, status = self._run_steps(step, parts, k, self._start_gusts(k, k1))
        return k, status

    def _run_steps(self, step, parts, k0: int, k1: int) -> tuple[int, int]:
        """Steps k0 ... k1 - 1 with the I/O written out: this is the flight's inner loop."""
        getters, run = self._getters, self._fdm.run
        set_aileron, set_elevator, set_rudder, set_throttle = self._setters
        raw = memoryview(self.state.raw)  # item by item, faster than raw[:] = [...]
        command, dt = self.state.command, self.dt_s
        for k in range(k0, k1):
            for i, get in enumerate(getters):
                raw[i] = get()
            status = step(k, k * dt, parts)
            if status:
                return k, status
            aileron, elevator, rudder, throttle = command.tolist()  # the order of _COMMAND_PROPERTIES
            set_aileron(aileron)
            set_elevator(elevator)
            set_rudder(rudder)
            set_throttle(throttle)
            if not run():
                return k + 1, STOPPED
        return k1, OK

    def reset(self) -> None:
        """Back to the initial condition, trimmed as before, with the same turbulence, wind and
        gusts."""
        # JSBSim's own reset keeps some state (its trim then starts elsewhere): load afresh.
        self._load()
        self.state.command[:] = 0.0
        self.state.psi[0] = self._psi0_rad
        self._gust_next = 0
        if self.trim_point is not None:
            self.trim()
        if self._turbulence is not None:
            self.set_turbulence(*self._turbulence)
        if self._wind_ned_mps is not None:
            self.set_steady_wind(*self._wind_ned_mps)

    def save(self) -> dict[str, float]:
        """The flight state: position, attitude, body velocities and rates, the commands."""
        snapshot = {name: self._node[name].get_double_value() for name, _ in _SNAPSHOT_PROPERTIES}
        snapshot.update(zip(_COMMAND_PROPERTIES, self.state.command.tolist()))
        snapshot["psi_unwrapped_rad"] = float(self.state.psi[0])
        snapshot["sim_time_s"] = self._fdm.get_sim_time()
        return snapshot

    def restore(self, snapshot: dict[str, float]) -> None:
        """Fly on from a saved flight state (:meth:`save`), through JSBSim's initial condition.

        What JSBSim keeps beyond the state (its integrators' history, the turbulence
        filters, a gust under way) is not restored, so a restored flight continues from the
        same state but not bit for bit as the first did; the steady wind is set again.
        """
        for name, ic in _SNAPSHOT_PROPERTIES:
            self._fdm[ic] = snapshot[name]
        if not self._fdm.run_ic():
            raise RuntimeError("JSBSim rejected the restored state")
        self._fdm.set_sim_time(snapshot["sim_time_s"])
        self.state.command[:] = [snapshot[name] for name in _COMMAND_PROPERTIES]
        self._write_commands()
        self.state.psi[0] = snapshot["psi_unwrapped_rad"]
        if self._wind_ned_mps is not None:
            self.set_steady_wind(*self._wind_ned_mps)

    @property
    def fdm(self) -> jsbsim.FGFDMExec:
        """The wrapped FGFDMExec, to read any property (``fdm[name]``); step through :meth:`advance`."""
        return self._fdm
