"""The fixed-rate control loop that runs on the robot's computer (the paper's Jetson)."""

from ringnav.runtime.limits import AxisLimits, DiffDriveLimits, body_velocity, wheel_speeds
from ringnav.runtime.loop import RUNTIME_SIGNALS, RuntimeConfig, calibrate_gyro, run_runtime

__all__ = [
    "RUNTIME_SIGNALS",
    "AxisLimits",
    "DiffDriveLimits",
    "RuntimeConfig",
    "body_velocity",
    "calibrate_gyro",
    "run_runtime",
    "wheel_speeds",
]
