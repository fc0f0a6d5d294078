"""Bounded fleet runs: admission's arrival prediction ends, and a fleet's size (N robots,
their N^2 pair terms, admission) is refused in one line before anything is built."""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from ringnav.cli import main
from ringnav.core.errors import ConfigError
from ringnav.core.limits import check_agents, check_run
from ringnav.drivers.fleet_run import check_fleet_budget, run_fleet
from ringnav.fleet.model import ENTRY_MAX_STEP, entry_step
from ringnav.scenarios.build_fleet import build_fleet
from ringnav.scenarios.loader import load_scenario


def _refused(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, sets: list[str], base: str = "fleet-splay"
) -> str:
    """The one error line of ``ringnav run`` refusing ``sets``, with little memory allocated."""
    args = ["run", base, *(a for s in sets for a in ("--set", s))]
    tracemalloc.start()
    try:
        code = main([*args, "--out", str(tmp_path / "o"), "--no-figures"])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert code == 2
    assert peak < 64 * 2**20
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert not (tmp_path / "o").exists()
    return err[0]


def test_a_huge_hold_gap_ends_and_holds_the_entering_robots() -> None:
    # It hung: the prediction's step came from hold_gap (1e-18 s at 1e9 m), not from
    # where the reference is. Now each reference steps at its own distance from the ring.
    sc = load_scenario("fleet-splay", ["fleet.hold_gap=1e9", "sim.t_final=0.5"])
    result = run_fleet(sc)
    traj = result.trajectory
    assert traj.ok
    assert all(np.all(np.isfinite(traj.signals[k])) for k in ("v", "omega", "lambda"))
    setup = build_fleet(sc)
    entering = ~setup.fleet.on_ring(setup.s0)
    assert np.any(entering)
    # held from the start (lambda = 0) but one: while nobody is heard, one at a time goes
    moving = traj.signals["lambda"][entering, 0] != 0.0
    assert np.sum(moving) == 1


def test_each_reference_steps_at_its_own_offset() -> None:
    fleet = build_fleet(load_scenario("fleet-splay", ["fleet.hold_gap=1e9"])).fleet
    osc = fleet.oscillator
    near, far = entry_step(osc.mu, osc.eps, osc.ring.rho, np.array([0.1, 1e9]))
    assert near == ENTRY_MAX_STEP
    assert 0.0 < far < 1e-17
    cx, cy, rho = osc.ring.cx, osc.ring.cy, osc.ring.rho
    s = np.array([[cx + rho + 0.5, cy], [cx, cy + rho + 4.0]])
    lead = fleet.entry_lead(s)
    assert lead.shape == (2,)
    assert np.all(np.isfinite(lead))


def test_a_20000_robot_fleet_that_fits_is_refused_before_its_pair_arrays(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    line = _refused(capsys, tmp_path, ["fleet.n=20000", "reference.rho=2000", "sim.t_final=2"])
    assert line.startswith("ringnav: error: fleet.n: = 20000 robots: their pair terms (")
    assert "RINGNAV_MAX_MEMORY" in line


def test_the_pair_series_of_a_long_run_name_sim_t_final(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    monkeypatch.setenv("RINGNAV_MAX_MEMORY", "64MiB")
    # 5 robots: 10 pair series of 6001 samples are small, the recorded series too;
    # 20 robots on a larger ring for 100 s keep 190 pair series of 10001 samples.
    line = _refused(capsys, tmp_path, ["fleet.n=20", "reference.rho=6", "sim.t_final=100"])
    assert line.startswith("ringnav: error: sim.t_final: = 20 robots: their pair terms")
    assert "190 pair series of 10001 samples" in line
    assert "RINGNAV_MAX_MEMORY" in line


def test_the_work_counts_each_step_n_squared_times(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    monkeypatch.setenv("RINGNAV_MAX_STEPS", "1e6")
    sc = load_scenario("fleet-splay")  # 6000 steps x 5^2 = 150000 <= 1e6
    est = check_fleet_budget(sc)
    assert (est.steps, est.work) == (6000, 6000 * 25)
    line = _refused(capsys, tmp_path, ["fleet.n=20", "reference.rho=6"])
    assert line.startswith("ringnav: error: fleet.n: = 20 robots: 6000 RK4 steps x 20^2")
    assert "RINGNAV_MAX_STEPS" in line


def test_a_slow_reference_with_admission_is_refused(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    line = _refused(capsys, tmp_path, ["fleet.hold_gap=1", "reference.mu=1e-9", "sim.t_final=2"])
    assert line.startswith("ringnav: error: reference.mu: = 1e-09 rad/s: admission predicts")
    assert "RINGNAV_MAX_STEPS" in line


def test_admission_from_far_starts_is_refused_naming_hold_gap(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    # a reference held 1e4 m off the ring: the oscillator is so stiff there that its
    # arrival prediction takes ~1e10 steps of 6e-9 s
    sets = ["fleet.hold_gap=1e9", "fleet.start_annulus=[0.6, 1e4]", "sim.t_final=2"]
    line = _refused(capsys, tmp_path, sets)
    assert line.startswith("ringnav: error: fleet.hold_gap: = 1000000000.0 m: admission")
    assert "RINGNAV_MAX_STEPS" in line


def test_a_small_hold_gap_bounds_the_prediction_even_from_far_starts() -> None:
    sc = load_scenario("fleet-splay", ["fleet.hold_gap=1", "fleet.start_annulus=[0.6, 1e4]"])
    check_fleet_budget(sc)  # held within 1 m of the ring: steps of 0.05 s


def test_one_robot_counts_as_a_single_run() -> None:
    kw = {"t_final": 10.0, "dt": 0.01, "max_step": 0.005}
    one = check_agents(robots=1, signals_per_robot=23, pair_values=12, **kw)
    single = check_run(signals=23, **kw)
    assert one.work == one.steps == single.steps
    assert one.series_bytes == single.series_bytes
    five = check_agents(robots=5, signals_per_robot=23, pair_values=12, hold=0.5, **kw)
    assert five.work == 25 * five.steps
    assert five.pair_bytes == 25 * 12 * 8
    assert five.table_bytes == 5 * (20 + 1) * 2 * 8  # one random table per robot


def test_record_every_beyond_the_kernels_integers_is_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    line = _refused(capsys, tmp_path, [f"sim.record_every={10**20}"], base="fig2")
    assert line == (
        "ringnav: error: sim.record_every: must be an integer in [1, 2147483647] "
        "(1 records every control sample), got 100000000000000000000"
    )
    with pytest.raises(ConfigError, match=r"^sim\.record_every: must be an integer in \[1,"):
        load_scenario("fig2", ["sim.record_every=0"])
