"""Every ``--help`` describes its command and shows examples that work."""

from __future__ import annotations

import importlib.util
import shlex
from pathlib import Path

import pytest

from ringnav.benchmark import METHODS
from ringnav.cli import build_parser, main
from ringnav.cli.help import COMMANDS, MAIN_EXAMPLES, example_lines
from ringnav.cli.sweep import STUDIES

REPO = Path(__file__).resolve().parents[1]
#: What an example's ``# needs ringnav[X]`` comment asks for.
EXTRA_MODULES = {
    "ros": "rosbags",
    "ros2": "zenoh",
    "physics": "mujoco",
    "sweep": "pyarrow",
}


def _subcommands() -> dict[str, object]:
    parser = build_parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return dict(action.choices)  # type: ignore[arg-type]


def _examples() -> list[tuple[str, str]]:
    """(documented command, example line) of every help page, in the order shown."""
    blocks = [("ringnav", MAIN_EXAMPLES)] + [(n, ex) for n, (_, ex) in COMMANDS.items()]
    return [(name, raw) for name, block in blocks for raw in block.splitlines() if raw.strip()]


def test_every_subcommand_has_a_description_and_examples() -> None:
    subs = _subcommands()
    assert set(COMMANDS) == set(subs)
    for name, sub in subs.items():
        text = sub.format_help()  # type: ignore[attr-defined]
        description, examples = COMMANDS[name]
        assert description.splitlines()[0] in text, name
        assert "\nexamples:\n" in text, name
        assert all(line in text for line in examples.splitlines()), name
        assert len(example_lines(examples)) >= 2, name


def test_study_help_describes_every_study() -> None:
    text = _subcommands()["study"].format_help()  # type: ignore[attr-defined]
    for name, line in STUDIES.items():
        assert f"  {name:<18} {line}\n" in text
        assert 0 < len(line) <= 78


def test_every_example_parses() -> None:
    parser = build_parser()
    for name, raw in _examples():
        argv = shlex.split(raw, comments=True)
        assert argv[0] == "ringnav", raw
        if argv[1:] != ["benchmark", "--methods", "list"]:  # that one prints and exits
            args = parser.parse_args(argv[1:])
            assert name == "ringnav" or args.command in (name, "run"), raw


def _cheap(argv: list[str]) -> bool:
    """The examples this test runs: listings, replays, short runs and their GIFs."""
    return (
        argv[1] in ("run", "animate", "scenarios")
        or argv[1:3] == ["-v", "run"]
        or "--replay" in argv
        or argv[-1] == "list"
    )


def test_the_cheap_examples_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "docs").symlink_to(REPO / "docs")
    monkeypatch.chdir(tmp_path)
    ran = 0
    for _, raw in _examples():
        argv = shlex.split(raw, comments=True)
        needs = [x for x in EXTRA_MODULES if f"ringnav[{x}]" in raw or argv[1] == x]
        if not _cheap(argv) or any(
            importlib.util.find_spec(EXTRA_MODULES[x]) is None for x in needs
        ):
            continue
        if "run" in argv[1:3]:  # short: the examples show the options, not the horizon
            argv += ["--set", "sim.t_final=0.5", "--no-figures", "--quiet"]
        try:
            code = main(argv[1:])
        except SystemExit as exc:  # `--methods list` prints, like --version
            code = exc.code
        captured = capsys.readouterr()
        assert code == 0, f"{raw}: {captured.err}"
        ran += 1
    assert ran >= 12
    assert (tmp_path / "out/fig2-short/trail.gif").stat().st_size > 1000


def test_benchmark_methods_list_and_a_bad_name(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as done:
        main(["benchmark", "--methods", "list"])
    assert done.value.code == 0
    lines = capsys.readouterr().out.splitlines()
    assert [ln.split()[0] for ln in lines] == [m.name for m in METHODS]
    assert all(m.label in ln for m, ln in zip(METHODS, lines, strict=True))
    assert main(["benchmark", "--out", str(tmp_path), "--methods", "gvf,magic"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1
    assert f"unknown method 'magic'; methods are {', '.join(m.name for m in METHODS)}" in err


def test_the_readme_command_lines_parse() -> None:
    section = (REPO / "README.md").read_text().split("## Command line", 1)[1]
    block = section.split("```sh\n", 1)[1].split("```", 1)[0]
    lines = [ln for ln in block.splitlines() if ln.startswith("ringnav ")]
    assert len(lines) >= 8
    parser = build_parser()
    for line in lines:
        argv = shlex.split(line, comments=True)[1:]
        if argv not in (["benchmark", "--methods", "list"], ["study", "--help"]):
            assert parser.parse_args(argv).handler, line
