"""Chattering detection and the moving mean and envelope drawn for a chattering input."""

from __future__ import annotations

import numpy as np
import pytest

from ringnav.viz.signals import (
    CHATTER_WINDOW,
    MAX_POINTS,
    alternation,
    chatter_window,
    chatters,
    envelope,
    moving_band,
)

T = np.arange(0.0, 20.0 + 5e-4, 1e-3)


def period2(mean: np.ndarray, half: float) -> np.ndarray:
    return mean + half * (-1.0) ** np.arange(mean.size)


def test_a_smooth_signal_does_not_chatter_a_period_2_cycle_does() -> None:
    smooth = np.sin(T) + 0.3 * np.exp(-T)
    assert alternation(smooth) < 0.01
    assert not chatters(smooth)
    cycle = period2(np.full(T.size, 2.0), 2.5)
    assert alternation(cycle) > 0.99
    assert chatters(cycle)
    # rounding noise on a flat signal is not chattering: its increments are below 0.1 % of
    # the range set by the transient
    flat = np.where(T < 1, 5.0 * (1 - T), 0.0) + 1e-9 * (-1.0) ** np.arange(T.size)
    assert not chatters(flat)


def test_window_is_even_at_least_the_time_window_and_follows_the_band() -> None:
    small = period2(np.sin(T), 1e-3)
    n_small = chatter_window(T, small)
    assert n_small % 2 == 0
    assert n_small == round(CHATTER_WINDOW / 1e-3)
    big = period2(np.sin(T), 2.5)  # the band dwarfs the mean's swing: a longer window
    n_big = chatter_window(T, big)
    assert n_big % 2 == 0
    assert n_big > n_small
    assert n_big <= T.size // 20


def test_moving_band_recovers_the_mean_and_keeps_the_extremes() -> None:
    mean = 2.0 + 0.2 * np.sin(0.5 * T)
    y = period2(mean, 2.5)
    band = moving_band(T, y)
    assert band.t.size <= MAX_POINTS + 1
    assert band.window == pytest.approx(band.samples * 1e-3)
    inner = (band.t > 1.0) & (band.t < 19.0)
    truth = 2.0 + 0.2 * np.sin(0.5 * band.t[inner])
    assert np.max(np.abs(band.mean[inner] - truth)) < 0.01
    assert band.lo.min() == pytest.approx(y.min())
    assert band.hi.max() == pytest.approx(y.max())
    # no end effect: the window shrinks at the ends instead of padding
    assert abs(band.mean[0] - 2.0) < 0.05
    assert abs(band.mean[-1] - mean[-1]) < 0.05


def test_envelope_keeps_every_bucket_extreme() -> None:
    y = np.sin(T) + 1e-3 * (-1.0) ** np.arange(T.size)
    _, yy = envelope(T, y)
    assert yy.size <= MAX_POINTS + 2
    assert yy.max() == y.max()
    assert yy.min() == y.min()


def test_a_gap_of_non_finite_samples_stays_local() -> None:
    y = period2(np.full(T.size, 2.0), 2.5)
    y[5000:5100] = np.nan  # a stretch the run could not record
    band = moving_band(T, y)
    far = np.abs(band.t - 5.05) > 0.5
    assert np.all(np.isfinite(band.mean[far]))
    assert np.allclose(band.mean[far & (band.t > 0.5) & (band.t < 19.5)], 2.0, atol=0.02)
