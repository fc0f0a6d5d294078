"""Progress of long work and the CLI's log output, through tqdm.

The library reports progress through a plain callback, ``progress(done,
total)`` (a run in control samples, a sweep in chunks, the benchmark in
runs); it never draws
anything itself. :func:`progress_bar` turns such a callback into a tqdm bar on
a stream:

- on a terminal, the usual tqdm bar redrawn in place;
- on anything else (a pipe, a CI log, a file), plain lines ending in ``\\n``,
  at most one every ``RINGNAV_PROGRESS_INTERVAL`` seconds (default 10; work
  shorter than that prints no progress at all), and a last line when done.

:func:`log_handler` is the handler the CLI installs on the ``ringnav`` logger
for ``-v``, and :func:`echo` prints a result line; both write through
:func:`tqdm.tqdm.write`, so they do not break a bar drawn on the same terminal.
The library never configures logging.
"""

from __future__ import annotations

import logging
import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TextIO

from ringnav.core.errors import ConfigError

#: ``progress(done, total)``: ``done`` of ``total`` units finished.
Progress = Callable[[int, int], None]

#: Seconds between two progress lines when the stream is not a terminal.
INTERVAL = "RINGNAV_PROGRESS_INTERVAL"
DEFAULT_INTERVAL = 10.0

#: One progress line in a log: no bar, no carriage return.
PLAIN_FORMAT = "{desc}: {percentage:3.0f}% {n}/{total} {unit} [{elapsed} elapsed, eta {remaining}]"


def _interval() -> float:
    raw = os.environ.get(INTERVAL, "")
    if not raw:
        return DEFAULT_INTERVAL
    try:
        value = float(raw)
    except ValueError:
        value = -1.0
    if not value >= 0.0:
        raise ConfigError(INTERVAL, f"must be a number of seconds >= 0, got {raw!r}")
    return value


def _is_terminal(stream: TextIO) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


class _Lines:
    """A file for tqdm that turns its in-place redraws into whole lines.

    tqdm redraws a bar as ``"\\r" + text + padding`` and ends it with ``"\\n"``;
    each redraw becomes ``text + "\\n"`` here.
    """

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream

    def write(self, text: str) -> int:
        line = text.replace("\r", "").rstrip()
        if line:
            self.stream.write(line + "\n")
        return len(text)

    def flush(self) -> None:
        self.stream.flush()


def _bar(
    label: str, unit: str, total: int, initial: int, stream: TextIO, interval: float | None
) -> Any:
    from tqdm import tqdm

    class Bar(tqdm):
        monitor_interval = 0  # no monitor thread redrawing from another thread

        def close(self) -> None:
            if interval is not None and self.last_print_n == self.n:
                self.leave = False  # a log already has the last line: no repeat
            super().close()

    common: dict[str, Any] = {
        "desc": label,
        "unit": unit,
        "total": total,
        "initial": initial,
        "miniters": 1,
        "leave": True,
    }
    if interval is None:  # a terminal
        return Bar(file=stream, dynamic_ncols=True, **common)
    return Bar(
        file=_Lines(stream),
        bar_format=PLAIN_FORMAT,
        mininterval=interval,
        maxinterval=max(interval, 1.0),
        delay=interval,
        **common,
    )


@contextmanager
def progress_bar(
    label: str, *, unit: str, enabled: bool = True, stream: TextIO | None = None
) -> Iterator[Progress | None]:
    """A ``progress(done, total)`` callback that draws a bar; None when not ``enabled``.

    The bar starts at the first call, at ``done`` (a resumed sweep starts at the
    chunks it skips, so the rate and ETA count only the work done now), and is
    closed when the ``with`` block ends.
    """
    if not enabled:
        yield None
        return
    out = sys.stderr if stream is None else stream
    interval = None if _is_terminal(out) else _interval()  # a bad setting fails before the work
    state: dict[str, Any] = {}

    def show(done: int, total: int) -> None:
        bar = state.get("bar")
        if bar is None:
            state["bar"] = _bar(label, unit, total, done, out, interval)
            return
        if total != bar.total:
            bar.total = total
        bar.update(done - bar.n)

    try:
        yield show
    finally:
        if "bar" in state:
            state["bar"].close()


def echo(text: str) -> None:
    """Print a line on stdout without breaking a bar drawn on the same terminal."""
    from tqdm import tqdm

    tqdm.write(text, file=sys.stdout)


class _TqdmHandler(logging.Handler):
    """Log records written with :func:`tqdm.tqdm.write` (a drawn bar is kept intact)."""

    def __init__(self, stream: TextIO) -> None:
        super().__init__()
        self.stream = stream

    def emit(self, record: logging.LogRecord) -> None:
        from tqdm import tqdm

        try:
            tqdm.write(self.format(record), file=self.stream)
        except Exception:
            self.handleError(record)


def log_handler(verbosity: int, stream: TextIO | None = None) -> logging.Handler | None:
    """The handler of ``-v`` (INFO) and ``-vv`` (DEBUG) for the ``ringnav`` logger, or None."""
    if verbosity <= 0:
        return None
    handler = _TqdmHandler(sys.stderr if stream is None else stream)
    handler.setLevel(logging.INFO if verbosity == 1 else logging.DEBUG)
    handler.setFormatter(logging.Formatter("ringnav: %(levelname)s %(name)s: %(message)s"))
    return handler
