"""The vehicle side of the MAVLink PARAM protocol: read by name or index, list, set with echo."""

from __future__ import annotations

from .messages import ParamRequestList, ParamRequestRead, ParamSet, ParamValue
from .params import ParamStore, decode_bytewise, encode_bytewise


class ParamServer:
    def __init__(self, store: ParamStore) -> None:
        self.store = store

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

    def on_read(self, msg: ParamRequestRead) -> list[ParamValue]:
        if msg.param_index >= 0:
            definition = self.store.by_index(msg.param_index)
            return [] if definition is None else [self.value_message(definition.name)]
        # PX4 stays silent about names it does not know; the client times out.
        return [self.value_message(msg.param_id)] if msg.param_id in self.store else []

    def on_list(self, msg: ParamRequestList) -> list[ParamValue]:
        return [self.value_message(self.store.by_index(i).name) for i in range(self.store.count)]  # type: ignore[union-attr]

    def on_set(self, msg: ParamSet) -> list[ParamValue]:
        definition = self.store.definition(msg.param_id)
        if definition is None:
            return []
        value = decode_bytewise(msg.param_value, msg.param_type)
        if value is not None:
            self.store.set(msg.param_id, value)
        # Echo the value now in force, changed or not: that is how the client learns the outcome.
        return [self.value_message(msg.param_id)]
