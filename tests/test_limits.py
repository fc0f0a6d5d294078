"""Bounded work: runs and sweeps too large to finish are refused before anything is allocated."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ringnav.cli import main
from ringnav.core import limits
from ringnav.core.errors import ConfigError
from ringnav.plants.disturbances import PiecewiseConstantRandom
from ringnav.sim.loop import SimConfig


def _refused(capsys: pytest.CaptureFixture[str], argv: list[str], field: str) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith(f"ringnav: error: {field}: "), err[0]
    return err[0]


@pytest.mark.parametrize(
    ("sets", "field", "limit"),
    [
        (["sim.t_final=1e5"], "sim.t_final", limits.MEMORY),
        (["sim.t_final=1e308"], "sim.t_final", ""),
        (["sim.max_step=1e-300"], "sim.max_step", limits.STEPS),
        (['disturbance.kind="random"', "disturbance.hold=1e-9"], "disturbance.hold", "MEMORY"),
    ],
)
def test_oversized_run_is_one_line_before_simulating(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    sets: list[str],
    field: str,
    limit: str,
) -> None:
    import ringnav.dispatch

    def never(*a: object, **k: object) -> None:
        raise AssertionError("simulated anyway")

    monkeypatch.setattr(ringnav.dispatch, "simulate", never)
    out = tmp_path / "out"
    argv = ["run", "fig2", "--out", str(out), "--quiet"]
    for s in sets:
        argv += ["--set", s]
    line = _refused(capsys, argv, field)
    assert limit in line
    assert not out.exists()


def test_long_calibration_is_refused_as_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["run", "exp6", "--set", "estimator.calibration_time=1e9", "--out", str(tmp_path / "o")]
    line = _refused(capsys, argv, "estimator.calibration_time")
    assert limits.STEPS in line


def test_limit_is_raised_by_its_environment_variable(monkeypatch: pytest.MonkeyPatch) -> None:
    kw = {"t_final": 1e5, "dt": 1e-3, "max_step": 1e-3, "signals": 17}
    with pytest.raises(ConfigError, match=limits.MEMORY):
        limits.check_run(**kw)  # type: ignore[arg-type]
    monkeypatch.setenv(limits.MEMORY, "16GiB")
    est = limits.check_run(**kw)  # type: ignore[arg-type]
    assert est.samples == 100_000_001
    assert est.series_bytes == 100_000_001 * 17 * 8


@pytest.mark.parametrize(
    ("raw", "value"), [("512MiB", 512 * 2**20), ("1.5GB", 1_500_000_000), ("4096", 4096)]
)
def test_memory_limit_suffixes(monkeypatch: pytest.MonkeyPatch, raw: str, value: int) -> None:
    monkeypatch.setenv(limits.MEMORY, raw)
    assert limits.limit(limits.MEMORY) == value


@pytest.mark.parametrize("raw", ["lots", "-1", "2XB", "nan", "0"])
def test_bad_limit_names_the_variable(monkeypatch: pytest.MonkeyPatch, raw: str) -> None:
    monkeypatch.setenv(limits.MEMORY, raw)
    with pytest.raises(ConfigError, match=f"^{limits.MEMORY}: "):
        limits.limit(limits.MEMORY)


@given(
    t_final=st.floats(1e-3, 1e300),
    dt=st.floats(1e-300, 1.0),
    max_step=st.floats(1e-300, 1.0),
    hold=st.floats(1e-300, 10.0),
)
def test_estimates_are_exact_ints_that_never_overflow(
    t_final: float, dt: float, max_step: float, hold: float
) -> None:
    """Either exact Python ints, or a ConfigError naming a key; never an OverflowError."""
    try:
        est = limits.estimate_run(t_final=t_final, dt=dt, max_step=max_step, signals=17, hold=hold)
    except ConfigError as exc:
        field = exc.field
    else:
        field = ""
    if field:
        assert field in ("sim.t_final", "sim.max_step", "disturbance.hold")
        return
    for value in (est.samples, est.steps, est.series_bytes, est.table_bytes):
        assert isinstance(value, int)
        assert value >= 0
    assert est.series_bytes == est.samples * 17 * 8


def test_small_runs_pass() -> None:
    est = limits.check_run(t_final=20.0, dt=1e-3, max_step=1e-3, signals=17, hold=0.5)
    assert est.samples == 20_001
    assert est.substeps == 1
    assert est.steps == 20_000


def test_sim_config_refuses_an_uncountable_duration() -> None:
    with pytest.raises(ConfigError, match=r"^t_final: "):
        SimConfig(t_final=1e308, dt=1e-9)


def test_random_table_is_bounded_in_the_library() -> None:
    with pytest.raises(ConfigError, match=r"^hold: .*RINGNAV_MAX_MEMORY"):
        PiecewiseConstantRandom(bound=(0.1, 0.1), hold=1e-9, seed=0, horizon=20.0)
    with pytest.raises(ConfigError, match=r"^hold: "):
        PiecewiseConstantRandom(bound=(0.1, 0.1), hold=1e-300, seed=0, horizon=1e300)


def test_reproduce_refuses_an_oversized_run_before_the_first_starts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import ringnav.reports.reproduce

    def never(*a: object, **k: object) -> None:
        raise AssertionError("ran a scenario anyway")

    monkeypatch.setattr(ringnav.reports.reproduce, "run", never)
    out = tmp_path / "results"
    _refused(capsys, ["reproduce", "--set", "sim.t_final=1e5", "--out", str(out)], "sim.t_final")
    assert not out.exists()


def test_pair_terms_refuse_no_robots_naming_their_key() -> None:
    with pytest.raises(ConfigError, match=r"^fleet\.n: must be >= 1 robot, got 0"):
        limits.PairTerms(robots=0)
    pairs = limits.PairTerms(robots=3, pair_values=2, pair_series=1, field="obstacles.n")
    est = limits.estimate_run(t_final=1.0, dt=0.5, max_step=0.5, signals=0, pairs=pairs)
    assert est.pair_bytes == (3 * 3 * 2 + 3 * est.recorded) * 8
    assert est.work == 9 * est.steps
