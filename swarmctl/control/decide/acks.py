"""Which awaited commands a vehicle's COMMAND_ACK answers, read off the frames the guard passes.

MAVSDK answers an asynchronous command on its one user-callback thread, which needs the GIL for
each answer while the event loop holds it: at 250 UAVs a round's last answer reached the loop
up to 47 ms (median 16 over 24 rounds) after the guard had passed the last ack to MAVSDK
(BENCHMARKS.md, "Answers at the guard"). The guard already wakes for every frame each way;
`AwaitedAcks` lets it see the answer itself, and a guarded link sends its gotos and speed
changes with no callback at all (mavlink/quiet.py), so this is their only answer.

A command counts as answered once the guard has passed it toward the vehicle (so a late ack of
an earlier command of the same id answers nothing sent before it) and an ack of that command id
comes back with a final result, addressed to whoever sent it (0 is anyone): MAVSDK's own rule
(MavlinkCommandSender::receive_command_ack), which ends its wait on ACCEPTED, TEMPORARILY_REJECTED,
DENIED, UNSUPPORTED, FAILED and CANCELLED, and waits on through IN_PROGRESS and results it does
not know. A goto may also be answered by its prelude: MAVSDK changes the mode to hold first when
the vehicle is not holding, and when that is refused it reports the refusal and sends no
reposition. Silence is the waiter's own timeout.

Frames are raw MAVLink 2 (MAVLink 1 too) as `pinning.split_frames` keeps them; MAVLink 2 trims
trailing zero bytes off a payload, so a field past the end is 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Generic, TypeVar

__all__ = ["AwaitedAcks", "Refused", "command_of", "ack_of", "COMMAND_ACK", "MAV_RESULT_ACCEPTED", "FINAL_RESULTS"]

COMMAND_INT, COMMAND_LONG, COMMAND_ACK = 75, 76, 77
MAV_RESULT_ACCEPTED = 0
# the results that end MAVSDK's wait for a command (MavlinkCommandSender::receive_command_ack):
# accepted, temporarily rejected, denied, unsupported, failed, cancelled. IN_PROGRESS (5) and
# codes it does not know (7-9) leave the command waiting, and so here.
FINAL_RESULTS = frozenset({0, 1, 2, 3, 4, 6})
_COMMAND_AT = 28  # uint16 after the float params (and x, y, z of COMMAND_INT) in both
_V1, _V2 = 0xFE, 0xFD

T = TypeVar("T")


class Refused(Exception):
    """A vehicle's final answer to an awaited command, not ACCEPTED: its MAV_RESULT."""

    def __init__(self, result: int):
        super().__init__(f"MAV_RESULT {result}")
        self.result = result


def _header(raw: bytes) -> tuple[int, int, int, bytes] | None:
    """(sysid, compid, msgid, payload) of one frame, None when it is no frame."""
    if len(raw) >= 12 and raw[0] == _V2:
        return raw[5], raw[6], raw[7] | raw[8] << 8 | raw[9] << 16, raw[10:10 + raw[1]]
    if len(raw) >= 8 and raw[0] == _V1:
        return raw[3], raw[4], raw[5], raw[6:6 + raw[1]]
    return None


def _u8(payload: bytes, at: int) -> int:
    return payload[at] if at < len(payload) else 0


def _u16(payload: bytes, at: int) -> int:
    return _u8(payload, at) | _u8(payload, at + 1) << 8


def command_of(raw: bytes) -> tuple[int, int, int] | None:
    """(command id, sender's sysid, compid) of a COMMAND_INT / COMMAND_LONG frame; None else."""
    h = _header(raw)
    if h is None or h[2] not in (COMMAND_INT, COMMAND_LONG):
        return None
    return _u16(h[3], _COMMAND_AT), h[0], h[1]


def ack_of(raw: bytes) -> tuple[int, int, int, int] | None:
    """(command id, result, target sysid, target compid) of a COMMAND_ACK frame; None else."""
    h = _header(raw)
    if h is None or h[2] != COMMAND_ACK:
        return None
    p = h[3]  # MAVLink 1 has no extensions (command and result alone): the targets read 0, anyone
    # command (2), result (1), progress (1), result_param2 (4), target_system, target_component
    return _u16(p, 0), _u8(p, 2), _u8(p, 8), _u8(p, 9)


@dataclass(eq=False)
class _Awaited(Generic[T]):
    token: T
    command: int
    prelude: int | None = None  # a command the sender may send first, whose refusal ends the wait
    sender: tuple[int, int] | None = None  # (sysid, compid) once the command has gone out
    prelude_sender: tuple[int, int] | None = None  # the same for the prelude
    sent_s: float | None = None  # when the prelude first went out, then the command itself


def _to(sender: tuple[int, int] | None, target_sys: int, target_comp: int) -> bool:
    return sender is not None and target_sys in (0, sender[0]) and target_comp in (0, sender[1])


@dataclass
class AwaitedAcks(Generic[T]):
    """The commands awaited on one vehicle's link, each with a token of the waiter's choosing
    (the shell's: a future). `outgoing` / `incoming` take the frames the guard passes.
    A handful are awaited at a time (a UAV's goto), so a list is the whole index."""

    _awaited: list[_Awaited[T]] = field(default_factory=list)
    answered: int = 0  # commands `incoming` found answered (a look at a run, and tests)

    def expect(self, command: int, token: T, prelude: int | None = None) -> None:
        """Await `command`. `prelude`: MAVSDK's goto sends a mode change first when the vehicle
        is not holding, and a refused mode change is the goto's answer (no reposition follows)."""
        self._awaited.append(_Awaited(token, command, prelude))

    def forget(self, token: T) -> None:
        """The waiter has its answer another way (or has given up)."""
        self._awaited = [a for a in self._awaited if a.token is not token]

    @property
    def waiting(self) -> bool:
        return bool(self._awaited)

    def outgoing(self, raw: bytes, now_s: float) -> None:
        """A frame passed toward the vehicle at `now_s`: an awaited command (or its prelude)
        sent, or sent again (a retransmission)."""
        c = command_of(raw)
        if c is None:
            return
        for a in self._awaited:
            if a.command == c[0] and a.sender is None:
                a.sender, a.sent_s = (c[1], c[2]), now_s
            elif a.prelude == c[0] and a.sender is None and a.prelude_sender is None:
                a.prelude_sender, a.sent_s = (c[1], c[2]), now_s

    def sent_s(self, token: T) -> float | None:
        """When the waiter's latest stage first went out (its prelude, then the command): MAVSDK
        gives up on a command a fixed time after its first send, and a goto that changes the mode
        first has two such waits. None: nothing sent yet (or not awaited)."""
        return next((a.sent_s for a in self._awaited if a.token is token), None)

    def incoming(self, raw: bytes) -> tuple[T, int] | None:
        """A frame passed from the vehicle: the token its final ack answers, with the ack's
        MAV_RESULT, if any. One ack answers one command, the oldest sent of its id, as MAVSDK
        finishes its first such work; a prelude's ack answers only when it is a refusal."""
        ack = ack_of(raw) if self._awaited else None
        if ack is None:
            return None
        command, result, target_sys, target_comp = ack
        if result not in FINAL_RESULTS:
            return None
        for a in self._awaited:
            if a.command == command and _to(a.sender, target_sys, target_comp) or \
                    result != MAV_RESULT_ACCEPTED and a.sender is None and a.prelude == command \
                    and _to(a.prelude_sender, target_sys, target_comp):
                self._awaited.remove(a)
                self.answered += 1
                return a.token, result
        return None
