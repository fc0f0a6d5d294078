"""Shared test set-up: headless plotting and small scenario helpers."""

from __future__ import annotations

import os
import sys

os.environ.setdefault("MPLBACKEND", "Agg")
# MuJoCo picks its OpenGL backend when first imported: headless EGL on Linux, so the
# renderer tests run (they skip cleanly where no context can be made).
if sys.platform.startswith("linux"):
    os.environ.setdefault("MUJOCO_GL", "egl")

import matplotlib

matplotlib.use("Agg")

if os.environ.get("RINGNAV_HIDE_EXTRAS"):  # `make test-core`: the extras must really be hidden
    import sitecustomize

    if not hasattr(sitecustomize, "EXTRA_MODULES"):
        raise RuntimeError("RINGNAV_HIDE_EXTRAS is set but tests/core_only is not on PYTHONPATH")

import contextlib
import subprocess
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

#: A second process that takes a folder's ringnav lock and holds it until told to stop.
_HOLD = """
import sys
from pathlib import Path
from ringnav.io.outdir import locked
with locked(Path(sys.argv[1])):
    print("locked", flush=True)
    sys.stdin.readline()
"""


@pytest.fixture
def other_writer() -> Callable[[Path], contextlib.AbstractContextManager[None]]:
    """``with other_writer(folder):`` another ringnav process holds ``folder``'s lock."""
    pytest.importorskip("fcntl")

    @contextlib.contextmanager
    def hold(folder: Path) -> Iterator[None]:
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
        with subprocess.Popen(
            [sys.executable, "-c", _HOLD, str(folder)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=env,
        ) as holder:
            assert holder.stdout is not None
            assert holder.stdin is not None
            try:
                assert holder.stdout.readline().strip() == "locked"
                yield
            finally:
                holder.stdin.close()
                holder.wait(timeout=60)

    return hold


@pytest.fixture
def write_limit() -> Callable[[int], contextlib.AbstractContextManager[None]]:
    """``with write_limit(n):`` a write that grows a file past ``n`` bytes fails, as on a full disk.

    ``RLIMIT_FSIZE`` of this process (``ulimit -f``) with ``SIGXFSZ`` ignored, so the write
    fails with ``EFBIG`` in whatever code makes it (native writers included) instead of
    killing the process. Needs no privileges; skips where there is no such limit.
    """
    resource = pytest.importorskip("resource")
    import signal
    import threading

    if not hasattr(signal, "SIGXFSZ") or threading.current_thread() is not threading.main_thread():
        pytest.skip("RLIMIT_FSIZE needs SIGXFSZ ignored, from the main thread")

    @contextlib.contextmanager
    def limit(nbytes: int) -> Iterator[None]:
        soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
        handler = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, hard))
        try:
            yield
        finally:
            resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
            signal.signal(signal.SIGXFSZ, handler)

    return limit


#: Folders whose every test runs in the serial pass of ``make test``: the ROS 2 nodes run in
#: real time over loopback ports (``ringnav ros2`` in subprocesses, Zenoh sessions in-process).
_SERIAL_FOLDERS = ("ros2",)
#: Fixtures of a ``ringnav explore`` server in a subprocess and the headless Chromium on it.
_SERIAL_FIXTURES = frozenset({"served", "page"})


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark ``serial`` the tests that must not share the machine with other test workers.

    ``make test`` runs the other tests on pytest-xdist workers, then these alone: the ROS 2
    tests, the browser tests and those marked ``serial`` by hand (servers in subprocesses,
    a port that must stay free).
    """
    tests = Path(__file__).parent
    for item in items:
        path = Path(item.path)
        folder = path.relative_to(tests).parts[0] if path.is_relative_to(tests) else ""
        if (
            folder in _SERIAL_FOLDERS
            or item.get_closest_marker("browser") is not None
            or _SERIAL_FIXTURES & set(getattr(item, "fixturenames", ()))
        ):
            item.add_marker(pytest.mark.serial)
