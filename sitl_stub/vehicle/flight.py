"""The flight state as the commander's helpers see it: the Target it steers to, and Protocols.

`commander.py` owns the state (armed, mode, target, home, the failsafe timers) and hands itself
to the modules it delegates modes, commands and failsafes to (failsafe_actions.py, guided.py,
orbit.py, navigator.py, ...). Those take it as `FlightView` (what they read and say) or `Flight`
(and the mode changes they may make), extended by the fields each of them owns, never as a
`Commander`: so none of them imports the commander that imports them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from ..wire.modes import FlightMode, MavResult, Severity
from .geo import GeoOrigin
from .params import ParamStore
from .physics import Kinematics, Limits


@dataclass
class Target:
    """Where the current mode steers: local east / north / up from the spawn point, metres."""

    x_m: float
    y_m: float
    z_m: float
    yaw_rad: float | None = None


class FlightView(Protocol):
    """What every helper reads of the flight state, and its status texts."""

    params: ParamStore
    kin: Kinematics
    origin: GeoOrigin
    mode: FlightMode
    armed: bool
    gps_ok: bool
    wall_s: float
    home: Target
    home_valid: bool
    target: Target

    @property
    def in_air(self) -> bool: ...

    def say(self, severity: Severity, text: str) -> None: ...

    def limits(self) -> Limits: ...


class Flight(FlightView, Protocol):
    """...and the mode changes a command or a failsafe may make."""

    def cancel_pending(self) -> None: ...

    def enter_hold(self) -> None: ...

    def enter_rtl(self) -> None: ...

    def enter_land(self) -> None: ...

    def disarm(self, forced: bool = False, reason: str = "external command") -> MavResult: ...
