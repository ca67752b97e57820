"""One vehicle's telemetry from MAVSDK, read from MAVSDK's latest values instead of its callbacks.

MAVSDK runs every subscription callback on its one user-callback thread, through a bounded
queue, and drops callbacks once that thread falls behind ("Dropping subscription callbacks (N so
far): a subscriber is not keeping up"). At 100 UAVs the shell subscribed to 9 streams each,
~1,800 Python callbacks a second, each needing the GIL on that thread: on a loaded machine
(2 cores, other programs) the thread is not scheduled for tens of milliseconds now and then,
the queue overflows, and a UAV could look as if it had no position. Here nothing is subscribed:
MAVSDK keeps the latest value of every stream anyway (its getters read them, no waiting), and
`Reader.telemetry()` reads them when someone asks, at most every `FAST_WALL_S` (position, link)
or `SLOW_WALL_S` (home, arming, landed state, mode, battery, health).

A getter does not say whether its value is new, so freshness comes from a `PositionSource`.
The UAV's guard (guard.py) reads the GLOBAL_POSITION_INT frames itself (position.py): it counts
them and keeps the last fix, which is the position read here, and MAVSDK does not get them
unless a ground station mirrors the link (MAVSDK's threads would otherwise parse 10 a second a
UAV for a getter nobody calls). A UAV without a guard (not a `udpin://` URL) gets one position
subscription that only counts, and its position from MAVSDK's getter.

The states are read the same way, getter by getter (`STATE_GETTERS`): every frame MAVSDK sees
has passed the guard, which notes when the last of each message a state comes from went by
(`news_wall_s`), so a getter is read on the first look `SETTLE_WALL_S` after such a frame (MAVSDK's
thread has taken it in by then) and otherwise once per `STATE_REFRESH_WALL_S`, for whatever
MAVSDK changes on its own (a stream's timeout). This takes the getters' calls from 24 to about
8 a second a UAV: at 250 UAVs from some 15 ms of the loop's CPU a second to 5 (BENCHMARKS.md,
"State getters read on news"). A UAV with no guard has no news: its states are read every look.

What the shell reads, and how often the vehicle is asked to send it (SET_MESSAGE_INTERVAL
through MAVSDK's `set_rate_*`): position at 10 Hz (arrival, progress and staleness are judged on
it), landed state, battery and health at 1 Hz, home at 0.5 Hz. Streams a PX4 sends that no
decision reads (attitude, local position, IMU, odometry, altitude, system time, raw GPS) are
switched off (-1), unless a ground station mirrors the link: it wants them. The rates are asked
for again after every reconnection, since a rebooted vehicle forgets them.
"""

from __future__ import annotations

import asyncio
import logging
import math
from typing import Any, Protocol

from ..clock import Clock
from ..decide.verdicts import implausible_fix
from ..link import Telemetry

__all__ = ["Reader", "PositionSource", "CountedPositions", "rate_plan", "USED_RATES_HZ", "UNUSED_STREAMS",
           "UNUSED_MSG_IDS", "UNREAD_MSG_IDS", "FAST_WALL_S", "SLOW_WALL_S", "STATE_GETTERS", "STATE_MSG_IDS",
           "SETTLE_WALL_S", "STATE_REFRESH_WALL_S"]

_log = logging.getLogger(__name__)

USED_RATES_HZ: tuple[tuple[str, float], ...] = (
    ("position", 10.0), ("landed_state", 1.0), ("battery", 1.0), ("health", 1.0), ("home", 0.5))
UNUSED_STREAMS: tuple[str, ...] = (
    "attitude_euler", "attitude_quaternion", "position_velocity_ned", "altitude", "imu", "odometry",
    "unix_epoch_time", "gps_info", "raw_gps")  # MAVSDK asks for the faster of gps_info and raw_gps
# the messages MAVSDK's set_rate_* of UNUSED_STREAMS sets the interval of (MAVSDK telemetry_impl):
# ATTITUDE, ATTITUDE_QUATERNION, LOCAL_POSITION_NED, ALTITUDE, HIGHRES_IMU, ODOMETRY, SYSTEM_TIME,
# GPS_RAW_INT
UNUSED_MSG_IDS: frozenset[int] = frozenset({30, 31, 32, 141, 105, 331, 2, 24})
# what the guard drops in the kernel from the first datagram on (socket_filter.stream_filter):
# those, which the vehicle sends until the rates are set, and two a PX4 streams that no MAVSDK
# setter reaches and nothing here reads (MISSION_CURRENT: the mission plugins'; GPS_GLOBAL_ORIGIN)
UNREAD_MSG_IDS: frozenset[int] = UNUSED_MSG_IDS | {42, 49}
FAST_WALL_S = 0.1  # position comes at 10 Hz
SLOW_WALL_S = 0.25  # states that change at 1 Hz at most
SETTLE_WALL_S = 0.05  # a frame past the guard is in MAVSDK's getter by then (its thread parses it)
STATE_REFRESH_WALL_S = 1.0  # a state with no news is read again this often all the same
# each state getter, and the messages MAVSDK's telemetry sets it from (MAVSDK telemetry_impl):
# EXTENDED_SYS_STATE; HEARTBEAT; SYS_STATUS and BATTERY_STATUS; HOME_POSITION; SYS_STATUS,
# GPS_RAW_INT and HOME_POSITION
STATE_GETTERS: tuple[tuple[str, frozenset[int]], ...] = (
    ("landed_state", frozenset({245})), ("heartbeat", frozenset({0})), ("battery", frozenset({1, 147})),
    ("home", frozenset({242})), ("health", frozenset({1, 24, 242})))
