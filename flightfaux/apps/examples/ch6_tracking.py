"""Examples 6.5-6.11: FPRE command following and disturbance rejection (Section 6.2).

6.5   Tracking FPRE (6.8)-(6.11) of the Van der Pol oscillator, continuous time,
      P(0) = I2, g(0) = 0: a step command and step disturbance, then harmonics.
6.6   Internal-model-based FPRE (Section 6.2.2), Van der Pol, Ts = 0.01 s,
      r_k = sin(0.01 k), d_k = cos(0.05 k), full-state and output (y = q) feedback.
6.7   The same on the RTAC, r_k = 0.015 sin(0.007 k) m, d_k = 0.1 cos(0.007 k) N,
      and the attainable amplitude/frequency map of Fig. 6.15.
6.8   The same on the ball and beam, r_k = 0.1 sin(0.001 k) m, d_k = 0.2 cos(0.001 k),
      six SDCs, R2 = 1e4 and 1e5; Omega = 0.005 with R2 = 1; a triangular command
      with the double integrator (3.56).
6.9   Pa,0 = I against Pa,0 = Pa (the DARE (3.43) at x0) for 6.8's output feedback.
6.10  Domain of attraction of the Van der Pol oscillator under output feedback.
6.11  Domain of attraction of the ball and beam (regulation, Section 6.1).

What the runs show, against the thesis (each a claim at the end of the module; the longer
derivations are in docs/examples.md).  ``converged`` has the meanings of
:mod:`flightfaux.apps.claims` (tracking: max |z| over the last 10 % below 1 % of the command's
amplitude; regulation: ||x_N|| below 1 % of ||x0||); levels of z are given as ln|z|, the
thesis's log.

- 6.5: the step is followed with the static offset 0.0099 of the law without integral action
  (the SDRE's, (5.58)-(5.61)); the harmonics leave a periodic error of max 0.15, as g of
  (6.11) is integrated forward and lags the command.
- 6.6, 6.8: z levels off (6.6: ln -8.3 full state, -5.4 output; 6.8: ln -9.6, -6.9) where the
  thesis's panels reach ln -20 to -30.  The level is the internal model's: the input that
  follows r exactly holds harmonics the nonlinearity makes (6.6: 3 Omega1, Omega2 +- 2 Omega1,
  ``VDP_HARMONICS``); with them in the internal model z falls to ln -22.
- 6.7: the thesis's command cannot be followed by any bounded motion of the arm
  (``rtac_arm_demand``: 1.41 > 4/pi); the same bound explains Fig. 6.15's larger amplitudes
  near the natural frequency.
- 6.8: with R2 = 1e4 the SDCs A4-A6 show bursts of large control under full state, and with
  R2 = 1e5 these go, as the thesis says.  The triangular command is followed between its
  corners; each slope reversal, which the double integrator (3.56) does not model, kicks z up.
- 6.9: Pa,0 = I diverges within 0.35 s: A1(x0) has a real pole at +20.9 rad/s and (3.45) from I
  gives a stabilising gain only at k = 508 (``first_stabilising_step``).
- 6.10: the unmatched disturbance x1' = x2 + d (5.62) forces x2 -> -d, so the state goes to
  [1, -1], not the [1, 0] the thesis states.  Every start converges.
- 6.11: Fig. 6.26's grid (x1,0 = 0 left out) at the thesis's 20000 samples; every start with
  the ball position alone measured converges; one converging start turns the beam past pi/2,
  which the thesis says no converging start does.

Choices where the thesis gives no value (also in the notes): control step
dt = 0.01 s for 6.5; the weights of Example 5.3 (R1 = 10 I, R2 = 1, V1 = I,
V2 = 0.1) and an integrator internal model for 6.10, with r = d = 1 from k = 0;
horizons of 15000 samples for 6.8/6.9 (Figs. 6.17-6.24) and 20000 for 6.11; Pa,0, Qa,0 of 6.11
from the DARE at the controller's first point; a triangular command of period
6000 samples for 6.8.  Js is (2.94) with the plant-state block of R1 (V = H^T R1 H
for 6.5) and Pf = 0; Jc is (2.95); "Jz" is the sum (integral) of z^2.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from flightfaux import riccati
from flightfaux.apps.claims import REGULATION_FRACTION, TRACKING_FRACTION, claim
from flightfaux.apps.examples.ch5 import tracking_finds
from flightfaux.apps.examples.readings import number
from flightfaux.apps.examples.registry import (
    ExampleOutput,
    example,
    tracking_variant,
    variant,
)
from flightfaux.control import (
    InternalModel,
    InternalModelControl,
    ObserverCompensator,
    RiccatiLaw,
    StateFeedback,
    Tracking,
    double_integrator,
    in_series,
    integrator,
    oscillator,
)
from flightfaux.control.internal_model import augmented, augmented_output
from flightfaux.models import ball_beam, rtac, van_der_pol
from flightfaux.models.base import PseudoLinearModel
from flightfaux.sim import Trajectory, simulate
from flightfaux.stacked import matvec
from flightfaux.telemetry import plots

#: Command following: max |z| over the last 10 % below this fraction of the command amplitude.
Z_TOL_FRACTION = TRACKING_FRACTION
#: Control and integration step of the continuous Example 6.5 [s].
VDP_TRACKING_DT_S = 0.01
#: The beam angle, measured besides yr = q in 6.8 and 6.9 (the C of (6.16)).
BEAM_ANGLE = np.array([[0.0, 0.0, 1.0, 0.0]])

SampleSignal = Callable[[int], float]


# ---- the internal-model-based FPRE run shared by 6.6-6.10 ------------------------

def _per_sample(fn: SampleSignal | None, Ts: float):
    # The thesis writes discrete signals in the sample k; the loop passes t = k Ts.
    return None if fn is None else (lambda t: np.array([fn(round(t / Ts))], dtype=float))


def internal_model_run(plant: PseudoLinearModel, im: InternalModel, R1, R2, x0, *, steps: int,
                       command: SampleSignal, disturbance: SampleSignal | None = None,
                       V1=None, V2=None, extra_measurement: bool = True,
                       P0: str = "are", Q0: str = "are") -> Trajectory:
    """One internal-model-based FPRE run of Section 6.2.2 on the Euler plant ``plant``.

    Full-state feedback (3.40), (3.44), (3.45) when ``V1`` is None; otherwise the
    output-feedback compensator (3.76)-(3.80) measuring y_meas = [H; C] x (6.16),
    or yr alone when ``extra_measurement`` is False.  ``P0``/``Q0``: "are" starts
    the difference Riccati equations from the DARE (3.43)/(3.75) solutions Pa, Qa at
    Aa(x0), Ba(x0), Ca(x0), as the thesis does; "identity" from I.  ``command`` and
    ``disturbance`` are functions of the sample k; xa,0 = 0.  ``x0`` of shape (B, n)
    runs a batch of B starts together (``simulate``) and gives a list of B runs.
    """
    if P0 not in ("are", "identity") or Q0 not in ("are", "identity"):
        raise ValueError(f"P0 and Q0 must be 'are' or 'identity', got {P0!r}, {Q0!r}")
    x0 = np.asarray(x0, dtype=float)
    na = plant.n + im.n
    identity = np.zeros(x0.shape[:-1] + (na, na)) + np.eye(na)  # one I_na per point
    Aa, Ba = augmented(plant.A(x0), plant.B(x0), plant.H, im)
    Pa0 = riccati.dare(Aa, Ba, R1, R2) if P0 == "are" else identity
    law = RiccatiLaw("fpre", R1, R2, discrete=True, P0=Pa0)
    estimator = None
    output_feedback = V1 is not None
    if output_feedback:
        Ca = augmented_output(plant, im, x0, extra_measurement)
        Qa0 = riccati.dare(Aa.mT, Ca.mT, V1, V2) if Q0 == "are" else identity
        estimator = RiccatiLaw("fpre", V1, V2, discrete=True, P0=Qa0)
    policy = InternalModelControl(plant, im, law, estimator, xhat0=np.zeros(x0.shape[:-1] + (na,)),
                                  extra_measurement=extra_measurement)

    def measure(x):  # y_meas = [yr; y] of (6.16)
        yr = matvec(plant.H, x)
        return np.concatenate([yr, matvec(plant.C(x), x)], axis=-1) if extra_measurement else yr

    Ts = plant.discrete_dt
    return simulate(plant, policy, x0, steps=steps, command=_per_sample(command, Ts),
                    disturbance=_per_sample(disturbance, Ts), measure=measure,
                    full_state=not output_feedback)


def _tracking_variants(trajs: dict[str, Trajectory], R1x, amplitude: float) -> dict[str, dict]:
    """summary variants: command following within Z_TOL_FRACTION of the amplitude.

    Each also holds ``ln_final_error`` (the natural log of max |z| over the last 10 %, the
    level the thesis's ln|z| panels show), ``u_peak_late`` (max |u| after the first third of
    the run, where oscillations of the input show) and ``Jz`` (the sum or integral of z^2).
    """
    out = {}
    for name, tr in trajs.items():
        weight = 1.0 if tr.discrete else tr.dt  # sum or integral, as Js and Jc
        Jz = None if tr.z is None else float(np.sum(tr.z ** 2)) * weight
        v = tracking_variant(tr, R1x, Z_TOL_FRACTION * amplitude, Jz=Jz)
        late = tr.u[len(tr.u) // 3:]
        v["ln_final_error"] = float(np.log(v["final_error"])) if 0 < v["final_error"] < np.inf else None
        v["u_peak_late"] = float(np.max(np.abs(late))) if tr.completed and len(late) else None
        out[name] = v
    return out


def _figures(trajs: dict[str, Trajectory], title: str, key: str) -> dict:
    return {f"{key}_states": plots.states(trajs, f"{title}: states", command_row=0),
            f"{key}_input": plots.inputs(trajs, f"{title}: input and error", error=True)}


# ---- Example 6.5 ---------------------------------------------------------------

def vdp_tracking_runs(step_horizon_s: float = 20.0,
                      harmonic_horizon_s: float = 60.0) -> dict[str, Trajectory]:
    """Example 6.5's two runs of the tracking FPRE (6.8)-(6.11) from P(0) = I2, g(0) = 0, x0 = 0.

    "step": r = 1 from t = 1 s, d = 1 from t = 10 s, R1 = 1, R2 = 0.01 (Fig. 6.9);
    "harmonic": r = sin(0.5 t), d = 0.1 cos(5 t), R1 = 100, R2 = 0.01 (Fig. 6.10).
    """
    plant = van_der_pol.model().using("A1")
    dt = VDP_TRACKING_DT_S
    cases = {
        "step": (1.0, step_horizon_s, lambda t: np.array([1.0 if t >= 1.0 else 0.0]),
                 lambda t: np.array([1.0 if t >= 10.0 else 0.0])),
        "harmonic": (100.0, harmonic_horizon_s, lambda t: np.array([np.sin(0.5 * t)]),
                     lambda t: np.array([0.1 * np.cos(5.0 * t)])),
    }
    runs = {}
    for name, (R1, horizon_s, command, disturbance) in cases.items():
        policy = Tracking(plant, "fpre", R1, 0.01, dt=dt, P0=np.eye(2), g0=np.zeros(2))
        runs[name] = simulate(plant, policy, np.zeros(2), steps=round(horizon_s / dt), dt=dt,
                              command=command, disturbance=disturbance)
    return runs


@example("6.5", "Tracking FPRE control of the Van der Pol oscillator (step and harmonic)")
def example_6_5() -> ExampleOutput:
    runs = vdp_tracking_runs()
    V = van_der_pol.H.T @ van_der_pol.H  # (5.57) per unit R1; scaled per case below
    variants = {"step": tracking_variant(runs["step"], 1.0 * V, Z_TOL_FRACTION),
                "harmonic": tracking_variant(runs["harmonic"], 100.0 * V, Z_TOL_FRACTION)}
    figures = {}
    for name, tr in runs.items():
        figures.update(_figures({"FPRE": tr}, f"Example 6.5, {name} command", name))
    return ExampleOutput(
        variants=variants, figures=figures, trajectories=runs,
        notes=["continuous time with control step dt = 0.01 s (not given in the thesis)",
               "step: the tracking law has no integral action; the error settles at the "
               "LQ tracker's static offset (0.0099 for R1 = 1, R2 = 0.01), below the 1 % "
               "tolerance",
               "harmonic: g of (6.11) is integrated forward and lags the command; the "
               "periodic error (max ~0.15) does not go to zero, so converged is false",
               "Js: (2.94) with V = H^T R1 H (5.57); Jc: (2.95)"],
        extra={"dt_s": VDP_TRACKING_DT_S, "tolerance": Z_TOL_FRACTION})


# ---- Example 6.6: Van der Pol --------------------------------------------------

VDP_IM_X0 = np.array([0.5, 0.5])
VDP_OMEGA_COMMAND, VDP_OMEGA_DISTURBANCE = 0.01, 0.05  # rad/sample
#: The frequencies the term mu x1^2 x2 makes when the command is followed exactly: x1 = r holds
#: Omega1, x2 = r' - d (D1 = [1 0]^T) Omega1 and Omega2, and x1^2 x2 then 3 Omega1 and
#: Omega2 +- 2 Omega1.  Exact following needs an input with them, which the thesis's internal
#: model (Omega1, Omega2 only) cannot make.
VDP_HARMONICS = (3 * VDP_OMEGA_COMMAND, VDP_OMEGA_DISTURBANCE - 2 * VDP_OMEGA_COMMAND,
                 VDP_OMEGA_DISTURBANCE + 2 * VDP_OMEGA_COMMAND)


def vdp_internal_model_run(sdc: str, output_feedback: bool, *, steps: int = 5000,
                           R2: float = 1e8, mu: float = 0.15, harmonics: bool = False) -> Trajectory:
    """Example 6.6: r_k = sin(0.01 k), d_k = cos(0.05 k), R1 = V1 = I, V2 = 1, Pa,0 = Pa, Qa,0 = Qa

    ``harmonics`` adds oscillators at VDP_HARMONICS to the internal model (R1 = I12 then);
    ``mu`` other than the thesis's 0.15 serves the linear-limit check of the tests.
    """
    plant = van_der_pol.model(mu=mu).using(sdc).euler(van_der_pol.TS_S)
    omegas = (VDP_OMEGA_COMMAND, *(VDP_HARMONICS if harmonics else ()), VDP_OMEGA_DISTURBANCE)
    im = in_series(*(oscillator(w) for w in omegas))
    R1 = np.eye(plant.n + im.n)
    ofb = {"V1": R1, "V2": np.eye(1)} if output_feedback else {}
    return internal_model_run(plant, im, R1, R2, VDP_IM_X0, steps=steps,
                              command=lambda k: np.sin(VDP_OMEGA_COMMAND * k),
                              disturbance=lambda k: np.cos(VDP_OMEGA_DISTURBANCE * k),
                              extra_measurement=False, **ofb)


@example("6.6", "Internal-model-based FPRE control of the Van der Pol oscillator")
def example_6_6() -> ExampleOutput:
    variants, figures, trajectories = {}, {}, {}
    for ofb, label in ((False, "full-state"), (True, "output")):
        trajs = {sdc: vdp_internal_model_run(sdc, ofb) for sdc in ("A1", "A2")}
        variants.update({f"{sdc} {label}": v for sdc, v in
                         _tracking_variants(trajs, np.eye(2), 1.0).items()})
        trajectories.update({f"{sdc} {label}": tr for sdc, tr in trajs.items()})
        figures.update(_figures(trajs, f"Example 6.6, {label} feedback", label))
    harmonics = {"A1": vdp_internal_model_run("A1", False, harmonics=True)}
    variants["A1 full-state, harmonics in the internal model"] = _tracking_variants(
        harmonics, np.eye(2), 1.0)["A1"]
    trajectories["A1 full-state, harmonics in the internal model"] = harmonics["A1"]
    figures.update(_figures(harmonics, "Example 6.6, full state, internal model with the "
                            "harmonics of the nonlinearity", "harmonics"))
    return ExampleOutput(
        variants=variants, figures=figures, trajectories=trajectories,
        notes=["R2 = 1e8: Pa from the DARE solved with weights normalised by R2 "
               "(scipy fails on the unscaled problem)",
               "z levels off at ~2.6e-4 (ln -8.3, full state) and ~4.4e-3 (ln -5.4, output): "
               "the exact input holds 3 Omega1 and Omega2 +- 2 Omega1, made by mu x1^2 x2, "
               "which the internal model lacks; with them added z falls to ~3e-10 (ln -22)",
               "Js: (2.94) on the plant state (the plant block of R1)"],
        extra={"tolerance": Z_TOL_FRACTION})


# ---- Example 6.7: RTAC ---------------------------------------------------------

RTAC_IM_X0 = np.array([0.05, 0.0, np.pi / 6, 0.0])
RTAC_OMEGA = 0.007  # rad/sample = 7 rad/s
RTAC_R1 = np.diag([1e3] * 4 + [1e-3] * 2)
RTAC_V1, RTAC_V2 = np.diag([1.0] * 4 + [1e4] * 2), np.eye(2)
RTAC_STEPS = 20000


def rtac_arm_demand(amplitude_m: float, omega_rad_per_s: float, disturbance_n: complex = 0j,
                    plant: PseudoLinearModel | None = None) -> float:
    """The fundamental amplitude of sin(theta) that steady cart motion q = a sin(w t) needs, (5.31).

    (5.31) reads (M + m) q'' + b q' + k q - d = -m e d^2(sin theta)/dt^2, so in phasors
    (q = Im(a e^{jwt}), d = Im(d^ e^{jwt})) sin(theta) needs the fundamental
    |(k - (M + m) w^2 + j b w) a - d^| / (m e w^2).  A signal bounded by 1 has a
    fundamental of at most 4/pi, so a demand above that cannot be met.
    """
    p = (plant or rtac.model()).params
    w = omega_rad_per_s
    me = p["m_kg"] * p["e_m"]
    impedance = p["k_n_per_m"] - (p["M_kg"] + p["m_kg"]) * w ** 2 + 1j * p["b_n_s_per_m"] * w
    return float(abs(impedance * amplitude_m - disturbance_n) / (me * w ** 2))


def rtac_internal_model_run(sdc: str, output_feedback: bool, *, amplitude_m: float = 0.015,
                            omega: float = RTAC_OMEGA, disturbance_n: float = 0.1,
                            x0=RTAC_IM_X0, steps: int = RTAC_STEPS) -> Trajectory:
    """Example 6.7: r_k = a sin(Omega k), d_k = 0.1 cos(Omega k), Pa,0 = Qa,0 = I6.

    Output feedback measures y_meas = [q, theta].
    """
    plant = rtac.model(C=rtac.C_ARM).using(sdc).euler(rtac.TS_S)
    ofb = {"V1": RTAC_V1, "V2": RTAC_V2} if output_feedback else {}
    return internal_model_run(plant, oscillator(omega), RTAC_R1, 1.0, x0, steps=steps,
                              command=lambda k: amplitude_m * np.sin(omega * k),
                              disturbance=lambda k: disturbance_n * np.cos(omega * k),
                              P0="identity", Q0="identity", **ofb)


#: Horizon of the amplitude/frequency map: that of 6.7's runs.
RTAC_MAP_STEPS = RTAC_STEPS
#: The map's grid: Fig. 6.15's amplitudes [0.005, 0.12] m and frequencies [0.005, 0.02] rad/sample.
RTAC_MAP_GRID = (6, 7)


def rtac_amplitude_frequency_map(n_amp: int, n_freq: int, *, steps: int = RTAC_MAP_STEPS):
    """Fig. 6.15: which harmonic commands output feedback (SDC A1, d = 0) follows.

    Amplitudes span [0.005, 0.12] m and frequencies [0.005, 0.02] rad/sample on an
    n_amp x n_freq grid; each run starts at rest (x0 = 0: the thesis gives no x0) so
    that only the command is tested.  Returns (amplitudes_m, omegas_rad_per_sample,
    converged[n_amp, n_freq], metrics) with metrics "final_error_m" and "arm_demand"
    (``rtac_arm_demand``; above 4/pi the command is unattainable).
    """
    amplitudes = np.linspace(0.005, 0.12, n_amp)
    omegas = np.linspace(0.005, 0.02, n_freq)
    converged = np.zeros((n_amp, n_freq), dtype=bool)
    final_error = np.full((n_amp, n_freq), np.inf)
    demand = np.zeros((n_amp, n_freq))
    for i, a in enumerate(amplitudes):
        for j, om in enumerate(omegas):
            tr = rtac_internal_model_run("A1", True, amplitude_m=a, omega=om, disturbance_n=0.0,
                                         x0=np.zeros(4), steps=steps)
            v = tracking_variant(tr, np.eye(4), Z_TOL_FRACTION * a)
            converged[i, j], final_error[i, j] = v["converged"], v["final_error"]
            demand[i, j] = rtac_arm_demand(a, om / rtac.TS_S)
    return amplitudes, omegas, converged, {"final_error_m": final_error, "arm_demand": demand}


@example("6.7", "Internal-model-based FPRE control of the RTAC, and its amplitude/frequency map")
def example_6_7() -> ExampleOutput:
    variants, figures, trajectories = {}, {}, {}
    R1x = RTAC_R1[:4, :4]
    for ofb, label in ((False, "full-state"), (True, "output")):
        trajs = {sdc: rtac_internal_model_run(sdc, ofb) for sdc in ("A1", "A2", "A3", "A4")}
        variants.update({f"{sdc} {label}": v for sdc, v in
                         _tracking_variants(trajs, R1x, 0.015).items()})
        trajectories.update({f"{sdc} {label}": tr for sdc, tr in trajs.items()})
        figures.update(_figures(trajs, f"Example 6.7, {label} feedback, a = 0.015 m", label))
    feasible = {"A1": rtac_internal_model_run("A1", False, amplitude_m=0.005)}
    variants["A1 full-state a=0.005"] = _tracking_variants(feasible, R1x, 0.005)["A1"]
    trajectories["A1 full-state a=0.005"] = feasible["A1"]
    figures.update(_figures(feasible, "Example 6.7, full-state feedback, a = 0.005 m", "feasible"))

    amps, omegas, ok, metrics = rtac_amplitude_frequency_map(*RTAC_MAP_GRID)
    W, A = np.meshgrid(omegas, amps)
    figures["amplitude_frequency"] = plots.outcome_grid(
        W * 1e3, A, ok, "Example 6.7 (Fig. 6.15): output feedback, SDC A1",
        "Frequency (rad/sample) x 1e-3", "Amplitude (m)")
    w = RTAC_OMEGA / rtac.TS_S
    return ExampleOutput(
        variants=variants, figures=figures, trajectories=trajectories,
        notes=[f"a = 0.015 m at 7 rad/s against 0.1 N needs a fundamental of sin(theta) of "
               f"{rtac_arm_demand(0.015, w, 0.1j):.2f} > 4/pi: unattainable, and no SDC follows it",
               f"a = 0.005 m needs {rtac_arm_demand(0.005, w, 0.1j):.2f}: z falls steadily but "
               "is not within 1 % after 20000 samples (R1 weighs the internal model by 1e-3)",
               f"amplitude/frequency map: {RTAC_MAP_GRID[0]} x {RTAC_MAP_GRID[1]} grid, x0 = 0, "
               f"d = 0, {RTAC_MAP_STEPS} samples; every point whose arm demand exceeds 4/pi fails",
               "Js: (2.94) on the plant state (plant block of R1)"],
        extra={"amplitude_frequency_map": {"amplitudes_m": amps, "omegas_rad_per_sample": omegas,
                                           "converged": ok, **metrics},
               "tolerance": Z_TOL_FRACTION})


# ---- Examples 6.8, 6.9: ball and beam -------------------------------------------

BB_R1 = np.diag([1.0, 1e2, 1e2, 1e4, 0.1, 0.1])
BB_V1, BB_V2 = np.diag([1.0] * 4 + [1e4] * 2), np.eye(2)
BB_STEPS = 15000
BB_SDCS = ("A1", "A2", "A3", "A4", "A5", "A6")
BB_AMPLITUDE_M = 0.1
TRIANGLE_PERIOD_SAMPLES = 6000


def triangle(k: int, amplitude: float = BB_AMPLITUDE_M,
             period: int = TRIANGLE_PERIOD_SAMPLES) -> float:
    """A triangular wave of the given amplitude and period (samples), zero at k = 0 and rising."""
    return amplitude * 2.0 / np.pi * np.arcsin(np.sin(2.0 * np.pi * k / period))


def ball_beam_run(sdc: str, output_feedback: bool, *, R2: float = 1e4, omega: float = 0.001,
                  amplitude_m: float = BB_AMPLITUDE_M, command: str = "harmonic",
                  P0: str = "are", steps: int = BB_STEPS) -> Trajectory:
    """Example 6.8: r_k = a sin(Omega k) m, d_k = 2a cos(Omega k), y_meas = [q, theta], Pa,0 = Pa.

    ``command="triangle"`` uses the triangular wave and the double integrator (3.56) with
    d = 0; ``P0="identity"`` is Example 6.9's Pa,0 = I (Qa,0 = Qa either way).
    ``amplitude_m`` other than 0.1 m serves the tests' amplitude scaling.
    """
    plant = ball_beam.model(C=BEAM_ANGLE).using(sdc).euler(ball_beam.TS_S)
    if command == "harmonic":
        im = oscillator(omega)
        r = lambda k: amplitude_m * np.sin(omega * k)  # noqa: E731
        d = lambda k: 2.0 * amplitude_m * np.cos(omega * k)  # noqa: E731
    elif command == "triangle":
        im, r, d = double_integrator(), (lambda k: triangle(k, amplitude_m)), None
    else:
        raise ValueError(f"command must be 'harmonic' or 'triangle', got {command!r}")
    ofb = {"V1": BB_V1, "V2": BB_V2} if output_feedback else {}
    x0 = ball_beam.X0 * amplitude_m / BB_AMPLITUDE_M
    return internal_model_run(plant, im, BB_R1, R2, x0, steps=steps, command=r,
                              disturbance=d, P0=P0, **ofb)


@example("6.8", "Internal-model-based FPRE control of the ball and beam")
def example_6_8() -> ExampleOutput:
    R1x = BB_R1[:4, :4]
    settings = {"R2=1e4": {"R2": 1e4}, "R2=1e5": {"R2": 1e5},
                "Omega=0.005 R2=1": {"R2": 1.0, "omega": 0.005}}
    groups = {f"{name} {label}": {s: ball_beam_run(s, ofb, **kw) for s in BB_SDCS}
              for name, kw in settings.items()
              for ofb, label in ((False, "full-state"), (True, "output"))}
    groups["triangle output"] = {"A1": ball_beam_run("A1", True, R2=1.0, command="triangle")}
    variants, figures, trajectories = {}, {}, {}
    for group, trajs in groups.items():
        for sdc, v in _tracking_variants(trajs, R1x, BB_AMPLITUDE_M).items():
            variants[f"{sdc} {group}"] = v
            trajectories[f"{sdc} {group}"] = trajs[sdc]
        figures.update(_figures(trajs, f"Example 6.8, {group}", group))
    return ExampleOutput(
        variants=variants, figures=figures, trajectories=trajectories,
        notes=["the thesis's C = [0 0 1 0] is the beam angle measured besides yr = q (6.16)",
               "d enters q'' directly (D1 = [0 1 0 0]^T), so its amplitude 0.2 is in m/s^2",
               "z levels off (~7e-5 full state, ~1e-3 output, ln -9.6 and -6.9): odd harmonics "
               "of Omega made by the nonlinearity are not in the internal model; the "
               "residual falls like the amplitude to the fourth power",
               "R2 = 1e4: A4-A6 show bursts of large control; R2 = 1e5 removes them",
               "triangle period 6000 samples (not given)",
               "Js: (2.94) on the plant state (plant block of R1)"],
        extra={"tolerance": Z_TOL_FRACTION})


def first_stabilising_step(Pa0, max_steps: int = 5000) -> int | None:
    """The first k at which (3.44) with Pa,k of (3.45) from ``Pa0`` stabilises Aa(x0), Ba(x0).

    Example 6.9's augmented ball and beam (SDC A1, Omega = 0.001, R2 = 1e4) frozen at x0:
    how long the FPRE needs before its gain could hold the plant at all.  None if it never
    does within ``max_steps``.
    """
    plant = ball_beam.model().using("A1").euler(ball_beam.TS_S)
    Aa, Ba = augmented(plant.A(ball_beam.X0), plant.B(ball_beam.X0), plant.H, oscillator(0.001))
    P = np.asarray(Pa0, dtype=float)
    for k in range(max_steps):
        K = riccati.discrete_gain(P, Aa, Ba, 1e4 * np.eye(1))
        if np.max(np.abs(np.linalg.eigvals(Aa + Ba @ K))) < 1.0:
            return k
        P = riccati.fpre_discrete_step(P, Aa, Ba, BB_R1, 1e4 * np.eye(1))
    return None


@example("6.9", "Ball and beam: FPRE from Pa,0 = I against Pa,0 = Pa")
def example_6_9() -> ExampleOutput:
    trajs = {"Pa0=I": ball_beam_run("A1", True, P0="identity"),
             "Pa0=Pa": ball_beam_run("A1", True, P0="are")}
    return ExampleOutput(
        variants=_tracking_variants(trajs, BB_R1[:4, :4], BB_AMPLITUDE_M),
        figures=_figures(trajs, "Example 6.9, output feedback, SDC A1", "initial_condition"),
        trajectories=trajs,
        notes=["Example 6.8's harmonic case (Omega = 0.001, R2 = 1e4), output feedback, "
               "Qa,0 = Qa for both",
               "Pa,0 = I diverges within 0.35 s: at x0 the SDC A1 has a real pole at +20.9 rad/s "
               "(1.021 a sample), and (3.45) from I at Aa(x0), Ba(x0) first gives a "
               "stabilising gain at k = 508 (thesis: both converge at the same rate)",
               "Js: (2.94) on the plant state (plant block of R1)"],
        extra={"tolerance": Z_TOL_FRACTION,
               "first_stabilising_step_from_identity": first_stabilising_step(np.eye(6))})


# ---- Examples 6.10, 6.11: domains of attraction ---------------------------------

VDP_DOA_STEPS = 1000
VDP_DOA_Z_TOL = TRACKING_FRACTION  # of the unit step command
#: 20000 samples: starts far out on the beam (60 m) need ~15000 to come to rest.
BB_DOA_STEPS = 20000
#: Fig. 6.26's starts: x1,0 in (0, 60] m every 5 m (x1,0 = 0 left out, as the thesis does),
#: x2,0 in [-15, 5] m/s every 2.5 m/s.
BB_DOA_GRID = (12, 9)
BB_DOA_R1, BB_DOA_R2 = np.diag([1e2, 1e3, 1e3, 1e3]), 1e3


def ball_beam_doa_axes(n1: int, n2: int) -> tuple[np.ndarray, np.ndarray]:
    """Example 6.11's x1,0 (n1 values in (0, 60] m, 0 excluded) and x2,0 (n2 in [-15, 5] m/s)."""
    return np.linspace(60.0 / n1, 60.0, n1), np.linspace(-15.0, 5.0, n2)


