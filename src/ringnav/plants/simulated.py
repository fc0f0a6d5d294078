"""A simulated robot: a :class:`~ringnav.plants.physical.Plant` seen through its sensors.

:class:`SimulatedRobot` implements the :class:`~ringnav.plants.robot.Robot`
interface the runtime drives. It steps the plant in ticks of the fastest
sensor's period; at each sensor instant it samples the true state through the
encoder and IMU models (:mod:`ringnav.sensors`), applies the
:class:`~ringnav.core.faults.Faults` (dropouts, latency, bias drift, blackout) and
queues the samples for delivery. Actuator faults (dead zone, stalled wheel) and
floor faults (slip) act on the setpoints and on the plant.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence

import numpy as np

from ringnav.core.errors import ConfigError
from ringnav.core.faults import Faults, dead_zone
from ringnav.plants.physical import Plant, Truth
from ringnav.plants.robot import DriveGeometry, EncoderSample, ImuSample, SensorBatch
from ringnav.sensors.encoders import EncoderParams, encoder_counts
from ringnav.sensors.imu import AccelParams, GyroParams, NoiseStream, quantize


class SimulatedRobot:
    """A :class:`~ringnav.plants.robot.Robot` backed by a simulated plant.

    Parameters
    ----------
    plant : Plant
        Kinematic or MuJoCo drive train, already :meth:`~Plant.reset` to its start pose.
    encoders, gyro, accel : sensor parameters
    faults : Faults
    rng : numpy.random.Generator
        The only source of randomness (sensor noise, bias, dropouts).
    fault_time_origin : float
        Robot time at which the run starts; fault windows are relative to it.
    """

    def __init__(
        self,
        plant: Plant,
        *,
        encoders: EncoderParams,
        gyro: GyroParams,
        accel: AccelParams,
        faults: Faults,
        rng: np.random.Generator,
        fault_time_origin: float = 0.0,
    ) -> None:
        self.plant = plant
        self.encoders, self.gyro, self.accel, self.faults = encoders, gyro, accel, faults
        h = plant.params.timestep
        self._h = h
        self._enc_every = _period_steps("encoder_rate", encoders.rate, h)
        self._imu_every = _period_steps("gyro_rate", gyro.rate, h)
        self._tick = math.gcd(self._enc_every, self._imu_every)
        self._k = 0
        self._origin = fault_time_origin
        self._noise = NoiseStream(rng)
        self._drop = np.random.default_rng(rng.integers(2**63))
        self.gyro_bias = gyro.bias_sigma * self._noise.next()
        self._cmd = (0.0, 0.0)
        self._friction_on = False
        self._queue: deque[tuple[float, EncoderSample | ImuSample]] = deque()
        self._sample(self._k * h)

    @property
    def geometry(self) -> DriveGeometry:
        """The plant's nominal geometry."""
        return self.plant.params.geometry

    def now(self) -> float:
        """Robot time, s (an integer number of physics steps)."""
        return self._k * self._h

    def truth(self) -> Truth:
        """Ground truth (only a simulated robot has it)."""
        return self.plant.truth()

    def send(self, left: float, right: float) -> None:
        """Wheel-speed setpoints, rad/s; the actuator faults act on them."""
        self._cmd = (left, right)
        self._apply_setpoints()

    def read(self) -> SensorBatch:
        """Samples whose delivery time has come, oldest first."""
        now = self.now() + 1e-12
        enc: list[EncoderSample] = []
        imu: list[ImuSample] = []
        q = self._queue
        while q and q[0][0] <= now:
            sample = q.popleft()[1]
            if isinstance(sample, EncoderSample):
                enc.append(sample)
            else:
                imu.append(sample)
        return SensorBatch(encoders=tuple(enc), imu=tuple(imu))

    def wait_until(self, t: float) -> None:
        """Step the physics to time ``t`` (rounded to whole steps), sampling the sensors."""
        target = round(t / self._h)
        while self._k < target:
            n = self.before_steps(target)
            self.plant.step(n)
            self.after_steps(n)

    def before_steps(self, target: int) -> int:
        """Apply the faults due now and return how many physics steps to take towards
        step ``target`` (up to the next sensor tick)."""
        n = min(self._tick - self._k % self._tick, target - self._k)
        self._update_faults()
        return n

    def after_steps(self, n: int) -> None:
        """Account for ``n`` physics steps taken; sample the sensors at a tick."""
        self._k += n
        if self._k % self._tick == 0:
            self._sample(self._k * self._h)

    # -- internals -------------------------------------------------------
    def _fault_time(self) -> float:
        return self._k * self._h - self._origin

    def _apply_setpoints(self) -> None:
        f = self.faults
        left, right = self._cmd
        if f.dead_zone > 0.0:
            left, right = dead_zone(left, f.dead_zone), dead_zone(right, f.dead_zone)
        stalled = f.stalled(self._fault_time())
        if stalled == "left":
            left = 0.0
        elif stalled == "right":
            right = 0.0
        self.plant.set_wheel_speeds(left, right)

    def _update_faults(self) -> None:
        f = self.faults
        if f.stall_wheel != "none":
            self._apply_setpoints()
        if f.slip_friction != 1.0:
            slip = f.slipping(self._fault_time())
            if slip != self._friction_on:
                self.plant.set_friction_scale(f.slip_friction if slip else 1.0)
                self._friction_on = slip

    def _sample(self, t: float) -> None:
        f = self.faults
        k = self._k
        tf = t - self._origin
        if f.blacked_out(tf):
            return
        deliver = t + f.latency
        truth: Truth | None = None
        if k % self._enc_every == 0 and not (
            f.encoder_dropout > 0.0 and self._drop.random() < f.encoder_dropout
        ):
            truth = self.plant.truth()
            s = EncoderSample(
                t=t,
                left=encoder_counts(truth.wheel_left, self.encoders),
                right=encoder_counts(truth.wheel_right, self.encoders),
            )
            self._queue.append((deliver, s))
        if k % self._imu_every == 0 and not (
            f.gyro_dropout > 0.0 and self._drop.random() < f.gyro_dropout
        ):
            truth = truth or self.plant.truth()
            self._queue.append((deliver, self._imu(t, tf, truth)))

    def _imu(self, t: float, tf: float, truth: Truth) -> ImuSample:
        g = self.gyro
        bias = self.gyro_bias + self.faults.gyro_bias_drift * max(tf, 0.0)
        gz = quantize(truth.omega + bias + g.sigma * self._noise.next(), g.resolution, g.full_scale)
        ax = ay = float("nan")
        a = self.accel
        if a.enabled:
            sa = a.sigma(g.rate)
            ax = quantize(truth.accel_x + sa * self._noise.next(), a.resolution, a.full_scale)
            ay = quantize(truth.accel_y + sa * self._noise.next(), a.resolution, a.full_scale)
        return ImuSample(t=t, gyro_z=gz, accel_x=ax, accel_y=ay)


