"""The command-line options that take a number, an address or an endpoint: one check each.

Every such option of every ``ringnav`` subcommand is parsed by a validator made
here (:func:`number`, :func:`host`, :func:`zenoh_endpoint`,
:func:`dask_address`) and given to argparse as its ``type=``. A value outside
what the option drives is refused like a scenario key: one line naming the
option, the value and the allowed range with its unit
(``--fps: 1e+308 is out of range; must be a number of frames per second in
[0.01, 100]``), exit 2. argparse would turn a ``ValueError`` into its own usage
message, so the validators raise :class:`Refused`, which carries the
:class:`~ringnav.core.errors.ConfigError` past argparse to :func:`ringnav.cli.main`.

:func:`option_table` lists every validated option of a parser with its unit and
range: the "Command-line options" table of docs/RELIABILITY.md.
"""

from __future__ import annotations

import argparse
import ipaddress
import math
import re
from dataclasses import dataclass
from typing import Any

from ringnav.core.errors import ConfigError

#: Longest time an option may ask to run, wait or draw, s (about 32 years): keeps
#: ``round(duration / dt)`` a finite count and every wait below threading.TIMEOUT_MAX.
LONGEST = 1e9
#: Longest value text repeated in a message (characters of its repr).
_SHOWN = 48


class Refused(Exception):
    """A command-line value refused by its option's check; ``error`` is the one line.

    Not a ``ValueError``: argparse lets it through (it would print its usage instead).
    """

    def __init__(self, error: ConfigError) -> None:
        super().__init__(str(error))
        self.error = error


def _quote(text: str) -> str:
    shown = repr(text)
    return shown if len(shown) <= _SHOWN else f"{shown[: _SHOWN - 4]}...{shown[0]}"


def _shown(x: float) -> str:
    """``100``, ``0.01``, ``1e9``: a bound as the table and the messages print it."""
    if float(x).is_integer() and abs(x) < 10**6:
        return str(int(x))
    return f"{x:g}".replace("e+0", "e").replace("e+", "e").replace("e-0", "e-")


@dataclass(frozen=True, slots=True, kw_only=True)
class Number:
    """A numeric option: a finite number (or integer) in ``[lo, hi]`` (``(lo, hi]``).

    Attributes
    ----------
    option : str
        The flag (``--fps``), or the variable (``ROS_DOMAIN_ID``), that messages name.
    lo, hi : float
        The range; ``hi`` is what the option drives can take (a frame delay of at
        least 10 ms, a port, a deque that fits).
    unit : str
        What the number counts, plural (``frames per second``, ``seconds``).
    integer : bool
        Only integers (``10``, or ``1e3`` written as a float).
    above : bool
        ``lo`` itself is refused: the range is ``(lo, hi]``.
    special : tuple of float
        Values allowed outside the range (``0`` = every control sample).
    note : str
        What the special values or the ends mean, for the message and the table.
    what : str
        The noun phrase of the message instead of ``a number of {unit}``.
    why : str
        What sets the bounds, for the table of docs/RELIABILITY.md.
    """

    option: str
    lo: float
    hi: float
    unit: str
    integer: bool = False
    above: bool = False
    special: tuple[float, ...] = ()
    note: str = ""
    what: str = ""
    why: str = ""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lo) and math.isfinite(self.hi) and self.lo < self.hi):
            raise ConfigError(self.option, f"needs a range lo < hi, got {self.lo}, {self.hi}")

    @property
    def interval(self) -> str:
        """``[0.01, 100]`` or ``(0, 1e9]``."""
        return f"{'(' if self.above else '['}{_shown(self.lo)}, {_shown(self.hi)}]"

    @property
    def range(self) -> str:
        """The interval and the special values: ``[0.01, 100]``, ``0 or [0.001, 1e6]``."""
        return " or ".join([*(_shown(v) for v in self.special), self.interval])

    @property
    def allowed(self) -> str:
        """What the message says the option must be."""
        kind = self.what or (
            f"an integer number of {self.unit}" if self.integer else f"a number of {self.unit}"
        )
        specials = "".join(f"{_shown(v)} or " for v in self.special)
        return f"{specials}{kind} in {self.interval}" + (f" ({self.note})" if self.note else "")

    def parse(self, text: str, field: str | None = None) -> float | int:
        """The value of ``text``, or :class:`ConfigError` naming ``field`` (default the option)."""
        name = field or self.option
        return self.check(self._read(text.strip(), name), name)

    def check(self, value: float | int, field: str | None = None) -> float | int:
        """``value`` (a number a library caller gave) if allowed, else :class:`ConfigError`."""
        name = field or self.option
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(name, f"{value!r} is not a number; must be {self.allowed}")
        if not math.isfinite(value):
            raise ConfigError(name, f"{value!r} is not finite; must be {self.allowed}")
        if self.integer and not isinstance(value, int):
            raise ConfigError(name, f"{value!r} is not an integer; must be {self.allowed}")
        if value in self.special:
            return value
        if not (self.lo < value if self.above else self.lo <= value) or not value <= self.hi:
            raise ConfigError(name, f"{value!r} is out of range; must be {self.allowed}")
        return value

    def _read(self, text: str, name: str) -> float | int:
        kind = "an integer" if self.integer else "a number"
        if len(text) > 100:
            raise ConfigError(name, f"{_quote(text)} is not {kind}; must be {self.allowed}")
        try:
            value: float | int = int(text) if self.integer else float(text)
        except ValueError:
            try:
                value = float(text)
            except ValueError:
                raise ConfigError(
                    name, f"{_quote(text)} is not {kind}; must be {self.allowed}"
                ) from None
        if not math.isfinite(value):
            raise ConfigError(name, f"{text!r} is not finite; must be {self.allowed}")
        if self.integer and not isinstance(value, int):
            if not value.is_integer():
                raise ConfigError(name, f"{_quote(text)} is not {kind}; must be {self.allowed}")
            value = int(value)
        return value

    def __call__(self, text: str) -> float | int:
        try:
            return self.parse(text)
        except ConfigError as exc:
            raise Refused(exc) from None


