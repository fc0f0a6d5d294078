import numpy as np
import pytest

from ringnav.core.errors import ConfigError
from ringnav.plants import (
    FunctionDisturbance,
    NoDisturbance,
    PiecewiseConstantRandom,
    Sinusoidal,
    unicycle_rhs,
)


def test_fig3_sinusoid_values() -> None:
    d = Sinusoidal(amplitude=(0.25, 0.15), frequency=(0.5, 0.7), phase=(0.0, np.pi / 2))
    t = np.linspace(0, 30, 301)
    out = d(t)
    assert out.shape == (301, 2)
    np.testing.assert_allclose(out[:, 0], 0.25 * np.sin(0.5 * t), atol=1e-15)
    np.testing.assert_allclose(out[:, 1], 0.15 * np.cos(0.7 * t), atol=1e-15)
    assert d.channel_bounds() == (0.25, 0.15)


def test_random_is_bounded_piecewise_constant_and_replayable() -> None:
    d = PiecewiseConstantRandom(bound=(0.3, 0.1), hold=0.5, seed=7, horizon=10.0)
    t = np.arange(0, 10, 0.01)
    out = d(t)
    assert np.all(np.abs(out[:, 0]) <= 0.3)
    assert np.all(np.abs(out[:, 1]) <= 0.1)
    assert np.unique(out[:50, 0]).size == 1  # constant over a hold interval
    assert np.unique(out[:, 0]).size == 20
    again = PiecewiseConstantRandom(bound=(0.3, 0.1), hold=0.5, seed=7, horizon=10.0)
    np.testing.assert_array_equal(again(t), out)
    other = PiecewiseConstantRandom(bound=(0.3, 0.1), hold=0.5, seed=8, horizon=10.0)
    assert not np.array_equal(other(t), out)


def test_function_disturbance() -> None:
    d = FunctionDisturbance(function=lambda t: (t, -t), bound=(1.0, 1.0))
    np.testing.assert_array_equal(d(np.array([0.5, 1.0])), [[0.5, -0.5], [1.0, -1.0]])


def test_no_disturbance_and_validation() -> None:
    assert NoDisturbance()(np.zeros(3)).shape == (3, 2)
    with pytest.raises(ConfigError, match="d1_amplitude"):
        Sinusoidal(amplitude=(-1.0, 0.0), frequency=(0.0, 0.0))
    with pytest.raises(ConfigError, match="seed"):
        PiecewiseConstantRandom(bound=(1.0, 1.0), hold=1.0, seed=-1, horizon=1.0)


def test_unicycle_rhs_is_equations_1_to_3() -> None:
    q = np.array([[1.0, 2.0, 0.3]])
    u = np.array([[2.0, 0.5]])
    d = np.array([[0.1, -0.2]])
    f = unicycle_rhs(q, u, d)
    np.testing.assert_allclose(f, [[2.1 * np.cos(0.3), 2.1 * np.sin(0.3), 0.3]])


def _raises(t: float) -> tuple[float, float]:
    if t > 0.25:
        raise ZeroDivisionError("gust model blew up")
    return (0.0, 0.0)


@pytest.mark.parametrize(
    ("fn", "match"),
    [
        (_raises, r"_raises raised ZeroDivisionError: gust model blew up at t = 0\.5$"),
        (lambda t: "calm", r"returned 'calm' at t = 0\.5; must return two finite numbers"),
        (lambda t: (1.0,), r"returned \(1\.0,\) at t = 0\.5"),
        (lambda t: (1.0, float("nan")), r"returned \(1\.0, nan\) at t = 0\.5"),
        (lambda t: (1.0, "2"), r"returned \(1\.0, '2'\)"),
        (lambda t: None, r"returned None"),
    ],
)
def test_function_disturbance_faults_name_the_function_and_the_time(fn: object, match: str) -> None:
    d = FunctionDisturbance(function=fn, bound=(1.0, 1.0))  # type: ignore[arg-type]
    if fn is _raises:
        np.testing.assert_array_equal(d(0.0), [0.0, 0.0])
    with pytest.raises(ConfigError, match=r"^disturbance\.function: .*" + match):
        d(np.array([0.5]))


def test_function_disturbance_is_named_by_its_scenario_value() -> None:
    d = FunctionDisturbance(function=_raises, bound=(1.0, 1.0), name="gusts:model")
    with pytest.raises(ConfigError, match=r"^disturbance\.function: gusts:model raised"):
        d(1.0)
    assert FunctionDisturbance(function=_raises, bound=(0.0, 0.0)).name.endswith(":_raises")
