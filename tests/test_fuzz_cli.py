"""Fuzzing the command line in-process: scenarios and sweep specs, valid and invalid.

The property: every call either exits 0 with consistent outputs (strict JSON
metrics, a time series with one row per sample), exits 1 with the same outputs
when the run diverged (``status = "diverged"``), or exits 2 with one line naming
what is wrong (3, with the extra to install, where ``exp6`` finds no MuJoCo).
Never a traceback, never a hang: the work is bounded by the estimate of
``ringnav.limits`` (the tests lower ``RINGNAV_MAX_STEPS``).
"""

from __future__ import annotations

import importlib.util
import json
import math
import re
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from ringnav.cli import main
from ringnav.scenarios.schema import SCHEMA

KEYS = sorted(f"{s}.{k}" for s, keys in SCHEMA.items() for k in keys if s != "paper")
#: One line: ``ringnav: error: FIELD: message`` (a key, a flag, a path or ``scenario``).
ONE_LINE = re.compile(r"^ringnav: error: \S+.*$")
#: Exit 3 (a missing optional extra) is a valid answer only where MuJoCo (``exp6``) is missing.
EXITS = (0, 1, 2, 3) if importlib.util.find_spec("mujoco") is None else (0, 1, 2)

numbers = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False, min_value=-1e3, max_value=1e3),
    st.sampled_from([0, -1, 1e-300, 1e300, -1e308, 1e308, 2, 0.5, 1e-9]),
    st.integers(min_value=-(10**30), max_value=10**30),
)
literals = st.one_of(
    numbers.map(repr),
    st.sampled_from(
        [
            "nan",
            "inf",
            "-inf",
            "true",
            "false",
            "'pi/4'",
            "'2*pi'",
            "'pi/0'",
            "'x'",
            "'__import__(\"os\")'",
            "[]",
            "[[0.1, 2.5]]",
            "[[1, 2, 3]]",
            "'none'",
            "'nearest'",
            "'implicit'",
            "'saturation'",
            "'kinematic'",
            "'ideal'",
            "'filippov'",
            "'ccw'",
            "'circle'",
            "'random'",
            "'sinusoid'",
            "'function'",
            "'math:sin'",
            "{}",
            "'left'",
        ]
    ),
    st.text(max_size=8).map(repr),
)


def _plausible(key: str) -> st.SearchStrategy[str]:
    """Values of the key's own type and range (most of them valid)."""
    section, _, name = key.partition(".")
    spec = SCHEMA[section][name]
    if spec.kind == "choice":
        return st.sampled_from([repr(c) for c in spec.choices])
    if spec.kind == "bool":
        return st.sampled_from(["true", "false"])
    if spec.kind == "int":
        return st.integers(min_value=0, max_value=5).map(str)
    if spec.kind == "schedule":
        return st.sampled_from(["[]", "[[0.05, 2.4]]", "[[0.02, 1.5], [0.06, 2.5]]"])
    if spec.kind in ("number", "phase", "optional"):
        return st.floats(min_value=0.05, max_value=3.0).map(repr)
    return literals


assignment = st.sampled_from(KEYS).flatmap(
    lambda key: st.tuples(st.just(key), st.one_of(_plausible(key), literals))
)
assignments = st.lists(assignment, max_size=3)


def _check(code: int, err: str, out_dir: Path, *, sweep: bool = False) -> None:
    event(f"exit {code}")
    assert code in EXITS, (code, err)
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    if code in (2, 3):
        assert len(lines) == 1, err
        assert ONE_LINE.match(lines[0]), err
        assert (code == 3) == ("needs the optional extra: pip install" in lines[0]), err
        assert "Traceback" not in err
        return
    if sweep:
        assert code == 0, err  # a diverged member is a row, not a failed sweep
        assert (out_dir / "results.parquet").is_file()
        return
    metrics = json.loads(
        (out_dir / "metrics.json").read_text(),
        parse_constant=lambda c: pytest.fail(f"metrics.json holds {c}, not strict JSON"),
    )
    assert metrics["status"] == ("ok" if code == 0 else "diverged")
    rows = (out_dir / "timeseries.csv").read_text().splitlines()
    assert len(rows) >= 2
    width = len(rows[0].split(","))
    assert all(len(r.split(",")) == width for r in rows[1:])
    for value in metrics.values():
        assert not (isinstance(value, float) and math.isinf(value))


