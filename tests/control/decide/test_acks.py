"""The guard's reading of a vehicle's COMMAND_ACKs: which awaited command one answers, and how."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink2

from swarmctl.control.decide.acks import FINAL_RESULTS, AwaitedAcks, ack_of, command_of

GCS, VEHICLE = (254, 190), (7, 1)
REPOSITION, SPEED, SET_MODE = 192, 178, 176


def _mav(ids: tuple[int, int]) -> mavlink2.MAVLink:
    return mavlink2.MAVLink(None, srcSystem=ids[0], srcComponent=ids[1])


def command_int(command: int = REPOSITION, sender: tuple[int, int] = GCS) -> bytes:
    mav = _mav(sender)
    return bytes(mav.command_int_encode(7, 1, 0, command, 0, 0, -1, 0, 0, float("nan"), 473977000, 85456000,
                                        510.0).pack(mav))


def command_long(command: int = SPEED) -> bytes:
    mav = _mav(GCS)
    return bytes(mav.command_long_encode(7, 1, command, 0, 1, 5.0, -1, 0, 0, 0, 0).pack(mav))


def set_mode() -> bytes:
    mav = _mav(GCS)  # MAVSDK's hold: base mode custom, PX4 AUTO (4) / LOITER (3)
    return bytes(mav.command_long_encode(7, 1, SET_MODE, 0, 1, 4, 3, 0, 0, 0, 0).pack(mav))


def ack(command: int = REPOSITION, result: int = 0, target: tuple[int, int] = GCS) -> bytes:
    mav = _mav(VEHICLE)
    return bytes(mav.command_ack_encode(command, result, 0, 0, target[0], target[1]).pack(mav))


def ack_v1(command: int, result: int) -> bytes:
    """MAVLink 1's COMMAND_ACK: command and result, no extensions (as a PX4 sends it on a v1 link)."""
    head = bytes([0xFE, 3, 0, VEHICLE[0], VEHICLE[1], 77])
    return head + bytes([command & 0xFF, command >> 8, result]) + b"\x00\x00"  # CRC unread here


def test_frames_are_read_with_their_trailing_zeros_trimmed() -> None:
    # DO_REPOSITION's ACCEPTED ack to anyone is all zeros after 0xC0: MAVLink 2 sends one byte
    raw = ack(REPOSITION, 0, (0, 0))
    assert raw[1] == 1
    assert ack_of(raw) == (REPOSITION, 0, 0, 0)
    assert ack_of(ack(SPEED, 4, GCS)) == (SPEED, 4, 254, 190)
    assert ack_of(ack_v1(REPOSITION, 2)) == (REPOSITION, 2, 0, 0)  # v1: no target fields
    assert command_of(command_int()) == (REPOSITION, 254, 190)
    assert command_of(command_long()) == (SPEED, 254, 190)
    assert ack_of(command_int()) is None and command_of(ack()) is None
    assert ack_of(b"") is None and command_of(b"\xfd\x01") is None


def test_an_accepted_ack_answers_a_command_only_once_it_went_out() -> None:
    acks: AwaitedAcks[str] = AwaitedAcks()
    acks.expect(REPOSITION, "goto")
    assert acks.incoming(ack()) is None  # an earlier goto's ack, late: nothing of ours was sent yet
    acks.outgoing(command_long(SPEED), 0.0)  # another command
    assert acks.incoming(ack()) is None
    acks.outgoing(command_int(), 0.0)
    assert acks.incoming(ack(SPEED)) is None  # another command's ack
    assert acks.incoming(ack()) == ("goto", 0)
    assert acks.incoming(ack()) is None and not acks.waiting and acks.answered == 1


def test_a_refusal_is_an_answer_progress_and_acks_to_someone_else_are_not() -> None:
    for result in (1, 2, 3, 4, 6):  # temporarily rejected, denied, unsupported, failed, cancelled
        acks: AwaitedAcks[str] = AwaitedAcks()
        acks.expect(REPOSITION, "goto")
        acks.outgoing(command_int(), 0.0)
        for unfinished in (5, 7, 8, 9):  # in progress, and results MAVSDK does not know: it waits on
            assert acks.incoming(ack(result=unfinished)) is None
        assert acks.incoming(ack(result=result, target=(255, 190))) is None  # QGC's own reposition, acked to QGC
        assert acks.incoming(ack(result=result, target=(254, 1))) is None
        assert acks.incoming(ack(result=result, target=(254, 0))) == ("goto", result)  # 0: anyone, as MAVSDK reads it
        assert not acks.waiting


