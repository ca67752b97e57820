"""The MAVLink shell (SERIAL_CONTROL on device 10, SERIAL_CONTROL_DEV_SHELL): a tiny nsh.

PX4 runs its nsh behind SERIAL_CONTROL (src/modules/mavlink/mavlink_shell.cpp and
MavlinkReceiver::handle_message_serial_control): the bytes a client sends are the shell's input,
its output comes back as SERIAL_CONTROL with the REPLY flag, at most 70 bytes a message. MAVSDK's
shell plugin and QGC's console send a line ending in a newline. The stub's nsh answers three
commands with the vehicle's own state, in the layout PX4's print their answers:

    ver all            the hardware / firmware / OS lines of PX4's `ver all` (values: the stub's)
    param show [GLOB]  one line per parameter, "x   NAME [index,index] : value", then the count
    commander status   arming state, main state (the mode), landed state
and "nsh: NAME: command not found" to anything else, then the "nsh> " prompt. Other devices
(the serial ports, GPS passthrough) are not emulated and get no answer.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Callable
from dataclasses import dataclass

from ..vehicle.params import ParamStore
from ..wire.stream_messages import SerialControlOut
from . import px4_version

SERIAL_CONTROL_DEV_SHELL = 10
SERIAL_CONTROL_FLAG_REPLY = 1
_CHUNK = 70
PROMPT = "nsh> "


@dataclass(frozen=True)
class ShellState:
    """What `commander status` reports."""

    armed: bool
    mode: str
    landed: bool


class Shell:
    def __init__(self, params: ParamStore, sysid: int, state: Callable[[], ShellState]) -> None:
        self.params = params
        self.sysid = sysid
        self.state = state
        self._line = ""

    def on_input(self, device: int, data: bytes) -> list[SerialControlOut]:
        if device != SERIAL_CONTROL_DEV_SHELL:
            return []
        out = ""
        for ch in data.decode("ascii", errors="replace"):
            if ch in "\r\n":
                line, self._line = self._line.strip(), ""
                out += "\n" + (self.run(line) if line else "") + PROMPT
            elif ch == "\x7f" or ch == "\b":
                self._line = self._line[:-1]
            else:
                self._line += ch
        return _chunks(out)

    def run(self, line: str) -> str:
        words = line.split()
        if words[:2] == ["ver", "all"] or words == ["ver"]:
            return self._ver()
        if words[:2] == ["param", "show"]:
            return self._param_show(words[2] if len(words) > 2 else "*")
        if words[:2] == ["commander", "status"]:
            s = self.state()
            return (f"arming: {'ARMED' if s.armed else 'STANDBY'}\n"
                    f"main state: {s.mode}\n"
                    f"landed: {'yes' if s.landed else 'no'}\n")
        return f"nsh: {words[0]}: command not found\n"

    def _ver(self) -> str:
        number = px4_version.FLIGHT_SW_VERSION
        return ("HW arch: PX4_SITL\n"
                f"FW git-hash: {px4_version.RELEASE_GIT_HASH}\n"
                f"FW version: {number >> 24}.{number >> 16 & 0xFF}.{number >> 8 & 0xFF} {number & 0xFF:x} ({number})\n"
                f"FW git tag: {px4_version.RELEASE_TAG}\n"
                "OS: Linux\n"
                "Build datetime: (sitl_stub)\n"
                "Build variant: default\n"
                f"MAV_SYS_ID: {self.sysid} (sitl_stub: a Python emulation, not PX4)\n")

    def _param_show(self, pattern: str) -> str:
        lines = ["Symbols: x = used, + = saved, * = unsaved"]
        shown = 0
        for i in range(self.params.count):
            definition = self.params.by_index(i)
            assert definition is not None
            if not fnmatch.fnmatchcase(definition.name, pattern):
                continue
            value = self.params[definition.name]
            text = f"{int(value)}" if definition.type.name.startswith("INT") else f"{value:.4f}"
            lines.append(f"x   {definition.name} [{i},{i}] : {text}")
            shown += 1
        lines.append(f"\n {shown}/{self.params.count} parameters used.")
        return "\n".join(lines) + "\n"


def _chunks(text: str) -> list[SerialControlOut]:
    raw = text.encode("ascii", errors="replace")
    return [SerialControlOut(SERIAL_CONTROL_DEV_SHELL, SERIAL_CONTROL_FLAG_REPLY, raw[i:i + _CHUNK])
            for i in range(0, len(raw), _CHUNK)]
