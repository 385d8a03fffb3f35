"""The tactical UAV of thesis Chapter 7: Tables 7.1-7.3 and the choices the thesis leaves open.

From the thesis: mass and inertia (Table 7.2), span and speeds (Table 7.1), the
aerodynamic derivatives of (7.14) (Table 7.3, with CD0 = 0.016, CL0 = 0.1,
Cm0 = 0.273 and CY0 = Cl0 = Cn0 = 0).

Chosen here, because the thesis does not give them:

- wing area S = 1.6 m^2 and mean chord c = 0.372 m (aspect ratio b^2/S = 11.6);
  level flight at 40 m/s and 1000 m then trims at alpha ~ 2.5 deg with ~100 N of
  thrust, inside the 2-5 deg and 20-140 N ranges of Figs. 7.4 and 7.6;
- maximum thrust 350 N (a level turn plus a 5 m/s climb at 60 m/s needs ~300 N);
- surface limits +-25 deg on aileron, elevator and rudder;
- banks of at most 60 deg (load factor 2) in the maneuvers it is asked to fly;
- u0 = 40 m/s (the cruise speed) as the reference speed of the nondimensional
  rates b/(2 u0) p, c/(2 u0) q of (7.14).

Surface sign convention (it makes the signs of Table 7.3 physical):
positive elevator = trailing edge down (nose-down moment, Cm_de < 0);
positive aileron = right aileron trailing edge up, left down (right-wing-down
roll, Cl_da > 0); positive rudder = trailing edge left (nose-left yaw, Cn_dr < 0).
The thesis's Cm0 = 0.273 with Cm_de = -0.75 then needs ~ +16 deg of elevator to trim.

The product of inertia follows the convention of the equations of motion
(7.4)-(7.6): the inertia matrix is [[Jxx, 0, -Jxz], [0, Jyy, 0], [-Jxz, 0, Jzz]].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

G0_MPS2 = 9.80665
# ISA troposphere constants (the ones JSBSim's standard atmosphere uses).
_ISA_T0_K = 288.15
_ISA_P0_PA = 101325.0
_ISA_LAPSE_KPM = 0.0065
_ISA_R_JPKGK = 287.05287
_EARTH_RADIUS_GEOPOTENTIAL_M = 6356766.0
_ISA_TROPOPAUSE_M = 11000.0


def isa_density_kgpm3(altitude_m: float) -> float:
    """ISA air density at a geometric altitude in the troposphere (below 11 km).

    The ISA is defined on geopotential altitude; the conversion keeps this in
    step with JSBSim's standard atmosphere.
    """
    h_gp = _EARTH_RADIUS_GEOPOTENTIAL_M * altitude_m / (_EARTH_RADIUS_GEOPOTENTIAL_M + altitude_m)
    if not -1000.0 <= h_gp <= _ISA_TROPOPAUSE_M:
        raise ValueError(f"isa_density_kgpm3 covers -1000 m to 11000 m (the troposphere); "
                         f"got altitude_m = {altitude_m}")
    T_K = _ISA_T0_K - _ISA_LAPSE_KPM * h_gp
    p_Pa = _ISA_P0_PA * (T_K / _ISA_T0_K) ** (G0_MPS2 / (_ISA_LAPSE_KPM * _ISA_R_JPKGK))
    return p_Pa / (_ISA_R_JPKGK * T_K)


@dataclass(frozen=True)
class TacticalUAV:
    """Mass, geometry, aerodynamic derivatives (per rad) and limits of the thesis's UAV.

    The defaults are the thesis's values and this module's documented choices.
    Derivative names follow (7.14): ``CL_alphadot`` multiplies c/(2 u0) alphadot,
    ``Cl_p`` multiplies b/(2 u0) p, and so on.
    """

    # Table 7.2
    mass_kg: float = 105.0
    Jxx_kgm2: float = 37.58
    Jyy_kgm2: float = 34.12
    Jzz_kgm2: float = 67.04
    Jxz_kgm2: float = -6.91
    # Table 7.1
    span_m: float = 4.3
    length_m: float = 3.0
    fuselage_width_m: float = 0.3
    empty_mass_kg: float = 90.0
    max_payload_kg: float = 30.0
    stall_speed_mps: float = 18.0
    cruise_speed_mps: float = 40.0
    max_speed_mps: float = 83.0
    # Choices the thesis leaves open (see the module docstring)
    wing_area_m2: float = 1.6
    chord_m: float = 0.372
    u0_mps: float = 40.0
    thrust_max_n: float = 350.0
    aileron_max_rad: float = math.radians(25.0)
    elevator_max_rad: float = math.radians(25.0)
    rudder_max_rad: float = math.radians(25.0)
    max_bank_rad: float = math.radians(60.0)  # load factor 2: the most it is flown at here
    g_mps2: float = G0_MPS2
    # (7.14) and Table 7.3
    CD0: float = 0.016
    CD_alpha: float = 0.8
    CD_de: float = 0.0741
    CL0: float = 0.1
    CL_alpha: float = 11.65
    CL_alphadot: float = 1.46
    CL_q: float = 3.9
    CL_de: float = 0.4275
    CY_beta: float = -0.374
    CY_p: float = -0.03
    CY_r: float = 0.21
    CY_da: float = 0.0
    CY_dr: float = 0.11
    Cl_beta: float = -0.135
    Cl_p: float = -0.47
    Cl_r: float = 0.07
    Cl_da: float = 0.23
    Cl_dr: float = 0.1
    Cm0: float = 0.273
    Cm_alpha: float = -1.5
    Cm_alphadot: float = -5.2
    Cm_q: float = -13.3
    Cm_de: float = -0.75
    Cn_beta: float = 0.6503
    Cn_p: float = -0.027
    Cn_r: float = -0.093
    Cn_da: float = -0.0055
    Cn_dr: float = -0.043

    def __post_init__(self):
        for name in ("mass_kg", "Jxx_kgm2", "Jyy_kgm2", "Jzz_kgm2", "span_m", "wing_area_m2",
                     "chord_m", "u0_mps", "thrust_max_n", "aileron_max_rad",
                     "elevator_max_rad", "rudder_max_rad", "g_mps2"):
            if not getattr(self, name) > 0:
                raise ValueError(f"TacticalUAV.{name} must be positive, got {getattr(self, name)}")
        if not self.Jxx_kgm2 * self.Jzz_kgm2 > self.Jxz_kgm2 ** 2:
            raise ValueError("TacticalUAV: Jxx Jzz - Jxz^2 must be positive for a physical "
                             f"inertia matrix; got Jxx={self.Jxx_kgm2}, Jzz={self.Jzz_kgm2}, "
                             f"Jxz={self.Jxz_kgm2}")

    # ---- the nondimensional-rate factors of (7.14) -----------------------
    @property
    def b_over_2u0_s(self) -> float:
        """b/(2 u0) of (7.14), seconds."""
        return self.span_m / (2.0 * self.u0_mps)

    @property
    def c_over_2u0_s(self) -> float:
        """c/(2 u0) of (7.14), seconds."""
        return self.chord_m / (2.0 * self.u0_mps)

    # ---- inertia ---------------------------------------------------------
    @property
    def inertia_matrix_kgm2(self) -> np.ndarray:
        """J with the products of inertia as (7.4)-(7.6) use them: J[0, 2] = J[2, 0] = -Jxz."""
        return np.array([[self.Jxx_kgm2, 0.0, -self.Jxz_kgm2],
                         [0.0, self.Jyy_kgm2, 0.0],
                         [-self.Jxz_kgm2, 0.0, self.Jzz_kgm2]])

    @cached_property
    def inertia_constants(self) -> tuple[float, ...]:
        """(c1, ..., c9) of (7.24), with c8 = ((Jxx - Jyy) Jxx + Jxz^2) / G.

        They give pdot = (c1 r + c2 p) q + c3 L + c4 N, qdot = c5 p r - c6 (p^2 - r^2)
        + c7 M, rdot = (c8 p - c2 r) q + c4 L + c9 N.  The printed c8 has -Jxz^2;
        solving (7.4)-(7.6) for pdot, rdot gives +Jxz^2 (tested).
        """
        Jxx, Jyy, Jzz, Jxz = self.Jxx_kgm2, self.Jyy_kgm2, self.Jzz_kgm2, self.Jxz_kgm2
        G = Jxx * Jzz - Jxz ** 2
        return (((Jyy - Jzz) * Jzz - Jxz ** 2) / G, (Jxx - Jyy + Jzz) * Jxz / G, Jzz / G, Jxz / G,
                (Jzz - Jxx) / Jyy, Jxz / Jyy, 1.0 / Jyy, ((Jxx - Jyy) * Jxx + Jxz ** 2) / G, Jxx / G)

    c1 = property(lambda self: self.inertia_constants[0], doc="c1 of (7.24)")
    c2 = property(lambda self: self.inertia_constants[1], doc="c2 of (7.24)")
    c3 = property(lambda self: self.inertia_constants[2], doc="c3 of (7.24)")
    c4 = property(lambda self: self.inertia_constants[3], doc="c4 of (7.24)")
    c5 = property(lambda self: self.inertia_constants[4], doc="c5 of (7.24)")
    c6 = property(lambda self: self.inertia_constants[5], doc="c6 of (7.24)")
    c7 = property(lambda self: self.inertia_constants[6], doc="c7 of (7.24)")
    c8 = property(lambda self: self.inertia_constants[7], doc="c8 of (7.24), sign corrected")
    c9 = property(lambda self: self.inertia_constants[8], doc="c9 of (7.24)")

    # ---- limits ------------------------------------------------------------
    @cached_property
    def controls_min(self) -> np.ndarray:
        """Lower limits of [da_rad, de_rad, dr_rad, thrust_n] (read-only)."""
        lo = np.array([-self.aileron_max_rad, -self.elevator_max_rad, -self.rudder_max_rad, 0.0])
        lo.setflags(write=False)
        return lo

    @cached_property
    def controls_max(self) -> np.ndarray:
        """Upper limits of [da_rad, de_rad, dr_rad, thrust_n] (read-only)."""
        hi = np.array([self.aileron_max_rad, self.elevator_max_rad, self.rudder_max_rad,
                       self.thrust_max_n])
        hi.setflags(write=False)
        return hi