def ball_beam_doa_variant(tr: Trajectory) -> dict:
    """A ball-and-beam start judged as a regulator: ||x_N|| below REGULATION_FRACTION of ||x0||.

    Also ``theta_max_rad``, the largest |beam angle| of the run (the thesis: inside (-pi/2, pi/2)
    wherever the state converges) and the ``tolerance``.
    """
    tol = REGULATION_FRACTION * float(np.linalg.norm(tr.x[0]))
    err = tr.final_state_norm() if tr.completed else float("inf")
    return variant(tr, BB_DOA_R1, converged=err < tol, final_error=err, tolerance=tol,
                   theta_max_rad=float(np.max(np.abs(tr.x[:, 2]))))


def vdp_doa_run(x0, steps: int = VDP_DOA_STEPS) -> Trajectory | list[Trajectory]:
    """Example 6.10: output feedback (y = q), integrator internal model, r = d = 1 from k = 0.

    ``x0`` of shape (B, 2): a batch of B starts, one run each (see :func:`batch_runs`).
    """
    plant = van_der_pol.model().using("A1").euler(van_der_pol.TS_S)
    R1 = 10.0 * np.eye(plant.n + 1)
    return internal_model_run(plant, integrator(), R1, 1.0, x0, steps=steps,
                              command=lambda k: 1.0, disturbance=lambda k: 1.0,
                              V1=np.eye(plant.n + 1), V2=0.1 * np.eye(1),
                              extra_measurement=False)


