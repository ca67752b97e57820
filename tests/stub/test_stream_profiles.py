"""Stream rates: PX4 SITL's onboard-link profile (the default) and normal (ground-station) link
profile (mavlink_main.cpp configure_streams_to_default), and the trimmed fleet profile, counted
on a fake clock."""

from __future__ import annotations

import struct
from collections import Counter

import pytest
from pymavlink.dialects.v20 import common as mavlink
from pymavlink.generator.mavcrc import x25crc

from sitl_stub.fleet import VehicleSpec
from sitl_stub.wire.messages import AutopilotVersion, Command
from sitl_stub.wire.modes import Cmd
from tests.stub.harness import Harness


def rates_hz(h: Harness, wall_s: float = 4.0) -> Counter[str]:
    h.run(1.0)  # past the start-up phase offsets
    h.sent.clear()
    h.run(wall_s * h.clock.speed_factor)
    counts = Counter(type(s.msg).__name__ for s in h.sent)
    return Counter({name: round(n / wall_s, 1) for name, n in counts.items()})


def test_fleet_profile_is_the_trimmed_one() -> None:
    got = rates_hz(Harness(stream_profile="fleet"))
    assert got["GlobalPositionInt"] == 10 and got["Attitude"] == 10 and got["LocalPositionNed"] == 1


def test_normal_profile_is_px4s_ground_station_link() -> None:
    got = rates_hz(Harness(stream_profile="normal"))
    assert got["GlobalPositionInt"] == 5 and got["Attitude"] == 15 and got["AttitudeQuaternion"] == 10
    assert got["GpsRawInt"] == 5 and got["SysStatus"] == 1 and got["LocalPositionNed"] == 1
    assert got["HighresImu"] == got["Odometry"] == got["SystemTime"] == 0  # PX4 streams none there


def test_onboard_profile_is_the_default_px4s_onboard_link_capped_at_the_tick_rate() -> None:
    got = rates_hz(Harness())
    # PX4: GLOBAL_POSITION_INT 50, ATTITUDE 100, LOCAL_POSITION_NED / ODOMETRY 30, HIGHRES_IMU /
    # ATTITUDE_QUATERNION 50: one per 25 Hz tick here.
    for name in ("GlobalPositionInt", "Attitude", "LocalPositionNed", "Odometry", "HighresImu", "AttitudeQuaternion"):
        assert got[name] == pytest.approx(25, abs=1), name
    assert got["SysStatus"] == 5 and got["ExtendedSysState"] == pytest.approx(5, abs=0.5)
    assert got["Altitude"] == 10 and got["BatteryStatus"] == 0.5 and got["GpsGlobalOrigin"] == 1


def test_stream_profile_is_validated() -> None:
    with pytest.raises(ValueError, match="stream_profile"):
        VehicleSpec(1, 14540, 47.0, 8.0, 488.0, stream_profile="fast")


def test_autopilot_version_reports_the_middleware_version_as_px4_does() -> None:
    h = Harness()
    sends = h.deliver(Command(1, 1, int(Cmd.REQUEST_MESSAGE), 148, *[0.0] * 6))
    (version,) = [s.msg for s in sends if isinstance(s.msg, AutopilotVersion)]
    (decoded,) = mavlink.MAVLink(None).parse_buffer(h.vehicle.codec.encode(version))
    assert decoded.middleware_sw_version == decoded.flight_sw_version != 0


def test_protocol_version_on_request_as_px4_sends_it() -> None:
    h = Harness()
    sends = h.deliver(Command(1, 1, int(Cmd.REQUEST_MESSAGE), 300, *[0.0] * 6))
    acks = [s.msg for s in sends if type(s.msg).__name__ == "CommandAck"]
    assert acks and acks[0].result == 0
    (frame,) = [h.vehicle.codec.encode(s.msg) for s in sends if type(s.msg).__name__ == "ProtocolVersion"]
    # No pymavlink dialect has id 300: check the MAVLink 2 frame by hand (CRC extra 217).
    assert frame[0] == 0xFD and frame[7:10] == bytes((44, 1, 0))  # msgid 300, little-endian
    payload = frame[10:10 + frame[1]] + bytes(22 - frame[1])  # MAVLink 2 trims trailing zeros
    crc = x25crc(frame[1:10 + frame[1]])
    crc.accumulate(bytes((217,)))
    assert frame[10 + frame[1]:12 + frame[1]] == struct.pack("<H", crc.crc)
    assert struct.unpack("<HHH", payload[:6]) == (200, 100, 200)


def test_available_modes_one_per_mode_or_the_one_asked_for() -> None:
    from pymavlink.dialects.v20 import all as full

    h = Harness()
    sends = h.deliver(Command(1, 1, int(Cmd.REQUEST_MESSAGE), 435, 0, *[0.0] * 5))
    assert [s.msg.result for s in sends if type(s.msg).__name__ == "CommandAck"] == [0]
    reader = full.MAVLink(None)
    modes = [reader.parse_buffer(h.vehicle.codec.encode(s.msg))[0] for s in sends
             if type(s.msg).__name__ == "AvailableMode"]
    assert [m.mode_index for m in modes] == list(range(1, len(modes) + 1)) and modes[0].number_modes == len(modes)
    by_custom = {m.custom_mode: m for m in modes}
    position = by_custom[3 << 16]
    assert position.standard_mode == 1 and position.properties == 0  # POSITION_HOLD
    assert by_custom[4 << 16 | 3 << 24].mode_name == "Hold"
    assert by_custom[1 << 16].properties == 2  # MANUAL: refused here, not user selectable
    (one,) = [s.msg for s in h.deliver(Command(1, 1, int(Cmd.REQUEST_MESSAGE), 435, 3, *[0.0] * 5))
              if type(s.msg).__name__ == "AvailableMode"]
    assert one.mode_index == 3
