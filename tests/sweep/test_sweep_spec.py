"""The pure parts of sweeps, without pyarrow: spec parsing, validation, size limits, the
fingerprint, the shipped examples and `--replay` (the sweep extra only writes the results)."""

from __future__ import annotations

import tomllib
import tracemalloc
from pathlib import Path

import pytest
from specs import SPEC

from ringnav.cli import main
from ringnav.core.errors import ConfigError
from ringnav.sweep.fingerprint import base_files as fingerprint_files
from ringnav.sweep.spec import example_names, example_text, load_example, load_spec, parse_spec


def _spec(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ('[sweep]\nbase = "fig2"\n[grid]\n"robot.x0" = {start = 0, stop = 1}\n', "num"),
        (
            '[sweep]\nbase = "fig2"\n[grid]\n"sim.method" = {values = ["filippov"]}\n',
            "cannot be swept",
        ),
        (
            '[sweep]\nbase = "lane-change"\n[grid]\n'
            '"maneuver.lanes" = {start = 1, stop = 2, num = 2}\n',
            r"grid\.maneuver\.lanes: a schedule is varied with \{values",
        ),
        (
            '[sweep]\nbase = "lane-change"\n[random]\nn = 2\n'
            '"maneuver.lanes" = {dist = "uniform", low = 1, high = 2}\n',
            r"random\.maneuver\.lanes\.dist: a schedule is drawn with dist = 'choice' only",
        ),
        ('[sweep]\nbase = "fig2"\n[random]\nn = 2\n"robot.x0" = {dist = "beta"}\n', "dist"),
        ('[sweep]\nbase = "fig2"\n', "varies nothing"),
        ('[sweep]\nbase = "nope"\n[grid]\n"robot.x0" = {values = [1.0]}\n', "unknown scenario"),
        ('[sweep]\nbase = "fig2"\nseed = -1\n[grid]\n"robot.x0" = {values = [1.0]}\n', "seed"),
        ('[sweep]\nbase="fig2"\n[random]\n"robot.x0" = {dist="uniform", low=0, high=1}\n', "n"),
    ],
)
def test_bad_specs(text: str, match: str) -> None:

    with pytest.raises(ConfigError, match=match):
        parse_spec(tomllib.loads(text))


