"""The MAVLink services a vehicle answers: mission protocol, parameters, FTP, streams, requests,
time, shell.

Imports only `vehicle/` and `wire/` (see ../README.md, "Layout").
"""
