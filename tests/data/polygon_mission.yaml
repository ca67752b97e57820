# A polygon area with a box and two polygon obstacles (one low enough to fly over at 7 m and up)
name: poly
origin: {lat_deg: 44.4056, lon_deg: 8.9463, alt_amsl_m: 50.0}
area: {polygon: [[0, 0], [40, 0], [40, 30], [20, 40], [0, 30]]}
grid: {spacing_m: 5}
base: {x_m: 2.5, y_m: 2.5}
obstacles:
  boxes: [{x_m: 30, y_m: 5, width_m: 4, height_m: 4}]
  polygons:
    - vertices: [[12, 12], [22, 10], [24, 20], [15, 24]]
    - {vertices: [[5, 20], [9, 20], [7, 27]], top_m: 5}
uavs:
  - {id: uav1, sysid: 1, url: "udpin://0.0.0.0:14540"}
  - {id: uav2, sysid: 2, url: "udpin://0.0.0.0:14541"}
  - {id: uav3, sysid: 3, url: "udpin://0.0.0.0:14542"}
  - {id: uav4, sysid: 4, url: "udpin://0.0.0.0:14543"}
  - {id: uav5, sysid: 5, url: "udpin://0.0.0.0:14544"}
