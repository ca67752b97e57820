"""Are the vehicles where the mission is? Checked from their homes before anything takes off.

A mission's map is in metres around its origin; the vehicles' homes are wherever they stand.
Each home must lie within `flight.launch_radius_m` of the base station, or the UAV is refused
(a mission near Genoa flown against PX4 SITL's homes near Zurich would send every UAV 330 km
away). With `origin: auto` the origin is chosen so that the base station stands at the centroid
of the homes. Homes whose altitudes differ by more than `flight.home_spread_m` (uneven ground,
a bad GPS) are reported, and flown (warn) or refused, as the mission says.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...core.geo import LocalFrame
from .observations import Telemetry

__all__ = ["HEARTBEAT_TIMEOUT_S", "Home", "PlacementReport", "home_of", "homeless_reason", "frame_for_homes",
           "check_placement"]

HEARTBEAT_TIMEOUT_S = 3.0  # MAVSDK's: a link with no HEARTBEAT for this long is down


@dataclass(frozen=True)
class Home:
    uav: str
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float


def home_of(uav: str, tel: Telemetry | None) -> Home | None:
    """The UAV's home as its telemetry reports it (HOME_POSITION), or None before it has one."""
    if tel is None or tel.home_lat_deg is None or tel.home_lon_deg is None or tel.home_alt_amsl_m is None:
        return None
    return Home(uav, tel.home_lat_deg, tel.home_lon_deg, tel.home_alt_amsl_m)


def homeless_reason(tel: Telemetry | None, timeout_s: float, now_s: float, speed_factor: float = 1.0) -> str:
    """Why a UAV has no home, with what was heard from it: a vehicle that streams positions
    has a GPS fix but sent no home; one that sends none has no fix (PX4 sets home on its first).
    A link that is down says whether the vehicle still sends heartbeats (its guard saw one within
    MAVSDK's timeout: the loss is MAVSDK's) or has gone quiet. `now_s` is the controller clock's
    time, as `tel`'s; the age said is in wall seconds, as MAVSDK's timeout is."""
    if tel is None or not tel.connected:
        heard = "its link is down"
        if tel is not None and tel.heartbeat_t_s is not None:
            age_s = (now_s - tel.heartbeat_t_s) / speed_factor
            if age_s <= HEARTBEAT_TIMEOUT_S:
                heard += f" in MAVSDK, though the vehicle's last HEARTBEAT passed its guard {age_s:.1f} s ago"
            else:
                heard += f": its last HEARTBEAT came {age_s:.0f} s ago"
    elif tel.position_t_s is None:
        heard = "connected, no position yet: no GPS fix"
    else:
        fixes = f", {tel.position_fixes} position fixes" if tel.position_fixes else ""
        heard = f"connected{fixes}, a position but no home sent"
    return f"no home position (HOME_POSITION) within {timeout_s:g} s ({heard})"


@dataclass(frozen=True)
class PlacementReport:
    refused: tuple[str, ...]  # one line per UAV too far from the base
    spread_m: float  # highest minus lowest home altitude
    spread_problem: str | None  # the line to report when the spread is over the limit


def frame_for_homes(homes: list[Home], base_xy_m: tuple[float, float]) -> LocalFrame:
    """The mission frame that puts the base station at the centroid of the homes (`origin: auto`);
    its altitude is the homes' mean, so heights in the frame are near heights above ground."""
    lat = sum(h.lat_deg for h in homes) / len(homes)
    lon = sum(h.lon_deg for h in homes) / len(homes)
    alt = sum(h.alt_amsl_m for h in homes) / len(homes)
    at_base = LocalFrame(lat, lon, alt)
    o_lat, o_lon, _ = at_base.to_global(-base_xy_m[0], -base_xy_m[1], 0.0)
    return LocalFrame(o_lat, o_lon, alt)


def check_placement(homes: list[Home], frame: LocalFrame, base_xy_m: tuple[float, float], *,
                    launch_radius_m: float, home_spread_m: float) -> PlacementReport:
    refused = []
    for h in homes:
        x, y, _ = frame.to_local(h.lat_deg, h.lon_deg, frame.alt_amsl_m)
        dx, dy = x - base_xy_m[0], y - base_xy_m[1]
        d = math.hypot(dx, dy)
        if d > launch_radius_m:
            bearing = math.degrees(math.atan2(dx, dy)) % 360.0  # from the base, clockwise from north
            refused.append(f"{h.uav}: its home ({h.lat_deg:.6f}, {h.lon_deg:.6f}) is {_distance(d)} from the "
                           f"base station, bearing {bearing:.0f} deg (flight.launch_radius_m is {launch_radius_m} m: "
                           "move the vehicle, fix the mission's origin/base, or use origin: auto)")
    alts = [h.alt_amsl_m for h in homes]
    spread = max(alts) - min(alts) if alts else 0.0
    problem = None
    if spread > home_spread_m:
        low = min(homes, key=lambda h: h.alt_amsl_m)
        high = max(homes, key=lambda h: h.alt_amsl_m)
        problem = (f"home altitudes differ by {spread:.1f} m ({low.uav} {low.alt_amsl_m:.1f} m, {high.uav} "
                   f"{high.alt_amsl_m:.1f} m AMSL; flight.home_spread_m is {home_spread_m} m): each UAV flies "
                   "its layer above its own home, so layers are that much apart from each other's ground")
    return PlacementReport(tuple(refused), spread, problem)


def _distance(d_m: float) -> str:
    return f"{d_m / 1000:.1f} km" if d_m >= 10_000 else f"{d_m:.0f} m"
