"""The fixed-rate runtime: estimator in the loop, watchdog, a robot without ground truth."""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest

from ringnav.core.errors import ConfigError
from ringnav.drivers.runner import run
from ringnav.plants.robot import DriveGeometry, EncoderSample, ImuSample, Robot, SensorBatch
from ringnav.runtime.loop import RuntimeConfig, run_runtime
from ringnav.scenarios.build import build_controller, build_reference, reference_start
from ringnav.scenarios.loader import load_scenario
from ringnav.sensors.encoders import EncoderParams


def _kinematic(*sets: str):
    return load_scenario("exp6-matched", ["plant.kind='kinematic'", *sets])


def test_kinematic_replica_reaches_the_ring_with_the_estimate() -> None:
    res = run(_kinematic("sim.t_final=12"))
    m = res.metrics
    assert res.trajectory.ok
    assert m["final_radius_error"] < 0.01
    assert m["est_pos_error_max"] < 0.01
    assert m["watchdog_stops"] == 0
    assert m["circulation"] == "cw"


def test_watchdog_stops_the_robot_when_the_estimate_goes_stale(
    caplog: pytest.LogCaptureFixture,
) -> None:
    sc = _kinematic("sim.t_final=6", "faults.blackout_start=2.0", "faults.blackout_duration=2.0")
    with caplog.at_level(logging.WARNING, logger="ringnav.runtime"):
        tr = run(sc).trajectory
    kinds = [(e.kind, e.t) for e in tr.events]
    assert [k for k, _ in kinds] == ["watchdog_stop", "watchdog_resume"]
    stop_t, resume_t = kinds[0][1], kinds[1][1]
    # Last sample before the blackout at t = 1.99 s; stale once 0.5 s old.
    assert 2.48 <= stop_t <= 2.52
    assert 4.0 <= resume_t <= 4.04
    assert "commanding zero" in caplog.text
    stopped = (tr.t > stop_t + 0.6) & (tr.t < resume_t)
    assert np.all(tr.v[stopped] == 0.0)
    assert np.all(np.abs(tr.signals["v_true"][stopped]) < 1e-9)
    assert np.all(tr.signals["watchdog"][stopped] == 1.0)


def test_small_gaps_do_not_trip_the_watchdog() -> None:
    tr = run(
        _kinematic("sim.t_final=4", "faults.blackout_start=1.0", "faults.blackout_duration=0.3")
    ).trajectory
    assert tr.events == ()


class ScriptedRobot:
    """A stand-in for hardware: no ground truth, replays counts for a straight line."""

    def __init__(self) -> None:
        self._t = 0.0
        self._wheel = [0.0, 0.0]
        self._cmd = (0.0, 0.0)
        self._pending: list[EncoderSample] = []
        self._imu: list[ImuSample] = []
        self.sent: list[tuple[float, float]] = []

    @property
    def geometry(self) -> DriveGeometry:
        return DriveGeometry()

    def now(self) -> float:
        return self._t

    def send(self, left: float, right: float) -> None:
        self._cmd = (left, right)
        self.sent.append((left, right))

    def read(self) -> SensorBatch:
        batch = SensorBatch(encoders=tuple(self._pending), imu=tuple(self._imu))
        self._pending, self._imu = [], []
        return batch

    def wait_until(self, t: float) -> None:
        while self._t < t - 1e-9:
            self._t = round(self._t + 0.01, 9)
            self._wheel[0] += self._cmd[0] * 0.01
            self._wheel[1] += self._cmd[1] * 0.01
            cpr = 1320 / (2 * math.pi)
            self._pending.append(
                EncoderSample(
                    t=self._t, left=int(self._wheel[0] * cpr), right=int(self._wheel[1] * cpr)
                )
            )
            self._imu.append(ImuSample(t=self._t, gyro_z=0.0))


def test_a_robot_without_ground_truth_records_the_estimate() -> None:
    sc = load_scenario("exp6-matched", ["sim.t_final=2"])
    robot = ScriptedRobot()
    assert isinstance(robot, Robot)
    ref = build_reference(sc)
    pose0 = (sc["robot.x0"], sc["robot.y0"], sc["robot.theta0"])
    tr = run_runtime(
        robot,
        ref,
        reference_start(sc, ref, pose0[:2]),
        build_controller(sc),
        pose0,
        EncoderParams(),
        RuntimeConfig(t_final=2.0, dt=0.02, calibration_time=0.1),
    )
    np.testing.assert_array_equal(tr.x, tr.signals["x_hat"])
    assert np.all(np.isnan(tr.signals["est_pos_error"]))
    assert len(robot.sent) == 1 + 101  # calibration zero, then one per period
    assert robot.sent[0] == (0.0, 0.0)
    assert tr.y[-1] > sc["robot.y0"]  # drove forward (north) on its own estimate


def test_runtime_config_is_validated() -> None:
    with pytest.raises(ConfigError, match=r"^t_final: .* periods dt = 0.02"):
        RuntimeConfig(t_final=1.01, dt=0.02)
    with pytest.raises(ConfigError, match=r"^cmd_vel_timeout: "):
        RuntimeConfig(t_final=1.0, dt=0.02, cmd_vel_timeout=0.0)


def test_hold_reference_freezes_the_reference_while_stopped() -> None:
    sets = ("sim.t_final=5", "faults.blackout_start=1.0", "faults.blackout_duration=2.0")
    held = run(_kinematic(*sets, "runtime.hold_reference=true")).trajectory
    free = run(_kinematic(*sets)).trajectory
    stop = next(e.t for e in held.events if e.kind == "watchdog_stop")
    resume = next(e.t for e in held.events if e.kind == "watchdog_resume")
    during = (held.t > stop + 0.05) & (held.t < resume - 0.05)
    assert np.ptp(held.x_r[during]) == 0.0
    assert np.ptp(held.y_r[during]) == 0.0
    assert np.ptp(free.x_r[during]) > 0.1


def test_the_drift_observer_acts_on_the_replica_as_on_the_ideal_plant() -> None:
    """The runtime threads the law's state: the observer changes the run on both plants."""

    def e1_hat(kind: str, gain: float) -> np.ndarray:
        sc = load_scenario(
            "exp6-matched",
            [
                f"plant.kind='{kind}'",
                "sim.t_final=4",
                "controller.sign=implicit",
                f"controller.observer_gain={gain}",
            ],
        )
        signals = run(sc).trajectory.signals
        return np.asarray(signals["e1_hat" if kind != "ideal" else "e1"])

    for kind in ("ideal", "kinematic"):
        off, on = e1_hat(kind, 0.0), e1_hat(kind, 1.0)
        assert np.array_equal(off[:2], on[:2]), kind  # no estimate before the second sample
        assert np.max(np.abs(off - on)) > 1e-5, kind
