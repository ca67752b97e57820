"""The parameter table is PX4's, generated (sitl_stub/tools/px4_params.py into
sitl_stub/vehicle/px4_sitl_params.json.gz); the values the stub's own behaviour reads are pinned
here to what PX4-Autopilot main says a SITL gz_x500 vehicle reports, each group under the file it
was read from at the data file's commit. "SITL" values are a start-up script's override of the
definition's default (the definition's own in the comment). A regenerated data file that moves
one of them fails here, so the behaviour that reads it is looked at again.
"""

from __future__ import annotations

from sitl_stub.vehicle.param_table import PX4_COMMIT, PX4_PARAMS, ParamType

N, F = ParamType.INT32, ParamType.REAL32  # iNteger, Float

PINNED: dict[str, tuple[ParamType, float]] = {
    # src/modules/navigator/mission_params.yaml, rtl_params.yaml, navigator_params.yaml, geofence_params.yaml
    "MIS_TAKEOFF_ALT": (F, 2.5),
    "RTL_RETURN_ALT": (F, 30),  # SITL: rc.mc_defaults (definition: 60)
    "NAV_ACC_RAD": (F, 2),  # SITL: rc.mc_defaults (definition: 10)
    "NAV_MC_ALT_RAD": (F, 0.8), "GF_ACTION": (N, 2), "GF_MAX_HOR_DIST": (F, 0), "GF_MAX_VER_DIST": (F, 0),
    # src/modules/mc_pos_control/multicopter_*_params.yaml
    "MPC_XY_CRUISE": (F, 5), "MPC_XY_VEL_MAX": (F, 12), "MPC_Z_VEL_MAX_UP": (F, 3), "MPC_Z_VEL_MAX_DN": (F, 1.5),
    "MPC_TKO_SPEED": (F, 1.5), "MPC_LAND_SPEED": (F, 0.7), "MPC_LAND_ALT1": (F, 10), "MPC_LAND_ALT2": (F, 5),
    "MPC_ACC_HOR": (F, 3), "MPC_ACC_UP_MAX": (F, 4), "MPC_ACC_DOWN_MAX": (F, 3), "MPC_YAWRAUTO_MAX": (F, 60),
    "MPC_MAN_Y_MAX": (F, 150), "MPC_THR_MIN": (F, 0.12), "MPC_VEL_MANUAL": (F, 10), "MPC_Z_V_AUTO_UP": (F, 3),
    "MPC_Z_V_AUTO_DN": (F, 1.5),
    "MPC_THR_HOVER": (F, 0.6),  # SITL: 4001_gz_x500 (definition: 0.5)
    # src/modules/commander/commander_params.yaml
    "COM_DL_LOSS_T": (N, 10), "COM_DLL_EXCEPT": (N, 0), "COM_RC_LOSS_T": (F, 0.5), "COM_FAIL_ACT_T": (F, 5),
    "COM_DISARM_LAND": (F, 2), "COM_DISARM_PRFLT": (F, 10), "COM_OF_LOSS_T": (F, 1), "COM_OBL_RC_ACT": (N, 0),
    "NAV_RCL_ACT": (N, 2),
    "NAV_DLL_ACT": (N, 2),  # SITL: 4001_gz_x500 (definition: 0)
    "COM_RC_IN_MODE": (N, 1),  # SITL: rcS (definition: 3)
    "COM_LOW_BAT_ACT": (N, 3),  # SITL: rcS, "for (automated) testing" (definition: 0)
    # src/lib/battery/module.yaml
    "BAT_LOW_THR": (F, 0.15), "BAT_CRIT_THR": (F, 0.07), "BAT_EMERGEN_THR": (F, 0.05),
    # src/lib/systemlib/system_params.yaml
    "SYS_FAILURE_EN": (N, 1),  # SITL: rcS (definition: 0)
    "SYS_AUTOSTART": (N, 4001),  # SITL: rcS sets the airframe's number (definition: 0)
    # src/modules/flight_mode_manager/tasks/AutoFollowTarget/follow_target_params.yaml
    "FLW_TGT_HT": (F, 8), "FLW_TGT_DST": (F, 8), "FLW_TGT_FA": (F, 180), "FLW_TGT_ALT_M": (N, 0),
    # src/modules/mavlink/mavlink_params.yaml (rcS sets instance + 1; the stub each vehicle's sysid)
    "MAV_SYS_ID": (N, 1),
}

# PX4-only names (the stub reads none of them), as a first boot of SITL gz_x500 reports them.
PX4_ONLY: dict[str, tuple[ParamType, float]] = {
    "EKF2_GPS_CTRL": (N, 7),  # src/modules/ekf2/params_gnss.yaml
    "SDLOG_MODE": (N, 1),  # SITL: rcS (definition: 0), src/modules/logger/module.yaml
    "CAL_ACC0_ID": (N, 1310988),  # SITL: rcS `param set`, DRV_IMU_DEVTYPE_SIM on bus 1
    "CA_ROTOR_COUNT": (N, 4),  # SITL: 4001_gz_x500
    "MAV_TYPE": (N, 2),  # SITL: rc.mc_defaults (definition: 0)
}

# Names PX4 main no longer defines, or a multicopter SITL does not run: the stub stays silent too.
GONE = ("COM_POSCTL_NAVL", "COM_KILL_DISARM", "COM_TAKEOFF_ACT", "COM_OBC_LOSS_T", "COM_LKDOWN_TKO",
        "COM_ARM_EKF_POS", "GF_ALTMODE", "GF_COUNT", "FW_AIRSPD_TRIM", "RO_MAX_THR_SPEED", "SIH_MASS")


def test_every_behaviour_parameter_has_px4s_sitl_default() -> None:
    table = {p.name: (p.type, p.default) for p in PX4_PARAMS}
    wrong = {name: (table.get(name), pinned) for name, pinned in PINNED.items() if table.get(name) != pinned}
    assert wrong == {}


def test_px4_only_names_have_px4s_sitl_defaults() -> None:
    table = {p.name: (p.type, p.default) for p in PX4_PARAMS}
    assert {name: table.get(name) for name in PX4_ONLY} == PX4_ONLY


def test_the_table_is_the_whole_generated_set_in_px4s_order() -> None:
    names = [p.name for p in PX4_PARAMS]
    assert len(names) > 1000 and names == sorted(names) and len(set(names)) == len(names)
    assert not set(GONE) & set(names)
    assert len(PX4_COMMIT) == 40 and int(PX4_COMMIT, 16)


def test_mav_proto_ver_default_is_mavlink_2() -> None:
    (proto,) = (p for p in PX4_PARAMS if p.name == "MAV_PROTO_VER")
    assert (proto.default, proto.min_value, proto.max_value) == (2, 1, 2)
