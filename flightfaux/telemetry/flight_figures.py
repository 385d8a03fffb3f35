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


def write_flight_figures(rows: np.ndarray, out_dir: Path | str, title: str) -> list[str]:
    """Write the PNGs into ``out_dir``; returns their file names."""
    out = Path(out_dir)
    files = []
    fig, ax = plt.subplots(figsize=(6, 5.5))
    ax.plot(rows[:, INDEX["east_m"]], rows[:, INDEX["north_m"]], lw=1)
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
