"""The fleet's tick hands the loop back between slices of its vehicles: a datagram that comes
while a big fleet ticks is answered within a slice, as each PX4 answers on its own CPU, not
after every other vehicle's tick (83 vehicles a stub process took 12 ms a tick, 2026-12-25)."""

from __future__ import annotations

import asyncio

from sitl_stub.fleet import TICK_SLICE, Fleet, grid_specs


def test_what_comes_during_a_tick_is_served_within_one_slice_and_every_vehicle_still_ticks_once() -> None:
    n = 3 * TICK_SLICE + 1
    fleet = Fleet(grid_specs(n, base_port=20000))
    log: list[object] = []
    first_pass_done = asyncio.Event()

    def ticker(sysid: int, tick):  # type: ignore[no-untyped-def]
        def tick_and_note():  # type: ignore[no-untyped-def]
            log.append(sysid)
            if sysid == 1 and "served" not in log:
                # a datagram arriving now: the loop's next turn serves it
                asyncio.get_running_loop().call_soon(log.append, "served")
            if sysid == n:
                first_pass_done.set()
            return tick()
        return tick_and_note

    for sysid, vehicle in fleet.vehicles.items():
        vehicle.tick = ticker(sysid, vehicle.tick)  # type: ignore[method-assign]

    async def run() -> None:
        task = asyncio.create_task(fleet._tick_forever())
        await asyncio.wait_for(first_pass_done.wait(), 10.0)
        task.cancel()

    asyncio.run(run())
    first_pass = log[:log.index(n) + 1]
    # served before the second slice's first vehicle, not after the last of the fleet
    assert first_pass.index("served") == TICK_SLICE  # after vehicles 1..TICK_SLICE
    assert [v for v in first_pass if v != "served"] == list(range(1, n + 1))
