"""Run a benchmark closed loop on the robot replica (``--plant mujoco``).

Each start runs on its own simulated robot through the runtime loop of
:mod:`ringnav.runtime` (wheel encoders, gyro, odometry + gyro estimate, the
controller at the control period, diff_drive-style limits), with the same
reference generator and controller the kinematic benchmark uses. The robot is
the Section 6 replica (plant defaults of the ``[plant]`` scenario section)
with its motor speed limit raised to the benchmark's wheel-speed limit; the
velocity limits are the benchmark's, the acceleration limits generous (the
kinematic plant has none).
"""

from __future__ import annotations

import numpy as np

from ringnav.core.errors import ConfigError
from ringnav.core.progress import Progress
from ringnav.runtime.limits import AxisLimits, DiffDriveLimits
from ringnav.runtime.loop import RuntimeConfig, run_runtime
from ringnav.scenarios.build_robot import build_robot, build_sensors
from ringnav.scenarios.loader import load_scenario
from ringnav.sim.loop import ClosedLoop, SimConfig
from ringnav.sim.trajectory import SIGNALS, STATUS_OK, Trajectory

#: Acceleration limits of the replica runs, m/s^2 and rad/s^2.
MAX_LINEAR_ACCELERATION = 20.0
MAX_ANGULAR_ACCELERATION = 60.0


def simulate_on_replica(
    loop: ClosedLoop,
    config: SimConfig,
    *,
    plant: str = "mujoco",
    progress: Progress | None = None,
) -> Trajectory:
    """Simulate every start of ``loop`` on the robot replica; a batch :class:`Trajectory`.

    ``progress(done, total)`` is called after each start.
    """
    if loop.limits is None or loop.limits.max_wheel_speed is None:
        raise ConfigError("benchmark.limits", "the replica needs a wheel-speed limit")
    lim = loop.limits
    base = load_scenario(
        "exp6",
        [
            f"plant.kind={plant}",
            f"plant.max_wheel_speed={lim.max_wheel_speed}",
            f"plant.wheel_separation={lim.wheel_separation}",
            f"plant.wheel_radius={lim.wheel_radius}",
            f"sim.t_final={config.t_final}",
            f"sim.dt={config.dt}",
        ],
    )
    runtime = RuntimeConfig(
        t_final=config.t_final,
        dt=config.dt,
        limits=DiffDriveLimits(
            linear_x=AxisLimits(
                max_velocity=lim.max_v,
                max_acceleration=MAX_LINEAR_ACCELERATION,
                name="runtime.linear_x",
            ),
            angular_z=AxisLimits(
                max_velocity=lim.max_omega,
                max_acceleration=MAX_ANGULAR_ACCELERATION,
                name="runtime.angular_z",
            ),
        ),
        calibration_time=base.config.estimator.calibration_time,
        reference_step=min(base.config.runtime.reference_step, config.dt),
    )
    q0 = np.atleast_2d(loop.q0)
    s0 = np.atleast_2d(loop.s0)
    members: list[Trajectory] = []
    for i, (q, s) in enumerate(zip(q0, s0, strict=True)):
        sc = base.with_overrides({"robot.x0": q[0], "robot.y0": q[1], "robot.theta0": q[2]})
        enc, _, _ = build_sensors(sc)
        members.append(
            run_runtime(
                build_robot(sc),
                loop.reference,
                s,
                loop.controller,
                (float(q[0]), float(q[1]), float(q[2])),
                enc,
                runtime,
            )
        )
        if progress is not None:
            progress(i + 1, len(q0))
    signals = {name: np.stack([m.signals[name] for m in members]) for name in SIGNALS[1:]}
    signals["t"] = members[0].signals["t"]
    status = np.array([str(m.status) for m in members])
    bad = int(np.sum(status != STATUS_OK))
    return Trajectory(
        signals=signals, status=status, message=f"{bad} of {len(members)} runs diverged"
    )
