"""The live view's front door: a WebSocket handshake from another web origin is refused.

foxglove-sdk (0.30) has no hook on the WebSocket handshake: ``start_server``
takes no origin rule, and its ``ServerListener`` hears of a client only once it
is connected. Left alone it accepts a handshake from any page in the user's
browser (``Origin: http://evil.example`` included). So ringnav listens on the
user's port itself (:class:`OriginGate`): it reads each connection's HTTP
request head, answers ``403 Forbidden`` and closes when :class:`OriginRule`
refuses its ``Origin``, and otherwise passes the bytes both ways, unchanged, to
the Foxglove server. That server listens on a loopback port of its own, behind
TLS with a certificate made for this run (:func:`self_signed`) that only the
gate trusts: a browser completes no handshake there (``wss://`` fails on the
untrusted certificate, with no way past it; ``ws://`` is not TLS), so a page
that finds the port by scanning gets nothing either.
"""

from __future__ import annotations

import asyncio
import contextlib
import datetime
import ipaddress
import socket
import ssl
import threading
from collections.abc import Callable
from dataclasses import dataclass
from urllib.parse import urlsplit

from ringnav.core.errors import ConfigError, require_extra

#: Hosts of the origins accepted without ``--live-origin`` (any port, http or https).
LOCAL_HOSTS = ("localhost", "127.0.0.1", "::1")
#: Longest HTTP request head the gate reads before refusing, bytes.
HEAD_LIMIT = 16384
#: Seconds a connection may take to send its request head.
HEAD_TIMEOUT = 10.0
#: How many refused origins are reported (each once); later ones are refused silently.
REPORTED = 10
_DEFAULT_PORTS = {"http": 80, "https": 443}
_FIELD = "--live-origin"


def parse_origin(text: str) -> str:
    """``text`` as a web origin ``scheme://host[:port]``, lower-cased, default port dropped.

    Raises
    ------
    ConfigError
        ``--live-origin: ...`` when ``text`` is not an http(s) origin (a path, a
        wildcard, ``null`` or another scheme).
    """
    refused = ConfigError(
        _FIELD,
        "must be a web origin, scheme://host[:port] with scheme http or https (no path), "
        f"got {text!r}",
    )
    try:
        parts = urlsplit(text.strip())
        port = parts.port
    except ValueError:
        raise refused from None
    if (
        parts.scheme.lower() not in _DEFAULT_PORTS
        or not parts.hostname
        or parts.path not in ("", "/")
        or parts.query
        or parts.fragment
        or parts.username is not None
        or "*" in parts.netloc
    ):
        raise refused
    scheme, host = parts.scheme.lower(), parts.hostname.lower()
    if ":" in host:
        host = f"[{host}]"
    if port is None or port == _DEFAULT_PORTS[scheme]:
        return f"{scheme}://{host}"
    return f"{scheme}://{host}:{port}"


@dataclass(frozen=True, slots=True, kw_only=True)
class OriginRule:
    """Which ``Origin`` a WebSocket handshake may carry.

    Accepted: no ``Origin`` header (a program, not a web page: browsers send one
    with every WebSocket handshake), an http or https origin on a local host
    (:data:`LOCAL_HOSTS`, any port), ``file://`` (a page loaded from a file of
    this machine, as an Electron app such as Foxglove's desktop app may be), and
    the origins in ``allowed``. Refused: everything else, ``null`` (a sandboxed
    frame of any site) and a request with two ``Origin`` headers included.

    Parameters
    ----------
    allowed : tuple of str
        Further origins (``--live-origin``), each ``scheme://host[:port]``;
        stored as :func:`parse_origin` normalises them.
    """

    allowed: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "allowed", tuple(parse_origin(o) for o in self.allowed))

    def allows(self, origin: str | None) -> bool:
        """Whether a handshake with this ``Origin`` header (None: none sent) is served."""
        if origin is None or origin.strip().lower() == "file://":
            return True
        try:
            normal = parse_origin(origin)
        except ConfigError:
            return False
        return normal in self.allowed or urlsplit(normal).hostname in LOCAL_HOSTS


def origins_of(head: bytes) -> list[str]:
    """The values of the ``Origin`` headers of an HTTP request head."""
    lines = head.decode("latin-1").split("\r\n")[1:]
    return [
        value.strip()
        for name, sep, value in (line.partition(":") for line in lines)
        if sep and name.strip().lower() == "origin"
    ]


