"""The axially loaded, simply supported beam of Example 4.5: (4.15)-(4.22).

Euler-Bernoulli beam of length L, bending stiffness EI and mass per length
m = rho A under the periodic axial (compressive) load P1 + P2 cos(omega t),

    EI v'''' + (P1 + P2 cos(omega t)) v'' + m v_tt = 0,              (4.15)

expanded in its first r mode shapes phi_i(x) = sin(i pi x / L), (4.16)-(4.17),
gives for each modal amplitude f_i

    f_i'' + omega_i^2 (1 - (P1 + P2 cos(omega t)) / P*_i) f_i = 0,    (4.18)

omega_i = i^2 pi^2 / L^2 sqrt(EI / m), P*_i = i^2 pi^2 EI / L^2 the Euler
buckling loads (4.19), or, with Omega_i = omega_i sqrt(1 - P1 / P*_i) and
mu_i = P2 / (2 (P*_i - P1)) (4.20), f_i'' + Omega_i^2 (1 - 2 mu_i cos(omega t)) f_i = 0
(4.21).  State (4.22): [f_1 .. f_r, f_1' .. f_r'], A(t) = [[0, I], [M(t), 0]].

Re-derived from (4.15) where the extracted text is wrong or silent:
- M(t) = -diag(Omega_i^2 (1 - 2 mu_i cos(omega t))): the minus sign, lost in the
  extracted matrix, is the sign of (4.21) solved for f_i''; and mu_i divides by
  P*_i - P1 (the text prints P0, which (4.18) = (4.21) rules out).
- A transverse point force F at x_a (and d at x_d) projected on mode i gives
  f_i'' += (2 / (m L)) phi_i(x_a) F, since the integral of phi_i^2 over the span
  is L / 2; this module keeps that factor by default, so u and d are forces in
  newtons.  The thesis prints B = [0 .. 0 phi_1(x_a) .. phi_r(x_a)]^T and D1
  likewise, without it: ``printed_B=True`` builds that model, in which u and d
  act on the modal accelerations directly (m/s^2).  The factor is 29.6 1/kg for
  the default beam, so the same R2 weighs a force 29.6^2 = 876 times less than
  the printed model's input, and the same white noise of 2 is 29.6 times
  stronger.  C = [phi_1(x_s) .. phi_r(x_s) 0 .. 0]
  as printed: y = v(x_s, t) in metres.

Data: aluminium (E = 69 GPa and rho = 2700 kg/m^3, chosen: the thesis names
the material only), L = 1 m, 5 mm x 5 mm square section, r = 5 modes (the
"10th-order LTV" beam of the conclusions), x_a = L/4, x_s = L/3, x_d = 3L/4,
P1 = 30 N (below P*_1 = 35.5 N), P2 = 10 N, omega = 10 rad/s; the disturbance
of the second scenario is white noise of standard deviation ``DISTURBANCE_STD_N``.
The plant is linear in x: its one parameterisation "A" is exact and has no
singularity; the factory rejects P1 >= P*_1, where Omega_1 stops being real.
"""

from __future__ import annotations

import numpy as np

from .base import PseudoLinearModel

#: Standard deviation of the white noise d at x_d in Example 4.5 (N; m/s^2 in the printed
#: model).
DISTURBANCE_STD_N = 2.0


def mode_shapes(position_m: float, length_m: float, n_modes: int) -> np.ndarray:
    """phi_i(position) = sin(i pi position / L) for i = 1 .. n_modes, (4.16)."""
    return np.sin(np.arange(1, n_modes + 1) * np.pi * position_m / length_m)


def model(*, youngs_modulus_pa: float = 69e9, density_kg_m3: float = 2700.0,
          length_m: float = 1.0, width_m: float = 0.005, n_modes: int = 5,
          P1_n: float = 30.0, P2_n: float = 10.0, omega_rad_s: float = 10.0,
          xa_m: float | None = None, xs_m: float | None = None,
          xd_m: float | None = None, printed_B: bool = False) -> PseudoLinearModel:
    """The modal beam model (4.20)-(4.22); positions default to L/4, L/3, 3L/4.

    ``printed_B``: B and D1 as printed, the mode shapes alone (u, d modal accelerations),
    instead of the projected point forces in N (B, D1 carry 2 / (m L)).
    """
    L, r = length_m, n_modes
    xa_m = L / 4 if xa_m is None else xa_m
    xs_m = L / 3 if xs_m is None else xs_m
    xd_m = 3 * L / 4 if xd_m is None else xd_m
    for name, pos in (("xa_m", xa_m), ("xs_m", xs_m), ("xd_m", xd_m)):
        if not 0 < pos < L:
            raise ValueError(f"{name} = {pos} must be an interior point of the beam (0, {L})")
    EI = youngs_modulus_pa * width_m**4 / 12
    mass_per_length = density_kg_m3 * width_m**2
    i = np.arange(1, r + 1)
    omega_i = i**2 * np.pi**2 / L**2 * np.sqrt(EI / mass_per_length)    # (4.16)
    P_star = i**2 * np.pi**2 * EI / L**2                                # (4.19)
    if not P1_n < P_star[0]:
        raise ValueError(f"P1_n = {P1_n} N must be below the first buckling load "
                         f"P*_1 = {P_star[0]:.4g} N")
    Omega2 = omega_i**2 * (1 - P1_n / P_star)                           # (4.20)
    mu = P2_n / (2 * (P_star - P1_n))
    modal_gain = 1.0 if printed_B else 2 / (mass_per_length * L)
    B = np.concatenate([np.zeros(r), modal_gain * mode_shapes(xa_m, L, r)])[:, None]
    D1 = np.concatenate([np.zeros(r), modal_gain * mode_shapes(xd_m, L, r)])[:, None]
    C = np.concatenate([mode_shapes(xs_m, L, r), np.zeros(r)])[None, :]

    def A(x, t=0.0):  # (4.21), (4.22)
        out = np.zeros((2 * r, 2 * r))
        out[:r, r:] = np.eye(r)
        out[r:, :r] = np.diag(-Omega2 * (1 - 2 * mu * np.cos(omega_rad_s * t)))
        return out

    def f(x, u, d, t):  # (4.18) with the projected point forces
        load = P1_n + P2_n * np.cos(omega_rad_s * t)
        accel = -omega_i**2 * (1 - load / P_star) * x[:r] + B[r:, 0] * u[0] + D1[r:, 0] * d[0]
        return np.concatenate([x[r:], accel])

    return PseudoLinearModel(
        name="flexible_beam", f=f, sdc={"A": A}, input_matrix=B, disturbance_matrix=D1,
        measurement=C,
        state_names=(*(f"f{k}_m" for k in i), *(f"f{k}dot_mps" for k in i)),
        input_names=("u_mps2",) if printed_B else ("u_n",),
        disturbance_names=("d_mps2",) if printed_B else ("d_n",), exact={"A"},
        params=dict(youngs_modulus_pa=youngs_modulus_pa, density_kg_m3=density_kg_m3,
                    length_m=L, width_m=width_m, n_modes=r, P1_n=P1_n, P2_n=P2_n,
                    omega_rad_s=omega_rad_s, xa_m=xa_m, xs_m=xs_m, xd_m=xd_m))
