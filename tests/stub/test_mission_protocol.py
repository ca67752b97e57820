"""The mission protocol, geofence, MISSION mode and the time / local-frame services, driven
without sockets on a fake clock."""

from __future__ import annotations

import math

import pytest

from sitl_stub.wire.codec import MSG_ID
from sitl_stub.wire.messages import CommandAck, Send, StatusText
from sitl_stub.wire.mission_messages import (
    MissionAckIn,
    MissionAckOut,
    MissionClearAll,
    MissionCount,
    MissionCountOut,
    MissionCurrent,
    MissionItem,
    MissionItemIn,
    MissionItemOut,
    MissionItemReached,
    MissionRequest,
    MissionRequestList,
    MissionRequestOut,
    MissionResult,
)
from sitl_stub.wire.modes import Cmd, FlightMode, MavResult
from sitl_stub.wire.stream_messages import GpsGlobalOrigin, LocalPositionNed, PingIn, PingOut, TimesyncIn, TimesyncOut
from tests.stub.harness import ORIGIN, Harness

ACCEPTED = int(MavResult.ACCEPTED)


def wp(seq: int, north_m: float, east_m: float, alt_m: float, command: int = 16, mission_type: int = 0,
       p1: float = 0.0, frame: int = 6) -> MissionItem:
    lat, lon, _ = ORIGIN.to_global(east_m, north_m, 0.0)
    return MissionItem(seq, frame, command, 0, 1, p1, 0.0, 0.0, math.nan, round(lat * 1e7), round(lon * 1e7),
                       alt_m, mission_type)


def of(sends: list[Send], kind: type) -> list:  # type: ignore[type-arg]
    return [s.msg for s in sends if isinstance(s.msg, kind)]


def upload(h: Harness, items: list[MissionItem], mission_type: int = 0) -> int:
    """A well-behaved GCS upload; the final MISSION_ACK result."""
    sends = h.deliver(MissionCount(1, 1, len(items), mission_type))
    for _ in items:
        (req,) = of(sends, MissionRequestOut)
        sends = h.deliver(MissionItemIn(1, 1, items[req.seq]))
    (ack,) = of(sends, MissionAckOut)
    return ack.result


def test_upload_then_download_round_trips() -> None:
    h = Harness()
    items = [wp(i, 10 * i, 0, 10) for i in range(3)]
    assert upload(h, items) == MissionResult.ACCEPTED
    (count,) = of(h.deliver(MissionRequestList(1, 1, 0)), MissionCountOut)
    assert count.count == 3 and count.opaque_id != 0
    got = [of(h.deliver(MissionRequest(1, 1, i, 0)), MissionItemOut)[0].item for i in range(3)]
    assert [(g.x, g.y, g.z, g.command) for g in got] == [(i.x, i.y, i.z, i.command) for i in items]
    assert h.deliver(MissionAckIn(1, 1, 0, 0)) == []


def test_lost_request_is_repeated_every_quarter_second_then_the_transfer_times_out() -> None:
    h = Harness()
    h.deliver(MissionCount(1, 1, 2, 0))
    h.sent.clear()
    h.run(1.0)
    repeats = [m for m in of(h.sent, MissionRequestOut) if m.seq == 0]
    assert 3 <= len(repeats) <= 4  # MAVLINK_MISSION_RETRY_TIMEOUT 0.25 s
    h.run(4.5)
    assert "Operation timeout" in h.texts()  # 5 s without the partner
    h.sent.clear()
    h.run(1.0)
    assert of(h.sent, MissionRequestOut) == []


def test_cancelled_upload_keeps_the_old_mission() -> None:
    h = Harness()
    assert upload(h, [wp(0, 0, 0, 10)]) == MissionResult.ACCEPTED
    h.deliver(MissionCount(1, 1, 3, 0))
    h.deliver(MissionItemIn(1, 1, wp(0, 5, 5, 5)))
    h.deliver(MissionAckIn(1, 1, int(MissionResult.OPERATION_CANCELLED), 0))
    assert len(h.vehicle.commander.nav.store.lists[0]) == 1
    (count,) = of(h.deliver(MissionRequestList(1, 1, 0)), MissionCountOut)
    assert count.count == 1


