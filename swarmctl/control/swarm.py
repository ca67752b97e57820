"""Swarm: the asyncio controller that flies the planner's rounds over real links.

    async with Swarm.from_mission("missions/demo.yaml") as swarm:
        summary = await swarm.run()

Concurrency: one task group per swarm (opened by `async with`), in which run the links'
telemetry streams, one supervisor per UAV and the position sampler. The round loop runs in
the caller's task (`run()`). Supervisors never touch the planner: they post requests
(missing, leave, rejoin) to a bounded queue that the round loop applies at safe points, so
the planner has exactly one writer. Operator calls post to the same queue. Every network
await is bounded by a timeout.

One round: apply requests -> read positions, map them to nodes -> plan -> send every goto at
once -> wait until each assigned UAV is within `arrive_tolerance_m` or `round_timeout_s`
passes -> count only the nodes reached -> log and checkpoint. A UAV that is lost, refuses
its goto or makes no progress interrupts the wait; the round is committed with what was
reached and the next plan (without that UAV) goes out at once.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, AsyncIterator, Callable

from ..core.plan_events import MasterChange, TargetDiscovery
from ..core.roles import UavState
from ..core.rounds import RoundPlan, RoundPlanner
from ..mission import Mission
from ..records import flight_summary_record, header_record, round_record, visit_stats
from ..runlog import RunLog
from ..world import World, build_world, load_world
from . import events as ev
from .checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from .clock import Clock, ScaledClock
from .geofence import Geofence
from .link import LinkError, UavLink
from .mavsdk_link import MavsdkHub
from .uav import REJOIN_COOLDOWN_S, UavRuntime, link_verdict

__all__ = ["Swarm", "RunSummary", "UavStatus"]

_log = logging.getLogger(__name__)
POLL_WALL_S = 0.1
SUPERVISE_WALL_S = 0.2
REQUEST_QUEUE_SIZE = 256
GOTO_ATTEMPTS = 3  # also for the commands that send a UAV home
NO_UAV_GIVE_UP_S = 120.0  # mission seconds with nobody to fly before the run ends (reason no_uav)
NO_PROGRESS_S = 5.0  # mission seconds without moving 0.5 m towards an unreached node
FRESH_FIX_WALL_S = 1.0  # a position older than this (wall) is not evidence of anything


@dataclass(frozen=True)
class RunSummary:
    reason: str  # covered, round_limit, time_limit, no_uav (nobody left to fly), aborted
    rounds: int
    covered: bool
    max_visits: int
    avg_visits: float
    t_s: float
    landed: tuple[str, ...]
    not_landed: tuple[str, ...]  # reachable but not confirmed on the ground in time
    lost: tuple[str, ...]  # airborne when last heard, no link at the end


@dataclass(frozen=True)
class UavStatus:
    uav: str
    role: str  # master, relay, spare, holder, idle, busy, missing, left
    link: str  # ok or the reason it is not
    battery_percent: float | None
    target_node: int | None
    distance_m: float | None


class Swarm:
    def __init__(
        self,
        mission: Mission,
        *,
        clock: Clock | None = None,
        hub_factory: Callable[[Mission, Clock], Any] | None = None,
        log_path: Path | None = None,
        checkpoint_path: Path | None = None,
        resume: bool = False,
        max_rounds: int | None = None,
        max_time_s: float | None = None,
        policy: str | None = None,
    ):
        self.mission = mission
        self.clock: Clock = clock or ScaledClock(1.0)
        self.world: World = build_world(mission, policy=policy, timed_targets=True)
        self.graph = self.world.graph
        self.frame = self.world.frame
        self.geofence = Geofence.for_mission(mission)
        self.planner = RoundPlanner(self.graph, mission.uav_ids, self.world.planner)
        self.max_rounds = max_rounds if max_rounds is not None else mission.planner.max_rounds
        self.max_time_s = max_time_s
        self._hub_factory = hub_factory or (lambda m, c: MavsdkHub(m, c))
        self._log_path, self._ckpt_path, self._resume = log_path, checkpoint_path, resume
        f = mission.flight
        self.uavs = {
            u.id: UavRuntime(u.id, u.sysid, i, f.altitude_m + i * f.layer_spacing_m)
            for i, u in enumerate(mission.uavs)
        }
        self._requests: asyncio.Queue[tuple[str, str, str]] = asyncio.Queue(REQUEST_QUEUE_SIZE)
        self._subscribers: list[asyncio.Queue[ev.SwarmEvent | None]] = []
        self._dropped: dict[int, int] = {}
        self._paused = asyncio.Event()
        self._paused.set()  # set = running
        self._abort = asyncio.Event()
        self._finishing = False  # run() is bringing everyone home: supervisors stand down
        self._summarised = False
        self._tg: asyncio.TaskGroup | None = None
        self._background: list[asyncio.Task[Any]] = []
        self._hub: Any = None
        self._log: RunLog | None = None
        self._t0_s = 0.0
        self._plan: RoundPlan | None = None
        self._pending_rtl: list[str] = []
        self.missing_at_start: list[str] = []

    # --- construction and lifecycle ----------------------------------------------------------
    @classmethod
    def from_mission(cls, mission: str | Path | Mission, **options: Any) -> Swarm:
        m = mission if isinstance(mission, Mission) else load_world(mission).mission
        return cls(m, **options)

    def now_s(self) -> float:
        """Mission seconds since the run started (continues across --resume)."""
        return self._t0_s + self.clock.now_s()

    async def __aenter__(self) -> Swarm:
        self._tg = asyncio.TaskGroup()
        await self._tg.__aenter__()
        try:
            self._load_state()  # a bad checkpoint fails before any vehicle is touched
            self._hub = self._hub_factory(self.mission, self.clock)
            await self._hub.__aenter__()
            links, missing = await self._hub.connect()
            self.missing_at_start = missing
            self._open_log()
            for uid, link in links.items():
                self._attach(uid, link)
            for uid in missing:
                self.planner.apply_event(uid, "missing", reason="never appeared")
                self._log_event("uav_state", uav=uid, old="active", new="missing", reason="never appeared")
            for rt in self.uavs.values():
                self._spawn(lambda rt=rt: self._supervise(rt), f"supervise-{rt.uav}")
            self._spawn(self._sample, "sampler")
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
        if self._log is not None:
            self._log.close()
        for q in self._subscribers:
            self._put(q, None)

    def _spawn(self, factory: Callable[[], Any], name: str) -> None:
        assert self._tg is not None
        self._background.append(self._tg.create_task(self._guarded(factory, name), name=name))

    async def _guarded(self, factory: Callable[[], Any], name: str) -> None:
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
                self._log_event("task_failed", task=name, error=f"{type(exc).__name__}: {exc}")
                await asyncio.sleep(1.0)

    def _attach(self, uid: str, link: UavLink) -> None:
        self.uavs[uid].link = link
        for i, factory in enumerate(getattr(link, "streams", lambda: [])()):
            self._spawn(factory, f"stream-{uid}-{i}")

    def _load_state(self) -> None:
        if self._resume:
            if self._ckpt_path is None:
                raise ValueError("--resume needs --checkpoint FILE")
            state = load_checkpoint(self._ckpt_path, self.mission.name)
            try:
                self.planner.restore(state["planner"])
                self._t0_s = float(state["t_s"])
                for uid, until in state.get("tasks", {}).items():
                    self.uavs[uid].task_until_s = until
                for uid in state.get("released", []):
                    self.uavs[uid].released = True
            except (KeyError, ValueError, TypeError) as exc:
                raise CheckpointError(f"{self._ckpt_path}: does not fit mission {self.mission.name!r} "
                                      f"as it is now ({exc}); start without --resume") from None

    def _open_log(self) -> None:
        cfg = self.world.planner
        if self._log_path is not None:
            self._log = RunLog(self._log_path, append=self._resume)
            if self._resume:
                self._log.write({"type": "resume", "round": self.planner.round, "t_s": round(self.now_s(), 3)})
            else:
                self._log.write(header_record(
                    self.graph, policy=cfg.policy, solver=cfg.solver, beta=cfg.beta, normalise=cfg.normalise,
                    window=cfg.window_rounds, uavs=list(self.mission.uav_ids), mission=self.mission.name,
                    seed=cfg.seed, min_visits=cfg.min_visits, lower_bound=self.world.lower_bound, mode="flight",
                    speed_factor=self.clock.speed_factor, origin=self.mission.origin.model_dump(),
                    geofence=[self.geofence.min_x_m, self.geofence.min_y_m, self.geofence.max_x_m,
                              self.geofence.max_y_m, self.geofence.min_alt_m, self.geofence.max_alt_m],
                ))

    # --- events out ----------------------------------------------------------------------------
    async def events(self) -> AsyncIterator[ev.SwarmEvent]:
        """Typed events from now on, until the swarm closes."""
        q: asyncio.Queue[ev.SwarmEvent | None] = asyncio.Queue(ev.EVENT_QUEUE_SIZE)
        self._subscribers.append(q)
        try:
            while True:
                item = await q.get()
                dropped = self._dropped.pop(id(q), 0)
                if dropped:
                    yield ev.EventsDropped(self.now_s(), dropped)
                if item is None:
                    return
                yield item
        finally:
            self._subscribers.remove(q)

    def _put(self, q: asyncio.Queue[Any], item: Any) -> None:
        if q.full():
            q.get_nowait()  # the oldest goes: a slow reader must not stall the flight
            self._dropped[id(q)] = self._dropped.get(id(q), 0) + 1
        q.put_nowait(item)

    def _emit(self, event: ev.SwarmEvent) -> None:
        for q in self._subscribers:
            self._put(q, event)

    def _log_event(self, kind: str, **fields: Any) -> None:
        if self._log is not None and not self._summarised:
            self._log.write({"type": "event", "t_s": round(self.now_s(), 3), "kind": kind, **fields})

    # --- operator calls --------------------------------------------------------------------------
    def _request(self, uid: str, kind: str, reason: str) -> None:
        if uid not in self.uavs:
            raise KeyError(f"unknown UAV {uid!r} (one of {list(self.uavs)})")
        self._requests.put_nowait((uid, kind, reason))

    def set_target(self, x_m: float, y_m: float) -> int:
        """The master's next node: the node nearest (x_m, y_m). Returns that node."""
        node = self.graph.nearest_node(x_m, y_m)
        self.planner.set_master_target(node)
        return node

    def mark_busy(self, uid: str) -> None:
        self._request(uid, "busy", "operator")

    def mark_free(self, uid: str) -> None:
        self._request(uid, "free", "operator")

    def release(self, uid: str) -> None:
        """Take a UAV out: the chain is rebuilt without it, then it returns to launch."""
        self.uavs[uid].released = True
        self._request(uid, "leave", "operator")

    def add(self, uid: str) -> None:
        """Bring a released (or landed) UAV back: it takes off again if needed and rejoins."""
        self.uavs[uid].released = False

    def pause(self) -> None:
        self._paused.clear()

    def resume(self) -> None:
        self._paused.set()

    def abort(self) -> None:
        """Stop covering: every UAV returns and lands; run() then returns with reason 'aborted'."""
        self._abort.set()
        self._paused.set()

    # --- status --------------------------------------------------------------------------------
    def status(self) -> list[UavStatus]:
        out = []
        plan = self._plan
        for uid, rt in self.uavs.items():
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
                elif state is UavState.BUSY:
                    role = "busy"
                else:
                    role = "idle"
            tel = rt.link.telemetry() if rt.link else None
            verdict = "no link" if tel is None else (link_verdict(tel, self.clock.now_s(), self.clock.speed_factor) or "ok")
            dist = None
            here = self._local(uid)
            if here is not None and node is not None:
                dist = math.hypot(here[0] - self.graph.xy_m[node][0], here[1] - self.graph.xy_m[node][1])
            out.append(UavStatus(uid, role, verdict, tel.battery_percent if tel else None, node, dist))
        return out

    # --- the run ---------------------------------------------------------------------------------
    async def run(self) -> RunSummary:
        reason = "aborted"
        try:
            await self._preflight()
            reason = await self._rounds()
        finally:
            self._finishing = True
            landed, not_landed, lost = await self._return_all()
            summary = self._summary(reason, landed, not_landed, lost)
            self._emit(ev.MissionEnded(self.now_s(), reason, self.planner.round))
            if self._log is not None:
                self._log.write(flight_summary_record(summary, lower_bound=self.world.lower_bound,
                                                      counts=self.planner.counts.total))
            self._summarised = True  # the summary is the log's last line: nothing follows it
        return summary

    def _summary(self, reason: str, landed: list[str], not_landed: list[str], lost: list[str]) -> RunSummary:
        max_visits, avg_visits = visit_stats(self.planner.counts.total, self.planner.counts.targets())
        return RunSummary(reason, self.planner.round, self.planner.covered(), max_visits, avg_visits,
                          self.now_s(), tuple(landed), tuple(not_landed), tuple(lost))

    def _flying_links(self) -> dict[str, UavLink]:
        return {u: rt.link for u, rt in self.uavs.items()
                if rt.link is not None and self.planner.states[u] in (UavState.ACTIVE, UavState.BUSY)}

    async def _bounded(self, uid: str, name: str, coro: Any) -> str | None:
        """Await a link command; None on success, else the failure reason (logged)."""
        try:
            await coro
            return None
        except LinkError as exc:
            self._log_event("command_failed", uav=uid, command=name, reason=exc.reason)
            return exc.reason

    async def _retrying(self, uid: str, name: str, call: Callable[[], Any]) -> str | None:
        """A command worth riding out a link flap for: retried while it gets no answer."""
        err = None
        for _ in range(GOTO_ATTEMPTS):
            err = await self._bounded(uid, name, call())
            if err != "timeout":
                return err
        return err

    def _standing_down(self) -> bool:
        return self._finishing or self._abort.is_set()

    async def _take_off(self, uid: str) -> str | None:
        """Arm and climb to the UAV's own layer; None when it is up there."""
        rt = self.uavs[uid]
        link = rt.link
        assert link is not None
        f = self.mission.flight
        for name, call in (("set_takeoff_altitude", lambda: link.set_takeoff_altitude(rt.layer_alt_m)),
                           ("set_rtl_altitude", lambda: link.set_rtl_altitude(rt.layer_alt_m)),
                           ("arm", link.arm), ("takeoff", link.takeoff)):
            if name == "arm" and link.telemetry().armed:
                continue
            if self._standing_down() and name in ("arm", "takeoff"):
                return "the run is ending"
            err = await self._bounded(uid, name, call())
            if err is not None:
                return f"{name}: {err}"
        deadline = self.clock.now_s() + max(60.0, 3 * rt.layer_alt_m)
        while self.clock.now_s() < deadline:
            tel = link.telemetry()
            if tel.in_air and tel.rel_alt_m is not None and tel.rel_alt_m >= rt.layer_alt_m - f.arrive_tolerance_m:
                err = await self._bounded(uid, "set_speed", link.set_speed(f.speed_m_s))
                return None if err in (None, "unsupported") else f"set_speed: {err}"
            await asyncio.sleep(POLL_WALL_S)
        return "takeoff: did not reach its altitude"

    async def _preflight(self) -> None:
        f = self.mission.flight
        links = self._flying_links()
        deadline = self.clock.now_s() + f.connect_timeout_s * self.clock.speed_factor
        while not all(l.telemetry().health_ok for l in links.values()) and self.clock.now_s() < deadline:
            await asyncio.sleep(POLL_WALL_S)
        for uid, link in links.items():
            if not link.telemetry().health_ok:
                self._fail(uid, "not healthy / not armable")
        links = self._flying_links()
        uids = list(links)
        grounded = [u for u in uids if not links[u].telemetry().in_air]
        errors = await asyncio.gather(*(self._take_off(u) for u in grounded))
        for uid, err in zip(grounded, errors):
            if err is not None:
                self._fail(uid, err)
        for uid in uids:  # those already up (a resumed run) just get their speed
            if uid in self._flying_links() and links[uid].telemetry().in_air:
                await self._bounded(uid, "set_speed", links[uid].set_speed(f.speed_m_s))
        self._log_event("preflight_done", flying=list(self._flying_links()))

    def _fail(self, uid: str, reason: str) -> None:
        old = self.planner.states[uid].value
        if self.planner.apply_event(uid, "missing", reason=reason):
            rt = self.uavs[uid]
            rt.last_reason = reason
            rt.task_until_s = None  # a task ends when its UAV leaves BUSY, however it leaves
            if reason not in ("link_lost", "telemetry_stale", "no_position"):
                rt.rejoin_after_s = self.now_s() + REJOIN_COOLDOWN_S
            self._log_event("uav_state", uav=uid, old=old, new="missing", reason=reason)
            self._emit(ev.UavStateChanged(self.now_s(), uid, old, "missing", reason))

    def _apply(self, uid: str, kind: str, reason: str) -> None:
        old = self.planner.states[uid].value
        rt = self.uavs[uid]
        rt.requested = None
        if kind == "missing":
            self._fail(uid, reason)
            return
        if kind == "rejoin" and rt.released:
            self._log_event("rejoin_refused", uav=uid, reason="released by the operator")
            return
        if not self.planner.apply_event(uid, kind, reason=reason):
            if kind == "free":
                rt.task_until_s = None
            return
        new = self.planner.states[uid].value
        if kind == "leave":
            self._pending_rtl.append(uid)
        if old == UavState.BUSY.value:
            rt.task_until_s = None
        self._log_event("uav_state", uav=uid, old=old, new=new, reason=reason)
        self._emit(ev.UavStateChanged(self.now_s(), uid, old, new, reason))

    def _drain_requests(self) -> None:
        while not self._requests.empty():
            self._apply(*self._requests.get_nowait())
        now = self.now_s()
        for uid, rt in self.uavs.items():
            if rt.task_until_s is not None and now >= rt.task_until_s:
                self._apply(uid, "free", "target task done")

    def _uav_nodes(self) -> dict[str, int]:
        out = {}
        for uid in self._flying_links():
            here = self._local(uid)
            if here is not None:
                out[uid] = self.graph.nearest_node(here[0], here[1])
        return out

    def _local(self, uid: str) -> tuple[float, float, float] | None:
        """The UAV's last known position in the mission frame (east, north, up), if any."""
        link = self.uavs[uid].link
        tel = link.telemetry() if link else None
        if tel is None or tel.lat_deg is None or tel.lon_deg is None or tel.alt_amsl_m is None:
            return None
        return self.frame.to_local(tel.lat_deg, tel.lon_deg, tel.alt_amsl_m)

    async def _goto(self, uid: str, node: int) -> str | None:
        link = self.uavs[uid].link
        assert link is not None
        x, y = (float(v) for v in self.graph.xy_m[node])
        alt = self.uavs[uid].layer_alt_m
        lat, lon, alt_amsl = self.frame.to_global(x, y, alt)
        why = self.geofence.violation(x, y, alt)
        if why is None and not all(math.isfinite(v) for v in (lat, lon, alt_amsl)):
            why = "non-finite global coordinate"
        if why is not None:
            self._log_event("command_refused", uav=uid, command="goto", node=node, reason=why)
            return f"refused: {why}"
        if self._log is not None:
            self._log.write({"type": "command", "t_s": round(self.now_s(), 3), "uav": uid, "command": "goto",
                             "node": node, "x_m": round(x, 3), "y_m": round(y, 3), "alt_m": alt,
                             "lat_deg": lat, "lon_deg": lon, "alt_amsl_m": round(alt_amsl, 3)})
        # no answer at all: a link flap shorter than MAVSDK's 3 s swallows every retry of one
        # attempt (4 sends in 2 s), so further attempts ride it out; a refusal is final
        return await self._retrying(uid, "goto", lambda: link.goto(lat, lon, alt_amsl, 0.0))

    def _arrived(self, uid: str, node: int) -> tuple[bool, float]:
        here = self._local(uid)
        if here is None:
            return False, math.inf
        x, y, up = here
        tx, ty = self.graph.xy_m[node]
        d = math.hypot(x - tx, y - ty)
        dz = abs(up - self.uavs[uid].layer_alt_m)
        tol = self.mission.flight.arrive_tolerance_m
        return (d <= tol and dz <= tol + 0.5), math.hypot(d, dz)

    def _position_record(self, uid: str) -> list[float] | None:
        here = self._local(uid)
        return None if here is None else [round(v, 3) for v in here]

    async def _rounds(self) -> str:
        idle_since: float | None = None
        while True:
            if self._abort.is_set():
                return "aborted"
            if not self._paused.is_set():
                self._log_event("paused")
                while not self._paused.is_set():
                    # a pause stops covering, not safety: leaves (battery) still go home
                    self._drain_requests()
                    await self._send_leavers_home()
                    await asyncio.sleep(POLL_WALL_S)
                if self._abort.is_set():
                    return "aborted"
                self._log_event("resumed")
            self._drain_requests()
            if self.planner.covered():
                self._emit(ev.CoverageReached(self.now_s(), self.planner.round))
                return "covered"
            if self.planner.round >= self.max_rounds:
                return "round_limit"
            if self.max_time_s is not None and self.now_s() >= self.max_time_s:
                return "time_limit"
            plan = self.planner.plan(self._uav_nodes())
            self._plan = plan
            for e in plan.events:
                if isinstance(e, MasterChange):
                    self._emit(ev.MasterChanged(self.now_s(), e.from_uav, e.to_uav, e.reason))
            self._emit(ev.RoundPlanned(self.now_s(), plan.round, plan.master, plan.chain, dict(plan.assignment)))
            t_sent = self.now_s()
            movers = {u: n for u, n in plan.assignment.items() if self.uavs[u].link is not None}
            if not movers:
                # nobody can fly: no round is spent; wait a while for someone to come back
                self._log_event("no_uav_available", round=plan.round, events=[e.record() for e in plan.events])
                await self._send_leavers_home()
                idle_since = self.now_s() if idle_since is None else idle_since
                if self.now_s() - idle_since >= NO_UAV_GIVE_UP_S:
                    return "no_uav"
                await self.clock.sleep(1.0)
                continue
            idle_since = None
            arrived_t, interrupted = await self._fly_round(movers)
            reached = {u: movers[u] for u in arrived_t}
            positions = {u: self._position_record(u) for u in reached}
            before = dict(self.planner.states)
            outcome = self.planner.commit(plan, reached)
            for u, state in self.planner.states.items():  # commit's own moves (target tasks, timers)
                if state is not before[u]:
                    self._log_event("uav_state", uav=u, old=before[u].value, new=state.value, reason="round")
                    self._emit(ev.UavStateChanged(self.now_s(), u, before[u].value, state.value, "round"))
            self._write_round(plan, outcome, t_sent, max(arrived_t.values()) if arrived_t else None,
                              positions, interrupted)
            self._emit(ev.RoundCompleted(self.now_s(), plan.round, outcome.visits, tuple(reached), interrupted))
            for e in outcome.events:
                if isinstance(e, TargetDiscovery):
                    self._emit(ev.TargetFound(self.now_s(), e["node"], e["uav"]))
                    task_s = e.task_s
                    if e["uav"] is not None and self.planner.states[e["uav"]] is UavState.BUSY:
                        self.uavs[e["uav"]].task_until_s = self.now_s() + task_s
                        self._log_event("target_task", uav=e["uav"], node=e["node"], task_s=task_s)
            await self._send_leavers_home()
            self._checkpoint()

    async def _fly_round(self, movers: dict[str, int]) -> tuple[dict[str, float], bool]:
        """Send every goto at once and watch arrivals while they are still being answered, so
        one UAV's retries do not hold up the others. Returns ({uav: arrival t_s}, interrupted);
        a refused goto, a lost UAV or one that makes no progress interrupts the round."""
        pending = set(movers)
        sent: set[str] = set()
        out: set[str] = set()

        async def send(u: str, n: int) -> None:
            try:
                err = await self._goto(u, n)
            finally:
                pending.discard(u)
            if err is None:
                sent.add(u)
            else:
                out.add(u)
                self._fail(u, f"goto failed: {err}")

        async with asyncio.TaskGroup() as tg:
            sends = [tg.create_task(send(u, n)) for u, n in movers.items()]
            arrived = await self._await_arrival(movers, pending, sent, out)
            if self._abort.is_set():
                for t in sends:
                    t.cancel()
        return arrived, bool(out)

    async def _await_arrival(self, waiting: dict[str, int], pending: set[str], sent: set[str],
                             out: set[str]) -> dict[str, float]:
        """Watch until every UAV has arrived or is out, or the round times out, and no goto is
        still being retried (those are bounded): a UAV is judged all the while, so one UAV's
        retries never hide another's trouble. A UAV taken out ends the wait early."""
        f = self.mission.flight
        start = self.clock.now_s()
        deadline = start + f.round_timeout_s
        for u in waiting:
            self.uavs[u].still_xy, self.uavs[u].still_since_s = None, start
        arrived: dict[str, float] = {}
        while True:
            now = self.clock.now_s()
            for u, n in waiting.items():
                if u in arrived or u in out:
                    continue
                ok, _ = self._arrived(u, n)
                if ok:
                    arrived[u] = self.now_s()
                elif u not in sent:
                    self.uavs[u].still_since_s = now  # no accepted goto yet: not judged
                elif self._stuck(u, now):
                    out.add(u)
                    self._fail(u, "no progress")
                elif self.uavs[u].requested == "missing":
                    out.add(u)
            if self._abort.is_set():
                return arrived
            if not pending and (out or len(arrived) == len(waiting) or now >= deadline):
                return arrived
            await asyncio.sleep(POLL_WALL_S)

    def _stuck(self, uid: str, now_s: float) -> bool:
        """True when a UAV with fresh position fixes has not moved 0.5 m for NO_PROGRESS_S.
        Only fresh fixes count: a UAV we cannot hear is the link verdict's business, and
        must not look frozen because its last position stays the same."""
        rt = self.uavs[uid]
        tel = rt.link.telemetry() if rt.link else None
        here = self._local(uid)
        if here is None or tel is None or tel.position_t_s is None or \
                (now_s - tel.position_t_s) / self.clock.speed_factor > FRESH_FIX_WALL_S:
            rt.still_xy, rt.still_since_s = None, now_s
            return False
        x, y, _ = here
        if rt.still_xy is None or math.hypot(x - rt.still_xy[0], y - rt.still_xy[1]) >= 0.5:
            rt.still_xy, rt.still_since_s = (x, y), now_s
            return False
        return now_s - rt.still_since_s > max(NO_PROGRESS_S, self.mission.flight.round_timeout_s / 3)

    def _write_round(self, plan: RoundPlan, outcome: Any, t_sent: float, arrived_t: float | None,
                     positions: dict[str, Any], interrupted: bool) -> None:
        if self._log is None:
            return
        rec = round_record(plan, outcome.visits, list(plan.events) + list(outcome.events))
        rec.update({"t_s": round(t_sent, 3), "arrived_t_s": None if arrived_t is None else round(arrived_t, 3),
                    "positions": positions, "interrupted": interrupted})
        self._log.write(rec)

    async def _send_leavers_home(self) -> None:
        leavers, self._pending_rtl = self._pending_rtl, []
        for uid in leavers:
            link = self.uavs[uid].link
            if link is not None:
                await self._retrying(uid, "return_to_launch", link.return_to_launch)
                self._log_event("returning", uav=uid)

    def _checkpoint(self) -> None:
        if self._ckpt_path is None:
            return
        save_checkpoint(self._ckpt_path, {
            "mission": self.mission.name,
            "t_s": self.now_s(),
            "planner": self.planner.snapshot(),
            "tasks": {u: rt.task_until_s for u, rt in self.uavs.items() if rt.task_until_s is not None},
            "released": [u for u, rt in self.uavs.items() if rt.released],
        })

    async def _return_all(self) -> tuple[list[str], list[str], list[str]]:
        """End of the run: every UAV we can still reach returns (or lands) on its own layer.
        Returns (landed, not_landed, lost): lost ones had no usable link to command.

        The command is sent again to any UAV that is in the air (or armed) and not returning
        or landing, until the deadline: a goto still in MAVSDK's pipeline may overtake it, a
        flap may swallow it, and a UAV may come back into reach while the others land."""
        f = self.mission.flight
        cmd = "return_to_launch" if f.end_action == "rtl" else "land"
        homing_modes = ("return_to_launch", "land")
        xy = self.graph.xy_m
        longest_m = float(max(math.hypot(*(xy[n] - xy[self.graph.base])) for n in range(self.graph.n_nodes)))
        deadline = self.clock.now_s() + 60.0 + 2 * longest_m / f.speed_m_s
        commanded: dict[str, float] = {}  # uav -> when last commanded (mission s)
        flew: set[str] = set()
        logged = False
        while True:
            now = self.clock.now_s()
            reachable = {u: rt.link for u, rt in self.uavs.items() if rt.link is not None
                         and link_verdict(rt.link.telemetry(), now, self.clock.speed_factor) is None}
            due = []
            for u, link in reachable.items():
                tel = link.telemetry()
                if tel.in_air or tel.armed:
                    flew.add(u)
                    if tel.in_air and tel.flight_mode not in homing_modes and \
                            now - commanded.get(u, -math.inf) >= 2.0 * self.clock.speed_factor:
                        due.append(u)
            if due:
                await asyncio.gather(*(self._retrying(u, cmd, getattr(reachable[u], cmd)) for u in due))
                for u in due:
                    commanded[u] = self.clock.now_s()
            if not logged:
                self._log_event("returning_all", uavs=sorted(flew), command=cmd)
                logged = True
            airborne = [u for u in flew if u in reachable and
                        (reachable[u].telemetry().in_air or reachable[u].telemetry().armed)]
            if not airborne or self.clock.now_s() >= deadline:
                break
            await asyncio.sleep(POLL_WALL_S)
        lost = [u for u, rt in self.uavs.items() if rt.link is not None and u not in reachable
                and (rt.link.telemetry().in_air or rt.link.telemetry().armed)]
        # on the ground at the end, whenever they landed (a leaver may have been home for long)
        landed = [u for u in self.uavs if u in reachable and not reachable[u].telemetry().in_air]
        not_landed = [u for u in self.uavs if u in reachable and u not in landed]
        self._log_event("home", landed=landed, not_landed=not_landed, lost=lost)
        return landed, not_landed, lost

    # --- background tasks -------------------------------------------------------------------
    def _post(self, rt: UavRuntime, kind: str, reason: str) -> None:
        """Hand a request to the round loop; `requested` marks it in flight until applied."""
        try:
            self._requests.put_nowait((rt.uav, kind, reason))
        except asyncio.QueueFull:
            return  # the round loop is behind; this UAV is looked at again in 0.2 s
        rt.requested = kind

    async def _supervise(self, rt: UavRuntime) -> None:
        f = self.mission.flight
        while not self._finishing:
            await asyncio.sleep(SUPERVISE_WALL_S)
            if rt.link is None:
                found = await self._hub.find(rt.uav) if hasattr(self._hub, "find") else None
                if found is not None:
                    self._attach(rt.uav, found)
                    self._log_event("uav_appeared", uav=rt.uav)
                continue
            tel = rt.link.telemetry()
            verdict = link_verdict(tel, self.clock.now_s(), self.clock.speed_factor)
            state = self.planner.states[rt.uav]
            if rt.requested is not None:
                continue
            if state in (UavState.ACTIVE, UavState.BUSY):
                if verdict is not None:
                    self._post(rt, "missing", verdict)
                elif tel.battery_percent is not None and tel.battery_percent < f.battery_leave_percent:
                    self._post(rt, "leave", f"battery {tel.battery_percent:.0f}%")
            elif verdict is None and not rt.released and not self._standing_down():
                await self._bring_back(rt)

    async def _bring_back(self, rt: UavRuntime) -> None:
        """A missing or returned UAV with a good link: check it and put it back in the pool."""
        f = self.mission.flight
        link = rt.link
        assert link is not None
        tel = link.telemetry()
        if self.now_s() < rt.rejoin_after_s:
            return
        battery = tel.battery_percent
        if tel.in_air:
            if tel.flight_mode in ("return_to_launch", "land") and self.planner.states[rt.uav] is UavState.LEFT:
                return  # let a planned return finish landing before it flies again
            if battery is not None and battery < f.battery_leave_percent:
                # back in reach but too low to go on: a planned leave sends it home
                if self.planner.states[rt.uav] is UavState.MISSING:
                    self._post(rt, "leave", f"battery {battery:.0f}% after being missing")
                return
            if await self._bounded(rt.uav, "hold", link.hold()) is not None or self._standing_down():
                return
        else:
            if battery is not None and battery < f.battery_rejoin_percent:
                return  # not charged yet
            if tel.landed_state not in ("on_ground", "unknown") or not tel.health_ok:
                return  # still landing, or not armable: wait
            err = await self._take_off(rt.uav)
            if err is not None:
                self._log_event("rejoin_failed", uav=rt.uav, reason=err)
                return
        if self._standing_down() or rt.released:
            return
        self._post(rt, "rejoin", "link back, checked" if tel.in_air else "took off again")

    async def _sample(self) -> None:
        """Positions of every flying UAV at 2 Hz of mission time (at least every 0.5 s)."""
        while True:
            await asyncio.sleep(min(0.5, 0.5 / self.clock.speed_factor))
            if self._log is None or self._summarised:
                continue
            t = round(self.now_s(), 3)
            for uid, rt in self.uavs.items():
                pos = self._position_record(uid) if rt.link is not None else None
                if pos is not None:
                    self._log.write({"type": "sample", "t_s": t, "uav": uid, "x_m": pos[0], "y_m": pos[1], "alt_m": pos[2]})
