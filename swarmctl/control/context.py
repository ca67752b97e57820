"""The state one flying swarm shares between the shell's parts, and the few operations on it
that every part needs (where a UAV is, what its link says, applying requests' effects).

`Swarm` owns one `FlightContext`; preflight, the round loop, the supervisors and the homing
code receive it. Only the round loop (and preflight before it) writes the planner and the
runtime table; everyone else posts `Request`s to `requests`.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypeVar

from ..core.link_reach import TURN_MARGIN_M
from ..core.roles import UavState
from ..core.rounds import RoundPlan, RoundPlanner
from ..core.route import Router
from ..mission import Mission
from ..world import World
from . import events as ev
from .bus import EventBus
from .checkpoint import fingerprint
from .clock import Clock
from .decide.requests import (
    Effect,
    Note,
    Request,
    SendHome,
    StateChanged,
    TargetRequest,
    apply_request,
    take_out,
    timer_requests,
)
from .decide.safety import SafetyPlan, no_fly_polygons, safety_plan
from .decide.table import UavTable
from .decide.verdicts import link_verdict
from .geofence import Geofence
from .link import Telemetry, UavLink
from .recorder import Recorder

__all__ = ["FlightContext", "REQUEST_QUEUE_SIZE", "POLL_WALL_S", "height_above_home_m"]


def height_above_home_m(tel: Telemetry) -> float | None:
    """PX4's relative altitude (barometric) when it has one, else AMSL minus home AMSL (GPS)."""
    if tel.rel_alt_m is not None:
        return tel.rel_alt_m
    if tel.alt_amsl_m is not None and tel.home_alt_amsl_m is not None:
        return tel.alt_amsl_m - tel.home_alt_amsl_m
    return None

T = TypeVar("T")
REQUEST_QUEUE_SIZE = 256
POLL_WALL_S = 0.1  # how often the shell's loops look at telemetry again (wall seconds)


