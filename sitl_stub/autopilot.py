"""One simulated vehicle without sockets: datagrams in, `Send`s out, time from an injected clock.

`Vehicle.on_datagram` decodes, filters (faults, target sysid, retransmissions) and dispatches
each message through one table keyed by message type; `Vehicle.tick` advances the world and
emits the streams that are due. `mavlink_io.py` moves the bytes.
"""

from __future__ import annotations

import math
import struct
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from .clock import Clock
from .failure_injection import INJECT_FAILURE, inject_failure
from .faults import ActiveFaults, Fault, FaultKind
from .services.ftp import FtpServer
from .services.imu_noise import ImuNoise
from .services.mission_protocol import MissionServer
from .services.param_server import ParamServer
from .services.requests import followups, link_command
from .services.shell import Shell, ShellState
from .services.snapshot import Snapshot
from .services.telemetry import BUILDERS, DEFAULT_STREAM_PROFILE, STREAM_PROFILES, GpsNoise, StreamSchedule
from .services.time_services import TimeServices
from .vehicle.battery import HOME_RADIUS_M, Battery
from .vehicle.commander import Commander
from .vehicle.failsafe import BatteryLevel
from .vehicle.geo import GeoOrigin
from .vehicle.navigator import fence_refs
from .vehicle.params import ParamStore
from .vehicle.physics import Kinematics
from .wire.codec import MSG_ID, Codec
from .wire.messages import (
    Address,
    Command,
    CommandAck,
    ExtendedSysState,
    FtpIn,
    Heartbeat,
    HeartbeatOut,
    ParamRequestList,
    ParamRequestRead,
    ParamSet,
    ParamValue,
    Received,
    Send,
    StatusText,
)
from .wire.mission_messages import (
    MissionAckIn,
    MissionClearAll,
    MissionCount,
    MissionItemIn,
    MissionItemReached,
    MissionRequest,
    MissionRequestList,
    MissionSetCurrent,
)
from .wire.modes import MAV_TYPE_GCS, Cmd, FlightMode, LandedState, MavResult, Severity
from .wire.stream_messages import (
    FollowTargetIn,
    HighresImu,
    LogRequestList,
    ManualControlIn,
    PingIn,
    SerialControlIn,
    SetAttitudeTarget,
    SetPositionTargetLocalNed,
    SetupSigning,
    TimesyncIn,
)

# MAVSDK resends an unanswered command 4 times, 0.5 s apart, with identical bytes: copies that
# arrive within this window of the previous copy of an accepted command are the same command,
# ACKed again but not redone. A refused command is evaluated afresh: a client that retries after
# fixing the cause (takeoff denied, arm, takeoff again) must not get the stale refusal.
RETRANSMIT_WINDOW_S = 1.2
# Commands that configure the link rather than fly: a refuse_commands fault leaves them alone.
_LINK_COMMANDS = (Cmd.SET_MESSAGE_INTERVAL, Cmd.REQUEST_MESSAGE, Cmd.REQUEST_AUTOPILOT_CAPABILITIES)
DO_SET_MISSION_CURRENT = 224
_CHARGE_STATE = {BatteryLevel.OK: 1, BatteryLevel.LOW: 2, BatteryLevel.CRITICAL: 3, BatteryLevel.EMERGENCY: 4}
_CHARGING = 7  # MAV_BATTERY_CHARGE_STATE_CHARGING

_HEARTBEAT_ID = MSG_ID[HeartbeatOut]
_EXT_SYS_STATE_ID = MSG_ID[ExtendedSysState]


@dataclass(frozen=True)
class VehicleTruth:
    """The vehicle's true state, for tests and the in-process API (not what telemetry says)."""

    sysid: int
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    relative_alt_m: float
    x_m: float
    y_m: float
    ground_speed_m_s: float
    mode: FlightMode
    armed: bool
    landed_state: LandedState
    battery_percent: float
    battery_swaps: int  # fresh batteries the base service put in (battery.py)
    crashed: bool
    gcs_link_lost: bool
    home_lat_deg: float
    home_lon_deg: float
    home_alt_amsl_m: float
    yaw_deg: float = 0.0  # heading, clockwise from north, -180..180


@dataclass
class _SeenCommand:
    key: bytes
    wall_s: float
    result: MavResult | None  # None: dropped (no ACK)


