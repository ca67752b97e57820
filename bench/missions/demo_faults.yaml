# Issue 21's fault mission: the bundled demo with a link loss and a crash injected into the stub,
# flown through the radio medium by bench/chain_in_air.py (README, "The relay chain in the air").
name: demo-faults
origin:
  lat_deg: 44.4056
  lon_deg: 8.9463
  alt_amsl_m: 50.0
area:
  width_m: 30
  height_m: 30
grid:
  spacing_m: 5
base:
  x_m: 2.5
  y_m: 2.5
obstacles:
  boxes:
  - x_m: 14
    y_m: 14
    width_m: 4
    height_m: 4
targets:
- x_m: 27.5
  y_m: 27.5
  task_s: 10
comm:
  range_m: 19
  base_antenna_m: 9
  max_cost: 10
  obstacle_penalty: 2
  penalty_radius_m: 3
coverage:
  beta: 1.0
  min_visits: 1
planner:
  solver: dual-ascent
  seed: 0
uavs:
- id: uav1
  sysid: 1
  url: udpin://0.0.0.0:14540
- id: uav2
  sysid: 2
  url: udpin://0.0.0.0:14541
- id: uav3
  sysid: 3
  url: udpin://0.0.0.0:14542
- id: uav4
  sysid: 4
  url: udpin://0.0.0.0:14543
- id: uav5
  sysid: 5
  url: udpin://0.0.0.0:14544
flight:
  altitude_m: 10
  layer_spacing_m: 2
  speed_m_s: 5
  arrive_tolerance_m: 1.0
  round_timeout_s: 30
sitl:
  speed_factor: 5
  faults:
  - uav: uav3
    kind: link_loss
    at_s: 40
    duration_s: 15
  - uav: uav5
    kind: crash
    at_s: 70
