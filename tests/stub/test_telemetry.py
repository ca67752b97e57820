"""Streams, rates (wall clock at any speed factor), SET_MESSAGE_INTERVAL, REQUEST_MESSAGE,
parameter listing and seeded GPS noise — without sockets."""

from __future__ import annotations

import math
import statistics

from sitl_stub.vehicle.params import PX4_PARAMS, ParamType, decode_bytewise
from sitl_stub.wire.messages import (
    AutopilotVersion,
    CommandAck,
    ExtendedSysState,
    GlobalPositionInt,
    HeartbeatOut,
    HomePosition,
    ParamRequestList,
    ParamRequestRead,
    ParamValue,
    SysStatus,
)
from sitl_stub.wire.modes import Cmd
from tests.stub.harness import GCS, ORIGIN, Harness


def count(h: Harness, kind: type) -> int:
    return sum(1 for s in h.sent if isinstance(s.msg, kind))


def test_stream_rates_are_wall_clock_whatever_the_speed_factor() -> None:
    for factor in (1.0, 10.0):
        h = Harness(speed_factor=factor)
        h.run(10.0 * factor)  # 10 s of wall time
        assert 9 <= count(h, HeartbeatOut) <= 11
        assert 245 <= count(h, GlobalPositionInt) <= 255  # PX4's onboard 50 Hz, one per 25 Hz tick
        assert 4 <= count(h, HomePosition) <= 6


def test_set_message_interval_changes_disables_and_restores_a_stream() -> None:
    h = Harness()
    assert h.command(Cmd.SET_MESSAGE_INTERVAL, 33, 500_000) == 0  # GLOBAL_POSITION_INT at 2 Hz
    h.sent.clear()
    h.run(5.0)
    assert 9 <= count(h, GlobalPositionInt) <= 11
    assert h.command(Cmd.SET_MESSAGE_INTERVAL, 33, -1) == 0
    h.sent.clear()
    h.run(3.0)
    assert count(h, GlobalPositionInt) == 0
    assert h.command(Cmd.SET_MESSAGE_INTERVAL, 33, 0) == 0  # back to the default (50 Hz, 25 delivered)
    h.sent.clear()
    h.run(2.0)
    assert 45 <= count(h, GlobalPositionInt) <= 55
    assert h.command(Cmd.SET_MESSAGE_INTERVAL, 9999, 1000) == 3  # unknown message: UNSUPPORTED


def test_request_message_sends_the_message_after_its_ack() -> None:
    h = Harness()
    for msg_id, kind in ((148, AutopilotVersion), (242, HomePosition), (245, ExtendedSysState), (1, SysStatus)):
        h.sent.clear()
        assert h.command(Cmd.REQUEST_MESSAGE, msg_id) == 0
        kinds = [type(s.msg) for s in h.sent]
        assert kinds.index(CommandAck) < kinds.index(kind)
    status = next(s.msg for s in h.sent if isinstance(s.msg, SysStatus))
    assert status.sensors_health & 0x10000020 == 0x10000020  # GPS and pre-arm checks healthy


def test_state_changes_are_reported_at_once() -> None:
    h = Harness()
    h.run(2.0)
    h.sent.clear()
    h.arm()
    h.run(0.04)
    assert any(isinstance(s.msg, HeartbeatOut) and s.msg.base_mode & 128 for s in h.sent)


def test_param_list_and_read_by_index() -> None:
    h = Harness()
    first = [s.msg for s in h.deliver(ParamRequestList(1, 1))]
    assert 0 < len(first) < len(PX4_PARAMS)  # a batch at once, the rest tick by tick, as PX4 paces it
    h.run(2.0)
    values = [s.msg for s in h.sent if isinstance(s.msg, ParamValue)]
    assert [v.param_id for v in values] == [p.name for p in PX4_PARAMS]
    assert all(s.reply_to == GCS for s in h.sent if isinstance(s.msg, ParamValue))
    assert all(v.param_count == len(PX4_PARAMS) for v in values)
    assert sorted(v.param_index for v in values) == list(range(len(PX4_PARAMS)))
    dll = next(v for v in values if v.param_id == "COM_DL_LOSS_T")
    assert dll.param_type == ParamType.INT32 and decode_bytewise(dll.wire_value, ParamType.INT32) == 10
    by_index = h.deliver(ParamRequestRead(1, 1, "", dll.param_index))
    assert by_index[0].msg == dll
    (error,) = h.deliver(ParamRequestRead(1, 1, "", 9999))  # PX4 main: PARAM_ERROR DOES_NOT_EXIST
    assert error.msg.param_index == 9999 and error.msg.error == 1


def _reported_offsets(seed: int, sigma_m: float) -> list[tuple[float, float]]:
    h = Harness(gps_noise_m=sigma_m, seed=seed)
    h.run(120.0)
    out = []
    for s in h.sent:
        if isinstance(s.msg, GlobalPositionInt):
            x, y, _ = ORIGIN.to_local(s.msg.lat_deg, s.msg.lon_deg, s.msg.alt_amsl_m)
            out.append((x, y))
    return out


def test_gps_noise_is_seeded_and_only_on_reported_positions() -> None:
    a, b, c = _reported_offsets(1, 2.0), _reported_offsets(1, 2.0), _reported_offsets(2, 2.0)
    assert a == b and a != c
    spread = statistics.pstdev([x for x, _ in a] + [y for _, y in a])
    assert 0.5 < spread < 5.0
    h = Harness(gps_noise_m=2.0, seed=1)
    h.run(10.0)
    assert h.truth.x_m == 0.0 and h.truth.y_m == 0.0  # the truth is exact
    assert all(math.hypot(x, y) == 0.0 for x, y in _reported_offsets(1, 0.0))
