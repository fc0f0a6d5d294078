"""Hostile input in headless Chromium: a typed script stays text, other origins get no session."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

import pytest

pytestmark = pytest.mark.browser

#: A value that runs a script when a page puts it into HTML.
PAYLOAD = "<img src=x onerror=window.__pwned=1>"

#: Open the explorer's WebSocket as BokehJS does; resolves to "open" or "refused".
OPEN_WS_JS = """
([url, token]) => new Promise((resolve) => {
  const ws = new WebSocket(url, ["bokeh", token]);
  ws.onopen = () => { ws.close(); resolve("open"); };
  ws.onerror = () => resolve("refused");
})
"""


def test_a_typed_script_is_shown_as_text_and_never_runs(page: Any) -> None:
    box = page.locator(".rn-controller-k1 input")
    box.fill(PAYLOAD)
    box.press("Enter")
    error = page.locator(".rn-controller-k1-error")
    line = f"ringnav: error: controller.k1: must be a number (or an expression in pi such as 'pi/4'), got '{PAYLOAD}'"  # noqa: E501
    error.get_by_text(line, exact=True).wait_for(timeout=10_000)
    status = page.locator(".rn-status")
    status.get_by_text(f"{line} (showing the last valid run)", exact=True).wait_for(timeout=5_000)
    assert page.locator(".rn-controller-k1-error img, .rn-status img").count() == 0
    # The same markup put into the page as HTML does run: once it has, ours would have too.
    page.evaluate(
        "() => { const d = document.createElement('div');"
        " d.innerHTML = '<img src=x onerror=window.__control=1>'; document.body.append(d); }"
    )
    page.wait_for_function("window.__control === 1", timeout=10_000)
    assert page.evaluate("window.__pwned") is None
    assert not page.errors


@pytest.fixture
def evil_site() -> Iterator[int]:
    """A page of another origin, served on a local port (the browser maps evil.example here)."""

    class Page(BaseHTTPRequestHandler):
        def do_GET(self) -> None:
            body = b"<html><body>another site</body></html>"
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *_: Any) -> None:
            pass

    server = ThreadingHTTPServer(("127.0.0.1", 0), Page)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield int(server.server_address[1])
    server.shutdown()
    server.server_close()


def test_a_page_of_another_origin_cannot_open_the_websocket(
    page: Any, served: Any, evil_site: int, chromium: str
) -> None:
    from bokeh.util.token import generate_jwt_token, generate_session_id

    ws_url = served.url.replace("http://", "ws://") + "ws"
    token = generate_jwt_token(generate_session_id())  # a valid token: only the origin differs
    assert page.evaluate(OPEN_WS_JS, [ws_url, token]) == "open"  # from the explorer's own page

    # evil.example resolves to this machine, so the page is on loopback as the explorer is
    # and Chromium's own local-network checks stay out of the way: the server must refuse.
    browser = page.context.browser.browser_type.launch(
        executable_path=chromium, args=["--host-resolver-rules=MAP evil.example 127.0.0.1"]
    )
    try:
        evil = browser.new_page()
        evil.goto(f"http://evil.example:{evil_site}/")
        origin = evil.evaluate("location.origin")
        assert origin == f"http://evil.example:{evil_site}"
        token = generate_jwt_token(generate_session_id())
        assert evil.evaluate(OPEN_WS_JS, [ws_url, token]) == "refused"
    finally:
        browser.close()
    # The browser did send the handshake and the server refused it (Bokeh's line, stderr).
    line = served_line(served, "Refusing websocket connection from Origin")
    assert f"'{origin}'" in line


def served_line(served: Any, text: str) -> str:
    """The first line the server printed that holds ``text`` (read by a thread: wait for it)."""
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        for line in list(served.lines):
            if text in line:
                return str(line)
        time.sleep(0.05)
    raise AssertionError(f"the server printed no line with {text!r}:\n" + "".join(served.lines))