def self_signed(host: str = "127.0.0.1") -> tuple[bytes, bytes]:
    """A fresh EC P-256 certificate for IP ``host`` and its key, both PEM (PKCS#8 key)."""
    require_extra("cryptography", "live", field="--live", feature="the live view")
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import NameOID

    key = ec.generate_private_key(ec.SECP256R1())
    name = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, "ringnav live view")])
    now = datetime.datetime.now(datetime.UTC)
    cert = (
        x509.CertificateBuilder()
        .subject_name(name)
        .issuer_name(name)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(hours=1))
        .not_valid_after(now + datetime.timedelta(days=3650))
        .add_extension(
            x509.SubjectAlternativeName([x509.IPAddress(ipaddress.ip_address(host))]),
            critical=False,
        )
        .sign(key, hashes.SHA256())
    )
    return cert.public_bytes(serialization.Encoding.PEM), key.private_bytes(
        serialization.Encoding.PEM,
        serialization.PrivateFormat.PKCS8,
        serialization.NoEncryption(),
    )


#: The body of the answer to a refused handshake (it names no header back).
_REFUSED_BODY = b"this origin may not open the live view (ringnav --live-origin)\n"
_REFUSAL = (
    b"HTTP/1.1 403 Forbidden\r\nContent-Type: text/plain\r\nConnection: close\r\n"
    + f"Content-Length: {len(_REFUSED_BODY)}\r\n\r\n".encode()
    + _REFUSED_BODY
)


class OriginGate:
    """A TCP listener on ``host:port`` that passes connections ``rule`` allows to a TLS backend.

    Parameters
    ----------
    rule : OriginRule
        Which ``Origin`` headers are served.
    host, port : str, int
        Where the gate listens (port 0: one the system chooses).
    backend_port : int
        The Foxglove server's port on 127.0.0.1.
    backend_cert : bytes
        The backend's certificate (PEM), the only one the gate trusts.
    on_refused : callable, optional
        Called with the ``Origin`` of the first refused handshake of each origin.

    Raises
    ------
    OSError
        When ``host:port`` cannot be listened on (in use, not an address of here).
    """

    def __init__(
        self,
        rule: OriginRule,
        *,
        host: str,
        port: int,
        backend_port: int,
        backend_cert: bytes,
        on_refused: Callable[[str], None] | None = None,
    ) -> None:
        self.rule = rule
        self._backend_port = backend_port
        self._tls = ssl.create_default_context(cadata=backend_cert.decode())
        self._on_refused = on_refused
        self._refused: set[str] = set()
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        self._sock = socket.create_server((host, port), family=family)
        self._tasks: set[asyncio.Task[None]] = set()
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(
            target=self._loop.run_forever, name="ringnav-live-gate", daemon=True
        )
        self._thread.start()
        try:
            self._server = asyncio.run_coroutine_threadsafe(self._start(), self._loop).result(10)
        except BaseException:
            self._stop_loop()
            raise

    @property
    def port(self) -> int:
        """The port the gate listens on."""
        return int(self._sock.getsockname()[1])

    async def _start(self) -> asyncio.Server:
        return await asyncio.start_server(self._handle, sock=self._sock, limit=HEAD_LIMIT)

    async def _handle(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        task = asyncio.current_task()
        assert task is not None
        self._tasks.add(task)
        try:
            await self._gate(reader, writer)
        except (OSError, ssl.SSLError, asyncio.IncompleteReadError, asyncio.LimitOverrunError):
            pass  # gone, or no request head (within HEAD_LIMIT, HEAD_TIMEOUT: OSError)
        finally:
            writer.close()
            self._tasks.discard(task)

    async def _gate(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        head = await asyncio.wait_for(reader.readuntil(b"\r\n\r\n"), HEAD_TIMEOUT)
        origins = origins_of(head)
        if len(origins) > 1 or not self.rule.allows(origins[0] if origins else None):
            shown = ", ".join(origins)
            writer.write(_REFUSAL)
            with contextlib.suppress(OSError):
                await writer.drain()
            fresh = shown not in self._refused and len(self._refused) < REPORTED
            if self._on_refused is not None and fresh:
                self._refused.add(shown)
                self._on_refused(shown)
            return
        up_reader, up_writer = await asyncio.open_connection(
            "127.0.0.1", self._backend_port, ssl=self._tls, server_hostname="127.0.0.1"
        )
        try:
            up_writer.write(head)
            await asyncio.gather(_pipe(reader, up_writer), _pipe(up_reader, writer))
        finally:
            up_writer.close()

    async def _shutdown(self) -> None:
        self._server.close()
        for task in list(self._tasks):
            task.cancel()
        await asyncio.gather(*self._tasks, return_exceptions=True)

    def close(self) -> None:
        """Stop listening and drop every connection."""
        if self._loop.is_closed():
            return
        asyncio.run_coroutine_threadsafe(self._shutdown(), self._loop).result(timeout=10)
        self._stop_loop()

    def _stop_loop(self) -> None:
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(timeout=10)
        self._loop.close()
        self._sock.close()


async def _pipe(src: asyncio.StreamReader, dst: asyncio.StreamWriter) -> None:
    """Copy ``src`` to ``dst`` until either end closes, then close ``dst``."""
    try:
        while data := await src.read(65536):
            dst.write(data)
            await dst.drain()
    except (OSError, ssl.SSLError):
        pass
    finally:
        dst.close()
