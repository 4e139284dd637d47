# Two mud patches with low traction. The first lies across the direct route,
# where the robot slips in it; the second, far off to the north-east, is the
# one a self-supervised colour model should recognise from a distance.
name: mud_field
description: grass with dirt tracks and two mud patches
gps_origin: {lat: 33.7756, lon: -84.3963}
bounds: {xmin: -6, ymin: -12, xmax: 30, ymax: 20}
start: {x: 0.0, y: 0.0, yaw: 0.0}
goal: {x: 24.0, y: 0.0}
obstacles:
  - {kind: tree, x: 6.0, y: 4.0, radius: 0.25, height: 4.0}
  - {kind: tree, x: 15.0, y: -4.5, radius: 0.3, height: 5.0}
  - {kind: bush, x: 19.0, y: 3.5, radius: 0.6, height: 0.9}
  - {kind: rock, polygon: [[10, -6], [11.2, -6.3], [11.4, -5.2], [10.3, -5.0]], height: 0.5}
zones:
  - {kind: dirt, polygon: [[-3, -1.2], [26, -1.2], [26, 1.2], [-3, 1.2]]}
  - {kind: mud, polygon: [[7.0, -2.5], [10.0, -2.5], [10.0, 2.5], [7.0, 2.5]]}
  - {kind: mud, polygon: [[16.0, 10.0], [21.0, 10.0], [21.0, 15.0], [16.0, 15.0]]}
