"""In-memory vehicles for tests: `FakeLink` implements `UavLink`, `FakeHub` implements `Hub`.

A fake vehicle is a point that flies at its speed on the clock it is given (mission seconds), so
the whole controller runs against it under a `ManualClock` with no socket and no real sleep.
Its motion is computed when someone looks (`telemetry()`) or commands, from the time elapsed.
It follows PX4's shape of things closely enough for the controller's decisions: take-off to the
take-off altitude then hold, goto then hold, RTL climbs to the return altitude, flies home,
lands and disarms, land descends and disarms. Faults are switched on and off by the test:
a cut link (commands time out after MAVSDK's 2 s, telemetry stops), a refused or unanswered
command, a frozen vehicle, lost GPS, no home yet, a battery level, an unhealthy vehicle.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Coroutine
from dataclasses import dataclass, field, replace
from typing import Any, Literal

from ..core.geo import LocalFrame
from ..mission import Mission
from .clock import Clock
from .link import LinkError, SetupError, Telemetry, UavLink

__all__ = ["FakeLink", "FakeHub", "CLIMB_M_S", "MAVSDK_TIMEOUT_WALL_S"]

CLIMB_M_S = 2.5
MAVSDK_TIMEOUT_WALL_S = 2.0  # what MAVSDK takes to give up on an unanswered command
Mode = Literal["hold", "takeoff", "goto", "return_to_launch", "land"]


@dataclass
class _Body:
    x_m: float
    y_m: float
    h_m: float  # height above home
    home_xy: tuple[float, float]
    armed: bool = False
    mode: Mode = "hold"
    target: tuple[float, float, float] | None = None
    speed_m_s: float = 5.0
    takeoff_alt_m: float = 2.5
    rtl_alt_m: float = 30.0
    t_s: float = 0.0


@dataclass
class FakeLink:
    uav: str
    sysid: int
    clock: Clock
    frame: LocalFrame
    home_xy_m: tuple[float, float]
    home_alt_amsl_m: float | None = None  # ground height at home; default: the frame's origin
    battery_percent: float | None = 100.0
    health_ok: bool = True
    frozen: bool = False
    gps_ok: bool = True
    home_known: bool = True  # False: no GPS fix since it was switched on, so no home (as PX4)
    refuse: dict[str, Literal["denied", "no_ack"]] = field(default_factory=dict)
    commands: list[tuple[float, str]] = field(default_factory=list)  # (mission s, name) accepted
    params: dict[str, float] = field(default_factory=dict)
    fences: list[list[tuple[float, float]]] = field(default_factory=list)
    exclusions: list[list[tuple[float, float]]] = field(default_factory=list)
    _body: _Body = field(init=False)
    _connected: bool = field(init=False, default=True)
    _connected_t_s: float = field(init=False, default=0.0)
    _last: Telemetry = field(init=False)

    def __post_init__(self) -> None:
        now = self.clock.now_s()
        self._body = _Body(self.home_xy_m[0], self.home_xy_m[1], 0.0, self.home_xy_m, t_s=now)
        self._connected_t_s = now
        if self.home_alt_amsl_m is None:
            self.home_alt_amsl_m = self.frame.alt_amsl_m
        self._last = self._snapshot(now)

    # --- the test's handles --------------------------------------------------------------------
    def cut_link(self) -> None:
        self._advance()
        self._last = self._snapshot(self.clock.now_s())
        self._connected, self._connected_t_s = False, self.clock.now_s()

    def restore_link(self) -> None:
        self._connected, self._connected_t_s = True, self.clock.now_s()

    @property
    def connected(self) -> bool:
        return self._connected

    def truth(self) -> _Body:
        """The vehicle's real state, whatever its link says."""
        self._advance()
        return self._body

    # --- UavLink ---------------------------------------------------------------------------------
    def telemetry(self) -> Telemetry:
        now = self.clock.now_s()
        if not self._connected:
            return replace(self._last, connected=False, connected_t_s=self._connected_t_s)
        self._advance()
        snap = self._snapshot(now)
        if not self.gps_ok:
            snap = replace(snap, lat_deg=self._last.lat_deg, lon_deg=self._last.lon_deg,
                            alt_amsl_m=self._last.alt_amsl_m, rel_alt_m=self._last.rel_alt_m,
                            position_t_s=self._last.position_t_s)
        if not self.home_known:
            snap = replace(snap, home_lat_deg=None, home_lon_deg=None, home_alt_amsl_m=None)
        self._last = snap
        return snap

    def streams(self) -> list[Callable[[], Coroutine[Any, Any, None]]]:
        return []

    async def set_takeoff_altitude(self, rel_alt_m: float) -> None:
        await self._command("set_takeoff_altitude")
        self._body.takeoff_alt_m = float(rel_alt_m)

    async def set_rtl_altitude(self, rel_alt_m: float) -> None:
        await self._command("set_rtl_altitude")
        self._body.rtl_alt_m = float(rel_alt_m)

    async def set_speed(self, speed_m_s: float) -> None:
        await self._command("set_speed")
        if not speed_m_s > 0:
            raise LinkError(self.uav, "set_speed", "command_denied")
        self._body.speed_m_s = float(speed_m_s)

    async def arm(self) -> None:
        await self._command("arm")
        if not self.health_ok:
            raise LinkError(self.uav, "arm", "command_denied")
        self._body.armed = True

    async def takeoff(self) -> None:
        await self._command("takeoff")
        if not self._body.armed:
            raise LinkError(self.uav, "takeoff", "command_denied")
        self._body.mode = "takeoff"

    async def goto(self, lat_deg: float, lon_deg: float, alt_amsl_m: float, yaw_deg: float) -> None:
        await self._command("goto")
        b = self._body
        if not (b.armed and b.h_m > 0.1):
            raise LinkError(self.uav, "goto", "command_denied")
        assert self.home_alt_amsl_m is not None
        x, y, _ = self.frame.to_local(lat_deg, lon_deg, alt_amsl_m)
        b.mode, b.target = "goto", (x, y, alt_amsl_m - self.home_alt_amsl_m)

    async def hold(self) -> None:
        await self._command("hold")
        self._body.mode, self._body.target = "hold", None

    async def return_to_launch(self) -> None:
        await self._command("return_to_launch")
        if not self._body.armed:
            raise LinkError(self.uav, "return_to_launch", "command_denied")
        self._body.mode = "return_to_launch"

    async def land(self) -> None:
        await self._command("land")
        if not self._body.armed:
            raise LinkError(self.uav, "land", "command_denied")
        self._body.mode = "land"

    async def set_param(self, name: str, value: int | float) -> None:
        await self._command(f"set {name}")
        self.params[name] = float(value)

    async def get_param(self, name: str, integer: bool) -> float:
        await self._command(f"get {name}")
        if name not in self.params:
            raise LinkError(self.uav, f"get {name}", "wrong_type")
        return self.params[name]

    async def upload_fence(self, polygon: tuple[tuple[float, float], ...],
                           exclusions: tuple[tuple[tuple[float, float], ...], ...] = ()) -> None:
        await self._command("upload_fence")
        self.fences = [list(polygon)]
        self.exclusions = [list(e) for e in exclusions]

    async def download_fence(self) -> tuple[list[list[tuple[float, float]]], list[list[tuple[float, float]]]]:
        await self._command("download_fence")
        return [list(p) for p in self.fences], [list(e) for e in self.exclusions]

    async def _command(self, name: str) -> None:
        self._advance()
        refusal = self.refuse.get(name)
        if not self._connected or refusal == "no_ack":
            await self.clock.sleep_wall(MAVSDK_TIMEOUT_WALL_S)
            raise LinkError(self.uav, name, "timeout", f"no answer in {MAVSDK_TIMEOUT_WALL_S} s")
        if refusal == "denied":
            raise LinkError(self.uav, name, "command_denied")
        self._advance()
        self.commands.append((self.clock.now_s(), name))

    # --- physics ---------------------------------------------------------------------------------
    def _snapshot(self, now_s: float) -> Telemetry:
        b = self._body
        assert self.home_alt_amsl_m is not None
        lat, lon, alt = self.frame.to_global(b.x_m, b.y_m, self.home_alt_amsl_m + b.h_m - self.frame.alt_amsl_m)
        in_air = b.h_m > 0.05 or b.mode == "takeoff"
        landed = "in_air" if in_air and b.mode not in ("takeoff", "land") else (
            "taking_off" if b.mode == "takeoff" and b.armed else "landing" if in_air else "on_ground")
        home_lat, home_lon, _ = self.frame.to_global(b.home_xy[0], b.home_xy[1], 0.0)
        return Telemetry(connected=True, lat_deg=lat, lon_deg=lon, alt_amsl_m=alt, rel_alt_m=b.h_m,
                         home_lat_deg=home_lat, home_lon_deg=home_lon, home_alt_amsl_m=self.home_alt_amsl_m,
                         position_t_s=now_s, armed=b.armed, in_air=in_air, landed_state=landed,
                         flight_mode="hold" if b.mode == "goto" else b.mode,
                         battery_percent=self.battery_percent, health_ok=self.health_ok,
                         connected_t_s=self._connected_t_s)

    def _advance(self) -> None:
        b = self._body
        now = self.clock.now_s()
        dt, b.t_s = now - b.t_s, now
        if self.frozen or dt <= 0:
            return
        while dt > 1e-9:
            dt = self._step(dt)

    def _step(self, dt: float) -> float:
        """Fly for up to `dt` mission seconds in the current mode; returns the time left over
        when a leg ended early (the next mode takes it)."""
        b = self._body
        if b.mode == "takeoff":
            return self._climb_to(b.takeoff_alt_m, dt, then="hold")
        if b.mode == "goto" and b.target is not None:
            tx, ty, th = b.target
            t_needed = max(math.hypot(tx - b.x_m, ty - b.y_m) / b.speed_m_s, abs(th - b.h_m) / CLIMB_M_S)
            if t_needed <= dt:
                b.x_m, b.y_m, b.h_m, b.mode = tx, ty, th, "hold"
                return 0.0
            f = dt / t_needed
            b.x_m += (tx - b.x_m) * f
            b.y_m += (ty - b.y_m) * f
            b.h_m += (th - b.h_m) * f
            return 0.0
        if b.mode == "return_to_launch":
            if b.h_m < b.rtl_alt_m - 1e-6 and math.hypot(b.home_xy[0] - b.x_m, b.home_xy[1] - b.y_m) > 0.01:
                return self._climb_to(b.rtl_alt_m, dt, then="return_to_launch")
            d = math.hypot(b.home_xy[0] - b.x_m, b.home_xy[1] - b.y_m)
            if d > 0.01:
                t_needed = d / b.speed_m_s
                f = min(1.0, dt / t_needed)
                b.x_m += (b.home_xy[0] - b.x_m) * f
                b.y_m += (b.home_xy[1] - b.y_m) * f
                return max(0.0, dt - t_needed)
            b.mode = "land"
            return dt
        if b.mode == "land":
            left = self._climb_to(0.0, dt, then="land")
            if b.h_m <= 0.0:
                b.h_m, b.armed, b.mode = 0.0, False, "hold"
                return 0.0
            return left
        return 0.0

    def _climb_to(self, h_m: float, dt: float, then: Mode) -> float:
        b = self._body
        t_needed = abs(h_m - b.h_m) / CLIMB_M_S
        if t_needed <= dt:
            b.h_m, b.mode = h_m, then
            return dt - t_needed
        b.h_m += math.copysign(CLIMB_M_S * dt, h_m - b.h_m)
        return 0.0


