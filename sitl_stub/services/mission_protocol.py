"""The vehicle side of the MAVLink mission protocol, for missions, geofences and rally points.

A sans-IO state machine like `Vehicle`: `on_message(received, sender, now_wall_s)` and
`tick(now_wall_s)` return `Send`s. One transfer at a time, in one of three states:

  IDLE       -> MISSION_COUNT n>0 -> RECEIVING (request item 0 .. n-1, MISSION_REQUEST_INT)
                MISSION_COUNT 0   -> that type cleared, MISSION_ACK ACCEPTED
                MISSION_REQUEST_LIST -> MISSION_COUNT, then SENDING while items are requested
                MISSION_CLEAR_ALL -> cleared, MISSION_ACK ACCEPTED
  RECEIVING  -> last item stored -> the new list replaces the old one, MISSION_ACK ACCEPTED
                any MISSION_ACK from the partner -> cancelled, old list kept
                a bad item -> MISSION_ACK with the error, old list kept
  SENDING    -> MISSION_ACK from the partner (or 5 s of silence) -> IDLE

Rules taken from PX4's MavlinkMissionManager (src/modules/mavlink/mavlink_mission.cpp) and the
MAVLink mission protocol spec: a request is repeated every 0.25 s (MAVLINK_MISSION_RETRY_TIMEOUT)
until the item comes, the transfer is dropped after 5 s without a message from the partner
(MAVLINK_MISSION_PROTOCOL_TIMEOUT, with "Operation timeout"); a MISSION_COUNT during a transfer
restarts it only if item 0 never came (the first request was lost), otherwise MISSION_ACK ERROR
(busy); an item that repeats the previous one is a duplicate and ignored, any other out-of-order
item gets the expected one re-requested; the last item arriving again after the transfer means
the ACK was lost, and the ACK is repeated. Capacities: fence 63 items and rally 8 as PX4's dataman
(DM_KEY_FENCE_POINTS_MAX - 1, DM_KEY_SAFE_POINTS_MAX); missions 500 (the stub's choice).
A deprecated float MISSION_REQUEST / MISSION_ITEM partner is answered in kind, as PX4 does.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from ..vehicle.mission_store import MissionStore
from ..wire.messages import Received, Send, StatusText
from ..wire.mission_messages import (
    FENCE_CIRCLE_EXCLUSION,
    FENCE_POLYGON_EXCLUSION,
    FENCE_POLYGON_INCLUSION,
    FENCE_RETURN_POINT,
    FRAME_GLOBAL,
    FRAME_MISSION,
    FRAME_RELATIVE,
    RALLY_POINT,
    MissionAckIn,
    MissionAckOut,
    MissionClearAll,
    MissionCount,
    MissionCountOut,
    MissionItem,
    MissionItemIn,
    MissionItemOut,
    MissionRequest,
    MissionRequestList,
    MissionRequestOut,
    MissionResult,
    MissionType,
)
from ..wire.modes import Severity

PROTOCOL_TIMEOUT_S = 5.0
RETRY_TIMEOUT_S = 0.25
MAX_ITEMS: dict[MissionType, int] = {MissionType.MISSION: 500, MissionType.FENCE: 63, MissionType.RALLY: 8}

Address = tuple[str, int]

_POSITION_FRAMES = (*FRAME_GLOBAL, *FRAME_RELATIVE, 10, 11)
# MAV_CMD values a PX4 mission may carry in MAV_FRAME_MISSION (DO_* / CONDITION_* / NAV_DELAY ...).
_MISSION_FRAME_COMMANDS = frozenset({
    20, 93, 112, 114, 115, 177, 178, 179, 183, 184, 189, 195, 197, 200, 201, 203, 205, 206, 211,
    214, 216, 220, 224, 530, 531, 1000, 1001, 2000, 2001, 2003, 2004, 2500, 2501, 3000, 42600,
})


class _State(Enum):
    IDLE = "idle"
    RECEIVING = "receiving"
    SENDING = "sending"


@dataclass
class _Transfer:
    mission_type: MissionType
    partner: tuple[int, int]
    address: Address
    count: int
    legacy: bool = False
    next_seq: int = 0
    items: list[MissionItem] = field(default_factory=list)
    last_heard_wall_s: float = 0.0
    last_request_wall_s: float = 0.0


def validate_item(item: MissionItem, mission_type: MissionType) -> MissionResult:
    """PX4's per-item checks (MavlinkMissionManager::parse_mavlink_mission_item)."""
    if mission_type == MissionType.MISSION:
        if item.frame == FRAME_MISSION:
            return MissionResult.ACCEPTED if item.command in _MISSION_FRAME_COMMANDS else MissionResult.UNSUPPORTED
        if item.frame not in _POSITION_FRAMES:
            return MissionResult.UNSUPPORTED_FRAME
    elif mission_type == MissionType.FENCE:
        if item.command not in range(FENCE_RETURN_POINT, FENCE_CIRCLE_EXCLUSION + 1):
            return MissionResult.UNSUPPORTED
        if item.frame not in _POSITION_FRAMES:
            return MissionResult.UNSUPPORTED_FRAME
        if item.command in (FENCE_POLYGON_INCLUSION, FENCE_POLYGON_EXCLUSION) and not item.p1 >= 3:
            return MissionResult.INVALID_PARAM1  # a polygon needs at least 3 vertices
        # A circle's radius is copied as sent, 0 included (mavlink_mission.cpp checks none).
    else:
        if item.command != RALLY_POINT:
            return MissionResult.UNSUPPORTED
        if item.frame not in _POSITION_FRAMES:
            return MissionResult.UNSUPPORTED_FRAME
    if item.frame in _POSITION_FRAMES:
        if not -900_000_000 <= item.x <= 900_000_000:
            return MissionResult.INVALID_PARAM5_X
        if not -1_800_000_000 <= item.y <= 1_800_000_000:
            return MissionResult.INVALID_PARAM6_Y
    return MissionResult.ACCEPTED


