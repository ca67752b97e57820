"""What the decisions observe of a vehicle: the latest known state, in our own types. The shell's
links fill it (`control.link.UavLink.telemetry`); the decisions only read it, so the type is theirs."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Telemetry"]


@dataclass(frozen=True)
class Telemetry:
    """The latest known state of a vehicle. `*_t_s` are controller clock times of receipt."""

    connected: bool = False
    lat_deg: float | None = None
    lon_deg: float | None = None
    alt_amsl_m: float | None = None
    rel_alt_m: float | None = None  # height above home (PX4: barometric, precise; AMSL is GPS, metres off)
    home_lat_deg: float | None = None  # HOME_POSITION: where it took off (or will)
    home_lon_deg: float | None = None
    home_alt_amsl_m: float | None = None
    position_t_s: float | None = None
    armed: bool = False
    in_air: bool = False
    landed_state: str = "unknown"  # on_ground, taking_off, in_air, landing, unknown
    flight_mode: str = "unknown"  # hold, mission, return_to_launch, land, takeoff, ...
    battery_percent: float | None = None
    health_ok: bool = False
    connected_t_s: float | None = None  # when `connected` last changed
    refused_fixes: int = 0  # position fixes not believed (out of range, impossible jumps)
    position_fixes: int = 0  # position fixes believed: their count over time is the stream's rate
    # when the vehicle's last HEARTBEAT went past its guard to MAVSDK (None: no guard, or none yet):
    # with `connected` False it tells a silent vehicle from a link MAVSDK lost on its own side
    heartbeat_t_s: float | None = None
