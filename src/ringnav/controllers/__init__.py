"""Controllers: body-frame errors (22), the robust law (26)-(27), Lyapunov function (31)."""

from ringnav.controllers.base import Controller, InputLimits
from ringnav.controllers.errors import E1, E2, E3, body_frame_errors
from ringnav.controllers.law import SIGN_MODES, SignMode, SlidingModeController
from ringnav.controllers.sliding_mode import (
    SlidingModeGains,
    lyapunov,
    lyapunov_rate,
    residual_set_excess,
    sliding_mode_law,
    speed_law,
    turn_rate_law,
)

__all__ = [
    "E1",
    "E2",
    "E3",
    "SIGN_MODES",
    "Controller",
    "InputLimits",
    "SignMode",
    "SlidingModeController",
    "SlidingModeGains",
    "body_frame_errors",
    "lyapunov",
    "lyapunov_rate",
    "residual_set_excess",
    "sliding_mode_law",
    "speed_law",
    "turn_rate_law",
]
