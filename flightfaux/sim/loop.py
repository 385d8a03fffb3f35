"""The one loop for the benchmark plants: truth + policy on integer ticks.

Each tick k: measure y_k, ask the policy for u_k, record, advance the truth.
Riccati failures, non-finite or diverging states and Ctrl-C end the run early
with ``failure`` set; what was computed before is kept.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from flightfaux.control.policy import Observation, Policy
from flightfaux.models.base import PseudoLinearModel
from flightfaux.riccati import RiccatiError
from flightfaux.sim.trajectory import Trajectory

Signal = Callable[[float], np.ndarray]


def simulate(truth: PseudoLinearModel, policy: Policy, x0, *, steps: int, dt: float | None = None,
             command: Signal | None = None, disturbance: Signal | None = None,
             measure: Callable[[np.ndarray], np.ndarray] | None = None,
             full_state: bool = True, divergence: float = 1e8) -> Trajectory:
    """Run ``steps`` control steps of ``policy`` on ``truth`` from ``x0``.

    A discrete (Euler) ``truth`` steps with its own Ts; a continuous one needs
    ``dt`` and is integrated with RK4 between control updates.  ``measure(x)``
    gives y (default C(x) x); ``full_state=False`` hides x from the policy.
    ``command(t)`` and ``disturbance(t)`` give r and d; both reach the policy
    (disturbances are measured in the thesis's tracking laws) and d the truth.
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
    if x.shape != (truth.n,):
        raise ValueError(f"x0 must have {truth.n} entries for {truth.name}, got shape {x.shape}")
    measure = measure or (lambda s: truth.C(s) @ s)
    policy.reset()

    T, X, U, Y, R, Z, D, diag = [0.0], [x.copy()], [], [], [], [], [], {}
    failure = None
    for k in range(steps):
        t = k * dt
        r = None if command is None else np.atleast_1d(command(t)).astype(float)
        d = None if disturbance is None else np.atleast_1d(disturbance(t)).astype(float)
        y = np.atleast_1d(measure(x))
        try:
            u = np.atleast_1d(policy(Observation(k, t, y, x if full_state else None, r, d)))
        except RiccatiError as exc:
            failure = f"t = {t:g}: {exc}"
            break
        except KeyboardInterrupt:
            failure = f"t = {t:g}: interrupted"
            break
        if not np.all(np.isfinite(u)):
            failure = f"t = {t:g}: control is not finite"
            break
        x_next = truth.step(x, u, d, t, dt)
        U.append(u)
        Y.append(y)
        if r is not None:
            R.append(r)
            Z.append(r - truth.H @ x)
        if d is not None:
            D.append(d)
        for name, value in policy.diagnostics().items():
            diag.setdefault(name, []).append(value)
        x = x_next
        T.append((k + 1) * dt)
        X.append(x.copy())
        if not np.all(np.isfinite(x)):
            failure = f"t = {(k + 1) * dt:g}: state is not finite"
            break
        if np.max(np.abs(x)) > divergence:
            failure = f"t = {(k + 1) * dt:g}: state diverged (|x| > {divergence:g})"
            break

    def arr(rows, width):
        return np.array(rows, dtype=float).reshape(len(rows), width)

    return Trajectory(
        t=np.array(T), x=np.array(X), u=arr(U, truth.m), y=arr(Y, len(Y[0]) if Y else 0),
        dt=float(dt), discrete=truth.is_discrete, state_names=tuple(truth.state_names),
        input_names=tuple(truth.input_names),
        r=arr(R, len(R[0])) if R else None, z=arr(Z, len(Z[0])) if Z else None,
        d=arr(D, len(D[0])) if D else None,
        diagnostics={k: np.array(v) for k, v in diag.items()}, failure=failure)
