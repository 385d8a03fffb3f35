"""The thesis UAV flown in JSBSim (aircraft/tactical_uav), wrapped for a fixed-step flight loop.

One :class:`JSBSimAircraft` owns one ``jsbsim.FGFDMExec``.  Property nodes are
looked up once, at construction, and every name is checked then, because JSBSim
silently creates a misspelled property on write and reads it as 0.
:meth:`JSBSimAircraft.state` returns a flat float array indexed by
:class:`StateIndex`; ``state[X_IN]`` is the inner-loop state [u v w p q r] and
``state[X_OUT]`` the outer-loop state [phi theta psi h] of thesis Chapter 7.

Typical use::

    ac = JSBSimAircraft(altitude_m=1000.0, airspeed_mps=40.0)
    trim = ac.trim()
    ac.set_turbulence("light", seed=1)
    for _ in range(120):
        ac.apply(*trim.controls)
        ac.step()
    s = ac.state()
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import jsbsim
import numpy as np

from flightfaux.models.tactical_uav.parameters import TacticalUAV

MODEL_NAME = "tactical_uav"
FT_M = 0.3048
LBF_N = 4.4482216152605
_WGS84_A_M = 6378137.0
_WGS84_E2 = 6.69437999014e-3
# Milspec (Dryden) turbulence, JSBSim's atmosphere/turb-type 3, by severity name.
TURBULENCE_SEVERITY = {"none": 0, "light": 3, "moderate": 4, "severe": 6}
_TURB_TYPE_MILSPEC = 3
_TRIM_FULL = 1


class StateIndex:
    """Positions in the array :meth:`JSBSimAircraft.state` returns (SI units, radians).

    Plain ints, not an IntEnum: numpy takes an int index directly and an IntEnum through
    a slow path, and a flight loop indexes the state a dozen times a step.
    """

    t_s = 0
    u = 1               # body velocity relative to the air mass, m/s
    v = 2
    w = 3
    p = 4               # body rates, rad/s
    q = 5
    r = 6
    phi = 7             # Euler angles, rad
    theta = 8
    psi = 9             # unwrapped: continuous through turns, starting in (-pi, pi]
    h_m = 10            # altitude above sea level
    north_m = 11        # from the start point, on the local level plane
    east_m = 12
    lat_deg = 13
    lon_deg = 14
    alpha_rad = 15
    beta_rad = 16
    airspeed_mps = 17   # true airspeed
    wind_north_mps = 18  # total wind (steady + turbulence), NED
    wind_east_mps = 19
    wind_down_mps = 20
    thrust_n = 21


STATE_SIZE = 22
X_IN = slice(StateIndex.u, StateIndex.r + 1)
X_OUT = slice(StateIndex.phi, StateIndex.h_m + 1)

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
_OTHER_PROPERTIES = ("fcs/pitch-trim-cmd-norm", "fcs/aileron-pos-rad", "fcs/elevator-pos-rad",
                     "fcs/rudder-pos-rad", "atmosphere/turb-type",
                     "atmosphere/turbulence/milspec/severity", "simulation/randomseed",
                     "atmosphere/randomseed", "atmosphere/wind-north-fps",
                     "atmosphere/wind-east-fps", "atmosphere/wind-down-fps")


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


class JSBSimAircraft:
    """The tactical UAV in JSBSim at a fixed step, still air until told otherwise.

    The constructor loads the model and sets the initial condition (level flight
    at ``airspeed_mps`` true airspeed, ``altitude_m`` above sea level, heading
    ``heading_deg``, over METU, Ankara unless ``latitude_deg``, ``longitude_deg``
    say otherwise); call :meth:`trim` before flying.  ``params`` are the
    :class:`TacticalUAV` values the model file is written for (limits, thrust).
    """

    params = TacticalUAV()

    def __init__(self, dt_s: float = 1.0 / 120.0, altitude_m: float = 1000.0,
                 airspeed_mps: float = 40.0, heading_deg: float = 0.0,
                 latitude_deg: float = 39.89, longitude_deg: float = 32.78,
                 root: str | os.PathLike | None = None):
        if not dt_s > 0:
            raise ValueError(f"JSBSimAircraft: dt_s must be positive, got {dt_s}")
        P = self.params
        if not P.stall_speed_mps <= airspeed_mps <= P.max_speed_mps:
            raise ValueError(f"JSBSimAircraft: airspeed_mps must be within the UAV's "
                             f"{P.stall_speed_mps}-{P.max_speed_mps} m/s, got {airspeed_mps}")
        if not -90.0 < latitude_deg < 90.0:
            raise ValueError(f"JSBSimAircraft: latitude_deg must be in (-90, 90), got {latitude_deg}")
        root = default_root() if root is None else Path(root)
        jsbsim.FGJSBBase().debug_lvl = 0   # before the FDM exists, or its banner prints
        fdm = jsbsim.FGFDMExec(str(root))
        if not fdm.load_model(MODEL_NAME):
            raise RuntimeError(f"JSBSim could not load aircraft/{MODEL_NAME}/{MODEL_NAME}.xml "
                               f"under {root}")
        fdm.disable_output()
        fdm.set_dt(dt_s)
        self._fdm = fdm
        self.dt_s = float(dt_s)

        pm = fdm.get_property_manager()
        names = [name for _, name, _ in _STATE_PROPERTIES] + list(_COMMAND_PROPERTIES) + list(
            _OTHER_PROPERTIES)
        missing = [name for name in names if pm.get_node(name) is None]
        if missing:
            raise RuntimeError(f"aircraft/{MODEL_NAME} lacks the JSBSim properties {missing}; "
                               "the model file and this wrapper disagree")
        self._node = {name: pm.get_node(name) for name in names}
        self._state_nodes = [self._node[name] for _, name, _ in _STATE_PROPERTIES]
        self._state_index = np.array([i for i, _, _ in _STATE_PROPERTIES])
        self._state_scale = np.array([k for _, _, k in _STATE_PROPERTIES])
        self._command_nodes = [self._node[name] for name in _COMMAND_PROPERTIES]
        self._command_scale = 1.0 / P.controls_max

        for name, value in (("ic/h-sl-ft", altitude_m / FT_M), ("ic/vt-fps", airspeed_mps / FT_M),
                            ("ic/gamma-deg", 0.0), ("ic/psi-true-deg", heading_deg),
                            ("ic/lat-geod-deg", latitude_deg), ("ic/long-gc-deg", longitude_deg)):
            fdm[name] = value
        if not fdm.run_ic():
            raise RuntimeError("JSBSim rejected the initial condition "
                               f"(altitude_m={altitude_m}, airspeed_mps={airspeed_mps})")
        # Local level plane at the start: metres per degree north and east (WGS84 radii).
        lat0 = math.radians(latitude_deg)
        den = 1.0 - _WGS84_E2 * math.sin(lat0) ** 2
        self._origin_deg = (latitude_deg, longitude_deg)
        self._m_per_deg = (math.radians(_WGS84_A_M * (1.0 - _WGS84_E2) / den ** 1.5 + altitude_m),
                           math.radians(_WGS84_A_M / math.sqrt(den) + altitude_m) * math.cos(lat0))
        self._psi_rad = math.remainder(math.radians(heading_deg), 2.0 * math.pi)
        self.trim_point: TrimPoint | None = None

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
        self.apply(*self.trim_point.controls)
        return self.trim_point

    def set_turbulence(self, severity: str, seed: int) -> None:
        """Milspec (Dryden) turbulence: "none", "light", "moderate" or "severe", from ``seed``.

        The same seed gives the same turbulence history; call after :meth:`trim`.
        """
        if severity not in TURBULENCE_SEVERITY:
            raise ValueError(f"set_turbulence: severity must be one of {list(TURBULENCE_SEVERITY)}, "
                             f"got {severity!r}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"set_turbulence: seed must be a non-negative int, got {seed!r}")
        node = self._node
        node["simulation/randomseed"].set_double_value(float(seed))
        node["atmosphere/randomseed"].set_double_value(float(seed))
        level = TURBULENCE_SEVERITY[severity]
        node["atmosphere/turb-type"].set_double_value(_TURB_TYPE_MILSPEC if level else 0)
        node["atmosphere/turbulence/milspec/severity"].set_double_value(level)

    def set_steady_wind(self, north_mps: float, east_mps: float, down_mps: float) -> None:
        """Steady wind (the direction it blows towards, NED), in addition to any turbulence."""
        for name, value in (("atmosphere/wind-north-fps", north_mps),
                            ("atmosphere/wind-east-fps", east_mps),
                            ("atmosphere/wind-down-fps", down_mps)):
            self._node[name].set_double_value(value / FT_M)

    # ---- the loop ------------------------------------------------------------
    def apply(self, da_rad: float, de_rad: float, dr_rad: float, thrust_n: float) -> np.ndarray:
        """Command the surfaces (rad) and thrust (N), clipped to the limits; returns what was applied."""
        P = self.params
        applied = np.clip(np.array([da_rad, de_rad, dr_rad, thrust_n], dtype=float),
                          P.controls_min, P.controls_max)
        for node, value in zip(self._command_nodes, applied * self._command_scale):
            node.set_double_value(value)
        return applied

    def step(self) -> None:
        """Advance JSBSim by one step of dt_s with the controls last applied."""
        if not self._fdm.run():
            raise RuntimeError("JSBSim stopped the simulation (fdm.run() returned False)")

    def state(self) -> np.ndarray:
        """The current state as a new float array indexed by :class:`StateIndex`.

        psi is unwrapped against the previous call, so call this at least once per
        half turn (every step, in a flight loop).
        """
        out = np.empty(STATE_SIZE)
        out[self._state_index] = self._state_scale * np.fromiter(
            (node.get_double_value() for node in self._state_nodes), float, len(self._state_nodes))
        out[StateIndex.north_m] = (out[StateIndex.lat_deg] - self._origin_deg[0]) * self._m_per_deg[0]
        out[StateIndex.east_m] = (out[StateIndex.lon_deg] - self._origin_deg[1]) * self._m_per_deg[1]
        # JSBSim's psi lives in [0, 2 pi); a heading controller needs it continuous.
        self._psi_rad += math.remainder(out[StateIndex.psi] - self._psi_rad, 2.0 * math.pi)
        out[StateIndex.psi] = self._psi_rad
        return out

    @property
    def fdm(self) -> jsbsim.FGFDMExec:
        """The wrapped FGFDMExec, to read any property (``fdm[name]``); step through :meth:`step`."""
        return self._fdm
