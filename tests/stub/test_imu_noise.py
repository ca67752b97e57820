"""HIGHRES_IMU carries PX4 SITL's x500 IMU noise (PX4-gazebo-models x500_base: gyro 0.05 deg/s,
accelerometer 0.65 / 0.70 mg-rms), seeded: the same seed gives the same samples, another another;
the mean stays the noiseless reading (gravity at rest)."""

from __future__ import annotations

import statistics

import pytest

from sitl_stub.wire.stream_messages import HighresImu
from tests.stub.harness import Harness


def imu_samples(seed: int, wall_s: float = 8.0) -> list[HighresImu]:
    h = Harness(seed=seed)
    h.run(1.0)
    h.sent.clear()
    h.run(wall_s * h.clock.speed_factor)
    return [s.msg for s in h.sent if isinstance(s.msg, HighresImu)]


def test_highres_imu_noise_has_px4_sitls_magnitudes_around_the_true_reading() -> None:
    samples = imu_samples(seed=3)
    assert len(samples) >= 150  # PX4's onboard rate, 50 Hz, one per 25 Hz tick
    ax, ay, az = zip(*(s.acc_m_s2 for s in samples), strict=True)
    gx, *_ = zip(*(s.gyro_rad_s for s in samples), strict=True)
    assert statistics.stdev(ax) == pytest.approx(0.00637, rel=0.25)
    assert statistics.stdev(az) == pytest.approx(0.00686, rel=0.25)
    assert statistics.stdev(gx) == pytest.approx(0.0008726646, rel=0.25)
    assert statistics.mean(az) == pytest.approx(-9.80665, abs=0.002) and abs(statistics.mean(ay)) < 0.002


def test_highres_imu_noise_is_seeded() -> None:
    first = [s.acc_m_s2 for s in imu_samples(seed=3, wall_s=1.0)]
    assert first == [s.acc_m_s2 for s in imu_samples(seed=3, wall_s=1.0)]
    assert first != [s.acc_m_s2 for s in imu_samples(seed=4, wall_s=1.0)]
