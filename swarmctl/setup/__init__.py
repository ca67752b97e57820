"""Setting up with real vehicles: `swarmctl init` (a mission from the vehicles on the network)
and `swarmctl doctor` (is this machine, and are these vehicles, ready to fly a mission).

`heard` and `write` decide (pure); `listen` and `probe` do the I/O; `commands` is the CLI shell.
"""
