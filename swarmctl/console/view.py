"""The console's side of a flying swarm: the map, the UAVs and the run as JSON, the operator's
calls as tickets that turn `applied` when the round loop says so (`RequestApplied`), and the
typed events fanned out to every stream subscriber through its own bounded queue.

Nothing here blocks the flight: a call only posts to the swarm's bounded request queue, an event
is appended to bounded queues (a subscriber that falls behind loses its oldest events, counted).
"""

from __future__ import annotations

import asyncio
import dataclasses
import itertools
import logging
from collections import deque
from typing import Any

from shapely.geometry import Point, Polygon

from ..control import events as ev
from ..control.swarm import Swarm
from ..report.html import map_data
from .models import Ticket, UavCall

__all__ = ["ConsoleView", "Refused", "event_json", "MAX_PENDING", "SUBSCRIBER_QUEUE"]

_log = logging.getLogger(__name__)

MAX_PENDING = 32  # queued calls not yet applied; more is a 429 (the swarm's own queue is bounded too)
TICKETS_KEPT = 200
EVENTS_KEPT = 500
SUBSCRIBER_QUEUE = 256  # events per stream client; a client that falls further behind loses the oldest


class Refused(Exception):
    """A call the console refuses: `status` is the HTTP status, the text the reason."""

    def __init__(self, status: int, reason: str) -> None:
        super().__init__(reason)
        self.status = status


def event_json(e: ev.SwarmEvent) -> dict[str, Any]:
    return {"type": type(e).__name__, **dataclasses.asdict(e)}


class Subscriber:
    """One stream client's events; None in the queue: the console is closing."""

    def __init__(self, size: int = SUBSCRIBER_QUEUE) -> None:
        self.queue: asyncio.Queue[dict[str, Any] | None] = asyncio.Queue(size)
        self.dropped = 0

    def offer(self, item: dict[str, Any] | None) -> None:
        if self.queue.full():
            self.queue.get_nowait()
            self.dropped += 1
        self.queue.put_nowait(item)