@pytest.fixture
def bounded(monkeypatch: pytest.MonkeyPatch) -> None:
    # Keep every fuzzed run short: anything bigger is refused by the size estimate.
    monkeypatch.setenv("RINGNAV_MAX_STEPS", "200000")
    monkeypatch.setenv("RINGNAV_MAX_MEMORY", "64MiB")


@settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    name=st.sampled_from(["fig2", "fig3", "fig4", "lane-change", "exit", "exp6", "fig1"]),
    sets=assignments,
)
def test_run_exits_0_with_outputs_or_2_with_one_line(
    name: str,
    sets: list[tuple[str, str]],
    tmp_path_factory: pytest.TempPathFactory,
    capsys: pytest.CaptureFixture[str],
    bounded: None,
) -> None:
    out = tmp_path_factory.mktemp("run") / "out"
    argv = ["run", name, "--set", "sim.t_final=0.1", "--out", str(out), "--no-figures", "--quiet"]
    for key, value in sets:
        argv += ["--set", f"{key}={value}"]
    capsys.readouterr()
    code = main(argv)
    _check(code, capsys.readouterr().err, out)


@st.composite
def sweep_specs(draw: Any) -> str:
    base = draw(st.sampled_from(["fig2", "fig3", "fig4", "lane-change", "exp6", "nope"]))
    lines = ["[sweep]", f'base = "{base}"', 'set = ["sim.t_final=0.05"]']
    lines.append(f"chunk_size = {draw(st.sampled_from([1, 3, 1000, 0, -2]))}")
    table = draw(st.sampled_from(["grid", "random"]))
    lines.append(f"[{table}]")
    if table == "random":
        lines.append(f"n = {draw(st.sampled_from([1, 4, 0, 10**13]))}")
    for _ in range(draw(st.integers(min_value=0, max_value=2))):
        key = draw(st.sampled_from(KEYS))
        if table == "grid":
            axis = draw(
                st.sampled_from(
                    [
                        "{start = 0.1, stop = 1.0, num = 3}", "{values = [0.5, 1.5]}",
                        "{values = ['implicit', 'explicit']}", "{values = []}", "{start = 1}",
                        "{num = 1000000000, start = 0, stop = 1}",
                    ]
                )
            )  # fmt: skip
        else:
            axis = draw(
                st.sampled_from(
                    [
                        "{dist = 'uniform', low = 0.1, high = 2.0}",
                        "{dist = 'choice', values = [0.2, 0.4]}", "{dist = 'beta'}",
                        "{dist = 'loguniform', low = -1, high = 1}",
                    ]
                )
            )  # fmt: skip
        lines.append(f'"{key}" = {axis}')
    return "\n".join(lines) + "\n"


@settings(
    max_examples=30,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(text=sweep_specs())
def test_sweep_exits_0_with_results_or_2_with_one_line(
    text: str,
    tmp_path_factory: pytest.TempPathFactory,
    capsys: pytest.CaptureFixture[str],
    bounded: None,
) -> None:
    pytest.importorskip("pyarrow")
    tmp = tmp_path_factory.mktemp("sweep")
    spec = tmp / "spec.toml"
    spec.write_text(text)
    out = tmp / "out"
    capsys.readouterr()
    code = main(["sweep", str(spec), "--out", str(out), "--quiet", "--workers", "1"])
    _check(code, capsys.readouterr().err, out, sweep=True)
