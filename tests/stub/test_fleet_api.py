"""The in-process Fleet API: specs, validation, scheduled faults in mission seconds."""

from __future__ import annotations

import asyncio

import pytest

from sitl_stub import Fault, FaultKind, Fleet, FlightMode, VehicleSpec, grid_specs, parse_fault
from tests.stub.mavsdk_helpers import wait_until


def test_grid_specs_follow_px4_multi_vehicle_convention() -> None:
    specs = grid_specs(3, base_port=14540, sysid_start=5, spacing_m=10.0)
    assert [(s.sysid, s.gcs_port) for s in specs] == [(5, 14540), (6, 14541), (7, 14542)]
    assert specs[1].home_lon_deg > specs[0].home_lon_deg and specs[1].home_lat_deg == specs[0].home_lat_deg


def test_fleet_rejects_duplicate_sysids_and_shared_ports() -> None:
    a = VehicleSpec(1, 20001, 47.0, 8.0, 400.0)
    with pytest.raises(ValueError, match="duplicate sysid"):
        Fleet([a, VehicleSpec(1, 20002, 47.0, 8.0, 400.0)])
    with pytest.raises(ValueError, match="share a GCS port"):
        Fleet([a, VehicleSpec(2, 20001, 47.0, 8.0, 400.0)])
    with pytest.raises(ValueError):
        VehicleSpec(0, 20001, 47.0, 8.0, 400.0)


def test_fault_parsing_by_uav_and_validation() -> None:
    fault = parse_fault({"uav": "u2", "at_s": 30, "kind": "battery", "percent": 12}, {"u2": 7})
    assert fault == Fault(FaultKind.BATTERY, 7, at_s=30.0, percent=12.0)
    # A mission file's fault as pydantic dumps it: unset fields present as None.
    dumped = {
        "uav": "u2", "at_s": 5.0, "kind": "link_loss", "duration_s": 0.0, "percent": None,
        "direction": "uplink", "mode": "nack",
    }
    assert parse_fault(dumped, {"u2": 7}).direction == "uplink"
    with pytest.raises(ValueError, match="kind must be one of"):
        parse_fault({"sysid": 1, "kind": "meteor"}, {})
    with pytest.raises(ValueError, match="not in the fleet"):
        parse_fault({"uav": "nope", "kind": "crash"}, {"u2": 7})
    with pytest.raises(ValueError, match="percent"):
        parse_fault({"sysid": 1, "kind": "battery"}, {})
    with pytest.raises(ValueError, match="unknown fault field"):
        parse_fault({"sysid": 1, "kind": "crash", "when": 3}, {})
    with pytest.raises(ValueError, match="direction"):
        parse_fault({"sysid": 1, "kind": "link_loss", "direction": "sideways"}, {})


async def test_scheduled_faults_fire_at_mission_seconds(udp_ports) -> None:
    ports = udp_ports(3)
    specs = [VehicleSpec(i + 1, p, 47.3977, 8.5456 + i * 1e-4, 488.0, uav=f"u{i}") for i, p in enumerate(ports)]
    faults = [
        {"uav": "u0", "at_s": 20, "kind": "battery", "percent": 40},
        {"uav": "u1", "at_s": 20, "kind": "crash"},
        {"sysid": 3, "at_s": 10, "kind": "gps_loss", "duration_s": 20},
    ]
    async with Fleet(specs, speed_factor=20.0, faults=faults) as fleet:
        await asyncio.sleep(0.3)  # 6 mission s
        assert fleet.state(1).battery_percent == 100.0 and not fleet.state(2).crashed
        await wait_until(lambda: fleet.vehicle(3).faults.gps_lost(fleet.mission_time_s()), 1.0, "gps loss at 10 s")
        await wait_until(lambda: fleet.state(2).crashed, 1.0, "crash at 20 s")
        assert fleet.mission_time_s() >= 20.0
        assert fleet.state(1).battery_percent == pytest.approx(40.0)
        # gps_loss lasts 20 mission s from its at_s = 10: over by 30.
        await wait_until(lambda: not fleet.vehicle(3).faults.gps_lost(fleet.mission_time_s()), 1.5, "gps back at 30 s")
        assert fleet.mission_time_s() >= 30.0


async def test_inject_and_clear_now(udp_ports) -> None:
    port = udp_ports(1)[0]
    async with Fleet(grid_specs(1, ports=[port]), speed_factor=10.0) as fleet:
        fault = fleet.inject(1, "freeze")
        assert fault.duration_s is None and fleet.vehicle(1).faults.frozen(fleet.mission_time_s() + 1e6)
        fleet.clear(1, "freeze")
        assert not fleet.vehicle(1).faults.frozen(fleet.mission_time_s())
        with pytest.raises(ValueError):
            fleet.inject(99, "crash")
        assert fleet.state(1).mode == FlightMode.HOLD


async def test_mission_time_counts_from_start_not_creation(udp_ports) -> None:
    port = udp_ports(1)[0]
    fleet = Fleet(grid_specs(1, ports=[port]), speed_factor=20.0, faults=[{"sysid": 1, "at_s": 4.0, "kind": "crash"}])
    await asyncio.sleep(0.5)  # 10 mission s, had the clock started at creation
    async with fleet:
        await asyncio.sleep(0.05)
        assert fleet.mission_time_s() < 2.0 and not fleet.state(1).crashed
        await wait_until(lambda: fleet.state(1).crashed, 1.0, "crash at 4 mission s")
