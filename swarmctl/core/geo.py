"""Local mission metres (x east, y north, up) <-> WGS84 latitude, longitude and AMSL altitude.

Every PX4 has its own local origin, so the swarm shares one frame: the mission origin. The
conversion goes through ECEF on the WGS84 ellipsoid (exact, not a flat-earth approximation),
so a 1 km map keeps millimetre accuracy. AMSL is treated as height above the ellipsoid: the geoid
offset is constant over a mission area and cancels out between origin and vehicle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["LocalFrame"]

_A = 6378137.0  # WGS84 semi-major axis, m
_F = 1 / 298.257223563
_E2 = _F * (2 - _F)


def _geodetic_to_ecef(lat_deg: float, lon_deg: float, h_m: float) -> tuple[float, float, float]:
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    n = _A / math.sqrt(1 - _E2 * math.sin(lat) ** 2)
    return (
        (n + h_m) * math.cos(lat) * math.cos(lon),
        (n + h_m) * math.cos(lat) * math.sin(lon),
        (n * (1 - _E2) + h_m) * math.sin(lat),
    )


def _ecef_to_geodetic(x: float, y: float, z: float) -> tuple[float, float, float]:
    lon = math.atan2(y, x)
    p = math.hypot(x, y)
    lat = math.atan2(z, p * (1 - _E2))
    for _ in range(6):  # converges to < 1e-12 rad in 3-4 iterations at any altitude we fly
        n = _A / math.sqrt(1 - _E2 * math.sin(lat) ** 2)
        h = p / math.cos(lat) - n
        lat = math.atan2(z, p * (1 - _E2 * n / (n + h)))
    n = _A / math.sqrt(1 - _E2 * math.sin(lat) ** 2)
    h = p / math.cos(lat) - n
    return math.degrees(lat), math.degrees(lon), h


@dataclass(frozen=True)
class LocalFrame:
    """East-north-up metres around (lat_deg, lon_deg, alt_amsl_m)."""

    lat_deg: float
    lon_deg: float
    alt_amsl_m: float = 0.0

    def to_global(self, x_m: float, y_m: float, up_m: float = 0.0) -> tuple[float, float, float]:
        """Local (east, north, up) metres -> (lat_deg, lon_deg, alt_amsl_m)."""
        lat0, lon0 = math.radians(self.lat_deg), math.radians(self.lon_deg)
        x0, y0, z0 = _geodetic_to_ecef(self.lat_deg, self.lon_deg, self.alt_amsl_m)
        sl, cl = math.sin(lat0), math.cos(lat0)
        so, co = math.sin(lon0), math.cos(lon0)
        dx = -so * x_m - sl * co * y_m + cl * co * up_m
        dy = co * x_m - sl * so * y_m + cl * so * up_m
        dz = cl * y_m + sl * up_m
        return _ecef_to_geodetic(x0 + dx, y0 + dy, z0 + dz)

    def to_local(self, lat_deg: float, lon_deg: float, alt_amsl_m: float) -> tuple[float, float, float]:
        """(lat_deg, lon_deg, alt_amsl_m) -> local (east, north, up) metres."""
        lat0, lon0 = math.radians(self.lat_deg), math.radians(self.lon_deg)
        x0, y0, z0 = _geodetic_to_ecef(self.lat_deg, self.lon_deg, self.alt_amsl_m)
        x, y, z = _geodetic_to_ecef(lat_deg, lon_deg, alt_amsl_m)
        dx, dy, dz = x - x0, y - y0, z - z0
        sl, cl = math.sin(lat0), math.cos(lat0)
        so, co = math.sin(lon0), math.cos(lon0)
        east = -so * dx + co * dy
        north = -sl * co * dx - sl * so * dy + cl * dz
        up = cl * co * dx + cl * so * dy + sl * dz
        return east, north, up
