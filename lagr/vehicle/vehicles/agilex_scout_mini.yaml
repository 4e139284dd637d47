# AgileX Scout Mini: a small four-wheel skid-steer base that turns about its body centre.
# Body from the vendor's data sheet (612 x 580 x 245 mm, 20 kg, 2.7 m/s); track and wheel
# radius from the vendor's description of the base; the yaw-rate limit is the SDK's
# ScoutMiniLimits.max_angular. The data sheet gives no acceleration: 1.5 m/s² is a
# conservative value for a first drive.
name: agilex_scout_mini
description: AgileX Scout Mini, CAN protocol V2 (agilex_v2.dbc)
body:
  length_m: 0.612
  width_m: 0.580
  height_m: 0.245
  mass_kg: 20.0
  axis_from_front_m: 0.306  # skid-steer: about the body centre
wheels:
  track_m: 0.450
  radius_m: 0.0875
limits:
  top_speed_mps: 2.7
  max_accel_mps2: 1.5
  max_yaw_rate_rps: 2.5235
safety_margin_m: 0.15
can:
  protocol: agilex_v2
  dbc: agilex_v2.dbc
  bitrate: 500000
sensors: [wheel_odometry, motor_currents, estop, rc]