def ball_beam_doa_run(x0, feedback: str, steps: int = BB_DOA_STEPS) -> Trajectory | list[Trajectory]:
    """Example 6.11: FPRE regulation (Section 6.1), full state or measuring [q, theta]
    ("output") or q only ("position").  P0 (and Q0) are the DAREs at the controller's first
    point: x0, or the first estimate.  ``x0`` of shape (B, 4): a batch of B starts."""
    x0 = np.asarray(x0, dtype=float)
    C = {"full-state": ball_beam.C, "output": ball_beam.C, "position": ball_beam.H}[feedback]
    plant = ball_beam.model(C=C).using("A1").euler(ball_beam.TS_S)
    # xa,0 keeps the measured components of x0 and zeros the others.
    xhat0 = x0 if feedback == "full-state" else x0 * np.any(C != 0, axis=0)
    A0, B0 = plant.A(xhat0), plant.B(xhat0)
    P0 = riccati.dare(A0, B0, BB_DOA_R1, BB_DOA_R2)
    law = RiccatiLaw("fpre", BB_DOA_R1, BB_DOA_R2, discrete=True, P0=P0)
    if feedback == "full-state":
        policy = StateFeedback(plant, law)
    else:
        V2 = 1e2 * np.eye(C.shape[0])
        Q0 = riccati.dare(A0.mT, plant.C(xhat0).mT, np.eye(4), V2)
        estimator = RiccatiLaw("fpre", np.eye(4), V2, discrete=True, P0=Q0)
        policy = ObserverCompensator(plant, law, estimator, xhat0)
    # A ball beyond 1 km has left any domain of attraction: end such runs early.
    return simulate(plant, policy, x0, steps=steps, full_state=feedback == "full-state",
                    divergence=1e3)


