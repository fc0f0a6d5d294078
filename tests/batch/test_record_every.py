"""``sim.record_every``: decimated time series, metrics still over every sample."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ringnav.batch.single import simulate_single
from ringnav.core.errors import ConfigError
from ringnav.dispatch import simulate
from ringnav.drivers.runner import check_budget, run, write_outputs
from ringnav.metrics import METRIC_KEYS, compute_metrics
from ringnav.scenarios.build import build_loop, build_sim
from ringnav.scenarios.engines import check_engine
from ringnav.scenarios.loader import load_scenario


def _close(a: object, b: object) -> bool:
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    fa, fb = float(a), float(b)  # type: ignore[arg-type]
    if math.isnan(fa) or math.isnan(fb):
        return math.isnan(fa) and math.isnan(fb)
    return abs(fa - fb) <= 1e-12


@pytest.mark.parametrize(
    "sets",
    [
        [],
        ["controller.sign=implicit", "disturbance.kind=random", "disturbance.hold=0.3"],
        ["reference.kind=circle", "controller.sign=saturation", "controller.phi=0.05"],
    ],
)
def test_a_decimated_run_has_a_tenth_of_the_samples_and_the_same_metrics(
    sets: list[str], tmp_path: Path
) -> None:
    full = run(load_scenario("fig2", sets))
    tenth = run(load_scenario("fig2", [*sets, "sim.record_every=10"]))
    assert full.trajectory.t.size == 20_001
    assert tenth.trajectory.t.size == 2_001
    for key in full.trajectory.signals:
        np.testing.assert_array_equal(
            tenth.trajectory.signals[key], full.trajectory.signals[key][::10], err_msg=key
        )
    assert tuple(tenth.metrics) == METRIC_KEYS
    for key, want in full.metrics.items():
        assert _close(tenth.metrics[key], want), (key, tenth.metrics[key], want)
    write_outputs(full, tmp_path / "full", figures=False)
    write_outputs(tenth, tmp_path / "tenth", figures=False)
    small = (tmp_path / "tenth" / "timeseries.csv").stat().st_size
    big = (tmp_path / "full" / "timeseries.csv").stat().st_size
    assert small < big / 9


def test_the_interpreted_kernel_decimates_alike() -> None:
    sc = load_scenario("fig3", ["sim.t_final=2", "sim.record_every=7"])
    loop, config = build_loop(sc), build_sim(sc)
    got = simulate_single(loop, config, compiled=False)
    assert got is not None
    assert got.metrics is not None
    assert got.t.size == 2000 // 7 + 1
    assert got.t[-1] == 1995 * 1e-3
    ref = simulate(loop, build_sim(load_scenario("fig3", ["sim.t_final=2"])), engine="numpy")
    for key in got.signals:
        np.testing.assert_allclose(got.signals[key], ref.signals[key][::7], rtol=1e-9, atol=1e-9)
    want = compute_metrics(ref, ring=loop.reference.ring)
    for key, value in want.items():
        assert _close(got.metrics[key], value), key


def test_a_divergent_decimated_run_is_diverged_with_nan_rows() -> None:
    sets = ["sim.t_final=1", "reference.eps=100", "reference.x0=30", "reference.y0=1"]
    with np.errstate(all="ignore"):
        full = run(load_scenario("fig2", sets))
        tenth = run(load_scenario("fig2", [*sets, "sim.record_every=10"]))
    assert full.metrics["status"] == tenth.metrics["status"] == "diverged"
    np.testing.assert_array_equal(np.isnan(tenth.trajectory.x), np.isnan(full.trajectory.x[::10]))


def test_the_numpy_engine_and_the_other_engines_refuse_it() -> None:
    sc = load_scenario("fig2", ["sim.t_final=1", "sim.record_every=2"])
    with pytest.raises(ConfigError, match=r"^sim\.record_every: "):
        simulate(build_loop(sc), build_sim(sc), engine="numpy")
    for sets in (["sim.method=filippov"], ["plant.kind=kinematic"], ["scenario.kind=portrait"]):
        other = load_scenario("fig2", ["sim.t_final=1", "sim.record_every=2", *sets])
        with pytest.raises(ConfigError, match=r"^sim\.record_every: "):
            check_engine(other)
    for bad in ("0", "-3", "1.5"):
        with pytest.raises(ConfigError, match=r"^sim\.record_every: "):
            build_sim(load_scenario("fig2", ["sim.t_final=1", f"sim.record_every={bad}"]))


def test_the_size_limit_counts_recorded_samples(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("RINGNAV_MAX_MEMORY", "100MiB")
    long = ["sim.t_final=1e3"]  # 1e6 samples x 17 signals x 8 bytes = 130 MiB
    with pytest.raises(ConfigError, match=r"^sim\.t_final: "):
        check_budget(load_scenario("fig2", long))
    est = check_budget(load_scenario("fig2", [*long, "sim.record_every=10"]))
    assert est.recorded == 100_001
    assert est.series_bytes == 100_001 * 17 * 8
