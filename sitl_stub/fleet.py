"""Fleet: N vehicles, their sockets and one ticker, on the running asyncio loop.

    specs = [VehicleSpec(sysid=1, gcs_port=14540, home_lat_deg=47.3977, home_lon_deg=8.5456,
                         home_alt_amsl_m=488.0)]
    async with Fleet(specs, speed_factor=10) as fleet:
        fleet.inject(1, "link_loss", duration_s=30)
        print(fleet.state(1).mode)

Everything is plain data so a controller can build a fleet from its mission file; the stub
imports nothing from swarmctl.
"""

from __future__ import annotations

import asyncio
import logging
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from .autopilot import Vehicle, VehicleConfig, VehicleTruth
from .clock import ScaledClock
from .faults import Fault, FaultKind, parse_fault
from .mavlink_io import VehicleEndpoint
from .radio import Route
from .radio_link import RADIO_COMPONENT_ID, RadioCounts, RadioMedium, RadioPort, RadioSettings, homes_of
from .services.telemetry import DEFAULT_STREAM_PROFILE, STREAM_PROFILES
from .vehicle.geo import GeoOrigin
from .wire.codec import Codec
from .wire.signing import SIGNING_KEY_LEN

_log = logging.getLogger(__name__)
DEFAULT_HOME = (47.397742, 8.545594, 488.0)  # PX4 SITL's default spawn point
TICK_HZ = 25.0
TICK_SLICE = 10  # vehicles ticked between two looks at the sockets (_tick_forever)


