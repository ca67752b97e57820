"""Hostile traffic on the UAVs' ports, against the real controller, real MAVSDK and the stub:
an impostor with a UAV's own sysid (heartbeats, forged refusals, impossible positions) and a
flood of made-up systems on another UAV's port. Nobody may be taken out, no command may reach
the impostor, and both are reported in the log."""

from __future__ import annotations

import asyncio
import random

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from swarmctl.control import events as ev
from swarmctl.control.mavlink.census import udp_listen_address

from ..harness import check_log, flight, make_mission
from .test_flight import _rounds_done, _run_with

pytestmark = [pytest.mark.slow, pytest.mark.timeout(240)]


class Attacker(asyncio.DatagramProtocol):
    def __init__(self) -> None:
        self.received: list[str] = []
        self.transport: asyncio.DatagramTransport | None = None

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        self.transport = transport  # type: ignore[assignment]

    def datagram_received(self, data: bytes, addr: tuple[str | bytes | int, ...]) -> None:
        parser = mavlink2.MAVLink(None)
        parser.robust_parsing = True
        for m in parser.parse_buffer(data) or []:
            self.received.append(m.get_type())


async def attacker() -> Attacker:
    loop = asyncio.get_running_loop()
    _, proto = await loop.create_datagram_endpoint(Attacker, local_addr=("127.0.0.1", 0))
    return proto


async def impersonate(a: Attacker, port: int, sysid: int, stop: asyncio.Event) -> None:
    mav = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=1)
    assert a.transport is not None
    while not stop.is_set():
        for m in (mav.heartbeat_encode(2, 12, 129, 50593792, 4),
                  mav.command_ack_encode(192, 2), mav.command_ack_encode(176, 2),  # forged DENIED
                  mav.global_position_int_encode(0, 2147483647, 89463000, 50000, 10000, 0, 0, 0, 0)):
            a.transport.sendto(bytes(m.pack(mav)), ("127.0.0.1", port))
        await asyncio.sleep(0.05)


async def flood(a: Attacker, port: int, stop: asyncio.Event, per_burst: int = 200) -> int:
    rng = random.Random(7)
    sent = 0
    assert a.transport is not None
    while not stop.is_set():
        for _ in range(per_burst):
            mav = mavlink2.MAVLink(None, srcSystem=rng.randint(1, 250), srcComponent=1)
            m = mav.heartbeat_encode(2, 12, 129, 0, 4) if rng.random() < 0.5 else \
                mav.global_position_int_encode(0, rng.randint(-900_000_000, 900_000_000), 0, 0, 0, 0, 0, 0, 0)
            a.transport.sendto(bytes(m.pack(mav)), ("127.0.0.1", port))
            sent += 1
        await asyncio.sleep(0.02)  # ~10k frames/s: as much as this 2-core machine can send beside the flight
    return sent


async def test_an_impostor_and_a_flood_take_nobody_out_and_are_reported(tmp_path):
    mission = make_mission(4, coverage={"beta": 1.0, "min_visits": 3})
    port = {u.id: udp_listen_address(u.url)[1] for u in mission.uavs}  # type: ignore[index]
    spoofer, flooder = await attacker(), await attacker()
    stop = asyncio.Event()
    sent: dict[str, int] = {}
    # radio medium off: the flood fills the medium's bounded queues (512 datagrams a vehicle and
    # direction), which would drop the genuine traffic too; this test is about signing
    async with flight(mission, tmp_path, radio=False) as (fleet, swarm):
        async def operator(seen):  # type: ignore[no-untyped-def]
            await _rounds_done(seen, 1)
            tasks = [asyncio.ensure_future(impersonate(spoofer, port["uav1"], 1, stop)),
                     asyncio.ensure_future(flood(flooder, port["uav3"], stop))]
            try:
                await _rounds_done(seen, len([e for e in seen if isinstance(e, ev.RoundCompleted)]) + 3)
            finally:  # also when the run ends first and this operator is cancelled: a flood left
                stop.set()  # running would hit whichever test leases uav3's port next
                _, n = await asyncio.gather(*tasks)
            sent["flood"] = n

        summary, seen = await _run_with(swarm, operator)
    for a in (spoofer, flooder):
        assert a.transport is not None
        a.transport.close()
    recs = check_log(tmp_path / "run.jsonl", mission)
    missing = [e for e in seen if isinstance(e, ev.UavStateChanged) and e.new == "missing"]
    assert missing == [], missing
    assert summary.covered and set(summary.landed) == set(mission.uav_ids)
    assert not [t for t in spoofer.received if t.startswith("COMMAND")], "a command reached the impostor"
    events = [r for r in recs if r["type"] == "event"]
    assert any(r["kind"] == "link_foreign_source" and r["uav"] == "uav1" for r in events)
    flooded = sum(r["dropped"] for r in events if r["kind"] == "link_foreign_source" and r["uav"] == "uav3")
    assert sent["flood"] > 1000 and flooded > 0
    # no impossible position reached the log: every sample is inside the map's neighbourhood
    for s in (r for r in recs if r["type"] == "sample"):
        assert -100 < s["x_m"] < 120 and -100 < s["y_m"] < 120, s


async def test_a_signed_swarm_flies_and_drops_what_the_key_did_not_sign(tmp_path):
    key = tmp_path / "swarm.key"
    key.write_text(bytes(range(100, 132)).hex())
    mission = make_mission(3, coverage={"beta": 1.0, "min_visits": 1}, safety={"signing_key_file": str(key)})
    port = {u.id: udp_listen_address(u.url)[1] for u in mission.uavs}  # type: ignore[index]
    impostor = await attacker()
    stop = asyncio.Event()
    async with flight(mission, tmp_path) as (fleet, swarm):
        async def operator(seen):  # type: ignore[no-untyped-def]
            await _rounds_done(seen, 1)
            task = asyncio.ensure_future(impersonate(impostor, port["uav2"], 2, stop))
            try:
                await _rounds_done(seen, 3)
            finally:
                stop.set()
                await task

        summary, seen = await _run_with(swarm, operator)
    assert impostor.transport is not None
    impostor.transport.close()
    assert summary.covered and set(summary.landed) == set(mission.uav_ids)
    assert not [e for e in seen if isinstance(e, ev.UavStateChanged) and e.new == "missing"]
    assert not [t for t in impostor.received if t.startswith("COMMAND")]
    recs = check_log(tmp_path / "run.jsonl", mission)
    assert any(r["type"] == "event" and r["kind"] == "link_foreign_source" for r in recs)
