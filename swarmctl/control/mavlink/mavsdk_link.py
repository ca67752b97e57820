"""The production link: `Mavsdk` instances of up to 100 UAVs each, one `udpin` connection per
mission UAV.

MAVSDK is imported in this file only. `MavsdkHub.connect()` checks the port census
(census.py), adds the connections (and a ground station's, gcs.py), waits for the expected
systems (quorum and timeout), and returns one `MavsdkUavLink` per UAV found. Each link reads its
Telemetry snapshot from MAVSDK's latest values (mavsdk_telemetry.py, handed MAVSDK's objects
from here); `streams()` returns the coroutine that keeps the vehicle's stream rates set, for
the swarm's task group to run: the hub starts no task of its own. `plain_ground_station` is the
benchmark's reference: MAVSDK used plainly, with its asyncio subscriptions.

Why instances of up to 100 (`SYSTEMS_PER_MAVSDK`): every System of an instance pings every one
of its connections every 5 s, N^2 / 5 pings a second that MAVSDK's threads build and send (the
guards drop them in the kernel, socket_filter.py, but not their cost): 12,500 a second for 250
UAVs on one instance, a third of that on three. Idle, 250 stub vehicles without guards cost
plain MAVSDK 44 % of a core on one instance and 28-30 % on three (BENCHMARKS.md). Not many
more: 20+ instances in one process crashed at exit after destroy() (mavsdk-px4-notes.md), and a
ground station's mirror (gcs.py) forwards only between connections of one instance, so a
mission with `gcs:` keeps one. MAVSDK's blocking calls run in the
loop's default executor, which the hub makes `runner.DaemonCalls`: each call in a thread of its
own, so none queues (a pool of 6 workers would queue 20 arms) and none whose vehicle is gone
holds the loop's close or the exit; the commands a round sends at once (gotos, speed changes)
take no thread (answers.py).
"""

from __future__ import annotations

import asyncio
import logging
import math
import re
from collections.abc import AsyncIterator, Awaitable, Callable, Coroutine
from contextlib import asynccontextmanager
from dataclasses import dataclass, field
from typing import Any

from mavsdk import logging as mavsdk_logging
from mavsdk.asyncio import Configuration, ForwardingOption, Mavsdk
from mavsdk.asyncio.plugins.geofence import FenceType, GeofenceAsync, GeofenceData, Point, Polygon
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.exceptions import MavsdkError
from mavsdk.plugins.action import Action as SyncAction
from mavsdk.plugins.action import ActionError, ActionResult
from mavsdk.plugins.telemetry import Telemetry as SyncTelemetry
from mavsdk.plugins.telemetry import TelemetryError

from ...mission import Mission, read_signing_key
from ...mission.model import GROUND_SYSID
from ..clock import Clock
from ..decide.acks import AwaitedAcks, Refused
from ..decide.pinning import Alert
from ..link import LinkError, SetupError, Telemetry, UavLink
from .answers import Answers
from .census import PortCensus, take_census, udp_listen_address
from .gcs import GcsPort, MavsdkRelay
from .guard import LinkGuard
from .quiet import quiet
from .runner import DaemonCalls
from .signing import LinkSigner
from .telemetry import UNREAD_MSG_IDS, PositionSource, Reader

__all__ = ["MavsdkHub", "MavsdkUavLink", "SetupError", "dropped_callbacks", "native_library_path",
           "plain_ground_station"]

_log = logging.getLogger(__name__)
_mavsdk_log = logging.getLogger("mavsdk")
_LEVELS = {0: logging.DEBUG, 1: logging.INFO, 2: logging.WARNING, 3: logging.ERROR}


_DROPPED = re.compile(r"Dropping subscription callbacks \((\d+) so far\)")


