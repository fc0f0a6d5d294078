"""The explorer served by ``ringnav explore`` and a headless Chromium driven by Playwright.

A user without the ``explore`` and ``browser`` extras (or without Chromium) sees these
tests skipped; under ``make test`` (``RINGNAV_BROWSER_TESTS=required``) they fail
instead, so CI cannot pass them by skipping.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

REQUIRED = os.environ.get("RINGNAV_BROWSER_TESTS") == "required"
SRC = Path(__file__).resolve().parents[2] / "src"


def _missing(reason: str) -> None:
    if REQUIRED:
        pytest.fail(f"{reason} (required: RINGNAV_BROWSER_TESTS=required, as `make test` sets)")
    pytest.skip(reason)


def chromium_path() -> str:
    """The system Chromium (``RINGNAV_CHROMIUM`` or ``chromium`` on PATH), or skip/fail."""
    for module in ("bokeh", "playwright"):
        if importlib.util.find_spec(module) is None:
            _missing(f"{module} is not installed: pip install 'ringnav[explore,browser]'")
    path = os.environ.get("RINGNAV_CHROMIUM") or shutil.which("chromium")
    if not path or not Path(path).exists():
        _missing("no Chromium: install the Debian package 'chromium' (make test does)")
    assert path is not None
    return path


class Served:
    """A ``ringnav explore`` process and the URL it printed."""

    def __init__(self, scenario: str = "fig2") -> None:
        env = {**os.environ, "PYTHONPATH": f"{SRC}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "ringnav", "explore", scenario, "--no-browser", "--port", "0"],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=env,
        )
        self.lines: list[str] = []
        deadline = time.monotonic() + 180  # the first run of a machine compiles the kernel
        self.url = ""
        assert self.proc.stdout is not None
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            self.lines.append(line)
            if "serving http://" in line:
                self.url = line.split("serving ", 1)[1].split()[0]
                break
        if not self.url:
            self.proc.kill()
            raise AssertionError("ringnav explore did not start:\n" + "".join(self.lines))
        # Keep reading what the server prints, so that a full pipe never blocks it.
        self._reader = threading.Thread(target=self._drain, daemon=True)
        self._reader.start()

    def _drain(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line)

    def stop(self) -> tuple[int, str]:
        """Ctrl-C the server; its exit status and the rest of its output."""
        import signal

        self.proc.send_signal(signal.SIGINT)
        try:
            self.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self._reader.join(timeout=5)
        if self.proc.stdout is not None:
            self.proc.stdout.close()
        return self.proc.returncode, "".join(self.lines)


@pytest.fixture(scope="session")
def chromium() -> str:
    """The Chromium executable of the browser tests (for a test that launches its own)."""
    return chromium_path()


@pytest.fixture(scope="module")
def served() -> Iterator[Served]:
    chromium_path()
    server = Served("fig2")
    yield server
    if server.proc.poll() is None:
        server.stop()


@pytest.fixture(scope="module")
def page(served: Served, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    """One browser tab on the explorer, shared by the tests of a module, in order."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=chromium_path())
        tab = browser.new_page(viewport={"width": 1650, "height": 1250}, accept_downloads=True)
        errors: list[str] = []
        tab.on("pageerror", lambda exc: errors.append(str(exc)))
        tab.goto(served.url)
        tab.locator(".rn-metrics").get_by_text("peak |v| (m/s)", exact=True).wait_for(
            timeout=60_000
        )
        tab.errors = errors
        yield tab
        browser.close()


@pytest.fixture(scope="session")
def artifacts(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Where the browser tests leave their screenshots (printed by the test)."""
    folder = os.environ.get("RINGNAV_TEST_ARTIFACTS")
    path = Path(folder) if folder else tmp_path_factory.mktemp("explore-artifacts")
    path.mkdir(parents=True, exist_ok=True)
    return path
