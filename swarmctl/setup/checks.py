"""`swarmctl doctor`'s verdicts (pure): facts in, one line per check out, each with its fix.

The facts come from `probe` (this machine) and `listen` (the vehicles on the mission's ports).
A check is `ok`, `FAIL` (the mission should not fly until it is fixed) or `note` (an optional
part is missing: only the feature that needs it is lost).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..core.geo import LocalFrame
from ..mission import Mission
from .heard import PortHeard, Vehicle

__all__ = ["Check", "vehicle_checks", "layer_check", "port_check", "line", "MIN_PYTHON"]

MIN_PYTHON = (3, 11)


@dataclass(frozen=True)
class Check:
    verdict: str  # "ok" | "FAIL" | "note"
    name: str
    detail: str
    fix: str = ""

    @property
    def failed(self) -> bool:
        return self.verdict == "FAIL"


def line(c: Check) -> str:
    return f"{c.verdict:<4}  {c.name}: {c.detail}" + (f" (fix: {c.fix})" if c.fix else "")


def layer_check(m: Mission) -> Check:
    f = m.flight
    top = f.altitude_m + (len(m.uavs) - 1) * f.layer_spacing_m
    if top <= f.max_altitude_m:
        return Check("ok", "layers", f"{len(m.uavs)} layers from {f.altitude_m:g} to {top:g} m, under "
                     f"max_altitude_m {f.max_altitude_m:g} m")
    return Check("FAIL", "layers", f"the top layer is {top:g} m, above max_altitude_m {f.max_altitude_m:g} m",
                 "lower flight.altitude_m or flight.layer_spacing_m")


def port_check(uav: str, heard: PortHeard, holder: str | None) -> Check:
    name = f"{uav} port"
    if heard.bind_error is None:
        return Check("ok", name, f"UDP {heard.port} is free for swarmctl")
    who = f"held by {holder}" if holder else "held by another program"
    return Check("FAIL", name, f"UDP {heard.port} cannot be bound ({heard.bind_error}): {who}",
                 "stop that program (a ground station or another swarmctl), or give this UAV another port")


def _base_frame(m: Mission, homes: list[tuple[float, float, float]]) -> tuple[LocalFrame, float, float]:
    """The frame and the base's x, y in it: the mission's, or with `origin: auto` the homes' mean."""
    if m.origin.auto and homes:
        mean = tuple(sum(h[i] for h in homes) / len(homes) for i in range(3))
        return LocalFrame(*mean), 0.0, 0.0
    return LocalFrame(m.origin.lat_deg, m.origin.lon_deg, m.origin.alt_amsl_m), m.base.x_m, m.base.y_m


def vehicle_checks(m: Mission, ports: dict[str, PortHeard]) -> list[Check]:
    """Per mission UAV: it answers on its port with its sysid, is healthy, has GPS, stands near
    the base and has battery. `ports` maps a UAV id to what its port heard."""
    out: list[Check] = []
    homes = [v.launch_deg_m for h in ports.values() for v in h.vehicles.values() if v.launch_deg_m]
    frame, bx, by = _base_frame(m, homes)
    for u in m.uavs:
        heard = ports.get(u.id)
        if heard is None or heard.bind_error is not None:
            continue  # not a UDP port we could listen on: its port check says why
        name = f"{u.id} (UDP {heard.port})"
        if not heard.vehicles:
            out.append(Check("FAIL", name, "no autopilot heartbeat heard",
                             f"start the vehicle, or make it send to UDP {heard.port} (PX4 SITL: instance i sends "
                             "to 14540+i)"))
            continue
        if u.sysid not in heard.vehicles:
            others = ", ".join(map(str, sorted(heard.vehicles)))
            out.append(Check("FAIL", name, f"sysid {others} answers, the mission says {u.sysid}",
                             f"set MAV_SYS_ID {u.sysid} on that vehicle, or sysid: {others} for {u.id} in the mission"))
            continue
        if len(heard.vehicles) > 1:
            out.append(Check("FAIL", name, f"{len(heard.vehicles)} vehicles send to this port "
                             f"(sysids {', '.join(map(str, sorted(heard.vehicles)))})",
                             "give each vehicle its own port"))
            continue
        out.extend(_one_vehicle(name, heard.vehicles[u.sysid], m, frame, bx, by))
    return out


def _one_vehicle(name: str, v: Vehicle, m: Mission, frame: LocalFrame, bx: float, by: float) -> list[Check]:
    f = m.flight
    out = [Check("ok", name, f"sysid {v.sysid} answers")]
    if v.sensors_ok is None:
        out.append(Check("FAIL", f"{name} health", "no SYS_STATUS heard", "check the vehicle's telemetry link"))
    elif not v.sensors_ok or v.prearm_ok is False:
        what = "a sensor reports unhealthy" if not v.sensors_ok else "its pre-arm checks fail"
        out.append(Check("FAIL", f"{name} health", what, "read the vehicle's pre-flight messages in QGroundControl"))
    else:
        out.append(Check("ok", f"{name} health", "sensors healthy, pre-arm checks pass"))
    if v.has_gps:
        out.append(Check("ok", f"{name} GPS", f"fix type {v.gps_fix}"))
    else:
        fix = "no GPS_RAW_INT heard" if v.gps_fix is None else f"fix type {v.gps_fix} (3D needs 3)"
        out.append(Check("FAIL", f"{name} GPS", fix, "wait for a 3D fix, in the open"))
    where = v.launch_deg_m
    if where is None:
        out.append(Check("FAIL", f"{name} place", "no home or position heard", "wait for the vehicle's GPS home"))
    else:
        x, y, _ = frame.to_local(*where)
        d = math.hypot(x - bx, y - by)
        bearing = round(math.degrees(math.atan2(x - bx, y - by))) % 360
        if d <= f.launch_radius_m:
            out.append(Check("ok", f"{name} place", f"stands {d:.1f} m from the base (launch_radius_m "
                             f"{f.launch_radius_m:g})"))
        else:
            out.append(Check("FAIL", f"{name} place", f"stands {_dist(d)} from the base, bearing {bearing} deg "
                             f"(launch_radius_m {f.launch_radius_m:g})",
                             "bring it to the base, or move the mission's origin / base to where the vehicles stand "
                             "(`origin: auto`, or `swarmctl init --discover`)"))
    if v.battery_percent is None:
        out.append(Check("FAIL", f"{name} battery", "no battery level heard", "check the battery monitor (BAT1_*)"))
    elif v.battery_percent <= f.battery_leave_percent:
        out.append(Check("FAIL", f"{name} battery", f"{v.battery_percent:.0f} %, at or under battery_leave_percent "
                         f"{f.battery_leave_percent:g} %: it would be sent home at once", "charge or swap it"))
    else:
        out.append(Check("ok", f"{name} battery", f"{v.battery_percent:.0f} %"))
    return out


def _dist(d_m: float) -> str:
    return f"{d_m / 1000:.1f} km" if d_m >= 1000 else f"{d_m:.0f} m"
