"""The MAVLink shell over SERIAL_CONTROL: typed lines in, nsh output out (fake clock)."""

from __future__ import annotations

from sitl_stub.wire.stream_messages import SerialControlIn, SerialControlOut
from tests.stub.harness import Harness


def typed(h: Harness, text: str, device: int = 10) -> str:
    sends = h.deliver(SerialControlIn(device, 2 | 4, text.encode()))
    replies = [s.msg for s in sends if isinstance(s.msg, SerialControlOut)]
    assert all(r.flags == 1 and r.device == device and len(r.data) <= 70 for r in replies)
    return b"".join(r.data for r in replies).decode()


def test_param_show_prints_the_vehicles_values_and_the_prompt() -> None:
    h = Harness()
    h.vehicle.params.set("MIS_TAKEOFF_ALT", 7.5)
    out = typed(h, "param show MIS_TAKEOFF*\n")
    assert "x   MIS_TAKEOFF_ALT [" in out and ": 7.5000" in out
    assert " 1/" in out and out.endswith("nsh> ")


def test_commander_status_follows_the_vehicle() -> None:
    h = Harness()
    assert "arming: STANDBY" in typed(h, "commander status\n")
    h.arm()
    out = typed(h, "commander status\n")
    assert "arming: ARMED" in out and "main state: HOLD" in out


def test_ver_all_unknown_commands_and_a_line_in_pieces() -> None:
    h = Harness()
    assert "HW arch: PX4_SITL" in typed(h, "ver all\n")
    assert "FW version: 1.15.0 ff (17760511)" in typed(h, "ver all\n")
    assert typed(h, "ver ") == ""  # no newline yet: nothing to run
    assert "FW git tag: v1.15.0" in typed(h, "all\n")
    assert "nsh: reboot: command not found" in typed(h, "reboot\n")
    assert typed(h, "ver all\n", device=0) == ""  # a serial port, not the shell: not emulated
