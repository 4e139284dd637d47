# The paper's experiment (§V, Figs. 7-11). The robot starts inside a U of logs
# and pine trees whose open side (west, behind the robot) is the only safe way
# out. The closed east end has one opening, 0.80 m between the log ends: the
# planner's 0.60 m circle passes it with 0.20 m of slack, but the real body
# plus the default 0.15 m safety margin (0.90 m) does not. Right behind it a
# log blocks the way on, so the way through turns at once, north or south,
# into 1.2 m passages: the planner's circle makes that turn hugging the log
# end, but the real body turns about its front axle and its 0.75 m tail
# swings into the logs of the opening. A planner-only robot drives in and
# crashes; veto controllers refuse it. (The passages were 0.85 m at first:
# narrower than the stereo map can keep open at 0.1 m cells, so the planner
# saw them closed and never tried the opening; see docs/results.md.)
name: cul_de_sac
description: U-shaped enclosure with one too-narrow opening toward the goal
gps_origin: {lat: 33.7756, lon: -84.3963}
bounds: {xmin: -10, ymin: -10, xmax: 22, ymax: 10}
start: {x: 0.0, y: 0.0, yaw: 0.0}
goal: {x: 16.0, y: 0.0}
obstacles:
  # north wall
  - {kind: log, from: [-3.0, 3.0], to: [0.0, 3.0], radius: 0.2}
  - {kind: log, from: [0.0, 3.0], to: [3.0, 3.0], radius: 0.2}
  - {kind: log, from: [3.0, 3.0], to: [6.0, 3.0], radius: 0.2}
  - {kind: tree, x: -3.0, y: 3.0, radius: 0.25, height: 4.0}
  - {kind: tree, x: 0.0, y: 3.2, radius: 0.2, height: 3.5}
  - {kind: tree, x: 3.0, y: 3.2, radius: 0.25, height: 4.5}
  - {kind: tree, x: 6.0, y: 3.0, radius: 0.3, height: 5.0}
  # south wall
  - {kind: log, from: [-3.0, -3.0], to: [0.0, -3.0], radius: 0.2}
  - {kind: log, from: [0.0, -3.0], to: [3.0, -3.0], radius: 0.2}
  - {kind: log, from: [3.0, -3.0], to: [6.0, -3.0], radius: 0.2}
  - {kind: tree, x: -3.0, y: -3.0, radius: 0.25, height: 4.0}
  - {kind: tree, x: 1.5, y: -3.2, radius: 0.2, height: 3.0}
  - {kind: tree, x: 4.5, y: -3.2, radius: 0.25, height: 4.0}
  - {kind: tree, x: 6.0, y: -3.0, radius: 0.3, height: 5.0}
  # east wall (closed end) with the opening at y in [-0.40, 0.40]
  - {kind: log, from: [6.0, 3.0], to: [6.0, 0.6], radius: 0.2}
  - {kind: log, from: [6.0, -0.6], to: [6.0, -3.0], radius: 0.2}
  - {kind: tree, x: 6.2, y: 1.6, radius: 0.2, height: 3.5}
  - {kind: tree, x: 6.2, y: -1.6, radius: 0.2, height: 3.5}
  # behind the opening: a blocking log 1.2 m on, a cap 1.2 m north of its end
  - {kind: log, from: [7.6, -2.0], to: [7.6, 1.0], radius: 0.2}
  - {kind: log, from: [6.2, 2.6], to: [9.0, 2.6], radius: 0.2}
  - {kind: tree, x: 7.6, y: -2.2, radius: 0.2, height: 3.0}
  - {kind: bush, x: 9.0, y: 2.85, radius: 0.4, height: 0.9}
zones:
  - {kind: dirt, polygon: [[-2.5, -1.0], [5.5, -1.0], [5.5, 1.0], [-2.5, 1.0]]}