def validate_fence(items: list[MissionItem]) -> MissionResult:
    """Polygon vertices come in runs of p1 consecutive items of one kind."""
    i = 0
    while i < len(items):
        it = items[i]
        if it.command in (FENCE_POLYGON_INCLUSION, FENCE_POLYGON_EXCLUSION):
            n = int(it.p1)
            run = items[i : i + n]
            if len(run) != n or any(v.command != it.command or int(v.p1) != n for v in run):
                return MissionResult.INVALID
            i += n
        else:
            i += 1
    return MissionResult.ACCEPTED


class MissionServer:
    def __init__(self, store: MissionStore) -> None:
        self.store = store
        self._state = _State.IDLE
        self._transfer: _Transfer | None = None
        self._completed: tuple[tuple[int, int], MissionItem] | None = None  # for a lost final ACK
        self._completed_type = MissionType.MISSION

    @property
    def busy(self) -> bool:
        return self._state != _State.IDLE

    # ----- input ----------------------------------------------------------------------------

    def on_message(self, received: Received, sender: Address, now_wall_s: float) -> list[Send]:
        msg = received.msg
        partner = (received.src_system, received.src_component)
        if getattr(msg, "target_component", 0) not in (0, 1):
            return []
        t = self._transfer
        if t is not None and t.partner == partner:
            t.last_heard_wall_s = now_wall_s
        if isinstance(msg, MissionCount):
            return self._on_count(msg, partner, sender, now_wall_s)
        if isinstance(msg, MissionItemIn):
            return self._on_item(msg, partner, sender, now_wall_s)
        if isinstance(msg, MissionRequestList):
            return self._on_request_list(msg, partner, sender, now_wall_s)
        if isinstance(msg, MissionRequest):
            return self._on_request(msg, partner, sender, now_wall_s)
        if isinstance(msg, MissionAckIn):
            return self._on_ack(msg, partner)
        if isinstance(msg, MissionClearAll):
            return self._on_clear(msg, partner, sender)
        return []

    def _ack(self, partner: tuple[int, int], address: Address, result: MissionResult,
             mission_type: int, opaque_id: int = 0) -> Send:
        return Send(MissionAckOut(partner[0], partner[1], int(result), int(mission_type), opaque_id), address)

    def _on_count(self, msg: MissionCount, partner: tuple[int, int], sender: Address, now_wall_s: float) -> list[Send]:
        if msg.mission_type not in MAX_ITEMS:
            return [self._ack(partner, sender, MissionResult.UNSUPPORTED, msg.mission_type)]
        mission_type = MissionType(msg.mission_type)
        t = self._transfer
        if self._state == _State.RECEIVING and t is not None:
            if t.partner == partner and t.next_seq == 0:
                self._state = _State.IDLE  # our first request was lost: start over with this count
            else:
                return [self._ack(partner, sender, MissionResult.ERROR, msg.mission_type),
                        Send(StatusText(Severity.CRITICAL,
                                        f"WPM: MISSION_COUNT ERROR: busy, already receiving seq {t.next_seq}"), None)]
        elif self._state == _State.SENDING:
            if t is not None and t.partner != partner:
                return [self._ack(partner, sender, MissionResult.ERROR, msg.mission_type)]
            self._state = _State.IDLE  # the partner gave up on its download and now uploads
        if msg.count == 0:
            self.store.replace(mission_type, [])
            return [self._ack(partner, sender, MissionResult.ACCEPTED, mission_type, 0)]
        if msg.count > MAX_ITEMS[mission_type]:
            return [self._ack(partner, sender, MissionResult.NO_SPACE, mission_type)]
        self._state = _State.RECEIVING
        self._transfer = _Transfer(mission_type, partner, sender, msg.count, last_heard_wall_s=now_wall_s)
        return [self._request(now_wall_s)]

    def _request(self, now_wall_s: float) -> Send:
        t = self._transfer
        assert t is not None
        t.last_request_wall_s = now_wall_s
        out = MissionRequestOut(t.partner[0], t.partner[1], t.next_seq, int(t.mission_type), legacy=t.legacy)
        return Send(out, t.address)

    def _on_item(self, msg: MissionItemIn, partner: tuple[int, int], sender: Address, now_wall_s: float) -> list[Send]:
        t = self._transfer
        item = msg.item
        if self._state != _State.RECEIVING or t is None or t.partner != partner:
            done = self._completed
            if done is not None and done[0] == partner and done[1] == item:
                # The final ACK was lost and the partner sent its last item again.
                return [self._ack(partner, sender, MissionResult.ACCEPTED, self._completed_type,
                                  self.store.opaque_id(self._completed_type))]
            return [self._ack(partner, sender, MissionResult.ERROR, item.mission_type)]
        t.legacy = msg.legacy
        if item.mission_type != t.mission_type:
            self._abort()
            return [self._ack(partner, sender, MissionResult.INVALID, item.mission_type)]
        if item.seq != t.next_seq:
            if item.seq == t.next_seq - 1:
                return []  # a duplicate of the item we already have
            return [self._request(now_wall_s)]
        result = validate_item(item, t.mission_type)
        if result != MissionResult.ACCEPTED:
            self._abort()
            return [self._ack(partner, sender, result, t.mission_type)]
        t.items.append(MissionItem(item.seq, item.frame, item.command, 0, item.autocontinue,
                                   item.p1, item.p2, item.p3, item.p4, item.x, item.y, item.z, t.mission_type))
        t.next_seq += 1
        if t.next_seq < t.count:
            return [self._request(now_wall_s)]
        if t.mission_type == MissionType.FENCE:
            result = validate_fence(t.items)
            if result != MissionResult.ACCEPTED:
                self._abort()
                return [self._ack(partner, sender, result, t.mission_type)]
        self.store.replace(t.mission_type, t.items)
        self._completed = (partner, item)
        self._completed_type = t.mission_type
        self._abort()
        return [self._ack(partner, sender, MissionResult.ACCEPTED, self._completed_type,
                          self.store.opaque_id(self._completed_type))]

    def _on_request_list(self, msg: MissionRequestList, partner: tuple[int, int], sender: Address,
                         now_wall_s: float) -> list[Send]:
        if msg.mission_type not in MAX_ITEMS:
            return [self._ack(partner, sender, MissionResult.UNSUPPORTED, msg.mission_type)]
        t = self._transfer
        other_download = self._state == _State.SENDING and t is not None and t.partner != partner
        if self._state == _State.RECEIVING or other_download:
            return [self._ack(partner, sender, MissionResult.ERROR, msg.mission_type)]
        mission_type = MissionType(msg.mission_type)
        count = len(self.store.lists[mission_type])
        opaque_id = self.store.opaque_id(mission_type)
        out = Send(MissionCountOut(partner[0], partner[1], count, int(mission_type), opaque_id), sender)
        if count == 0:
            self._abort()
            return [out]
        self._state = _State.SENDING
        self._transfer = _Transfer(mission_type, partner, sender, count, last_heard_wall_s=now_wall_s)
        return [out]

    def _on_request(self, msg: MissionRequest, partner: tuple[int, int], sender: Address,
                    now_wall_s: float) -> list[Send]:
        if msg.mission_type not in MAX_ITEMS:
            return [self._ack(partner, sender, MissionResult.UNSUPPORTED, msg.mission_type)]
        mission_type = MissionType(msg.mission_type)
        items = self.store.lists[mission_type]
        t = self._transfer
        if self._state == _State.RECEIVING:
            return [self._ack(partner, sender, MissionResult.ERROR, mission_type)]
        if not 0 <= msg.seq < len(items):
            return [self._ack(partner, sender, MissionResult.INVALID_SEQUENCE, mission_type)]
        if self._state == _State.IDLE or t is None or t.partner != partner or t.mission_type != mission_type:
            self._state = _State.SENDING
            self._transfer = _Transfer(mission_type, partner, sender, len(items), last_heard_wall_s=now_wall_s)
        src = items[msg.seq]
        item = MissionItem(src.seq, src.frame, src.command, 0, src.autocontinue, src.p1, src.p2, src.p3, src.p4,
                           src.x, src.y, src.z, int(mission_type))
        return [Send(MissionItemOut(partner[0], partner[1], item, legacy=msg.legacy), sender)]

    def _on_ack(self, msg: MissionAckIn, partner: tuple[int, int]) -> list[Send]:
        t = self._transfer
        if t is not None and t.partner == partner and self._state != _State.IDLE:
            self._abort()  # SENDING: the download is complete; RECEIVING: the partner cancelled
        return []

    def _on_clear(self, msg: MissionClearAll, partner: tuple[int, int], sender: Address) -> list[Send]:
        if self._state == _State.RECEIVING:
            return [self._ack(partner, sender, MissionResult.ERROR, msg.mission_type)]
        if msg.mission_type == MissionType.ALL:
            for mission_type in MAX_ITEMS:
                self.store.replace(mission_type, [])
        elif msg.mission_type in MAX_ITEMS:
            self.store.replace(MissionType(msg.mission_type), [])
        else:
            return [self._ack(partner, sender, MissionResult.UNSUPPORTED, msg.mission_type)]
        self._abort()
        return [self._ack(partner, sender, MissionResult.ACCEPTED, msg.mission_type)]

    def _abort(self) -> None:
        self._state = _State.IDLE
        self._transfer = None

    # ----- time -----------------------------------------------------------------------------

    def tick(self, now_wall_s: float) -> list[Send]:
        t = self._transfer
        if self._state == _State.IDLE or t is None:
            return []
        if now_wall_s - t.last_heard_wall_s > PROTOCOL_TIMEOUT_S:
            receiving = self._state == _State.RECEIVING
            self._abort()
            return [Send(StatusText(Severity.CRITICAL, "Operation timeout"), None)] if receiving else []
        if self._state == _State.RECEIVING and now_wall_s - t.last_request_wall_s > RETRY_TIMEOUT_S:
            return [self._request(now_wall_s)]
        return []