def number(
    option: str,
    lo: float,
    hi: float,
    unit: str,
    *,
    integer: bool = False,
    above: bool = False,
    special: tuple[float, ...] = (),
    note: str = "",
    what: str = "",
    why: str = "",
) -> Number:
    """The argparse ``type=`` of a numeric option (:class:`Number`)."""
    return Number(
        option=option, lo=lo, hi=hi, unit=unit, integer=integer, above=above, special=special,
        note=note, what=what, why=why,
    )  # fmt: skip


#: Why a time span is bounded by :data:`LONGEST` when what it drives sets no lower bound.
_LONGEST_WHY = "any finite time; 1e9 s keeps round(time / dt) finite and waits below the OS limit"


def seconds(option: str, hi: float = LONGEST, *, why: str = _LONGEST_WHY) -> Number:
    """A time span in ``(0, hi]`` s."""
    return number(option, 0.0, hi, "seconds", above=True, why=why)


def port(option: str, *, why: str = "") -> Number:
    """A TCP port in ``[0, 65535]`` (0: the system picks a free one)."""
    return number(
        option, 0, 65535, "TCP port", integer=True, note="0 = any free port", what="a TCP port",
        why=why,
    )  # fmt: skip


_LABEL = re.compile(r"^(?!-)[A-Za-z0-9-]{1,63}(?<!-)$")
_PORT = re.compile(r"^[0-9]{1,5}$")
#: The protocols of a Dask scheduler address that a Client on this machine can reach.
_DASK = ("tcp", "tls", "ws", "wss", "ucx")


def _host_problem(host: str, *, ipv6: bool) -> str | None:
    """Why ``host`` is not an IPv4 address, a host name (or an IPv6 address), or None."""
    if ipv6 and host.startswith("[") and host.endswith("]"):
        try:
            ipaddress.IPv6Address(host[1:-1])
        except ValueError:
            return "is not an IPv6 address"
        return None
    if not host:
        return "is empty"
    if re.fullmatch(r"[0-9.]+", host):
        try:
            ipaddress.IPv4Address(host)
        except ValueError:
            return "is not an IPv4 address"
        return None
    if len(host) > 253 or not all(_LABEL.match(label) for label in host.split(".")):
        return "is not an IPv4 address or host name"
    return None


def _host_port(text: str, lo: int) -> str | None:
    """Why ``text`` is not ``HOST:PORT`` (IPv6 in brackets, PORT in ``[lo, 65535]``), or None."""
    host, sep, port_text = text.rpartition(":")
    if not sep:
        return "has no :PORT"
    problem = _host_problem(host, ipv6=True)
    if problem is not None:
        return f"host {_quote(host)} {problem}"
    if not _PORT.match(port_text) or not lo <= int(port_text) <= 65535:
        return f"port {_quote(port_text)} is not in [{lo}, 65535]"
    return None


