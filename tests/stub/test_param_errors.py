"""Unknown parameter names and indices answered with PARAM_ERROR, as PX4 main's
mavlink_parameters.cpp does: datagram in, datagram out (fake clock)."""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from sitl_stub.autopilot import Vehicle, VehicleConfig
from sitl_stub.clock import FakeClock
from tests.stub.harness import GCS, ORIGIN


def exchange(vehicle: Vehicle, build) -> list:  # type: ignore[no-untyped-def]
    gcs = mavlink.MAVLink(None, srcSystem=245, srcComponent=190)
    sends = vehicle.on_datagram(bytes(build(gcs).pack(gcs)), GCS)
    reader = mavlink.MAVLink(None)
    out = []
    for send in sends:
        out.extend(reader.parse_buffer(vehicle.codec.encode(send.msg)) or [])
    return out


def test_read_by_unknown_name_is_param_error_to_the_sender() -> None:
    v = Vehicle(VehicleConfig(sysid=1, origin=ORIGIN), FakeClock())
    (reply,) = exchange(v, lambda m: m.param_request_read_encode(1, 1, b"SDLOG_MODE_X", -1))
    assert reply.get_type() == "PARAM_ERROR"
    assert (reply.target_system, reply.target_component, reply.param_index, reply.error) == (245, 190, -1, 1)
    assert reply.param_id == "SDLOG_MODE_X"
    (px4_only,) = exchange(v, lambda m: m.param_request_read_encode(1, 1, b"SDLOG_MODE", -1))
    assert px4_only.get_type() == "PARAM_VALUE" and px4_only.param_id == "SDLOG_MODE"


def test_read_by_unknown_index_and_set_of_unknown_name() -> None:
    v = Vehicle(VehicleConfig(sysid=1, origin=ORIGIN), FakeClock())
    (by_index,) = exchange(v, lambda m: m.param_request_read_encode(1, 1, b"", 60000 % 32768))
    assert by_index.get_type() == "PARAM_ERROR" and by_index.param_index == 60000 % 32768 and by_index.error == 1
    (on_set,) = exchange(v, lambda m: m.param_set_encode(1, 1, b"SDLOG_MODE_X", 1.0, 9))
    assert on_set.get_type() == "PARAM_ERROR" and on_set.param_id == "SDLOG_MODE_X"
    (known,) = exchange(v, lambda m: m.param_request_read_encode(1, 1, b"MIS_TAKEOFF_ALT", -1))
    assert known.get_type() == "PARAM_VALUE"


def test_set_of_the_wrong_type_is_refused_as_px4_does() -> None:
    v = Vehicle(VehicleConfig(sysid=1, origin=ORIGIN), FakeClock())
    (mismatch,) = exchange(v, lambda m: m.param_set_encode(1, 1, b"NAV_DLL_ACT", 3.0, 9))  # INT32 sent as REAL32
    assert (mismatch.get_type(), mismatch.param_id, mismatch.error) == ("PARAM_ERROR", "NAV_DLL_ACT", 7)
    (unsupported,) = exchange(v, lambda m: m.param_set_encode(1, 1, b"NAV_DLL_ACT", 3.0, 5))  # UINT32
    assert (unsupported.get_type(), unsupported.error) == ("PARAM_ERROR", 6)
    (hash_check,) = exchange(v, lambda m: m.param_set_encode(1, 1, b"_HASH_CHECK", 0.0, 6))
    assert (hash_check.get_type(), hash_check.error) == ("PARAM_ERROR", 5)
    assert v.params["NAV_DLL_ACT"] == 2
