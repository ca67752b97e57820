"""The MAVLink services a vehicle answers: mission protocol, parameters, FTP, streams, requests, time, shell.

See ../README.md, "Layout", for what lives where and which way the imports go.
"""
