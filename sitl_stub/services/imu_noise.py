"""HIGHRES_IMU's sensor noise, as PX4 SITL's simulated x500 has it, seeded per vehicle.

PX4-gazebo-models (5577035, models/x500_base/model.sdf) gives the gz IMU white Gaussian noise
"modelled after IIM42653": gyro 0.0008726646 rad/s (0.05 deg/s) on each axis, accelerometer
0.00637 m/s^2 on x and y (0.65 mg-rms) and 0.00686 on z (0.70 mg-rms), zero mean; its air
pressure sensor 3 Pa. PX4 SITL integrates at IMU_INTEG_RATE 250 Hz (px4-rc.simulator), the gz
IMU's own rate, so each HIGHRES_IMU carries one sample's noise: one draw per message here.
The true state and every other message stay exact.
"""

from __future__ import annotations

import random
from dataclasses import replace

from ..wire.stream_messages import HighresImu

GYRO_SIGMA_RAD_S = 0.0008726646
ACCEL_SIGMA_M_S2 = (0.00637, 0.00637, 0.00686)
PRESSURE_SIGMA_HPA = 0.03  # 3 Pa
HPA_PER_M = 0.12  # near sea level; turns the pressure noise into pressure-altitude noise


class ImuNoise:
    def __init__(self, seed: int, sysid: int) -> None:
        self._rng = random.Random(f"imu:{seed}:{sysid}")

    def apply(self, imu: HighresImu) -> HighresImu:
        g = self._rng.gauss
        (ax, ay, az), (sx, sy, sz) = imu.acc_m_s2, ACCEL_SIGMA_M_S2
        acc = (ax + g(0.0, sx), ay + g(0.0, sy), az + g(0.0, sz))
        wx, wy, wz = imu.gyro_rad_s
        gyro = (wx + g(0.0, GYRO_SIGMA_RAD_S), wy + g(0.0, GYRO_SIGMA_RAD_S), wz + g(0.0, GYRO_SIGMA_RAD_S))
        dp_hpa = g(0.0, PRESSURE_SIGMA_HPA)
        return replace(imu, acc_m_s2=acc, gyro_rad_s=gyro, abs_pressure_hpa=imu.abs_pressure_hpa + dp_hpa,
                       pressure_alt_m=imu.pressure_alt_m - dp_hpa / HPA_PER_M)
