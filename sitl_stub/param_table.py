"""PX4's parameter table for the groups ground stations and MAVSDK users commonly touch.

Values are PX4's defaults, ranges and types as its parameter definitions give them (checked
against PX4 main, 2026, for COM_*, NAV_DLL/RCL_*, RTL_*, MPC_ autonomous / takeoff-land, GF_*;
enum parameters are INT32 in PX4)
(`src/modules/commander/commander_params.c`, `src/modules/navigator/*_params.{c,yaml}`,
`src/modules/mc_pos_control/*_params.c`, `src/modules/mavlink/mavlink_params.c`,
`src/lib/battery/battery_params.c`, the IRIS SITL airframe for SYS_AUTOSTART).
A definition without a documented bound gets the type's wide range (FLOAT32 +-1e9, INT32 the
int32 range), as PX4 itself only clamps where the definition names @min / @max.

The stub *acts* on: MIS_TAKEOFF_ALT, RTL_RETURN_ALT, MPC_* speeds and accelerations
(MPC_Z_V_AUTO_* in auto modes), NAV_ACC_RAD,
NAV_MC_ALT_RAD, COM_DL_LOSS_T, NAV_DLL_ACT, COM_FAIL_ACT_T, COM_LOW_BAT_ACT, BAT_*_THR,
COM_DISARM_*, COM_OF_LOSS_T, COM_OBL_RC_ACT, GF_ACTION, GF_MAX_HOR_DIST, GF_MAX_VER_DIST,
MAV_SYS_ID. Every other parameter is stored, listed and settable but changes nothing.
"""

from __future__ import annotations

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


_I32_MIN, _I32_MAX = -(2**31), 2**31 - 1
_F_WIDE = 1e9


def _i(name: str, default: int, lo: int = _I32_MIN, hi: int = _I32_MAX) -> ParamDef:
    return ParamDef(name, ParamType.INT32, default, lo, hi)


def _f(name: str, default: float, lo: float = -_F_WIDE, hi: float = _F_WIDE) -> ParamDef:
    return ParamDef(name, ParamType.REAL32, default, lo, hi)


