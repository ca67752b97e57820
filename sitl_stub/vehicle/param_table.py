"""PX4's parameter table for the groups ground stations and MAVSDK users commonly touch.

Every entry was checked, name, type and default, against the newest PX4-Autopilot main sources
the reference index holds (2026); `tests/stub/test_param_defaults.py` pins each default next to
the file (and commit) it was read from. PX4 main no longer defines COM_POSCTL_NAVL,
COM_KILL_DISARM, COM_TAKEOFF_ACT, COM_OBC_LOSS_T, COM_LKDOWN_TKO, COM_ARM_EKF_*, GF_ALTMODE,
GF_COUNT, GF_PREDICT, MPC_LAND_RC_HELP (now MPC_AUTO_NUDGING), BAT_AVRG_CURRENT (now
BAT_AVG_I_MC), so the stub does not answer for them either.

Defaults are what a PX4 SITL `make px4_sitl gz_x500` vehicle reports (SYS_AUTOSTART 4001, the
multicopter PX4 main simulates by default): the definition's default, overridden where
`ROMFS/px4fmu_common/init.d-posix/rcS`, `init.d/rc.mc_defaults` or the airframe
`init.d-posix/airframes/4001_gz_x500` set another (marked "SITL:" below). Enum, bitmask and
boolean parameters are INT32 in PX4. Ranges are the definition's min / max; an enum or boolean
without them gets the span of its values, anything else the type's wide range (FLOAT32 +-1e9,
INT32 the int32 range).

The stub *acts* on: MIS_TAKEOFF_ALT, RTL_RETURN_ALT, MPC_* speeds and accelerations
(MPC_Z_V_AUTO_* in auto modes), NAV_ACC_RAD, NAV_MC_ALT_RAD, COM_DL_LOSS_T, NAV_DLL_ACT,
COM_DLL_EXCEPT, COM_RC_IN_MODE, COM_FAIL_ACT_T, COM_LOW_BAT_ACT, BAT_*_THR, COM_DISARM_*,
COM_OF_LOSS_T, COM_OBL_RC_ACT, NAV_RCL_ACT, GF_ACTION, GF_MAX_HOR_DIST, GF_MAX_VER_DIST,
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


def _b(name: str, default: int) -> ParamDef:
    return ParamDef(name, ParamType.INT32, default, 0, 1)


def _f(name: str, default: float, lo: float = -_F_WIDE, hi: float = _F_WIDE) -> ParamDef:
    return ParamDef(name, ParamType.REAL32, default, lo, hi)


# Order is the PARAM protocol index order (the first 25 keep the indices they always had).
PX4_PARAMS: tuple[ParamDef, ...] = (
    _f("MIS_TAKEOFF_ALT", 2.5, 0.0),
    _f("RTL_RETURN_ALT", 30.0, 0.0),  # SITL: rc.mc_defaults (definition: 60)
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
    _f("BAT_LOW_THR", 0.15, 0.12, 0.4),
    _f("BAT_CRIT_THR", 0.07, 0.05, 0.1),
    _f("BAT_EMERGEN_THR", 0.05, 0.03, 0.07),
    _f("COM_DISARM_LAND", 2.0),
    _f("COM_DISARM_PRFLT", 10.0),
    _i("MAV_SYS_ID", 1, 1, 250),
    _i("MAV_TYPE", 2, 0, 23),  # SITL: rc.mc_defaults (definition: 0)
    # --- system (src/lib/systemlib/system_params.yaml)
    _i("SYS_AUTOSTART", 4001, 0, 9999999),  # SITL: rcS sets the airframe's id, 4001_gz_x500
    _i("SYS_AUTOCONFIG", 0, 0, 1),
    _i("SYS_HITL", 0, -1, 2),
    _i("SYS_PARAM_VER", 1, 0),
    _b("SYS_HAS_GPS", 1),
    _i("SYS_HAS_NUM_GNSS", 0, 0, 2),
    _i("SYS_HAS_MAG", 1),
    _b("SYS_HAS_BARO", 1),
    _i("SYS_HAS_NUM_ASPD", 0, 0, 1),
    _i("SYS_HAS_NUM_DIST", 0, 0, 4),
    _i("SYS_HAS_NUM_OF", 0, 0, 1),
    _i("SYS_FAC_CAL_MODE", 0, 0, 2),
    _b("SYS_BL_UPDATE", 0),
    _b("SYS_FAILURE_EN", 0),
    _f("SYS_VEHICLE_RESP", -0.4, -1.0, 1.0),
    # --- MAVLink (src/modules/mavlink/mavlink_params.yaml)
    _i("MAV_COMP_ID", 1, 1, 250),
    _i("MAV_PROTO_VER", 2, 1, 2),
    _i("MAV_SIK_RADIO_ID", 0, -1, 240),
    _b("MAV_USEHILGPS", 0),
    _b("MAV_FWDEXTSP", 1),
    _b("MAV_HASH_CHK_EN", 1),
    _b("MAV_HB_FORW_EN", 1),
    _f("MAV_MIS_RETRY_T", 0.25, 0.05, 5.0),
    _i("MAV_RADIO_TOUT", 5, 1, 250),
    # --- commander (src/modules/commander/commander_params.yaml, module.yaml)
    _i("COM_HLDL_LOSS_T", 120, 60, 3600),
    _f("COM_RC_LOSS_T", 0.5, 0.0, 35.0),
    _b("COM_HOME_EN", 1),
    _b("COM_HOME_IN_AIR", 0),
    _i("COM_RC_IN_MODE", 1, 0, 8),  # SITL: rcS (definition: 3)
    _i("COM_ARM_WO_GPS", 1, 0, 2),
    _i("COM_GNSSLOSS_ACT", 0, 0, 3),
    _b("COM_ARM_SWISBTN", 0),
    _f("COM_OF_LOSS_T", 1.0, 0.0, 60.0),
    _i("COM_QC_ACT", 0, -1, 2),
    _i("COM_OBL_RC_ACT", 0, 0, 7),
    _f("COM_ARM_IMU_ACC", 0.7, 0.1, 1.0),
    _f("COM_ARM_IMU_GYR", 0.25, 0.02, 0.3),
    _i("COM_ARM_MAG_ANG", 60, 3, 180),
    _i("COM_ARM_MAG_STR", 2, 0, 2),
    _b("COM_ARM_MIS_REQ", 0),
    _b("COM_ARM_AUTH_REQ", 0),
    _i("COM_ARM_AUTH_ID", 10),
    _i("COM_ARM_AUTH_MET", 0, 0, 1),
    _f("COM_ARM_AUTH_TO", 1.0),
    _i("COM_FLTMODE_BOOT", 4, 0, 30),
    _b("COM_ARM_ON_BOOT", 0),
    _f("COM_POS_FS_EPH", 5.0, -1.0, 400.0),
    _f("COM_VEL_FS_EVH", 1.0, 0.0),
    _i("COM_FLIGHT_UUID", 0, 0),
    _i("NAV_RCL_ACT", 2, 1, 7),
    _i("COM_RCL_EXCEPT", 0, 0, 31),
    _i("COM_DLL_EXCEPT", 0, 0, 31),
    _i("COM_ACT_FAIL_ACT", 0, 0, 4),
    _i("COM_PARACHUTE", 0, 0, 4),
    _b("COM_ARM_CHK_ESCS", 0),
    _i("COM_PREARM_MODE", 0, 0, 2),
    _b("COM_FORCE_SAFETY", 0),
    _f("COM_CPU_MAX", -1.0, -1.0, 100.0),  # SITL: rcS, no CPU load on posix (definition: 95)
    _f("COM_RAM_MAX", 95.0, -1.0, 100.0),
    _i("COM_POWER_COUNT", 1, 0, 4),
    _b("COM_ARM_HFLT_CHK", 1),
    _i("COM_ARM_ODID", 0, 0, 5),
    _i("COM_TRAFF_AVOID", 0, 0, 4),
    _f("COM_SPOOLUP_TIME", 1.0, 0.0, 30.0),
    _f("COM_CC_TEMP_WARN", 80.0, -1.0, 127.0),
    _f("COM_WIND_WARN", -1.0, -1.0),
    _i("COM_FLT_TIME_MAX", -1, -1),
    _f("COM_WIND_MAX", -1.0, -1.0),
    _i("COM_WIND_MAX_ACT", 0, 0, 5),
    _f("COM_POS_LOW_EPH", -1.0, -1.0, 1000.0),
    _i("COM_POS_LOW_ACT", 3, 0, 5),
    _i("COM_ARMABLE", 1, 0, 1),
    _f("COM_ARM_BAT_MIN", -1.0, -1.0, 0.9),
    _b("COM_THROW_EN", 0),
    _f("COM_THROW_SPEED", 5.0, 0.0),
    _i("COM_FLTT_LOW_ACT", 0, 0, 3),
    _b("COM_MODE_ARM_CHK", 0),
    *(_i(f"COM_FLTMODE{n}", -1, -1, 107) for n in range(1, 7)),
    # --- manual control (src/modules/manual_control/manual_control_params.yaml)
    _b("MAN_ARM_GESTURE", 1),
    _f("MAN_KILL_GEST_T", -1.0, -1.0, 15.0),
    _f("MAN_DEADZONE", 0.1, 0.0, 1.0),
    _f("MAN_OVERRIDE_SPD", 1.0, -1.0, 10.0),
    # --- navigator (src/modules/navigator/navigator_params.yaml)
    _f("NAV_LOITER_RAD", 80.0, -10000.0, 10000.0),
    _f("NAV_ACC_RAD", 2.0, 0.05, 200.0),  # SITL: rc.mc_defaults (definition: 10)
    _f("NAV_FW_ALT_RAD", 10.0, 0.05, 200.0),
    _f("NAV_FW_ALTL_RAD", 5.0, 0.05, 200.0),
    _f("NAV_MC_ALT_RAD", 0.8, 0.05, 200.0),
    _i("NAV_TRAFF_AVOID", 1, 0, 5),
    _f("NAV_TRAFF_A_HOR", 500.0, 500.0),
    _f("NAV_TRAFF_A_VER", 500.0, 10.0, 500.0),
    _i("NAV_TRAFF_COLL_T", 60, 1, 900000000),
    _b("NAV_FORCE_VT", 1),
    _f("NAV_MIN_LTR_ALT", -1.0, -1.0),
    _f("NAV_MIN_GND_DIST", -1.0, -1.0),
    _b("NAV_LTR_LAST_DL", 0),
    # --- mission (src/modules/navigator/mission_params.yaml)
    _i("MIS_TKO_LAND_REQ", 0, 0, 5),
    _f("MIS_DIST_1WP", 10000.0, -1.0, 100000.0),
    _i("MIS_MNT_YAW_CTL", 0, 0, 1),
    _f("MIS_YAW_TMT", 10.0, -1.0, 60.0),
    _f("MIS_YAW_ERR", 12.0, 0.0, 90.0),
    _i("MIS_LND_ABRT_ALT", 30, 0),
    _f("MIS_COMMAND_TOUT", 0.0, 0.0),
    # --- return (src/modules/navigator/rtl_params.yaml)
    _f("RTL_DESCEND_ALT", 10.0, 0.0),  # SITL: rc.mc_defaults (definition: 30)
    _f("RTL_LAND_DELAY", 0.0, -1.0),
    _f("RTL_MIN_DIST", 10.0, 0.5),
    _i("RTL_TYPE", 0, 0, 6),
    _i("RTL_CONE_ANG", 45, 0, 90),
    _i("RTL_PLD_MD", 0, 0, 2),
    _f("RTL_LOITER_RAD", 80.0, 25.0),
    _f("RTL_TIME_FACTOR", 1.1, 1.0, 2.0),
    _i("RTL_TIME_MARGIN", 100, 0, 3600),
    _b("RTL_APPR_FORCE", 0),
    # --- geofence (src/modules/navigator/geofence_params.yaml)
    _i("GF_ACTION", 2, 0, 5),
    _i("GF_SOURCE", 0, 0, 1),
    _f("GF_MAX_HOR_DIST", 0.0, 0.0, 10000.0),
    _f("GF_MAX_VER_DIST", 0.0, 0.0, 10000.0),
    _i("GF_PRE_ACTION", 2, 1, 5),
    # --- multicopter position control (src/modules/mc_pos_control/*_params.yaml)
    _i("MPC_YAW_MODE", 0, 0, 5),
    _f("MPC_YAWRAUTO_ACC", 20.0, 5.0, 360.0),
    _f("MPC_DERATE_GAIN", 0.0, 0.0, 3.0),
    _f("MPC_DERATE_VMIN", 3.0, 1.0, 20.0),
    _f("MPC_JERK_AUTO", 4.0, 1.0, 80.0),
    _f("MPC_XY_TRAJ_P", 0.5, 0.1, 1.0),
    _f("MPC_XY_ERR_MAX", 2.0, 0.0, 10.0),
    _f("MPC_Z_ERR_MAX", 1.0, 0.0, 10.0),
    _f("MPC_TKO_RAMP_T", 3.0, 0.0, 5.0),
    _f("MPC_LAND_ALT3", 1.0, 0.0, 122.0),
    _i("MPC_LAND_GND_SRC", 15, 0, 31),
    _f("MPC_LAND_CRWL", 0.3, 0.1),
    _f("MPC_TILTMAX_AIR", 45.0, 20.0, 89.0),
    _f("MPC_TILTMAX_LND", 12.0, 5.0, 89.0),
    _f("MPC_THR_MIN", 0.12, 0.05, 0.5),
    _f("MPC_THR_MAX", 1.0, 0.0, 1.0),
    _b("MPC_ACC_DECOUPLE", 1),
    _f("MPC_Z_P", 1.0, 0.1, 1.5),
    _f("MPC_XY_P", 0.95, 0.0, 2.0),
    _f("MPC_Z_VEL_P_ACC", 4.0, 2.0, 15.0),
    _f("MPC_XY_VEL_P_ACC", 1.8, 1.2, 5.0),
    _f("MPC_Z_VEL_I_ACC", 2.0, 0.2, 3.0),
    _f("MPC_XY_VEL_I_ACC", 0.4, 0.0, 60.0),
    _f("MPC_Z_VEL_D_ACC", 0.0, 0.0, 2.0),
    _f("MPC_XY_VEL_D_ACC", 0.2, 0.1, 2.0),
    _f("MPC_THR_HOVER", 0.6, 0.1, 0.8),  # SITL: 4001_gz_x500 (definition: 0.5)
    _f("MPC_THR_XY_MARG", 0.3, 0.0, 0.5),
    _f("MPC_VEL_LP", 0.0, 0.0, 50.0),
    _f("MPC_VEL_NF_FRQ", 0.0, 0.0, 50.0),
    _f("MPC_VEL_NF_BW", 5.0, 0.0, 50.0),
    _f("MPC_VELD_LP", 5.0, 0.0, 50.0),
    _i("MPC_POS_MODE", 4, 0, 4),
    _f("MPC_VEL_MANUAL", 10.0, 3.0, 20.0),
    _f("MPC_VEL_MAN_SIDE", -1.0, -1.0, 20.0),
    _f("MPC_VEL_MAN_BACK", -1.0, -1.0, 20.0),
    _f("MPC_ACC_HOR_MAX", 5.0, 2.0, 15.0),
    _f("MPC_JERK_MAX", 8.0, 0.5, 500.0),
    _f("MPC_MAN_Y_TAU", 0.08, 0.0, 5.0),
    _i("MPC_ALT_MODE", 2, 0, 2),
    _f("MPC_HOLD_MAX_XY", 0.8, 0.0, 3.0),
    _f("MPC_HOLD_MAX_Z", 0.6, 0.0, 3.0),
    _f("MPC_HAGL_MAX", 0.0, 0.0, 100.0),
    _f("MPC_MAN_TILT_MAX", 35.0, 1.0, 70.0),
    _f("MPC_MAN_Y_MAX", 150.0, 0.0, 400.0),
    _f("MPC_MANTHR_MIN", 0.08, 0.0, 1.0),
    _i("MPC_THR_CURVE", 0, 0, 2),
    _f("MPC_XY_VEL_ALL", -10.0, -20.0, 20.0),
    _f("MPC_Z_VEL_ALL", -3.0, -3.0, 8.0),
    _i("MPC_AUTO_NUDGING", 0, 0, 3),
    _f("MPC_LAND_RADIUS", -1.0, -1.0),
    # --- battery (src/lib/battery/module.yaml: two instances; battery_params_common.c)
    *(p for n, source in ((1, 0), (2, -1)) for p in (
        _i(f"BAT{n}_SOURCE", source, -1, 2),
        _i(f"BAT{n}_N_CELLS", 4 if n == 1 else 0, 0, 16),  # SITL: rcS sets BAT1_N_CELLS 4 (definition: 0)
        _f(f"BAT{n}_V_CHARGED", 4.05),
        _f(f"BAT{n}_V_EMPTY", 3.6),
        _f(f"BAT{n}_CAPACITY", -1.0, -1.0, 100000.0),
        _f(f"BAT{n}_R_INTERNAL", -1.0, -1.0, 0.2),
        _f(f"BAT{n}_V_LOAD_DROP", 0.3, 0.07, 0.5),
    )),
    _f("BAT_AVG_I_MC", -1.0, -1.0, 500.0),
    _f("BAT_AVG_I_FW", -1.0, -1.0, 500.0),
    # --- added after the first PX4 main check: the climb / descent speeds of the autonomous
    # modes (MPC_Z_VEL_MAX_UP/DN are for manual modes and offboard).
    _f("MPC_Z_V_AUTO_UP", 3.0, 0.5, 8.0),
    _f("MPC_Z_V_AUTO_DN", 1.5, 0.5, 4.0),
    # --- follow target (issue 24: MAVSDK's follow_me sets them; follow_target.py reads them)
    _f("FLW_TGT_RS", 0.1, 0.0, 1.0),
    _f("FLW_TGT_HT", 8.0, 8.0),
    _f("FLW_TGT_DST", 8.0, 1.0),
    _f("FLW_TGT_FA", 180.0, -180.0, 180.0),
    _i("FLW_TGT_ALT_M", 0, 0, 2),
    _f("FLW_TGT_MAX_VEL", 5.0, 0.0, 20.0),
)
