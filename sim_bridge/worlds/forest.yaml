# Dense pine trees about 2.4 m apart with fallen logs between them.
name: forest
description: dense pines and fallen logs
gps_origin: {lat: 33.7756, lon: -84.3963}
bounds: {xmin: -6, ymin: -12, xmax: 34, ymax: 12}
start: {x: 0.0, y: 0.0, yaw: 0.0}
goal: {x: 30.0, y: 0.0}
obstacles:
- {kind: tree, x: 3.15, y: -9.81, radius: 0.23, height: 3.2}
- {kind: tree, x: 2.92, y: -7.96, radius: 0.18, height: 2.9}
- {kind: tree, x: 3.65, y: -5.6, radius: 0.23, height: 3.9}
- {kind: tree, x: 3.52, y: -2.57, radius: 0.14, height: 6.3}
- {kind: tree, x: 3.62, y: 0.17, radius: 0.21, height: 3.2}
- {kind: tree, x: 2.57, y: 2.6, radius: 0.21, height: 3.3}
- {kind: tree, x: 3.54, y: 4.6, radius: 0.21, height: 4.2}
- {kind: tree, x: 2.88, y: 6.44, radius: 0.13, height: 6.4}
- {kind: tree, x: 2.95, y: 9.27, radius: 0.17, height: 5.9}
- {kind: tree, x: 4.74, y: -10.18, radius: 0.12, height: 3.1}
- {kind: tree, x: 6.05, y: -7.38, radius: 0.19, height: 4.9}
- {kind: tree, x: 5.92, y: -5.42, radius: 0.21, height: 5.6}
- {kind: tree, x: 5.2, y: -2.77, radius: 0.24, height: 6.6}
- {kind: tree, x: 4.91, y: 0.21, radius: 0.12, height: 5.9}
- {kind: tree, x: 5.83, y: 1.49, radius: 0.19, height: 6.2}
- {kind: tree, x: 4.72, y: 4.58, radius: 0.25, height: 4.8}
- {kind: tree, x: 5.72, y: 6.42, radius: 0.15, height: 4.1}
- {kind: tree, x: 4.95, y: 8.98, radius: 0.27, height: 5.1}
- {kind: tree, x: 7.58, y: -10.32, radius: 0.27, height: 4.5}
- {kind: tree, x: 8.47, y: -7.58, radius: 0.2, height: 6.5}
- {kind: tree, x: 8.14, y: -5.09, radius: 0.19, height: 6.5}
- {kind: tree, x: 7.68, y: -2.21, radius: 0.13, height: 4.4}
- {kind: tree, x: 7.83, y: 0.23, radius: 0.16, height: 6.1}
- {kind: tree, x: 8.05, y: 2.3, radius: 0.22, height: 6.9}
- {kind: tree, x: 7.57, y: 4.26, radius: 0.15, height: 2.7}
- {kind: tree, x: 7.4, y: 7.38, radius: 0.25, height: 3.0}
- {kind: tree, x: 7.95, y: 9.17, radius: 0.22, height: 5.5}
- {kind: tree, x: 9.93, y: -9.35, radius: 0.19, height: 5.3}
- {kind: tree, x: 10.39, y: -8.04, radius: 0.13, height: 4.4}
- {kind: tree, x: 10.57, y: -4.76, radius: 0.24, height: 3.0}
- {kind: tree, x: 10.78, y: -2.38, radius: 0.26, height: 4.9}
- {kind: tree, x: 10.78, y: -1.03, radius: 0.12, height: 2.6}
- {kind: tree, x: 9.85, y: 1.65, radius: 0.15, height: 5.1}
- {kind: tree, x: 9.55, y: 4.53, radius: 0.15, height: 5.6}
- {kind: tree, x: 9.53, y: 6.53, radius: 0.27, height: 4.9}
- {kind: tree, x: 10.64, y: 9.42, radius: 0.22, height: 3.4}
- {kind: tree, x: 12.7, y: -10.64, radius: 0.25, height: 6.8}
- {kind: tree, x: 13.1, y: -8.23, radius: 0.17, height: 3.9}
- {kind: tree, x: 12.06, y: -5.02, radius: 0.25, height: 3.9}
- {kind: tree, x: 13.11, y: -2.38, radius: 0.14, height: 6.0}
- {kind: tree, x: 13.14, y: -0.82, radius: 0.21, height: 5.4}
- {kind: tree, x: 12.75, y: 1.43, radius: 0.23, height: 5.3}
- {kind: tree, x: 13.05, y: 4.82, radius: 0.17, height: 5.7}
- {kind: tree, x: 13.11, y: 7.35, radius: 0.15, height: 2.6}
- {kind: tree, x: 12.81, y: 8.8, radius: 0.21, height: 6.8}
- {kind: tree, x: 14.83, y: -10.35, radius: 0.19, height: 5.5}
- {kind: tree, x: 14.44, y: -7.77, radius: 0.14, height: 5.5}
- {kind: tree, x: 15.46, y: -5.37, radius: 0.18, height: 4.9}
- {kind: tree, x: 14.6, y: -3.15, radius: 0.17, height: 4.6}
- {kind: tree, x: 14.41, y: -0.05, radius: 0.21, height: 3.8}
- {kind: tree, x: 14.41, y: 2.37, radius: 0.14, height: 3.1}
- {kind: tree, x: 14.48, y: 3.81, radius: 0.27, height: 3.7}
- {kind: tree, x: 14.73, y: 7.27, radius: 0.22, height: 3.3}
- {kind: tree, x: 14.91, y: 9.74, radius: 0.18, height: 5.7}
- {kind: tree, x: 16.84, y: -9.68, radius: 0.24, height: 6.2}
- {kind: tree, x: 17.64, y: -7.78, radius: 0.13, height: 4.8}
- {kind: tree, x: 17.76, y: -5.63, radius: 0.16, height: 4.9}
- {kind: tree, x: 17.75, y: -2.24, radius: 0.14, height: 3.3}
- {kind: tree, x: 17.82, y: -0.2, radius: 0.24, height: 7.0}
- {kind: tree, x: 18.01, y: 2.48, radius: 0.24, height: 4.3}
- {kind: tree, x: 17.6, y: 3.96, radius: 0.24, height: 5.9}
- {kind: tree, x: 17.71, y: 6.72, radius: 0.18, height: 4.4}
- {kind: tree, x: 16.75, y: 9.68, radius: 0.21, height: 4.2}
- {kind: tree, x: 19.87, y: -9.69, radius: 0.18, height: 6.2}
- {kind: tree, x: 20.39, y: -7.76, radius: 0.14, height: 5.9}
- {kind: tree, x: 20.49, y: -5.69, radius: 0.23, height: 6.2}
- {kind: tree, x: 20.39, y: -3.33, radius: 0.13, height: 6.9}
- {kind: tree, x: 19.26, y: -0.85, radius: 0.21, height: 4.5}
- {kind: tree, x: 20.15, y: 1.57, radius: 0.27, height: 3.5}
- {kind: tree, x: 20.18, y: 3.79, radius: 0.2, height: 2.6}
- {kind: tree, x: 19.54, y: 6.54, radius: 0.24, height: 4.5}
- {kind: tree, x: 19.18, y: 9.89, radius: 0.26, height: 6.6}
- {kind: tree, x: 21.85, y: -10.15, radius: 0.16, height: 3.1}
- {kind: tree, x: 21.55, y: -7.6, radius: 0.14, height: 3.3}
- {kind: tree, x: 22.7, y: -5.22, radius: 0.15, height: 5.5}
- {kind: tree, x: 21.87, y: -2.76, radius: 0.17, height: 4.8}
- {kind: tree, x: 22.38, y: -0.35, radius: 0.18, height: 6.1}
- {kind: tree, x: 22.72, y: 1.55, radius: 0.14, height: 3.0}
- {kind: tree, x: 22.87, y: 5.02, radius: 0.16, height: 6.9}
- {kind: tree, x: 21.79, y: 6.81, radius: 0.2, height: 6.6}
- {kind: tree, x: 21.56, y: 8.94, radius: 0.22, height: 2.8}
- {kind: tree, x: 24.23, y: -10.05, radius: 0.26, height: 5.9}
- {kind: tree, x: 25.06, y: -7.23, radius: 0.23, height: 6.3}
- {kind: tree, x: 24.85, y: -4.87, radius: 0.17, height: 3.3}
- {kind: tree, x: 24.96, y: -3.27, radius: 0.27, height: 5.2}
- {kind: tree, x: 24.36, y: 0.21, radius: 0.14, height: 4.8}
- {kind: tree, x: 24.03, y: 2.65, radius: 0.21, height: 6.1}
- {kind: tree, x: 24.29, y: 4.82, radius: 0.23, height: 5.4}
- {kind: tree, x: 25.23, y: 6.71, radius: 0.19, height: 5.6}
- {kind: tree, x: 25.07, y: 8.97, radius: 0.23, height: 3.4}
- {kind: tree, x: 27.07, y: -9.62, radius: 0.13, height: 5.8}
- {kind: tree, x: 26.32, y: -6.96, radius: 0.19, height: 4.3}
- {kind: tree, x: 27.31, y: -5.17, radius: 0.24, height: 2.9}
- {kind: tree, x: 27.09, y: -2.72, radius: 0.27, height: 2.7}
- {kind: tree, x: 26.93, y: -0.22, radius: 0.21, height: 2.8}
- {kind: tree, x: 27.13, y: 1.61, radius: 0.15, height: 6.5}
- {kind: tree, x: 26.58, y: 4.34, radius: 0.24, height: 5.7}
- {kind: tree, x: 27.07, y: 7.23, radius: 0.19, height: 5.3}
- {kind: tree, x: 27.45, y: 9.45, radius: 0.22, height: 4.3}
- {kind: tree, x: 29.48, y: -10.15, radius: 0.24, height: 4.2}
- {kind: tree, x: 29.35, y: -7.24, radius: 0.2, height: 4.0}
- {kind: tree, x: 29.86, y: -5.37, radius: 0.26, height: 6.0}
- {kind: tree, x: 29.33, y: -2.5, radius: 0.13, height: 4.3}
- {kind: tree, x: 29.48, y: 2.23, radius: 0.23, height: 5.1}
- {kind: tree, x: 29.29, y: 3.96, radius: 0.17, height: 3.8}
- {kind: tree, x: 29.3, y: 7.5, radius: 0.18, height: 4.5}
- {kind: tree, x: 29.22, y: 9.31, radius: 0.27, height: 6.5}
- kind: log
  from: [8.87, 7.54]
  to: [10.07, 9.09]
  radius: 0.15
- kind: log
  from: [18.28, -6.93]
  to: [19.87, -6.19]
  radius: 0.15
- kind: log
  from: [8.16, 5.53]
  to: [6.55, 5.92]
  radius: 0.14
- kind: log
  from: [16.92, -4.05]
  to: [18.9, -3.84]
  radius: 0.2
- kind: log
  from: [10.72, 2.92]
  to: [11.92, 5.0]
  radius: 0.21
- kind: log
  from: [12.7, -7.09]
  to: [10.63, -6.31]
  radius: 0.13
