"""Fuzzing the command line in-process: scenarios, fleets, sweeps, studies and options.

The property: every call either exits 0 with consistent outputs (strict JSON
metrics, a time series with one row per sample), exits 1 with the same outputs
when the run diverged (``status = "diverged"``), or exits 2 with one line naming
what is wrong (3, with the extra to install, where ``exp6`` finds no MuJoCo).
Never a traceback, never a hang: the work is bounded by the estimate of
``ringnav.core.limits`` (the tests lower ``RINGNAV_MAX_STEPS`` and ``RINGNAV_MAX_RUNS``).

Covered: ``ringnav run`` of the single-robot and the fleet scenarios with random
``--set`` values (``[fleet]`` keys, ``sim.record_every``), ``ringnav sweep`` with
random axes (lane schedules among them), ``ringnav study fleet``, the ROS 2
command lines (up to the network: the session is replaced by one that refuses),
and every numeric, port and address option (``ringnav.drivers.options``).
"""

from __future__ import annotations

import importlib.util
import json
import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

import ringnav.drivers.options as opt
from ringnav.cli import main
from ringnav.core.errors import ConfigError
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
    monkeypatch.setenv("RINGNAV_MAX_RUNS", "64")  # sweeps and studies: a few runs at most


@settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    name=st.sampled_from(["fig2", "fig3", "fig4", "lane-change", "exit", "exp6", "fig1"]),
    sets=assignments,
)
@example(name="fig2", sets=[("reference.kind", "[]")])  # was a TypeError traceback
@example(name="exp6", sets=[("reference.eps", "1e308")])  # was an overflow warning in the law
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


def _one_line(code: int, err: str) -> str:
    """The one error line of exit 2 or 3 (3 only for a missing optional extra)."""
    event(f"exit {code}")
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert ONE_LINE.match(lines[0]), err
    assert (code == 3) == ("needs the optional extra: pip install" in lines[0]), err
    return lines[0]


# -- fleets --------------------------------------------------------------------------------

FLEET_KEYS = sorted(f"fleet.{k}" for k in SCHEMA["fleet"])
fleet_values = st.sampled_from(
    [
        "0", "1", "2", "3", "50", "1000000", "-1", "0.5", "1e9", "1e300", "-1e9", "nan",
        "[]", "[[0, 0, 0]]", "[[3, 0, 0], [3, 0, 0]]", "[[2, 0, 'pi/2'], [-2, 0, 0]]",
        "[0.6, 0.6]", "[1e9, 2e9]", "[-1, 1, -1, 1]", "[3.14159, 3.14159]", "[1, 2, 3]",
        "'annulus'", "'box'", "'gaps'", "'all'", "true", "false", "'x'",
    ]
)  # fmt: skip
fleet_assignment = st.sampled_from(FLEET_KEYS).flatmap(
    lambda key: st.tuples(st.just(key), st.one_of(_plausible(key), fleet_values))
)


def _check_fleet(code: int, err: str, out: Path) -> None:
    if code in (2, 3):
        _one_line(code, err)
        return
    event(f"exit {code}")
    assert code in (0, 1), (code, err)
    assert "Traceback" not in err
    metrics = json.loads(
        (out / "metrics.json").read_text(),
        parse_constant=lambda c: pytest.fail(f"metrics.json holds {c}, not strict JSON"),
    )
    assert (metrics["status"] == "ok") == (code == 0), metrics["status"]
    rows = (out / "fleet.csv").read_text().splitlines()
    assert len(rows) >= 2
    assert len({len(r.split(",")) for r in rows}) == 1
    robots = sorted(out.glob("robot_*.csv"))
    assert len(robots) == metrics["n_robots"]


@settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    name=st.sampled_from(["fleet-splay", "fleet-merge", "fleet-50", "fleet-study"]),
    sets=st.lists(fleet_assignment, max_size=3),
)
def test_fleet_run_exits_0_with_outputs_or_2_with_one_line(
    name: str,
    sets: list[tuple[str, str]],
    tmp_path_factory: pytest.TempPathFactory,
    capsys: pytest.CaptureFixture[str],
    bounded: None,
) -> None:
    out = tmp_path_factory.mktemp("fleet") / "out"
    argv = ["run", name, "--set", "sim.t_final=0.1", "--out", str(out), "--no-figures", "--quiet"]
    for key, value in sets:
        argv += ["--set", f"{key}={value}"]
    capsys.readouterr()
    code = main(argv)
    _check_fleet(code, capsys.readouterr().err, out)


