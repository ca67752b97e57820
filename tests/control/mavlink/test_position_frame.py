"""The guard's own reading of GLOBAL_POSITION_INT: the values MAVSDK would give, only from a whole
frame with a good checksum, in MAVLink 2 (trailing zeros trimmed) and MAVLink 1."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v10 import common as mavlink1
from pymavlink.dialects.v20 import common as mavlink2

from swarmctl.control.mavlink.position import read_fix


def _gpi(mav: object, lat: int, lon: int, alt_mm: int, rel_mm: int, vx: int = 0) -> bytes:
    msg = mav.global_position_int_encode(1234, lat, lon, alt_mm, rel_mm, vx, 0, 0, 0)  # type: ignore[attr-defined]
    return bytes(msg.pack(mav))


@pytest.mark.parametrize("dialect", [mavlink2, mavlink1], ids=["mavlink2", "mavlink1"])
def test_a_fix_reads_as_mavsdk_converts_it(dialect: object) -> None:
    mav = dialect.MAVLink(None, srcSystem=7, srcComponent=1)  # type: ignore[attr-defined]
    raw = _gpi(mav, 444056000, -89463001, 50_250, -1_500, vx=-3)
    lat, lon, alt, rel = read_fix(raw)  # type: ignore[misc]
    assert lat == pytest.approx(44.4056, abs=1e-9) and lon == pytest.approx(-8.9463001, abs=1e-9)
    assert alt == pytest.approx(50.25) and rel == pytest.approx(-1.5)


def test_mavlink2s_trimmed_zeros_are_put_back() -> None:
    mav = mavlink2.MAVLink(None, srcSystem=7, srcComponent=1)
    raw = _gpi(mav, 444056000, 89463000, 0, 0)  # relative_alt, the velocities and heading zero: trimmed
    assert raw[1] < 28
    assert read_fix(raw) == pytest.approx((44.4056, 8.9463, 0.0, 0.0))


def test_a_bad_checksum_a_torn_frame_or_another_message_is_no_fix() -> None:
    mav = mavlink2.MAVLink(None, srcSystem=7, srcComponent=1)
    raw = bytearray(_gpi(mav, 444056000, 89463000, 50_000, 0))
    good = bytes(raw)
    raw[14] ^= 0x01  # one bit of the latitude
    assert read_fix(good) is not None and read_fix(bytes(raw)) is None
    assert read_fix(good[:-1]) is None and read_fix(b"") is None and read_fix(b"\xfd") is None
    heartbeat = bytes(mav.heartbeat_encode(2, 12, 0, 0, 4).pack(mav))
    assert read_fix(heartbeat) is None
