"""The UAV's measured state: the vector a flight controller reads each step (SI units, radians).

The JSBSim plant produces it; the autopilot, the references and the recorders read it
by these indices.  ``state[X_IN]`` is the inner-loop state [u v w p q r] and
``state[X_OUT]`` the outer-loop state [phi theta psi h] of thesis Chapter 7.
"""

from __future__ import annotations


class StateIndex:
    """Positions in the measured state.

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
    psi = 9             # unwrapped: continuous through turns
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


#: Column names of the measured state, in index order (the telemetry's names for them).
STATE_NAMES = ("t_s", "u_mps", "v_mps", "w_mps", "p_radps", "q_radps", "r_radps", "phi_rad",
               "theta_rad", "psi_rad", "h_m", "north_m", "east_m", "lat_deg", "lon_deg",
               "alpha_rad", "beta_rad", "airspeed_mps", "wind_north_mps", "wind_east_mps",
               "wind_down_mps", "thrust_n")
STATE_SIZE = len(STATE_NAMES)
X_IN = slice(StateIndex.u, StateIndex.r + 1)
X_OUT = slice(StateIndex.phi, StateIndex.h_m + 1)
