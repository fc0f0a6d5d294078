"""Without the optional extras: exit status 3, a core-only reproduction, and the hider itself.

In-process, an extra is hidden by setting its modules to ``None`` in
``sys.modules`` (then ``import`` raises ImportError, as when it is not installed).
In a subprocess, ``tests/core_only/sitecustomize.py`` hides them from start-up
(``RINGNAV_HIDE_EXTRAS``); ``make test-core`` runs the suite that way.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ringnav.cli import EXIT_MISSING_EXTRA, EXIT_USAGE, main

HIDER = Path(__file__).parent / "core_only"
EXPERIMENT = ("exp6", "exp6-matched", "exp7", "exp7-matched")
PHYSICS = "needs the optional extra: pip install 'ringnav[physics]'"


def _hide(monkeypatch: pytest.MonkeyPatch, top: str) -> None:
    """Make ``top`` and its submodules unimportable for this test."""
    for name in [m for m in sys.modules if m == top or m.startswith(f"{top}.")]:
        monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.setitem(sys.modules, top, None)


def _env(hide: str) -> dict[str, str]:
    path = os.pathsep.join([str(HIDER), *sys.path])
    return {**os.environ, "RINGNAV_HIDE_EXTRAS": hide, "PYTHONPATH": path, "MPLBACKEND": "Agg"}


@pytest.mark.parametrize(
    ("module", "args", "message"),
    [
        ("mujoco", ["run", "exp6"], f"plant.kind: 'mujoco' {PHYSICS}"),
        ("mujoco", ["benchmark", "--plant", "mujoco"], f"--plant: 'mujoco' {PHYSICS}"),
        (
            "pyarrow",
            ["sweep", "--example", "starts"],
            "sweep: 'pyarrow' needs the optional extra: pip install 'ringnav[sweep]'",
        ),
        (
            "rosbags",
            ["run", "fig2", "--bag", "BAG"],
            "bag: writing a ROS 2 bag needs the optional extra: pip install 'ringnav[ros]'",
        ),
    ],
)
def test_a_missing_extra_is_exit_3_and_one_line(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    module: str,
    args: list[str],
    message: str,
) -> None:
    _hide(monkeypatch, module)
    out = tmp_path / "out"
    argv = [str(tmp_path / "bag") if a == "BAG" else a for a in args]
    assert main([*argv, "--out", str(out)]) == EXIT_MISSING_EXTRA == 3
    assert capsys.readouterr().err.splitlines() == [f"ringnav: error: {message}"]
    assert list(tmp_path.iterdir()) == []  # refused before anything was written


def test_bad_input_stays_exit_2_without_the_extra(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A key the engine does not model is a usage error (2) even where the extra is missing."""
    _hide(monkeypatch, "mujoco")
    argv = ["run", "exp6", "--set", "disturbance.kind=sinusoid", "--out", str(tmp_path / "o")]
    assert main(argv) == EXIT_USAGE
    assert capsys.readouterr().err.startswith("ringnav: error: disturbance.kind:")


def test_the_hider_hides_every_module_of_every_extra() -> None:
    code = (
        "import importlib.util, sitecustomize\n"
        "mods = sorted({m for ms in sitecustomize.EXTRA_MODULES.values() for m in ms})\n"
        "print(sitecustomize.__file__)\n"
        "print([m for m in mods if importlib.util.find_spec(m) is not None])\n"
        "try:\n    import mujoco\nexcept ImportError:\n    print('ImportError')\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], env=_env("all"), capture_output=True, text=True, check=True
    )
    where, visible, imported = proc.stdout.splitlines()
    assert Path(where).parent == HIDER
    assert visible == "[]"
    assert imported == "ImportError"


@pytest.mark.skipif(
    bool(os.environ.get("RINGNAV_HIDE_EXTRAS")),
    reason="make test-core runs test_cli's reproduce smoke with the extras hidden already",
)
def test_reproduce_completes_core_only_and_says_what_it_skipped(tmp_path: Path) -> None:
    """`pip install ringnav && ringnav reproduce`: every extra hidden, the experiment skipped."""
    out = tmp_path / "rep"
    proc = subprocess.run(
        [sys.executable, "-m", "ringnav", "reproduce", "--out", str(out), "--set", "sim.t_final=1"],
        env=_env("all"),
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    skipped = f"{', '.join(EXPERIMENT)}: plant.kind: 'mujoco' {PHYSICS}"
    assert f"skipping {skipped}" in proc.stdout.splitlines()
    assert f"not reproduced: {skipped}" in proc.stdout.splitlines()
    report = (out / "report.md").read_text("utf-8")
    assert "**Incomplete run**: 4 paper scenario(s)" in report
    assert f"- {skipped}" in report
    ran = json.loads((out / "summary.json").read_text("utf-8"))
    scenarios = [k for k in ran if k not in ("units", "provenance")]
    assert scenarios == ["fig1", "fig2", "fig3", "fig4", "fig4-fair"]
    assert not any((out / name).exists() for name in EXPERIMENT)
    assert (out / "comparison.png").exists()