def batch_runs(run: Callable[..., list[Trajectory]], x0s, *args) -> list[Trajectory]:
    """``run(x0s, *args)`` (``vdp_doa_run``, ``ball_beam_doa_run``) on a stack of starts as one batch.

    A RiccatiError names no point of a batch, so then every start is run on its own
    and only those that fail carry the failure; a point's run is the same either way.
    """
    x0s = np.asarray(x0s, dtype=float)
    try:
        return run(x0s, *args)
    except riccati.RiccatiError:
        return [run(x0, *args) for x0 in x0s]


def domain_of_attraction(example_id: str, grid: int | tuple[int, int], *, feedback: str = "output",
                         steps: int | None = None):
    """Examples 6.10 / 6.11: which initial states on a grid converge.

    ``grid`` is n (n x n) or (n1, n2) values of (x1,0, x2,0).
    "6.10": Van der Pol, x0 in [-10, 10]^2, output feedback of ``vdp_doa_run``;
    converged = max |z| over the last 10 % < VDP_DOA_Z_TOL.
    "6.11": ball and beam on :func:`ball_beam_doa_axes`, theta = thetadot = 0, ``feedback``
    "full-state" or "output" (q and theta measured); judged by :func:`ball_beam_doa_variant`.
    ``steps`` overrides the horizon (VDP_DOA_STEPS, BB_DOA_STEPS).  The starts run as one
    batch (:func:`batch_runs`).
    Returns (X1, X2, converged, metrics) with metrics "final_error" (grid), "theta_max_rad"
    (grid, 6.11 only) and "paths" (the (x1, x2) path of each run, every 10th sample).
    """
    n1, n2 = (grid, grid) if isinstance(grid, int) else grid
    if example_id == "6.10":
        x1, x2 = np.linspace(-10, 10, n1), np.linspace(-10, 10, n2)
    elif example_id == "6.11":
        if feedback not in ("full-state", "output"):
            raise ValueError(f"6.11 feedback must be 'full-state' or 'output', got {feedback!r}")
        x1, x2 = ball_beam_doa_axes(n1, n2)
    else:
        raise ValueError(f"domain of attraction is defined for '6.10' and '6.11', "
                         f"not {example_id!r}")
    X1, X2 = np.meshgrid(x1, x2)
    starts = np.column_stack([X1.ravel(), X2.ravel()])  # row by row, as np.ndindex
    metrics = {}
    if example_id == "6.10":
        runs = batch_runs(vdp_doa_run, starts, steps or VDP_DOA_STEPS)
        judged = [tracking_variant(tr, np.eye(2), VDP_DOA_Z_TOL) for tr in runs]
    else:
        runs = batch_runs(ball_beam_doa_run, np.pad(starts, ((0, 0), (0, 2))), feedback,
                          steps or BB_DOA_STEPS)
        judged = [ball_beam_doa_variant(tr) for tr in runs]
        metrics["theta_max_rad"] = np.array([v["theta_max_rad"] for v in judged]).reshape(X1.shape)
    converged = np.array([v["converged"] for v in judged]).reshape(X1.shape)
    metrics["final_error"] = np.array([v["final_error"] for v in judged]).reshape(X1.shape)
    metrics["paths"] = [tr.x[::10, :2] for tr in runs]
    return X1, X2, converged, metrics


