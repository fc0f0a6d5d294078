"""State estimation from the robot's sensors: wheel odometry fused with the gyro."""

from ringnav.estimation.odometry import (
    OdometryEstimate,
    OdometryParams,
    apply_batch,
    init_estimate,
    update_encoders,
    update_gyro,
)

__all__ = [
    "OdometryEstimate",
    "OdometryParams",
    "apply_batch",
    "init_estimate",
    "update_encoders",
    "update_gyro",
]
