"""A vehicle's position fix read off the wire, from its GLOBAL_POSITION_INT frame, by its guard.

At 250 UAVs the fixes are 2,500 of the ~3,600 frames a second the vehicles send, and each one
MAVSDK takes in costs its threads CPU for a getter nothing here needs to call: with the fixes
kept from it, MAVSDK's threads took 10.6-10.8 % of a core in rounds instead of 15.7-16.8, and
the controller 33.4-35.7 % instead of 40.6-43.8 (BENCHMARKS.md, "Positions read at the guard").
The guard sees every frame anyway, so it reads the fix itself (1.8 us a frame) and, unless a
ground station mirrors the link through MAVSDK, does not pass the frame on: nothing MAVSDK does
for the shell needs it (its state getters come from other messages, telemetry.STATE_GETTERS; the
gotos go out quietly, quiet.py). The values are MAVSDK's own conversion (telemetry_impl
process_global_position_int): degrees * 1e7, millimetres.

A frame is believed only with a good checksum (X.25 with the message's CRC_EXTRA, as MAVSDK and
PX4 check it) and the message's full length once MAVLink 2's trailing zero bytes are put back.
"""

from __future__ import annotations

import struct

from pymavlink.generator.mavcrc import x25crc

__all__ = ["GLOBAL_POSITION_INT", "Fix", "read_fix"]

GLOBAL_POSITION_INT = 33
_CRC_EXTRA = bytes([104])  # GLOBAL_POSITION_INT's, from common.xml
_LEN = 28
_BODY = struct.Struct("<Iiiii")  # time_boot_ms, lat, lon, alt (mm AMSL), relative_alt (mm); velocities after
Fix = tuple[float, float, float, float]  # lat_deg, lon_deg, alt_amsl_m, rel_alt_m


def read_fix(raw: bytes) -> Fix | None:
    """The fix in one whole MAVLink 1 or 2 GLOBAL_POSITION_INT frame, or None when its checksum
    fails or it is not one."""
    if raw and raw[0] == 0xFD and len(raw) >= 12:
        length, start = raw[1], 10
        msgid = raw[7] | raw[8] << 8 | raw[9] << 16
    elif raw and raw[0] == 0xFE and len(raw) >= 8:
        length, start, msgid = raw[1], 6, raw[5]
    else:
        return None
    end = start + length
    if msgid != GLOBAL_POSITION_INT or length > _LEN or len(raw) < end + 2:
        return None
    if x25crc(raw[1:end] + _CRC_EXTRA).crc != raw[end] | raw[end + 1] << 8:
        return None
    payload = raw[start:end]
    if len(payload) < _LEN:
        payload += bytes(_LEN - len(payload))  # MAVLink 2 trims trailing zeros
    _, lat, lon, alt_mm, rel_mm = _BODY.unpack_from(payload)
    return lat * 1e-7, lon * 1e-7, alt_mm * 1e-3, rel_mm * 1e-3