@dataclass(frozen=True, slots=True, kw_only=True)
class Address:
    """An address option: a host to listen on, a Zenoh endpoint or a Dask scheduler."""

    option: str
    kind: str  # "host" | "zenoh" | "dask"
    listen: bool = False
    why: str = ""

    @property
    def unit(self) -> str:
        return {"host": "host", "zenoh": "endpoint", "dask": "address"}[self.kind]

    @property
    def allowed(self) -> str:
        """The allowed values, for the message."""
        return self._allowed()[0]

    @property
    def range(self) -> str:
        """The allowed values, short, for the table."""
        return self._allowed()[1]

    def _allowed(self) -> tuple[str, str]:
        if self.kind == "host":
            return "an IPv4 address or host name, e.g. 127.0.0.1", "IPv4 address or host name"
        if self.kind == "zenoh":
            low = 0 if self.listen else 1
            return (
                f"a Zenoh endpoint PROTO/HOST:PORT (tcp, udp, tls, quic; port in [{low}, 65535]) "
                "or unixsock-stream/PATH, e.g. tcp/127.0.0.1:7447",
                f"PROTO/HOST:PORT (tcp, udp, tls, quic), port [{low}, 65535]; unixsock-stream/PATH",
            )
        dask = ", ".join(_DASK)
        return (
            f"a Dask scheduler address [PROTO://]HOST:PORT ({dask}; port in [1, 65535]), "
            "e.g. tcp://host:8786",
            f"[PROTO://]HOST:PORT ({dask}), port [1, 65535]",
        )

    def parse(self, text: str) -> str:
        """``text`` if it is a well-formed address, else :class:`ConfigError` naming the option."""
        problem = self._problem(text)
        if problem is not None:
            raise ConfigError(self.option, f"{_quote(text)} {problem}; must be {self.allowed}")
        return text

    def _problem(self, text: str) -> str | None:
        if not text.strip():
            return "is empty"
        if text != text.strip() or any(c.isspace() or not c.isprintable() for c in text):
            return "holds white space or control characters"
        if self.kind == "host":
            return _host_problem(text, ipv6=False)
        if self.kind == "dask":
            scheme, sep, rest = text.rpartition("://")
            if sep and scheme not in _DASK:
                return f"has the protocol {scheme!r}"
            return _host_port(rest, 1)
        return self._zenoh_problem(text)

    def _zenoh_problem(self, text: str) -> str | None:
        from ringnav.ros2.transport import _endpoints  # the protocols the transport knows

        try:
            _endpoints(self.option, (text,))
        except ConfigError:
            return "is not a Zenoh endpoint"
        proto, _, rest = text.partition("/")
        locator = re.split(r"[?#]", rest, maxsplit=1)[0]
        if proto == "unixsock-stream":
            return None if locator else "has no socket path"
        return _host_port(locator, 0 if self.listen else 1)

    def __call__(self, text: str) -> str:
        try:
            return self.parse(text)
        except ConfigError as exc:
            raise Refused(exc) from None


def host(option: str, *, why: str = "") -> Address:
    """A host to listen on: an IPv4 address or a host name (never empty)."""
    return Address(option=option, kind="host", why=why)


def zenoh_endpoint(option: str, *, listen: bool, why: str = "") -> Address:
    """A Zenoh endpoint (``tcp/127.0.0.1:7447``); a listening one may take port 0."""
    return Address(option=option, kind="zenoh", listen=listen, why=why)


def dask_address(option: str, *, why: str = "") -> Address:
    """A Dask scheduler address (``tcp://host:8786``)."""
    return Address(option=option, kind="dask", why=why)


def add(
    parser: argparse._ActionsContainer, check: Number | Address, text: str, **kwargs: Any
) -> argparse.Action:
    """Add the option that ``check`` parses to ``parser`` (or a group): its flag is
    ``check.option`` and its ``type=`` is ``check``; ``text`` is its help."""
    return parser.add_argument(check.option, type=check, help=text, **kwargs)


def validated(parser: argparse.ArgumentParser) -> list[tuple[str, argparse.Action]]:
    """``(command, action)`` of every option of ``parser`` and its subcommands, in order."""
    found: list[tuple[str, argparse.Action]] = []

    def walk(p: argparse.ArgumentParser, command: str) -> None:
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    walk(sub, f"{command} {name}".strip())
            else:
                found.append((command, action))

    walk(parser, "")
    return found


def option_table(parser: argparse.ArgumentParser) -> str:
    """The markdown table of every checked option: option, commands, unit, range, bound.

    An option that several commands share with the same check is one row.
    """
    commands: dict[tuple[str, int], list[str]] = {}
    checks: dict[tuple[str, int], Number | Address] = {}
    for command, action in validated(parser):
        check = action.type
        if isinstance(check, Number | Address):
            key = (action.option_strings[-1], id(check))
            commands.setdefault(key, []).append(f"`{command}`")
            checks[key] = check
    lines = ["| option | commands | unit | range | bounded by |", "|---|---|---|---|---|"]
    for key, names in commands.items():
        check = checks[key]
        shown = check.range
        if isinstance(check, Number) and check.note:
            shown += f"; {check.note}"
        lines.append(f"| `{key[0]}` | {', '.join(names)} | {check.unit} | {shown} | {check.why} |")
    return "\n".join(lines) + "\n"


