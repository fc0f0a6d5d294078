"""Entry from seeded starts within 4 rho into a circulating fleet: no collision, bounded cost."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ringnav.core.errors import ConfigError
from ringnav.drivers.fleet_entry import ENTRY_RADIUS, entry_check, entry_starts, merge_bound
from ringnav.scenarios.loader import load_scenario

RING = np.array([[2.0, 0.0], [0.0, 2.0], [-2.0, 0.0], [0.0, -2.0]])
SHIFTED = RING + np.array([1.0, -1.0])


def test_starts_cover_the_disc_of_4_rho_seeded_and_clear_of_the_circulating_robots() -> None:
    a = entry_starts(400, 7, rho=2.0, centre=(1.0, -1.0), keep_clear=SHIFTED,
                     clearance=0.5)  # fmt: skip
    b = entry_starts(400, 7, rho=2.0, centre=(1.0, -1.0), keep_clear=SHIFTED,
                     clearance=0.5)  # fmt: skip
    np.testing.assert_array_equal(a, b)
    r = np.hypot(a[:, 0] - 1.0, a[:, 1] + 1.0)
    assert r.max() <= ENTRY_RADIUS * 2.0
    # uniform over the area: about a quarter inside half the radius, some beyond 3.5 rho
    assert 0.18 < np.mean(r < 4.0) < 0.32
    assert np.mean(r > 7.0) > 0.15
    gaps = np.hypot(a[:, None, 0] - RING[None, :, 0] - 1.0, a[:, None, 1] - RING[None, :, 1] + 1.0)
    assert gaps.min() >= 0.5
    assert np.all(np.abs(a[:, 2]) <= math.pi)
    with pytest.raises(ConfigError, match="needs at least 1 start"):
        entry_starts(0, 0, rho=2.0, centre=(0.0, 0.0), keep_clear=RING, clearance=0.5)


def test_the_merge_bound_is_the_documented_one() -> None:
    # 2 K c mu rho + (K / 2) join_phase rho / join_time = 0.3 + 0.01 (docs/FLEET.md, Merging)
    assert merge_bound(load_scenario("fleet-merge")) == pytest.approx(0.31)
    sc = load_scenario("fleet-merge", ["fleet.coupling=all", "fleet.join_time=2.0"])
    assert merge_bound(sc) == pytest.approx(0.3 + 0.5 / 4 * 0.1 * 2.0 / 2.0)


def test_robots_entering_from_seeded_starts_merge_without_collision_within_the_bound() -> None:
    sets = ["sim.dt=0.02", "sim.max_step=0.02", "sim.t_final=75.0"]
    bound, cases = entry_check(3, seed=1, sets=sets)
    assert len(cases) == 3
    assert max(math.hypot(*c.start[:2]) for c in cases) > 2.0 * 2.0  # some start beyond 2 rho
    for c in cases:
        assert c.collisions == 0, c
        assert c.min_distance >= 0.4 - 1e-3, c  # the filter's D - 2 l
        assert c.peak_deceleration <= bound, c
        assert c.peak_slowdown <= 0.3 * 0.5 * 2.0 + 1e-9, c  # c mu rho
        assert c.joined_at < 75.0, c  # the entering robot was heard: its join is in the run
