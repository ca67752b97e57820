# Long-term patrol of the reference map (issue #13): the chapter's 70 x 70 m area, 6 UAVs, the
# lookahead policy chasing the worst period-weighted idleness for two hours of mission time, a
# hot spot (the north-east quarter) to be seen every 3 minutes and the rest every 10, and
# batteries of 20 minutes that are swapped at the base in a minute.
name: patrol-70x70
origin: {lat_deg: 44.4056, lon_deg: 8.9463, alt_amsl_m: 50.0}
area: {width_m: 70, height_m: 70}
grid: {spacing_m: 5}
base: {x_m: 32.5, y_m: 32.5}
obstacles:
  random: {count: 6, min_size_m: 5, max_size_m: 15, seed: 0}
comm: {range_m: 19, base_antenna_m: 9, max_cost: 10, obstacle_penalty: 2, penalty_radius_m: 3}
coverage:
  beta: 1.0
  mode: patrol
  duration_s: 7200
  revisit_s:
    - {polygon: [[35, 35], [70, 35], [70, 70], [35, 70]], revisit_s: 180}
    - {revisit_s: 600}
planner: {policy: lookahead, solver: dual-ascent, seed: 0}
uavs:
  - {id: uav1, sysid: 1, url: "udpin://0.0.0.0:14540"}
  - {id: uav2, sysid: 2, url: "udpin://0.0.0.0:14541"}
  - {id: uav3, sysid: 3, url: "udpin://0.0.0.0:14542"}
  - {id: uav4, sysid: 4, url: "udpin://0.0.0.0:14543"}
  - {id: uav5, sysid: 5, url: "udpin://0.0.0.0:14544"}
  - {id: uav6, sysid: 6, url: "udpin://0.0.0.0:14545"}
# Six UAVs, not the chapter's five: the farthest ring is 5 hops out, so it needs five UAVs up at
# once, and five 20-minute batteries (893 s flown between rejoin and leave, a trip through the
# base of about 87 s) keep only 4.6 up on average. Five could only rotate together, the sky
# emptying for a trip every battery (`swarmctl validate` warned so); six keep 5.5 up, so
# fleet.rotation auto spreads their trips and the far ring stays in reach through the swaps.
fleet: {endurance_s: 1200, swap_s: 60}
flight: {altitude_m: 10, layer_spacing_m: 1.6, speed_m_s: 5, arrive_tolerance_m: 1.0, round_timeout_s: 30}
sitl: {speed_factor: 20}
# comm (above): radios of 19 m, the base's on a 9 m mast. Links are judged between the radios'
# real positions: 19 m less 4 m of margin for arrival, tracking and motion, over the 9 m height
# gap, leaves exactly the 12 m of horizontal reach the chapter's radios have on its plane, so the
# planner sees the chapter's map. The six layers are 1.6 m apart (10-18 m, above the 1.5 m
# min_separation_m) to keep that 9 m gap: 2 m apart they would reach 20 m, and the 11 m gap
# would cut the reach to 10.2 m, below the map's 11.2 m links (two grid steps by one), putting
# the far ring 7 hops out, beyond six UAVs.