def _grid_variant(ok: np.ndarray, final_error: np.ndarray) -> dict:
    return {"converged": bool(ok.all()), "final_error": float(np.max(final_error)),
            "Js": float("nan"), "Jc": float("nan"), "fraction_converged": float(ok.mean())}


@example("6.10", "Domain of attraction of the Van der Pol oscillator under output feedback")
def example_6_10(grid_n: int = 7) -> ExampleOutput:
    X1, X2, ok, metrics = domain_of_attraction("6.10", grid_n)
    fig = plots.outcome_grid(X1, X2, ok, "Example 6.10: initial states (o converged, x not)",
                             "q", "qdot_per_s", paths=metrics["paths"])
    ends = np.array([path[-1] for path in metrics["paths"]])
    return ExampleOutput(
        variants={"output": _grid_variant(ok, metrics["final_error"])},
        figures={"domain_of_attraction": fig},
        notes=[f"{grid_n} x {grid_n} grid of [-10, 10]^2, {VDP_DOA_STEPS} samples each",
               "weights of Example 5.3 (R1 = 10 I3, R2 = 1, V1 = I3, V2 = 0.1), integrator "
               "internal model, SDC A1, r = d = 1 from k = 0 (the thesis gives no times)",
               "the unmatched disturbance forces x2 -> -d: the state goes to [1, -1]",
               "Js, Jc are not defined for a grid of runs (NaN)"],
        extra={"converged_grid": ok, "final_error_grid": metrics["final_error"],
               "tolerance": VDP_DOA_Z_TOL, "end_state_mean": ends.mean(axis=0),
               "end_state_spread": np.ptp(ends, axis=0)})