@settings(
    max_examples=10,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    episodes=st.sampled_from(["1", "2", "1", "0", "-1", "1e9", "x", "2.5"]),
    sizes=st.sampled_from(["2", "2,3", "2", "2,2", "0", "1", "2,,3", "", "51", "1000000", "a"]),
    base=st.sampled_from([None, None, "fleet-splay", "fleet-merge", "fig2", "nope"]),
)
def test_study_fleet_exits_0_or_2_with_one_line(
    episodes: str,
    sizes: str,
    base: str | None,
    tmp_path_factory: pytest.TempPathFactory,
    capsys: pytest.CaptureFixture[str],
    bounded: None,
) -> None:
    pytest.importorskip("pyarrow")
    out = tmp_path_factory.mktemp("study") / "out"
    argv = ["study", "fleet", "--out", str(out), "--quick", "--quiet", f"--episodes={episodes}"]
    argv += [f"--n={sizes}", *(["--base", base] if base else [])]
    capsys.readouterr()
    code = main(argv)
    err = capsys.readouterr().err
    if code in (2, 3):
        _one_line(code, err)
        return
    event("study written")
    assert code == 0, err
    assert "Traceback" not in err
    assert (out / "fleet_study.csv").is_file()


# -- sim.record_every ----------------------------------------------------------------------


#: ``sim.record_every``: valid, zero, negative, beyond int64, not an integer.
RECORD_EVERY = [
    "1", "3", "0", "-1", "1000000", "100000000000000000000", str(2**63), str(2**63 - 1),
    "1e20", "2.5", "'3'", "true", "nan",
]  # fmt: skip


@settings(
    max_examples=15,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    name=st.sampled_from(["fig2", "fig3", "lane-change", "fleet-splay", "exp6"]),
    every=st.sampled_from(RECORD_EVERY),
    method=st.sampled_from([None, "'filippov'", "'rk4'"]),
)
def test_record_every_exits_0_with_outputs_or_2_with_one_line(
    name: str,
    every: str,
    method: str | None,
    tmp_path_factory: pytest.TempPathFactory,
    capsys: pytest.CaptureFixture[str],
    bounded: None,
) -> None:
    out = tmp_path_factory.mktemp("every") / "out"
    argv = ["run", name, "--set", "sim.t_final=0.1", "--set", f"sim.record_every={every}"]
    argv += [*(["--set", f"sim.method={method}"] if method else []), "--out", str(out)]
    capsys.readouterr()
    code = main([*argv, "--no-figures", "--quiet"])
    err = capsys.readouterr().err
    if name.startswith("fleet"):
        _check_fleet(code, err, out)
    else:
        _check(code, err, out)


# -- sweeps whose axes are lane schedules --------------------------------------------------

schedules = st.sampled_from(
    [
        "[]", "[[0.02, 2.4]]", "[[0.02, 1.5], [0.04, 2.5]]", "[[0.02, -1]]", "[[0.02, 0]]",
        "[[-1, 2.4]]", "[[1e300, 2.4]]", "[[0.02, 1e300]]", "[[0.04, 2.0], [0.02, 2.5]]",
        "[[0.02, 2.4, 3]]", "[2.4]", "'x'", "[[0.01, 2.1], [0.02, 2.2], [0.03, 2.3], "
        "[0.04, 2.4], [0.05, 2.5]]",
    ]
)  # fmt: skip


@st.composite
def lane_sweep_specs(draw: Any) -> str:
    base = draw(st.sampled_from(["lane-change", "fig2", "fleet-splay"]))
    lines = ["[sweep]", f'base = "{base}"', 'set = ["sim.t_final=0.05"]']
    table = draw(st.sampled_from(["grid", "random"]))
    lines.append(f"[{table}]")
    values = ", ".join(draw(st.lists(schedules, min_size=0, max_size=3)))
    if table == "random":
        lines.append(f"n = {draw(st.sampled_from([1, 3, 0]))}")
        lines.append(f'"maneuver.lanes" = {{dist = "choice", values = [{values}]}}')
    else:
        lines.append(f'"maneuver.lanes" = {{values = [{values}]}}')
        if draw(st.booleans()):
            lines.append('"maneuver.lane_change_time" = {values = [0.01, 2.0]}')
    return "\n".join(lines) + "\n"


