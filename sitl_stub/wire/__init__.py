"""The MAVLink wire: typed messages, their codec (the only pymavlink user), the enums, signing.

See ../README.md, "Layout", for what lives where and which way the imports go.
"""
