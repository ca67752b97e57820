# Issue 21's 90 x 60 m mission as a user wrote it: 20 m radio, base antenna 1.5 m, layers 8-16 m,
# two boxes taller than the layers, no link model named (so 3d). Its 3-D reach is
# sqrt((20 - 4)^2 - 14.5^2) = 6.8 m, one 5 m grid step: `validate` warns that the nodes beyond
# 5 hops stay uncovered (a longer radio covers them); the chain holds in the air.
name: open-90x60
origin: {lat_deg: 44.4056, lon_deg: 8.9463, alt_amsl_m: 50.0}
area: {width_m: 90, height_m: 60}
grid: {spacing_m: 5}
base: {x_m: 5, y_m: 5}
obstacles:
  boxes: [{x_m: 30, y_m: 20, width_m: 10, height_m: 15}, {x_m: 60, y_m: 30, width_m: 12, height_m: 10}]
comm: {range_m: 20, base_antenna_m: 1.5, max_cost: 10, obstacle_penalty: 2, penalty_radius_m: 3}
coverage: {beta: 1.0, min_visits: 1}
planner: {seed: 0}
uavs:
  - {id: uav1, sysid: 1, url: "udpin://0.0.0.0:14540"}
  - {id: uav2, sysid: 2, url: "udpin://0.0.0.0:14541"}
  - {id: uav3, sysid: 3, url: "udpin://0.0.0.0:14542"}
  - {id: uav4, sysid: 4, url: "udpin://0.0.0.0:14543"}
  - {id: uav5, sysid: 5, url: "udpin://0.0.0.0:14544"}
flight: {altitude_m: 8, layer_spacing_m: 2, speed_m_s: 5, arrive_tolerance_m: 1.0, round_timeout_s: 30}
sitl: {speed_factor: 5}
