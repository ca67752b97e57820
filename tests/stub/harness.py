"""A vehicle without sockets, driven by a fake clock: the in-memory pair for fast unit tests."""

from __future__ import annotations

import math

from sitl_stub.autopilot import Vehicle, VehicleConfig
from sitl_stub.clock import FakeClock
from sitl_stub.vehicle.geo import GeoOrigin
from sitl_stub.wire.messages import Command, CommandAck, Heartbeat, Received, Send, StatusText
from sitl_stub.wire.modes import MAV_TYPE_GCS, Cmd

GCS = ("127.0.0.1", 50000)
NAN = math.nan
ORIGIN = GeoOrigin(47.397742, 8.545594, 488.0)


class Harness:
    def __init__(
        self, speed_factor: float = 1.0, sysid: int = 1, gcs_heartbeats: bool = True, **config: object
    ) -> None:
        self.clock = FakeClock(speed_factor)
        self.vehicle = Vehicle(VehicleConfig(sysid=sysid, origin=ORIGIN, **config), self.clock)  # type: ignore[arg-type]
        self.sysid = sysid
        self.gcs_heartbeats = gcs_heartbeats
        self.sent: list[Send] = []
        self._next_heartbeat_s = 0.0
        self.sticks: object | None = None  # a ManualControlIn sent every tick while set (a joystick)

    # ----- time -----

    def run(self, sim_s: float, tick_wall_s: float = 0.04) -> None:
        """Advance `sim_s` simulated seconds in ticks of `tick_wall_s` wall seconds."""
        end_s = self.clock.sim_s() + sim_s
        while self.clock.sim_s() < end_s - 1e-9:
            self.clock.advance(tick_wall_s)
            if self.gcs_heartbeats and self.clock.wall_s() >= self._next_heartbeat_s:
                self._next_heartbeat_s = self.clock.wall_s() + 1.0
                self.deliver(Heartbeat(MAV_TYPE_GCS, 8, 0, 0, 4))
            if self.sticks is not None:
                self.deliver(self.sticks)
            self.sent.extend(self.vehicle.tick())

    def run_until(self, predicate, max_sim_s: float, tick_wall_s: float = 0.04) -> float:  # type: ignore[no-untyped-def]
        start_s = self.clock.sim_s()
        while not predicate():
            if self.clock.sim_s() - start_s > max_sim_s:
                raise AssertionError(f"condition not reached within {max_sim_s} simulated s")
            self.run(tick_wall_s * self.clock.speed_factor, tick_wall_s)
        return self.clock.sim_s() - start_s

    # ----- messages -----

    def deliver(self, msg: object, src: tuple[int, int] = (245, 190)) -> list[Send]:
        sends = self.vehicle.on_message(Received(src[0], src[1], msg), GCS)  # type: ignore[arg-type]
        self.sent.extend(sends)
        return sends

    def command(self, command: int, *params: float, target: int | None = None, frame: int | None = None) -> int | None:
        """Send a COMMAND_LONG (or COMMAND_INT when `frame` is given); the ACK result or None."""
        p = list(params) + [NAN] * (7 - len(params))
        cmd = Command(self.sysid if target is None else target, 1, int(command), *p, frame=frame)
        acks = [s.msg for s in self.deliver(cmd) if isinstance(s.msg, CommandAck)]
        return acks[0].result if acks else None

    def arm(self) -> int | None:
        return self.command(Cmd.COMPONENT_ARM_DISARM, 1)

    def takeoff_to(self, alt_m: float) -> None:
        self.vehicle.params.set("MIS_TAKEOFF_ALT", alt_m)
        assert self.arm() == 0
        assert self.command(Cmd.NAV_TAKEOFF) == 0
        self.run_until(lambda: self.truth.mode.name == "HOLD" and self.truth.relative_alt_m > alt_m - 0.01, 60)

    def reposition(self, north_m: float, east_m: float, alt_rel_m: float) -> int | None:
        lat, lon, alt = ORIGIN.to_global(east_m, north_m, alt_rel_m)
        return self.command(Cmd.DO_REPOSITION, -1, 1, 0, NAN, lat, lon, alt, frame=0)

    @property
    def truth(self):  # type: ignore[no-untyped-def]
        return self.vehicle.truth()

    def texts(self) -> list[str]:
        return [s.msg.text for s in self.sent if isinstance(s.msg, StatusText)]
