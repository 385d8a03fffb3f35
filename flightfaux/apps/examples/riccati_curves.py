"""Chapter 2's BPRE as a tabulated law, and a control step short enough for the fastest
closed-loop pole.

The BPRE solution (2.20) is tabulated once per run from
:func:`flightfaux.riccati.bpre_closed_form` (one ARE solve for all times).
"""

from __future__ import annotations

import numpy as np

from flightfaux import riccati


def bpre_schedule(A, B, R1, R2, Pf, tf: float, dt: float):
    """schedule(t) -> P(t) of (2.20) tabulated at t = k dt, k = 0 .. tf/dt, for RiccatiLaw."""
    steps = round(tf / dt)
    if not np.isclose(steps * dt, tf):
        raise ValueError(f"tf = {tf} must be a whole number of steps dt = {dt}")
    table = riccati.bpre_closed_form(A, B, R1, R2, Pf, dt * np.arange(steps + 1), tf)

    def schedule(t: float) -> np.ndarray:
        k = round(t / dt)
        if not (0 <= k <= steps and np.isclose(k * dt, t)):
            raise ValueError(f"the BPRE schedule is tabulated at t = k dt in [0, {tf}], "
                             f"got t = {t}")
        return table[k]

    return schedule


def sampled_loop_step(A, B, R2, Ps, dt_max: float) -> float:
    """The largest dt_max / 2^j with dt * rho(A - S P) <= 1 for every P in ``Ps``.

    A controller samples x and holds u = -R2^-1 B^T P x for dt.  For a pole
    lambda of A_cl = A - S P much faster than the open loop, the held input
    makes the sampled loop behave like Euler's method on it, x_{k+1} ~ (1 + dt
    lambda) x_k: divergent once dt |lambda| > 2 and inaccurate well before.
    An FPRE started from a large P0 (P0 = P + I with R2 = 0.1 on the pendulum:
    |lambda| = 262 1/s) has such a pole at first, so the step is chosen from
    the P values the run will pass through.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    S = B @ np.linalg.solve(np.atleast_2d(R2), B.T)
    rho = max(np.max(np.abs(np.linalg.eigvals(A - S @ np.asarray(P, dtype=float)))) for P in Ps)
    dt = float(dt_max)
    while dt * rho > 1.0:
        dt /= 2
    return dt
