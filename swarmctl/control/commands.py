"""Sending commands to UAVs: bounded, logged when they fail, retried when unanswered.

Every command either returns once the vehicle accepted it or raises `LinkError`, which the
link itself bounds in time (MAVSDK: 2 s of retransmissions, our 6 s cap on top). A command with
no answer at all is worth another attempt: a link flap shorter than MAVSDK's 3 s swallows every
retransmission of one attempt. A refusal is final.
"""

from __future__ import annotations

import math
from collections.abc import Awaitable, Callable

from .context import FlightContext
from .link import LinkError

__all__ = ["bounded", "retrying", "goto", "ATTEMPTS"]
CORNER_TOLERANCE_M = 0.3  # how near a route's waypoint counts as reached (PX4 holds a goto to decimetres)

ATTEMPTS = 3  # gotos and the commands that send a UAV home


async def bounded(fc: FlightContext, uav: str, name: str, command: Awaitable[None]) -> str | None:
    """Await a link command; None on success, else the failure reason (logged)."""
    try:
        await command
        return None
    except LinkError as exc:
        fc.log_event("command_failed", uav=uav, command=name, reason=exc.reason)
        return exc.reason


async def retrying(fc: FlightContext, uav: str, name: str, call: Callable[[], Awaitable[None]]) -> str | None:
    err = None
    for _ in range(ATTEMPTS):
        err = await bounded(fc, uav, name, call())
        if err != "timeout":
            return err
    return err


async def goto(fc: FlightContext, uav: str, node: int) -> str | None:
    """Send `uav` to `node` on its own layer, after the geofence check; None when accepted."""
    x, y = (float(v) for v in fc.world.graph.xy_m[node])
    return await goto_point(fc, uav, x, y, node)


async def fly_route(fc: FlightContext, uav: str, node: int, point: tuple[float, float] | None = None) -> str | None:
    """Fly to `node` (or to `point` on the way to it: a stage of a retracted transition) round
    every box too tall for the UAV's layer: the route's waypoints one after the other (each
    reached within the arrival tolerance), then the node itself; None when the last goto was
    accepted (the round's watch judges the arrival)."""
    here = fc.local(uav)
    x, y = point if point is not None else (float(v) for v in fc.world.graph.xy_m[node])
    legs: tuple[tuple[float, float], ...] = ()
    if here is not None:
        try:
            legs = fc.router.route((here[0], here[1]), (x, y), fc.table[uav].layer_alt_m)[:-1]
        except ValueError as exc:  # inside a box (a GPS glitch) or walled in: straight, and say so
            fc.log_event("route_failed", uav=uav, node=node, reason=str(exc))
    if legs:
        fc.log_event("route", uav=uav, node=node, waypoints=[[round(a, 2), round(b, 2)] for a, b in legs])
    f = fc.mission.flight
    for wx, wy in legs:
        err = await goto_point(fc, uav, wx, wy, None)
        if err is not None:
            return err
        deadline_s = fc.now_s() + f.round_timeout_s
        while True:
            p = fc.local(uav)
            # a waypoint is a box's corner: turning for the next leg a metre early cuts into it
            if p is not None and math.hypot(p[0] - wx, p[1] - wy) <= min(f.arrive_tolerance_m, CORNER_TOLERANCE_M):
                break
            if fc.standing_down() or fc.now_s() > deadline_s or not fc.in_pool(uav) \
                    or fc.verdict(uav) is not None or fc.table[uav].requested == "missing":
                # lost, stuck (the round's watch takes it out), over time or the run ends: the
                # watch and the supervisor take it from here; it must not hold up the round
                return None
            await fc.clock.sleep_wall(0.1)
    return await goto_point(fc, uav, x, y, node if point is None else None)


async def goto_point(fc: FlightContext, uav: str, x: float, y: float, node: int | None) -> str | None:
    """Send `uav` to (x, y) on its own layer, after the geofence check; None when accepted.

    The layer is a height above the UAV's own home, so the AMSL sent is its home's AMSL plus
    the layer, whatever the mission origin's altitude says (a PX4 SITL home is 488 m AMSL)."""
    link = fc.links[uav]
    alt = fc.table[uav].layer_alt_m
    home_alt = link.telemetry().home_alt_amsl_m
    if home_alt is None:
        fc.log_event("command_refused", uav=uav, command="goto", node=node, reason="home unknown")
        return "refused: its home (HOME_POSITION) is not known yet"
    lat, lon, _ = fc.world.frame.to_global(x, y, 0.0)
    alt_amsl = home_alt + alt
    why = fc.geofence.violation(x, y, alt)
    if why is None and not all(math.isfinite(v) for v in (lat, lon, alt_amsl)):
        why = "non-finite global coordinate"
    if why is not None:
        fc.log_event("command_refused", uav=uav, command="goto", node=node, reason=why)
        return f"refused: {why}"
    fc.recorder.write({"type": "command", "t_s": round(fc.now_s(), 3), "uav": uav, "command": "goto",
                       "node": node, "x_m": round(x, 3), "y_m": round(y, 3), "alt_m": alt,
                       "lat_deg": lat, "lon_deg": lon, "alt_amsl_m": round(alt_amsl, 3),
                       "home_alt_amsl_m": round(home_alt, 3)})
    err = await retrying(fc, uav, "goto", lambda: link.goto(lat, lon, alt_amsl, 0.0))
    if err is None:
        fc.heading_xy_m[uav] = (x, y)  # where it flies now: others keep out of its way (vertical.py)
    return err
