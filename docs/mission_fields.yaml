# What each key of a mission file means: the prose of the mission file reference.
# Types, ranges, lengths and defaults are not written here: the docs build reads them from the
# models (swarmctl.mission.Mission) and joins this text to them. The build fails when a model
# field has no entry here or an entry names no field, so the reference cannot drift.
# Keys are dotted paths; `[]` is an item of a list. Links are relative to docs/.

name: shown in tables and plots
origin: >-
  WGS84 position of local (0, 0). `origin: auto` instead of the origin's numbers: the base station
  stands at the centroid of the vehicles' homes (the numbers are then PX4 SITL's default home,
  where a bundled stub starts)
origin.lat_deg: latitude of local (0, 0)
origin.lon_deg: longitude of local (0, 0)
origin.alt_amsl_m: altitude of the local origin
origin.auto: >-
  set by `origin: auto` (write that rather than this key): the flight puts the base station at the
  centroid of the UAVs' homes
area: give either the rectangle (`width_m` and `height_m`) or a polygon, not both
area.width_m: rectangle `[0, w] x [0, h]` ...
area.height_m: '... with `width_m`'
area.polygon: >-
  ... or a simple polygon, a list of `[x_m, y_m]` vertices, at least 3 (edges that cross or touch are
  refused)
grid: the grid of nodes the UAVs fly to
grid.spacing_m: node spacing; nodes at spacing/2 + i*spacing
base: base station; inside the area; snapped to the nearest free node
base.x_m: east of the origin
base.y_m: north of the origin
obstacles: fixed boxes, polygons and random boxes
obstacles.boxes: fixed boxes, south-west corner + size (east, north)
obstacles.boxes[].x_m: the box's south-west corner, east
obstacles.boxes[].y_m: the box's south-west corner, north
obstacles.boxes[].width_m: the footprint's size east
obstacles.boxes[].height_m: the footprint's size north (how tall the box is, is `top_m`)
obstacles.boxes[].top_m: 'how tall, above the launch ground (absent: taller than every layer)'
obstacles.polygons: >-
  polygon obstacles (a QGC exclusion zone, a building's outline). Nodes inside are dropped, links
  through them are blocked, each counts once in the radio penalty and moves fly round them, exactly
  as for a box
obstacles.polygons[].vertices: >-
  a simple polygon's `[x_m, y_m]` vertices in either winding (edges that cross or touch are refused,
  naming them)
obstacles.polygons[].top_m: as for boxes
obstacles.random: random boxes added to the fixed ones
obstacles.random.count: how many random boxes
obstacles.random.min_size_m: side lengths drawn uniformly, at least this (`min_size_m` <= `max_size_m`)
obstacles.random.max_size_m: '... and at most this'
obstacles.random.seed: map seed; a sweep seed s adds s. No box comes within spacing_m/2 of the base
obstacles.random.min_top_m: >-
  tops drawn uniformly from this ... (both or neither; from their own generator: the boxes' layout
  does not change); none: taller than every layer
obstacles.random.max_top_m: '... to this'
targets: secondary tasks; snapped to the nearest node
targets[].x_m: east of the origin
targets[].y_m: north of the origin
targets[].task_s: how long the task at the target lasts
comm: the radio and the chain's cost
comm.range_m: d_comm_max, longest radio link, in 3D between the radios with the default `link_model`
comm.max_cost: c_comm at `range_m` (c_comm = max_cost * d / range_m ...)
comm.obstacle_penalty: '... plus this per obstacle within `penalty_radius_m` of the link'
comm.penalty_radius_m: the radius of the obstacle penalty
comm.penalty_reference: measure the radius from the whole link or its midpoint
comm.link_model: >-
  `3d`: links between the radios' real heights with `link_margin_m` to spare ("Links in 3D" in
  [Controller design](controller.md)); `horizontal`: on the map plane as the chapter draws them (for
  reproducing it: such links break in the air)
comm.base_antenna_m: 'the base radio''s height above the launch ground (with `link_model: 3d`)'
comm.link_margin_m: >-
  taken off `range_m` before the 3D reach; none: 2 x (`flight.arrive_tolerance_m` + 1), as each end
  of a link may be off its node by the arrival tolerance plus PX4's tracking (0.5 m), plus 0.5 m for
  a transition's motion; name more for GPS without RTK
coverage: the goal, and what the chain's coverage term reads
coverage.beta: weight of the visit count in the chain cost
coverage.min_visits: 'goal: every coverage target visited this often'
coverage.normalise: cost term reads count - min(count over targets), floored at 0
coverage.window_rounds: cost term reads only the visits of the last N rounds
coverage.mode: >-
  `visits`: done at `min_visits`; `patrol`: runs to `duration_s` / `--duration`, the round cap or
  Ctrl-C, judged by idleness (see [Long-term patrol](patrol.md))
coverage.duration_s: mission seconds to run for (in `visits` mode a time limit)
coverage.revisit_s: >-
  required revisit period: one number of seconds (> 0, <= 86400) for the whole area, or a list of regions
  `[{polygon, revisit_s}]` (a node in several polygons takes the shortest; one region without
  `polygon` is the rest of the area; a polygon must hold a node)
coverage.revisit_s[].polygon: 'the region''s `[x_m, y_m]` vertices, at least 3; absent: the rest of the area'
coverage.revisit_s[].revisit_s: the region's revisit period
planner: the planner
planner.policy: 'left out: `reach-cheap`, and `lookahead` for a patrol (`coverage.mode: patrol`); see [Policies](policies.md) and [Long-term patrol](patrol.md)'
planner.solver: chain solver (dual ascent falls back to exact when it fails)
planner.seed: tie-breaking generator; a sweep seed s adds s
planner.max_rounds: 'round cap; a run that hits it reports `covered: false`'
planner.sim_round_s: 'offline only: a target''s task lasts ceil(task_s / sim_round_s) rounds'
uavs: the vehicles, one UDP port per UAV
uavs[].id: the UAV's name, unique
uavs[].sysid: PX4's `MAV_SYS_ID`, unique
uavs[].url: >-
  how to reach it: `udpin://`, `udp://`, `tcp://`, `serial://`...; network URLs need a port 1-65535
