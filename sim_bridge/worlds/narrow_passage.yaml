# The paper's argument against pessimistic planners (§II): a straight gap of
# 1.10 m in a wall of rocks and logs. The real 0.60 m wide body (0.90 m with
# the safety margin) drives straight through; the circle circumscribing the
# robot about its turning axis (about 1.62 m across) does not fit, so a
# pessimistic planner finds no path at all.
name: narrow_passage
description: one straight 1.10 m gap in a long wall
gps_origin: {lat: 33.7756, lon: -84.3963}
bounds: {xmin: -6, ymin: -12, xmax: 20, ymax: 12}
start: {x: 0.0, y: 0.0, yaw: 0.0}
goal: {x: 15.0, y: 0.0}
obstacles:
  - {kind: log, from: [8.0, 0.75], to: [8.0, 12.0], radius: 0.2}
  - {kind: log, from: [8.0, -0.75], to: [8.0, -12.0], radius: 0.2}
  - {kind: rock, polygon: [[7.6, 0.95], [8.4, 0.95], [8.4, 2.0], [7.6, 2.0]], height: 0.7}
  - {kind: rock, polygon: [[7.6, -0.95], [7.6, -2.0], [8.4, -2.0], [8.4, -0.95]], height: 0.7}
  - {kind: tree, x: 8.3, y: 4.0, radius: 0.3, height: 5.0}
  - {kind: tree, x: 8.3, y: -4.0, radius: 0.3, height: 5.0}
  - {kind: tree, x: 3.0, y: 3.5, radius: 0.25, height: 4.0}
  - {kind: tree, x: 12.0, y: -3.0, radius: 0.25, height: 4.0}
