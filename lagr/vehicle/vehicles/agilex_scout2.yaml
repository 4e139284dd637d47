# AgileX Scout 2.0: a four-wheel skid-steer base that turns about its body centre.
# Body from the vendor's data sheet (930 x 699 x 349 mm, 62 kg, 1.5 m/s); track and wheel
# radius from the vendor's description of the base (ugv_sdk, scout_description);
# the yaw-rate limit is the SDK's ScoutV2Limits.max_angular. The data sheet gives no
# acceleration: 1.0 m/s² is a conservative value for a first drive.
name: agilex_scout2
description: AgileX Scout 2.0, CAN protocol V2 (agilex_v2.dbc)
body:
  length_m: 0.930
  width_m: 0.699
  height_m: 0.349
  mass_kg: 62.0
  axis_from_front_m: 0.465  # skid-steer: about the body centre
wheels:
  track_m: 0.583
  radius_m: 0.165
limits:
  top_speed_mps: 1.5
  max_accel_mps2: 1.0
  max_yaw_rate_rps: 0.5235
safety_margin_m: 0.15
can:
  protocol: agilex_v2
  dbc: agilex_v2.dbc
  bitrate: 500000
# What the base reports on its own bus; an IMU or GPS comes from the host's options.
sensors: [wheel_odometry, motor_currents, estop, rc]
