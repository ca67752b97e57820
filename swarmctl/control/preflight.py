"""Getting the swarm into the air: health, then every UAV takes off to its own layer at once.

A UAV that is not healthy, or fails any step, is taken out of the pool (missing) with the reason;
the others fly. A UAV already in the air (a resumed run) only gets its cruise speed.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, replace
from functools import partial

from ..core.link_reach import plane_warning
from ..mission import radios
from .commands import bounded
from .context import POLL_WALL_S, FlightContext
from .decide.placement import check_placement, frame_for_homes, home_of, homeless_reason
from .decide.safety import FENCE_ITEMS_MAX, homes_in_no_fly, readback_problems
from .decide.verdicts import at_layer
from .link import LinkError, SetupError

__all__ = ["place", "Placed", "preflight", "take_off", "apply_safety"]

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Placed:
    """What `place` found: the home-altitude spread problem to report (if the mission flies
    anyway), and the UAVs with no home yet that the quorum lets the others fly without, with
    why (taken out until their home comes: the supervisor brings them back, placement checked)."""

    spread_problem: str | None
    homeless: dict[str, str]


async def place(fc: FlightContext) -> Placed:
    """Wait for every linked vehicle's home, set the frame for `origin: auto`, and refuse
    vehicles that stand too far from the base (SetupError, exit 4). A vehicle with no home by
    then is left out when `flight.quorum` lets the others fly without it, else refused."""
    m, f = fc.mission, fc.mission.flight
    deadline = fc.clock.wall_s() + f.connect_timeout_s
    while not all(t.home_lat_deg is not None for link in fc.links.values() if (t := link.telemetry())):
        if fc.clock.wall_s() > deadline:
            break
        await fc.clock.sleep_wall(POLL_WALL_S)
    known = [h for u, link in fc.links.items() if (h := home_of(u, link.telemetry())) is not None]
    homeless = {u: homeless_reason(fc.telemetry(u), f.connect_timeout_s, fc.clock.now_s(),
                                     fc.clock.speed_factor)
                for u in sorted(set(fc.links) - {h.uav for h in known})}
    quorum = f.quorum if f.quorum is not None else len(m.uavs)
    if homeless and len(known) < quorum:
        raise SetupError([f"{u}: {why}: without it there is no altitude to fly its layer above (wait for a "
                          f"GPS fix, or lower flight.quorum, now {quorum}, to fly the others without it)"
                          for u, why in homeless.items()])
    base = (m.base.x_m, m.base.y_m)
    if m.origin.auto and known:
        fc.world = replace(fc.world, frame=frame_for_homes(known, base))
    report = check_placement(known, fc.world.frame, base, launch_radius_m=f.launch_radius_m,
                             home_spread_m=f.home_spread_m)
    problems = list(report.refused)
    if report.spread_problem is not None and f.on_home_spread == "refuse":
        problems.append(report.spread_problem + " (flight.on_home_spread: refuse)")
    if problems:
        raise SetupError(problems)
    if report.spread_problem is not None:
        _log.warning("%s", report.spread_problem)
    plan = fc.safety_plan()
    for line in homes_in_no_fly(plan, [(h.uav, h.lat_deg, h.lon_deg) for h in known]):
        _log.warning("vehicle fence: %s", line)
    left_out = plan.left_out
    if left_out:
        _log.warning("vehicle fence: %d no-fly obstacle(s) left out: PX4's fence holds %d vertices (the controller "
                     "still routes round them)", left_out, FENCE_ITEMS_MAX)
    warning = plane_warning(radios(m))
    if warning is not None:
        _log.warning("%s", warning)
    for u, why in homeless.items():
        _log.warning("%s: %s; the others fly (flight.quorum %d), it joins once its home comes", u, why, quorum)
    return Placed(report.spread_problem, homeless)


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
        err = await bounded(fc, uav, "upload_fence", link.upload_fence(plan.fence, plan.exclusions))
        if err is not None:
            return f"vehicle safety: fence upload: {err}"
    got: dict[str, float] = {}
    for name, value in plan.params:
        try:
            got[name] = await link.get_param(name, isinstance(value, int))
        except LinkError as exc:
            return f"vehicle safety: read back {name}: {exc.reason}"
    try:
        fences, exclusions = await link.download_fence() if plan.fence else ([], [])
    except LinkError as exc:
        return f"vehicle safety: fence read back: {exc.reason}"
    problems = readback_problems(plan, got, fences, exclusions)
    if problems:
        return "vehicle safety: " + "; ".join(problems)
    fc.log_event("vehicle_safety", uav=uav, params=dict(plan.params), fence_points=len(plan.fence),
                 no_fly_polygons=len(plan.exclusions), no_fly_left_out=plan.left_out)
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
