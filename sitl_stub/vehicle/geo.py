"""Local metres (x east, y north, z up) around one origin <-> WGS84 degrees and AMSL metres.

A tangent-plane approximation with the WGS84 radii of curvature at the origin: over the few
kilometres a swarm mission spans its error is millimetres, far below anything a test checks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

_WGS84_A_M = 6378137.0
_WGS84_E2 = 6.69437999014e-3


@dataclass(frozen=True)
class GeoOrigin:
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float

    def _radii_m(self) -> tuple[float, float]:
        sin_lat = math.sin(math.radians(self.lat_deg))
        w = math.sqrt(1.0 - _WGS84_E2 * sin_lat * sin_lat)
        meridian_m = _WGS84_A_M * (1.0 - _WGS84_E2) / (w * w * w)
        prime_vertical_m = _WGS84_A_M / w
        return meridian_m, prime_vertical_m

    def to_global(self, x_m: float, y_m: float, z_m: float) -> tuple[float, float, float]:
        """(east, north, up) metres -> (lat_deg, lon_deg, alt_amsl_m)."""
        meridian_m, prime_m = self._radii_m()
        lat_deg = self.lat_deg + math.degrees(y_m / meridian_m)
        lon_deg = self.lon_deg + math.degrees(x_m / (prime_m * math.cos(math.radians(self.lat_deg))))
        return lat_deg, lon_deg, self.alt_amsl_m + z_m

    def to_local(self, lat_deg: float, lon_deg: float, alt_amsl_m: float) -> tuple[float, float, float]:
        """(lat_deg, lon_deg, alt_amsl_m) -> (east, north, up) metres."""
        meridian_m, prime_m = self._radii_m()
        y_m = math.radians(lat_deg - self.lat_deg) * meridian_m
        x_m = math.radians(lon_deg - self.lon_deg) * prime_m * math.cos(math.radians(self.lat_deg))
        return x_m, y_m, alt_amsl_m - self.alt_amsl_m
