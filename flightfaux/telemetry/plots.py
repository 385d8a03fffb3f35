"""Figures in the style of the thesis's: stacked time histories, Pareto curves, log-norm plots.

Only reads data; never changes what it draws.  Uses matplotlib's Agg backend so
it runs headless.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from flightfaux.sim.trajectory import Trajectory  # noqa: E402


def _finish(fig, ax, title: str, xlabel: str, ylabel: str):
    """Labels, grid, legend and title of a single-axes figure."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    return fig


def _time_axis(traj: Trajectory, n: int):
    if traj.discrete:
        return np.arange(n), "Time step (k)"
    return traj.t[:n], "Time (sec)"


def states(trajs: dict[str, Trajectory], title: str, command_row: int | None = None):
    """One subplot per state, one line per variant; the command drawn on ``command_row``."""
    first = next(iter(trajs.values()))
    n = first.x.shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(7, 1.6 * n + 1), sharex=True, squeeze=False)
    for label, tr in trajs.items():
        k, xlabel = _time_axis(tr, tr.x.shape[0])
        for i in range(n):
            axes[i, 0].plot(k, tr.x[:, i], label=label, lw=1)
    if command_row is not None and first.r is not None:
        k, _ = _time_axis(first, first.r.shape[0])
        axes[command_row, 0].plot(k, first.r[:, 0], "k--", lw=1, label="Command")
    for i, name in enumerate(first.state_names):
        axes[i, 0].set_ylabel(name)
        axes[i, 0].grid(alpha=0.3)
    axes[-1, 0].set_xlabel(_time_axis(first, 1)[1])
    axes[0, 0].legend(fontsize=7, ncol=min(5, len(trajs) + 1))
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def inputs(trajs: dict[str, Trajectory], title: str, error: bool = False):
    """Control input u (and ln |z|, the thesis's "log |z|", when ``error``) per variant."""
    first = next(iter(trajs.values()))
    rows = first.u.shape[1] + (1 if error else 0)
    fig, axes = plt.subplots(rows, 1, figsize=(7, 2.2 * rows + 0.6), sharex=True, squeeze=False)
    for label, tr in trajs.items():
        k, xlabel = _time_axis(tr, tr.u.shape[0])
        for j in range(tr.u.shape[1]):
            axes[j, 0].plot(k, tr.u[:, j], label=label, lw=1)
        if error and tr.z is not None:
            with np.errstate(divide="ignore"):  # an exact zero error plots as -inf, i.e. not at all
                axes[-1, 0].plot(k, np.log(np.abs(tr.z[:, 0])), label=label, lw=1)
    for j, name in enumerate(first.input_names):
        axes[j, 0].set_ylabel(name)
    if error:
        axes[-1, 0].set_ylabel("ln |z|")
    for ax in axes[:, 0]:
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel(_time_axis(first, 1)[1])
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def pareto(curves: dict[str, tuple[np.ndarray, np.ndarray]], title: str, log: bool = True):
    """Js against Jc, one curve per variant: ``curves[label] = (Jc, Js)``."""
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for label, (Jc, Js) in curves.items():
        ax.plot(Jc, Js, "o-", ms=3, label=label)
    if log:
        ax.set_xscale("log")
        ax.set_yscale("log")
    ax.set_xlabel("Control cost Jc")
    ax.set_ylabel("State cost Js")
    ax.grid(alpha=0.3, which="both")
    if curves:  # a sweep in which no point converged has no curve to name
        ax.legend(fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    return fig


def series(t, curves: dict[str, np.ndarray], title: str, ylabel: str, xlabel: str = "Time (sec)"):
    """Generic curves against a common axis (e.g. ln ||P(t) - P||, spectral abscissa)."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for label, y in curves.items():
        ax.plot(t[: len(y)], y, label=label, lw=1)
    return _finish(fig, ax, title, xlabel, ylabel)


def phase(trajs: dict[str, Trajectory], title: str, i: int = 0, j: int = 1):
    """Phase portrait: state j against state i, one line per variant (start marked)."""
    first = next(iter(trajs.values()))
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for label, tr in trajs.items():
        (line,) = ax.plot(tr.x[:, i], tr.x[:, j], label=label, lw=1)
        ax.plot(tr.x[0, i], tr.x[0, j], "o", ms=4, color=line.get_color())
    return _finish(fig, ax, title, first.state_names[i], first.state_names[j])


def outcome_grid(X, Y, ok, title: str, xlabel: str, ylabel: str, paths=None):
    """Grid points marked "o" where a run succeeded and "x" where not (domain-of-attraction and
    amplitude/frequency maps); ``paths`` (optional arrays of (x, y) rows) are drawn beneath."""
    X, Y, ok = np.asarray(X), np.asarray(Y), np.asarray(ok, dtype=bool)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for path in paths or ():
        ax.plot(path[:, 0], path[:, 1], color="0.7", lw=0.6)
    ax.plot(X[ok], Y[ok], "o", color="tab:blue", ms=5, label="converged")
    ax.plot(X[~ok], Y[~ok], "x", color="tab:red", ms=7, label="not converged")
    return _finish(fig, ax, title, xlabel, ylabel)