class _MavsdkLog:
    """Where MAVSDK's log goes (one subscription per process: MAVSDK has one log).

    MAVSDK prints to stdout by default; our status display owns the terminal, so its messages
    (vehicle STATUSTEXT included) go to Python logging instead. MAVSDK keeps no counter of the
    subscription callbacks it drops that Python can read: the count is taken from its message."""

    dropped_callbacks = 0

    @classmethod
    def route(cls, level: Any, message: str, file: str | None, line: int) -> bool:
        m = _DROPPED.match(message)
        if m is not None:
            cls.dropped_callbacks = max(cls.dropped_callbacks, int(m.group(1)))
        _mavsdk_log.log(_LEVELS.get(int(level), logging.INFO), "%s", message)
        return True


_MISSIONPLANNER_COMPID = 190  # MAV_COMP_ID_MISSIONPLANNER: MAVSDK a ground station by its ids


def ground_station() -> Mavsdk:
    """MAVSDK as a ground station (as `ComponentType.GROUND_STATION` sets it up: heartbeats once a
    vehicle is heard) with the mission's ground sysid instead of MAVSDK's 245."""
    return Mavsdk(Configuration.create_manual(GROUND_SYSID, _MISSIONPLANNER_COMPID, False))


def dropped_callbacks() -> int:
    """Subscription callbacks MAVSDK dropped in this process so far (0: none)."""
    return _MavsdkLog.dropped_callbacks
COMMAND_TIMEOUT_S = 6.0  # wall: MAVSDK gives up after 2 s (4 sends); DO_SET_MODE + REPOSITION is two
# wall: a command sent with no callback (quiet.py) hears no MAVSDK timeout; it is given up this
# long after its first send (its prelude's, then its own), as MAVSDK gives up on a command after
# four sends 0.5 s apart, and a quarter second more
QUIET_GIVE_UP_S = 2.25


def _blocking(call: Callable[..., Any], *args: Any) -> Awaitable[Any]:
    """One of MAVSDK's blocking calls in the loop's executor, as mavsdk.asyncio runs them."""
    return asyncio.get_running_loop().run_in_executor(None, call, *args)


def _succeeded(result: Any) -> bool:
    return bool(result == ActionResult.SUCCESS)


def _action_failure(result: Any, name: str) -> Exception:
    failure: Exception = ActionError(result, f"{name}()")
    return failure


MAV_CMD_DO_CHANGE_SPEED, MAV_CMD_DO_REPOSITION = 178, 192  # what set_current_speed / goto_location send to a PX4
MAV_CMD_DO_SET_MODE = 176  # what goto_location sends first when the vehicle is not holding
# MAVSDK's names for a vehicle's refusal (ActionImpl::action_result_from_command_result), so a
# refusal read at the guard fails as MAVSDK's own answer would; any other final result: unknown
_REFUSALS = {1: ActionResult.COMMAND_DENIED, 2: ActionResult.COMMAND_DENIED, 3: ActionResult.UNSUPPORTED,
             4: ActionResult.FAILED}


def _refusal(result: int) -> str:
    return str(_REFUSALS.get(result, ActionResult.UNKNOWN).name).lower()


def _finite(*values: float) -> bool:
    return all(isinstance(v, (int, float)) and math.isfinite(v) for v in values)


