"""One simulated vehicle's flight, sans-IO: commander, modes, failsafes, physics, battery,
parameters, mission and fence.

Imports only `wire/` (see ../README.md, "Layout").
"""