# Order is the PARAM protocol index order (the first 25 keep the indices they always had).
PX4_PARAMS: tuple[ParamDef, ...] = (
    _f("MIS_TAKEOFF_ALT", 2.5, 0.0, 1000.0),
    _f("RTL_RETURN_ALT", 60.0, 0.0),
    _f("MPC_XY_CRUISE", 5.0, 3.0, 20.0),
    _f("MPC_XY_VEL_MAX", 12.0, 0.0, 20.0),
    _f("MPC_Z_VEL_MAX_UP", 3.0, 0.5, 8.0),
    _f("MPC_Z_VEL_MAX_DN", 1.5, 0.5, 4.0),
    _f("MPC_TKO_SPEED", 1.5, 1.0, 5.0),
    _f("MPC_LAND_SPEED", 0.7, 0.6),
    _f("MPC_LAND_ALT1", 10.0, 0.0, 122.0),
    _f("MPC_LAND_ALT2", 5.0, 0.0, 122.0),
    _f("MPC_ACC_HOR", 3.0, 2.0, 15.0),
    _f("MPC_ACC_UP_MAX", 4.0, 2.0, 15.0),
    _f("MPC_ACC_DOWN_MAX", 3.0, 2.0, 15.0),
    _f("MPC_YAWRAUTO_MAX", 60.0, 5.0, 360.0),
    _i("COM_DL_LOSS_T", 10, 5, 300),
    _i("NAV_DLL_ACT", 0, 0, 6),
    _f("COM_FAIL_ACT_T", 5.0, 0.0, 25.0),
    _i("COM_LOW_BAT_ACT", 0, 0, 3),
    _f("BAT_LOW_THR", 0.15, 0.12, 0.5),
    _f("BAT_CRIT_THR", 0.07, 0.05, 0.5),
    _f("BAT_EMERGEN_THR", 0.05, 0.03, 0.5),
    _f("COM_DISARM_LAND", 2.0),
    _f("COM_DISARM_PRFLT", 10.0),
    _i("MAV_SYS_ID", 1, 1, 250),
    _i("MAV_TYPE", 2, 0, 22),
    # --- system
    _i("SYS_AUTOSTART", 10015, 0, 9999999),  # 10015_gazebo-classic_iris, PX4 SITL's IRIS
    _i("SYS_AUTOCONFIG", 0, 0, 2),
    _i("SYS_HITL", 0, -1, 2),
    _i("SYS_MC_EST_GROUP", 2, 1, 3),
    _i("SYS_HAS_GPS", 1, 0, 1),
    _i("SYS_HAS_MAG", 1, 0, 4),
    _i("SYS_HAS_BARO", 1, 0, 1),
    _i("MAV_COMP_ID", 1, 1, 250),
    _i("MAV_PROTO_VER", 0, 0, 2),
    _i("MAV_FWDEXTSP", 1, 0, 1),
    _i("MAV_USEHILGPS", 0, 0, 1),
    # --- commander
    _i("COM_RC_IN_MODE", 3, 0, 8),
    _f("COM_RC_LOSS_T", 0.5, 0.0, 35.0),
    _i("NAV_RCL_ACT", 2, 1, 7),
    _i("COM_RCL_EXCEPT", 0, 0, 31),
    _i("COM_DLL_EXCEPT", 0, 0, 31),
    _f("COM_OF_LOSS_T", 1.0, 0.0, 60.0),
    _i("COM_OBL_RC_ACT", 0, 0, 7),
    _f("COM_OBC_LOSS_T", 5.0, 0.0, 60.0),
    _i("COM_QC_ACT", 0, -1, 2),
    _i("COM_POSCTL_NAVL", 0, 0, 1),
    _i("COM_ARM_WO_GPS", 1, 0, 2),
    _i("COM_ARM_SWISBTN", 0, 0, 1),
    _i("COM_ARM_MAG_STR", 2, 0, 2),
    _i("COM_ARM_MAG_ANG", 60, 3, 180),
    _f("COM_ARM_EKF_POS", 0.5, 0.1, 1.0),
    _f("COM_ARM_EKF_VEL", 0.5, 0.1, 1.0),
    _f("COM_ARM_EKF_HGT", 1.0, 0.1, 1.0),
    _f("COM_ARM_EKF_YAW", 0.5, 0.1, 1.0),
    _f("COM_ARM_IMU_ACC", 0.7, 0.1, 1.0),
    _f("COM_ARM_IMU_GYR", 0.25, 0.02, 0.3),
    _i("COM_ARM_CHK_ESCS", 0, 0, 1),
    _i("COM_PREARM_MODE", 0, 0, 2),
    _i("COM_ARMABLE", 1, 0, 1),
    _f("COM_KILL_DISARM", 5.0, 0.0, 30.0),
    _f("COM_LKDOWN_TKO", 3.0, -1.0, 5.0),
    _f("COM_SPOOLUP_TIME", 1.0, 0.0, 30.0),
    _i("COM_TAKEOFF_ACT", 0, 0, 1),
    _f("COM_HOME_H_T", 5.0, 2.0, 15.0),
    _f("COM_HOME_V_T", 10.0, 5.0, 25.0),
    _i("COM_HOME_IN_AIR", 0, 0, 1),
    _f("COM_POS_FS_EPH", 5.0, -1.0, 400.0),
    _f("COM_VEL_FS_EVH", 1.0, 0.0),
    _i("COM_FLTMODE1", -1, -1, 12),
    _i("COM_FLTMODE2", -1, -1, 12),
    _i("COM_FLTMODE3", -1, -1, 12),
    _i("COM_FLTMODE4", -1, -1, 12),
    _i("COM_FLTMODE5", -1, -1, 12),
    _i("COM_FLTMODE6", -1, -1, 12),
    _i("COM_FLT_PROFILE", 0, 0, 2),
    _i("COM_FORCE_SAFETY", 0, 0, 1),
    _i("COM_MOT_TEST_EN", 1, 0, 1),
    _i("COM_HLDL_LOSS_T", 120, 60, 3600),
    _i("COM_HLDL_REG_T", 0, 0, 60),
    _f("COM_CPU_MAX", 95.0, -1.0, 100.0),
    # --- navigator
    _f("NAV_ACC_RAD", 10.0, 0.05, 200.0),
    _f("NAV_MC_ALT_RAD", 0.8, 0.05, 200.0),
    _f("NAV_FW_ALT_RAD", 10.0, 0.05, 200.0),
    _f("NAV_LOITER_RAD", 80.0, 25.0, 1000.0),
    _i("NAV_TRAFF_AVOID", 1, 0, 4),
    _i("NAV_FORCE_VT", 1, 0, 1),
    # --- mission
    _i("MIS_TKO_LAND_REQ", 0, 0, 5),
    _f("MIS_DIST_1WP", 900.0, -1.0, 10000.0),
    _i("MIS_MNT_YAW_CTL", 0, 0, 1),
    _f("MIS_YAW_TMT", -1.0, -1.0, 20.0),
    _f("MIS_YAW_ERR", 12.0, 0.0, 90.0),
    _f("MIS_LND_ABRT_ALT", 30.0, 0.0, 1000.0),
    # --- return
    _f("RTL_DESCEND_ALT", 30.0, 0.0),
    _f("RTL_LAND_DELAY", 0.0, -1.0),
    _f("RTL_MIN_DIST", 10.0, 0.5),
    _i("RTL_TYPE", 0, 0, 6),
    _i("RTL_CONE_ANG", 45, 0, 90),
    _i("RTL_PLD_MD", 0, 0, 2),
    _f("RTL_LOITER_RAD", 80.0, 25.0),
    _f("RTL_TIME_FACTOR", 1.1, 1.0, 2.0),
    _i("RTL_TIME_MARGIN", 100, 0, 3600),
    # --- geofence
    _i("GF_ACTION", 2, 0, 5),
    _i("GF_ALTMODE", 0, 0, 1),
    _i("GF_SOURCE", 0, 0, 1),
    _i("GF_COUNT", -1, -1, 10),
    _f("GF_MAX_HOR_DIST", 0.0, 0.0, 10000.0),
    _f("GF_MAX_VER_DIST", 0.0, 0.0, 10000.0),
    _i("GF_PREDICT", 1, 0, 1),
    # --- multicopter position control
    _f("MPC_THR_HOVER", 0.5, 0.1, 0.8),
    _i("MPC_USE_HTE", 1, 0, 1),
    _f("MPC_THR_MIN", 0.12, 0.05, 1.0),
    _f("MPC_THR_MAX", 1.0, 0.0, 1.0),
    _f("MPC_MANTHR_MIN", 0.08, 0.0, 1.0),
    _f("MPC_TILTMAX_AIR", 45.0, 20.0, 89.0),
    _f("MPC_TILTMAX_LND", 12.0, 0.0, 89.0),
    _f("MPC_MAN_TILT_MAX", 35.0, 0.0, 90.0),
    _f("MPC_MAN_Y_MAX", 150.0, 0.0, 400.0),
    _f("MPC_VEL_MANUAL", 10.0, 3.0, 20.0),
    _f("MPC_XY_P", 0.95, 0.0, 2.0),
    _f("MPC_Z_P", 1.0, 0.0, 1.5),
    _f("MPC_XY_VEL_P_ACC", 1.8, 1.2, 5.0),
    _f("MPC_XY_VEL_I_ACC", 0.4, 0.0, 60.0),
    _f("MPC_XY_VEL_D_ACC", 0.2, 0.1, 2.0),
    _f("MPC_Z_VEL_P_ACC", 4.0, 2.0, 15.0),
    _f("MPC_Z_VEL_I_ACC", 2.0, 0.2, 3.0),
    _f("MPC_Z_VEL_D_ACC", 0.0, 0.0, 2.0),
    _f("MPC_XY_TRAJ_P", 0.5, 0.1, 1.0),
    _f("MPC_XY_ERR_MAX", 2.0, 0.0, 10.0),
    _f("MPC_JERK_AUTO", 4.0, 1.0, 80.0),
    _f("MPC_JERK_MAX", 8.0, 0.5, 500.0),
    _f("MPC_ACC_HOR_MAX", 5.0, 2.0, 15.0),
    _f("MPC_LAND_CRWL", 0.3, 0.1),
    _f("MPC_LAND_VEL_XY", 10.0, 0.0, 10.0),
    _i("MPC_LAND_RC_HELP", 0, 0, 1),
    _f("MPC_TKO_RAMP_T", 3.0, 0.0, 5.0),
    _i("MPC_POS_MODE", 4, 0, 4),
    _i("MPC_ALT_MODE", 0, 0, 2),
    _f("MPC_HOLD_MAX_XY", 0.8, 0.0, 3.0),
    _f("MPC_HOLD_MAX_Z", 0.6, 0.0, 3.0),
    _f("MPC_HOLD_DZ", 0.1, 0.0, 1.0),
    _f("MPC_YAWRAUTO_ACC", 20.0, 5.0, 360.0),
    _i("MPC_YAW_MODE", 0, 0, 5),
    _f("MPC_XY_MAN_EXPO", 0.6, 0.0, 1.0),
    _f("MPC_Z_MAN_EXPO", 0.6, 0.0, 1.0),
    # --- battery
    _i("BAT1_SOURCE", 0, -1, 2),
    _i("BAT1_N_CELLS", 4, 1, 14),
    _f("BAT1_V_CHARGED", 4.05, 0.0, 10.0),
    _f("BAT1_V_EMPTY", 3.6, 0.0, 10.0),
    _f("BAT1_CAPACITY", -1.0, -1.0, 100000.0),
    _f("BAT1_R_INTERNAL", 0.005, -1.0, 0.2),
    _f("BAT1_V_LOAD_DROP", 0.1, 0.07, 0.5),
    _f("BAT_AVRG_CURRENT", 15.0, 0.0, 500.0),
    # --- added after the PX4 main check (multicopter_autonomous_params.yaml): the climb / descent
    # speeds of the autonomous modes (MPC_Z_VEL_MAX_UP/DN are for manual modes and offboard).
    _f("MPC_Z_V_AUTO_UP", 3.0, 0.5, 8.0),
    _f("MPC_Z_V_AUTO_DN", 1.5, 0.5, 4.0),
)
