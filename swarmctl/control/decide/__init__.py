"""The flight core: every decision the controller makes, without I/O.

Each module takes observations (telemetry snapshots, link verdicts, operator requests) and
times (mission and wall seconds, passed in) and returns values or typed actions; the asyncio
shell in `swarmctl.control` gathers the observations, calls these, and carries the actions
out. Nothing here imports asyncio, mavsdk, pymavlink, socket, time or threading (a test
checks), so every rule is unit-tested with plain values.

  verdicts   link verdict, arrival, no-progress watch
  table      the per-UAV runtime table (requests in flight, release, task timer, cool-down)
  requests   applying supervisors' and operators' requests to the planner and the table
  supervise  what a supervisor does about one UAV: report it lost, send it home, bring it back
  watch      one round's arrival watch: who arrived, who is out, when the round is over
  homing     the end of a run: who must be (re)commanded home, and who landed
  columns    take-offs and landings over the homes while others fly: who crosses whose column
"""