#: Example 6.11's starts with the ball position alone measured: x1,0 in (0, 60] m, x2,0 = 0.
BB_POSITION_STARTS_M = (10.0, 20.0, 30.0, 40.0, 50.0, 60.0)


@example("6.11", "Domain of attraction of the ball and beam")
def example_6_11(grid: tuple[int, int] = BB_DOA_GRID) -> ExampleOutput:
    variants, figures, extra = {}, {}, {}
    for feedback in ("full-state", "output"):
        X1, X2, ok, metrics = domain_of_attraction("6.11", grid, feedback=feedback)
        figures[f"domain_{feedback}"] = plots.outcome_grid(
            X1, X2, ok, f"Example 6.11 (Fig. 6.26), {feedback} feedback", "x1,0 (m)", "x2,0 (m/s)")
        variants[feedback] = {**_grid_variant(ok, metrics["final_error"]),
                              "theta_max_converged_rad": float(np.max(
                                  metrics["theta_max_rad"][ok], initial=0.0))}
        extra[f"converged_grid_{feedback}"] = ok
        extra[f"final_error_grid_{feedback}"] = metrics["final_error"]
    extra["x1_0_m"], extra["x2_0_mps"] = ball_beam_doa_axes(*grid)
    position = batch_runs(ball_beam_doa_run, [[x1, 0.0, 0.0, 0.0] for x1 in BB_POSITION_STARTS_M],
                          "position", BB_DOA_STEPS)
    for x1, tr in zip(BB_POSITION_STARTS_M, position, strict=True):
        variants[f"position-only x1,0={x1:g}"] = ball_beam_doa_variant(tr)
    figures["position_only_phase"] = plots.phase(
        {f"x1,0={x1:g}": tr for x1, tr in zip(BB_POSITION_STARTS_M, position, strict=True)},
        "Example 6.11 (Fig. 6.29), q measured only")
    return ExampleOutput(
        variants=variants, figures=figures,
        notes=[f"{grid[0]} x {grid[1]} grid: x1,0 every {60 / grid[0]:g} m in (0, 60], x2,0 "
               f"every {20 / (grid[1] - 1):g} m/s in [-15, 5]; {BB_DOA_STEPS} samples each",
               f"position only: x1,0 in {BB_POSITION_STARTS_M} m, x2,0 = 0, V2 = 100",
               f"converged: ||x_N|| < {REGULATION_FRACTION:g} ||x0||",
               "runs whose state leaves |x| < 1e3 are ended early as diverged",
               "Pa,0, Qa,0: the DARE at the controller's first point (not given in the thesis)",
               "SDC A1 (not given in the thesis)",
               "Js, Jc of the grids are not defined (NaN); the position-only runs carry theirs"],
        extra=extra)


