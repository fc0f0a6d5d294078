"""The worked example of docs/EXTENDING.md runs: a new reference kind, registered and simulated."""

from __future__ import annotations

import dataclasses
import importlib
import json
import os
import re
import shutil
import subprocess
import sys
import types
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from ringnav.batch import layout as L
from ringnav.batch import simulate_batch
from ringnav.batch.closed_loop import (
    Disturbance,
    Table,
    disturbance_at,
    kind_env,
    kind_phase,
    kind_rate,
    kind_signals,
)
from ringnav.core.elementary import SCALAR
from ringnav.core.errors import ConfigError
from ringnav.dispatch import simulate
from ringnav.metrics import compute_metrics
from ringnav.references import Circle, Ring
from ringnav.references.circle import circle_signals
from ringnav.references.registry import REFERENCE_KINDS, reference_kind, register_reference
from ringnav.scenarios import load_scenario
from ringnav.scenarios.build import build_loop, build_reference, build_ring, build_sim
from ringnav.scenarios.pack import pack
from ringnav.scenarios.schema import key_for

DOC = Path(__file__).resolve().parents[2] / "docs" / "EXTENDING.md"


@pytest.fixture
def example() -> Iterator[dict[str, object]]:
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)
    assert len(blocks) == 3
    module = types.ModuleType("extending_example")  # dataclasses look their module up
    sys.modules[module.__name__] = module
    try:
        for block in blocks:
            exec(compile(block, str(DOC), "exec"), module.__dict__)
        yield module.__dict__
    finally:
        REFERENCE_KINDS.pop("ellipse", None)
        del sys.modules[module.__name__]


def test_the_new_kind_is_tracked(example: dict[str, object]) -> None:
    traj = example["traj"]
    assert traj.status == "ok"  # type: ignore[attr-defined]
    assert abs(traj.e1[-1]) < 1e-3  # type: ignore[attr-defined]
    assert abs(traj.e2[-1]) < 1e-2  # type: ignore[attr-defined]


def test_ellipse_of_aspect_one_is_the_circle(example: dict[str, object]) -> None:
    phi = np.linspace(-3, 3, 13)
    for direction in ("cw", "ccw"):
        ring = Ring(rho=2.0, direction=direction)
        ellipse = example["Ellipse"](rate=1.5, ring=ring, aspect=1.0)  # type: ignore[operator]
        a = ellipse.signals(0.0, phi[:, None])
        b = Circle(rate=1.5, ring=ring).signals(0.0, phi[:, None])
        for name in ("x_r", "y_r", "v_r", "omega_r"):
            np.testing.assert_allclose(getattr(a, name), getattr(b, name), atol=1e-12)
        dth = np.angle(np.exp(1j * (a.theta_r - b.theta_r)))
        np.testing.assert_allclose(dth, 0.0, atol=1e-12)


def test_ellipse_turn_rate_is_the_derivative_of_its_heading(example: dict[str, object]) -> None:
    ring = Ring(rho=2.0, direction="ccw")
    ellipse = example["Ellipse"](rate=0.7, ring=ring, aspect=0.4)  # type: ignore[operator]
    phi = np.linspace(-3, 3, 25)[:, None]
    dt = 1e-6
    rate = ellipse.rhs(0.0, phi)
    ahead = ellipse.signals(0.0, phi + dt * rate).theta_r
    behind = ellipse.signals(0.0, phi - dt * rate).theta_r
    numeric = np.angle(np.exp(1j * (ahead - behind))) / (2 * dt)
    np.testing.assert_allclose(ellipse.signals(0.0, phi).omega_r, numeric, rtol=1e-6)


def test_unknown_kind_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match=r"reference\.kind: unknown kind 'spiral'.*'vdp'"):
        reference_kind("spiral")


def test_batch_refuses_a_kind_without_kernel(example: dict[str, object]) -> None:
    pack_module = importlib.import_module("ringnav.scenarios.pack")
    # the ellipse without batch support: no batch code, no kernel form
    entry = REFERENCE_KINDS["ellipse"]
    REFERENCE_KINDS["ellipse"] = dataclasses.replace(entry, batch_code=None, kernel=None)
    with pytest.raises(ConfigError, match="not simulated by the batch engine"):
        pack_module._code("reference.kind", "ellipse")
    with pytest.raises(ConfigError, match=r"reference\.kind"):
        pack_module._code("reference.kind", "spiral")
    with pytest.raises(ConfigError, match=r"reference\.kind"):
        pack(load_scenario("fig2"), {"reference.kind": ["ellipse"]})


