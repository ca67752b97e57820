"""The MAVLink wire: typed messages, their codec (the only pymavlink user), the enums, signing.

The bottom layer: imports nothing else of sitl_stub (see ../README.md, "Layout").
"""
