# The demo for PX4's own multi-vehicle SITL (Gazebo or jMAVSim): instance i has MAV_SYS_ID i+1 and
# sends its API link to UDP 14540+i on localhost, all near PX4's default home. `origin: auto`
# puts the base station at the centroid of the vehicles' homes, so nothing here names a place:
#   PX4:   Tools/simulation/gazebo-classic/sitl_multiple_run.sh -n 5 (or your launcher), then
#          swarmctl run missions/px4_sitl.yaml
#   stub:  swarmctl run missions/px4_sitl.yaml --sitl   (the bundled stub, around PX4's home)
# Layers are heights above each vehicle's own home; every vehicle gets an inclusion fence and
# returns home by itself if the controller falls silent for 10 s (safety section).
name: px4-sitl-5
origin: auto
area: {width_m: 30, height_m: 30}
grid: {spacing_m: 5}
base: {x_m: 2.5, y_m: 2.5}
obstacles:
  boxes: [{x_m: 14, y_m: 14, width_m: 4, height_m: 4, top_m: 8}]
# Radios: 19 m, the base's on a 9 m mast. Links are judged between the radios' real positions
# (layers 10-18 m): 19 m less 4 m of margin for arrival, tracking and motion, over the 9 m height
# gap, leaves exactly the 12 m of horizontal reach the chapter's radios have on its plane, so the
# planner sees the chapter's map.
comm: {range_m: 19, base_antenna_m: 9, max_cost: 10, obstacle_penalty: 2, penalty_radius_m: 3}
coverage: {beta: 1.0, min_visits: 1}
uavs:
  - {id: uav1, sysid: 1, url: "udpin://0.0.0.0:14540"}
  - {id: uav2, sysid: 2, url: "udpin://0.0.0.0:14541"}
  - {id: uav3, sysid: 3, url: "udpin://0.0.0.0:14542"}
  - {id: uav4, sysid: 4, url: "udpin://0.0.0.0:14543"}
  - {id: uav5, sysid: 5, url: "udpin://0.0.0.0:14544"}
flight: {altitude_m: 10, layer_spacing_m: 2, speed_m_s: 5, launch_radius_m: 30, min_separation_m: 2}
safety: {fence: true, fence_action: rtl, link_loss_action: rtl, link_loss_timeout_s: 10}
sitl: {speed_factor: 5}
