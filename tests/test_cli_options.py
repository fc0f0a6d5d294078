"""The checks of the command-line options that take a number, an address or an endpoint.

Every such option of every subcommand is parsed by a validator of
:mod:`ringnav.drivers.options`: a value outside what the option drives is one line
naming the option, the value and the range with its unit, exit 2, before the
command does anything (the ROS 2 commands never reach the network).
"""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ringnav.cli import build_parser, main
from ringnav.core.errors import ConfigError
from ringnav.drivers.options import (
    FPS,
    MAX_FRAMES,
    Address,
    Number,
    number,
    option_table,
    validated,
)

DOC = Path(__file__).resolve().parents[1] / "docs" / "RELIABILITY.md"
#: Options that name a number, a port or an address by their metavar or their name.
_NUMERIC_METAVARS = {"PORT", "ADDRESS", "ENDPOINT", "HZ", "ROW"}
_ADDRESS_DEST = re.compile(r"^(port|address|scheduler|connect|listen|domain|live)$")


def _checks() -> list[tuple[str, argparse.Action]]:
    return validated(build_parser())


def test_no_option_parses_a_bare_int_or_float() -> None:
    bare = [
        (command, action.option_strings)
        for command, action in _checks()
        if action.type in (int, float)
    ]
    assert not bare, f"give these a ringnav.drivers.options validator: {bare}"


def test_every_port_address_and_endpoint_is_checked() -> None:
    for command, action in _checks():
        named = action.metavar in _NUMERIC_METAVARS or _ADDRESS_DEST.match(action.dest)
        if named and action.option_strings:
            assert isinstance(action.type, Number | Address), (command, action.option_strings)


def test_the_reliability_doc_lists_every_checked_option() -> None:
    table = option_table(build_parser())
    assert table in DOC.read_text("utf-8"), (
        "regenerate the table in docs/RELIABILITY.md: "
        "python -c 'from ringnav.cli import build_parser; "
        "from ringnav.drivers.options import option_table; print(option_table(build_parser()))'"
    )
    for flag in ("--fps", "--path-seconds", "--address", "--connect", "--workers", "--port"):
        assert f"| `{flag}` |" in table


def test_messages_name_the_option_the_value_and_the_range() -> None:
    with pytest.raises(ConfigError) as exc:
        FPS.parse("1e308")
    assert str(exc.value) == (
        "--fps: 1e+308 is out of range; must be a number of frames per second in [0.01, 100]"
    )
    with pytest.raises(ConfigError, match=r"^--fps: 'nan' is not finite; must be a number of"):
        FPS.parse("nan")
    with pytest.raises(ConfigError, match=r"^--fps: 'fast' is not a number; must be"):
        FPS.parse("fast")
    with pytest.raises(ConfigError, match=r"^--max-frames: '2.5' is not an integer; "):
        MAX_FRAMES.parse("2.5")
    assert MAX_FRAMES.parse("1e3") == 1000
    assert isinstance(MAX_FRAMES.parse("1e3"), int)
    seconds = number("--wait", 0, 10, "seconds", above=True)
    with pytest.raises(ConfigError, match=r"must be a number of seconds in \(0, 10\]"):
        seconds.parse("0")
    rate = number("--rate", 1, 5, "Hz", special=(0.0,), note="0 = every sample")
    assert rate.parse("0") == 0.0
    with pytest.raises(ConfigError, match=r"must be 0 or a number of Hz in \[1, 5\] \(0 = every"):
        rate.parse("0.5")


@given(text=st.one_of(st.text(max_size=30), st.floats().map(repr), st.integers().map(str)))
def test_a_number_is_in_range_or_refused_in_one_line(text: str) -> None:
    for check in (FPS, MAX_FRAMES):
        try:
            value = check.parse(text)
        except ConfigError as exc:
            line = str(exc)
            assert "\n" not in line
            assert line.startswith(f"{check.option}: ")
            assert line.endswith(f"must be {check.allowed}")
            continue
        assert math.isfinite(value)
        assert check.lo <= value <= check.hi
        assert not check.integer or isinstance(value, int)


@pytest.mark.parametrize(
    ("argv", "line"),
    [
        (
            ["ros2", "exp6-matched", "--path-seconds", "1e20"],
            "--path-seconds: 1e+20 is out of range; must be a number of seconds in (0, 60]",
        ),
        (
            ["animate", "no-such-run", "--fps", "1e308"],
            "--fps: 1e+308 is out of range; must be a number of frames per second in [0.01, 100]",
        ),
        (
            ["explore", "--address", ""],
            "--address: '' is empty; must be an IPv4 address or host name, e.g. 127.0.0.1",
        ),
        (
            ["ros2-robot", "exp6", "--cmd-vel-timeout", "inf"],
            "--cmd-vel-timeout: 'inf' is not finite; must be a number of seconds in (0, 60]",
        ),
        (
            ["sweep", "--example", "starts", "--out", "o", "--workers", "100000"],
            "--workers: 100000 is out of range; must be an integer number of worker processes "
            "in [1, 256]",
        ),
        (
            ["sweep", "--example", "starts", "--out", "o", "--scheduler", "tcp://"],
            "--scheduler: 'tcp://' has no :PORT; must be a Dask scheduler address "
            "[PROTO://]HOST:PORT (tcp, tls, ws, wss, ucx; port in [1, 65535]), e.g. tcp://host:8786",
        ),
        (
            ["ros2", "exp6", "--listen", "tcp/127.0.0.1:99999"],
            "--listen: 'tcp/127.0.0.1:99999' port '99999' is not in [0, 65535]; must be a Zenoh "
            "endpoint PROTO/HOST:PORT (tcp, udp, tls, quic; port in [0, 65535]) or "
            "unixsock-stream/PATH, e.g. tcp/127.0.0.1:7447",
        ),
        (
            ["run", "fig2", "--out", "o", "--bag-rate", "1e-300"],
            "--bag-rate: 1e-300 is out of range; must be 0 or a number of Hz in [0.001, 1e6] "
            "(0 = every control sample)",
        ),
    ],
)
def test_the_command_refuses_before_doing_anything(
    argv: list[str], line: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = [str(tmp_path / a) if a in ("o", "no-such-run") else a for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr()
    assert err.err == f"ringnav: error: {line}\n"
    assert err.out == ""
    assert not (tmp_path / "o").exists()


def test_ros_domain_id_is_checked_like_domain(monkeypatch: pytest.MonkeyPatch) -> None:
    from ringnav.cli.ros2 import _domain_default

    monkeypatch.setenv("ROS_DOMAIN_ID", "7")
    assert _domain_default() == 7
    for bad in ("x", "233", "1e30", "-1"):
        monkeypatch.setenv("ROS_DOMAIN_ID", bad)
        with pytest.raises(ConfigError, match=r"^ROS_DOMAIN_ID: .* must be a ROS domain id in"):
            _domain_default()


def test_the_explorer_checks_its_library_arguments_the_same_way() -> None:
    from ringnav.explore.serve import _check_port

    with pytest.raises(ConfigError, match=r"^--port: 70000 is out of range; must be a TCP port"):
        _check_port("127.0.0.1", 70000)
    with pytest.raises(ConfigError, match=r"^--port: True is not a number"):
        _check_port("127.0.0.1", True)
    with pytest.raises(ConfigError, match=r"^--address: '' is empty"):
        _check_port("", 0)