def test_the_registry_entry_is_a_choice_of_the_scenario_key(example: dict[str, object]) -> None:
    # One entry, no other edit: the key's choices, the builder and the start follow it.
    assert "ellipse" in key_for("reference.kind").choices
    sc = load_scenario("fig3", ["reference.kind=ellipse", "sim.t_final=0.2"])
    ref = build_reference(sc)
    assert isinstance(ref, example["Ellipse"])  # type: ignore[arg-type]
    loop = build_loop(sc)
    assert loop.s0.shape == (1,)
    np.testing.assert_allclose(loop.s0[0], np.arctan2(sc["robot.y0"], sc["robot.x0"]))


def test_an_unregistered_kind_is_refused_by_the_scenario() -> None:
    with pytest.raises(ConfigError, match=r"reference\.kind: must be one of 'vdp', 'circle'"):
        load_scenario("fig2", ["reference.kind=ellipse"])


# --- The sign-mode recipe, applied to a copy of the source ---------------------------

SRC = Path(__file__).resolve().parents[2] / "src"
_EDIT = re.compile(
    r"In `(?P<file>[\w/.]+)`, replace:\n\n```text\n(?P<old>.*?)```"
    r"\n\nby:\n\n```text\n(?P<new>.*?)```",
    re.S,
)


def recipe(section: str) -> tuple[str, list[tuple[str, str, str]]]:
    """The text of a section of EXTENDING.md and its edits ``(file, old, new)``."""
    text = DOC.read_text()
    start = text.index(section)
    end = text.find("\n## ", start + len(section))
    body = text[start : end if end > 0 else None]
    return body, [(m["file"], m["old"], m["new"]) for m in _EDIT.finditer(body)]


def count(n: int, noun: str) -> str:
    """``1 file``, ``3 files``: how a recipe states a count."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def apply_edits(root: Path, edits: list[tuple[str, str, str]]) -> None:
    """Apply each edit to ``root / file``; each ``old`` must occur exactly once."""
    for file, old, new in edits:
        path = root / file
        text = path.read_text()
        assert text.count(old) == 1, (
            f"{file}: the recipe's text to replace is not there once:\n{old}"
        )
        path.write_text(text.replace(old, new))


_RUN_SIGN = """
import json
from ringnav.batch import simulate_batch
from ringnav.scenarios.pack import pack
from ringnav.metrics import compute_metrics
from ringnav.scenarios import load_scenario
from ringnav.scenarios.build import build_loop, build_ring, build_sim
from ringnav.dispatch import simulate

KEYS = ("peak_abs_e1", "final_abs_e1", "peak_abs_omega")
out = {}
for sign in ("smooth", "explicit"):
    sc = load_scenario("fig2", [f"controller.sign={sign}", "sim.t_final=3"])
    traj = simulate(build_loop(sc), build_sim(sc), engine="numpy")
    single = compute_metrics(traj, ring=build_ring(sc))
    batch = simulate_batch(pack(sc), backend="numpy")
    out[sign] = {
        "status": traj.status,
        "single": [single[k] for k in KEYS],
        "batch": [float(batch.column(k)[0]) for k in KEYS],
    }