def _period_steps(field: str, rate: float, h: float) -> int:
    n = 1.0 / (rate * h)
    steps = round(n)
    if steps < 1 or abs(n - steps) > 1e-6 * n:
        raise ConfigError(
            field,
            f"the sample period 1/{rate:g} s must be a whole number of physics steps "
            f"$timestep = {h:g} s",
            mentions=("timestep",),
        )
    return steps


def step_together(robots: Sequence[SimulatedRobot], t: float, step: Callable[[int], None]) -> None:
    """Advance robots that share one physics world to time ``t``, in lockstep.

    ``step(n)`` advances the shared world ``n`` physics steps (e.g.
    :meth:`~ringnav.plants.mujoco_world.MujocoWorld.step`). Each block of steps
    ends at the robots' common sensor tick, where every robot samples its own
    sensors, so each robot sees the world exactly as :meth:`SimulatedRobot.wait_until`
    would show it to a robot alone. The robots must share the physics step and
    sensor rates.
    """
    lead = robots[0]
    if any(r._tick != lead._tick or r._h != lead._h or r._k != lead._k for r in robots):
        raise ConfigError("sensors", "robots stepped together need the same rates and clock")
    target = round(t / lead._h)
    while lead._k < target:
        n = lead.before_steps(target)
        for r in robots[1:]:
            r.before_steps(target)
        step(n)
        for r in robots:
            r.after_steps(n)