@dataclass(frozen=True)
class VehicleSpec:
    """One vehicle: its MAVLink sysid, the UDP port its GCS listens on, and where it stands."""

    sysid: int
    gcs_port: int
    home_lat_deg: float
    home_lon_deg: float
    home_alt_amsl_m: float
    uav: Any = None  # the mission's name for this vehicle, so faults can say {uav: ...}
    gcs_host: str = "127.0.0.1"
    battery_endurance_s: float = 1200.0
    battery_swap_s: float | None = None  # base service at home (battery.py): a swap, or
    battery_charge_s: float | None = None  # a charger; neither: the battery stays as it landed
    params: Mapping[str, float] = field(default_factory=dict)
    # MAVLink 2 signing key (32 bytes; None: no signing), as PX4 with a key provisioned: signs
    # every frame it sends, drops unsigned / wrongly signed / replayed ones (see signing.py).
    signing_key: bytes | None = field(default=None, repr=False)
    # Default stream rates: "fleet" (trimmed for big fleets) or "onboard" (PX4 SITL's 14540 link).
    stream_profile: str = DEFAULT_STREAM_PROFILE

    def __post_init__(self) -> None:
        if not 1 <= self.sysid <= 250:
            raise ValueError(f"sysid must be 1..250, got {self.sysid}")
        if not 1 <= self.gcs_port <= 65535:
            raise ValueError(f"gcs_port must be 1..65535, got {self.gcs_port}")
        for name in ("home_lat_deg", "home_lon_deg", "home_alt_amsl_m"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite")
        if self.stream_profile not in STREAM_PROFILES:
            raise ValueError(f"stream_profile must be one of {sorted(STREAM_PROFILES)}, got {self.stream_profile!r}")
        if self.signing_key is not None and len(self.signing_key) != SIGNING_KEY_LEN:
            raise ValueError(f"signing_key must be {SIGNING_KEY_LEN} bytes, got {len(self.signing_key)}")


def grid_specs(
    count: int,
    base_port: int = 14540,
    sysid_start: int = 1,
    home: tuple[float, float, float] = DEFAULT_HOME,
    spacing_m: float = 2.0,
    battery_endurance_s: float = 1200.0,
    ports: Sequence[int] | None = None,
    params: Mapping[str, float] | None = None,
) -> list[VehicleSpec]:
    """PX4's multi-vehicle convention: vehicle i has sysid sysid_start+i, GCS port base_port+i
    (or ports[i] when given), and stands spacing_m east of vehicle i-1. `params` changes PX4
    parameter defaults on every vehicle."""
    if ports is not None and len(ports) != count:
        raise ValueError(f"{count} vehicles but {len(ports)} ports")
    origin = GeoOrigin(*home)
    specs = []
    for i in range(count):
        lat, lon, alt = origin.to_global(i * spacing_m, 0.0, 0.0)
        port = base_port + i if ports is None else ports[i]
        specs.append(
            VehicleSpec(
                sysid_start + i, port, lat, lon, alt,
                battery_endurance_s=battery_endurance_s, params=dict(params or {}),
            )
        )
    return specs


class Fleet:
    def __init__(
        self,
        vehicles: Sequence[VehicleSpec],
        *,
        speed_factor: float = 1.0,
        faults: Iterable[Mapping[str, Any] | Fault] = (),
        gps_noise_m: float = 0.0,
        seed: int = 0,
        tick_hz: float = TICK_HZ,
        radio: RadioSettings | Mapping[str, Any] | None = None,
    ) -> None:
        """`radio`: the radio medium between the vehicles and their ground station
        (radio_link.RadioSettings, or a mapping of its fields); None: every datagram arrives."""
        sysids = [s.sysid for s in vehicles]
        if len(set(sysids)) != len(sysids):
            raise ValueError(f"duplicate sysids in fleet: {sysids}")
        ports = [(s.gcs_host, s.gcs_port) for s in vehicles]
        if len(set(ports)) != len(ports):
            raise ValueError("two vehicles share a GCS port: MAVSDK would merge or lose them")
        self.specs = list(vehicles)
        self.clock = ScaledClock(speed_factor)
        self.speed_factor = speed_factor
        self._tick_s = 1.0 / tick_hz
        self.vehicles: dict[int, Vehicle] = {
            s.sysid: Vehicle(
                VehicleConfig(
                    sysid=s.sysid,
                    origin=GeoOrigin(s.home_lat_deg, s.home_lon_deg, s.home_alt_amsl_m),
                    battery_endurance_s=s.battery_endurance_s,
                    battery_swap_s=s.battery_swap_s,
                    battery_charge_s=s.battery_charge_s,
                    gps_noise_m=gps_noise_m,
                    seed=seed,
                    params=dict(s.params),
                    signing_key=s.signing_key,
                    stream_profile=s.stream_profile,
                ),
                self.clock,
            )
            for s in self.specs
        }
        self._sysid_for_uav = {s.uav: s.sysid for s in self.specs if s.uav is not None}
        self._schedule: list[Fault] = []
        for fault in faults:
            self.schedule(fault)
        self._endpoints: dict[int, VehicleEndpoint] = {}
        self._task: asyncio.Task[None] | None = None
        self._tick_failures: set[int] = set()
        settings = RadioSettings.coerce(radio)
        self.radio: RadioMedium | None = None if settings is None else RadioMedium(settings, homes_of(self.specs))
        # the radio's own MAVLink identity: unsigned, as a SiK radio's RADIO_STATUS is
        self._radio_codecs = {s.sysid: Codec(s.sysid, RADIO_COMPONENT_ID) for s in self.specs} if self.radio else {}

    # ----- lifecycle ------------------------------------------------------------------------

    async def start(self) -> None:
        self.clock.restart()
        for vehicle in self.vehicles.values():
            vehicle.sync_clock()
        self._update_radio()
        loop = asyncio.get_running_loop()
        for spec in self.specs:
            gcs = (spec.gcs_host, spec.gcs_port)
            endpoint = await VehicleEndpoint.open(self.vehicles[spec.sysid], gcs)
            if self.radio is not None:
                endpoint.radio = RadioPort(self.radio, spec.sysid, loop)
            self._endpoints[spec.sysid] = endpoint
        self._task = asyncio.create_task(self._run(), name="sitl_stub.fleet")

    async def stop(self) -> None:
        """Stop ticking and close every socket; re-raises what killed the ticker, if it died."""
        task, self._task = self._task, None
        try:
            if task is not None:
                task.cancel()
                try:
                    await task
                except asyncio.CancelledError:
                    pass
        finally:
            for endpoint in self._endpoints.values():
                endpoint.close()
            self._endpoints.clear()

    async def __aenter__(self) -> Fleet:
        await self.start()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.stop()

    async def run_forever(self) -> None:
        assert self._task is not None, "start() first"
        await self._task

    @property
    def running(self) -> bool:
        """Started, not stopped, and the ticker has not died."""
        return self._task is not None and not self._task.done()

    async def _run(self) -> None:
        try:
            await self._tick_forever()
        except Exception:
            # Nothing else would tell: the vehicles just fall silent. (pytest_plugin fails the test.)
            _log.exception("sitl_stub: the fleet's ticker stopped; no vehicle moves or streams any more")
            raise

    async def _tick_forever(self) -> None:
        loop = asyncio.get_running_loop()
        next_s = loop.time()
        while True:
            self._apply_due_faults()
            self._update_radio()
            for i, (sysid, vehicle) in enumerate(self.vehicles.items()):
                if i and i % TICK_SLICE == 0:
                    # the datagrams that came meanwhile first: each PX4 answers on its own CPU,
                    # not after a whole fleet's tick (83 vehicles: 12 ms here, 2026-12-25)
                    await asyncio.sleep(0)
                endpoint = self._endpoints.get(sysid)
                try:
                    sends = vehicle.tick()
                except Exception:  # noqa: BLE001 - a bug in one vehicle must not ground the fleet
                    if sysid not in self._tick_failures:
                        _log.exception("sitl_stub: vehicle %d tick failed (further failures not logged)", sysid)
                    self._tick_failures.add(sysid)
                    continue
                if endpoint is not None:
                    endpoint.send(sends)
            self._send_radio_status(loop.time())
            next_s += self._tick_s
            now_s = loop.time()
            if next_s < now_s:
                next_s = now_s  # overloaded: do not try to catch up with a burst
            await asyncio.sleep(next_s - now_s)

    def _update_radio(self) -> None:
        if self.radio is None:
            return
        # a crashed vehicle's radio is dead: it relays nothing any more
        self.radio.update({
            sysid: v.origin.to_global(v.kin.state.x_m, v.kin.state.y_m, v.kin.state.z_m)
            for sysid, v in self.vehicles.items() if not v.faults.crashed
        })

    def _send_radio_status(self, now_wall_s: float) -> None:
        if self.radio is None:
            return
        for sysid, endpoint in self._endpoints.items():
            port = endpoint.radio
            status = self.radio.radio_status(sysid, now_wall_s, port.txbuf_percent() if port else 100)
            if status is not None:
                endpoint.send_at_base(self._radio_codecs[sysid].encode(status))

    # ----- state ----------------------------------------------------------------------------

    def radio_counts(self) -> dict[int, RadioCounts]:
        """Per vehicle, what the radio medium delivered and dropped each way ({} without a medium)."""
        return {} if self.radio is None else {k: c.copy() for k, c in self.radio.counts.items()}

    def radio_route(self, sysid: int) -> Route | None:
        """The vehicle's path of radios to the base (hops, delivery chance), None when not
        joined (or no medium)."""
        return None if self.radio is None else self.radio.route(sysid)

    @property
    def sysids(self) -> list[int]:
        return [s.sysid for s in self.specs]

    def mission_time_s(self) -> float:
        """Simulated seconds since the fleet started (the clock fault at_s counts in)."""
        return self.clock.sim_s()

    def vehicle(self, sysid: int) -> Vehicle:
        return self.vehicles[sysid]

    def state(self, sysid: int) -> VehicleTruth:
        return self.vehicles[sysid].truth()

    def states(self) -> list[VehicleTruth]:
        return [v.truth() for v in self.vehicles.values()]

    def gcs_heard(self, sysid: int) -> bool:
        """Has the vehicle heard a ground station's HEARTBEAT yet? PX4 watches only a data link
        it once had: before that, silence (or a link_loss fault) triggers no failsafe."""
        return self.vehicles[sysid].commander.datalink.last_heartbeat_wall_s is not None

    def local_address(self, sysid: int) -> tuple[str, int]:
        """The vehicle's own UDP address (where a `udpout` client can send)."""
        return self._endpoints[sysid].local_address

    # ----- faults ---------------------------------------------------------------------------

    def inject(
        self,
        sysid: int,
        kind: str | FaultKind,
        *,
        duration_s: float | None = None,
        percent: float | None = None,
        direction: str = "both",
        mode: str = "nack",
    ) -> Fault:
        """Start a fault now. duration_s is in mission (simulated) seconds; None lasts until clear()."""
        fault = Fault(
            FaultKind(kind), sysid, self.clock.sim_s(),
            duration_s=duration_s, percent=percent, direction=direction, mode=mode,
        )
        self._vehicle_for(fault).inject(fault)
        return fault

    def schedule(self, fault: Mapping[str, Any] | Fault) -> Fault:
        """Queue a fault for its at_s (mission seconds from fleet start); plain dicts accepted."""
        parsed = fault if isinstance(fault, Fault) else parse_fault(fault, self._sysid_for_uav)
        self._vehicle_for(parsed)
        self._schedule.append(parsed)
        self._schedule.sort(key=lambda f: f.at_s)
        return parsed

    def clear(self, sysid: int, kind: str | FaultKind) -> None:
        self.vehicles[sysid].faults.clear(FaultKind(kind))

    def _vehicle_for(self, fault: Fault) -> Vehicle:
        if fault.sysid not in self.vehicles:
            raise ValueError(f"fault for sysid {fault.sysid}, which is not in the fleet {self.sysids}")
        return self.vehicles[fault.sysid]

    def _apply_due_faults(self) -> None:
        now_s = self.clock.sim_s()
        while self._schedule and self._schedule[0].at_s <= now_s:
            fault = self._schedule.pop(0)
            # Vehicle.inject counts a lasting fault's duration from its at_s, not from this tick.
            self.vehicles[fault.sysid].inject(fault)