@dataclass
class VehicleConfig:
    sysid: int
    origin: GeoOrigin
    battery_endurance_s: float = 1200.0
    battery_swap_s: float | None = None  # base service (battery.py): a swap or a charger at home
    battery_charge_s: float | None = None
    gps_noise_m: float = 0.0
    seed: int = 0
    params: dict[str, float] = field(default_factory=dict)
    signing_key: bytes | None = None  # 32 bytes: MAVLink 2 signing on (signing.py)
    stream_profile: str = DEFAULT_STREAM_PROFILE  # telemetry.STREAM_PROFILES: PX4 "onboard" / "normal", "fleet"


class Vehicle:
    def __init__(self, config: VehicleConfig, clock: Clock) -> None:
        self.config = config
        self.sysid = config.sysid
        self.clock = clock
        self.origin = config.origin
        self.params = ParamStore({"MAV_SYS_ID": config.sysid, **config.params})
        self.kin = Kinematics()
        self.battery = Battery(endurance_s=config.battery_endurance_s, swap_s=config.battery_swap_s,
                               charge_s=config.battery_charge_s)
        self.faults = ActiveFaults()
        self.commander = Commander(self.params, self.kin, self.battery, self.origin)
        self.param_server = ParamServer(self.params)
        self.mission_server = MissionServer(self.commander.nav.store)
        self.services = TimeServices(config.sysid, Shell(self.params, config.sysid, lambda: ShellState(
            self.commander.armed, self.commander.mode.name, not self.commander.in_air)))
        self.ftp = FtpServer(self.params, config.sysid)
        self._unix_offset_s = time.time() - clock.wall_s()  # SYSTEM_TIME: unix time = wall clock + offset
        self.codec = Codec(config.sysid, signing_key=config.signing_key, unix_s=self._unix_s())
        self.streams = StreamSchedule(clock.wall_s(), phase_s=config.sysid * 0.0137,
                                      rates_hz=STREAM_PROFILES[config.stream_profile])
        self.noise = GpsNoise(config.gps_noise_m, seed=config.seed * 100003 + config.sysid)
        self.imu_noise = ImuNoise(config.seed, config.sysid)
        self._param_list_to: Address | None = None  # who asked for the list being sent
        self._last_sim_s = clock.sim_s()
        self.last_heartbeat_sent_wall_s: float | None = None
        self._reported_state: tuple[FlightMode, bool, LandedState] | None = None
        self._seen: dict[tuple[int, int, int], _SeenCommand] = {}
        self._handlers: dict[type, Callable[[Received, Address], list[Send]]] = {
            Heartbeat: self._on_heartbeat,
            Command: self._on_command,
            ParamRequestRead: self._on_param_read,
            ParamRequestList: self._on_param_list,
            ParamSet: self._on_param_set,
            MissionCount: self._on_mission,
            MissionItemIn: self._on_mission,
            MissionRequest: self._on_mission,
            MissionRequestList: self._on_mission,
            MissionAckIn: self._on_mission,
            MissionClearAll: self._on_mission,
            MissionSetCurrent: self._on_mission_set_current,
            TimesyncIn: self._on_time_service,
            PingIn: self._on_time_service,
            LogRequestList: self._on_time_service,
            SetPositionTargetLocalNed: self._on_offboard_setpoint,
            SetAttitudeTarget: self._on_offboard_setpoint,
            FollowTargetIn: self._on_manual_control,
            ManualControlIn: self._on_manual_control,
            SetupSigning: self._on_setup_signing,
            FtpIn: self._on_ftp,
            SerialControlIn: self._on_time_service,
        }

    def sync_clock(self) -> None:
        """Forget elapsed time up to now (after the clock was restarted)."""
        self._last_sim_s = self.clock.sim_s()

    # ----- input ----------------------------------------------------------------------------

    def on_datagram(self, datagram: bytes, sender: Address) -> list[Send]:
        if self.faults.uplink_lost(self.clock.sim_s()):
            return []
        sends: list[Send] = []
        self.codec.advance_signing_clock(self._unix_s())
        for received in self.codec.decode_datagram(datagram):
            sends.extend(self.on_message(received, sender))
        return self._transmittable(sends)

    def on_message(self, received: Received, sender: Address) -> list[Send]:
        if received.src_system == self.sysid:
            return []  # our own echo, or an impostor with our sysid
        target = getattr(received.msg, "target_system", 0)
        if target not in (0, self.sysid):
            return []
        handler = self._handlers.get(type(received.msg))
        return handler(received, sender) if handler is not None else []

    def _on_heartbeat(self, received: Received, sender: Address) -> list[Send]:
        msg = received.msg
        assert isinstance(msg, Heartbeat)
        if msg.mav_type == MAV_TYPE_GCS:
            self.commander.on_gcs_heartbeat(self.clock.wall_s())
        return []

    def _on_mission(self, received: Received, sender: Address) -> list[Send]:
        return self.mission_server.on_message(received, sender, self.clock.wall_s())

    def _on_mission_set_current(self, received: Received, sender: Address) -> list[Send]:
        msg = received.msg
        assert isinstance(msg, MissionSetCurrent)
        return self._set_current(msg.seq)

    def _set_current(self, seq: int) -> list[Send]:
        nav = self.commander.nav
        nav.sync(fence_refs(self.commander))
        if not nav.runner.set_current(seq):
            return [Send(StatusText(int(Severity.ERROR), "WPM: MISSION_SET_CURRENT seq out of bounds"), None)]
        return [Send(nav.mission_current(self.commander.mode), None)]

    def _on_offboard_setpoint(self, received: Received, sender: Address) -> list[Send]:
        msg = received.msg
        assert isinstance(msg, SetPositionTargetLocalNed | SetAttitudeTarget)
        if msg.target_component in (0, 1) and not self.faults.refusing(self.clock.sim_s()):
            self.commander.on_offboard_setpoint(msg, self.clock.wall_s())
        return []

    def _on_manual_control(self, received: Received, sender: Address) -> list[Send]:
        """A joystick's MANUAL_CONTROL, or a follow-me beacon's FOLLOW_TARGET (no target field)."""
        msg = received.msg
        if isinstance(msg, FollowTargetIn):
            self.commander.follow.on_message(msg, self.origin, self.clock.wall_s())
        elif isinstance(msg, ManualControlIn) and msg.target in (0, self.sysid):
            self.commander.manual.on_message(msg, self.clock.wall_s(), int(self.params["COM_RC_IN_MODE"]))
        return []

    def _on_setup_signing(self, received: Received, sender: Address) -> list[Send]:
        msg = received.msg
        assert isinstance(msg, SetupSigning)
        # PX4 (message_signing.md): only when disarmed, only addressed to us or broadcast; with a
        # key active the frame got here only if it was signed with that key. No reply exists.
        if msg.target_component in (0, 1) and not self.commander.armed:
            self.codec.set_signing_key(msg.secret_key, self._unix_s(), msg.initial_timestamp)
        return []

    def _unix_s(self) -> float:
        return self._unix_offset_s + self.clock.wall_s()

    def _on_ftp(self, received: Received, sender: Address) -> list[Send]:
        assert isinstance(received.msg, FtpIn)
        src = (received.src_system, received.src_component)
        return [Send(m, sender) for m in self.ftp.on_request(src, received.msg, self.clock.wall_s())]

    def _on_time_service(self, received: Received, sender: Address) -> list[Send]:
        return [Send(m, sender) for m in self.services.on_message(received, self.clock.wall_s())]

    def _on_command(self, received: Received, sender: Address) -> list[Send]:
        cmd = received.msg
        assert isinstance(cmd, Command)
        if cmd.target_component not in (0, 1):
            return []
        result = self._command_result(received, cmd, sender)
        if result is None:
            return []
        sends = [Send(CommandAck(cmd.command, int(result), received.src_system, received.src_component), sender)]
        if result == MavResult.ACCEPTED:
            sends.extend(followups(cmd, sender, self.snapshot))
        return sends + [Send(t, None) for t in self.commander.take_texts()]

    def _command_result(self, received: Received, cmd: Command, sender: Address) -> MavResult | None:
        now_wall_s = self.clock.wall_s()
        source = (received.src_system, received.src_component, cmd.command)
        key = struct.pack("<7dii", *cmd.params, cmd.frame if cmd.frame is not None else -1, cmd.target_system)
        seen = self._seen.get(source)
        if seen is not None and seen.key == key and now_wall_s - seen.wall_s <= RETRANSMIT_WINDOW_S:
            if seen.result == MavResult.ACCEPTED:
                seen.wall_s = now_wall_s
                return seen.result
        result = self._execute(cmd, now_wall_s)
        self._seen[source] = _SeenCommand(key, now_wall_s, result)
        return result

    def _execute(self, cmd: Command, now_wall_s: float) -> MavResult | None:
        if cmd.command in _LINK_COMMANDS:
            return link_command(self.streams, cmd, now_wall_s, self.snapshot)
        if cmd.command == DO_SET_MISSION_CURRENT:
            ok = math.isfinite(cmd.p1) and self.commander.nav.runner.set_current(int(cmd.p1))
            return MavResult.ACCEPTED if ok else MavResult.DENIED
        refusing = self.faults.refusing(self.clock.sim_s())
        if refusing == "no_ack":
            return None
        if refusing == "nack":
            return MavResult.DENIED
        self._see_fix()
        if cmd.command == INJECT_FAILURE:
            return self._inject_failure(cmd)
        return self.commander.handle(cmd)

    def _inject_failure(self, cmd: Command) -> MavResult:
        injection = inject_failure(self.params, cmd)
        if isinstance(injection, MavResult):
            return injection
        if injection.fault is None:
            self.commander.motors_failed = injection.off
        elif injection.off:
            self.inject(Fault(injection.fault, self.sysid, at_s=self.clock.sim_s(), direction=injection.direction))
        else:
            self.faults.clear(injection.fault)
        return MavResult.ACCEPTED

    def _on_param_read(self, received: Received, sender: Address) -> list[Send]:
        assert isinstance(received.msg, ParamRequestRead)
        src = (received.src_system, received.src_component)
        return [Send(v, sender) for v in self.param_server.on_read(received.msg, src)]

    def _on_param_list(self, received: Received, sender: Address) -> list[Send]:
        assert isinstance(received.msg, ParamRequestList)
        self._param_list_to = sender
        return [Send(v, sender) for v in self.param_server.on_list(received.msg)]

    def _on_param_set(self, received: Received, sender: Address) -> list[Send]:
        assert isinstance(received.msg, ParamSet)
        src = (received.src_system, received.src_component)
        # PX4 broadcasts the changed value so every GCS on the link sees it; an error goes to the sender.
        return [Send(v, None if isinstance(v, ParamValue) else sender)
                for v in self.param_server.on_set(received.msg, src)]

    # ----- time -----------------------------------------------------------------------------

    def tick(self) -> list[Send]:
        """Advance to the clock's now; return the streams and status texts that are due."""
        if self.faults.crashed:
            return []
        now_sim_s, now_wall_s = self.clock.sim_s(), self.clock.wall_s()
        dt_s = max(0.0, now_sim_s - self._last_sim_s)
        self._last_sim_s = now_sim_s
        self._see_fix()
        if not self.faults.frozen(now_sim_s):
            self.kin.advance(dt_s, self.commander.setpoint())
        else:
            self.kin.advance(0.0, None)
        self.battery.drain(dt_s, self.commander.armed, self.commander.in_air)
        self.battery.service(dt_s, self._disarmed_at_home())
        self.commander.update(dt_s, now_wall_s)
        sends = [Send(t, None) for t in self.commander.take_texts()]
        sends.extend(self.mission_server.tick(now_wall_s))
        sends.extend(Send(v, self._param_list_to) for v in self.param_server.pump())
        sends.extend(Send(MissionItemReached(seq), None) for seq in self.commander.nav.runner.take_reached())
        due = self.streams.due(now_wall_s)
        due.extend(self._changed_state_messages(due))
        if due:
            self.noise.advance(dt_s)
            snap = self.snapshot()
            for msg_id in due:
                built = BUILDERS[msg_id](snap)
                if isinstance(built, HighresImu):
                    built = self.imu_noise.apply(built)
                if built is not None:
                    sends.append(Send(built, None))
        sends = self._transmittable(sends)
        self.codec.advance_signing_clock(self._unix_s())
        if any(isinstance(s.msg, HeartbeatOut) for s in sends):
            self.last_heartbeat_sent_wall_s = self.clock.wall_s()
        return sends

    def _changed_state_messages(self, due: list[int]) -> list[int]:
        """HEARTBEAT / EXTENDED_SYS_STATE at once when mode, arming or landed state change.

        PX4 waits for the next 1 Hz slot; at a speed factor of 10 that is 10 simulated seconds,
        long enough to hide a whole takeoff from the ground station, so the stub reports changes
        as they happen (the rates stay as scheduled)."""
        c = self.commander
        state = (c.mode, c.armed, c.landed_state)
        if state == self._reported_state:
            return []
        extra = [m for m in (_HEARTBEAT_ID, _EXT_SYS_STATE_ID) if m not in due]
        self._reported_state = state
        return extra

    def _transmittable(self, sends: list[Send]) -> list[Send]:
        if self.faults.downlink_lost(self.clock.sim_s()):
            return []
        return sends

    def _disarmed_at_home(self) -> bool:
        c, s = self.commander, self.kin.state
        return not c.armed and s.on_ground and math.hypot(s.x_m - c.home.x_m, s.y_m - c.home.y_m) <= HOME_RADIUS_M

    # ----- faults ---------------------------------------------------------------------------

    def inject(self, fault: Fault) -> None:
        """Apply a fault; a lasting one runs from fault.at_s (sim seconds) for its duration."""
        now_sim_s = fault.at_s
        if fault.kind == FaultKind.BATTERY:
            assert fault.percent is not None
            self.battery.set_percent(fault.percent)
            self.faults.history.append((now_sim_s, fault))
            return
        self.faults.start(fault, now_sim_s)
        if fault.kind == FaultKind.CRASH:
            self.commander.armed = False
            s = self.kin.state
            s.z_m, s.vx_m_s, s.vy_m_s, s.vz_m_s, s.on_ground = 0.0, 0.0, 0.0, 0.0, True

    # ----- state ----------------------------------------------------------------------------

    def _see_fix(self) -> bool:
        """Whether the vehicle has a GPS fix now; the first one it sees gives it its home, where
        it stands (the spawn point: it cannot arm without one), as PX4's commander does."""
        ok = not self.faults.gps_lost(self.clock.sim_s())
        self.commander.gps_ok = ok
        if ok:
            self.commander.home_valid = True
        return ok

    def snapshot(self) -> Snapshot:
        s = self.kin.state
        c = self.commander
        ex, ey, ez = self.noise.offset_m
        lat, lon, alt = self.origin.to_global(s.x_m + ex, s.y_m + ey, s.z_m + ez)
        home_lat, home_lon, home_alt = self.origin.to_global(c.home.x_m, c.home.y_m, c.home.z_m)
        roll, pitch = self.kin.attitude_rad()
        gps_ok = self._see_fix()
        return Snapshot(
            time_boot_ms=int(self.clock.sim_s() * 1000),
            lat_deg=lat,
            lon_deg=lon,
            alt_amsl_m=alt,
            relative_alt_m=alt - home_alt,
            vn_m_s=s.vy_m_s,
            ve_m_s=s.vx_m_s,
            vd_m_s=-s.vz_m_s,
            roll_rad=roll,
            pitch_rad=pitch,
            yaw_rad=s.yaw_rad,
            custom_mode=c.mode.custom_mode,
            mode_flags=c.mode.base_mode_flags,
            armed=c.armed,
            landed_state=int(c.landed_state),
            battery_remaining=self.battery.remaining,
            battery_voltage_v=self.battery.voltage_v,
            battery_current_a=self.battery.current_a(c.armed, c.in_air),
            battery_consumed_mah=self.battery.consumed_mah,
            battery_charge_state=_CHARGING if self.battery.charging else _CHARGE_STATE[c.battery_level],
            gps_ok=gps_ok,
            armable=gps_ok and c.battery_level < BatteryLevel.CRITICAL,
            home_lat_deg=home_lat,
            home_lon_deg=home_lon,
            home_alt_amsl_m=home_alt,
            sysid=self.sysid,
            home_valid=c.home_valid,
            x_m=s.x_m + ex,
            y_m=s.y_m + ey,
            z_m=s.z_m + ez,
            an_m_s2=s.ay_m_s2,
            ae_m_s2=s.ax_m_s2,
            origin_lat_deg=self.origin.lat_deg,
            origin_lon_deg=self.origin.lon_deg,
            origin_alt_amsl_m=self.origin.alt_amsl_m,
            time_unix_usec=int(self._unix_s() * 1e6),
            mission_current=self.commander.nav.mission_current(c.mode),
        )

    def truth(self) -> VehicleTruth:
        s = self.kin.state
        c = self.commander
        lat, lon, alt = self.origin.to_global(s.x_m, s.y_m, s.z_m)
        home_lat, home_lon, home_alt = self.origin.to_global(c.home.x_m, c.home.y_m, c.home.z_m)
        return VehicleTruth(
            sysid=self.sysid,
            lat_deg=lat,
            lon_deg=lon,
            alt_amsl_m=alt,
            relative_alt_m=s.z_m - c.home.z_m,
            x_m=s.x_m,
            y_m=s.y_m,
            ground_speed_m_s=s.ground_speed_m_s,
            mode=c.mode,
            armed=c.armed,
            landed_state=c.landed_state,
            battery_percent=self.battery.remaining * 100.0,
            battery_swaps=self.battery.swaps,
            crashed=self.faults.crashed,
            gcs_link_lost=c.datalink.lost,
            home_lat_deg=home_lat,
            home_lon_deg=home_lon,
            home_alt_amsl_m=home_alt,
            yaw_deg=math.degrees(s.yaw_rad),
        )
