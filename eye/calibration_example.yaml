# Stereo calibration of one LAGR eye's camera pair, as eye --source video reads it.
# These numbers describe the simulator's left pair (320x240, 66 deg field of view,
# 0.12 m baseline, 1 m up, pitched 12 deg down, yawed 20 deg left), so the file is
# a worked example; for real cameras put here what OpenCV's stereoCalibrate and
# stereoRectify give (K, D, R, P per camera) and the measured mount.
image_size: [320, 240]
left:
  K: [246.3784, 0, 159.5, 0, 246.3784, 119.5, 0, 0, 1]
  D: [0, 0, 0, 0, 0]
  R: [1, 0, 0, 0, 1, 0, 0, 0, 1]
  P: [246.3784, 0, 159.5, 0, 0, 246.3784, 119.5, 0, 0, 0, 1, 0]
right:
  K: [246.3784, 0, 159.5, 0, 246.3784, 119.5, 0, 0, 1]
  D: [0, 0, 0, 0, 0]
  R: [1, 0, 0, 0, 1, 0, 0, 0, 1]
  P: [246.3784, 0, 159.5, -29.5654, 0, 246.3784, 119.5, 0, 0, 0, 1, 0]   # P[3] = -fx * baseline
left_in_base:            # the rectified left camera's optical frame (x right, y down, z forward) in base_link
  xyz: [0.0295, 0.0564, 1.0000]
  rpy: [-1.780236, -0.000000, -1.221730]   # roll, pitch, yaw in radians (fixed axes x, y, z)
