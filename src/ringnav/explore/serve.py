"""``ringnav explore``: serve the explorer page on a local Bokeh server.

BokehJS and every other asset come from the installed ``bokeh`` package: the
page works offline. The server listens on 127.0.0.1 unless told otherwise.
"""

from __future__ import annotations

import socket
import sys
import time
import webbrowser
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from ringnav.core.errors import ConfigError, require_extra
from ringnav.drivers.options import EXPLORE_ADDRESS, EXPLORE_PORT

DEFAULT_PORT = 5006
_EXTRA = "explore"


def free_port(address: str = "127.0.0.1") -> int:
    """A TCP port nothing listens on now (for tests and ``--port 0``)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((address, 0))
        return int(s.getsockname()[1])


def _check_port(address: str, port: int) -> None:
    """Refuse a malformed ``--address`` or ``--port``, or one that cannot be bound now."""
    EXPLORE_ADDRESS.parse(address)
    EXPLORE_PORT.check(port)
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((address, port))
        except socket.gaierror as exc:  # a host name that does not resolve
            raise ConfigError(
                "--address", f"cannot listen on {address!r} ({exc.strerror}); choose another"
            ) from None
        except OSError as exc:
            raise ConfigError(
                "--port", f"cannot listen on {address}:{port} ({exc.strerror}); choose another"
            ) from None


def make_server(
    scenario: str,
    *,
    port: int = DEFAULT_PORT,
    address: str = "127.0.0.1",
    log: Callable[[str], None] = print,
) -> tuple[Any, ThreadPoolExecutor, str]:
    """A started-but-not-running Bokeh server for ``scenario``, its worker pool and URL.

    The scenario is loaded and run once before the server starts, so a bad
    scenario is refused with its one-line error and the compiled kernel is
    ready (numba compiles it on the first run of a machine, then caches it).
    """
    from ringnav.explore.model import Explorer, run_view

    explorer = Explorer.open(scenario)  # a bad scenario or port is refused first
    _check_port(address, port)
    port = free_port(address) if port == 0 else port
    require_extra("bokeh", _EXTRA, field="explore", feature="the explorer page")
    from bokeh.application import Application
    from bokeh.application.handlers.function import FunctionHandler
    from bokeh.server.server import Server

    from ringnav.explore.app import ExplorerPage

    t0 = time.perf_counter()
    log(f"ringnav explore: running {explorer.base.name} once (the first run compiles the kernel)")
    run_view(explorer.scenario())
    log(f"ringnav explore: ready in {time.perf_counter() - t0:.1f} s")
    executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="ringnav-overlays")

    def page(doc: Any) -> None:
        ExplorerPage(doc, explorer, executor)

    server = Server(
        {"/": Application(FunctionHandler(page))},
        address=address,
        port=port,
        allow_websocket_origin=[f"{address}:{port}", f"localhost:{port}"],
        num_procs=1,
    )
    server.start()
    return server, executor, f"http://{address}:{port}/"


def _open_browser(url: str, log: Callable[[str], None]) -> None:
    try:
        webbrowser.get()
    except webbrowser.Error:
        log("ringnav explore: no browser found here; open the URL above in one")
        return
    webbrowser.open(url)


def explore(
    scenario: str = "fig2",
    *,
    port: int = DEFAULT_PORT,
    address: str = "127.0.0.1",
    open_browser: bool = True,
    log: Callable[[str], None] = print,
) -> int:
    """Serve the explorer until Ctrl-C; returns 0 when stopped that way."""
    server, executor, url = make_server(scenario, port=port, address=address, log=log)
    log(f"ringnav explore: serving {url}  (Ctrl-C to stop)")
    sys.stdout.flush()
    if open_browser:
        server.io_loop.add_callback(_open_browser, url, log)
    try:
        server.io_loop.start()
    except KeyboardInterrupt:
        log("ringnav explore: stopped")
    finally:
        server.stop()
        executor.shutdown(wait=False, cancel_futures=True)
    return 0
