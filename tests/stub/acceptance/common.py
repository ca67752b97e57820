"""What every acceptance script starts with, as MAVSDK's 4.x asyncio examples do."""

from __future__ import annotations

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk


async def connect(url: str) -> tuple[Mavsdk, object]:
    drone = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    await drone.add_any_connection(url)
    print("Waiting for drone to connect...")
    system = await drone.first_autopilot(10.0)
    if system is None:
        drone.destroy()
        raise RuntimeError(f"no autopilot on {url}")
    print("-- Connected to drone!")
    return drone, system