# -- every option of ringnav's subcommands that takes a number or an address ---------------
# Each bound is what the option drives can take; docs/RELIABILITY.md lists them
# (`option_table`, checked by tests/test_cli_options.py).

BAG_RATE = number(
    "--bag-rate", 0.001, 1e6, "Hz", special=(0.0,), note="0 = every control sample",
    why="every round(1 / (rate dt))-th sample is published: a count that must fit",
)  # fmt: skip
FPS = number(
    "--fps", 0.01, 100, "frames per second",
    why="a GIF frame lasts round(1000 / fps) ms in 10 ms steps (0 above 100 fps), at most 655 s",
)  # fmt: skip
MAX_FRAMES = number(
    "--max-frames", 2, 2000, "frames", integer=True,
    why="every frame is held as a 640 x 640 palette image, 0.4 MB",
)  # fmt: skip
GIF_DURATION = seconds(
    "--duration", 3600, why="the GIF's length; its frames are still capped by --max-frames"
)
TRAIL = seconds("--trail")
EXPLORE_PORT = port("--port", why="the TCP port the page's server binds")
EXPLORE_ADDRESS = host(
    "--address", why="the server binds an IPv4 socket there ('' would be every interface)"
)
WORKERS = number(
    "--workers", 1, 256, "worker processes", integer=True,
    why="each is a process of a Dask LocalCluster on this machine",
)  # fmt: skip
SCHEDULER = dask_address("--scheduler", why="what Dask's Client connects to")
REPLAY = number(
    "--replay", 0, 10**18, "runs", integer=True, what="a run index",
    why="then checked against the spec's run count",
)  # fmt: skip
T_FINAL = seconds("--t-final", why="seconds per fault run; then its size is estimated (limits)")
EPISODES = number(
    "--episodes", 1, 10**9, "episodes", integer=True,
    why="seeded episodes per fleet size; then the sweep's runs are counted (RINGNAV_MAX_RUNS)",
)  # fmt: skip
DOMAIN = number(
    "--domain", 0, 232, "ROS domain id", integer=True, what="a ROS domain id",
    why="ROS 2's domain ids (ROS_DOMAIN_ID is checked the same way)",
)  # fmt: skip
DEPTH = number(
    "--depth", 1, 10000, "messages", integer=True,
    why="the QoS keep-last depth, which an RMW may preallocate",
)  # fmt: skip
DURATION = seconds("--duration")
LIVE_PORT = port("--live", why="the Foxglove server's TCP port")
CONNECT = zenoh_endpoint("--connect", listen=False, why="a Zenoh locator to reach")
LISTEN = zenoh_endpoint("--listen", listen=True, why="a Zenoh locator to bind (port 0: any)")
PATH_SECONDS = seconds(
    "--path-seconds", 60,
    why="a nav_msgs/Path of path_seconds / dt poses is published every period "
    "(60 s at 100 Hz: 6000 poses, 0.5 MB a message)",
)  # fmt: skip
ODOM_WAIT = seconds("--odom-wait")
MAX_CLOCK_DRIFT = number(
    "--max-clock-drift", 0.0, 0.5, "s/s",
    why="how fast the odometry's stamps may fall behind this machine's clock before the "
    "watchdog counts them stale; a larger one lets old data age that much faster unnoticed",
)  # fmt: skip
CMD_VEL_TIMEOUT = seconds(
    "--cmd-vel-timeout", 60, why="the wheel watchdog: a longer one drives on a stale command"
)
LEARN_STEPS = number(
    "--steps", 1, 10**9, "environment steps", integer=True,
    why="PPO's environment steps in all, rounded up to whole rollouts",
)  # fmt: skip
LEARN_SEED = number(
    "--seed", 0, 10**9, "seeds", integer=True, what="a seed",
    why="numpy's global seed takes < 2^32; environment i is reset with seed + i",
)  # fmt: skip
LEARN_ENVS = number(
    "--envs", 1, 64, "environments", integer=True,
    why="environments stepped side by side in this process, each one PPO rollout row",
)  # fmt: skip
EVAL_SEEDS = number(
    "--eval-seeds", 1, 10**5, "episodes", integer=True,
    why="held-out episodes, run side by side in one vector env",
)  # fmt: skip