@pytest.mark.parametrize(
    ("item", "mission_type", "error"),
    [
        (wp(0, 0, 0, 10, frame=1), 0, MissionResult.UNSUPPORTED_FRAME),
        (wp(0, 0, 0, 10, command=16, mission_type=1), 1, MissionResult.UNSUPPORTED),
        (wp(0, 0, 0, 0, command=5001, mission_type=1, p1=2), 1, MissionResult.INVALID_PARAM1),
        (wp(0, 0, 0, 0, command=16, mission_type=2), 2, MissionResult.UNSUPPORTED),
        (MissionItem(0, 6, 16, 0, 1, 0, 0, 0, 0, 950_000_000, 0, 10, 0), 0, MissionResult.INVALID_PARAM5_X),
    ],
)
def test_bad_items_are_refused_with_px4s_error_codes(item: MissionItem, mission_type: int, error: int) -> None:
    h = Harness()
    assert upload(h, [item], mission_type) == error


def test_a_fence_circle_of_radius_zero_is_accepted_as_px4s_parser_copies_it() -> None:
    h = Harness()
    assert upload(h, [wp(0, 0, 0, 0, command=5004, mission_type=1, p1=0)], 1) == MissionResult.ACCEPTED
    (circle,) = h.vehicle.commander.nav.store.lists[1]
    assert circle.command == 5004 and circle.p1 == 0.0


def test_too_many_items_is_no_space_and_count_zero_clears() -> None:
    h = Harness()
    (ack,) = of(h.deliver(MissionCount(1, 1, 9, 2)), MissionAckOut)
    assert ack.result == MissionResult.NO_SPACE  # 8 rally points, PX4's dataman
    assert upload(h, [wp(0, 0, 0, 10)]) == MissionResult.ACCEPTED
    (ack,) = of(h.deliver(MissionCount(1, 1, 0, 0)), MissionAckOut)
    assert ack.result == MissionResult.ACCEPTED and h.vehicle.commander.nav.store.lists[0] == []


def test_busy_count_from_another_partner_is_an_error_and_duplicates_are_ignored() -> None:
    h = Harness()
    h.deliver(MissionCount(1, 1, 3, 0))
    h.deliver(MissionItemIn(1, 1, wp(0, 0, 0, 10)))
    assert h.deliver(MissionItemIn(1, 1, wp(0, 0, 0, 10))) == []  # duplicate of item 0
    (ack,) = of(h.deliver(MissionCount(1, 1, 2, 0), src=(246, 190)), MissionAckOut)
    assert ack.result == MissionResult.ERROR


def test_lost_final_ack_is_repeated() -> None:
    h = Harness()
    items = [wp(0, 0, 0, 10)]
    assert upload(h, items) == MissionResult.ACCEPTED
    (ack,) = of(h.deliver(MissionItemIn(1, 1, items[0])), MissionAckOut)
    assert ack.result == MissionResult.ACCEPTED


def test_clear_all_clears_every_type() -> None:
    h = Harness()
    upload(h, [wp(0, 0, 0, 10)])
    upload(h, [wp(0, 0, 0, 10, command=5100, mission_type=2)], 2)
    (ack,) = of(h.deliver(MissionClearAll(1, 1, 255)), MissionAckOut)
    assert ack.result == MissionResult.ACCEPTED
    assert all(not v for v in h.vehicle.commander.nav.store.lists.values())


def fence_square(half_m: float, command: int = 5001) -> list[MissionItem]:
    corners = [(-half_m, -half_m), (-half_m, half_m), (half_m, half_m), (half_m, -half_m)]
    return [wp(i, n, e, 0, command=command, mission_type=1, p1=4) for i, (n, e) in enumerate(corners)]


