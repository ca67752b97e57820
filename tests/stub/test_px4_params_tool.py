"""The PX4 parameter reader (sitl_stub/tools/px4_params.py) on a small tree written here in PX4's
formats (yaml with instances, PARAM_DEFINE in C, SITL set-default scripts)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sitl_stub.tools.px4_params import main, read_tree, sitl_overrides, write_data
from sitl_stub.vehicle.param_table import load

MODULE_YAML = """
module_name: battery
parameters:
- group: Battery
  definitions:
    BAT${i}_N_CELLS:
      description: {short: cells}
      type: int32
      default: [0, 0]
      num_instances: 2
      instance_start: 1
      min: 0
      max: 16
    BAT_LOW_THR:
      description: {short: low}
      type: float
      default: 0.15
"""
PARAMS_C = """
/**
 * Minimum takeoff altitude
 *
 * @unit m
 * @min 0
 * @max 80
 */
PARAM_DEFINE_FLOAT(MIS_TAKEOFF_ALT, 2.5f);
"""


def write_tree(root: Path) -> None:
    (root / "src/lib/battery").mkdir(parents=True)
    (root / "src/lib/battery/module.yaml").write_text(MODULE_YAML)
    (root / "src/modules/navigator").mkdir(parents=True)
    (root / "src/modules/navigator/mission_params.c").write_text(PARAMS_C)
    scripts = root / "ROMFS/px4fmu_common/init.d-posix"
    (scripts / "airframes").mkdir(parents=True)
    (scripts / "rcS").write_text("param set-default BAT1_N_CELLS 4\nparam set-default MIS_TAKEOFF_ALT $ALT\n")
    (scripts / "airframes/4001_gz_x500").write_text("param set-default MIS_TAKEOFF_ALT 3.0\n")


def test_reads_instances_c_definitions_and_sitl_overrides(tmp_path: Path) -> None:
    write_tree(tmp_path)
    params = read_tree(tmp_path)
    assert params["BAT1_N_CELLS"].default == 4.0 and params["BAT2_N_CELLS"].default == 0.0  # rcS override
    assert params["BAT1_N_CELLS"].type == "INT32" and params["BAT1_N_CELLS"].max == 16.0
    assert params["BAT_LOW_THR"].type == "REAL32" and params["BAT_LOW_THR"].default == 0.15
    takeoff = params["MIS_TAKEOFF_ALT"]
    assert (takeoff.type, takeoff.default, takeoff.min, takeoff.max) == ("REAL32", 3.0, 0.0, 80.0)  # airframe wins


def test_cli_prints_json_lines_and_refuses_a_wrong_directory(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_tree(tmp_path)
    assert main([str(tmp_path), "BAT*"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["name"] for r in rows] == ["BAT1_N_CELLS", "BAT2_N_CELLS", "BAT_LOW_THR"]
    assert main([str(tmp_path / "nowhere")]) == 2
    assert "usage:" in capsys.readouterr().err


def test_first_boot_sets_survive_only_what_reset_all_keeps() -> None:
    rcs = ("param set SYS_AUTOCONFIG 1\nparam set CAL_ACC0_ID 7\nparam reset_all SYS_AUTOSTART CAL_*\n"
           "param set CAL_GYRO0_ID 9\nparam set-default -s MC_AT_EN 1\nparam set MAV_SYS_ID $((px4_instance+1))\n")
    assert sitl_overrides([rcs]) == {"CAL_ACC0_ID": 7.0, "CAL_GYRO0_ID": 9.0, "MC_AT_EN": 1.0}


def test_the_data_file_holds_what_the_board_builds_and_the_scripts_start(tmp_path: Path) -> None:
    write_tree(tmp_path)
    (tmp_path / "boards/px4/sitl").mkdir(parents=True)
    (tmp_path / "boards/px4/sitl/default.px4board").write_text("CONFIG_MODULES_NAVIGATOR=y\nCONFIG_MODULES_FW=y\n")
    for module, lib in (("navigator", "battery"), ("fw", "")):
        d = tmp_path / "src/modules" / module
        d.mkdir(parents=True, exist_ok=True)
        (d / "Kconfig").write_text(f"menuconfig MODULES_{module.upper()}\n  bool \"{module}\"\n")
        cmake = f"px4_add_module(\n MODULE modules__{module}\n MAIN {module}\n DEPENDS {lib}\n)\n"
        (d / "CMakeLists.txt").write_text(cmake)
    (tmp_path / "src/modules/fw/fw_params.c").write_text(PARAMS_C.replace("MIS_TAKEOFF_ALT", "FW_ONLY"))
    (tmp_path / "src/lib/battery/CMakeLists.txt").write_text("px4_add_library(battery battery.cpp)\n")
    rcs = tmp_path / "ROMFS/px4fmu_common/init.d-posix/rcS"
    rcs.write_text(rcs.read_text() + "navigator start\n")  # fw is built, never started
    out = tmp_path / "params.json.gz"
    assert write_data(tmp_path, "ab" * 20, out) == 4
    commit, params = load(out)
    assert commit == "ab" * 20
    assert [p.name for p in params] == ["BAT1_N_CELLS", "BAT2_N_CELLS", "BAT_LOW_THR", "MIS_TAKEOFF_ALT"]
    assert params[0].default == 4.0 and params[3].default == 3.0
