"""Getting the swarm into the air: health, then every UAV takes off to its own layer at once.

A UAV that is not healthy, or fails any step, is taken out of the pool (missing) with the reason;
the others fly. A UAV already in the air (a resumed run) only gets its cruise speed.
"""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable
from functools import partial

from .commands import bounded
from .context import FlightContext
from .decide.safety import readback_problems
from .decide.verdicts import at_layer
from .link import LinkError

__all__ = ["preflight", "take_off", "POLL_WALL_S"]

POLL_WALL_S = 0.1


async def apply_safety(fc: FlightContext, uav: str) -> str | None:
    """Tell the vehicle what to do on its own (fence, data-link loss) and read it back; None
    when it holds what was sent. Done before every take-off: a restarted vehicle forgets."""
    link = fc.links[uav]
    plan = fc.safety_plan()
    for name, value in plan.params:
        err = await bounded(fc, uav, f"set {name}", link.set_param(name, value))
        if err is not None:
            return f"vehicle safety: set {name}: {err}"
    if plan.fence:
        err = await bounded(fc, uav, "upload_fence", link.upload_fence(plan.fence))
        if err is not None:
            return f"vehicle safety: fence upload: {err}"
    got: dict[str, float] = {}
    for name, value in plan.params:
        try:
            got[name] = await link.get_param(name, isinstance(value, int))
        except LinkError as exc:
            return f"vehicle safety: read back {name}: {exc.reason}"
    try:
        fences = await link.download_fence() if plan.fence else []
    except LinkError as exc:
        return f"vehicle safety: fence read back: {exc.reason}"
    problems = readback_problems(plan, got, fences)
    if problems:
        return "vehicle safety: " + "; ".join(problems)
    fc.log_event("vehicle_safety", uav=uav, params=dict(plan.params), fence_points=len(plan.fence))
    return None


async def take_off(fc: FlightContext, uav: str) -> str | None:
    """Safety set, arm and climb to the UAV's own layer; None when it is up there."""
    link = fc.links[uav]
    err = await apply_safety(fc, uav)
    if err is not None:
        return err
    layer_alt_m = fc.table[uav].layer_alt_m
    f = fc.mission.flight
    steps: list[tuple[str, Callable[[], Awaitable[None]]]] = [
        ("set_takeoff_altitude", partial(link.set_takeoff_altitude, layer_alt_m)),
        ("set_rtl_altitude", partial(link.set_rtl_altitude, layer_alt_m)),
        ("arm", link.arm), ("takeoff", link.takeoff)]
    for name, call in steps:
        if name == "arm" and link.telemetry().armed:
            continue
        if fc.standing_down() and name in ("arm", "takeoff"):
            return "the run is ending"
        err = await bounded(fc, uav, name, call())
        if err is not None:
            return f"{name}: {err}"
    deadline = fc.clock.now_s() + max(60.0, 3 * layer_alt_m)
    while fc.clock.now_s() < deadline:
        if at_layer(link.telemetry(), layer_alt_m, f.arrive_tolerance_m):
            err = await bounded(fc, uav, "set_speed", link.set_speed(f.speed_m_s))
            return None if err in (None, "unsupported") else f"set_speed: {err}"
        await fc.clock.sleep_wall(POLL_WALL_S)
    return "takeoff: did not reach its altitude"


async def preflight(fc: FlightContext) -> None:
    f = fc.mission.flight
    links = fc.flying_links()
    deadline = fc.clock.now_s() + f.connect_timeout_s * fc.clock.speed_factor
    while not all(link.telemetry().health_ok for link in links.values()) and fc.clock.now_s() < deadline:
        await fc.clock.sleep_wall(POLL_WALL_S)
    for uav, link in links.items():
        if not link.telemetry().health_ok:
            fc.take_out(uav, "not healthy / not armable")
    links = fc.flying_links()
    grounded = [u for u, link in links.items() if not link.telemetry().in_air]
    errors = await asyncio.gather(*(take_off(fc, u) for u in grounded))
    for uav, err in zip(grounded, errors, strict=True):
        if err is not None:
            fc.take_out(uav, err)
    for uav, link in links.items():  # those already up (a resumed run) just get their speed
        if uav in fc.flying_links() and uav not in grounded and link.telemetry().in_air:
            await bounded(fc, uav, "set_speed", link.set_speed(f.speed_m_s))
    fc.log_event("preflight_done", flying=list(fc.flying_links()))
