"""The telemetry of a flight: one row per sample, these columns, SI units in the names.

Every sink (CSV, MAVLink, Rerun, figures, replay) reads rows in this layout, so
a column is named once here.
"""

from __future__ import annotations

FLIGHT_COLUMNS: tuple[str, ...] = (
    "t_s",
    "north_m", "east_m", "h_m", "lat_deg", "lon_deg",
    "u_mps", "v_mps", "w_mps", "p_radps", "q_radps", "r_radps",
    "phi_rad", "theta_rad", "psi_rad", "alpha_rad", "beta_rad", "airspeed_mps",
    "aileron_rad", "elevator_rad", "rudder_rad", "thrust_n",
    "phi_cmd_rad", "theta_cmd_rad", "psi_cmd_rad", "h_cmd_m",
    "u_cmd_mps", "v_cmd_mps", "w_cmd_mps", "p_cmd_radps", "q_cmd_radps", "r_cmd_radps",
    "airspeed_cmd_mps",
    "wind_north_mps", "wind_east_mps", "wind_down_mps",
    # controller internals
    "P_in_norm", "P_out_norm", "K_in_norm", "K_out_norm", "riccati_failures", "saturated",
)

INDEX: dict[str, int] = {name: i for i, name in enumerate(FLIGHT_COLUMNS)}