STATE_MSG_IDS: frozenset[int] = frozenset().union(*(ids for _, ids in STATE_GETTERS))
RATES_LOOK_WALL_S = 1.0  # how often the follower looks for a reconnection to set the rates again
RATE_TIMEOUT_S = 6.0  # as the link's commands: MAVSDK gives up after 2 s of retransmissions
_AIRBORNE = frozenset({"in_air", "taking_off", "landing"})


def rate_plan(mirrored: bool) -> tuple[tuple[str, float], ...]:
    """(MAVSDK stream, Hz) to ask for; -1 switches a stream off."""
    if mirrored:
        return USED_RATES_HZ
    return USED_RATES_HZ + tuple((name, -1.0) for name in UNUSED_STREAMS)


class PositionSource(Protocol):
    """How many position fixes came, and when the last did (mission seconds). A guard also has
    `fix`, the last one's values (read off the wire: MAVSDK is not asked), and `news_wall_s`: for
    each of `STATE_MSG_IDS`, the wall time its last frame went."""

    positions: int
    position_t_s: float | None


class CountedPositions:
    """A `PositionSource` from MAVSDK's own position stream, for a UAV with no guard. The
    callback (MAVSDK's thread) only counts: the values are read from MAVSDK's getter."""

    def __init__(self, clock: Clock):
        self._clock = clock
        self.positions = 0
        self.position_t_s: float | None = None

    def on_position(self, _position: Any, _user_data: Any) -> None:
        self.position_t_s = self._clock.now_s()
        self.positions += 1


def _evolve(s: Telemetry, changes: dict[str, Any]) -> Telemetry:
    """`dataclasses.replace` without running `__init__` (a fifth of its cost; Telemetry has no
    `__post_init__` to skip): the shell reads hundreds of snapshots a second at 100 UAVs."""
    new = object.__new__(Telemetry)
    new.__dict__.update(s.__dict__)
    new.__dict__.update(changes)
    return new


def _finite(*values: float) -> bool:
    return all(isinstance(v, (int, float)) and math.isfinite(v) for v in values)


