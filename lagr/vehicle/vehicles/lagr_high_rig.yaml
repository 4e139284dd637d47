# The LAGR robot of the paper with a wider, higher stereo rig than its own: 480x320 cameras with an 80°
# field of view, 0.30 m apart, 1.5 m above the ground and pitched 15° down. For running the paper's
# missions on a second rig; the eye derives its settings from these cameras (docs/eye.md).
name: lagr_high_rig
description: the LAGR robot with a wide, high stereo rig (480x320, 80°, 0.30 m baseline, 1.5 m up)
body:
  length_m: 0.90
  width_m: 0.60
  height_m: 0.60
  mass_kg: 90.0
  axis_from_front_m: 0.15
wheels:
  track_m: 0.52
  radius_m: 0.19
limits:
  top_speed_mps: 1.3
  max_accel_mps2: 1.5
  max_yaw_rate_rps: 5.0
safety_margin_m: 0.15
can:
  protocol: lagr
  dbc: lagr.dbc
  bitrate: 500000
sensors: [wheel_odometry, imu, gps, bumper, motor_currents, estop, rc]
cameras:
  width: 480
  height: 320
  hfov_deg: 80.0
  baseline_m: 0.30
  mount_x_m: 0.05
  mount_z_m: 1.5
  pitch_deg: 15.0
  pair_yaw_deg: 20.0