print(json.dumps(out))
"""


def test_sign_mode_recipe_runs_on_a_copy_of_the_source(tmp_path: Path) -> None:
    body, edits = recipe("## Adding a law or a sign mode")
    files = sorted({file for file, _, _ in edits})
    assert files == ["controllers/law.py"]
    # the counts the recipe states are the ones of its edits
    assert f"touches **{count(len(files), 'file')}**" in body
    assert f"in {len(edits)} places" in body
    root = tmp_path / "src"
    shutil.copytree(
        SRC / "ringnav", root / "ringnav", ignore=shutil.ignore_patterns("__pycache__", "*.nb[ic]")
    )
    apply_edits(root / "ringnav", edits)
    # the copy first; the rest of the path as it is (the core-only pass hides the extras there)
    path = os.pathsep.join(filter(None, (str(root), os.environ.get("PYTHONPATH"))))
    env = {**os.environ, "PYTHONPATH": path, "NUMBA_DISABLE_JIT": "1"}
    done = subprocess.run(
        [sys.executable, "-c", _RUN_SIGN], env=env, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    smooth, explicit = out["smooth"], out["explicit"]
    assert smooth["status"] == "ok"
    # the single run and the batch kernel run the same new mode
    np.testing.assert_allclose(smooth["batch"], smooth["single"], rtol=1e-9, atol=1e-12)
    # and it is a new mode: the run differs from the explicit sign's
    assert not np.allclose(smooth["single"], explicit["single"], rtol=1e-6)


def test_recipe_edits_fail_loudly_when_the_source_moved(tmp_path: Path) -> None:
    (tmp_path / "a.py").write_text("x = 1\n")
    with pytest.raises(AssertionError, match="not there once"):
        apply_edits(tmp_path, [("a.py", "y = 2\n", "y = 3\n")])
    apply_edits(tmp_path, [("a.py", "x = 1\n", "x = 2\n")])
    assert (tmp_path / "a.py").read_text() == "x = 2\n"


# --- Batch support for a reference kind: the list of files is the kernels' footprint --


def test_a_batch_code_no_kernel_implements_is_refused(example: dict[str, object]) -> None:
    entry = REFERENCE_KINDS["ellipse"]
    REFERENCE_KINDS["ellipse"] = dataclasses.replace(entry, batch_code=7, kernel=None)
    with pytest.raises(
        ConfigError, match=r"reference\.kind: 'ellipse' is registered with batch_code 7"
    ):
        pack(load_scenario("fig2"), {"reference.kind": ["ellipse"]})
    # nor does the engine run a hand-made batch with that code
    inputs = pack(load_scenario("fig2"))
    inputs.params[:, L.REF_KIND] = 7
    with pytest.raises(ConfigError, match=r"reference\.kind: batch code\(s\) \[7\]"):
        simulate_batch(inputs, backend="numpy")


def test_batch_support_is_the_two_files_of_the_recipe() -> None:
    body, _ = recipe("### Batch support for a new kind")
    steps = re.findall(r"^(\d+)\. `([\w<>/]+\.py)`", body, flags=re.M)
    files = [file for _, file in steps]
    assert [n for n, _ in steps] == ["1", "2"]  # one file per step
    assert files == ["references/<kind>.py", "references/registry.py"]
    assert f"is **{count(len(files), 'file')}**" in body
    # The kind's code is named nowhere else than the registry, the layout, the block
    # kernel (which runs the circle in SIMD and leaves other kinds to the member kernel)
    # and the compiled single run (built-in classes only): a kernel that branched on a
    # built-in kind would need a branch for the new one.
    footprint = {
        path.relative_to(SRC / "ringnav").as_posix()
        for path in (SRC / "ringnav").rglob("*.py")
        if re.search(r"\b(?:REF_CIRCLE|BATCH_CIRCLE)\b", path.read_text())
    }
    assert footprint == {
        "references/registry.py",
        "batch/layout.py",
        "batch/block.py",
        "batch/single.py",
    }


_RUN = ["sim.t_final=3", "controller.sign=implicit", "robot.x0=2.2", "robot.y0=0.1"]


def test_the_new_kind_runs_on_the_batch_engine(example: dict[str, object]) -> None:
    """The recipe's kind with batch support: single run and batch engine agree to 1e-12."""
    for direction in ("cw", "ccw"):
        sc = load_scenario(
            "fig2", ["reference.kind=ellipse", f"reference.direction={direction}", *_RUN]
        )
        traj = simulate(build_loop(sc), build_sim(sc), engine="numpy")
        assert traj.status == "ok"
        single = compute_metrics(traj, ring=build_ring(sc))
        inputs = pack(sc)
        assert inputs.params[0, L.REF_KIND] == 4
        for backend in ("numpy", "python"):
            batch = simulate_batch(inputs, backend=backend)  # type: ignore[arg-type]
            assert batch.status.tolist() == ["ok"]
            row = batch.member_metrics(0)
            keys = [k for k in L.METRICS if k in single and k != "circulation"]
            assert len(keys) >= 12
            for key in keys:
                np.testing.assert_allclose(row[key], single[key], rtol=1e-12, atol=1e-12)
            assert row["circulation"] == single["circulation"] == direction
            # the phase state, wrapped, as the single run's last sample
            np.testing.assert_allclose(batch.final[0, :2], [traj.x[-1], traj.y[-1]], atol=1e-12)
    # and it is not the circle
    circle = pack(load_scenario("fig2", ["reference.kind=circle", *_RUN]))
    assert not np.allclose(
        simulate_batch(circle, backend="numpy").metrics, batch.metrics, rtol=1e-6
    )