uavs[].endurance_s: this UAV's hover time on a full battery (overrides `fleet.endurance_s`)
fleet: the fleet's batteries and base service
fleet.endurance_s: >-
  hover time on a full battery (a UAV's own `endurance_s` overrides it); none: the simulator models
  no battery, the stub keeps its own 1200 s
fleet.swap_s: >-
  at the base, a fresh battery after this long on the ground (simulator, and the stub's base
  service) ...
fleet.charge_s: >-
  ... or a charger: empty to full in this long (give one of the two). A UAV sent home at
  `battery_leave_percent` from the farthest node after a whole round must land above 15 % (PX4's
  BAT_LOW_THR), or the mission is refused with the percent to raise it to
fleet.rotation: >-
  when each UAV leaves for the base: `joint` at `battery_leave_percent` alone; `spread` one at a
  time, evenly over a battery's flight; `surplus` the UAVs beyond the farthest target's chain in
  waves a trip apart; `auto` spread when that keeps the farthest ring's UAVs up on average, else
  joint (measured: [Long-term patrol](patrol.md))
flight: how the vehicles fly; the controller's use of these keys is in [Controller design](controller.md)
flight.altitude_m: lowest flight layer
flight.layer_spacing_m: >-
  each UAV flies its own layer (mission order); the top layer must stay <= `max_altitude_m`
flight.speed_m_s: the cruise speed, set after take-off
flight.arrive_tolerance_m: a UAV within this of its node (and its layer) has arrived
flight.round_timeout_s: a round ends at the latest this long after its gotos
flight.geofence_margin_m: the inclusion fence and every goto's check are the area plus this
flight.max_altitude_m: the top layer's limit, and GF_MAX_VER_DIST
flight.connect_timeout_s: how long preflight waits for the UAVs to answer
flight.quorum: 'how many UAVs must answer (1..len(uavs)); none: all UAVs'
flight.battery_leave_percent: a UAV below this leaves for the base
flight.battery_rejoin_percent: a landed UAV charged above this takes off again
flight.end_action: what every UAV does at the end of the run
flight.on_record_loss: 'when the log or checkpoint cannot be written: fly on, or everyone home'
flight.unreachable_wait_s: how long to wait for UAVs to come back when too few are left to reach every target
flight.launch_radius_m: every vehicle's home must lie this close to the base station, else the run is refused (exit 4)
flight.home_spread_m: home altitudes differing by more are reported ...
flight.on_home_spread: '... and flown (`warn`) or refused (`refuse`)'
flight.min_separation_m: the least 3D distance kept between UAVs; the bundled stub stands vehicles this far apart
flight.obstacle_clearance_m: a layer flies over a box only this far above its `top_m`; else it flies round it
safety: what each vehicle is told to do on its own, set in preflight and read back
safety.fence: >-
  upload an inclusion fence (area + `geofence_margin_m`), the no-fly obstacles as exclusion
  polygons, and GF_MAX_VER_DIST / GF_MAX_HOR_DIST to every vehicle
safety.fence_action: GF_ACTION on a breach
safety.link_loss_action: 'NAV_DLL_ACT: what a vehicle does when the controller falls silent ...'
safety.link_loss_timeout_s: '... for this long (COM_DL_LOSS_T)'
safety.signing_key_file: >-
  MAVLink 2 signing with this 32-byte key (a file of 64 hex digits, relative to the working
  directory); see [Controller design](controller.md)
safety.rally_points: >-
  safe points kept from a `.plan` file and written back by `export-plan` (not uploaded to the
  vehicles yet)
safety.rally_points[].x_m: east of the origin
safety.rally_points[].y_m: north of the origin
safety.rally_points[].alt_m: above home
events: scheduled at the start of their `round`
events[].round: the round the event applies at
events[].uav: the UAV it applies to (a mission UAV's id)
events[].kind: the state change
events[].rounds: '`busy` only: how long; absent: until `free`'
sitl: SITL stub options (see [sitl_stub](sitl-stub.md))
sitl.speed_factor: the stub's simulation speed
sitl.faults: faults the stub injects, by mission time (see [sitl_stub's faults](sitl-stub.md#faults))
sitl.faults[].uav: the UAV whose vehicle fails (a mission UAV's id)
sitl.faults[].at_s: when, in mission seconds
sitl.faults[].kind: what fails
sitl.faults[].duration_s: 'how long; absent: until cleared'
sitl.faults[].percent: '`battery`: the level the battery is set to (needed by it)'
sitl.faults[].direction: >-
  `link_loss`: `both`, `uplink` (GCS->vehicle lost) or `downlink` (vehicle->GCS lost)
sitl.faults[].mode: >-
  `refuse_commands`: `nack` (COMMAND_ACK DENIED) or `no_ack` (dropped: MAVSDK times out after 2 s)
sitl.gps_noise_m: the stub's GPS noise
gcs: >-
  a ground station shown every UAV's MAVLink; see [Watch in
  QGroundControl](flying.md#watch-in-qgroundcontrol)
gcs.url: '`udpout://HOST:PORT` or `udpin://HOST:PORT` (QGroundControl: `udpout://127.0.0.1:14550`)'
gcs.allow_commands: >-
  let the ground station's commands through to the vehicles (false: it sees everything, commands
  nothing)