class Reader:
    """The Telemetry snapshot of one System, read from MAVSDK on demand (the loop's thread).
    `system` and `telemetry` are MAVSDK's synchronous System and Telemetry plugin (their getters
    do not wait), `refused` the error MAVSDK raises when a rate is refused: handed in by
    mavsdk_link, the one module that imports MAVSDK."""

    def __init__(self, uav: str, system: Any, telemetry: Any, refused: type[Exception], clock: Clock,
                 source: PositionSource | None, *, mirrored: bool = False):
        self.uav = uav
        self._system = system
        self._tel = telemetry
        self._refused = refused
        self._clock = clock
        self._counted = CountedPositions(clock) if source is None else None
        self._source: PositionSource = source if source is not None else self._counted  # type: ignore[assignment]
        self._rates = rate_plan(mirrored)
        self._told: set[tuple[str, str]] = set()
        self._fast_wall_s = self._slow_wall_s = -1e18
        self._seen_positions = self._source.positions
        self._news: dict[int, float] | None = getattr(self._source, "news_wall_s", None)
        self._guarded = hasattr(self._source, "fix")  # the guard reads the fixes: MAVSDK never sees them
        # per state getter: when it was last read (it took in the news up to SETTLE_WALL_S before)
        self._state_read_wall_s = dict.fromkeys((name for name, _ in STATE_GETTERS), -1e18)
        self._state = Telemetry(connected=bool(system.is_connected()), connected_t_s=clock.now_s())

    def telemetry(self) -> Telemetry:
        wall = self._clock.wall_s()
        if wall - self._fast_wall_s >= FAST_WALL_S:
            self._fast_wall_s = wall
            slow = wall - self._slow_wall_s >= SLOW_WALL_S
            if slow:
                self._slow_wall_s = wall
            self._state = self._read(self._state, wall if slow else None)
        return self._state

    def _due(self, wall: float) -> list[str]:
        """The state getters to read at this look: news settled since their last read, or none
        for `STATE_REFRESH_WALL_S`; with no guard, all of them."""
        news = self._news
        if news is None:
            return [name for name, _ in STATE_GETTERS]
        due = []
        settled = wall - SETTLE_WALL_S
        for name, ids in STATE_GETTERS:
            latest = max((news.get(i, -1e18) for i in ids), default=-1e18)
            read = self._state_read_wall_s[name]
            if read - SETTLE_WALL_S < latest <= settled or wall - read >= STATE_REFRESH_WALL_S:
                due.append(name)
                self._state_read_wall_s[name] = wall  # news later than `settled` is read at a later look
        return due

    def _read(self, s: Telemetry, slow_wall: float | None) -> Telemetry:
        tel = self._tel
        changes: dict[str, Any] = {}
        connected = bool(self._system.is_connected())
        if connected != s.connected:
            changes.update(connected=connected, connected_t_s=self._clock.now_s())
        src = self._source
        fix = None
        if src.positions != self._seen_positions and src.position_t_s is not None:
            if self._guarded:
                fix = src.fix  # type: ignore[attr-defined]
            else:
                p = tel.position()
                fix = (p.latitude_deg, p.longitude_deg, p.absolute_altitude_m, p.relative_altitude_m)
        # NaN: MAVSDK has not taken in the first fix yet (its callback counts it before the getter has it)
        if fix is not None and src.position_t_s is not None and _finite(*fix):
            self._seen_positions = src.positions
            lat, lon, alt, rel = fix
            last = None if s.lat_deg is None or s.lon_deg is None or s.alt_amsl_m is None or s.position_t_s is None \
                else (s.lat_deg, s.lon_deg, s.alt_amsl_m, s.position_t_s)
            if implausible_fix(lat, lon, alt, src.position_t_s, last) is None:
                changes.update(lat_deg=lat, lon_deg=lon, alt_amsl_m=alt, rel_alt_m=rel, position_t_s=src.position_t_s)
            else:
                changes.update(refused_fixes=s.refused_fixes + 1)  # never reaches a decision
        if src.positions != s.position_fixes:
            changes.update(position_fixes=src.positions)
        if slow_wall is not None:
            heartbeat_t_s = getattr(src, "heartbeat_t_s", None)  # a guard's (CountedPositions has none)
            if heartbeat_t_s != s.heartbeat_t_s:
                changes["heartbeat_t_s"] = heartbeat_t_s
            due = self._due(slow_wall)
            if due:
                changes.update(self._read_states(s, due))
        return _evolve(s, changes) if changes else s

    def _read_states(self, s: Telemetry, due: list[str]) -> dict[str, Any]:
        tel = self._tel
        out: dict[str, Any] = {}
        if "landed_state" in due:
            landed = tel.landed_state().name.lower()
            # as MAVSDK's in_air: airborne states say yes, on_ground no, unknown keeps the last
            in_air = True if landed in _AIRBORNE else False if landed == "on_ground" else s.in_air
            out.update(landed_state=landed, in_air=in_air)
        if "heartbeat" in due:
            out.update(armed=bool(tel.armed()), flight_mode=tel.flight_mode().name.lower())
        if "health" in due:
            out["health_ok"] = bool(tel.health_all_ok())
        if "battery" in due:
            b = tel.battery()
            if _finite(b.remaining_percent):
                out["battery_percent"] = float(b.remaining_percent)
        if "home" in due:
            h = tel.home()
            if _finite(h.latitude_deg, h.longitude_deg, h.absolute_altitude_m) and \
                    implausible_fix(h.latitude_deg, h.longitude_deg, h.absolute_altitude_m, 0.0, None) is None:
                out.update(home_lat_deg=h.latitude_deg, home_lon_deg=h.longitude_deg,
                           home_alt_amsl_m=h.absolute_altitude_m)
        return {k: v for k, v in out.items() if getattr(s, k) != v}

    # --- the follower: the swarm's task group runs it ------------------------------------------------
    async def follow(self) -> None:
        """Keep the vehicle's stream rates set (again after each reconnection) until cancelled."""
        counted = self._counted
        handle = self._tel.subscribe_position(counted.on_position) if counted is not None else None
        try:
            applied_for: float | None = None
            while True:
                s = self.telemetry()
                if s.connected and s.connected_t_s != applied_for and await self._apply_rates():
                    applied_for = s.connected_t_s
                await self._clock.sleep_wall(RATES_LOOK_WALL_S)
        finally:
            if handle is not None:
                self._tel.unsubscribe_position(handle)

    async def _apply_rates(self) -> bool:
        """Ask for every rate of the plan; False when one went unanswered (asked again later)."""
        loop = asyncio.get_running_loop()
        for name, hz in self._rates:
            try:
                await asyncio.wait_for(loop.run_in_executor(None, getattr(self._tel, f"set_rate_{name}"), hz),
                                       RATE_TIMEOUT_S)
                continue
            except self._refused as exc:
                reason = getattr(getattr(exc, "result", None), "name", "error").lower()
            except TimeoutError:
                reason = "timeout"
            if reason in ("timeout", "no_system", "connection_error"):
                return False  # the link is down: the rest would time out too
            if (name, reason) not in self._told:  # a refusal: said once, not asked again
                self._told.add((name, reason))
                _log.warning("%s: set_rate_%s(%g) refused: %s", self.uav, name, hz, reason)
        return True