# ---- the thesis's claims (flightfaux.apps.claims) ------------------------------------

def _levels_finds(labels=None):
    """``finds`` of an ln|z| claim: each run's max |z| over its last 10 % and its natural log."""
    def finds(summary: dict) -> str:
        v = summary["variants"]
        return "; ".join(f"{k}: max|z| {number(v[k]['final_error'])} (ln {number(v[k]['ln_final_error'])})"
                         for k in labels or v)
    return finds


def _input_finds(*groups: str):
    """``finds`` of a claim on the inputs: per SDC of each group, max |u| after the first third."""
    def finds(summary: dict) -> str:
        v = summary["variants"]
        return " | ".join(f"{group}: " + "; ".join(
            f"{k.split()[0]}: max|u| late {number(e['u_peak_late'])}, max|z| {number(e['final_error'])}"
            for k, e in v.items() if k.endswith(f" {group}")) for group in groups)
    return finds


def _map_finds(summary: dict) -> str:
    m = summary["amplitude_frequency_map"]
    ok, amps = np.array(m["converged"], dtype=bool), np.array(m["amplitudes_m"])
    err = np.array(m["final_error_m"], dtype=float) / amps[:, None]
    cols = []
    for j, om in enumerate(m["omegas_rad_per_sample"]):
        best = amps[ok[:, j]].max() if ok[:, j].any() else None
        cols.append(f"{om * 1e3:.1f}e-3: largest followed {number(best)} m, "
                    f"least max|z|/a {number(float(np.min(err[:, j])))}")
    return f"{int(ok.sum())}/{ok.size} points followed; " + "; ".join(cols)


def _initial_condition_finds(summary: dict) -> str:
    v = summary["variants"]
    return (f"Pa0=I: {v['Pa0=I']['failure'] or 'completed'}; Pa0=Pa: max|z| "
            f"{number(v['Pa0=Pa']['final_error'])} ({'converged' if v['Pa0=Pa']['converged'] else 'NOT converged'}); "
            f"(3.45) from I first stabilises Aa(x0), Ba(x0) at k = "
            f"{summary['first_stabilising_step_from_identity']}")


def _vdp_doa_finds(summary: dict) -> str:
    v = summary["variants"]["output"]
    return (f"{number(100 * v['fraction_converged'])} % of the starts converge (worst max|z| "
            f"{number(v['final_error'])}); the states end at {np.round(summary['end_state_mean'], 4).tolist()} "
            f"(spread {number(float(np.max(summary['end_state_spread'])))})")


def _bb_grid_finds(summary: dict) -> str:
    v = summary["variants"]
    x1 = summary["x1_0_m"]
    return (f"{len(x1)} x {len(summary['x2_0_mps'])} starts, x1,0 {number(x1[0])}-{number(x1[-1])} m: " + "; ".join(
        f"{fb}: {number(100 * v[fb]['fraction_converged'])} % converge, largest |theta| of a converging "
        f"run {number(v[fb]['theta_max_converged_rad'])} rad" for fb in ("full-state", "output")))


def _bb_position_finds(summary: dict) -> str:
    v = summary["variants"]
    return "; ".join(f"{k.split()[-1]}: ||x_N|| {number(e['final_error'])} "
                     f"({'converged' if e['converged'] else 'NOT converged'})"
                     for k, e in v.items() if k.startswith("position-only"))


T = "tests/examples/test_ch6_tracking.py::"
claim("6.5a", "6.5", "Fig. 6.9", "Tracking FPRE from P(0) = I2, g(0) = 0 follows a unit step command "
      "and rejects a unit step disturbance.", tracking_finds,
      test=T + "test_6_5_step_settles_at_the_static_offset_of_the_tracking_law")
claim("6.5b", "6.5", "Fig. 6.10", "Tracking FPRE follows r = sin(0.5 t) against d = 0.1 cos(5 t).",
      tracking_finds, verdict="differs",
      why="g of (6.11) is integrated forward, so it lags a moving command: the error is periodic "
      "(two successive periods agree within 2 %) and larger than the SDRE's of the same law "
      "(5.5b, itself 7 %), about 15 % of the amplitude; docs/examples.md, 6.5",
      test=T + "test_6_5_harmonic_error_is_periodic_and_larger_than_the_sdre_laws")
claim("6.6a", "6.6", "Figs. 6.11, 6.12", "Internal-model FPRE (Omega1 = 0.01, Omega2 = 0.05 rad/sample) "
      "follows r = sin(0.01 k) against d = cos(0.05 k) with A1 and A2, full state and output feedback.",
      tracking_finds, test=T + "test_6_6_with_mu_0_15_z_falls_by_orders_then_levels_off")
claim("6.6b", "6.6", "Figs. 6.11, 6.12", "ln|z| falls to about -20 under full state (|z| ~ 2e-9) and "
      "about -15 under output feedback.", _levels_finds(), verdict="differs",
      why="exact following (x1 = r, x2 = r' - d) needs an input with 3 Omega1 and Omega2 +- 2 Omega1, "
      "made by mu x1^2 x2 (its Fourier coefficients computed directly from (5.26)), which an "
      "internal model of Omega1, Omega2 cannot generate: z levels off at 2.6e-4 (ln -8.3); with "
      "those three frequencies added to the internal model z falls to ~3e-10 (ln -22), the "
      "thesis's level; docs/examples.md, 6.6",
      test=T + "test_6_6_the_level_of_z_is_set_by_the_harmonics_missing_from_the_internal_model")
