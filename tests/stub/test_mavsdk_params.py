"""PX4's whole parameter set through the real mavsdk param plugin: a full download ends with every
parameter of the generated table, and PX4-only names (the stub reads none of them) answer with the
defaults a SITL gz_x500 reports, read and set like any other."""

from __future__ import annotations

import asyncio

from sitl_stub.pytest_plugin import StubFactory
from sitl_stub.vehicle.param_table import PX4_PARAMS
from tests.stub.mavsdk_helpers import bounded, ground_station


async def test_mavsdk_get_all_params_downloads_the_whole_px4_set(px4_stub: StubFactory) -> None:
    stub = px4_stub()
    async with ground_station(stub.ports) as (_, drones):
        loop = asyncio.get_running_loop()
        start_s = loop.time()
        everything = await bounded(drones[1].param.get_all_params(), 30.0)
        took_s = loop.time() - start_s
        names = {p.name for p in everything.int_params} | {p.name for p in everything.float_params}
        assert len(PX4_PARAMS) > 1000 and names == {p.name for p in PX4_PARAMS}
        assert took_s < 10.0, f"full list took {took_s:.1f} s"


async def test_mavsdk_reads_and_sets_px4_only_parameters(px4_stub: StubFactory) -> None:
    stub = px4_stub()
    async with ground_station(stub.ports) as (_, drones):
        param = drones[1].param
        assert await bounded(param.get_param_int("EKF2_GPS_CTRL")) == 7
        assert await bounded(param.get_param_int("SDLOG_MODE")) == 1  # SITL's rcS (definition: 0)
        assert await bounded(param.get_param_int("CAL_ACC0_ID")) == 1310988  # rcS: the simulated IMU
        assert await bounded(param.get_param_float("FLW_TGT_HT")) == 8.0
        await bounded(param.set_param_int("SDLOG_MODE", 2))
        assert await bounded(param.get_param_int("SDLOG_MODE")) == 2
        assert stub.call(lambda fleet: fleet.vehicle(1).params["SDLOG_MODE"]) == 2
