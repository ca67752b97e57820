"""PX4's parameter table: every parameter a PX4 SITL `make px4_sitl gz_x500` vehicle
(SYS_AUTOSTART 4001) has, read from PX4-Autopilot's own definitions by
`sitl_stub/tools/px4_params.py` into `px4_sitl_params.json.gz` (beside this file, with the PX4
commit it was read from; the stub's README says how to regenerate it).

Defaults are the definition's, overridden where the SITL start-up scripts set another
(`ROMFS/px4fmu_common/init.d-posix/rcS`, `init.d/rc.mc_defaults`, the airframe
`init.d-posix/airframes/4001_gz_x500`, ...). Enum, bitmask and boolean parameters are INT32 in
PX4. Ranges are the definition's min / max (an enum without them spans its values, a boolean
0..1); anything else gets the type's wide range (FLOAT32 +-1e9, INT32 the int32 range). The
order is PX4's: sorted by name, the index a PARAM_VALUE carries.

The stub *acts* on: MIS_TAKEOFF_ALT, RTL_RETURN_ALT, MPC_* speeds and accelerations
(MPC_Z_V_AUTO_* in auto modes), NAV_ACC_RAD, NAV_MC_ALT_RAD, COM_DL_LOSS_T, NAV_DLL_ACT,
COM_DLL_EXCEPT, COM_RC_IN_MODE, COM_FAIL_ACT_T, COM_LOW_BAT_ACT, BAT_*_THR, COM_DISARM_*,
COM_OF_LOSS_T, COM_OBL_RC_ACT, NAV_RCL_ACT, GF_ACTION, GF_MAX_HOR_DIST, GF_MAX_VER_DIST,
SYS_FAILURE_EN, FLW_TGT_*, MAV_SYS_ID. Every other parameter is stored, listed and settable
but changes nothing; tests/stub/test_param_defaults.py pins the values of those it acts on.
"""

from __future__ import annotations

import gzip
import json
from dataclasses import dataclass
from enum import IntEnum
from pathlib import Path

DATA_FILE = Path(__file__).with_name("px4_sitl_params.json.gz")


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


_I32_MIN, _I32_MAX = -(2**31), 2**31 - 1
_F_WIDE = 1e9


def _definition(name: str, kind: str, default: float, lo: float | None, hi: float | None) -> ParamDef:
    if kind == "INT32":
        return ParamDef(name, ParamType.INT32, default, _I32_MIN if lo is None else lo, _I32_MAX if hi is None else hi)
    return ParamDef(name, ParamType.REAL32, default, -_F_WIDE if lo is None else lo, _F_WIDE if hi is None else hi)


def load(path: Path = DATA_FILE) -> tuple[str, tuple[ParamDef, ...]]:
    """The PX4 commit the data was read from, and its parameters in PX4's index order."""
    doc = json.loads(gzip.decompress(path.read_bytes()))
    return doc["px4_commit"], tuple(_definition(*row) for row in sorted(doc["params"]))


PX4_COMMIT, PX4_PARAMS = load()
