"""Swarm: the lifecycle and operator API of a flying swarm.

    async with Swarm.from_mission("missions/demo.yaml") as swarm:
        summary = await swarm.run()

Concurrency: one task group per swarm (opened by `async with`), in which run the links'
telemetry streams, one supervisor per UAV and the position sampler. The round loop runs in the
caller's task (`run()`). Supervisors and operator calls never touch the planner: they post
requests to a bounded queue that the round loop applies at safe points, so the planner has
exactly one writer. Every network await is bounded by a timeout.

Where things are decided: `decide/` (pure: verdicts, the runtime table, requests, supervision,
the round watch, homing). Where they are carried out: `preflight`, `round_exec`, `supervisor`,
`ending` (asyncio), talking to vehicles only through `UavLink` (`mavsdk_link` in production).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
from collections.abc import AsyncIterator, Callable, Coroutine
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path
from typing import Any

from ..core.roles import UavState
from ..core.rounds import RoundPlanner
from ..core.vocab import EndReason, RequestKind
from ..mission import Mission
from ..runlog.records import (
    area_record,
    counts_record,
    flight_summary_record,
    header_record,
    patrol_record,
    visit_stats,
)
from ..world import World, build_world, load_world
from . import events as ev
from .bus import EventBus
from .checkpoint import load_checkpoint
from .clock import Clock, ScaledClock
from .context import FlightContext
from .cycle_jobs import ThreadJobs
from .decide.requests import Request, TargetRequest
from .decide.table import UavRow, UavTable
from .ending import return_all
from .geofence import Geofence
from .link import Hub, UavLink
from .preflight import place, preflight
from .recorder import Recorder, has_header
from .round_exec import fly_home, run_rounds
from .supervisor import sample_positions, supervise_uav

__all__ = ["Swarm", "RunSummary", "UavStatus"]

_log = logging.getLogger(__name__)
RESTART_WALL_S = 1.0


@dataclass(frozen=True)
class RunSummary:
    reason: EndReason  # no_uav: nobody left to fly
    rounds: int
    covered: bool
    max_visits: int
    avg_visits: float
    t_s: float
    landed: tuple[str, ...]
    not_landed: tuple[str, ...]  # reachable but not confirmed on the ground in time
    lost: tuple[str, ...]  # airborne when last heard, no link at the end
    records_lost: tuple[str, ...] = ()  # "log" / "checkpoint": could not be written to the end
    patrol: bool = False  # coverage.mode: patrol (no coverage goal; judged by idleness)


@dataclass(frozen=True)
class UavStatus:
    uav: str
    role: str  # master, relay, spare, holder, idle, busy, missing, left
    link: str  # ok or the reason it is not
    battery_percent: float | None
    target_node: int | None
    distance_m: float | None


def flight_world(world: World, policy: str | None = None) -> World:
    """The world as a flight plans it: a target's task is timed on the mission clock (the planner
    holds the finder until the controller frees it) rather than counted in rounds; the map is
    the one already built."""
    targets = tuple(replace(t, task_rounds=None) for t in world.planner.targets)
    cfg = replace(world.planner, targets=targets, policy=policy or world.planner.policy)
    return replace(world, planner=cfg)


def _mavsdk_hub(mission: Mission, clock: Clock) -> Hub:
    from .mavlink.mavsdk_link import MavsdkHub  # MAVSDK loads only when a real swarm flies

    return MavsdkHub(mission, clock)


class Swarm:
    def __init__(
        self,
        mission: Mission | World,
        *,
        clock: Clock | None = None,
        hub_factory: Callable[[Mission, Clock], Hub] | None = None,
        log_path: Path | None = None,
        checkpoint_path: Path | None = None,
        resume: bool = False,
        max_rounds: int | None = None,
        max_time_s: float | None = None,
        policy: str | None = None,
        plan_in_thread: bool | None = None,
        record_tap: Callable[[dict[str, Any]], None] | None = None,
    ):
        world = mission if isinstance(mission, World) else build_world(mission)
        m = world.mission
        self.mission = m
        self.clock: Clock = clock or ScaledClock(1.0)
        self.world: World = flight_world(world, policy)
        self.graph = self.world.graph
        self.max_rounds = max_rounds if max_rounds is not None else m.planner.max_rounds
        self.max_time_s = max_time_s if max_time_s is not None else m.coverage.duration_s
        self._hub_factory = hub_factory or _mavsdk_hub
        self._resume = resume
        f = m.flight
        table = UavTable([UavRow(u.id, u.sysid, i, f.altitude_m + i * f.layer_spacing_m)
                          for i, u in enumerate(m.uavs)])
        self._cycle_jobs = ThreadJobs()
        self._fc = FlightContext(
            m, self.world, self.clock,
            # reach-ahead's cycles are made beside the round loop while the rounds are flown
            RoundPlanner(self.graph, m.uav_ids, self.world.planner, jobs=self._cycle_jobs), table,
            Geofence.for_mission(m), Recorder(log_path, checkpoint_path, self._records_lost, record_tap),
            EventBus(lambda: self.now_s()),
        )
        # real links: planning beside the loop (FlightContext.think); a fake hub: inline
        self._fc.think_in_thread = hub_factory is None if plan_in_thread is None else plan_in_thread
        self._tg: asyncio.TaskGroup | None = None
        self._background: list[asyncio.Task[None]] = []
        self._hub: Hub | None = None
        self._home_spread: str | None = None  # reported in the log once it is open
        self.missing_at_start: list[str] = []

    # --- construction and lifecycle ----------------------------------------------------------
    @classmethod
    def from_mission(cls, mission: str | Path | Mission | World, **options: Any) -> Swarm:
        m = mission if isinstance(mission, (Mission, World)) else load_world(mission)
        return cls(m, **options)

    @property
    def planner(self) -> RoundPlanner:
        return self._fc.planner

    @property
    def table(self) -> UavTable:
        return self._fc.table

    def now_s(self) -> float:
        """Mission seconds since the run started (continues across --resume)."""
        return self._fc.now_s()

    async def __aenter__(self) -> Swarm:
        self._tg = asyncio.TaskGroup()
        await self._tg.__aenter__()
        try:
            self._fc.recorder.check_paths()  # bad output paths and a bad checkpoint fail before
            self._load_state()  # any vehicle is touched
            hub = self._hub = self._hub_factory(self.mission, self.clock)
            hub.set_alert_handler(lambda uav, kind, fields: self._fc.log_event(kind, uav=uav, **fields))
            await hub.__aenter__()
            links, missing = await hub.connect()
            self.missing_at_start = missing
            for uid, link in links.items():
                self._attach(uid, link)
            placed = await place(self._fc)  # the vehicles must stand where the mission is
            self._home_spread = placed.spread_problem
            self.world = self._fc.world
            self._open_log()
            self._fc.log_event("homes", homes={u: [t.home_lat_deg, t.home_lon_deg, t.home_alt_amsl_m]
                                                for u in self._fc.links if (t := self._fc.telemetry(u))},
                               spread_problem=self._home_spread)
            for uid in missing:
                self._fc.take_out(uid, "never appeared")
            for uid, why in placed.homeless.items():
                self._fc.take_out(uid, why)
            for uid in self.table:
                self._spawn(partial(supervise_uav, self._fc, uid, hub, self._attach), f"supervise-{uid}")
            self._spawn(partial(sample_positions, self._fc), "sampler")
        except BaseException:
            await self._close()
            raise
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self._close()

    async def _close(self) -> None:
        for t in self._background:
            t.cancel()
        if self._tg is not None:
            tg, self._tg = self._tg, None
            with contextlib.suppress(asyncio.CancelledError):
                await tg.__aexit__(None, None, None)
        if self._hub is not None:
            hub, self._hub = self._hub, None
            await hub.__aexit__(None, None, None)
        self._cycle_jobs.close()
        self._fc.recorder.close()
        self._fc.bus.close()

    def _spawn(self, factory: Callable[[], Coroutine[Any, Any, None]], name: str) -> None:
        assert self._tg is not None
        self._background.append(self._tg.create_task(self._guarded(factory, name), name=name))

    async def _guarded(self, factory: Callable[[], Coroutine[Any, Any, None]], name: str) -> None:
        """Run a background coroutine; if it fails, log it and start it again. In a task group
        one failing stream would otherwise cancel every other UAV's telemetry with it."""
        while True:
            try:
                await factory()
                return
            except asyncio.CancelledError:
                raise
            except Exception as exc:  # noqa: BLE001 - logged, then restarted
                _log.exception("background task %s failed; restarting it", name)
                self._fc.log_event("task_failed", task=name, error=f"{type(exc).__name__}: {exc}")
                await self.clock.sleep_wall(RESTART_WALL_S)

    def _records_lost(self, what: str) -> None:
        fc = self._fc
        fc.bus.emit(ev.RecordsLost(self.now_s(), what, fc.recorder.lost[what]))
        if self.mission.flight.on_record_loss == "return" and not fc.finishing:
            self.abort()

    def _attach(self, uid: str, link: UavLink) -> None:
        self._fc.links[uid] = link
        for i, factory in enumerate(link.streams()):
            self._spawn(factory, f"stream-{uid}-{i}")

    def _load_state(self) -> None:
        if not self._resume:
            return
        path = self._fc.recorder.checkpoint_path
        if path is None:
            raise ValueError("--resume needs --checkpoint FILE")
        state = load_checkpoint(path, self.world)  # checked whole: restoring cannot fail
        self.planner.restore(state["planner"])
        self._fc.t0_s = float(state["t_s"])
        for uid, until in state["tasks"].items():
            self.table.start_task(uid, float(until))
        for uid in state["released"]:
            self.table.release(uid)

    def _open_log(self) -> None:
        rec = self._fc.recorder
        continued = self._resume and has_header(rec.log_path)
        rec.open(append=continued)
        if continued:
            rec.write({"type": "resume", "round": self.planner.round, "t_s": round(self.now_s(), 3)})
            return
        resumed: dict[str, Any] = {}
        if self._resume:  # the old log is gone: a new one that says where it starts from
            resumed = {"resumed_from_round": self.planner.round, "t_s": round(self.now_s(), 3),
                       "counts": counts_record(self.planner.counts.total)}
        cfg, gf = self.world.planner, self._fc.geofence
        rec.write(header_record(
            self.graph, policy=cfg.policy, solver=cfg.solver, beta=cfg.beta, normalise=cfg.normalise,
            window=cfg.window_rounds, uavs=list(self.mission.uav_ids), mission=self.mission.name,
            seed=cfg.seed, min_visits=cfg.min_visits, lower_bound=self.world.lower_bound, mode="flight",
            speed_factor=self.clock.speed_factor, origin=self._origin_record(),
            geofence=[gf.min_x_m, gf.min_y_m, gf.max_x_m, gf.max_y_m, gf.min_alt_m, gf.max_alt_m],
            link_model=self.mission.comm.link_model, radio_range_m=self.mission.comm.range_m,
            base_antenna_m=self.mission.comm.base_antenna_m,
            area=area_record(self.mission.area.bounds_m, self.mission.area.polygon),
            targets=sorted({t.node for t in cfg.targets}), **resumed,
        ))

    def _origin_record(self) -> dict[str, Any]:
        f = self._fc.world.frame  # for `origin: auto`, the one the vehicles' homes gave
        return {"lat_deg": f.lat_deg, "lon_deg": f.lon_deg, "alt_amsl_m": f.alt_amsl_m}

    # --- events out ----------------------------------------------------------------------------
    def events(self) -> AsyncIterator[ev.SwarmEvent]:
        """Typed events from now on, until the swarm closes."""
        return self._fc.bus.events()

    # --- operator calls: each is a request the round loop applies in order ------------------------
    def _request(self, uid: str, kind: RequestKind) -> None:
        if uid not in self.table:
            raise KeyError(f"unknown UAV {uid!r} (one of {list(self.table)})")
        self._post(Request(uid, kind, "operator", "operator"))

    def _post(self, req: Request | TargetRequest) -> None:
        if not self._fc.post(req):
            raise RuntimeError("the swarm's request queue is full; try again")

    def set_target(self, x_m: float, y_m: float) -> int:
        """The master's next node: the node nearest (x_m, y_m). Returns that node."""
        node = self.graph.nearest_node(x_m, y_m)
        if node == self.graph.base:
            raise ValueError(f"({x_m}, {y_m}) is nearest the base station's node, which is no coverage node")
        self._post(TargetRequest(node))
        return node

    def mark_busy(self, uid: str) -> None:
        self._request(uid, "busy")

    def mark_free(self, uid: str) -> None:
        self._request(uid, "free")

    def release(self, uid: str) -> None:
        """Take a UAV out: the chain is rebuilt without it, then it returns to launch."""
        self._request(uid, "release")

    def add(self, uid: str) -> None:
        """Bring a released (or landed) UAV back: it takes off again if needed and rejoins."""
        self._request(uid, "add")

    def pause(self) -> None:
        self._fc.running.clear()

    def resume(self) -> None:
        self._fc.running.set()

    def abort(self) -> None:
        """Stop covering: every UAV returns and lands; run() then returns with reason 'aborted'."""
        self._fc.abort.set()
        self._fc.running.set()

    # --- status --------------------------------------------------------------------------------
    def status(self) -> list[UavStatus]:
        out = []
        plan = self._fc.plan
        for uid in self.table:
            state = self.planner.states[uid]
            node = plan.assignment.get(uid) if plan else None
            role = state.value
            if state in (UavState.ACTIVE, UavState.BUSY) and plan is not None:
                if uid == plan.master:
                    role = "master" if state is UavState.ACTIVE else "master(busy)"
                elif node in plan.relays:
                    role = "relay"
                elif node is not None and node != self.graph.base and node in plan.spares:
                    role = "spare"
                else:
                    role = "busy" if state is UavState.BUSY else "idle"
            tel = self._fc.telemetry(uid)
            dist = None
            here = self._fc.local(uid)
            if here is not None and node is not None:
                dist = math.hypot(here[0] - self.graph.xy_m[node][0], here[1] - self.graph.xy_m[node][1])
            out.append(UavStatus(uid, role, self._fc.verdict(uid) or "ok",
                                 tel.battery_percent if tel else None, node, dist))
        return out

    def position(self, uid: str) -> tuple[float, float, float] | None:
        """Where the UAV was last heard: east and north of the origin and height above its home
        (metres), None before its first fix."""
        return self._fc.local(uid)

    @property
    def paused(self) -> bool:
        return not self._fc.running.is_set()

    # --- the run ---------------------------------------------------------------------------------
    async def run(self) -> RunSummary:
        fc = self._fc
        reason: EndReason = "aborted"
        try:
            await preflight(fc)
            reason = await run_rounds(fc, self.max_rounds, self.max_time_s)
        finally:
            try:  # before the supervisors stand down: the move waits for columns as a round's does
                await fly_home(fc)
            except Exception as exc:  # the homing below must run whatever the last move met
                fc.log_event("homecoming_failed", error=repr(exc))
            fc.finishing = True
            report = await return_all(fc)
            summary = self._summary(reason, report.landed, report.not_landed, report.lost)
            fc.bus.emit(ev.MissionEnded(self.now_s(), reason, self.planner.round))
            fc.recorder.summary(flight_summary_record(summary, lower_bound=self.world.lower_bound,
                                                      counts=self.planner.counts.total,
                                                      patrol=patrol_record(self.planner)
                                                      | {"uav_waits": fc.uav_waits,
                                                         "empty_sky_s": round(fc.empty_sky_s, 3)}))
        return summary

    def _summary(self, reason: EndReason, landed: tuple[str, ...], not_landed: tuple[str, ...],
                 lost: tuple[str, ...]) -> RunSummary:
        max_visits, avg_visits = visit_stats(self.planner.counts.total, self.planner.counts.targets())
        return RunSummary(reason, self.planner.round, self.planner.covered(), max_visits, avg_visits,
                          self.now_s(), landed, not_landed, lost, tuple(self._fc.recorder.lost),
                          self.world.planner.mode == "patrol")