@dataclass
class FlightContext:
    mission: Mission
    world: World
    clock: Clock
    planner: RoundPlanner
    table: UavTable
    geofence: Geofence
    recorder: Recorder
    bus: EventBus
    links: dict[str, UavLink] = field(default_factory=dict)
    requests: asyncio.Queue[Request | TargetRequest] = field(default_factory=lambda: asyncio.Queue(REQUEST_QUEUE_SIZE))
    abort: asyncio.Event = field(default_factory=asyncio.Event)
    running: asyncio.Event = field(default_factory=asyncio.Event)  # cleared while paused
    finishing: bool = False  # run() is bringing everyone home: supervisors stand down
    t0_s: float = 0.0  # mission seconds already flown before this process (a resumed run)
    plan: RoundPlan | None = None
    pending_home: list[str] = field(default_factory=list)
    fingerprint: dict[str, str] = field(default_factory=dict)  # of the world; checkpoints carry it
    think_in_thread: bool = False  # see think()
    heading_xy_m: dict[str, tuple[float, float]] = field(default_factory=dict)  # each UAV's last goto
    on_ground_since_s: dict[str, float] = field(default_factory=dict)  # disarmed since (a swap's clock)
    uav_waits: int = 0  # spells with nobody to fly, waited through
    empty_sky_s: float = 0.0  # mission seconds of those spells

    def __post_init__(self) -> None:
        self.running.set()
        self.fingerprint = fingerprint(self.world)
        # every move flies round the boxes too tall for its layer (core.route), as offline
        self.router = Router(self.world.graph, self.mission.flight.obstacle_clearance_m, margin_m=TURN_MARGIN_M)
        # each UAV's position in the map's frame, for the telemetry snapshot it came from: a
        # link hands out the same snapshot until something in it changes, and the round's passes
        # (columns, watch, routes) ask for every mover's place several times a poll
        self._local_of: dict[str, tuple[Telemetry, tuple[float, float, float] | None]] = {}

    def safety_plan(self) -> SafetyPlan:
        m, f, g = self.mission, self.mission.flight, self.world.graph
        s = m.safety
        top_m = max((self.table[u].layer_alt_m for u in self.table), default=f.altitude_m)
        no_fly = no_fly_polygons(g.boxes, g.polygons, top_layer_alt_m=top_m, clearance_m=f.obstacle_clearance_m,
                                 inset_m=f.arrive_tolerance_m)
        return safety_plan(self.world.frame, bounds_m=m.area.bounds_m, base_xy_m=(m.base.x_m, m.base.y_m),
                           margin_m=f.geofence_margin_m, max_altitude_m=f.max_altitude_m,
                           fence=s.fence, fence_action=s.fence_action, link_loss_action=s.link_loss_action,
                           link_loss_timeout_s=s.link_loss_timeout_s, no_fly_m=no_fly)

    async def think(self, fn: Callable[..., T], *args: Any) -> T:
        """Run a pure computation of the round loop (planning). With real links it runs in a
        worker thread, so the loop goes on serving the guards and MAVSDK meanwhile: at 100 UAVs
        a plan and its transition took seconds, and a loop stopped for 3 s loses every link
        (MAVSDK hears no HEARTBEAT). Under a fake hub it runs inline: simulated time must not
        move while it computes. Only the round loop writes the planner, so nobody else changes
        what the thread reads."""
        if self.think_in_thread:
            return await asyncio.to_thread(fn, *args)
        return fn(*args)

    # --- time and observations -------------------------------------------------------------------
    def now_s(self) -> float:
        """Mission seconds since the run started (continues across --resume)."""
        return self.t0_s + self.clock.now_s()

    def telemetry(self, uav: str) -> Telemetry | None:
        link = self.links.get(uav)
        return None if link is None else link.telemetry()

    def verdict(self, uav: str) -> str | None:
        tel = self.telemetry(uav)
        return "no link" if tel is None else link_verdict(tel, self.clock.now_s(), self.clock.speed_factor)

    def local(self, uav: str) -> tuple[float, float, float] | None:
        """The UAV's last known position: east and north of the mission origin, and its height
        above its own home (the one altitude frame of the flight: layers are heights above the
        launch ground), if known."""
        tel = self.telemetry(uav)
        if tel is None:
            return None
        known = self._local_of.get(uav)
        if known is not None and known[0] is tel:
            return known[1]
        here = self._local(tel)
        self._local_of[uav] = (tel, here)
        return here

    def _local(self, tel: Telemetry) -> tuple[float, float, float] | None:
        if tel.lat_deg is None or tel.lon_deg is None:
            return None
        height = height_above_home_m(tel)
        if height is None:
            return None
        alt = tel.alt_amsl_m if tel.alt_amsl_m is not None else self.world.frame.alt_amsl_m
        x, y, _ = self.world.frame.to_local(tel.lat_deg, tel.lon_deg, alt)
        return x, y, height

    def fix_age_wall_s(self, uav: str) -> float | None:
        tel = self.telemetry(uav)
        if tel is None or tel.position_t_s is None:
            return None
        return (self.clock.now_s() - tel.position_t_s) / self.clock.speed_factor

    def position_record(self, uav: str) -> list[float] | None:
        here = self.local(uav)
        return None if here is None else [round(v, 3) for v in here]

    def in_pool(self, uav: str) -> bool:
        return self.planner.states[uav] in (UavState.ACTIVE, UavState.BUSY)

    def flying_links(self) -> dict[str, UavLink]:
        return {u: link for u, link in self.links.items() if self.in_pool(u)}

    def standing_down(self) -> bool:
        return self.finishing or self.abort.is_set()

    # --- writing the planner and the table (the round loop only) ---------------------------------
    def log_event(self, kind: str, **fields: object) -> None:
        self.recorder.event(self.now_s(), kind, **fields)

    def apply(self, effects: list[Effect]) -> None:
        for e in effects:
            if isinstance(e, StateChanged):
                self.log_event("uav_state", uav=e.uav, old=e.old, new=e.new, reason=e.reason)
                self.bus.emit(ev.UavStateChanged(self.now_s(), e.uav, e.old, e.new, e.reason))
            elif isinstance(e, SendHome):
                self.pending_home.append(e.uav)
            elif isinstance(e, Note):
                self.log_event(e.kind, **e.fields)

    def take_out(self, uav: str, reason: str) -> None:
        self.apply(take_out(self.planner, self.table, uav, reason, self.now_s()))

    def drain_requests(self) -> None:
        while not self.requests.empty():
            req = self.requests.get_nowait()
            self.apply(apply_request(self.planner, self.table, req, self.now_s()))
            if isinstance(req, TargetRequest):
                self.bus.emit(ev.RequestApplied(self.now_s(), "target", node=req.node))
            elif req.origin == "operator":
                self.bus.emit(ev.RequestApplied(self.now_s(), req.kind, uav=req.uav))
        for req in timer_requests(self.table, self.now_s()):
            self.apply(apply_request(self.planner, self.table, req, self.now_s()))

    def post(self, req: Request | TargetRequest) -> bool:
        """Hand a request to the round loop; False when the queue is full (try again later)."""
        try:
            self.requests.put_nowait(req)
        except asyncio.QueueFull:
            return False
        return True
