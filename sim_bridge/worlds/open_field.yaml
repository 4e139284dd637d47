# Scattered pine trees and no trap: the planner alone should do.
name: open_field
description: scattered trees, no trap
gps_origin: {lat: 33.7756, lon: -84.3963}
bounds: {xmin: -8, ymin: -15, xmax: 32, ymax: 15}
start: {x: 0.0, y: 0.0, yaw: 0.0}
goal: {x: 25.0, y: 0.0}
obstacles:
- {kind: tree, x: 18.0, y: 9.53, radius: 0.31, height: 3.3}
- {kind: tree, x: 10.2, y: 8.97, radius: 0.15, height: 5.4}
- {kind: tree, x: 22.13, y: -0.77, radius: 0.21, height: 3.5}
- {kind: tree, x: 9.12, y: -1.32, radius: 0.25, height: 4.4}
- {kind: tree, x: 26.89, y: 7.02, radius: 0.27, height: 6.0}
- {kind: tree, x: 8.17, y: -8.15, radius: 0.27, height: 2.7}
- {kind: tree, x: 14.19, y: 10.01, radius: 0.28, height: 4.3}
- {kind: tree, x: 14.92, y: -6.06, radius: 0.15, height: 3.2}
- {kind: tree, x: 19.61, y: -7.19, radius: 0.22, height: 2.5}
- {kind: tree, x: 22.92, y: -8.29, radius: 0.2, height: 5.6}
- {kind: tree, x: 15.23, y: 8.33, radius: 0.28, height: 5.1}
- {kind: tree, x: 15.19, y: 8.91, radius: 0.22, height: 4.6}
- {kind: tree, x: 4.42, y: -2.7, radius: 0.21, height: 3.0}
- {kind: tree, x: 22.59, y: -2.89, radius: 0.35, height: 4.6}
