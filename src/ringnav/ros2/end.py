"""What the controller node and the simulated robot share: their options and their start.

Both ends of the robot interface (:mod:`ringnav.ros2.node`, :mod:`ringnav.ros2.robot`)
take a scenario, a session, their options, a clock and a report callback, build
the scenario's runtime settings and the message encoder, and count the inputs
they drop; each then opens its own publishers and subscriptions (``_open``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, TypeVar

from ringnav.core.errors import require_fields
from ringnav.ros2.clock import SYSTEM_CLOCK, Clock
from ringnav.ros2.contract import DEFAULT_QOS, Qos, check_names
from ringnav.ros2.inputs import InputCounts
from ringnav.ros2.transport import Session
from ringnav.scenarios.build_robot import build_runtime_config
from ringnav.scenarios.loader import Scenario


@dataclass(frozen=True, slots=True, kw_only=True)
class EndOptions:
    """What both ends of the robot interface set (the node and the simulated robot).

    The command and odometry topics, whether commands are TwistStamped, the
    frames (REP-105), the QoS, and how long to run, s (> 0; ``None``: until
    stopped). Every ``*_topic`` and ``*_frame`` field, a subclass's too, is
    checked by :func:`~ringnav.ros2.contract.check_names`.
    """

    cmd_vel_topic: str = "/cmd_vel"
    cmd_vel_stamped: bool = True
    odom_topic: str = "/odom"
    odom_frame: str = "odom"
    base_frame: str = "base_link"
    qos: Qos = DEFAULT_QOS
    duration: float | None = None

    def __post_init__(self) -> None:
        check_names(self)
        require_fields(self, positive=("duration",), optional=("duration",))

    @property
    def cmd_vel_type(self) -> str:
        """The message type on ``cmd_vel_topic``: TwistStamped, or Twist."""
        if self.cmd_vel_stamped:
            return "geometry_msgs/msg/TwistStamped"
        return "geometry_msgs/msg/Twist"


OptionsT = TypeVar("OptionsT", bound=EndOptions)


class RosEnd(Generic[OptionsT]):
    """One end on a ROS 2 session: ``sc``, ``session``, ``opts``, ``clock``, the runtime
    settings ``config`` (:func:`~ringnav.scenarios.build_robot.build_runtime_config`),
    the message encoder ``msgs`` and the dropped-input counts ``inputs``.

    ``report`` gets one line for each input dropped (default: none).
    """

    def __init__(
        self,
        sc: Scenario,
        session: Session,
        options: OptionsT,
        *,
        clock: Clock = SYSTEM_CLOCK,
        report: Callable[[str], None] | None = None,
    ) -> None:
        from ringnav.io.messages import Messages
        from ringnav.io.options import BagOptions

        self._check(sc)
        self.sc, self.session, self.opts, self.clock = sc, session, options, clock
        self.config = build_runtime_config(sc)
        self.msgs = Messages(
            BagOptions(odom_frame=options.odom_frame, base_frame=options.base_frame),
            session.store_id,
        )
        self.inputs = InputCounts(report or (lambda line: None))
        self._open(options)

    def _check(self, sc: Scenario) -> None:
        """Refuse a scenario this end cannot serve, before anything is built."""

    def _open(self, options: OptionsT) -> None:
        """Open this end's publishers and subscriptions."""
        raise NotImplementedError