class FakeHub:
    """One FakeLink per mission UAV, standing 1 m apart around the base. `absent` UAVs never
    connect; `late` ones appear (to `find`) from the given mission second on."""

    def __init__(self, mission: Mission, clock: Clock, *, absent: tuple[str, ...] = (),
                 late: dict[str, float] | None = None, setup_problems: list[str] | None = None):
        from .sitl import stand_offsets_m

        o = mission.origin
        frame = LocalFrame(o.lat_deg, o.lon_deg, o.alt_amsl_m)
        self.mission, self.clock = mission, clock
        self.links: dict[str, FakeLink] = {}
        spacing_m = max(1.0, mission.flight.min_separation_m)
        for u, (dx, dy) in zip(mission.uavs, stand_offsets_m(len(mission.uavs), spacing_m), strict=True):
            self.links[u.id] = FakeLink(u.id, u.sysid, clock, frame, (mission.base.x_m + dx, mission.base.y_m + dy))
        self.absent, self.late = set(absent), dict(late or {})
        self.setup_problems = setup_problems or []
        self.entered = self.exited = False

    def __call__(self, mission: Mission, clock: Clock) -> FakeHub:
        """A FakeHub is its own hub factory: `Swarm(mission, hub_factory=hub)`."""
        return self

    async def __aenter__(self) -> FakeHub:
        self.entered = True
        return self

    async def __aexit__(self, *exc: object) -> None:
        self.exited = True

    async def connect(self) -> tuple[dict[str, UavLink], list[str]]:
        if self.setup_problems:
            raise SetupError(self.setup_problems)
        links: dict[str, UavLink] = {u: link for u, link in self.links.items()
                                     if u not in self.absent and u not in self.late}
        return links, [u for u in self.links if u not in links]

    def set_alert_handler(self, handler: Callable[[str, str, dict[str, Any]], None]) -> None:
        self.alert = handler  # fakes raise no alerts of their own; a test may call it

    async def find(self, uav: str) -> UavLink | None:
        t = self.late.get(uav)
        if t is not None and self.clock.now_s() >= t:
            del self.late[uav]
            return self.links[uav]
        return None
