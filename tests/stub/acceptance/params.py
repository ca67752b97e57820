"""Read and write parameters (MAVSDK example `params`)."""

from __future__ import annotations

from mavsdk.asyncio.plugins.param import ParamAsync

from tests.stub.acceptance.common import connect


async def run(url: str) -> None:
    drone, system = await connect(url)
    try:
        param = ParamAsync(system)
        all_params = await param.get_all_params()
        names = {p.name for p in all_params.int_params} | {p.name for p in all_params.float_params}
        assert {"MIS_TAKEOFF_ALT", "COM_DL_LOSS_T", "NAV_DLL_ACT"} <= names
        await param.set_param_float("MPC_XY_CRUISE", 7.0)
        assert await param.get_param_float("MPC_XY_CRUISE") == 7.0
        await param.set_param_int("NAV_DLL_ACT", 2)
        assert await param.get_param_int("NAV_DLL_ACT") == 2
    finally:
        drone.destroy()
