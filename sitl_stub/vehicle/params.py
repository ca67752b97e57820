"""One vehicle's PX4 parameters (the table is `param_table.py`) and PX4's PARAM value encoding.

PX4 speaks the PARAM protocol with byte-wise encoding: an INT32 parameter travels as the four
bytes of the int reinterpreted as a float32 (MAVSDK decodes it that way for PX4 autopilots).
"""

from __future__ import annotations

import math
import struct

from .param_table import PX4_PARAMS, ParamDef, ParamType

_BY_NAME: dict[str, ParamDef] = {p.name: p for p in PX4_PARAMS}
_INDEX: dict[str, int] = {p.name: i for i, p in enumerate(PX4_PARAMS)}


def encode_bytewise(value: float, param_type: ParamType) -> float:
    """The float32 that carries `value` on the wire."""
    if param_type == ParamType.INT32:
        wire: float = struct.unpack("<f", struct.pack("<i", int(value)))[0]
        return wire
    return float(value)


def decode_bytewise(wire_value: float, param_type: int) -> float | None:
    """The value a PARAM_SET carries, or None if it cannot be a value of that type."""
    if param_type == ParamType.INT32:
        try:
            return float(struct.unpack("<i", struct.pack("<f", wire_value))[0])
        except (OverflowError, struct.error):
            return None
    if param_type == ParamType.REAL32:
        return wire_value if math.isfinite(wire_value) else None
    return None


class ParamStore:
    """One vehicle's parameter values."""

    def __init__(self, overrides: dict[str, float] | None = None) -> None:
        self._values: dict[str, float] = {p.name: float(p.default) for p in PX4_PARAMS}
        for name, value in (overrides or {}).items():
            if name not in _BY_NAME:
                raise KeyError(f"unknown parameter {name!r}")
            self._values[name] = float(value)
        self.version = 0  # bumped by every change: whoever derives values from the store can cache them

    def __getitem__(self, name: str) -> float:
        return self._values[name]

    def __contains__(self, name: str) -> bool:
        return name in self._values

    @property
    def count(self) -> int:
        return len(PX4_PARAMS)

    def definition(self, name: str) -> ParamDef | None:
        return _BY_NAME.get(name)

    def index_of(self, name: str) -> int:
        return _INDEX[name]

    def by_index(self, index: int) -> ParamDef | None:
        if 0 <= index < len(PX4_PARAMS):
            return PX4_PARAMS[index]
        return None

    def set(self, name: str, value: float) -> bool:
        """Set a value if it is within the parameter's range; False (and no change) otherwise."""
        definition = _BY_NAME.get(name)
        if definition is None or not math.isfinite(value):
            return False
        if not definition.min_value <= value <= definition.max_value:
            return False
        if definition.type == ParamType.INT32:
            value = float(int(value))
        self._values[name] = value
        self.version += 1
        return True


__all__ = ["PX4_PARAMS", "ParamDef", "ParamStore", "ParamType", "decode_bytewise", "encode_bytewise"]
