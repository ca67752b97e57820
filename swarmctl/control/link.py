"""What the controller needs from one UAV, in our own types: the round logic never sees MAVSDK.

`UavLink` is a Protocol so tests of pure logic can hand in something small; the implementation
that flies (in production and in the end-to-end tests) is `mavsdk_link.MavsdkUavLink`.
Every command either returns once the vehicle accepted it or raises `LinkError`; the caller
bounds it with a timeout. Telemetry is a snapshot of the latest values, read without awaiting (its type is the
decisions' own, `decide.observations`: they read it, the links fill it).
"""

from __future__ import annotations

from collections.abc import Callable, Coroutine
from typing import Any, Protocol

from ..errors import ExitCode, SwarmctlError
from .decide.observations import Telemetry

__all__ = ["Telemetry", "UavLink", "LinkError", "Hub", "SetupError"]


class SetupError(SwarmctlError):
    """The vehicles are not what the mission says; `problems` has one line per UAV or port."""

    exit_code = ExitCode.SETUP

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__("\n".join(problems))


class LinkError(SwarmctlError):
    """A command the vehicle refused, or that got no answer. `reason` is a short word."""

    def __init__(self, uav: str, command: str, reason: str, detail: str = ""):
        self.uav, self.command, self.reason, self.detail = uav, command, reason, detail
        super().__init__(f"{uav}: {command} failed: {reason}" + (f" ({detail})" if detail else ""))


class UavLink(Protocol):
    uav: str
    sysid: int

    def telemetry(self) -> Telemetry: ...

    def streams(self) -> list[Callable[[], Coroutine[Any, Any, None]]]:
        """Coroutine factories that keep telemetry() fresh; the swarm's task group runs them
        (and calls a factory again should its stream fail). A fake returns none."""
        ...

    async def set_takeoff_altitude(self, rel_alt_m: float) -> None: ...

    async def set_rtl_altitude(self, rel_alt_m: float) -> None: ...

    async def set_speed(self, speed_m_s: float) -> None: ...

    async def arm(self) -> None: ...

    async def takeoff(self) -> None: ...

    async def goto(self, lat_deg: float, lon_deg: float, alt_amsl_m: float, yaw_deg: float) -> None: ...

    async def hold(self) -> None: ...

    async def return_to_launch(self) -> None: ...

    async def land(self) -> None: ...

    async def set_param(self, name: str, value: int | float) -> None:
        """A PX4 parameter; an int is sent as INT32, a float as REAL32."""
        ...

    async def get_param(self, name: str, integer: bool) -> float: ...

    async def upload_fence(self, polygon: tuple[tuple[float, float], ...],
                           exclusions: tuple[tuple[tuple[float, float], ...], ...] = ()) -> None:
        """Replace the vehicle's geofence with one inclusion polygon and these exclusion
        polygons, of (lat_deg, lon_deg)."""
        ...

    async def download_fence(self) -> tuple[list[list[tuple[float, float]]], list[list[tuple[float, float]]]]:
        """The vehicle's (inclusion, exclusion) polygons as it reports them."""
        ...


class Hub(Protocol):
    """Where links come from: MAVSDK in production (`mavsdk_link.MavsdkHub`), fakes in tests.
    Entered once per swarm; `connect()` raises SetupError when the vehicles contradict the mission."""

    async def __aenter__(self) -> Hub: ...

    async def __aexit__(self, *exc: object) -> None: ...

    async def connect(self) -> tuple[dict[str, UavLink], list[str]]:
        """(links by UAV id, UAVs that never appeared)."""
        ...

    async def find(self, uav: str) -> UavLink | None:
        """A UAV missing at start that has appeared since, else None."""
        ...

    def set_alert_handler(self, handler: Callable[[str, str, dict[str, Any]], None]) -> None:
        """Where the hub reports link trouble that is no UAV's state: handler(uav, kind, fields)."""
        ...
