"""Property tests: every positive-only key refuses every non-positive value, by name."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ringnav.core.errors import ConfigError
from ringnav.drivers.runner import run
from ringnav.scenarios import build_loop, build_sim, load_scenario

POSITIVE_KEYS = [
    "reference.mu",
    "reference.eps",
    "reference.rho",
    "controller.k1",
    "controller.k2",
    "controller.k3",
    "controller.ks",
    "sim.t_final",
    "sim.dt",
    "sim.max_step",
]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(POSITIVE_KEYS), st.floats(max_value=0.0, allow_nan=False))
def test_non_positive_values_are_refused_by_name(key: str, value: float) -> None:
    def build() -> None:
        sc = load_scenario("fig2", [f"{key}={value!r}"])
        build_loop(sc)
        build_sim(sc)

    with pytest.raises(ConfigError) as info:
        build()
    assert info.value.field == key


@settings(max_examples=30, deadline=None)
@given(st.text(min_size=1, max_size=12).filter(lambda s: "=" not in s and "." not in s))
def test_unknown_sections_are_refused(name: str) -> None:
    with pytest.raises(ConfigError, match="unknown"):
        load_scenario("fig2", [f"{name.strip() or 'x'}.key=1"])


def test_user_function_disturbance(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "my_gusts.py").write_text(
        "import math\ndef gust(t):\n    return (0.1 * math.sin(t), 0.05)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    sc = load_scenario(
        "fig2",
        [
            "disturbance.kind=function",
            "disturbance.function=my_gusts:gust",
            "sim.t_final=0.5",
        ],
    )
    tr = run(sc).trajectory
    np.testing.assert_allclose(tr.d1, 0.1 * np.sin(tr.t))
    np.testing.assert_allclose(tr.d2, 0.05)
    with pytest.raises(ConfigError, match="cannot import"):
        build_loop(
            load_scenario("fig2", ["disturbance.kind=function", "disturbance.function=nope:f"])
        )
    with pytest.raises(ConfigError, match="module:attr"):
        build_loop(
            load_scenario("fig2", ["disturbance.kind=function", "disturbance.function=nope"])
        )
