"""Controllers: body-frame errors (22), the robust law (26)-(27), Lyapunov function (31)."""

from ringnav.controllers.base import Controller, InputLimits
from ringnav.controllers.errors import E1, E2, E3, body_frame_errors
from ringnav.controllers.gvf import GuidingVectorFieldController
from ringnav.controllers.kanayama import KanayamaController
from ringnav.controllers.law import SIGN_MODES, SignMode, SlidingModeController
from ringnav.controllers.pure_pursuit import PurePursuitController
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
    "GuidingVectorFieldController",
    "InputLimits",
    "KanayamaController",
    "PurePursuitController",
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