def test_a_refused_mode_change_before_the_goto_answers_it_and_an_accepted_one_does_not() -> None:
    """MAVSDK's goto changes the mode to hold first when the vehicle is not holding; a refusal
    of that is the goto's answer (MAVSDK sends no reposition then)."""
    acks: AwaitedAcks[str] = AwaitedAcks()
    acks.expect(REPOSITION, "goto", prelude=SET_MODE)
    assert acks.incoming(ack(SET_MODE, 2)) is None  # an earlier mode change's refusal, late: ours not sent
    acks.outgoing(set_mode(), 0.0)
    assert acks.incoming(ack(SET_MODE, 5)) is None  # in progress
    assert acks.incoming(ack(SET_MODE, 0)) is None  # accepted: the reposition follows
    acks.outgoing(command_int(), 0.0)
    assert acks.incoming(ack(SET_MODE, 2)) is None  # the reposition went out: only its own ack answers
    assert acks.incoming(ack(REPOSITION, 0)) == ("goto", 0)

    acks.expect(REPOSITION, "goto", prelude=SET_MODE)
    acks.outgoing(set_mode(), 0.0)
    assert acks.incoming(ack(SET_MODE, 4)) == ("goto", 4)
    assert not acks.waiting and acks.answered == 2

    acks.expect(SPEED, "speed")  # no prelude: a mode change's refusal is not its answer
    acks.outgoing(set_mode(), 0.0)
    assert acks.incoming(ack(SET_MODE, 2)) is None and acks.waiting
    acks.forget("speed")


def test_the_latest_stage_is_dated_by_its_first_send() -> None:
    """MAVSDK gives up a fixed time after a command's first send: a retransmission moves
    nothing, the goto's own first send after its mode change does."""
    acks: AwaitedAcks[str] = AwaitedAcks()
    acks.expect(REPOSITION, "goto", prelude=SET_MODE)
    assert acks.sent_s("goto") is None
    acks.outgoing(set_mode(), 1.0)
    acks.outgoing(set_mode(), 1.5)
    assert acks.sent_s("goto") == 1.0
    acks.outgoing(command_int(), 2.0)
    acks.outgoing(command_int(), 2.5)
    acks.outgoing(set_mode(), 2.6)
    assert acks.sent_s("goto") == 2.0
    assert acks.incoming(ack()) == ("goto", 0) and acks.sent_s("goto") is None


def test_one_ack_answers_the_oldest_of_its_command_and_forget_drops_a_waiter() -> None:
    acks: AwaitedAcks[str] = AwaitedAcks()
    acks.expect(REPOSITION, "first")
    acks.expect(REPOSITION, "second")
    acks.expect(SPEED, "speed")
    acks.outgoing(command_int(), 0.0)
    assert acks.incoming(ack()) == ("first", 0)
    assert acks.incoming(ack(result=2)) == ("second", 2)
    acks.forget("speed")
    acks.outgoing(command_long(SPEED), 0.0)
    assert acks.incoming(ack(SPEED)) is None and not acks.waiting


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["out", "ack"]), st.sampled_from([REPOSITION, SPEED]),
                          st.sampled_from([0, 0, 4, 5])), max_size=12))
def test_never_answered_before_sent_nor_twice(events: list[tuple[str, int, int]]) -> None:
    """Against a plain replay: a waiter is answered at most once, only by a final ack of its
    command (with that ack's result) after a command of that id went out, the oldest such
    waiter first."""
    acks: AwaitedAcks[int] = AwaitedAcks()
    commands = {0: REPOSITION, 1: SPEED, 2: REPOSITION}
    for token, command in commands.items():
        acks.expect(command, token)
    sent: set[int] = set()
    answered: list[int] = []
    for kind, command, result in events:
        if kind == "out":
            sent |= {t for t, c in commands.items() if c == command and t not in answered}
            acks.outgoing(command_int(command) if command == REPOSITION else command_long(command), 0.0)
        else:
            got = acks.incoming(ack(command, result))
            ready = [t for t in sorted(sent) if commands[t] == command and t not in answered]
            assert got == ((ready[0], result) if ready and result in FINAL_RESULTS else None)
            if got is not None:
                answered.append(got[0])
    assert len(answered) == len(set(answered)) == acks.answered