@settings(
    max_examples=15,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(text=lane_sweep_specs())
def test_lane_schedule_sweep_exits_0_with_results_or_2_with_one_line(
    text: str,
    tmp_path_factory: pytest.TempPathFactory,
    capsys: pytest.CaptureFixture[str],
    bounded: None,
) -> None:
    pytest.importorskip("pyarrow")
    tmp = tmp_path_factory.mktemp("lanes")
    spec = tmp / "spec.toml"
    spec.write_text(text)
    out = tmp / "out"
    capsys.readouterr()
    code = main(["sweep", str(spec), "--out", str(out), "--quiet", "--workers", "1"])
    _check(code, capsys.readouterr().err, out, sweep=True)


# -- numeric, port and address options -----------------------------------------------------

option_texts = st.one_of(
    st.sampled_from(
        [
            "0", "1", "2", "-1", "0.5", "10", "20", "100", "101", "2000", "2001", "65535",
            "65536", "232", "233", "1e308", "-1e308", "1e-300", "nan", "inf", "-inf", "",
            " ", "abc", "1e20", "1_000", "0x10", "1e3", "2.0", "9" * 400, "1\n2",
        ]
    ),
    st.floats().map(repr),
    st.integers(min_value=-(10**30), max_value=10**30).map(str),
)  # fmt: skip
address_texts = st.sampled_from(
    [
        "", " ", "127.0.0.1", "localhost", "0.0.0.0", "999.1.1.1", "1.2.3", "::1",
        "a b", "x" * 300, "127.0.0.1\n", "tcp/127.0.0.1:7447", "tcp/127.0.0.1:0",
        "tcp/127.0.0.1:99999", "tcp/:7447", "tcp/[::1]:7447", "udp/localhost:7447",
        "unixsock-stream/", "tcp://127.0.0.1:1", "tcp://127.0.0.1", "127.0.0.1:8786",
        "ws://localhost:0", "inproc://x", "7447",
    ]
)  # fmt: skip


def _mostly(valid: list[str], hostile: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    """Valid values half the time, so that the command goes on past its options."""
    return st.one_of(st.sampled_from(valid), hostile)


def _accepted(check: Callable[[str], object], text: str) -> bool:
    try:
        check(text)
    except opt.Refused:
        return False
    return True


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 6-sample run folder for ``ringnav animate``."""
    out = tmp_path_factory.mktemp("tiny") / "run"
    argv = ["run", "fig2", "--set", "sim.t_final=0.05", "--out", str(out), "--no-figures"]
    assert main([*argv, "--quiet"]) == 0
    return out


@settings(
    max_examples=20,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    options=st.lists(
        st.tuples(
            st.sampled_from(["--fps", "--max-frames", "--duration", "--trail"]), option_texts
        ),
        min_size=1,
        max_size=3,
    )
)
def test_animate_options_exit_0_or_2_with_one_line(
    options: list[tuple[str, str]],
    tiny_run: Path,
    tmp_path_factory: pytest.TempPathFactory,
    capsys: pytest.CaptureFixture[str],
) -> None:
    gif = tmp_path_factory.mktemp("gif") / "a.gif"
    argv = ["animate", str(tiny_run), "--out", str(gif), "--quiet"]
    capsys.readouterr()
    code = main(argv + [f"{flag}={text}" for flag, text in options])
    err = capsys.readouterr().err
    checks = {"--fps": opt.FPS, "--max-frames": opt.MAX_FRAMES}
    checks |= {"--duration": opt.GIF_DURATION, "--trail": opt.TRAIL}
    valid = all(_accepted(checks[flag], text) for flag, text in options)
    if code == 2:
        assert not valid, _one_line(code, err)  # what the option allows, the GIF can take
        _one_line(code, err)
        return
    assert code == 0, err
    assert valid
    assert gif.is_file()


class _NoBokeh(ConfigError):
    """Raised where the explorer would import Bokeh and start serving."""


@settings(
    max_examples=15,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    port=_mostly(["0", "5006", "65535"], option_texts),
    address=_mostly(["127.0.0.1", "localhost"], address_texts),
)
def test_explore_options_are_refused_in_one_line_before_serving(
    port: str,
    address: str,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    import ringnav.explore.serve as serve

    def stop(*args: Any, **kwargs: Any) -> None:
        raise _NoBokeh("explore", "stopped by the test before serving")

    monkeypatch.setattr(serve, "require_extra", stop)
    capsys.readouterr()
    code = main(["explore", "fig2", "--no-browser", f"--port={port}", f"--address={address}"])
    line = _one_line(code, capsys.readouterr().err)
    valid = _accepted(opt.EXPLORE_PORT, port) and _accepted(opt.EXPLORE_ADDRESS, address)
    event("valid options" if valid else "refused options")
    if valid:  # then only the bind may refuse them (a port in use, below 1024, no such host)
        assert line.endswith("stopped by the test before serving") or "cannot listen" in line
    else:
        assert line.startswith(("ringnav: error: --port: ", "ringnav: error: --address: "))


@settings(
    max_examples=20,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    replay=_mostly(["0", "5", "120"], option_texts),
    workers=_mostly(["1", "2", "256"], option_texts),
    scheduler=st.one_of(st.none(), address_texts),
)
def test_sweep_options_exit_0_or_2_with_one_line(
    replay: str,
    workers: str,
    scheduler: str | None,
    tmp_path_factory: pytest.TempPathFactory,
    capsys: pytest.CaptureFixture[str],
) -> None:
    out = tmp_path_factory.mktemp("replay") / "out"
    argv = ["sweep", "--example", "starts", "--out", str(out), f"--replay={replay}"]
    argv += [
        f"--workers={workers}",
        *([f"--scheduler={scheduler}"] if scheduler is not None else []),
    ]
    capsys.readouterr()
    code = main(argv)  # --replay prints a command and exits before any worker starts
    captured = capsys.readouterr()
    if code == 2:
        _one_line(code, captured.err)
        return
    event("replayed")
    assert code == 0, captured.err
    assert captured.out.startswith("ringnav run ")
    assert not out.exists()


# -- the ROS 2 command lines, up to the network --------------------------------------------


class _NoNetwork(ConfigError):
    """Raised where a ROS 2 command would open its session."""


ROS2_OPTIONS: dict[str, tuple[Callable[[str], object], st.SearchStrategy[str]]] = {
    "--domain": (opt.DOMAIN, option_texts),
    "--depth": (opt.DEPTH, option_texts),
    "--duration": (opt.DURATION, option_texts),
    "--live": (opt.LIVE_PORT, option_texts),
    "--connect": (opt.CONNECT, address_texts),
    "--listen": (opt.LISTEN, address_texts),
}
NODE_OPTIONS = {
    **ROS2_OPTIONS,
    "--path-seconds": (opt.PATH_SECONDS, option_texts),
    "--odom-wait": (opt.ODOM_WAIT, option_texts),
}
ROBOT_OPTIONS = {**ROS2_OPTIONS, "--cmd-vel-timeout": (opt.CMD_VEL_TIMEOUT, option_texts)}
#: Values each option allows (so that most command lines reach the network).
ROS2_VALID = {
    "--domain": ["0", "232"], "--depth": ["1", "10000"], "--duration": ["0.5", "1e9"],
    "--live": ["0", "8765"], "--connect": ["tcp/localhost:7447", "tcp/[::1]:1"],
    "--listen": ["tcp/127.0.0.1:0", "udp/localhost:7447"], "--path-seconds": ["1e-9", "60"],
    "--odom-wait": ["0.1", "1e9"], "--cmd-vel-timeout": ["0.5", "60"],
}  # fmt: skip


@st.composite
def ros2_command_lines(draw: Any) -> tuple[list[str], bool]:
    """A ``ringnav ros2`` or ``ros2-robot`` command line, and whether every option is valid."""
    robot = draw(st.booleans())
    table = ROBOT_OPTIONS if robot else NODE_OPTIONS
    argv = ["ros2-robot", "exp6", "--set", "plant.kind=kinematic"] if robot else ["ros2", "exp6"]
    valid = True
    for flag in draw(st.lists(st.sampled_from(sorted(table)), max_size=4, unique=True)):
        check, texts = table[flag]
        text = draw(st.one_of(st.sampled_from(ROS2_VALID[flag]), texts))
        argv.append(f"{flag}={text}")
        valid = valid and _accepted(check, text)
    argv += ["--transport", draw(st.sampled_from(["auto", "zenoh", "rclpy"])), "--quiet"]
    return argv, valid


@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(line=ros2_command_lines())
def test_ros2_command_lines_are_refused_in_one_line_or_reach_the_network(
    line: tuple[list[str], bool],
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """What the options allow, the node, the robot and the transport accept."""
    import ringnav.ros2.rclpy_session as rclpy_session
    import ringnav.ros2.transport as transport

    class NoSession:
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            raise _NoNetwork("ros2.transport", "stopped by the test before the network")

    monkeypatch.setattr(transport, "Ros2Session", NoSession)
    monkeypatch.setattr(rclpy_session, "RclpySession", NoSession)
    argv, valid = line
    capsys.readouterr()
    code = main(argv)
    error = _one_line(code, capsys.readouterr().err)
    if code == 3:
        return
    reached = error.endswith("stopped by the test before the network")
    event("reached the network" if reached else "refused")
    endpoints = any(a.startswith(("--connect", "--listen")) for a in argv)
    if valid and not ("rclpy" in argv and endpoints):  # rclpy takes no Zenoh endpoints
        assert reached, (argv, error)
    if not valid:
        assert not reached, (argv, error)
