"""Sensor models of the paper's robot: wheel encoders and an MPU-6050-like IMU."""

from ringnav.sensors.encoders import EncoderParams, encoder_counts
from ringnav.sensors.imu import AccelParams, GyroParams, NoiseStream, quantize

__all__ = [
    "AccelParams",
    "EncoderParams",
    "GyroParams",
    "NoiseStream",
    "encoder_counts",
    "quantize",
]