class MavsdkUavLink:
    def __init__(self, uav: str, sysid: int, system: Any, clock: Clock, *, positions: PositionSource | None = None,
                 mirrored: bool = False, acks: AwaitedAcks[asyncio.Future[None]] | None = None):
        """`acks`: the UAV's guard's, which answers a goto or speed change as soon as the vehicle's
        ack passes (guard.py); None (no guard) waits for MAVSDK's answer alone."""
        self.uav, self.sysid = uav, sysid
        self._acks = acks
        self._clock = clock
        self._system = system
        self._param = ParamAsync(system)
        self._geofence = GeofenceAsync(system)
        # telemetry is read from the synchronous System's getters (mavsdk_telemetry.py says why);
        # mavsdk.asyncio has no public accessor for the System it wraps
        raw = system._system
        self._reader = Reader(uav, raw, SyncTelemetry(raw), TelemetryError, clock, positions, mirrored=mirrored)
        # MAVSDK's Action plugin: its blocking calls in the loop's executor (as mavsdk.asyncio runs
        # them), and the commands a round sends at once without a worker thread each (answers.py)
        self._action = SyncAction(raw)
        self._answers = Answers(getattr(self._action, "_callbacks", None), _succeeded, _action_failure)
        # with a guard to answer them, a round's gotos and speed changes go out with no Python
        # callback (quiet.py); None: through the plugin, with one
        self._quiet_goto = None if acks is None else quiet(self._action, "mavsdk_action_goto_location_async", 4)
        self._quiet_speed = None if acks is None else quiet(self._action, "mavsdk_action_set_current_speed_async", 1)

    # --- telemetry ---------------------------------------------------------------------------
    def telemetry(self) -> Telemetry:
        return self._reader.telemetry()

    def streams(self) -> list[Callable[[], Coroutine[Any, Any, None]]]:
        """One coroutine factory: it keeps the vehicle's stream rates set until cancelled; the
        caller runs it in its task group and calls it again should it ever fail."""
        return [self._reader.follow]

    # --- commands ----------------------------------------------------------------------------
    async def _command(self, name: str, call: Callable[[], Awaitable[Any]]) -> None:
        try:
            await asyncio.wait_for(call(), COMMAND_TIMEOUT_S)
        except MavsdkError as exc:
            result = getattr(exc, "result", None)
            raise LinkError(self.uav, name, getattr(result, "name", "error").lower()) from None
        except Refused as exc:  # the vehicle's refusal, read at the guard before MAVSDK's
            raise LinkError(self.uav, name, _refusal(exc.result)) from None
        except TimeoutError:
            raise LinkError(self.uav, name, "timeout", f"no answer in {COMMAND_TIMEOUT_S} s") from None

    async def set_takeoff_altitude(self, rel_alt_m: float) -> None:
        await self._command("set_takeoff_altitude",
                            lambda: _blocking(self._action.set_takeoff_altitude, float(rel_alt_m)))

    async def set_rtl_altitude(self, rel_alt_m: float) -> None:
        await self._command("set_rtl_altitude",
                            lambda: _blocking(self._action.set_return_to_launch_altitude, float(rel_alt_m)))

    def _answered(self, name: str, command: int, start: Callable[[Any], None],
                  prelude: int | None = None) -> asyncio.Future[None]:
        """`Answers.send`, and the guard told to answer it too: whichever answer comes first ends
        the wait (an answer the guard saw is the vehicle's, which MAVSDK reports a little later)."""
        done = self._answers.send(name, start)  # MAVSDK's answer reaches it by the loop: not yet
        acks = self._acks
        if acks is not None:
            acks.expect(command, done, prelude)
            done.add_done_callback(acks.forget)
        return done

    async def _quietly(self, name: str, command: int, send: Callable[[], None], prelude: int | None = None) -> None:
        """A command sent with no callback (quiet.py): the guard's answer is the only one, and
        silence is a timeout `QUIET_GIVE_UP_S` after the guard saw its latest stage go out."""
        acks = self._acks
        assert acks is not None, "quiet calls are made for guarded links only"
        done: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        acks.expect(command, done, prelude)  # forgotten in `finally`, however the wait ends
        called_s = self._clock.wall_s()
        try:
            send()
            while True:
                sent_s = acks.sent_s(done)
                left_s = (called_s if sent_s is None else sent_s) + QUIET_GIVE_UP_S - self._clock.wall_s()
                if left_s <= 0:
                    raise LinkError(self.uav, name, "timeout", f"no answer {QUIET_GIVE_UP_S} s after it went out")
                try:
                    await asyncio.wait_for(asyncio.shield(done), left_s)
                    return
                except TimeoutError:
                    continue  # the deadline may have moved: the mode change answered, the goto sent
        except Refused as exc:  # the vehicle's refusal, read at the guard
            raise LinkError(self.uav, name, _refusal(exc.result)) from None
        finally:
            done.cancel()  # nobody waits any more (a no-op once answered)
            acks.forget(done)  # now: its done-callback only runs on the loop's next turn

    async def set_speed(self, speed_m_s: float) -> None:
        speed = float(speed_m_s)
        quiet_speed = self._quiet_speed
        if quiet_speed is not None:
            await self._quietly("set_speed", MAV_CMD_DO_CHANGE_SPEED, lambda: quiet_speed(speed))
            return
        action = self._action
        await self._command("set_speed", lambda: self._answered(
            "set_current_speed", MAV_CMD_DO_CHANGE_SPEED,
            lambda answered: action.set_current_speed_async(speed, answered)))

    async def arm(self) -> None:
        await self._command("arm", lambda: _blocking(self._action.arm))

    async def takeoff(self) -> None:
        await self._command("takeoff", lambda: _blocking(self._action.takeoff))

    async def goto(self, lat_deg: float, lon_deg: float, alt_amsl_m: float, yaw_deg: float) -> None:
        if not _finite(lat_deg, lon_deg, alt_amsl_m, yaw_deg):
            raise LinkError(self.uav, "goto", "invalid", "non-finite coordinate refused before sending")
        quiet_goto = self._quiet_goto
        if quiet_goto is not None:
            await self._quietly("goto", MAV_CMD_DO_REPOSITION,
                                lambda: quiet_goto(lat_deg, lon_deg, alt_amsl_m, yaw_deg), MAV_CMD_DO_SET_MODE)
            return
        action = self._action
        await self._command("goto", lambda: self._answered(
            "goto_location", MAV_CMD_DO_REPOSITION,
            lambda answered: action.goto_location_async(lat_deg, lon_deg, alt_amsl_m, yaw_deg, answered),
            MAV_CMD_DO_SET_MODE))

    async def hold(self) -> None:
        await self._command("hold", lambda: _blocking(self._action.hold))

    async def return_to_launch(self) -> None:
        await self._command("return_to_launch", lambda: _blocking(self._action.return_to_launch))

    async def land(self) -> None:
        await self._command("land", lambda: _blocking(self._action.land))

    async def set_param(self, name: str, value: int | float) -> None:
        if isinstance(value, int):
            await self._command(f"set {name}", lambda: self._param.set_param_int(name, value))
        else:
            await self._command(f"set {name}", lambda: self._param.set_param_float(name, float(value)))

    async def get_param(self, name: str, integer: bool) -> float:
        got: list[float] = []

        async def read() -> None:
            get = self._param.get_param_int if integer else self._param.get_param_float
            got.append(float(await get(name)))

        await self._command(f"get {name}", read)
        return got[0]

    async def upload_fence(self, polygon: tuple[tuple[float, float], ...],
                           exclusions: tuple[tuple[tuple[float, float], ...], ...] = ()) -> None:
        data = GeofenceData(polygons=[Polygon(points=[Point(lat, lon) for lat, lon in poly], fence_type=kind)
                                      for poly, kind in [(polygon, FenceType.INCLUSION),
                                                         *((e, FenceType.EXCLUSION) for e in exclusions)]])
        await self._command("upload_fence", lambda: self._geofence.upload_geofence(data))

    async def download_fence(self) -> tuple[list[list[tuple[float, float]]], list[list[tuple[float, float]]]]:
        got: list[Any] = []

        async def read() -> None:
            got.append(await self._geofence.download_geofence())

        await self._command("download_fence", read)

        def of(kind: FenceType) -> list[list[tuple[float, float]]]:
            return [[(p.latitude_deg, p.longitude_deg) for p in poly.points] for poly in got[0].polygons
                    if poly.fence_type == kind]

        return of(FenceType.INCLUSION), of(FenceType.EXCLUSION)


