"""`bench controller`'s split of a round's dispatch at the guards, from the marks its tap takes."""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink2

from swarmctl.bench.controller_case import Timings, dispatch_ms, dispatch_split, tap_guard


class FakeGuard:
    def __init__(self) -> None:
        self.passed: list[bytes] = []

    def from_mavsdk(self, data: bytes, source: object) -> None:
        self.passed.append(data)

    def from_vehicle(self, data: bytes, source: object) -> None:
        self.passed.append(data)


def _frame(msg: object, sysid: int) -> bytes:
    mav = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=1)
    return bytes(msg.pack(mav))  # type: ignore[attr-defined]


def test_the_tap_marks_commands_out_and_acks_back_and_still_passes_everything() -> None:
    timings, guard = Timings(), FakeGuard()
    tap_guard(guard, 3, timings)
    mav = mavlink2.MAVLink(None)
    reposition = _frame(mav.command_int_encode(3, 1, 6, 192, 0, 0, 0, 0, 0, 0, 0, 0, 0), 254)
    ack = _frame(mav.command_ack_encode(192, 0), 3)
    heartbeat = _frame(mav.heartbeat_encode(2, 12, 0, 0, 4), 3)
    guard.from_mavsdk(reposition, None)
    guard.from_vehicle(heartbeat, None)
    guard.from_vehicle(ack, None)
    assert guard.passed == [reposition, heartbeat, ack]
    assert len(timings.commands_out[3]) == 1 and len(timings.acks_in[3]) == 1
    assert timings.commands_out[3][0] <= timings.acks_in[3][0]


def test_the_split_takes_each_rounds_last_marks_and_counts_the_commands_per_goto() -> None:
    timings = Timings(gotos=[(10.001, 10.050, True), (10.002, 10.080, True), (20.001, 20.040, True)],
                      goto_sysids=[1, 2, 1],
                      commands_out={1: [10.010, 20.005, 20.020], 2: [10.030]},
                      acks_in={1: [10.040, 20.035], 2: [10.070, 30.0]})
    split = dispatch_split([10.0, 20.0], [10.5, 20.5], timings)
    # round 1: out 30, acked 70, returned 80; round 2: out 20, acked 35, returned 40
    assert split["dispatch_last_called_ms_median"] == 1.5
    assert split["dispatch_last_out_ms_median"] == 25.0
    assert split["dispatch_last_acked_ms_median"] == 52.5
    assert split["dispatch_last_returned_ms_median"] == 60.0
    assert split["commands_per_goto"] == round((1 + 1 + 2) / 3, 2)  # the mode change, once
    assert split["dispatch_split_rounds"] == [[2.0, 30.0, 70.0, 80.0], [1.0, 20.0, 35.0, 40.0]]


def test_a_round_flown_within_the_burst_window_does_not_take_the_next_rounds_gotos() -> None:
    # round 0 is planned at 10.0 and done at 10.1 (its UAVs were there already); round 1 is
    # planned at 10.2, well within round 0's 2 s window, and sends the gotos
    gotos = [(10.21, 10.29, True), (10.22, 10.30, True)]
    timings = Timings(gotos=gotos, goto_sysids=[1, 2], commands_out={1: [10.23], 2: [10.24]},
                      acks_in={1: [10.28], 2: [10.29]})
    assert dispatch_ms([10.0, 10.2], [10.1, 11.0], gotos) == [(100.0, 10.0)]
    split = dispatch_split([10.0, 10.2], [10.1, 11.0], timings)
    assert split["dispatch_last_returned_ms_median"] == 100.0
    assert split["dispatch_last_called_ms_median"] == 20.0
    # a round whose completion was not seen ends at the next plan all the same
    assert dispatch_ms([10.0, 10.2], [], gotos) == [(100.0, 10.0)]
    # and one that is not over sends its gotos up to BURST_WALL_S after its plan
    assert dispatch_ms([10.0], [], gotos) == [(300.0, 10.0)]
