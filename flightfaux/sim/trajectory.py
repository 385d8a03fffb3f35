"""The result of one simulated run: labelled arrays, the failure (if any), and the costs of (2.94)-(2.95)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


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
