"""The PX4 parameter table: names, types and PX4 defaults for what the stub acts on.

PX4 speaks the PARAM protocol with byte-wise encoding: an INT32 parameter travels as the four
bytes of the int reinterpreted as a float32 (MAVSDK decodes it that way for PX4 autopilots).
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from enum import IntEnum


class ParamType(IntEnum):
    """MAV_PARAM_TYPE values used here."""

    INT32 = 6
    REAL32 = 9


@dataclass(frozen=True)
class ParamDef:
    name: str
    type: ParamType
    default: float
    min_value: float
    max_value: float


# PX4 v1.14 defaults. Order is the PARAM protocol index order.
PX4_PARAMS: tuple[ParamDef, ...] = (
    ParamDef("MIS_TAKEOFF_ALT", ParamType.REAL32, 2.5, 0.0, 1000.0),
    ParamDef("RTL_RETURN_ALT", ParamType.REAL32, 60.0, 0.0, 1000.0),
    ParamDef("MPC_XY_CRUISE", ParamType.REAL32, 5.0, 3.0, 20.0),
    ParamDef("MPC_XY_VEL_MAX", ParamType.REAL32, 12.0, 0.0, 20.0),
    ParamDef("MPC_Z_VEL_MAX_UP", ParamType.REAL32, 3.0, 0.5, 8.0),
    ParamDef("MPC_Z_VEL_MAX_DN", ParamType.REAL32, 1.5, 0.5, 4.0),
    ParamDef("MPC_TKO_SPEED", ParamType.REAL32, 1.5, 1.0, 5.0),
    ParamDef("MPC_LAND_SPEED", ParamType.REAL32, 0.7, 0.6, 4.0),
    ParamDef("MPC_LAND_ALT1", ParamType.REAL32, 10.0, 0.0, 122.0),
    ParamDef("MPC_LAND_ALT2", ParamType.REAL32, 5.0, 0.0, 122.0),
    ParamDef("MPC_ACC_HOR", ParamType.REAL32, 3.0, 2.0, 15.0),
    ParamDef("MPC_ACC_UP_MAX", ParamType.REAL32, 4.0, 2.0, 15.0),
    ParamDef("MPC_ACC_DOWN_MAX", ParamType.REAL32, 3.0, 2.0, 15.0),
    ParamDef("MPC_YAWRAUTO_MAX", ParamType.REAL32, 45.0, 5.0, 360.0),
    ParamDef("COM_DL_LOSS_T", ParamType.INT32, 10, 5, 300),
    ParamDef("NAV_DLL_ACT", ParamType.INT32, 0, 0, 6),
    ParamDef("COM_FAIL_ACT_T", ParamType.REAL32, 5.0, 0.0, 25.0),
    ParamDef("COM_LOW_BAT_ACT", ParamType.INT32, 0, 0, 3),
    ParamDef("BAT_LOW_THR", ParamType.REAL32, 0.15, 0.12, 0.5),
    ParamDef("BAT_CRIT_THR", ParamType.REAL32, 0.07, 0.05, 0.5),
    ParamDef("BAT_EMERGEN_THR", ParamType.REAL32, 0.05, 0.03, 0.5),
    ParamDef("COM_DISARM_LAND", ParamType.REAL32, 2.0, -1.0, 20.0),
    ParamDef("COM_DISARM_PRFLT", ParamType.REAL32, 10.0, -1.0, 20.0),
    ParamDef("MAV_SYS_ID", ParamType.INT32, 1, 1, 250),
    ParamDef("MAV_TYPE", ParamType.INT32, 2, 0, 22),
)

_BY_NAME: dict[str, ParamDef] = {p.name: p for p in PX4_PARAMS}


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
        return PX4_PARAMS.index(_BY_NAME[name])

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
        return True
