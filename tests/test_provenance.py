"""The provenance record, the scenario hash and the strict JSON encoder."""

from __future__ import annotations

import hashlib
import json
import math
import platform
import subprocess
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

import ringnav
from ringnav.cli import main
from ringnav.core import provenance as prov
from ringnav.core.jsonio import canonical, dumps, loads, strict
from ringnav.scenarios.loader import load_scenario


@pytest.fixture
def fresh_git() -> Iterator[None]:
    """``git_describe`` is cached per process: clear it around a test that changes git."""
    prov.git_describe.cache_clear()
    yield
    prov.git_describe.cache_clear()


def test_the_record_names_the_versions_and_the_scenario_hash() -> None:
    values = load_scenario("fig2").values
    record = prov.provenance(values)
    assert record["ringnav"] == ringnav.__version__
    assert record["python"] == platform.python_version()
    assert record["numpy"] == np.__version__
    assert record["scenario_sha256"] == prov.scenario_hash(values)
    assert set(prov.provenance()) == {"ringnav", "git", "python", "numpy"}


def test_git_describe_of_a_checkout_matches_git(fresh_git: None) -> None:
    here = Path(prov.__file__).parent
    try:
        tracked = subprocess.run(
            ["git", "ls-files", "--error-unmatch", "__init__.py"],
            cwd=here,
            capture_output=True,
            check=False,
        )
    except OSError:
        pytest.skip("git is not installed")
    if tracked.returncode != 0:
        assert prov.git_describe() is None  # an installed copy, not a checkout
        return
    want = subprocess.run(
        ["git", "describe", "--always", "--dirty"], cwd=here, capture_output=True, text=True
    ).stdout.strip()
    assert prov.git_describe() == want


def test_without_git_the_record_says_none_and_nothing_fails(
    fresh_git: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PATH", "")  # no git executable to be found
    assert prov.git_describe() is None
    assert prov.provenance()["git"] is None


def test_a_git_that_hangs_or_errs_gives_none(
    fresh_git: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    def hang(*args: object, **kwargs: object) -> None:
        raise subprocess.TimeoutExpired("git", prov.GIT_TIMEOUT)

    monkeypatch.setattr(prov.subprocess, "run", hang)
    assert prov.git_describe() is None


def test_the_scenario_hash_is_canonical() -> None:
    values = dict(load_scenario("fig2").values)
    shuffled = dict(reversed(list(values.items())))
    assert prov.scenario_hash(shuffled) == prov.scenario_hash(values)
    want = hashlib.sha256(
        json.dumps(values, sort_keys=True, separators=(",", ":")).encode()
    ).hexdigest()
    assert prov.scenario_hash(values) == want  # the recipe of the module docstring
    other = load_scenario("fig2", ["controller.ks=3"]).values
    assert prov.scenario_hash(other) != prov.scenario_hash(values)


def test_the_hash_is_recomputed_from_scenario_json(tmp_path: Path) -> None:
    args = ["--set", "sim.t_final=0.5", "--set", "controller.ks=3", "--no-figures", "--quiet"]
    assert main(["run", "fig3", *args, "--out", str(tmp_path)]) == 0
    values = loads((tmp_path / "scenario.json").read_text("utf-8"))
    record = values.pop("provenance")
    digest = hashlib.sha256(canonical(values).encode()).hexdigest()
    assert record["scenario_sha256"] == digest
    metrics = loads((tmp_path / "metrics.json").read_text("utf-8"))
    assert metrics["provenance"] == record
    sc = load_scenario("fig3", ["sim.t_final=0.5", "controller.ks=3"])
    assert digest == prov.scenario_hash(sc.values)


def test_strict_json_has_null_for_non_finite_numbers() -> None:
    value = {
        "nan": math.nan,
        "inf": [math.inf, -math.inf, 1.5],
        "np": np.float64("nan"),
        "arr": np.array([1.0, np.nan]),
        "int": np.int64(3),
        "flag": np.bool_(True),
        "pair": (1, "a"),
    }
    text = dumps(value)
    assert "NaN" not in text
    assert "Infinity" not in text
    assert loads(text) == {
        "nan": None,
        "inf": [None, None, 1.5],
        "np": None,
        "arr": [1.0, None],
        "int": 3,
        "flag": True,
        "pair": [1, "a"],
    }
    with pytest.raises(ValueError, match="not strict JSON: NaN"):
        loads('{"a": NaN}')
    with pytest.raises(TypeError, match="cannot write object"):
        strict(object())
    assert strict(Path("x"), default=str) == "x"


def test_netcdf_attributes_and_markdown_of_a_record() -> None:
    record = prov.provenance({"a.b": 1.0})
    attrs = prov.netcdf_attributes({**record, "git": None})
    assert attrs["ringnav_version"] == ringnav.__version__
    assert "ringnav_git" not in attrs  # netCDF attributes cannot be None
    assert attrs["scenario_sha256"] == record["scenario_sha256"]
    lines = prov.markdown(prov.provenance_of_many({"fig2": {"a.b": 1.0}}))
    assert lines[0] == "## Provenance"
    assert f"| fig2 | `{record['scenario_sha256']}` |" in lines