def test_the_kernels_dispatch_has_no_default_branch() -> None:
    """The generated chain runs a registered code's formulas and gives NaN for any other."""
    env = kind_env(SCALAR)
    signals, rate, phase = env[kind_signals], env[kind_rate], env[kind_phase]
    args = (0.3, 0.0, 0.5, -0.2, 2.0, 1.0, (1.5, 0.0, 0.0, 0.0))
    got = signals(float(L.REF_CIRCLE), *args)
    np.testing.assert_array_equal(got, circle_signals(0.3, 0.5, -0.2, 2.0, 1.5, 1.0))
    assert rate(float(L.REF_CIRCLE), *args) == (-1.5, 0.0)
    assert phase(float(L.REF_CIRCLE)) is True
    for code in (float(L.REF_VDP), 5.0, 99.0):  # VdP's branches are the kernels' own
        assert np.isnan(signals(code, *args)).all()
        assert np.isnan(rate(code, *args)).all()
        assert phase(code) is False
    # nor is an unknown disturbance code 'none'
    tab = Table(np.zeros((1, 2)), 0, 1)
    assert disturbance_at(0.5, Disturbance(float(L.DIST_NONE), *[0.1] * 7), tab) == (0.0, 0.0)
    assert np.isnan(disturbance_at(0.5, Disturbance(7.0, *[0.1] * 7), tab)).all()
    inputs = pack(load_scenario("fig2", ["sim.t_final=0.1"]))
    inputs.params[:, L.DIST_KIND] = 7
    with pytest.raises(ConfigError, match=r"disturbance\.kind: batch code\(s\) \[7\]"):
        simulate_batch(inputs, backend="numpy")


def test_a_taken_batch_code_is_refused(example: dict[str, object]) -> None:
    entry = REFERENCE_KINDS["ellipse"]
    for code, holder in ((1, "circle"), (2, "vdp (governed)")):
        with pytest.raises(
            ConfigError, match=rf"batch_code {code} is taken by {re.escape(repr(holder))}"
        ):
            register_reference("ellipse2", dataclasses.replace(entry, batch_code=code))
    assert "ellipse2" not in REFERENCE_KINDS


def test_the_compiled_kernel_refuses_a_kind_registered_after_it() -> None:
    pytest.importorskip("numba")
    # imported with the registry as it is (the kernel cache's stamp is unchanged); no compile
    kernel_numba = importlib.import_module("ringnav.batch.kernel_numba")
    circle = REFERENCE_KINDS["circle"]
    register_reference("late", dataclasses.replace(circle, batch_code=9))
    try:
        inputs = pack(load_scenario("fig2", ["reference.kind=late", "sim.t_final=0.1"]))
        assert inputs.valid.all()
        with pytest.raises(ConfigError, match=r"batch code\(s\) \[9\] were registered after"):
            simulate_batch(inputs, backend="numba", threads=1)
        assert 9 not in kernel_numba.COMPILED_REF_CODES
    finally:
        REFERENCE_KINDS.pop("late")


# --- The scenario-key recipe: every place it names exists ----------------------------


def numbered(body: str) -> list[str]:
    """The items of the first numbered list of ``body`` (``1. ...``, ``2. ...``)."""
    return re.findall(r"^(\d+)\. ", body, flags=re.M)


def test_key_recipe_names_real_places() -> None:
    body, _ = recipe("## Adding a scenario key (an engine key)")
    # the count it states is the number of its steps, one file each
    steps = numbered(body)
    assert steps == [str(i) for i in range(1, len(steps) + 1)]
    assert f"**{count(len(steps), 'file')}**" in body
    assert len(steps) == 6
    root = SRC / "ringnav"
    files = set(re.findall(r"`((?:scenarios|plants|batch|benchmark|core)/\w+\.py)`", body))
    assert {"scenarios/sections.py", "scenarios/engines.py", "scenarios/build.py"} <= files
    for file in sorted(files):
        assert (root / file).is_file(), file
    engines = importlib.import_module("ringnav.scenarios.engines")
    for name in ("SAMPLED", "FILIPPOV", "BENCHMARK", "REFERENCE", "LAW", "RELEVANCE"):
        assert hasattr(engines, name), name
    # the benchmark honours the whole disturbance section, as the recipe warns
    assert {k for k in engines.BENCHMARK.honours if k.startswith("disturbance.")} >= {
        "disturbance.kind",
        "disturbance.d1_amplitude",
    }
    assert hasattr(importlib.import_module("ringnav.plants.disturbances"), "Sinusoidal")
    coverage = (
        Path(__file__).resolve().parents[1] / "scenarios" / "test_engine_coverage.py"
    ).read_text()
    assert "\nCHANGES: " in coverage
    assert engines.coverage_table() in (DOC.parent / "ENGINES.md").read_text()
    build = importlib.import_module("ringnav.scenarios.build")
    assert hasattr(build, "build_disturbance")
