"""The vehicle's own sensors as a real one would report them: an IMU with
bias and noise, a GPS at 5 Hz whose error wanders slowly (Gauss-Markov) on
top of white noise, and wheel encoders that count wheel rotation — slip
included, as real encoders do."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lagr.vehicle import can_db, geo
from sim_bridge.vehicle import Vehicle
from sim_bridge.world import World


@dataclass
class SensorParams:
    gyro_bias_sigma: float = 0.003  # rad/s, drawn once per run
    gyro_noise: float = 0.002  # rad/s per sample
    accel_noise: float = 0.05  # m/s²
    tilt_noise: float = 0.002  # rad
    gps_bias_sigma: float = 0.4  # m, slowly wandering part
    gps_bias_tau_s: float = 60.0
    gps_white_sigma: float = 0.25  # m
    gps_sats: int = 9
    gps_hdop: float = 1.1
    altitude_m: float = 290.0


class Sensors:
    def __init__(self, world: World, vehicle: Vehicle, rng: np.random.Generator,
                 params: SensorParams | None = None) -> None:
        self.world = world
        self.vehicle = vehicle
        self.rng = rng
        self.params = params or SensorParams()
        self.gyro_bias = float(rng.normal(0.0, self.params.gyro_bias_sigma))
        self.gps_bias = rng.normal(0.0, self.params.gps_bias_sigma, 2)
        self._gps_time: float | None = None

    def imu(self) -> dict[str, dict[str, float]]:
        p, rng, v = self.params, self.rng, self.vehicle
        ax, ay = v.accel_body
        return {
            "IMU_RATES": {
                "RollRate": rng.normal(0, p.gyro_noise),
                "PitchRate": rng.normal(0, p.gyro_noise),
                "YawRate": v.yaw_rate + self.gyro_bias + rng.normal(0, p.gyro_noise),
            },
            "IMU_ACCEL": {
                "AccelX": ax + rng.normal(0, p.accel_noise),
                "AccelY": ay + rng.normal(0, p.accel_noise),
                "AccelZ": 9.81 + rng.normal(0, p.accel_noise),
            },
            "IMU_ATTITUDE": {"Roll": rng.normal(0, p.tilt_noise), "Pitch": rng.normal(0, p.tilt_noise)},
        }

    def gps(self, now: float) -> dict[str, dict[str, float]]:
        p = self.params
        if self._gps_time is not None:
            dt = max(0.0, now - self._gps_time)
            decay = math.exp(-dt / p.gps_bias_tau_s)
            self.gps_bias = self.gps_bias * decay + self.rng.normal(0, p.gps_bias_sigma * math.sqrt(1 - decay ** 2), 2)
        self._gps_time = now
        x, y, _ = self.vehicle.pose
        ex, ey = self.gps_bias + self.rng.normal(0, p.gps_white_sigma, 2)
        lat, lon = geo.enu_to_latlon(x + ex, y + ey, *self.world.gps_origin)
        return {
            "GPS_POSITION": {"Latitude": lat, "Longitude": lon},
            "GPS_STATUS": {"FixType": 1, "NumSats": p.gps_sats, "Hdop": p.gps_hdop, "Altitude": p.altitude_m},
        }

    def wheels(self) -> dict[str, dict[str, float]]:
        v = self.vehicle
        ticks = can_db.ENCODER_TICKS_PER_M
        return {
            "WHEEL_SPEEDS": {"LeftSpeed": v.left.speed, "RightSpeed": v.right.speed},
            "ENCODERS": {"LeftTicks": int(round(v.left.distance * ticks)),
                         "RightTicks": int(round(v.right.distance * ticks))},
            "MOTOR_CURRENTS": {"LeftCurrent": v.left.current(v.params), "RightCurrent": v.right.current(v.params)},
        }
