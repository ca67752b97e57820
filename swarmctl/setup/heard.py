"""What one listen on the vehicles' UDP ports heard, and what is wrong with it (pure).

A port is one vehicle's offboard link in PX4's multi-vehicle SITL: instance i sends to UDP
14540+i, and every instance past the tenth to 14549 (PX4-Autopilot
ROMFS/px4fmu_common/init.d-posix/px4-rc.mavlink). So two sysids on one port is a real case,
and MAVSDK would merge or mix them: it is refused, as are two ports with one sysid.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["Vehicle", "PortHeard", "note", "parse_ports", "port_problems", "DEFAULT_PORTS"]

DEFAULT_PORTS = "14540-14549"  # PX4 SITL's offboard (MAVSDK / MAVROS) ports, instances 0-9
_GCS_TYPE = 6  # MAV_TYPE_GCS: another ground station on the port is no vehicle
_AUTOPILOT_COMPONENT = 1  # MAV_COMP_ID_AUTOPILOT1
_GPS_3D_FIX = 3  # GPS_FIX_TYPE_3D_FIX and better
_SENSOR_PREARM = 0x10000000  # MAV_SYS_STATUS_PREARM_CHECK: PX4 sets it healthy when it could arm


@dataclass
class Vehicle:
    """One autopilot heard on a port; None where its message did not come within the listen."""

    sysid: int
    autopilot: int = 0
    home_deg_m: tuple[float, float, float] | None = None  # lat, lon, alt AMSL (HOME_POSITION)
    position_deg_m: tuple[float, float, float] | None = None  # lat, lon, alt AMSL (GLOBAL_POSITION_INT)
    battery_percent: float | None = None  # SYS_STATUS.battery_remaining (-1: unknown)
    gps_fix: int | None = None  # GPS_RAW_INT.fix_type
    sensors_ok: bool | None = None  # every present and enabled sensor healthy (SYS_STATUS)
    prearm_ok: bool | None = None  # PX4's pre-arm checks pass, when it reports them

    @property
    def launch_deg_m(self) -> tuple[float, float, float] | None:
        """Where it stands: its home, else its position."""
        return self.home_deg_m or self.position_deg_m

    @property
    def has_gps(self) -> bool:
        return self.gps_fix is not None and self.gps_fix >= _GPS_3D_FIX

    @property
    def complete(self) -> bool:
        """Everything init and doctor read has come."""
        return (self.home_deg_m is not None and self.battery_percent is not None and self.gps_fix is not None
                and self.sensors_ok is not None)


@dataclass
class PortHeard:
    port: int
    vehicles: dict[int, Vehicle] = field(default_factory=dict)
    bind_error: str | None = None  # the port is taken (by whom: doctor asks the system)


def note(heard: PortHeard, msg: Any) -> None:
    """Fold one decoded MAVLink message (pymavlink's) into what the port heard."""
    kind = msg.get_type()
    sysid = msg.get_srcSystem()
    if msg.get_srcComponent() != _AUTOPILOT_COMPONENT:
        return
    if kind == "HEARTBEAT":
        if msg.type == _GCS_TYPE:
            return
        heard.vehicles.setdefault(sysid, Vehicle(sysid)).autopilot = msg.autopilot
        return
    v = heard.vehicles.get(sysid)
    if v is None:  # only a heartbeat makes a vehicle
        return
    if kind == "HOME_POSITION":
        v.home_deg_m = (msg.latitude / 1e7, msg.longitude / 1e7, msg.altitude / 1e3)
    elif kind == "GLOBAL_POSITION_INT":
        v.position_deg_m = (msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1e3)
    elif kind == "SYS_STATUS":
        v.battery_percent = float(msg.battery_remaining) if msg.battery_remaining >= 0 else v.battery_percent
        enabled = msg.onboard_control_sensors_present & msg.onboard_control_sensors_enabled
        v.sensors_ok = (msg.onboard_control_sensors_health & enabled & ~_SENSOR_PREARM) == enabled & ~_SENSOR_PREARM
        if msg.onboard_control_sensors_present & _SENSOR_PREARM:
            v.prearm_ok = bool(msg.onboard_control_sensors_health & _SENSOR_PREARM)
    elif kind == "GPS_RAW_INT":
        v.gps_fix = int(msg.fix_type)


def parse_ports(text: str) -> list[int]:
    """'14540-14544' -> [14540..14544]; '14540,14545' -> both; ValueError with the fix."""
    ports: list[int] = []
    for part in text.split(","):
        lo, sep, hi = part.strip().partition("-")
        try:
            a = int(lo)
            b = int(hi) if sep else a
        except ValueError:
            raise ValueError(f"{text!r} is not a port list (e.g. 14540-14549 or 14540,14541)") from None
        if not 1 <= a <= b <= 65535:
            raise ValueError(f"{text!r}: ports are 1-65535, low-high (e.g. 14540-14549)")
        ports.extend(range(a, b + 1))
    if len(set(ports)) != len(ports):
        raise ValueError(f"{text!r} names a port twice (each port once)")
    if len(ports) > 250:
        raise ValueError(f"{text!r} names {len(ports)} ports (at most 250, one per UAV)")
    return ports


def port_problems(heard: list[PortHeard]) -> list[str]:
    """One line per reason these vehicles cannot be one mission's: two on a port, one sysid on
    two ports."""
    lines = []
    for h in heard:
        if len(h.vehicles) > 1:
            ids = ", ".join(str(s) for s in sorted(h.vehicles))
            lines.append(f"UDP {h.port}: {len(h.vehicles)} vehicles (sysids {ids}) send to this one port: give each "
                         "vehicle its own port (PX4 SITL sends every instance past the tenth to 14549)")
    where: dict[int, list[int]] = {}
    for h in heard:
        for sysid in h.vehicles:
            where.setdefault(sysid, []).append(h.port)
    for sysid, ports in sorted(where.items()):
        if len(ports) > 1:
            lines.append(f"sysid {sysid} answers on UDP {', '.join(map(str, ports))}: give each vehicle its own "
                         "MAV_SYS_ID (PX4 parameter; PX4 SITL sets instance + 1)")
    return lines
