"""Flight figures in the style of the thesis's Figs. 7.3-7.19, drawn from the telemetry rows."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from flightfaux.telemetry.columns import INDEX
from flightfaux.telemetry.plots import plt

DEG = 180.0 / np.pi


def _pair(cmd_column: str, column: str, scale=1.0):
    """A command and its response on one subplot, as the thesis's figures pair them."""
    return [(cmd_column, scale, "Command", "k--"), (column, scale, "Response", "-")]


def _panel(rows, title, specs, path: Path):
    """specs: (ylabel, [(column, scale, label, style), ...]) per subplot."""
    t = rows[:, INDEX["t_s"]]
    fig, axes = plt.subplots(len(specs), 1, figsize=(7, 1.9 * len(specs) + 0.8), sharex=True,
                             squeeze=False)
    for ax, (ylabel, lines) in zip(axes[:, 0], specs):
        for col, scale, label, style in lines:
            ax.plot(t, rows[:, INDEX[col]] * scale, style, lw=1, label=label)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        if len(lines) > 1:
            ax.legend(fontsize=7, loc="best")
    axes[-1, 0].set_xlabel("Time (sec)")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path.name


def path_points(path: dict) -> tuple[np.ndarray, np.ndarray]:
    """North and east of a planned path (a summary's leg ``path``: a line or an arc), sampled."""
    if "line" in path:
        line = path["line"]
        s = np.array([0.0, line["length_m"]])
        return (line["from_m"][0] + s * np.cos(line["course_rad"]),
                line["from_m"][1] + s * np.sin(line["course_rad"]))
    arc = path["arc"]
    angle = arc["start_rad"] + arc["direction"] * np.linspace(0.0, arc["angle_rad"], 181)
    return (arc["centre_m"][0] + arc["radius_m"] * np.cos(angle),
            arc["centre_m"][1] + arc["radius_m"] * np.sin(angle))


def write_flight_figures(rows: np.ndarray, out_dir: Path | str, title: str,
                         paths=()) -> list[str]:
    """Write the PNGs into ``out_dir``; returns their file names.  ``paths``: a mission's
    planned paths, drawn under the ground track (None for a leg not flown)."""
    out = Path(out_dir)
    files = []
    fig, ax = plt.subplots(figsize=(6, 5.5))
    planned = [path_points(p) for p in paths if p is not None]
    for i, (north, east) in enumerate(planned):
        ax.plot(east, north, "k--", lw=0.8, label="planned path" if i == 0 else None)
    ax.plot(rows[:, INDEX["east_m"]], rows[:, INDEX["north_m"]], lw=1,
            label="flown" if planned else None)
    if planned:
        ax.legend(fontsize=7, loc="best")
    ax.set_xlabel("East, Y (m)")
    ax.set_ylabel("North, X (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.set_title(f"{title}: XY position")
    fig.tight_layout()
    fig.savefig(out / "xy_track.png", dpi=110)
    plt.close(fig)
    files.append("xy_track.png")
    files.append(_panel(rows, f"{title}: altitude", [
        ("h (m)", _pair("h_cmd_m", "h_m", 1))],
        out / "altitude.png"))
    files.append(_panel(rows, f"{title}: Euler angles", [
        ("phi (deg)", _pair("phi_cmd_rad", "phi_rad", DEG)),
        ("theta (deg)", _pair("theta_cmd_rad", "theta_rad", DEG)),
        ("psi (deg)", _pair("psi_cmd_rad", "psi_rad", DEG))],
        out / "euler_angles.png"))
    files.append(_panel(rows, f"{title}: angle of attack and sideslip", [
        ("alpha (deg)", [("alpha_rad", DEG, "alpha", "-")]),
        ("beta (deg)", [("beta_rad", DEG, "beta", "-")])], out / "alpha_beta.png"))
    files.append(_panel(rows, f"{title}: linear velocities", [
        ("u (m/s)", _pair("u_cmd_mps", "u_mps", 1)),
        ("v (m/s)", _pair("v_cmd_mps", "v_mps", 1)),
        ("w (m/s)", _pair("w_cmd_mps", "w_mps", 1))],
        out / "velocities.png"))
    files.append(_panel(rows, f"{title}: angular rates", [
        ("p (deg/s)", _pair("p_cmd_radps", "p_radps", DEG)),
        ("q (deg/s)", _pair("q_cmd_radps", "q_radps", DEG)),
        ("r (deg/s)", _pair("r_cmd_radps", "r_radps", DEG))],
        out / "rates.png"))
    files.append(_panel(rows, f"{title}: control surfaces and thrust", [
        ("da (deg)", [("aileron_rad", DEG, "aileron", "-")]),
        ("de (deg)", [("elevator_rad", DEG, "elevator", "-")]),
        ("dr (deg)", [("rudder_rad", DEG, "rudder", "-")]),
        ("T (N)", [("thrust_n", 1, "thrust", "-")])], out / "surfaces_thrust.png"))
    files.append(_panel(rows, f"{title}: wind", [
        ("north (m/s)", [("wind_north_mps", 1, "north", "-")]),
        ("east (m/s)", [("wind_east_mps", 1, "east", "-")]),
        ("down (m/s)", [("wind_down_mps", 1, "down", "-")])], out / "wind.png"))
    return files
