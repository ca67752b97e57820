"""sitl_stub: PX4-like IRIS quadcopters over real MAVLink 2, N per process, with fault injection.

The stub imports nothing from swarmctl: it is a vehicle, not a client.
"""

from .autopilot import Vehicle, VehicleTruth
from .faults import Fault, FaultKind, parse_fault
from .fleet import DEFAULT_HOME, Fleet, VehicleSpec, grid_specs
from .radio_link import RadioSettings
from .wire.modes import FlightMode, LandedState

__all__ = [
    "DEFAULT_HOME",
    "Fault",
    "FaultKind",
    "Fleet",
    "FlightMode",
    "LandedState",
    "RadioSettings",
    "Vehicle",
    "VehicleSpec",
    "VehicleTruth",
    "grid_specs",
    "parse_fault",
]
