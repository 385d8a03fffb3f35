"""The one loop for the benchmark plants: truth + policy on integer ticks.

Each tick k: measure y_k, ask the policy for u_k, record, advance the truth.
Riccati failures, non-finite or diverging states and Ctrl-C end the run early
with ``failure`` set; what was computed before is kept.  The same loop advances a
batch of runs (x0 of shape (B, n)) with stacked arrays, point by point as they
would run alone (see :func:`simulate`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from flightfaux.control.policy import Observation, Policy
from flightfaux.models.base import PseudoLinearModel
from flightfaux.riccati import RiccatiError
from flightfaux.sim.trajectory import Trajectory
from flightfaux.stacked import matvec

Signal = Callable[[float], np.ndarray]


def simulate(truth: PseudoLinearModel, policy: Policy, x0, *, steps: int, dt: float | None = None,
             command: Signal | None = None, disturbance: Signal | None = None,
             measure: Callable[[np.ndarray], np.ndarray] | None = None,
             full_state: bool = True, divergence: float = 1e8) -> Trajectory | list[Trajectory]:
    """Run ``steps`` control steps of ``policy`` on ``truth`` from ``x0``.

    A discrete (Euler) ``truth`` steps with its own Ts; a continuous one needs
    ``dt`` and is integrated with RK4 between control updates.  ``measure(x)``
    gives y (default C(x) x); ``full_state=False`` hides x from the policy.
    ``command(t)`` and ``disturbance(t)`` give r and d; both reach the policy
    (disturbances are measured in the thesis's tracking laws) and d the truth.

    ``x0`` of shape (n,) gives one Trajectory.  A stack of shape (B, n) runs B points
    through this same loop with stacked arrays and gives a list of B Trajectories:
    ``truth``, ``policy`` (with its state started as a stack) and ``measure`` then
    broadcast over the leading axis, and the policy is ``batchable``.  A point
    whose control or state stops being finite, or that diverges, leaves the batch
    with its own failure and the others go on.  A RiccatiError names no point, so a
    batch raises it (run the points one at a time to see which).  A batch records
    no diagnostics: the policy's are scalars of a whole step.
    """
    if truth.is_discrete:
        if dt is not None and dt != truth.discrete_dt:
            raise ValueError(f"dt = {dt} disagrees with the discrete plant's Ts = {truth.discrete_dt}")
        dt = truth.discrete_dt
    elif not (dt and dt > 0):
        raise ValueError("a continuous plant needs dt > 0")
    if steps < 1:
        raise ValueError(f"steps must be >= 1, got {steps}")
    x = np.array(x0, dtype=float)
    if x.ndim not in (1, 2) or x.shape[-1] != truth.n:
        raise ValueError(f"x0 must have shape ({truth.n},), or (B, {truth.n}) for a batch, for "
                         f"{truth.name}; got shape {x.shape}")
    batched = x.ndim == 2
    if batched and not policy.batchable:
        raise ValueError(f"{type(policy).__name__} cannot run a batch; "
                         f"simulate its points one at a time")
    size = x.shape[0] if batched else 1
    measure = measure or (lambda s: matvec(truth.C(s), s))
    policy.reset()

    live = np.arange(size)  # the points still running
    n_steps = np.full(size, steps)  # the steps each point completed
    failures: list[str | None] = [None] * size

    def stop(bad, k: int, why: str):
        """End the points flagged in ``bad`` after k steps; the rows to keep, or None if none is left."""
        nonlocal live
        bad = np.atleast_1d(bad)
        for i in live[bad]:
            n_steps[i], failures[i] = k, why
        keep = ~bad
        if not keep.any():
            return None
        live = live[keep]
        policy.select(keep)
        return keep

    def full(a):  # a row of every point: NaN for those that have left the batch
        if len(live) == size:
            return a
        out = np.full((size,) + a.shape[1:], np.nan)
        out[live] = a
        return out

    X, U, Y, R, Z, D, diag = [x.copy()], [], [], [], [], [], {}
    for k in range(steps):
        t = k * dt
        r = None if command is None else np.atleast_1d(command(t)).astype(float)
        d = None if disturbance is None else np.atleast_1d(disturbance(t)).astype(float)
        y = np.atleast_1d(measure(x))
        try:
            u = np.atleast_1d(policy(Observation(k, t, y, x if full_state else None, r, d)))
        except RiccatiError as exc:
            if batched:
                raise
            stop(True, k, f"t = {t:g}: {exc}")
            break
        except KeyboardInterrupt:
            stop(np.ones(len(live), dtype=bool), k, f"t = {t:g}: interrupted")
            break
        bad = ~np.all(np.isfinite(u), axis=-1)
        if bad.any():
            keep = stop(bad, k, f"t = {t:g}: control is not finite")
            if keep is None:
                break
            x, y, u = x[keep], y[keep], u[keep]
        x_next = truth.step(x, u, d, t, dt)
        U.append(full(u))
        Y.append(full(y))
        if r is not None:
            R.append(r)
            Z.append(full(r - matvec(truth.H, x)))
        if d is not None:
            D.append(d)
        if not batched:
            for name, value in policy.diagnostics().items():
                diag.setdefault(name, []).append(value)
        x = x_next
        X.append(full(x))
        bad = ~np.all(np.isfinite(x), axis=-1)
        if bad.any():
            keep = stop(bad, k + 1, f"t = {(k + 1) * dt:g}: state is not finite")
            if keep is None:
                break
            x = x[keep]
        bad = np.max(np.abs(x), axis=-1) > divergence
        if bad.any():
            keep = stop(bad, k + 1, f"t = {(k + 1) * dt:g}: state diverged (|x| > {divergence:g})")
            if keep is None:
                break
            x = x[keep]

    def rows(rows, width):  # (steps, point, width)
        return np.array(rows, dtype=float).reshape(len(rows), size, width)

    def own(a):  # a point's rows as an array of its own: sums over a strided view round otherwise
        return np.ascontiguousarray(a)

    Xs, Us, Ys = rows(X, truth.n), rows(U, truth.m), rows(Y, Y[0].shape[-1] if Y else 0)
    Zs = rows(Z, Z[0].shape[-1]) if Z else None
    Rs = np.array(R, dtype=float).reshape(len(R), -1) if R else None
    Ds = np.array(D, dtype=float).reshape(len(D), -1) if D else None
    runs = []
    for i, k in enumerate(n_steps):
        runs.append(Trajectory(
            t=np.arange(k + 1) * float(dt), x=own(Xs[:k + 1, i]), u=own(Us[:k, i]),
            y=own(Ys[:k, i]), dt=float(dt), discrete=truth.is_discrete,
            state_names=tuple(truth.state_names), input_names=tuple(truth.input_names),
            r=Rs[:k] if R and k else None, z=own(Zs[:k, i]) if Z and k else None,
            d=Ds[:k] if D and k else None,
            diagnostics={name: np.array(v) for name, v in diag.items()}, failure=failures[i]))
    return runs if batched else runs[0]
