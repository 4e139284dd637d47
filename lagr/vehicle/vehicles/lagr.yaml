# The DARPA LAGR robot of the paper (§III-A, Fig. 2): a differential-drive base whose
# turning axis sits just behind its front axle, so turning in place swings its tail.
name: lagr
description: the LAGR robot of the paper; speaks our own CAN protocol (lagr.dbc)
body:
  length_m: 0.90
  width_m: 0.60
  height_m: 0.60
  mass_kg: 90.0
  axis_from_front_m: 0.15   # base_link: the body reaches 0.15 m ahead of the axis, 0.75 m behind
wheels:
  track_m: 0.52             # drive wheel centres
  radius_m: 0.19
limits:
  top_speed_mps: 1.3
  max_accel_mps2: 1.5       # per wheel
  max_yaw_rate_rps: 5.0     # both wheels at top speed, opposite ways: 2 x 1.3 / 0.52
safety_margin_m: 0.15
can:
  protocol: lagr
  dbc: lagr.dbc
  bitrate: 500000
sensors: [wheel_odometry, imu, gps, bumper, motor_currents, estop, rc]
