"""Internal-model-based command following and disturbance rejection, discrete time.

Internal models (3.37), (3.55)-(3.57) and their cascades; the augmented plant
(3.38)-(3.39), (3.69)-(3.71); full-state control (3.40)-(3.45) and the
observer-based augmented compensator (3.72)-(3.80).  For LTV and nonlinear
plants the constant A, B are replaced by A(x_k, t_k), B(x_k, t_k) (Sections 4.2,
6.2.2), with either law: "sdre"/"fixed" (ARE) or "fpre" (difference Riccati).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flightfaux.control.gains import RiccatiLaw
from flightfaux.control.observer import directly_measured, modified_estimate
from flightfaux.control.policy import Observation, Policy, estimator_gain, regulator_gain
from flightfaux.models.base import PseudoLinearModel
from flightfaux.stacked import matvec


@dataclass(frozen=True)
class InternalModel:
    """x_im,k+1 = Aim x_im,k + Bim z_k, y_im = Cim x_im (3.37), (3.67)-(3.68)."""

    Aim: np.ndarray
    Bim: np.ndarray
    Cim: np.ndarray

    @property
    def n(self) -> int:
        return self.Aim.shape[0]


def integrator() -> InternalModel:
    """Steps: (3.55)."""
    return InternalModel(np.eye(1), np.ones((1, 1)), np.ones((1, 1)))


def double_integrator() -> InternalModel:
    """Ramps: (3.56)."""
    return InternalModel(np.array([[0.0, 1.0], [-1.0, 2.0]]), np.array([[0.0], [1.0]]),
                         np.array([[1.0, 0.0]]))


def oscillator(omega_rad_per_sample: float) -> InternalModel:
    """Harmonics of frequency Omega (rad/sample): (3.57)."""
    return InternalModel(np.array([[0.0, 1.0], [-1.0, 2.0 * np.cos(omega_rad_per_sample)]]),
                         np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]))


def in_series(*models: InternalModel) -> InternalModel:
    """Series connection z -> IM_1 -> IM_2 -> ...; its characteristic polynomial is the product."""
    if not models:
        raise ValueError("in_series needs at least one internal model")
    out = models[0]
    for nxt in models[1:]:
        n1, n2 = out.n, nxt.n
        Aim = np.block([[out.Aim, np.zeros((n1, n2))], [nxt.Bim @ out.Cim, nxt.Aim]])
        Bim = np.vstack([out.Bim, np.zeros((n2, 1))])
        Cim = np.hstack([np.zeros((1, n1)), nxt.Cim])
        out = InternalModel(Aim, Bim, Cim)
    return out


def augmented_output(model: PseudoLinearModel, im: InternalModel, x, extra_measurement: bool):
    """Ca of (3.71): [[C(x), 0], [0, Cim]], or [0, Cim] when yr is the only measurement."""
    rows = [np.hstack([np.zeros((1, model.n)), im.Cim])]
    if extra_measurement:
        C = model.C(x)
        rows.insert(0, np.hstack([C, np.zeros((C.shape[0], im.n))]))
    return np.vstack(rows)


def augmented(A, B, H, im: InternalModel):
    """Aa = [[A, 0], [-Bim H, Aim]], Ba = [B; 0] of (3.39); stacks of A or B give stacks."""
    n, na = A.shape[-1], A.shape[-1] + im.n
    Aa = np.zeros(A.shape[:-2] + (na, na))
    Aa[..., :n, :n] = A
    Aa[..., n:, :n] = -im.Bim @ H
    Aa[..., n:, n:] = im.Aim
    Ba = np.zeros(B.shape[:-2] + (na, B.shape[-1]))
    Ba[..., :n, :] = B
    return Aa, Ba


class InternalModelControl(Policy):
    """Internal-model-based control of a discrete (Euler) pseudo-linear plant.

    Full state (``estimator=None``): u_k = Ka [x_k; x_im,k] (3.40) with Ka from
    ``law`` on (Aa, Ba).  Output feedback (``estimator`` given, carrying V1, V2):
    the compensator of (3.78)-(3.80) -- an observer of the augmented plant with
    output y_a = [y; Cim x_im] (3.70)-(3.71), u_k = Ka xhat_a,k, where y is the
    part of the measurement beyond yr given by ``model.C`` (``None`` when yr is the
    only measurement).  The SDC is evaluated at the (modified) estimate.

    A batch of B points: ``xhat0`` of shape (B, n + nim) and laws started from
    stacks P0 of shape (B, na, na); observations then carry (B, ...) arrays.
    """

    batchable = True

    def __init__(self, model: PseudoLinearModel, im: InternalModel, law: RiccatiLaw,
                 estimator: RiccatiLaw | None = None, xhat0=None, extra_measurement=True):
        if not model.is_discrete or not law.discrete:
            raise ValueError("internal-model control is discrete: use model.euler(Ts) and a "
                             "discrete law")
        if model.H is None:
            raise ValueError(f"{model.name} has no command output H")
        self.model, self.im = model, im
        self.output_feedback = estimator is not None
        self.extra_measurement = extra_measurement and model.measurement is not None
        self.laws = (law,) if estimator is None else (law, estimator)
        n = model.n
        self.xhat0 = np.zeros(n + im.n) if xhat0 is None else np.array(xhat0, dtype=float)
        self.reset()

    def reset(self) -> None:
        super().reset()
        self.xim = np.zeros(self.xhat0.shape[:-1] + (self.im.n,))  # a batch as xhat0's
        self.xhat = self.xhat0.copy()

    def select(self, keep) -> None:
        super().select(keep)
        self.xim, self.xhat = self.xim[keep], self.xhat[keep]

    def __call__(self, obs: Observation) -> np.ndarray:
        m, t, im = self.model, obs.t, self.im
        r = np.zeros(1) if obs.r is None else obs.r
        n = m.n
        if not self.output_feedback:
            x = obs.x
            Aa, Ba = augmented(m.A(x, t), m.B(x, t), m.H, im)
            Ka, _ = regulator_gain(self.laws[0], Aa, Ba, t)
            u = matvec(Ka, np.concatenate([x, self.xim], axis=-1))
            self.xim = matvec(im.Aim, self.xim) + matvec(im.Bim, r - matvec(m.H, x))
            return u
        # obs.y = [yr, y...] as (3.66); z uses the measured yr.
        yr, y = obs.y[..., :1], obs.y[..., 1:]
        yim = matvec(im.Cim, self.xim)
        ya = np.concatenate([y, yim], axis=-1) if self.extra_measurement else yim
        xhat = self.xhat
        Cmeas = m.H if not self.extra_measurement else np.vstack([m.H, m.C(xhat[..., :n])])
        xbar = modified_estimate(xhat[..., :n], obs.y, directly_measured(Cmeas))
        Aa, Ba = augmented(m.A(xbar, t), m.B(xbar, t), m.H, im)
        Ca = augmented_output(m, im, xbar, self.extra_measurement)
        Ka, _ = regulator_gain(self.laws[0], Aa, Ba, t)
        Fa, _ = estimator_gain(self.laws[1], Aa, Ca, t)
        u = matvec(Ka, xhat)
        # (Aa + Ba Ka - Fa Ca) xhat + Fa ya, with u = Ka xhat reused
        self.xhat = matvec(Aa, xhat) + matvec(Ba, u) + matvec(Fa, ya - matvec(Ca, xhat))
        self.xim = matvec(im.Aim, self.xim) + matvec(im.Bim, r - yr)
        return u
