"""Wheel odometry fused with the gyro's yaw rate: the pose estimate the runtime feeds back.

How the two are fused (the usual encoder + MPU-6050 scheme of small robots):

* **Heading from the gyro.** Each gyro sample ``g_k`` at ``t_k`` advances the
  heading by the trapezoid ``0.5 (g_k + g_{k-1} - 2 b) (t_k - t_{k-1})``, where
  ``b`` is the bias measured at rest before the run.
* **Distance from the encoders.** Each encoder sample gives the wheel arcs
  ``dL = r dnL 2 pi / cpr``, ``dR = r dnR 2 pi / cpr`` since the previous one;
  the robot advances along the arc of length ``ds = (dL + dR) / 2`` whose
  heading turns from the previous to the current encoder sample's heading: a
  chord ``ds sin(h)/h`` (``2 h`` the turn) along their mean.
* **Fallback.** If no gyro sample arrived since the previous encoder sample
  (gyro dropout), the heading advances at the encoders' yaw rate
  ``(dR - dL) / (b_w dt)`` from the last gyro sample to this encoder sample
  instead, so the estimate degrades to pure wheel odometry; the gyro's next
  trapezoid then starts at that encoder sample (from the encoders' mean yaw
  rate), so no interval is counted twice or lost. A gyro that comes back after
  a gap longer than ``max_gyro_gap`` (a sensor blackout) is treated the same
  way: the encoders bridge the gap, the gyro takes over after it.

The estimate's freshness is the time of the last encoder sample used: the
runtime's watchdog compares it with ``cmd_vel_timeout``.

The state travels: every function returns a new :class:`OdometryEstimate`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ringnav.plants.robot import DriveGeometry, EncoderSample, ImuSample, SensorBatch
from ringnav.sensors.encoders import EncoderParams


@dataclass(frozen=True, slots=True, kw_only=True)
class OdometryParams:
    """What the estimator knows about the robot: nominal geometry, encoder resolution,
    the gyro bias measured at rest (rad/s), and the longest gap between gyro
    samples (s) it bridges with a trapezoid; longer gaps are bridged by the
    encoders' yaw instead."""

    geometry: DriveGeometry
    encoders: EncoderParams
    gyro_bias: float = 0.0
    max_gyro_gap: float = 0.05


@dataclass(frozen=True, slots=True)
class OdometryEstimate:
    """Pose estimate ``(x, y, theta)`` (m, m, rad; theta continuous) and bookkeeping.

    ``t_pose`` is the time of the last encoder sample used (the estimate's age is
    measured from it); ``theta_enc`` the heading at that sample; ``gyro_seen`` whether
    a gyro sample arrived since; ``t_gyro`` the time up to which the heading is
    integrated; ``gyro_gap`` that the gyro came back after a gap longer than
    ``max_gyro_gap``, which the next encoder sample bridges.
    """

    x: float
    y: float
    theta: float
    t_pose: float
    counts_left: int
    counts_right: int
    theta_enc: float
    t_gyro: float = math.nan
    last_gyro: float = math.nan
    gyro_seen: bool = False
    gyro_gap: bool = False


def init_estimate(
    x: float, y: float, theta: float, t: float, counts_left: int, counts_right: int
) -> OdometryEstimate:
    """The estimate at the start pose (known, as in the paper's experiment)."""
    return OdometryEstimate(
        x=x,
        y=y,
        theta=theta,
        t_pose=t,
        counts_left=counts_left,
        counts_right=counts_right,
        theta_enc=theta,
    )


def update_gyro(est: OdometryEstimate, s: ImuSample, p: OdometryParams) -> OdometryEstimate:
    """Integrate one gyro sample into the heading (trapezoid rule)."""
    rate = s.gyro_z - p.gyro_bias
    if est.gyro_gap or (not math.isnan(est.t_gyro) and s.t - est.t_gyro > p.max_gyro_gap):
        # Back after a long gap: a trapezoid across it would guess; leave the gap
        # (and this sample) to the encoders' yaw at the next encoder sample.
        return OdometryEstimate(
            est.x,
            est.y,
            est.theta,
            est.t_pose,
            est.counts_left,
            est.counts_right,
            est.theta_enc,
            est.t_gyro,
            rate,
            False,
            True,
        )
    if math.isnan(est.t_gyro):
        # First gyro sample: cover the time since the start with its rate.
        theta = est.theta + rate * (s.t - est.t_pose)
    else:
        theta = est.theta + 0.5 * (rate + est.last_gyro) * (s.t - est.t_gyro)
    return OdometryEstimate(
        est.x,
        est.y,
        theta,
        est.t_pose,
        est.counts_left,
        est.counts_right,
        est.theta_enc,
        s.t,
        rate,
        True,
        False,
    )


def update_encoders(est: OdometryEstimate, s: EncoderSample, p: OdometryParams) -> OdometryEstimate:
    """Advance the position by one encoder sample (heading from the gyro, or the
    encoders' own yaw when the gyro has been silent)."""
    k = p.geometry.wheel_radius * p.encoders.radians_per_count
    dl = k * (s.left - est.counts_left)
    dr = k * (s.right - est.counts_right)
    ds = 0.5 * (dl + dr)
    theta = est.theta
    t_gyro, last_gyro = est.t_gyro, est.last_gyro
    if not est.gyro_seen:
        # Gyro gap: the heading was integrated up to the last gyro sample (or the
        # last encoder sample); the encoders' mean yaw rate over this interval
        # covers the rest, and the gyro's next trapezoid starts here from it.
        span = s.t - est.t_pose
        rate = (dr - dl) / p.geometry.wheel_separation / span if span > 0 else 0.0
        since = est.t_pose if math.isnan(est.t_gyro) else est.t_gyro
        theta = est.theta + rate * (s.t - since)
        t_gyro, last_gyro = s.t, rate
    mid = 0.5 * (est.theta_enc + theta)
    # Chord of a constant-curvature arc of length ds turning by half_turn * 2.
    half_turn = 0.5 * (theta - est.theta_enc)
    chord = ds * (math.sin(half_turn) / half_turn if abs(half_turn) > 1e-9 else 1.0)
    return OdometryEstimate(
        est.x + chord * math.cos(mid),
        est.y + chord * math.sin(mid),
        theta,
        s.t,
        s.left,
        s.right,
        theta,
        t_gyro,
        last_gyro,
        False,
        False,
    )


def apply_batch(est: OdometryEstimate, batch: SensorBatch, p: OdometryParams) -> OdometryEstimate:
    """Apply every sample of a batch in time order (gyro first at equal times)."""
    events: list[tuple[float, int, EncoderSample | ImuSample]] = [
        (s.t, 0, s) for s in batch.imu
    ] + [(s.t, 1, s) for s in batch.encoders]
    events.sort(key=lambda e: (e[0], e[1]))
    for _, kind, s in events:
        if kind == 0:
            assert isinstance(s, ImuSample)
            est = update_gyro(est, s, p)
        else:
            assert isinstance(s, EncoderSample)
            est = update_encoders(est, s, p)
    return est