@pytest.mark.parametrize(("gf_action", "mode"), [(2, FlightMode.HOLD), (3, FlightMode.RTL), (5, FlightMode.LAND)])
def test_inclusion_fence_breach_takes_gf_action(gf_action: int, mode: FlightMode) -> None:
    h = Harness(speed_factor=5.0)
    h.vehicle.params.set("GF_ACTION", gf_action)
    assert upload(h, fence_square(30.0), 1) == MissionResult.ACCEPTED
    h.takeoff_to(10.0)
    h.reposition(100.0, 0.0, 10.0)
    h.run_until(lambda: h.truth.y_m > 30.0, 60)
    h.run(0.5)
    assert "Geofence violation" in h.texts()
    assert h.truth.mode == mode


def test_warning_only_and_max_distance_and_altitude() -> None:
    h = Harness(speed_factor=5.0)
    h.vehicle.params.set("GF_ACTION", 1)
    h.vehicle.params.set("GF_MAX_HOR_DIST", 20.0)
    h.takeoff_to(10.0)
    h.reposition(40.0, 0.0, 10.0)
    h.run_until(lambda: h.truth.y_m > 25.0, 60)
    assert "Maximum distance from home reached (20.00000)" in h.texts()
    assert h.truth.mode == FlightMode.HOLD  # warning only: it flies on to its target
    h.run_until(lambda: h.truth.y_m > 39.0, 60)
    h.vehicle.params.set("GF_ACTION", 3)
    h.vehicle.params.set("GF_MAX_HOR_DIST", 0.0)
    h.vehicle.params.set("GF_MAX_VER_DIST", 15.0)
    h.command(Cmd.DO_REPOSITION, -1, 1, 0, math.nan, math.nan, math.nan, ORIGIN.alt_amsl_m + 30.0, frame=0)
    h.run_until(lambda: h.truth.mode == FlightMode.RTL, 60)
    assert "Maximum altitude above home reached (15.00000)" in h.texts()


def test_exclusion_circle_is_a_breach() -> None:
    h = Harness(speed_factor=5.0)
    lat, lon, _ = ORIGIN.to_global(0.0, 30.0, 0.0)
    circle = MissionItem(0, 6, 5004, 0, 1, 10.0, 0, 0, 0, round(lat * 1e7), round(lon * 1e7), 0, 1)
    assert upload(h, [circle], 1) == MissionResult.ACCEPTED
    h.takeoff_to(10.0)
    h.reposition(60.0, 0.0, 10.0)
    h.run_until(lambda: h.truth.mode == FlightMode.HOLD and h.truth.ground_speed_m_s < 0.1 and h.truth.y_m > 15, 60)
    assert 15.0 < h.truth.y_m < 30.0  # held at the edge of the no-go circle (GF_ACTION 2)


def test_mission_mode_flies_items_reports_progress_and_lands() -> None:
    h = Harness(speed_factor=5.0)
    assert h.command(Cmd.DO_SET_MODE, 1, 4, 4) == int(MavResult.DENIED)  # no mission yet
    items = [wp(0, 0, 0, 5, command=22), wp(1, 30, 0, 10, p1=2.0), wp(2, 30, 30, 10), wp(3, 30, 30, 0, command=21)]
    assert upload(h, items) == MissionResult.ACCEPTED
    assert h.command(Cmd.DO_SET_MODE, 1, 4, 4) == ACCEPTED
    assert h.arm() == ACCEPTED
    h.run_until(lambda: not h.truth.armed, 200)
    h.run(1.5 * 5.0)  # MISSION_CURRENT streams at 1 Hz of wall time
    reached = [m.seq for m in of(h.sent, MissionItemReached)]
    assert reached == [0, 1, 2, 3]
    t = h.truth
    assert abs(t.x_m - 30.0) < 0.5 and abs(t.y_m - 30.0) < 0.5 and t.relative_alt_m < 0.05
    current = of(h.sent, MissionCurrent)[-1]
    assert (current.seq, current.total, current.mission_state) == (3, 4, 5)  # COMPLETE


