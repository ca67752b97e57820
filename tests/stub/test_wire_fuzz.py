"""Hostile input: random bytes, truncated frames, bad CRCs, NaN fields never crash the vehicle,
and a valid datagram after garbage is still handled (each datagram is parsed on its own)."""

from __future__ import annotations

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink

from sitl_stub.vehicle.param_table import PX4_PARAMS
from sitl_stub.wire.messages import CommandAck
from sitl_stub.wire.modes import Cmd
from tests.stub.harness import GCS, Harness

GCS_MAV = mavlink.MAVLink(None, srcSystem=245, srcComponent=190)
FUZZ = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
PARAMS_BY_NAME = {p.name: p for p in PX4_PARAMS}
KNOWN_COMMANDS = [int(c) for c in Cmd] + [0, 1, 65535]
ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True, width=32)


def arm_frame(target: int = 1) -> bytes:
    return GCS_MAV.command_long_encode(target, 1, Cmd.COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0).pack(GCS_MAV)


def acks(sends: list) -> list[CommandAck]:  # type: ignore[type-arg]
    return [s.msg for s in sends if isinstance(s.msg, CommandAck)]


def test_valid_frame_is_handled() -> None:
    h = Harness()
    assert acks(h.vehicle.on_datagram(arm_frame(), GCS))[0].result == 0
    assert h.truth.armed


def test_truncated_datagram_does_not_swallow_the_next_one() -> None:
    h = Harness()
    frame = arm_frame()
    for cut in range(1, len(frame)):
        assert h.vehicle.on_datagram(frame[:cut], GCS) == []
    assert acks(h.vehicle.on_datagram(frame, GCS)), "a valid datagram after truncated ones must be answered"


def test_bad_crc_dropped_and_next_frame_in_same_datagram_found() -> None:
    h = Harness()
    frame = bytearray(arm_frame())
    frame[-1] ^= 0xFF
    assert h.vehicle.on_datagram(bytes(frame), GCS) == []
    assert not h.truth.armed
    # Bad frame, then junk containing fake magic bytes, then a good frame: all in one datagram.
    assert acks(h.vehicle.on_datagram(bytes(frame) + b"\xfd\x05\xfe\x00" + arm_frame(), GCS))
    assert h.truth.armed


@FUZZ
@given(st.binary(max_size=600))
def test_random_bytes_never_crash_and_valid_follows(garbage: bytes) -> None:
    h = Harness()
    h.vehicle.on_datagram(garbage, GCS)
    assert acks(h.vehicle.on_datagram(arm_frame(), GCS))


@FUZZ
@given(st.binary(max_size=100), st.binary(max_size=100))
def test_valid_frame_between_garbage_in_one_datagram_is_found(before: bytes, after: bytes) -> None:
    h = Harness()
    h.vehicle.on_datagram(before + arm_frame() + after, GCS)
    # Missing it would need garbage that forms a frame of a known message with a matching CRC
    # spanning the real one: a 1 in 65536 event per candidate, so in practice never.
    assert h.truth.armed


@FUZZ
@given(st.lists(st.tuples(st.integers(0, 200), st.integers(0, 255)), min_size=1, max_size=8))
def test_mutated_frames_never_crash(flips: list[tuple[int, int]]) -> None:
    h = Harness()
    frame = bytearray(arm_frame())
    for index, value in flips:
        frame[index % len(frame)] = value
    h.vehicle.on_datagram(bytes(frame), GCS)
    h.run(0.1)
    assert acks(h.vehicle.on_datagram(arm_frame(), GCS))


@FUZZ
@given(st.sampled_from(KNOWN_COMMANDS), st.lists(ANY_FLOAT, min_size=7, max_size=7), st.integers(0, 255))
def test_command_long_with_any_floats_never_crashes(command: int, params: list[float], confirmation: int) -> None:
    h = Harness()
    h.arm()
    h.run(0.1)
    data = GCS_MAV.command_long_encode(1, 1, command, confirmation, *params).pack(GCS_MAV)
    replies = acks(h.vehicle.on_datagram(data, GCS))
    assert len(replies) == 1 and replies[0].command == command
    h.run(1.0)
    t = h.truth
    assert all(math.isfinite(v) for v in (t.lat_deg, t.lon_deg, t.alt_amsl_m))


@FUZZ
@given(
    st.sampled_from(KNOWN_COMMANDS),
    st.lists(ANY_FLOAT, min_size=4, max_size=4),
    st.integers(-(2**31), 2**31 - 1),
    st.integers(-(2**31), 2**31 - 1),
    ANY_FLOAT,
    st.integers(0, 21),
)
def test_command_int_with_any_values_never_crashes(
    command: int, params: list[float], x: int, y: int, z: float, frame: int
) -> None:
    h = Harness()
    h.takeoff_to(5.0)
    data = GCS_MAV.command_int_encode(1, 1, frame, command, 0, 0, *params, x, y, z).pack(GCS_MAV)
    assert len(acks(h.vehicle.on_datagram(data, GCS))) == 1
    h.run(2.0)
    t = h.truth
    assert all(math.isfinite(v) for v in (t.lat_deg, t.lon_deg, t.alt_amsl_m, t.x_m, t.y_m))


@FUZZ
@given(st.binary(min_size=0, max_size=16), ANY_FLOAT, st.integers(0, 255), st.integers(-5, 40))
def test_param_messages_with_any_fields_never_crash(name: bytes, value: float, ptype: int, index: int) -> None:
    h = Harness()
    h.vehicle.on_datagram(GCS_MAV.param_set_encode(1, 1, name, value, ptype).pack(GCS_MAV), GCS)
    h.vehicle.on_datagram(GCS_MAV.param_request_read_encode(1, 1, name, index).pack(GCS_MAV), GCS)
    for p in ("MIS_TAKEOFF_ALT", "COM_DL_LOSS_T", "NAV_DLL_ACT"):
        assert math.isfinite(h.vehicle.params[p])
    h.vehicle.on_datagram(GCS_MAV.param_set_encode(1, 1, b"MIS_TAKEOFF_ALT", value, ptype).pack(GCS_MAV), GCS)
    takeoff = PARAMS_BY_NAME["MIS_TAKEOFF_ALT"]  # the range is PX4 main's (min 0, no max), as the table has it
    assert takeoff.min_value <= h.vehicle.params["MIS_TAKEOFF_ALT"] <= takeoff.max_value
