# The map family of `swarmctl bench coverage` (issue #13): where the base stands (centre, edge,
# corner), what stands in the way (open, cluttered: random boxes, corridor: walls with one gap
# each), 3 to 10 UAVs, radio range / grid spacing from 2 to 5. Each (family, seed) is one map:
# the seed draws the random boxes and places the corridor gaps, and seeds the planner.
#
#   base     centre | edge (the middle of the south side) | corner (south-west)
#   clutter  open | cluttered (boxes: how many random 5-15 m boxes) | corridor (walls: how many)
families:
  - {name: centre-open,      area: [70, 70],  spacing_m: 5, base: centre, clutter: open,      uavs: 5,  range_ratio: 2.4}
  - {name: centre-cluttered, area: [70, 70],  spacing_m: 5, base: centre, clutter: cluttered, boxes: 6, uavs: 5, range_ratio: 2.4}
  - {name: centre-corridor,  area: [70, 70],  spacing_m: 5, base: centre, clutter: corridor,  walls: 2, uavs: 6, range_ratio: 3}
  - {name: edge-open,        area: [100, 50], spacing_m: 5, base: edge,   clutter: open,      uavs: 4,  range_ratio: 3}
  - {name: edge-cluttered,   area: [100, 50], spacing_m: 5, base: edge,   clutter: cluttered, boxes: 5, uavs: 7, range_ratio: 2}
  - {name: edge-corridor,    area: [80, 60],  spacing_m: 5, base: edge,   clutter: corridor,  walls: 2, uavs: 8, range_ratio: 3}
  - {name: corner-open,      area: [100, 50], spacing_m: 5, base: corner, clutter: open,      uavs: 7,  range_ratio: 2.4}
  - {name: corner-cluttered, area: [100, 50], spacing_m: 5, base: corner, clutter: cluttered, boxes: 5, uavs: 10, range_ratio: 2}
  - {name: corner-corridor,  area: [60, 60],  spacing_m: 5, base: corner, clutter: corridor,  walls: 2, uavs: 3, range_ratio: 5}
