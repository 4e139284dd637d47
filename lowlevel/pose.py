"""Pose from wheel odometry, IMU yaw rate and GPS: an extended Kalman filter.

State ``[x, y, yaw, gyro_bias, gps_bias_x, gps_bias_y]``
in the ``map`` frame.
Encoder travel and the bias-corrected gyro predict. The gyro bias is learnt
only while the robot stands or drives straight and has done so for a few
samples: then the body is not turning and the gyro reads its bias. In a turn,
and above all turning in place, the tyres skid and the wheels' yaw rate is
tens of per cent off, and the body keeps turning for a moment after the
wheels straighten; learning from those (as an earlier wheel-scale model did)
walked the bias to four times its true value and the heading 0.3 rad off in
half a minute. GPS fixes correct position; a GPS receiver's error wanders slowly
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
from collections import deque
from dataclasses import dataclass

import numpy as np

# Odometry's pose covariance (x, y, z, roll, pitch, yaw) from the filter's (x, y, yaw): these
# cells of the filter's P go to those of the 6×6, z, roll and pitch get a small constant.
_POSE_COVARIANCE_CELLS = np.ravel_multi_index(([0, 0, 1, 1, 0, 1, 0, 1, 2], [0, 1, 0, 1, 2, 2, 2, 2, 2]), (6, 6))
_ODOM_COVARIANCE_CELLS = np.ravel_multi_index(([0, 0, 1, 1, 0, 1, 5, 5, 5], [0, 1, 0, 1, 5, 5, 0, 1, 5]), (6, 6))
_ODOM_COVARIANCE_BASE = np.zeros(36)
_ODOM_COVARIANCE_BASE[np.ravel_multi_index(([2, 3, 4], [2, 3, 4]), (6, 6))] = 1e-6  # z, roll, pitch: held flat


def wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


@dataclass
class PoseParams:
    # Odometry errors add up as random walks: their variance grows with the distance (angle)
    # travelled, so σ grows with its square root, whatever the encoders' rate.
    odom_noise_per_sqrt_m: float = 0.01  # σ of travel error after 1 m
    slip_noise_per_sqrt_m: float = 0.5  # ... while the wheels are known to slip
    heading_noise_per_sqrt_rad: float = 0.01
    gyro_noise: float = 0.003  # rad/s
    bias_walk: float = 2e-5  # rad/s per √s
    wheel_rate_noise: float = 0.02  # rad/s, wheel yaw rate as a bias observation
    # m, the white part of the GPS error, taken at 1 m though receivers say 0.3: a map drawn with
    # the pose wants it smooth, and fixes weighed as they come pulled it 0.3-0.5 m within seconds
    gps_sigma: float = 1.0
    gps_bias_sigma: float = 0.5  # m, slowly wandering part ...
    gps_bias_tau_s: float = 60.0  # ... and its time constant
    gps_gate: float = 16.0  # squared Mahalanobis distance (4σ)
    align_distance_m: float = 3.0
    calm_wheel_rate: float = 0.01  # rad/s: wheels this close to straight ...
    calm_gyro_rate: float = 0.015  # ... and a gyro this close to its bias ...
    calm_samples: int = 5  # ... for this many samples in a row: the body is not turning
    # A skid-steered body turns by only part of what its wheels' difference says: the heading
    # change over an unwatched stretch (a restart), from the wheels alone, is this uncertain.
    unseen_turn_sigma: float = 0.5  # fraction of the wheels' turn
    # The receiver's bias as estimated at each fix is kept this long, so that what an unseen slip
    # taught the filter can be taken back once slip is found (longer than the slip windows).
    bias_memory_s: float = 8.0


class PoseFilter:
    def __init__(self, params: PoseParams | None = None) -> None:
        self.params = params or PoseParams()
        self.x = np.zeros(6)
        self.P = np.diag([1e6, 1e6, math.pi ** 2, 0.01 ** 2, 0.0, 0.0])
        self.P[4, 4] = self.P[5, 5] = self.params.gps_bias_sigma ** 2
        self.n = len(self.x)
        self.initialised = False
        self.heading_known = False
        self.gps_used = 0
        self.gps_rejected = 0
        self.v = 0.0
        self.omega = 0.0
        self._align_from: tuple[np.ndarray, np.ndarray, float] | None = None
        self._turned = 0.0
        self._calm = 0
        self._bias_memory: deque[tuple[float, np.ndarray, np.ndarray]] = deque()  # (t, bias, its covariance)
        self._F = np.eye(self.n)  # predict's Jacobian and noise, refilled at each step
        self._Q = np.zeros((self.n, self.n))

    # --- set-up ----------------------------------------------------------------

    def set_pose(self, x: float, y: float, yaw: float, sigma_xy: float = 0.05, sigma_yaw: float = 0.01) -> None:
        self.x[:3] = (x, y, yaw)
        self.P[:3, :3] = np.diag([sigma_xy ** 2, sigma_xy ** 2, sigma_yaw ** 2])
        self.P[:3, 3:] = 0.0
        self.P[3:, :3] = 0.0
        self.initialised = True
        self.heading_known = True

    def snapshot(self) -> dict:
        """The whole filter (state, covariance, heading alignment) as plain lists, for a state file."""
        return {"x": self.x.tolist(), "P": self.P.tolist(), "heading_known": self.heading_known}

    def restore(self, snapshot: dict, moved_m: float = 0.0, turned_rad: float = 0.0) -> None:
        """Carry on from :meth:`snapshot`; ``moved_m`` and ``turned_rad`` are how far the robot
        may have gone and turned unseen since, when nothing can tell (they widen the pose's
        uncertainty so GPS pulls it back). ValueError if unusable."""
        x = np.asarray(snapshot["x"], dtype=float)
        P = np.asarray(snapshot["P"], dtype=float)
        if x.shape != (self.n,) or P.shape != (self.n, self.n) or not (np.isfinite(x).all() and np.isfinite(P).all()):
            raise ValueError("filter snapshot has the wrong shape or non-finite values")
        if not np.allclose(P, P.T, atol=1e-9) or (np.diag(P) < 0).any():
            raise ValueError("filter snapshot's covariance is not a covariance")
        self.x, self.P = x.copy(), P.copy()
        self.widen(moved_m, turned_rad)
        self.initialised = True
        self.heading_known = bool(snapshot.get("heading_known", True))

    def widen(self, moved_m: float, turned_rad: float) -> None:
        """The robot may have moved and turned this much unseen: widen the pose's uncertainty."""
        self.P[0, 0] += moved_m ** 2
        self.P[1, 1] += moved_m ** 2
        self.P[2, 2] += turned_rad ** 2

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
        x, y, yaw, bias, gbx, gby = self.x.tolist()  # Python floats: numpy scalars are slow to compute with
        rate = gyro_rate - bias
        mid = yaw + 0.5 * rate * dt
        cos_mid, sin_mid = math.cos(mid), math.sin(mid)
        decay = math.exp(-dt / p.gps_bias_tau_s)
        self.x = np.array([x + distance * cos_mid, y + distance * sin_mid, yaw + rate * dt, bias,
                           gbx * decay, gby * decay])
        self._turned += abs(rate * dt)
        # F and Q are kept and refilled: at 50 Hz, making them afresh cost more than the product
        F, Q = self._F, self._Q
        F[4, 4] = F[5, 5] = decay
        F[0, 2] = -distance * sin_mid
        F[1, 2] = distance * cos_mid
        F[2, 3] = -dt
        F[0, 3] = 0.5 * distance * sin_mid * dt
        F[1, 3] = -0.5 * distance * cos_mid * dt
        q_travel = (p.slip_noise_per_sqrt_m if slipping else p.odom_noise_per_sqrt_m) ** 2 * abs(distance) + 1e-8
        Q[0, 0] = Q[1, 1] = q_travel
        Q[2, 2] = (p.gyro_noise * dt) ** 2 + p.heading_noise_per_sqrt_rad ** 2 * abs(rate * dt)
        Q[3, 3] = p.bias_walk ** 2 * dt
        Q[4, 4] = Q[5, 5] = p.gps_bias_sigma ** 2 * (1 - decay ** 2)
        self.P = F @ self.P @ F.T + Q
        self.v = distance / dt
        self.omega = rate

    def dead_reckon_unseen(self, distance: float, wheel_turn: float) -> None:
        """Carry the pose over a stretch nobody watched (the host was down): ``distance`` of
        travel and ``wheel_turn``, the heading change the wheels' difference says, from the
        encoders' counts before and after. The gyro was not heard, so the turn is as uncertain
        as a skid-steered body's wheels make it."""
        p = self.params
        x, y, yaw = self.x[:3]
        mid = yaw + 0.5 * wheel_turn
        self.x[:3] = (x + distance * math.cos(mid), y + distance * math.sin(mid), yaw + wheel_turn)
        F = np.eye(self.n)
        F[0, 2] = -distance * math.sin(mid)
        F[1, 2] = distance * math.cos(mid)
        q_travel = p.slip_noise_per_sqrt_m ** 2 * abs(distance) + 1e-6  # it may have slipped, unseen
        q_turn = (p.unseen_turn_sigma * wheel_turn) ** 2 + (p.gyro_noise * 10) ** 2
        self.P = F @ self.P @ F.T + np.diag([q_travel, q_travel, q_turn, 0.0, 0.0, 0.0])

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

    def observe_wheel_yaw_rate(self, gyro_rate: float, wheel_rate: float) -> bool:
        """A gyro sample with the wheels' yaw rate: when the robot has stood or driven straight for
        a few samples, the gyro reads its bias (see the module docstring). False when not used."""
        p = self.params
        calm = abs(wheel_rate) <= p.calm_wheel_rate and abs(gyro_rate - self.x[3]) <= p.calm_gyro_rate
        self._calm = self._calm + 1 if calm else 0
        if self._calm < p.calm_samples:
            return False
        # _update with H picking the bias alone, in scalars: S = P33 + R, K = P[:, 3] / S. On a
        # robot standing or driving straight this runs at every encoder frame, where the general
        # form's matrix inverse took longer than the rest of the frame's work.
        column = self.P[:, 3].copy()
        gain = column / (column[3] + p.wheel_rate_noise ** 2)
        self.x = self.x + gain * (gyro_rate - wheel_rate - self.x[3])
        self.P = self.P - np.outer(gain, column)
        self.P = 0.5 * (self.P + self.P.T)
        return True

    def observe_gps(self, gx: float, gy: float, stamp: float | None = None) -> bool:
        """A GPS fix in map coordinates; False if it was gated out. With ``stamp`` the receiver's
        bias as it stood before the fix is remembered for :meth:`forget_bias_since`."""
        if stamp is not None:
            self._remember_bias(stamp)
        if not self.initialised:
            self.x[:2] = (gx, gy)
            self.P[0, 0] = self.P[1, 1] = self.params.gps_sigma ** 2 + self.params.gps_bias_sigma ** 2
            self.initialised = True
            self._align_from = (np.array([gx, gy]), self.x[:2].copy(), self._turned)
            return True
        if not self.heading_known:
            self._try_align(np.array([gx, gy]))
        H = np.zeros((2, self.n))
        H[0, 0] = H[1, 1] = H[0, 4] = H[1, 5] = 1.0  # the receiver reads position + its bias
        R = np.eye(2) * self.params.gps_sigma ** 2
        gate = self.params.gps_gate if self.heading_known else None
        ok = self._update(np.array([gx, gy]), self.x[:2] + self.x[4:6], H, R, gate=gate)
        if ok:
            self.gps_used += 1
        else:
            self.gps_rejected += 1
        return ok

    def _remember_bias(self, stamp: float) -> None:
        memory = self._bias_memory
        memory.append((stamp, self.x[4:6].copy(), self.P[4:6, 4:6].copy()))
        while stamp - memory[0][0] > self.params.bias_memory_s:
            memory.popleft()

    def forget_bias_since(self, since: float, now: float) -> bool:
        """Take the receiver's bias back to its estimate at ``since`` (decayed to ``now``).

        Slip is found only after a window of it; until then the wheels' over-travel put the
        position ahead of the fixes, and the filter took the difference for the receiver's bias
        (in ``mud_field`` 0.8 m of it, which then held the pose a metre off for the rest of the
        run). The bias from before the window is the receiver's; what came after is the mud's.
        Its correlation with the position is dropped, so the next fixes, with the position
        widened, move the position. False when nothing is remembered from before ``since``.
        """
        before = [entry for entry in self._bias_memory if entry[0] <= since]
        if not before:
            return False
        then, bias, cov = before[-1]
        p = self.params
        decay = math.exp(-max(0.0, now - then) / p.gps_bias_tau_s)
        self.x[4:6] = bias * decay
        self.P[4:6, :] = 0.0
        self.P[:, 4:6] = 0.0
        self.P[4:6, 4:6] = cov * decay ** 2 + np.eye(2) * p.gps_bias_sigma ** 2 * (1 - decay ** 2)
        return True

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

    def odometry_covariance(self) -> np.ndarray:
        """The pose covariance as ``nav_msgs/Odometry`` wants it: a 6×6 (x, y, z, roll, pitch, yaw)
        flattened, taken in one indexing (the pose goes out at 50 Hz: 1.3 against 4.1 µs filled
        cell by cell)."""
        cov = _ODOM_COVARIANCE_BASE.copy()
        cov[_ODOM_COVARIANCE_CELLS] = self.P.ravel()[_POSE_COVARIANCE_CELLS]
        return cov
