"""The local level frame of a flight: north and east in metres from its start point (WGS84)."""

from __future__ import annotations

import math

WGS84_A_M = 6378137.0
WGS84_E2 = 6.69437999014e-3


def metres_per_degree(latitude_deg: float, altitude_m: float) -> tuple[float, float]:
    """Metres per degree of latitude and of longitude at this latitude and height: the
    meridian and prime-vertical radii of curvature of WGS84, plus the height."""
    lat = math.radians(latitude_deg)
    den = 1.0 - WGS84_E2 * math.sin(lat) ** 2
    return (math.radians(WGS84_A_M * (1.0 - WGS84_E2) / den ** 1.5 + altitude_m),
            math.radians(WGS84_A_M / math.sqrt(den) + altitude_m) * math.cos(lat))
