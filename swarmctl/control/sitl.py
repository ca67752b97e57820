"""The bundled sitl_stub, started for a mission: one vehicle per mission UAV, at the base.

Vehicles stand on a 1 m grid centred on the base station (never two on one spot), with the
mission's sysids, sending to the ports of the mission's `udpin` URLs. The mission's `sitl`
section gives the speed factor, GPS noise and the fault schedule. By default every datagram
crosses the stub's radio medium: the mission's comm.range_m in 3-D between the radios, the base
station's radio comm.base_antenna_m above the base, the mission's boxes in the way, the vehicles
relaying for each other; so a chain that does not hold in the air loses its far vehicles.
"""

from __future__ import annotations

import math
from collections.abc import Collection

from sitl_stub import Fleet, RadioSettings, VehicleSpec
from sitl_stub.radio import Box as RadioBox

from ..core.geo import LocalFrame
from ..mission import Mission, read_signing_key
from ..world import mission_boxes, uav_endurance_s
from .mavlink.census import udp_listen_address

__all__ = ["fleet_for_mission", "radio_for_mission", "stand_offsets_m"]


def stand_offsets_m(count: int, spacing_m: float = 1.0) -> list[tuple[float, float]]:
    """`count` distinct ground spots on a square grid centred on (0, 0)."""
    side = max(1, math.ceil(math.sqrt(count)))
    half = (side - 1) / 2
    spots = [((c - half) * spacing_m, (r - half) * spacing_m) for r in range(side) for c in range(side)]
    spots.sort(key=lambda p: (math.hypot(*p), p))
    return spots[:count]


def radio_for_mission(mission: Mission) -> RadioSettings:
    """The stub's radio medium as the mission describes the radios (polygon obstacles are not
    modelled by the stub: only boxes, fixed and random, are in the way)."""
    o, c = mission.origin, mission.comm
    frame = LocalFrame(o.lat_deg, o.lon_deg, o.alt_amsl_m)
    base_lat, base_lon, _ = frame.to_global(mission.base.x_m, mission.base.y_m, 0.0)
    boxes = tuple(RadioBox(b.x_m, b.y_m, b.x_max_m, b.y_max_m, b.top_m) for b in mission_boxes(mission))
    return RadioSettings(c.range_m, (base_lat, base_lon), c.base_antenna_m, boxes=boxes,
                         frame_origin=(o.lat_deg, o.lon_deg))


def fleet_for_mission(mission: Mission, *, speed_factor: float | None = None,
                      battery_endurance_s: float = 1200.0, home_alt_amsl_m: float | None = None,
                      radio: bool = True, only: Collection[str] | None = None) -> Fleet:
    """`home_alt_amsl_m`: the ground's altitude where the vehicles stand (default: the mission
    origin's), e.g. PX4 SITL's 488 m under a mission whose origin says 0. `radio` False: every
    datagram arrives, whatever the distance (`--no-radio`). `only`: the UAVs this fleet serves
    (default all), each on the spot it has in the whole mission's, so that several stub
    processes can share one mission's fleet."""
    o = mission.origin
    frame = LocalFrame(o.lat_deg, o.lon_deg, o.alt_amsl_m)
    specs = []
    # never closer than the mission's separation, and 1 m at least (the stub's spots are points)
    spacing_m = max(1.0, mission.flight.min_separation_m)
    endurance_s = uav_endurance_s(mission)
    modelled = any(e is not None for e in endurance_s.values())
    for u, (dx, dy) in zip(mission.uavs, stand_offsets_m(len(mission.uavs), spacing_m), strict=True):
        if only is not None and u.id not in only:
            continue
        addr = udp_listen_address(u.url)
        if addr is None:
            raise ValueError(f"{u.id}: the bundled stub serves udpin:// URLs only, not {u.url}")
        lat, lon, alt = frame.to_global(mission.base.x_m + dx, mission.base.y_m + dy, 0.0)
        if home_alt_amsl_m is not None:
            alt = home_alt_amsl_m
        key = read_signing_key(mission.safety.signing_key_file) if mission.safety.signing_key_file else None
        # a mission that models batteries (fleet.endurance_s, uavs[].endurance_s) gets them, and the
        # base's swap or charger (fleet.swap_s / charge_s); else the stub's own battery, no service
        endurance = endurance_s[u.id]
        charge_s = mission.fleet.charge_s if modelled else None
        swap_s = mission.fleet.swap_s if modelled and charge_s is None else None
        specs.append(VehicleSpec(u.sysid, addr[1], lat, lon, alt, uav=u.id,
                                 battery_endurance_s=battery_endurance_s if endurance is None else endurance,
                                 battery_swap_s=swap_s, battery_charge_s=charge_s, signing_key=key))
    faults = [f.model_dump() for f in mission.sitl.faults]
    return Fleet(specs, speed_factor=speed_factor or mission.sitl.speed_factor, faults=faults,
                 gps_noise_m=mission.sitl.gps_noise_m, radio=radio_for_mission(mission) if radio else None)
