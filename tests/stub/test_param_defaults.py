"""Every parameter of the stub's table, pinned to the type and default PX4 main defines for it.

Each group names the PX4-Autopilot file (and the commit of the stored copy) the values were read
from. "SITL" values are what a `make px4_sitl gz_x500` vehicle reports: the definition's default
overridden by `ROMFS/px4fmu_common/init.d-posix/rcS` (@6ea42985), `init.d/rc.mc_defaults`
(@a2d4e236) or `init.d-posix/airframes/4001_gz_x500` (@00d281a5); the definition's own default
is in the comment. Adding a parameter to the table without pinning it here fails the last test.
"""

from __future__ import annotations

from sitl_stub.vehicle.param_table import PX4_PARAMS, ParamType

N, F = ParamType.INT32, ParamType.REAL32  # iNteger, Float

PINNED: dict[str, tuple[ParamType, float]] = {
    # src/lib/systemlib/system_params.yaml @27388d3a
    "SYS_AUTOSTART": (N, 4001),  # SITL: rcS sets the airframe id (definition: 0)
    "SYS_AUTOCONFIG": (N, 0), "SYS_HITL": (N, 0), "SYS_PARAM_VER": (N, 1), "SYS_HAS_GPS": (N, 1),
    "SYS_HAS_NUM_GNSS": (N, 0), "SYS_HAS_MAG": (N, 1), "SYS_HAS_BARO": (N, 1), "SYS_HAS_NUM_ASPD": (N, 0),
    "SYS_HAS_NUM_DIST": (N, 0), "SYS_HAS_NUM_OF": (N, 0), "SYS_FAC_CAL_MODE": (N, 0), "SYS_BL_UPDATE": (N, 0),
    "SYS_FAILURE_EN": (N, 0),
    # src/modules/mavlink/mavlink_params.yaml @0d4bfd42
    "MAV_SYS_ID": (N, 1), "MAV_COMP_ID": (N, 1), "MAV_PROTO_VER": (N, 2), "MAV_SIK_RADIO_ID": (N, 0),
    "MAV_TYPE": (N, 2),  # SITL: rc.mc_defaults (definition: 0)
    "MAV_USEHILGPS": (N, 0), "MAV_FWDEXTSP": (N, 1), "MAV_HASH_CHK_EN": (N, 1), "MAV_HB_FORW_EN": (N, 1),
    "MAV_MIS_RETRY_T": (F, 0.25), "MAV_RADIO_TOUT": (N, 5),
    # src/modules/commander/commander_params.yaml @00fdcaa7
    "COM_DL_LOSS_T": (N, 10), "COM_HLDL_LOSS_T": (N, 120), "COM_RC_LOSS_T": (F, 0.5), "COM_HOME_EN": (N, 1),
    "COM_HOME_IN_AIR": (N, 0),
    "COM_RC_IN_MODE": (N, 1),  # SITL: rcS (definition: 3)
    "COM_DISARM_LAND": (F, 2.0), "COM_DISARM_PRFLT": (F, 10.0), "COM_ARM_WO_GPS": (N, 1),
    "COM_GNSSLOSS_ACT": (N, 0), "COM_ARM_SWISBTN": (N, 0), "COM_LOW_BAT_ACT": (N, 0), "COM_FAIL_ACT_T": (F, 5.0),
    "COM_OF_LOSS_T": (F, 1.0), "COM_QC_ACT": (N, 0), "COM_OBL_RC_ACT": (N, 0), "COM_ARM_IMU_ACC": (F, 0.7),
    "COM_ARM_IMU_GYR": (F, 0.25), "COM_ARM_MAG_ANG": (N, 60), "COM_ARM_MAG_STR": (N, 2), "COM_ARM_MIS_REQ": (N, 0),
    "COM_ARM_AUTH_REQ": (N, 0), "COM_ARM_AUTH_ID": (N, 10), "COM_ARM_AUTH_MET": (N, 0), "COM_ARM_AUTH_TO": (F, 1.0),
    "COM_FLTMODE_BOOT": (N, 4), "COM_ARM_ON_BOOT": (N, 0), "COM_POS_FS_EPH": (F, 5.0), "COM_VEL_FS_EVH": (F, 1.0),
    "COM_FLIGHT_UUID": (N, 0), "NAV_DLL_ACT": (N, 0), "NAV_RCL_ACT": (N, 2), "COM_RCL_EXCEPT": (N, 0),
    "COM_DLL_EXCEPT": (N, 0), "COM_ACT_FAIL_ACT": (N, 0), "COM_PARACHUTE": (N, 0), "COM_ARM_CHK_ESCS": (N, 0),
    "COM_PREARM_MODE": (N, 0), "COM_FORCE_SAFETY": (N, 0),
    "COM_CPU_MAX": (F, -1.0),  # SITL: rcS (definition: 95)
    "COM_RAM_MAX": (F, 95.0), "COM_POWER_COUNT": (N, 1), "COM_ARM_HFLT_CHK": (N, 1), "COM_ARM_ODID": (N, 0),
    "COM_TRAFF_AVOID": (N, 0), "COM_SPOOLUP_TIME": (F, 1.0), "COM_CC_TEMP_WARN": (F, 80.0),
    "COM_WIND_WARN": (F, -1.0), "COM_FLT_TIME_MAX": (N, -1), "COM_WIND_MAX": (F, -1.0), "COM_WIND_MAX_ACT": (N, 0),
    "COM_POS_LOW_EPH": (F, -1.0), "COM_POS_LOW_ACT": (N, 3), "COM_ARMABLE": (N, 1), "COM_ARM_BAT_MIN": (F, -1.0),
    "COM_THROW_EN": (N, 0), "COM_THROW_SPEED": (F, 5.0), "COM_FLTT_LOW_ACT": (N, 0), "COM_MODE_ARM_CHK": (N, 0),
    # src/modules/commander/module.yaml @12c200f3 (COM_FLTMODE${i}, six instances)
    **{f"COM_FLTMODE{n}": (N, -1) for n in range(1, 7)},
    # src/modules/manual_control/manual_control_params.yaml @01486656
    "MAN_ARM_GESTURE": (N, 1), "MAN_KILL_GEST_T": (F, -1.0), "MAN_DEADZONE": (F, 0.1), "MAN_OVERRIDE_SPD": (F, 1.0),
    # src/modules/navigator/navigator_params.yaml @01486656
    "NAV_LOITER_RAD": (F, 80.0),
    "NAV_ACC_RAD": (F, 2.0),  # SITL: rc.mc_defaults (definition: 10)
    "NAV_FW_ALT_RAD": (F, 10.0), "NAV_FW_ALTL_RAD": (F, 5.0), "NAV_MC_ALT_RAD": (F, 0.8), "NAV_TRAFF_AVOID": (N, 1),
    "NAV_TRAFF_A_HOR": (F, 500.0), "NAV_TRAFF_A_VER": (F, 500.0), "NAV_TRAFF_COLL_T": (N, 60), "NAV_FORCE_VT": (N, 1),
    "NAV_MIN_LTR_ALT": (F, -1.0), "NAV_MIN_GND_DIST": (F, -1.0), "NAV_LTR_LAST_DL": (N, 0),
    # src/modules/navigator/mission_params.yaml @0a2da854
    "MIS_TAKEOFF_ALT": (F, 2.5), "MIS_TKO_LAND_REQ": (N, 0), "MIS_DIST_1WP": (F, 10000.0), "MIS_MNT_YAW_CTL": (N, 0),
    "MIS_YAW_TMT": (F, 10.0), "MIS_YAW_ERR": (F, 12.0), "MIS_LND_ABRT_ALT": (N, 30), "MIS_COMMAND_TOUT": (F, 0.0),
    # src/modules/navigator/rtl_params.yaml @086d1653
    "RTL_RETURN_ALT": (F, 30.0),  # SITL: rc.mc_defaults (definition: 60)
    "RTL_DESCEND_ALT": (F, 10.0),  # SITL: rc.mc_defaults (definition: 30)
    "RTL_LAND_DELAY": (F, 0.0), "RTL_MIN_DIST": (F, 10.0), "RTL_TYPE": (N, 0), "RTL_CONE_ANG": (N, 45),
    "RTL_PLD_MD": (N, 0), "RTL_LOITER_RAD": (F, 80.0), "RTL_TIME_FACTOR": (F, 1.1), "RTL_TIME_MARGIN": (N, 100),
    "RTL_APPR_FORCE": (N, 0),
    # src/modules/navigator/geofence_params.yaml @20164f53
    "GF_ACTION": (N, 2), "GF_SOURCE": (N, 0), "GF_MAX_HOR_DIST": (F, 0.0), "GF_MAX_VER_DIST": (F, 0.0),
    "GF_PRE_ACTION": (N, 2),
    # src/modules/mc_pos_control/multicopter_autonomous_params.yaml @27a05b2c
    "MPC_YAW_MODE": (N, 0), "MPC_YAWRAUTO_MAX": (F, 60.0), "MPC_YAWRAUTO_ACC": (F, 20.0), "MPC_XY_CRUISE": (F, 5.0),
    "MPC_DERATE_GAIN": (F, 0.0), "MPC_DERATE_VMIN": (F, 3.0), "MPC_Z_V_AUTO_UP": (F, 3.0), "MPC_Z_V_AUTO_DN": (F, 1.5),
    "MPC_ACC_HOR": (F, 3.0), "MPC_JERK_AUTO": (F, 4.0), "MPC_XY_TRAJ_P": (F, 0.5), "MPC_XY_ERR_MAX": (F, 2.0),
    "MPC_Z_ERR_MAX": (F, 1.0),
    # src/modules/mc_pos_control/multicopter_takeoff_land_params.yaml @149d4358
    "MPC_TKO_RAMP_T": (F, 3.0), "MPC_TKO_SPEED": (F, 1.5), "MPC_LAND_ALT1": (F, 10.0), "MPC_LAND_ALT2": (F, 5.0),
    "MPC_LAND_ALT3": (F, 1.0), "MPC_LAND_GND_SRC": (N, 15), "MPC_LAND_SPEED": (F, 0.7), "MPC_LAND_CRWL": (F, 0.3),
    # src/modules/mc_pos_control/multicopter_position_control_limits_params.yaml @0d67d76a
    "MPC_XY_VEL_MAX": (F, 12.0), "MPC_Z_VEL_MAX_UP": (F, 3.0), "MPC_Z_VEL_MAX_DN": (F, 1.5),
    "MPC_TILTMAX_AIR": (F, 45.0), "MPC_TILTMAX_LND": (F, 12.0), "MPC_THR_MIN": (F, 0.12), "MPC_THR_MAX": (F, 1.0),
    "MPC_ACC_DECOUPLE": (N, 1),
    # src/modules/mc_pos_control/multicopter_position_control_gain_params.yaml @2c9fc038
    "MPC_Z_P": (F, 1.0), "MPC_XY_P": (F, 0.95), "MPC_Z_VEL_P_ACC": (F, 4.0), "MPC_XY_VEL_P_ACC": (F, 1.8),
    "MPC_Z_VEL_I_ACC": (F, 2.0), "MPC_XY_VEL_I_ACC": (F, 0.4), "MPC_Z_VEL_D_ACC": (F, 0.0),
    "MPC_XY_VEL_D_ACC": (F, 0.2),
    # src/modules/mc_pos_control/multicopter_position_control_params.yaml @3f37953f
    "MPC_THR_HOVER": (F, 0.6),  # SITL: 4001_gz_x500 (definition: 0.5)
    "MPC_THR_XY_MARG": (F, 0.3), "MPC_VEL_LP": (F, 0.0), "MPC_VEL_NF_FRQ": (F, 0.0), "MPC_VEL_NF_BW": (F, 5.0),
    "MPC_VELD_LP": (F, 5.0),
    # src/modules/mc_pos_control/multicopter_position_mode_params.yaml @05cb49b3
    "MPC_POS_MODE": (N, 4), "MPC_VEL_MANUAL": (F, 10.0), "MPC_VEL_MAN_SIDE": (F, -1.0), "MPC_VEL_MAN_BACK": (F, -1.0),
    "MPC_ACC_HOR_MAX": (F, 5.0), "MPC_JERK_MAX": (F, 8.0),
    # src/modules/mc_pos_control/multicopter_altitude_mode_params.yaml @64a7e0c0
    "MPC_ACC_UP_MAX": (F, 4.0), "MPC_ACC_DOWN_MAX": (F, 3.0), "MPC_MAN_Y_TAU": (F, 0.08), "MPC_ALT_MODE": (N, 2),
    "MPC_HOLD_MAX_XY": (F, 0.8), "MPC_HOLD_MAX_Z": (F, 0.6), "MPC_HAGL_MAX": (F, 0.0),
    # src/modules/mc_pos_control/multicopter_stabilized_mode_params.yaml @0d67d76a
    "MPC_MAN_TILT_MAX": (F, 35.0), "MPC_MAN_Y_MAX": (F, 150.0), "MPC_MANTHR_MIN": (F, 0.08), "MPC_THR_CURVE": (N, 0),
    # src/modules/mc_pos_control/multicopter_responsiveness_params.yaml @6ffdc936
    "SYS_VEHICLE_RESP": (F, -0.4), "MPC_XY_VEL_ALL": (F, -10.0), "MPC_Z_VEL_ALL": (F, -3.0),
    # src/modules/mc_pos_control/multicopter_nudging_params.yaml @0bd3a971
    "MPC_AUTO_NUDGING": (N, 0), "MPC_LAND_RADIUS": (F, -1.0),
    # src/lib/battery/module.yaml @042778a5 (BAT${i}_*, instances 1 and 2)
    "BAT1_SOURCE": (N, 0), "BAT2_SOURCE": (N, -1),
    "BAT1_N_CELLS": (N, 4),  # SITL: rcS (definition: 0)
    "BAT2_N_CELLS": (N, 0),
    **{f"BAT{n}_{name}": (F, value) for n in (1, 2) for name, value in (
        ("V_CHARGED", 4.05), ("V_EMPTY", 3.6), ("CAPACITY", -1.0), ("R_INTERNAL", -1.0), ("V_LOAD_DROP", 0.3))},
    # src/lib/battery/battery_params_common.c @08ac0ca9
    "BAT_LOW_THR": (F, 0.15), "BAT_CRIT_THR": (F, 0.07), "BAT_EMERGEN_THR": (F, 0.05), "BAT_AVG_I_MC": (F, -1.0),
    "BAT_AVG_I_FW": (F, -1.0),
    # src/modules/flight_mode_manager/tasks/AutoFollowTarget/follow_target_params.yaml @02e5d22e
    "FLW_TGT_RS": (F, 0.1), "FLW_TGT_HT": (F, 8.0), "FLW_TGT_DST": (F, 8.0), "FLW_TGT_FA": (F, 180.0),
    "FLW_TGT_ALT_M": (N, 0), "FLW_TGT_MAX_VEL": (F, 5.0),
}

# Names PX4 main no longer defines (the files above): the stub must stay silent about them too.
GONE = ("COM_POSCTL_NAVL", "COM_KILL_DISARM", "COM_TAKEOFF_ACT", "COM_OBC_LOSS_T", "COM_LKDOWN_TKO",
        "COM_ARM_EKF_POS", "GF_ALTMODE", "GF_COUNT", "GF_PREDICT", "MPC_LAND_RC_HELP", "BAT_AVRG_CURRENT")


def test_every_default_and_type_is_px4_mains() -> None:
    table = {p.name: (p.type, p.default) for p in PX4_PARAMS}
    wrong = {name: (table[name], pinned) for name, pinned in PINNED.items() if table.get(name) != pinned}
    assert wrong == {}


def test_every_parameter_of_the_table_is_pinned_and_none_px4_dropped_remains() -> None:
    names = [p.name for p in PX4_PARAMS]
    assert set(names) == set(PINNED)
    assert not set(GONE) & set(names)


def test_mav_proto_ver_default_is_mavlink_2() -> None:
    (proto,) = (p for p in PX4_PARAMS if p.name == "MAV_PROTO_VER")
    assert (proto.default, proto.min_value, proto.max_value) == (2, 1, 2)
