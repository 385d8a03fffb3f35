"""The result of one simulated run: labelled arrays, the failure (if any), and the costs of (2.94)-(2.95)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flightfaux.stacked import matvec


@dataclass
class Trajectory:
    """Samples of a run.  ``x`` has one row more than ``u``: the state after the last input.

    ``failure`` is None for a run that reached its end, otherwise what ended it
    and when; the arrays then hold everything up to that moment.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    y: np.ndarray
    dt: float
    discrete: bool
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    r: np.ndarray | None = None
    z: np.ndarray | None = None
    d: np.ndarray | None = None
    diagnostics: dict[str, np.ndarray] = field(default_factory=dict)
    failure: str | None = None

    @property
    def completed(self) -> bool:
        return self.failure is None

    @property
    def steps(self) -> int:
        return self.u.shape[0]

    def _weight(self) -> float:
        # The thesis sums over k for its discrete examples and integrates otherwise.
        return 1.0 if self.discrete else self.dt

    def state_cost(self, R1, Pf=None) -> float:
        """Js of (2.94): sum (or integral) of x^T R1 x, plus x_f^T Pf x_f."""
        X = self.x[:-1]
        Js = float(np.einsum("ki,ij,kj->", X, np.atleast_2d(R1), X)) * self._weight()
        if Pf is not None:
            xf = self.x[-1]
            Js += float(xf @ np.atleast_2d(Pf) @ xf)
        return Js

    def control_cost(self) -> float:
        """Jc of (2.95): sum (or integral) of u^T u."""
        return float(np.sum(self.u ** 2)) * self._weight()

    def final_state_norm(self) -> float:
        return float(np.linalg.norm(self.x[-1]))

    def final_error(self, fraction: float = 0.1) -> float:
        """Largest |z| over the last ``fraction`` of the run (command-following sense)."""
        if self.z is None:
            raise ValueError("this run followed no command")
        tail = max(1, int(np.ceil(fraction * self.z.shape[0])))
        return float(np.max(np.abs(self.z[-tail:])))


class TrajectoryRecorder:
    """Records a model plant's run (or batch of runs) step by step and makes its Trajectories.

    Rows are kept for every point that started the run, NaN for points that have left;
    each point's Trajectory ends with the state it left in (:meth:`ModelPlant.points`).
    """

    def __init__(self, plant):
        truth = plant.truth
        self.size, self.batched, self.H = plant.size, plant.batched, truth.H
        self.dt, self.discrete = plant.dt_s, truth.is_discrete
        self.state_names, self.input_names = tuple(truth.state_names), tuple(truth.input_names)
        self.count = 0
        self.X, self.U, self.Y, self.R, self.Z, self.D = [], [], [], [], [], []
        self.diag: dict[str, list[float]] = {}

    def _full(self, a, live):  # a row of every point: NaN for those that have left the batch
        if len(live) == self.size:
            return a
        out = np.full((self.size,) + a.shape[1:], np.nan)
        out[live] = a
        return out

    def record(self, k, t, obs, r, d, u, policy, plant) -> None:
        live, x = plant.live, plant.x
        y = obs.y if plant.kept.all() else obs.y[plant.kept]
        self.X.append(self._full(x, live))
        self.U.append(self._full(u, live))
        self.Y.append(self._full(y, live))
        if r is not None:
            self.R.append(r)
            self.Z.append(self._full(r - matvec(self.H, x), live))
        if d is not None:
            self.D.append(d)
        if not self.batched:
            for name, value in policy.diagnostics().items():
                self.diag.setdefault(name, []).append(value)
        self.count += 1

    def take(self):
        return None  # nothing streams to sinks: the Trajectories are the result

    def trajectories(self, plant) -> list[Trajectory]:
        n, m = len(self.state_names), len(self.input_names)
        count, size = self.count, self.size

        def rows(values, width):  # (steps, point, width)
            return np.array(values, dtype=float).reshape(len(values), size, width)

        def own(a):  # a point's rows as an array of its own: sums over a strided view round otherwise
            return np.ascontiguousarray(a)

        Xs, Us = rows(self.X, n), rows(self.U, m)
        Ys = rows(self.Y, self.Y[0].shape[-1] if self.Y else 0)
        Zs = rows(self.Z, self.Z[0].shape[-1]) if self.Z else None
        Rs = np.array(self.R, dtype=float).reshape(len(self.R), -1) if self.R else None
        Ds = np.array(self.D, dtype=float).reshape(len(self.D), -1) if self.D else None
        runs = []
        for i, point in enumerate(plant.points()):
            k = min(point.steps, count)
            runs.append(Trajectory(
                t=np.arange(k + 1) * float(self.dt),
                x=np.concatenate([Xs[:k, i], point.final_x[None]]), u=own(Us[:k, i]),
                y=own(Ys[:k, i]), dt=float(self.dt), discrete=self.discrete,
                state_names=self.state_names, input_names=self.input_names,
                r=Rs[:k] if self.R and k else None, z=own(Zs[:k, i]) if self.Z and k else None,
                d=Ds[:k] if self.D and k else None,
                diagnostics={name: np.array(v) for name, v in self.diag.items()},
                failure=point.failure))
        return runs
