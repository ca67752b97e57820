"""The vehicle's state as the streams report it, taken once per tick (`Vehicle.snapshot`).

Its own module so the message builders (`telemetry.py`, `telemetry_local.py`) and the requests
that answer with them (`requests.py`) share it without importing each other.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..wire.mission_messages import MissionCurrent


@dataclass(frozen=True)
class Snapshot:
    """Everything the streams report, taken once per tick."""

    time_boot_ms: int
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    relative_alt_m: float
    vn_m_s: float
    ve_m_s: float
    vd_m_s: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    custom_mode: int
    mode_flags: int
    armed: bool
    landed_state: int
    battery_remaining: float
    battery_voltage_v: float
    battery_current_a: float
    battery_consumed_mah: float
    battery_charge_state: int
    gps_ok: bool
    armable: bool
    home_lat_deg: float
    home_lon_deg: float
    home_alt_amsl_m: float
    sysid: int
    home_valid: bool = True  # False: no GPS fix yet since boot, so no home and no HOME_POSITION
    x_m: float = 0.0  # local east, north, up from the spawn point
    y_m: float = 0.0
    z_m: float = 0.0
    an_m_s2: float = 0.0
    ae_m_s2: float = 0.0
    origin_lat_deg: float = 0.0
    origin_lon_deg: float = 0.0
    origin_alt_amsl_m: float = 0.0
    time_unix_usec: int = 0
    mission_current: MissionCurrent | None = None