claim("6.7a", "6.7", "Figs. 6.13, 6.14", "Internal-model FPRE makes the cart follow r = 0.015 sin(0.007 k) m "
      "against d = 0.1 cos(0.007 k) N with every SDC A1-A4, full state and output feedback "
      "(ln|z| down to -20).", _levels_finds(), verdict="differs",
      why="from (5.31) the cart force the arm must make needs a fundamental of sin(theta) of "
      "|(k - (M + m) w^2 + j b w) a - d| / (m e w^2) = 1.41, above the 4/pi any signal bounded "
      "by 1 has (formula checked against the equations of motion): no bounded arm motion follows "
      "this command; docs/examples.md, 6.7",
      test=T + "test_6_7_the_thesis_command_is_unattainable_and_the_map_marks_it")
claim("6.7b", "6.7", "p. 105", "The inputs of A1 and A2 oscillate with larger magnitudes than those "
      "of A3 and A4.", _input_finds("full-state"),
      test=T + "test_6_7_inputs_of_A1_A2_oscillate_more_than_those_of_A3_A4")
claim("6.7c", "6.7", "Fig. 6.15", "Without a disturbance, commands near the RTAC's natural frequency "
      "are followed at larger amplitudes than elsewhere in [0.005, 0.02] rad/sample.", _map_finds,
      test=T + "test_6_7_near_the_natural_frequency_larger_amplitudes_are_followed")
claim("6.8a", "6.8", "Figs. 6.17, 6.18", "With R2 = 1e4, A1-A3 perform alike and A4-A6 show "
      "high-frequency oscillations (the thesis's figures show them under full state).",
      _input_finds("R2=1e4 full-state", "R2=1e4 output"),
      test=T + "test_6_8_R2_1e4_A4_oscillates_and_R2_1e5_removes_it")
claim("6.8b", "6.8", "Figs. 6.19, 6.20", "With R2 = 1e5 the oscillations are gone and all six SDCs "
      "respond alike.", _input_finds("R2=1e5 full-state", "R2=1e5 output"),
      test=T + "test_6_8_R2_1e4_A4_oscillates_and_R2_1e5_removes_it")
claim("6.8c", "6.8", "Fig. 6.21", "At Omega = 0.005 rad/sample with R2 = 1 all six SDCs give similar "
      "responses, full state and output feedback.",
      _input_finds("Omega=0.005 R2=1 full-state", "Omega=0.005 R2=1 output"),
      test=T + "test_6_8_at_omega_0_005_the_sdcs_respond_alike")
claim("6.8d", "6.8", "Fig. 6.22", "With the double integrator (3.56) output feedback follows a "
      "triangular command of 0.1 m.", _levels_finds(["A1 triangle output"]), verdict="differs",
      why="the double integrator models a ramp, not its reversals: between corners z falls, each "
      "slope reversal kicks it back to ~0.02 m (the test measures both), so max|z| over the "
      "last 10 % is not within 1 % of 0.1 m; docs/examples.md, 6.8",
      test=T + "test_6_8_triangle_is_followed_between_corners_and_kicked_at_each")
claim("6.8e", "6.8", "Figs. 6.17-6.21", "ln|z| falls to about -30 under full state and -20 under "
      "output feedback.", _levels_finds(["A1 R2=1e4 full-state", "A1 R2=1e4 output",
                                         "A1 Omega=0.005 R2=1 full-state", "A1 Omega=0.005 R2=1 output"]),
      verdict="differs",
      why="z levels off at 6.6e-5 (ln -9.6) full state and ~1e-3 (ln -6.9) output, and the level "
      "falls faster than the square of the amplitude (about its fourth power, tested): a "
      "precision floor or any linear mismatch would scale with the amplitude, so the level is "
      "the plant's nonlinearity (sin x3, x1 x4^2) making harmonics of Omega that an internal "
      "model of Omega alone cannot cancel, as 6.6b shows on the Van der Pol oscillator by adding "
      "them; docs/examples.md, 6.8",
      test=T + "test_6_8_the_residual_is_a_nonlinear_effect")
claim("6.9a", "6.9", "Figs. 6.23, 6.24", "The transient from Pa,0 = Pa is better than from Pa,0 = I.",
      _initial_condition_finds,
      test=T + "test_6_9_from_identity_the_fpre_gain_stabilises_only_after_the_state_has_diverged")
claim("6.9b", "6.9", "p. 111", "The rate of convergence is the same from Pa,0 = I and Pa,0 = Pa.",
      _initial_condition_finds, verdict="differs",
      why="A1(x0) has a real pole at +20.9 rad/s (1.021 a sample); (3.45) from I at the frozen "
      "Aa(x0), Ba(x0) (a plain loop, independent of the controller) first gives a stabilising "
      "gain at k = 508, and the run from I diverges at 0.35 s, before it; Fig. 6.23 (x1 up to "
      "0.5 m) must come from a setting the text does not give; docs/examples.md, 6.9",
      test=T + "test_6_9_from_identity_the_fpre_gain_stabilises_only_after_the_state_has_diverged")
claim("6.10a", "6.10", "Fig. 6.25", "Every start in [-10, 10]^2 converges: zero asymptotic "
      "command-following error.", _vdp_doa_finds,
      test=T + "test_6_10_every_initial_state_converges_to_zero_error_at_1_minus_1")
claim("6.10b", "6.10", "p. 113", "The trajectories converge to [1 0]^T.", _vdp_doa_finds,
      verdict="inconsistent",
      why="with the unmatched disturbance D1 = [1 0]^T of (5.62) that 6.10 keeps, x1' = x2 + d, so "
      "at rest x2 = -d = -1: zero error means [1, -1], not [1, 0] (which holds only for d = 0); "
      "docs/examples.md, 6.10",
      test=T + "test_6_10_every_initial_state_converges_to_zero_error_at_1_minus_1")
claim("6.11a", "6.11", "Fig. 6.26", "Over x1,0 in (0, 60] m, x2,0 in [-15, 5] m/s some starts converge "
      "under full state and under output feedback ([q, theta]) and some do not.", _bb_grid_finds,
      test=T + "test_6_11_some_starts_converge_and_one_turns_the_beam_past_a_quarter_turn")
claim("6.11b", "6.11", "p. 114", "Wherever the state converges the beam angle stays in (-pi/2, pi/2).",
      _bb_grid_finds, verdict="differs",
      why="a counterexample: from (40 m, -12.5 m/s) under full state the beam reaches 1.78 rad and "
      "the state still comes to rest (1.9e-8); (6.19)-(6.22) put no bound at pi/2 on theta (past it "
      "gravity pushes the ball back the other way); docs/examples.md, 6.11",
      test=T + "test_6_11_some_starts_converge_and_one_turns_the_beam_past_a_quarter_turn")
claim("6.11c", "6.11", "Fig. 6.29", "With the ball position alone measured every start x1,0 in (0, 60] m "
      "(x2,0 = 0) converges.", _bb_position_finds,
      test=T + "test_6_11_position_only_starts_converge_far_out_on_the_beam")
