"""The shell's edge to the vehicles: one MAVSDK connection per UAV (`mavsdk_link`) and its
telemetry (`telemetry`), who is on which port (`census`), the link guard and pinning of a UAV's
source (`guard`), MAVLink 2 signing (`signing`), and the QGroundControl mirror (`gcs`)."""