def test_mission_rtl_item_switches_to_rtl_and_mission_current_stays_on_it() -> None:
    h = Harness(speed_factor=5.0)
    upload(h, [wp(0, 20, 0, 10), MissionItem(1, 2, 20, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0)])
    h.takeoff_to(5.0)
    assert h.command(Cmd.DO_SET_MODE, 1, 4, 4) == ACCEPTED
    h.run_until(lambda: h.truth.mode == FlightMode.RTL, 60)
    h.sent.clear()
    h.run(1.5 * 5.0)
    # PX4 (navigator + mavlink_mission.cpp): the current item stays the RTL item, inside the list;
    # only the waypoint was reached; in RTL mode get_mission_state() has no state to report.
    assert [m.seq for m in of(h.sent, MissionItemReached)] == []
    current = of(h.sent, MissionCurrent)[-1]
    assert (current.seq, current.total, current.mission_state, current.mission_mode) == (1, 2, 0, 0)
    h.run_until(lambda: not h.truth.armed, 200)
    assert max(m.seq for m in of(h.sent, MissionCurrent)) == 1


def test_mission_current_without_a_mission_reports_uint16_max_total_and_unknown_state() -> None:
    h = Harness()
    h.run(1.5)
    current = of(h.sent, MissionCurrent)[-1]
    assert (current.seq, current.total, current.mission_state) == (0, 0xFFFF, 0)


def test_mission_state_not_started_active_paused_as_px4_reports_them() -> None:
    h = Harness(speed_factor=5.0)
    upload(h, [wp(0, 40, 0, 10), wp(1, 40, 40, 10)])

    def state() -> int:
        h.sent.clear()
        h.run(1.2 * 5.0)
        return of(h.sent, MissionCurrent)[-1].mission_state

    assert state() == 2  # NOT_STARTED: nothing reached yet
    h.takeoff_to(5.0)
    assert h.command(Cmd.DO_SET_MODE, 1, 4, 4) == ACCEPTED
    h.run_until(lambda: any(m.seq == 0 for m in of(h.sent, MissionItemReached)), 60)
    assert state() == 3  # ACTIVE
    assert h.command(Cmd.DO_SET_MODE, 1, 4, 3) == ACCEPTED  # HOLD (AUTO.LOITER)
    assert state() == 4  # PAUSED


def test_local_position_timesync_ping_and_origin() -> None:
    h = Harness()
    h.takeoff_to(4.0)
    h.run(1.5)
    local = of(h.sent, LocalPositionNed)[-1]
    assert local.z_m == pytest.approx(-4.0, abs=0.05)
    (sync,) = of(h.deliver(TimesyncIn(0, 123456)), TimesyncOut)
    assert sync.ts1 == 123456 and sync.tc1 > 0
    assert of(h.deliver(TimesyncIn(5, 1)), TimesyncOut) == []
    (pong,) = of(h.deliver(PingIn(42, 7, 0, 0)), PingOut)
    assert (pong.time_usec, pong.seq, pong.target_system, pong.target_component) == (42, 7, 245, 190)
    assert h.command(Cmd.REQUEST_MESSAGE, MSG_ID[GpsGlobalOrigin]) == ACCEPTED
    origin = of(h.sent, GpsGlobalOrigin)[-1]
    assert (origin.lat_deg, origin.lon_deg, origin.alt_amsl_m) == (ORIGIN.lat_deg, ORIGIN.lon_deg, ORIGIN.alt_amsl_m)
    assert h.command(Cmd.SET_MESSAGE_INTERVAL, MSG_ID[LocalPositionNed], 20000) == ACCEPTED
    h.sent.clear()
    h.run(1.0)
    assert len(of(h.sent, LocalPositionNed)) >= 20


def test_statustext_and_acks_still_flow() -> None:
    h = Harness()
    acks = of(h.deliver(MissionCount(1, 1, 1, 7)), MissionAckOut)
    assert acks[0].result == MissionResult.UNSUPPORTED
    assert of(h.sent, CommandAck) == [] and of(h.sent, StatusText) == []
