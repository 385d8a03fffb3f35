"""The examples' entry to the loop: a model's truth, a policy, command and disturbance signals."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from flightfaux.control.policy import Policy
from flightfaux.models.base import PseudoLinearModel
from flightfaux.plants.model import ModelPlant
from flightfaux.sim.loop import run
from flightfaux.sim.trajectory import Trajectory, TrajectoryRecorder

Signal = Callable[[float], np.ndarray]


class Signals:
    """A reference from functions of time: r = command(t), d = disturbance(t) (either may be None)."""

    def __init__(self, command: Signal | None = None, disturbance: Signal | None = None):
        self.command, self.disturbance = command, disturbance

    def __call__(self, k: int, t: float, y):
        r = None if self.command is None else np.atleast_1d(self.command(t)).astype(float)
        d = None if self.disturbance is None else np.atleast_1d(self.disturbance(t)).astype(float)
        return r, d


def simulate(truth: PseudoLinearModel, policy: Policy, x0, *, steps: int, dt: float | None = None,
             command: Signal | None = None, disturbance: Signal | None = None,
             measure: Callable[[np.ndarray], np.ndarray] | None = None,
             full_state: bool = True, divergence: float = 1e8) -> Trajectory | list[Trajectory]:
    """Run ``steps`` control steps of ``policy`` on ``truth`` from ``x0`` (:func:`run` on a
    :class:`ModelPlant`).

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
    plant = ModelPlant(truth, x0, dt=dt, measure=measure, full_state=full_state,
                       divergence=divergence)
    if plant.batched and not policy.batchable:
        raise ValueError(f"{type(policy).__name__} cannot run a batch; "
                         f"simulate its points one at a time")
    recorder = TrajectoryRecorder(plant)
    run(plant, policy, Signals(command, disturbance), recorder, steps=steps, compiled=False,
        batch_raises=plant.batched)
    runs = recorder.trajectories(plant)
    return runs if plant.batched else runs[0]
