"""Pose from wheel odometry, IMU yaw rate and GPS: an extended Kalman filter.

State ``[x, y, yaw, gyro_bias, wheel_yaw_scale, gps_bias_x, gps_bias_y]``
in the ``map`` frame.
Encoder travel and the bias-corrected gyro predict. While the wheels grip,
the gyro reads ``scale · wheel_yaw_rate + bias``: turning one way and the
other (and driving straight) separates the two, so the gyro bias is learnt
although the tyres' slip in turns makes the wheels' yaw rate a few per cent
off. GPS fixes correct position; a GPS receiver's error wanders slowly
(multipath, satellites changing), so the filter carries it as a first-order
Gauss-Markov bias: odometry holds the short term, GPS the long term, and the
crossover is the bias's time constant rather than a guess. A GPS fix is gated (Mahalanobis) so an outlier is dropped
rather than followed, and each fix moves the estimate by a fraction of its
innovation — GPS noise shows as a slow pull, never a jump.

Without a known initial heading the filter waits for the robot to drive
straight for a few metres and aligns its heading with the GPS track.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lagr import robot


def wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


@dataclass
class PoseParams:
    odom_noise_per_m: float = 0.01  # σ of travel error per metre
    slip_noise_per_m: float = 0.5  # ... while the wheels are known to slip
    heading_noise_per_rad: float = 0.01
    gyro_noise: float = 0.003  # rad/s
    bias_walk: float = 2e-5  # rad/s per √s
    wheel_rate_noise: float = 0.02  # rad/s, wheel yaw rate as a bias observation
    gps_sigma: float = 0.3  # m, white part of the GPS error
    gps_bias_sigma: float = 0.5  # m, slowly wandering part ...
    gps_bias_tau_s: float = 60.0  # ... and its time constant
    gps_gate: float = 16.0  # squared Mahalanobis distance (4σ)
    align_distance_m: float = 3.0


class PoseFilter:
    def __init__(self, params: PoseParams | None = None) -> None:
        self.params = params or PoseParams()
        self.x = np.array([0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
        self.P = np.diag([1e6, 1e6, math.pi ** 2, 0.01 ** 2, 0.1 ** 2, 0.0, 0.0])
        self.P[5, 5] = self.P[6, 6] = self.params.gps_bias_sigma ** 2
        self.n = len(self.x)
        self.initialised = False
        self.heading_known = False
        self.gps_used = 0
        self.gps_rejected = 0
        self.v = 0.0
        self.omega = 0.0
        self._align_from: tuple[np.ndarray, np.ndarray, float] | None = None
        self._turned = 0.0

    # --- set-up ----------------------------------------------------------------

    def set_pose(self, x: float, y: float, yaw: float, sigma_xy: float = 0.05, sigma_yaw: float = 0.01) -> None:
        self.x[:3] = (x, y, yaw)
        self.P[:3, :3] = np.diag([sigma_xy ** 2, sigma_xy ** 2, sigma_yaw ** 2])
        self.P[:3, 3:] = 0.0
        self.P[3:, :3] = 0.0
        self.initialised = True
        self.heading_known = True

    @property
    def pose(self) -> tuple[float, float, float]:
        return float(self.x[0]), float(self.x[1]), float(wrap(self.x[2]))

    # --- prediction --------------------------------------------------------------

    def predict(self, distance: float, gyro_rate: float, dt: float, slipping: bool = False) -> None:
        """Advance by ``distance`` of travel and ``gyro_rate`` over ``dt`` seconds.

        While the wheels slip their travel says little: its noise is inflated
        so the GPS fixes carry the position.
        """
        if dt <= 0:
            return
        p = self.params
        x, y, yaw, bias, scale, gbx, gby = self.x
        rate = gyro_rate - bias
        mid = yaw + 0.5 * rate * dt
        decay = math.exp(-dt / p.gps_bias_tau_s)
        self.x = np.array([x + distance * math.cos(mid), y + distance * math.sin(mid), yaw + rate * dt, bias, scale,
                           gbx * decay, gby * decay])
        self._turned += abs(rate * dt)
        F = np.eye(self.n)
        F[5, 5] = F[6, 6] = decay
        F[0, 2] = -distance * math.sin(mid)
        F[1, 2] = distance * math.cos(mid)
        F[2, 3] = -dt
        F[0, 3] = 0.5 * distance * math.sin(mid) * dt
        F[1, 3] = -0.5 * distance * math.cos(mid) * dt
        q_travel = ((p.slip_noise_per_m if slipping else p.odom_noise_per_m) * abs(distance)) ** 2 + 1e-8
        Q = np.diag([
            q_travel, q_travel,
            (p.gyro_noise * dt) ** 2 + (p.heading_noise_per_rad * abs(rate * dt)) ** 2,
            p.bias_walk ** 2 * dt,
            (1e-4) ** 2 * dt,
            p.gps_bias_sigma ** 2 * (1 - decay ** 2),
            p.gps_bias_sigma ** 2 * (1 - decay ** 2),
        ])
        self.P = F @ self.P @ F.T + Q
        self.v = distance / dt
        self.omega = rate

    # --- corrections -------------------------------------------------------------

    def _update(self, z: np.ndarray, h: np.ndarray, H: np.ndarray, R: np.ndarray, gate: float | None) -> bool:
        innovation = z - h
        S = H @ self.P @ H.T + R
        if gate is not None and float(innovation @ np.linalg.solve(S, innovation)) > gate:
            return False
        K = self.P @ H.T @ np.linalg.inv(S)
        self.x = self.x + K @ innovation
        self.P = (np.eye(self.n) - K @ H) @ self.P
        self.P = 0.5 * (self.P + self.P.T)
        return True

    def observe_wheel_yaw_rate(self, gyro_rate: float, wheel_rate: float) -> None:
        """While the wheels grip, the gyro reads scale · wheel yaw rate + bias."""
        H = np.array([[0.0, 0.0, 0.0, 1.0, wheel_rate, 0.0, 0.0]])
        R = np.array([[self.params.wheel_rate_noise ** 2]])
        self._update(np.array([gyro_rate]), np.array([self.x[3] + self.x[4] * wheel_rate]), H, R, gate=None)

    def observe_gps(self, gx: float, gy: float) -> bool:
        """A GPS fix in map coordinates; False if it was gated out."""
        if not self.initialised:
            self.x[:2] = (gx, gy)
            self.P[0, 0] = self.P[1, 1] = self.params.gps_sigma ** 2 + self.params.gps_bias_sigma ** 2
            self.initialised = True
            self._align_from = (np.array([gx, gy]), self.x[:2].copy(), self._turned)
            return True
        if not self.heading_known:
            self._try_align(np.array([gx, gy]))
        H = np.zeros((2, self.n))
        H[0, 0] = H[1, 1] = H[0, 5] = H[1, 6] = 1.0  # the receiver reads position + its bias
        R = np.eye(2) * self.params.gps_sigma ** 2
        gate = self.params.gps_gate if self.heading_known else None
        ok = self._update(np.array([gx, gy]), self.x[:2] + self.x[5:7], H, R, gate=gate)
        if ok:
            self.gps_used += 1
        else:
            self.gps_rejected += 1
        return ok

    def _try_align(self, gps: np.ndarray) -> None:
        start_gps, start_est, turned = self._align_from if self._align_from else (gps, self.x[:2].copy(), 0.0)
        if self._align_from is None or self._turned - turned > 0.15:
            self._align_from = (gps, self.x[:2].copy(), self._turned)  # turning: start over
            return
        d_gps, d_est = gps - start_gps, self.x[:2] - start_est
        if np.linalg.norm(d_gps) < self.params.align_distance_m or np.linalg.norm(d_est) < 0.5:
            return
        correction = math.atan2(d_gps[1], d_gps[0]) - math.atan2(d_est[1], d_est[0])
        self.x[2] = wrap(self.x[2] + correction)
        self.x[:2] = gps
        first_fix = self.params.gps_sigma ** 2 + self.params.gps_bias_sigma ** 2
        self.P[:3, :3] = np.diag([first_fix] * 2 + [0.05 ** 2])
        self.P[:3, 3:] = 0.0
        self.P[3:, :3] = 0.0
        self.heading_known = True

    def covariance_6x6(self) -> np.ndarray:
        """Pose covariance laid out as nav_msgs/Odometry wants (x, y, z, roll, pitch, yaw)."""
        cov = np.zeros((6, 6))
        cov[:2, :2] = self.P[:2, :2]
        cov[0, 5] = cov[5, 0] = self.P[0, 2]
        cov[1, 5] = cov[5, 1] = self.P[1, 2]
        cov[5, 5] = self.P[2, 2]
        cov[2, 2] = cov[3, 3] = cov[4, 4] = 1e-6
        return cov


def wheel_yaw_rate(left_speed: float, right_speed: float) -> float:
    return (right_speed - left_speed) / robot.WHEEL_SEPARATION_M