SYSTEMS_PER_MAVSDK = 100  # UAVs on one Mavsdk instance at most (see the module)


def mavsdk_groups(n_uavs: int, per_instance: int, mirrored: bool) -> list[range]:
    """Which of the mission's UAVs (by index) each Mavsdk instance holds: consecutive blocks of
    at most `per_instance`, as even as they go; a single one when a ground station mirrors."""
    k = 1 if mirrored or n_uavs <= per_instance else math.ceil(n_uavs / per_instance)
    return [range(i * n_uavs // k, (i + 1) * n_uavs // k) for i in range(k)]


@dataclass
class MavsdkHub:
    """Owns the Mavsdk instances. Use `async with MavsdkHub(mission, clock) as hub`."""

    mission: Mission
    clock: Clock
    systems_per_mavsdk: int = SYSTEMS_PER_MAVSDK
    _instances: list[Mavsdk] = field(default_factory=list)
    _instance_of: dict[str, Mavsdk] = field(default_factory=dict)  # by UAV id
    _guards: dict[str, LinkGuard] = field(default_factory=dict)  # by UAV id
    _alert: Callable[[str, str, dict[str, Any]], None] | None = None
    _relay: MavsdkRelay | None = None

    def set_alert_handler(self, handler: Callable[[str, str, dict[str, Any]], None]) -> None:
        self._alert = handler

    def _on_guard_alert(self, uav: str, alert: Alert) -> None:
        if self._alert is not None:
            self._alert(uav, f"link_{alert.kind}", {"source": f"{alert.source[0]}:{alert.source[1]}",
                                                     "sysid": alert.sysid, "dropped": alert.dropped})

    async def __aenter__(self) -> MavsdkHub:
        _calls_executor()
        mavsdk_logging.log_subscribe(_MavsdkLog.route)
        m = self.mission
        for group in mavsdk_groups(len(m.uavs), self.systems_per_mavsdk, m.gcs is not None):
            instance = ground_station()
            self._instances.append(instance)
            self._instance_of.update({m.uavs[i].id: instance for i in group})
        return self

    @property
    def instances(self) -> int:
        """How many Mavsdk instances fly the mission's UAVs."""
        return len(self._instances)

    async def __aexit__(self, *exc: object) -> None:
        # the vehicles' traffic stops first, then MAVSDK goes: MAVSDK has segfaulted when a message
        # was processed while its plugins were being destroyed (MAVSDK PR #2721's kind; seen here
        # once, in CI 2026-12-25, inside mavsdk_telemetry_destroy with the stub still streaming)
        for g in self._guards.values():
            g.close()
        self._guards.clear()
        if self._relay is not None:
            self._relay.close()
            self._relay = None
        for instance in self._instances:
            instance.destroy()
        self._instances.clear()
        self._instance_of.clear()

    async def connect(self) -> tuple[dict[str, UavLink], list[str]]:
        """Returns (links by UAV id, UAVs that never appeared). Raises SetupError when the
        vehicles contradict the mission, or when fewer than the quorum appear in time."""
        assert self._instances, "use `async with MavsdkHub(...)`"
        m = self.mission
        f = m.flight
        quorum = f.quorum if f.quorum is not None else len(m.uavs)
        udp = {u.id: udp_listen_address(u.url) for u in m.uavs}
        census_targets = [(uid, a) for uid, a in udp.items() if a is not None]
        censuses = await take_census([a for _, a in census_targets], timeout_s=f.connect_timeout_s)
        by_uav: dict[str, PortCensus] = {uid: c for (uid, _), c in zip(census_targets, censuses, strict=True)}
        problems = self._census_problems(by_uav)
        if problems:
            raise SetupError(problems)
        for u in m.uavs:
            url = u.url
            listen = udp[u.id]
            if listen is not None:  # MAVSDK hears this UAV only through its guard (guard.py)
                key = m.safety.signing_key_file
                signer = LinkSigner(read_signing_key(key)) if key is not None else None
                guard = LinkGuard(u.id, u.sysid, listen, self.clock, self._on_guard_alert, signer,
                                  drop_msg_ids=() if m.gcs is not None else UNREAD_MSG_IDS,
                                  positions_to_mavsdk=m.gcs is not None)
                try:
                    url = await guard.start()
                except OSError as exc:
                    raise SetupError([f"{u.id} ({u.url}): cannot listen on port {listen[1]}: {exc.strerror} "
                                      "(another program holds it; stop it or change the port)"]) from None
                self._guards[u.id] = guard
            try:
                await asyncio.wait_for(self._instance_of[u.id].add_any_connection(url), 10.0)
            except Exception as exc:  # noqa: BLE001 - MavsdkConnectionError and friends
                raise SetupError([f"{u.id} ({u.url}): cannot open the connection: {exc}"]) from None
        await self._open_gcs()
        expected = {u.sysid: u.id for u in m.uavs}
        heard = {u.id for u in m.uavs if udp[u.id] is None or by_uav[u.id].sysids}
        wanted = {u.sysid for u in m.uavs if u.id in heard}
        # the census heard these, so MAVSDK should find them in a second or two; on a loaded machine
        # (a companion computer, a CI runner) it has taken longer than 10 s: give it the full budget,
        # which costs nothing when every heard vehicle shows up (the wait ends with the last one)
        systems = await self._wait_systems(wanted, f.connect_timeout_s)
        for sysid in systems:
            if sysid not in expected:
                problems.append(f"an unexpected vehicle with sysid {sysid} is on the mission's links "
                                f"(expected sysids {sorted(expected)})")
        if problems:
            raise SetupError(problems)
        links: dict[str, UavLink] = {expected[s]: self._link(expected[s], s, sys) for s, sys in systems.items()}
        missing = [u.id for u in m.uavs if u.id not in links]
        if len(links) < quorum:
            raise SetupError(
                [f"only {len(links)} of {len(m.uavs)} UAVs answered within {f.connect_timeout_s} s "
                 f"(quorum {quorum}); missing: "
                 + ", ".join(f"{u} ({m.uav(u).url}, sysid {m.uav(u).sysid})" for u in missing)]
            )
        return links, missing

    async def _open_gcs(self) -> None:
        """The ground station's mirror (gcs.py): MAVSDK forwards every vehicle's messages to a
        connection with forwarding on; commands from it go to the guards only if allowed."""
        gcs = self.mission.gcs
        if gcs is None:
            return
        (instance,) = self._instances  # one when mirrored (mavsdk_groups): it forwards within itself
        guards = {self.mission.uav(uid).sysid: g for uid, g in self._guards.items()}

        def route(target: int, frame: bytes) -> None:
            for sysid, guard in guards.items():
                if target in (0, sysid):
                    guard.to_vehicle(frame)

        relay = MavsdkRelay(GcsPort(gcs.url, gcs.allow_commands, route))
        self._relay = relay
        try:
            url = await relay.start()
            await asyncio.wait_for(instance.add_any_connection(url, forwarding_option=ForwardingOption.ON), 10.0)
        except (OSError, TimeoutError) as exc:
            raise SetupError([f"gcs ({gcs.url}): cannot open it: {getattr(exc, 'strerror', None) or exc}"]) from None
        _log.info("ground station %s: every UAV mirrored, %s", gcs.url,
                  "its commands let through" if gcs.allow_commands else "read-only")

    def _census_problems(self, by_uav: dict[str, PortCensus]) -> list[str]:
        m = self.mission
        problems: list[str] = []
        seen: dict[int, str] = {}
        for u in m.uavs:
            c = by_uav.get(u.id)
            if c is None:
                continue
            where = f"{u.id} ({u.url})"
            if c.bind_error:
                problems.append(f"{where}: cannot listen on port {c.address[1]}: {c.bind_error} "
                                "(another program holds it; stop it or change the port)")
                continue
            others = sorted(c.sysids - {u.sysid})
            if others:
                problems.append(f"{where}: heard sysid {', '.join(map(str, others))} on this port, "
                                f"the mission expects sysid {u.sysid} (fix uavs[].sysid or the vehicle's MAV_SYS_ID)")
            for s in c.sysids:
                if s in seen:
                    problems.append(f"sysid {s} answers on two ports ({seen[s]} and {where}): MAVSDK would merge "
                                    "them into one vehicle; give each vehicle its own MAV_SYS_ID")
                seen.setdefault(s, where)
        return problems

    link_type = MavsdkUavLink  # what _link makes (a benchmark times its commands in a subclass)

    def _link(self, uav: str, sysid: int, system: Any) -> MavsdkUavLink:
        guard = self._guards.get(uav)
        return self.link_type(uav, sysid, system, self.clock, positions=guard,
                              mirrored=self.mission.gcs is not None, acks=None if guard is None else guard.acks)

    async def find(self, uav_id: str) -> UavLink | None:
        """A UAV that was missing at start and has appeared since (its sysid now connected)."""
        sysid = self.mission.uav(uav_id).sysid
        for system in await self._instance_of[uav_id].get_systems():
            if await system.get_system_id() == sysid and await system.is_connected() and await system.has_autopilot():
                return self._link(uav_id, sysid, system)
        return None

    async def _wait_systems(self, sysids: set[int], timeout_s: float) -> dict[int, Any]:
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout_s
        found: dict[int, Any] = {}
        while True:
            found = {}
            systems = [s for instance in self._instances for s in await instance.get_systems()]
            for system in systems:
                # another ground station sharing the link is a System too, but no vehicle
                if await system.is_connected() and await system.has_autopilot():
                    found[await system.get_system_id()] = system
            if sysids <= set(found) or loop.time() > deadline:
                return found
            await asyncio.sleep(0.1)


def _calls_executor() -> None:
    # MAVSDK's blocking calls run in the loop's default executor (see the module). It was a pool
    # sized to the fleet, which replaced run_flight's DaemonCalls as the hub opened: a flight's
    # process then still waited at the loop's close for a call its vehicle never answered
    asyncio.get_running_loop().set_default_executor(DaemonCalls())


@asynccontextmanager
async def plain_ground_station(urls: list[str], timeout_s: float = 30.0) -> AsyncIterator[dict[int, int]]:
    """MAVSDK used plainly, the reference `swarmctl bench controller` measures the shell against:
    one Mavsdk, one connection per URL, MAVSDK's asyncio subscriptions to the values the shell
    reads (position, home, armed, in air, landed state, mode, battery, health, connection).
    Yields the position fixes received so far, by sysid (kept up to date)."""
    _calls_executor()
    mavsdk_logging.log_subscribe(_MavsdkLog.route)
    drone = ground_station()
    fixes: dict[int, int] = {}

    async def follow(sysid: int, stream: Any, count: bool) -> None:
        async for _ in stream:
            if count:
                fixes[sysid] = fixes.get(sysid, 0) + 1

    try:
        for url in urls:
            await drone.add_any_connection(url)
        systems: dict[int, Any] = {}
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout_s
        while len(systems) < len(urls) and loop.time() < deadline:
            for system in await drone.get_systems():
                if await system.is_connected() and await system.has_autopilot():
                    systems[await system.get_system_id()] = system
            await asyncio.sleep(0.2)
        async with asyncio.TaskGroup() as tg:
            tasks = []
            for sysid, system in systems.items():
                tel = TelemetryAsync(system)
                streams = [tel.subscribe_position(), tel.subscribe_home(), tel.subscribe_armed(),
                           tel.subscribe_in_air(), tel.subscribe_landed_state(), tel.subscribe_flight_mode(),
                           tel.subscribe_battery(), tel.subscribe_health_all_ok(), system.is_connected_state()]
                tasks += [tg.create_task(follow(sysid, st, i == 0)) for i, st in enumerate(streams)]
            fixes.update({sysid: 0 for sysid in systems})
            try:
                yield fixes
            finally:
                for t in tasks:
                    t.cancel()
    finally:
        drone.destroy()


def native_library_path() -> str:
    """The MAVSDK native library this process loaded (for `swarmctl doctor`): importing this
    module loaded it, or failed with the reason."""
    from mavsdk import cmavsdk_loader

    return str(getattr(cmavsdk_loader._cmavsdk_lib, "_name", "libcmavsdk"))
