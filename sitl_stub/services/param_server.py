"""The vehicle side of the MAVLink PARAM protocol: read by name or index, list, set with echo.

A name or index the vehicle does not have is answered as PX4 main's MavlinkParametersManager
answers it (src/modules/mavlink/mavlink_parameters.cpp, send_error): PARAM_ERROR with
MAV_PARAM_ERROR_DOES_NOT_EXIST to the sender, for PARAM_REQUEST_READ by name (param_index -1) or
by index, and for PARAM_SET, instead of the silence of PX4 releases before PARAM_ERROR existed.
A PARAM_SET of a type other than INT32 / REAL32 is TYPE_UNSUPPORTED, one whose type is not the
parameter's TYPE_MISMATCH, and `_HASH_CHECK` is READ_ONLY, in that order, as PX4 main
(daa89a91) checks them in `MavlinkParametersManager::handle_message`. PX4 then sets any value;
the stub refuses one outside the definition's min / max or not finite (echoing the value in
force), so that its physics never reads one.
"""

from __future__ import annotations

from ..vehicle.params import ParamStore, ParamType, decode_bytewise, encode_bytewise
from ..wire.messages import ParamError, ParamRequestList, ParamRequestRead, ParamSet, ParamValue

MAV_PARAM_ERROR_DOES_NOT_EXIST = 1
MAV_PARAM_ERROR_READ_ONLY = 5
MAV_PARAM_ERROR_TYPE_UNSUPPORTED = 6  # common.xml; pymavlink 2.4's dialect stops at 5
MAV_PARAM_ERROR_TYPE_MISMATCH = 7
HASH_PARAM = "_HASH_CHECK"
# PX4 sends a requested list up to 20 PARAM_VALUEs a MAVLink main-loop pass on UDP
# (MavlinkParametersManager::send), bounded by the link's free buffer: a few thousand a second.
# The stub sends LIST_BATCH a 25 Hz tick, 2,500 a second, 1244 parameters in half a second,
# each burst small enough for a client's default UDP receive buffer (about 200 datagrams).
LIST_BATCH = 100


class ParamServer:
    def __init__(self, store: ParamStore) -> None:
        self.store = store
        self._list_next: int | None = None  # the index a list being sent goes on from

    def value_message(self, name: str) -> ParamValue:
        definition = self.store.definition(name)
        assert definition is not None
        return ParamValue(
            name,
            encode_bytewise(self.store[name], definition.type),
            int(definition.type),
            self.store.count,
            self.store.index_of(name),
        )

    def on_read(self, msg: ParamRequestRead, src: tuple[int, int]) -> list[ParamValue | ParamError]:
        if msg.param_index >= 0:
            definition = self.store.by_index(msg.param_index)
            if definition is None:
                return [ParamError(*src, "", msg.param_index, MAV_PARAM_ERROR_DOES_NOT_EXIST)]
            return [self.value_message(definition.name)]
        if msg.param_id not in self.store:
            return [ParamError(*src, msg.param_id, -1, MAV_PARAM_ERROR_DOES_NOT_EXIST)]
        return [self.value_message(msg.param_id)]

    def on_list(self, msg: ParamRequestList) -> list[ParamValue]:
        """Start (or restart, as PX4 does) sending the whole list; its first batch at once."""
        self._list_next = 0
        return self.pump()

    def pump(self, batch: int = LIST_BATCH) -> list[ParamValue]:
        """The list's next batch, if a list is being sent (called every tick)."""
        if self._list_next is None:
            return []
        end = min(self._list_next + batch, self.store.count)
        out = [self.value_message(self.store.by_index(i).name) for i in range(self._list_next, end)]  # type: ignore[union-attr]
        self._list_next = None if end >= self.store.count else end
        return out

    def on_set(self, msg: ParamSet, src: tuple[int, int]) -> list[ParamValue | ParamError]:
        if msg.param_id == HASH_PARAM:
            return [ParamError(*src, msg.param_id, -1, MAV_PARAM_ERROR_READ_ONLY)]
        definition = self.store.definition(msg.param_id)
        if definition is None:
            return [ParamError(*src, msg.param_id, -1, MAV_PARAM_ERROR_DOES_NOT_EXIST)]
        if msg.param_type not in (ParamType.INT32, ParamType.REAL32):
            return [ParamError(*src, msg.param_id, -1, MAV_PARAM_ERROR_TYPE_UNSUPPORTED)]
        if msg.param_type != definition.type:
            return [ParamError(*src, msg.param_id, -1, MAV_PARAM_ERROR_TYPE_MISMATCH)]
        value = decode_bytewise(msg.param_value, msg.param_type)
        if value is not None:
            self.store.set(msg.param_id, value)
        # Echo the value now in force, changed or not: that is how the client learns the outcome.
        return [self.value_message(msg.param_id)]
