"""One simulated vehicle's flight: commander, modes, failsafes, physics, battery, parameters, mission and fence.

See ../README.md, "Layout", for what lives where and which way the imports go.
"""
