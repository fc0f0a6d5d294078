"""ControlCore, the deciding part of the runtime loop, on its own: watchdog, limits,
and the hard stop of the ROS 2 node (run_runtime's numbers: test_reproduce_numbers)."""

from __future__ import annotations

import numpy as np
import pytest

from ringnav.runtime.loop import ControlCore
from ringnav.scenarios.build import build_controller, build_reference, reference_start
from ringnav.scenarios.build_robot import build_runtime_config
from ringnav.scenarios.loader import load_scenario


def core(hard_stop: bool) -> ControlCore:
    sc = load_scenario("exp6", ["plant.kind=kinematic"])
    ref = build_reference(sc)
    pose = sc.config.robot.pose
    return ControlCore(
        ref,
        reference_start(sc, ref, pose[:2]),
        build_controller(sc),
        build_runtime_config(sc),
        hard_stop=hard_stop,
    )


@pytest.mark.parametrize("hard_stop", [False, True])
def test_watchdog_and_limits(hard_stop: bool) -> None:
    c = core(hard_stop)
    dt = c.config.dt
    pose = (-0.85, -0.2, np.pi / 2)
    steps = []
    for k in range(50):  # fresh: the law, through the acceleration limits from rest
        steps.append(c.command(k * dt, pose, 0.01))
        c.advance(k * dt)
    assert all(s is not None for s in steps)
    first = steps[0]
    assert first is not None
    assert first.limited  # exp6 asks for more than 2 m/s^2 * 20 ms at once
    assert abs(first.v) == pytest.approx(c.config.limits.linear_x.max_acceleration * dt)
    moving = steps[-1]
    assert moving is not None
    assert moving.v != 0.0
    stale = c.command(50 * dt, pose, 0.6)  # older than cmd_vel_timeout = 0.5 s
    assert stale is not None
    assert stale.stale
    assert not stale.limited
    assert stale.target == (0.0, 0.0)
    assert [e.kind for e in c.events] == ["watchdog_stop"]
    if hard_stop:
        assert (stale.v, stale.omega) == (0.0, 0.0)  # at once
    else:  # brakes through the limits
        assert abs(stale.v) == pytest.approx(
            max(0.0, abs(moving.v) - c.config.limits.linear_x.max_acceleration * dt)
        )
    again = c.command(51 * dt, pose, 0.01)
    assert again is not None
    assert not again.stale
    assert [e.kind for e in c.events] == ["watchdog_stop", "watchdog_resume"]
