"""A user disturbance function that raises or returns garbage: one line, exit 2, nothing written."""

from __future__ import annotations

from pathlib import Path

import pytest

from ringnav.cli import main

MODULE = """
def broken(t):
    if t >= 0.1:
        raise RuntimeError("sensor model failed")
    return (0.0, 0.0)


def wordy(t):
    return "windy"
"""


@pytest.mark.parametrize(
    ("attr", "says"),
    [
        ("broken", "raised RuntimeError: sensor model failed at t = 0.1"),
        ("wordy", "returned 'windy' at t = 0.0; must return two finite numbers"),
    ],
)
def test_bad_user_function_is_one_line_and_writes_nothing(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    attr: str,
    says: str,
) -> None:
    (tmp_path / "user_gusts_mod.py").write_text(MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    out = tmp_path / "out"
    argv = ["run", "fig2", "--set", "sim.t_final=0.3", "--out", str(out), "--quiet"]
    argv += [
        "--set",
        "disturbance.kind=function",
        "--set",
        f"disturbance.function=user_gusts_mod:{attr}",
    ]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("ringnav: error: disturbance.function: user_gusts_mod:"), err[0]
    assert says in err[0]
    assert not out.exists()
