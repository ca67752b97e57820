"""What the controller needs from one UAV, in our own types: the round logic never sees MAVSDK.

`UavLink` is a Protocol so tests of pure logic can hand in something small; the implementation
that flies (in production and in the end-to-end tests) is `mavsdk_link.MavsdkUavLink`.
Every command either returns once the vehicle accepted it or raises `LinkError`; the caller
bounds it with a timeout. Telemetry is a snapshot of the latest values, read without awaiting.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

__all__ = ["Telemetry", "UavLink", "LinkError"]


class LinkError(Exception):
    """A command the vehicle refused, or that got no answer. `reason` is a short word."""

    def __init__(self, uav: str, command: str, reason: str, detail: str = ""):
        self.uav, self.command, self.reason, self.detail = uav, command, reason, detail
        super().__init__(f"{uav}: {command} failed: {reason}" + (f" ({detail})" if detail else ""))


@dataclass(frozen=True)
class Telemetry:
    """The latest known state of a vehicle. `*_t_s` are controller clock times of receipt."""

    connected: bool = False
    lat_deg: float | None = None
    lon_deg: float | None = None
    alt_amsl_m: float | None = None
    rel_alt_m: float | None = None
    position_t_s: float | None = None
    armed: bool = False
    in_air: bool = False
    landed_state: str = "unknown"  # on_ground, taking_off, in_air, landing, unknown
    flight_mode: str = "unknown"  # hold, mission, return_to_launch, land, takeoff, ...
    battery_percent: float | None = None
    health_ok: bool = False
    connected_t_s: float | None = None  # when `connected` last changed


class UavLink(Protocol):
    uav: str
    sysid: int

    def telemetry(self) -> Telemetry: ...

    async def set_takeoff_altitude(self, rel_alt_m: float) -> None: ...

    async def set_rtl_altitude(self, rel_alt_m: float) -> None: ...

    async def set_speed(self, speed_m_s: float) -> None: ...

    async def arm(self) -> None: ...

    async def takeoff(self) -> None: ...

    async def goto(self, lat_deg: float, lon_deg: float, alt_amsl_m: float, yaw_deg: float) -> None: ...

    async def hold(self) -> None: ...

    async def return_to_launch(self) -> None: ...

    async def land(self) -> None: ...
