# A chain that holds in 3D: every planned link is within radio range between the radios' real
# positions (base antenna 2 m above the ground, UAV layers 10 to 18 m), not only on the map plane.
# comm.link_model: 3d plans on a horizontal reach of sqrt((34 - 4)^2 - 16^2) = 25.4 m (docs/controller.md, "Links in 3D"):
# a 34 m radio less the default 4 m link margin (arrival, PX4's tracking, motion). The mission had a
# 30 m radio from before that margin; with the margin its reach fell to 20.5 m, the map's far
# corners went beyond what a chain of 5 reaches and `validate` warned, truly. 34 m gives back the
# reach the mission was drawn for, so every node can be covered.
#   swarmctl run missions/relay_3d.yaml --sitl
name: relay-3d-120x120
origin: {lat_deg: 44.4056, lon_deg: 8.9463, alt_amsl_m: 50.0}
area: {width_m: 120, height_m: 120}
grid: {spacing_m: 10}
base: {x_m: 55, y_m: 55}
obstacles:
  boxes: [{x_m: 80, y_m: 20, width_m: 12, height_m: 12}]
comm: {range_m: 34, max_cost: 10, obstacle_penalty: 2, penalty_radius_m: 5, link_model: 3d, base_antenna_m: 2}
coverage: {beta: 1.0, min_visits: 1}
planner: {solver: dual-ascent, seed: 0}
uavs:
  - {id: uav1, sysid: 1, url: "udpin://0.0.0.0:14540"}
  - {id: uav2, sysid: 2, url: "udpin://0.0.0.0:14541"}
  - {id: uav3, sysid: 3, url: "udpin://0.0.0.0:14542"}
  - {id: uav4, sysid: 4, url: "udpin://0.0.0.0:14543"}
  - {id: uav5, sysid: 5, url: "udpin://0.0.0.0:14544"}
flight: {altitude_m: 10, layer_spacing_m: 2, speed_m_s: 5, arrive_tolerance_m: 1.0, round_timeout_s: 30}
sitl: {speed_factor: 10}