def test_cli_bad_spec_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = _spec(tmp_path, '[sweep]\nbase = "fig2"\n[grid]\n"robot.x0" = {start=0}\n')
    assert main(["sweep", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith("ringnav: error: grid.robot.x0")


@pytest.mark.parametrize("name", example_names())
def test_every_shipped_example_is_a_valid_sweep(name: str) -> None:
    spec = load_example(name)
    spec.check(spec.scenario())  # what `ringnav sweep --example NAME` checks before running
    assert spec.size > 1
    assert f"ringnav sweep --example {name} --out " in example_text(name)


def test_examples_are_listed_and_replay_from_the_cli(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert example_names() == ["sign-dt", "starts"]
    assert main(["sweep", "--examples"]) == 0
    listing = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in listing[:-1]] == example_names()
    assert listing[0].startswith("sign-dt  Fig. 3 (disturbed): explicit vs implicit sign")
    spec = load_example("starts")
    assert (spec.size, spec.pure_grid) == (21 * 21 * 2, True)
    out = tmp_path / "starts"
    assert main(["sweep", "--example", "starts", "--out", str(out), "--replay", "100"]) == 0
    command = capsys.readouterr().out.strip()
    assert command.startswith("ringnav run fig2 --set sim.t_final=10 --set robot.x0=-4.8 ")
    assert command.endswith(f"--out {out / 'run-100'}")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--example", "nope", "--out", "o"], "--example: unknown example 'nope'; one of sign-dt"),
        (["--out", "o"], "spec: give a spec file or --example NAME, got neither"),
        (["s.toml", "--example", "starts", "--out", "o"], "spec: give a spec file or --example"),
        (["--example", "starts"], "--out: is required"),
    ],
)
def test_example_usage_errors_are_one_line(
    capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    assert main(["sweep", *args]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1
    assert err[0].startswith(f"ringnav: error: {message}")


def test_sim_keys_cannot_be_drawn_from_a_distribution() -> None:
    doc = {
        "sweep": {"base": "fig2"},
        "random": {"n": 3, "sim.dt": {"dist": "uniform", "low": 0.001, "high": 0.002}},
    }
    with pytest.raises(ConfigError, match=r"sim\.dt: .*\[grid\]"):
        parse_spec(doc)


def test_fingerprint_follows_the_package_version(
    sweep: tuple[Path, Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    from ringnav.sweep import fingerprint

    spec = load_spec(sweep[0])
    before = spec.fingerprint()
    monkeypatch.setattr(fingerprint, "__version__", "99.0")
    assert spec.fingerprint() != before


def test_fingerprint_covers_every_file_the_base_inherits_from(tmp_path: Path) -> None:
    (tmp_path / "parent.toml").write_text('[scenario]\nbase = "fig2"\n[sim]\nt_final = 0.5\n')
    (tmp_path / "child.toml").write_text('[scenario]\nbase = "parent.toml"\n')
    (tmp_path / "spec.toml").write_text(SPEC.replace("base.toml", "child.toml"))
    spec = load_spec(tmp_path / "spec.toml")
    sources = [s for s, _ in fingerprint_files(spec.base)]
    assert sources == [str(tmp_path / "child.toml"), str(tmp_path / "parent.toml"), "bundled:fig2"]
    before = spec.fingerprint()
    (tmp_path / "parent.toml").write_text(
        '[scenario]\nbase = "fig2"\n[sim]\nt_final = 0.5  # same value, new text\n'
    )
    assert spec.fingerprint() != before


@pytest.mark.parametrize(
    ("grid", "field"),
    [
        ('"robot.x0" = {start = -2, stop = 2, num = 1000000000}', "grid.robot.x0.num"),
        # an axis is bounded by itself: with an empty axis after it the sweep has 0 runs,
        # and the 1e9 points were once made (8 GB) before that axis was read
        (
            '"robot.x0" = {start = -2, stop = 2, num = 1000000000}\n"robot.y0" = {values = []}',
            "grid.robot.x0.num",
        ),
        (
            '"robot.x0" = {start = -2, stop = 2, num = 100000}\n'
            '"robot.y0" = {start = -2, stop = 2, num = 100000}\n'
            '"controller.k1" = {start = 1, stop = 2, num = 100000}\n'
            '"controller.k2" = {start = 1, stop = 2, num = 100000}\n'
            '[random]\nn = 1000000000000\n"robot.theta0" = {dist = "uniform", low = -3, high = 3}',
            "random.n",
        ),
    ],
)
def test_huge_sweeps_are_refused_before_anything_is_allocated(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], grid: str, field: str
) -> None:
    spec = tmp_path / "huge.toml"
    spec.write_text(f'[sweep]\nbase = "fig2"\nset = ["sim.t_final=1"]\n[grid]\n{grid}\n')
    tracemalloc.start()  # numpy reports its arrays to tracemalloc
    try:
        assert main(["sweep", str(spec), "--out", str(tmp_path / "o")]) == 2
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 64 * 2**20
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith(f"ringnav: error: {field}: the sweep has ")
    assert "RINGNAV_MAX_RUNS" in err[0]
    assert not (tmp_path / "o").exists()


def test_random_tables_of_a_chunk_are_bounded(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "tables.toml"
    spec.write_text(
        '[sweep]\nbase = "fig2"\nchunk_size = 1000\n'
        'set = ["sim.t_final=10", "disturbance.kind=random", "disturbance.hold=1e-6"]\n'
        '[grid]\n"robot.x0" = {start = -2, stop = 2, num = 1000}\n'
    )
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("ringnav: error: disturbance.hold: ")
    assert "sweep.chunk_size" in err


def test_a_spec_that_is_not_utf8_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "latin1.toml"
    spec.write_bytes(b'[sweep]\nbase = "\xff\xfe"\n')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"ringnav: error: spec: {spec} is not UTF-8 text (byte 16)"]