class ConsoleView:
    def __init__(self, swarm: Swarm) -> None:
        self.swarm = swarm
        self._ids = itertools.count(1)
        self.tickets: deque[Ticket] = deque(maxlen=TICKETS_KEPT)
        self.events: deque[dict[str, Any]] = deque(maxlen=EVENTS_KEPT)
        self.subscribers: set[Subscriber] = set()
        self.plan: dict[str, Any] | None = None
        self.ended: str | None = None

    # --- reading -----------------------------------------------------------------------------
    def map(self) -> dict[str, Any]:
        s = self.swarm
        m = s.mission
        g = s.graph
        data = map_data(g.xy_m, g.base, area=_area(s),
                        boxes=[[b.x_m, b.y_m, b.width_m, b.height_m] for b in g.boxes],
                        polygons=[[list(map(float, v)) for v in p.vertices] for p in g.polygons],
                        targets=sorted({t.node for t in s.world.planner.targets}), spacing_m=g.spacing_m)
        data["visits"] = [int(v) for v in s.planner.counts.total]
        data["bounds_m"] = list(m.area.bounds_m)
        return data

    def uavs(self) -> list[dict[str, Any]]:
        s = self.swarm
        out = []
        for st in s.status():
            row = s.table[st.uav]
            pos = s.position(st.uav)
            out.append({"uav": st.uav, "role": st.role, "state": s.planner.states[st.uav].value,
                        "layer": row.layer, "layer_alt_m": row.layer_alt_m, "link": st.link,
                        "battery_percent": st.battery_percent, "target_node": st.target_node,
                        "released": row.released,
                        "position_m": None if pos is None else [round(v, 2) for v in pos]})
        return out

    def status(self) -> dict[str, Any]:
        s = self.swarm
        return {"mission": s.mission.name, "t_s": round(s.now_s(), 2), "round": s.planner.round,
                "master": s.planner.master, "paused": s.paused, "ended": self.ended, "plan": self.plan,
                "tickets": [t.model_dump() for t in self.tickets]}

    # --- the operator's calls ----------------------------------------------------------------------
    def _ticket(self, call: str, uav: str | None = None, node: int | None = None) -> Ticket:
        if self.ended is not None:
            raise Refused(409, f"the run has ended ({self.ended})")
        if sum(t.state == "queued" for t in self.tickets) >= MAX_PENDING:
            raise Refused(429, f"{MAX_PENDING} calls are already queued; wait for the round loop to apply them")
        t = Ticket(id=next(self._ids), call=call, uav=uav, node=node, queued_t_s=round(self.swarm.now_s(), 3))
        return t

    def _queued(self, t: Ticket) -> Ticket:
        self.tickets.append(t)
        return t

    def target_node(self, node: int) -> Ticket:
        g = self.swarm.graph
        if not 0 <= node < len(g.xy_m):
            raise Refused(422, f"node {node} is not on the map (0-{len(g.xy_m) - 1})")
        if node == g.base:
            raise Refused(422, f"node {node} is the base station's node, which is no coverage node")
        x_m, y_m = (float(v) for v in g.xy_m[node])
        return self._target(x_m, y_m)

    def target_local(self, x_m: float, y_m: float) -> Ticket:
        if not Polygon(_area(self.swarm)).buffer(1e-6).contains(Point(x_m, y_m)):
            raise Refused(422, f"({x_m:g}, {y_m:g}) m is outside the mission's area")
        return self._target(x_m, y_m)

    def target_wgs84(self, lat_deg: float, lon_deg: float) -> Ticket:
        frame = self.swarm.world.frame
        x_m, y_m, _ = frame.to_local(lat_deg, lon_deg, frame.alt_amsl_m)
        return self.target_local(x_m, y_m)

    def _target(self, x_m: float, y_m: float) -> Ticket:
        t = self._ticket("target")
        try:
            node = self.swarm.set_target(x_m, y_m)
        except ValueError as exc:
            raise Refused(422, str(exc)) from None
        except RuntimeError as exc:
            raise Refused(503, str(exc)) from None
        return self._queued(t.model_copy(update={"node": node}))

    def uav_call(self, uav: str, call: UavCall) -> Ticket:
        if uav not in self.swarm.table:
            raise Refused(404, f"no UAV {uav!r} in this mission (one of {list(self.swarm.table)})")
        t = self._ticket(call, uav=uav)
        try:
            getattr(self.swarm, {"busy": "mark_busy", "free": "mark_free"}.get(call, call))(uav)
        except RuntimeError as exc:
            raise Refused(503, str(exc)) from None
        return self._queued(t)

    def pause(self) -> Ticket:
        t = self._ticket("pause")
        if self.swarm.paused:  # nothing to apply: already held
            return self._queued(t.model_copy(update={"state": "applied", "applied_t_s": t.queued_t_s}))
        self.swarm.pause()
        return self._queued(t)

    def resume(self) -> Ticket:
        t = self._ticket("resume")
        if not self.swarm.paused:
            return self._queued(t.model_copy(update={"state": "applied", "applied_t_s": t.queued_t_s}))
        self.swarm.resume()
        return self._queued(t)

    def abort(self) -> Ticket:
        t = self._ticket("abort")
        self.swarm.abort()
        return self._queued(t)

    # --- events in --------------------------------------------------------------------------------
    def subscribe(self) -> Subscriber:
        sub = Subscriber()
        for item in list(self.events)[-SUBSCRIBER_QUEUE // 2:]:  # a late client sees the recent past
            sub.offer(item)
        self.subscribers.add(sub)
        return sub

    def unsubscribe(self, sub: Subscriber) -> None:
        self.subscribers.discard(sub)

    def close_streams(self) -> None:
        for sub in self.subscribers:
            sub.offer(None)

    def feed(self, e: ev.SwarmEvent) -> None:
        if isinstance(e, ev.RoundPlanned):
            self.plan = {"round": e.round, "master": e.master, "chain": list(e.chain),
                         "assignment": dict(e.assignment)}
        elif isinstance(e, ev.RequestApplied):
            self._applied(e.kind, e.uav, e.t_s)
        elif isinstance(e, ev.MissionEnded):
            self.ended = e.reason
            self._applied("abort", None, e.t_s, every=True)
        item = event_json(e)
        self.events.append(item)
        for sub in self.subscribers:
            sub.offer(item)

    def _applied(self, call: str, uav: str | None, t_s: float, every: bool = False) -> None:
        for i, t in enumerate(self.tickets):  # applied in the order queued: the first that matches
            if t.state == "queued" and t.call == call and (uav is None or t.uav == uav):
                self.tickets[i] = t.model_copy(update={"state": "applied", "applied_t_s": round(t_s, 3)})
                if not every:
                    return

    async def pump(self) -> None:
        """Feed the swarm's events in until it closes."""
        async for e in self.swarm.events():
            self.feed(e)


def _area(s: Swarm) -> list[list[float]]:
    a = s.mission.area
    if a.polygon is not None:
        return [[float(x), float(y)] for x, y in a.polygon]
    x0, y0, x1, y1 = a.bounds_m
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
