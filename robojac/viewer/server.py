"""The server: meshcat's zmq/websocket bridge on a thread of this process.

meshcat's own ``Visualizer()`` forks ``meshcat-server`` as a separate process (in its own
session, so it survives its parent being killed) and binds the web server on every interface.
:class:`MeshcatServer` instead runs the same bridge (``meshcat.servers.zmqserver``) on a thread
of *this* process: the HTTP/websocket socket is bound to ``host`` only, the zmq socket to an
ephemeral port on 127.0.0.1, and nothing outlives the process.

Routes of the web server (one tornado application, on the server thread):

* ``/static/`` — the page: robojac's control page when a ``page`` is given (the meshcat scene
  and the control panel, :mod:`robojac.viewer.page`), else meshcat's own; ``/static/*`` the
  files of meshcat's viewer (``main.min.js``: three.js and meshcat);
* ``/robojac/*`` — the control page's script and style (``robojac/viewer/static/``);
* ``/`` — the scene's websocket (meshcat's: scene commands to the browser);
* ``/control`` — the control channel's websocket (browser <-> Python, JSON text messages,
  handled by a ``control`` object, :class:`robojac.viewer.control.ControlChannel`).

The guards, before any handler (HTTP 403 with a line saying why):

* bound to the loopback, a request whose ``Host`` header is not a loopback name (``localhost``,
  a loopback address such as ``127.0.0.1`` or ``[::1]``, or the bound host) is refused: a page
  of another site that resolves its own name to 127.0.0.1 (DNS rebinding) sends its own name
  there (:func:`allowed_host`);
* with a ``token``, every route refuses a request without it: the token is taken from the
  ``token`` query argument or from the cookie the page sets;
* both websockets (the scene's and the control channel) refuse a browser whose ``Origin`` is
  not this server's own: ``http://127.0.0.1:PORT``, ``http://localhost:PORT`` (or another
  loopback name), the bound host at PORT, or the page's own address as the ``Host`` header
  gives it when that header passes the first guard (``ssh -L 8000:127.0.0.1:7000`` serves the
  page as ``localhost:8000``) (:func:`allowed_origin`). A page of another site cannot watch
  the scene or drive the robot; clients that send no ``Origin`` (not browsers) are let through,
  as tornado does.

A browser that leaves is dropped quietly: writes to a closed websocket are skipped, and a write
that fails as the connection closes is not left as an unretrieved task exception.
"""

from __future__ import annotations

import asyncio
import contextlib
import errno
import hmac
import ipaddress
import os
import secrets
import socket
import threading
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

from robojac.exceptions import InvalidArgument, RobojacError

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 7000
"""meshcat's own default web port, so ``ssh -L 7000:127.0.0.1:7000`` works as documented."""

PORT_SEARCH = 50
"""How many ports after a busy one :class:`MeshcatServer` tries."""

REQUEST_TIMEOUT_MS = 30_000
"""How long a scene command waits for the server's answer [ms]."""

STATIC_ROOT = Path(__file__).resolve().parent / "static"
"""The control page's script and style."""

MAX_MESSAGE_BYTES = 64 * 1024
"""The largest websocket message a browser may send (a pose or a target is ~1 kB)."""

TOKEN_COOKIE = "robojac_token"


def needs_token(host: str) -> bool:
    """Whether serving on ``host`` needs an access token: any interface but the loopback
    (``127.0.0.1``, ``::1``, ``localhost``), which only this machine reaches."""
    if host == "localhost":
        return False
    try:
        return not ipaddress.ip_address(host).is_loopback
    except ValueError:  # a host name, or "" (every interface)
        return True


def _split_host(value: str) -> tuple[str, int | None] | None:
    """``"name:port"``, ``"[::1]:port"`` or ``"name"`` (a ``Host`` header, an Origin's netloc)
    -> (lower-case name without brackets, port or None); None when it does not parse."""
    from urllib.parse import urlsplit

    if not value or any(c in value for c in "/?#@ \t"):
        return None
    try:
        parts = urlsplit("//" + value)
        return (parts.hostname or "", parts.port) if parts.hostname else None
    except ValueError:  # a port that is not a number, an unclosed bracket
        return None


def _loopback_name(name: str, bound: str) -> bool:
    """``name`` (lower case) is ``localhost``, a loopback address, or the bound host."""
    if name in ("localhost", bound.lower().strip("[]")):
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


def allowed_host(host_header: str | None, bound: str) -> bool:
    """Whether a request's ``Host`` header may be answered by a server bound to ``bound``.

    Off the loopback every name is (the token guards the server). On the loopback only a
    loopback name (``localhost``, a loopback address, the bound host), any port (a forwarded
    port keeps the name): a page of another site whose name resolves to 127.0.0.1 (DNS
    rebinding) sends that name, and is refused."""
    if needs_token(bound):
        return True
    split = _split_host(host_header or "")
    return split is not None and _loopback_name(split[0], bound)


def allowed_origin(origin: str, host_header: str | None, bound: str, port: int) -> bool:
    """Whether a websocket whose ``Origin`` is ``origin`` may connect to the server bound to
    ``bound`` on ``port``: a page this server served. That is ``http(s)://NAME:port`` with NAME a
    loopback name or the bound host, or the page's own address as the request's ``Host`` gives
    it (a forwarded port) when :func:`allowed_host` accepts that header; ``null`` and pages of
    other sites are refused."""
    from urllib.parse import urlsplit

    try:
        parts = urlsplit(origin or "")
    except ValueError:
        return False
    if parts.scheme not in ("http", "https") or parts.path not in ("", "/"):
        return False
    split = _split_host(parts.netloc)
    if split is None:
        return False
    name, origin_port = split
    origin_port = origin_port or (443 if parts.scheme == "https" else 80)
    if origin_port == port and _loopback_name(name, bound):
        return True
    same_page = parts.netloc.lower() == (host_header or "").lower()
    return same_page and allowed_host(host_header, bound)


def new_token() -> str:
    """A fresh random access token (URL-safe text, 128 bits)."""
    return secrets.token_urlsafe(16)


def write_quietly(websocket: Any, message: str | bytes, binary: bool = False) -> bool:
    """Send ``message`` on ``websocket`` unless it is closing; a write that fails because the
    browser left meanwhile is dropped (its exception retrieved, so asyncio does not print
    ``Task exception was never retrieved``). Returns whether the message was queued. Loop
    thread only."""
    import tornado.websocket

    connection = websocket.ws_connection
    if connection is None or connection.is_closing():
        return False
    try:
        future = websocket.write_message(message, binary=binary)
    except tornado.websocket.WebSocketClosedError:
        return False
    future.add_done_callback(_retrieve)
    return True


def _retrieve(future: Any) -> None:
    if not future.cancelled():
        future.exception()


def _listen(host: str, port: int) -> list[socket.socket]:
    """Listening sockets on every address of ``host`` (like tornado's ``bind_sockets``, which
    leaves the socket of a failed bind unclosed). Port 0: one free port for all of them."""
    infos = socket.getaddrinfo(
        host or None, port, socket.AF_UNSPEC, socket.SOCK_STREAM, 0, socket.AI_PASSIVE
    )
    sockets: list[socket.socket] = []
    seen = set()
    try:
        for family, kind, proto, _, address in infos:
            if (family, address) in seen:
                continue
            seen.add((family, address))
            sock = socket.socket(family, kind, proto)
            sockets.append(sock)
            if os.name != "nt":
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            if family == socket.AF_INET6:
                sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 1)
            if port == 0 and len(sockets) > 1:  # the same free port on every address
                address = (address[0], sockets[0].getsockname()[1], *address[2:])
            sock.setblocking(False)
            sock.bind(address)
            sock.listen(128)
    except BaseException:
        for sock in sockets:
            sock.close()
        raise
    return sockets


def _bind(host: str, port: int, search: int) -> tuple[list[socket.socket], int]:
    """Listening sockets on ``host:port`` (or the next free port within ``search``)."""
    last: OSError | None = None
    for candidate in range(port, port + max(search, 0) + 1) if port else [0]:
        try:
            sockets = _listen(host, candidate)
        except OSError as exc:
            if exc.errno not in (errno.EADDRINUSE, errno.EACCES):
                reason = exc.strerror or str(exc)
                raise RobojacError(f"cannot serve on {host}:{candidate}: {reason}") from None
            last = exc
            continue
        return sockets, sockets[0].getsockname()[1]
    span = f"{port}" if search <= 0 else f"{port}-{port + search}"
    reason = last.strerror if last is not None else "in use"
    hint = "choose another --port (0 picks a free one)"
    raise RobojacError(f"port {span} on {host} is not available ({reason}); {hint}")


def _import_meshcat() -> Any:
    """``import meshcat``, quietly: it imports ``zmq.eventloop.ioloop``, deprecated since
    pyzmq 17 (the warning is meshcat's, not the user's)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat
        import meshcat.servers.zmqserver
    return meshcat


def _bridge_class() -> type:
    """meshcat's ZMQWebSocketBridge, bound to one interface (defined lazily: imports meshcat)."""
    import tornado.httpserver
    import tornado.ioloop
    import tornado.web
    import zmq

    _import_meshcat()
    import tornado.websocket
    from meshcat.servers.tree import SceneTree
    from meshcat.servers.zmqserver import (
        VIEWER_HTML,
        VIEWER_ROOT,
        StaticFileHandlerNoCache,
        WebSocketHandler,
        ZMQWebSocketBridge,
        walk,
    )

    class _Guard:
        # before any handler (and before a websocket upgrade): the Host on the loopback, the
        # token (the application's ``robojac_token`` setting: the ``token`` query argument or
        # the page's cookie), and a websocket's Origin; a refusal is a 403 saying why
        websocket = False

        def prepare(self) -> None:
            settings = self.settings
            bound = settings["robojac_host"]
            host = self.request.headers.get("Host")
            if not allowed_host(host, bound):
                return self._refuse(
                    f"Host {host!r} refused: this server listens on the loopback ({bound}) "
                    f"and answers http://127.0.0.1:{settings['robojac_port']}/ or "
                    f"http://localhost:{settings['robojac_port']}/ only (a page of another "
                    "site reaching it under its own name, as by DNS rebinding, is refused)"
                )
            expected = settings.get("robojac_token")
            if expected is not None:
                given = self.get_query_argument("token", None) or self.get_cookie(TOKEN_COOKIE)
                if not given or not hmac.compare_digest(given.encode(), expected.encode()):
                    return self._refuse("a valid access token is required (?token=...)")
            origin = self.request.headers.get("Origin")
            if self.websocket and origin is not None and not self.check_origin(origin):
                port = settings["robojac_port"]
                return self._refuse(
                    f"Origin {origin!r} refused: only pages this server served "
                    f"(http://127.0.0.1:{port}, http://localhost:{port}) may open its websockets"
                )
            return None

        def check_origin(self, origin: str) -> bool:
            settings = self.settings
            return allowed_origin(
                origin,
                self.request.headers.get("Host"),
                settings["robojac_host"],
                settings["robojac_port"],
            )

        def _refuse(self, why: str) -> None:
            self.set_status(403)
            self.set_header("Content-Type", "text/plain; charset=utf-8")
            self.set_header("Cache-Control", "no-store")
            self.finish(f"403 Forbidden: robojac viewer: {why}\n")

    class _QuietWebSocketHandler(_Guard, WebSocketHandler):
        # meshcat's handler prints "opened: <WebSocketHandler ...>" and "closed: ..." to
        # stderr for every browser tab: the same bookkeeping, without the prints
        websocket = True

        def open(self) -> None:
            self.bridge.websocket_pool.add(self)
            self.bridge.send_scene(self)

        def on_message(self, message: str | bytes) -> None:
            # meshcat's page sends only captured images (capture_image, unused by robojac);
            # anything else is dropped instead of raising on the server's loop
            with contextlib.suppress(Exception):
                super().on_message(message)

        def on_close(self) -> None:
            self.bridge.websocket_pool.discard(self)

    class _StaticFiles(_Guard, StaticFileHandlerNoCache):
        pass

    class _Page(_Guard, tornado.web.RequestHandler):
        def initialize(self, page: Callable[[], str]) -> None:
            self.page = page

        def get(self) -> None:
            token = self.settings.get("robojac_token")
            if token is not None:  # the scripts' requests carry it as a cookie too
                self.set_cookie(TOKEN_COOKIE, token, httponly=True, samesite="Strict")
            self.set_header("Content-Type", "text/html; charset=utf-8")
            self.set_header("Cache-Control", "no-store")
            self.write(self.page())

    class _Control(_Guard, tornado.websocket.WebSocketHandler):
        websocket = True

        def initialize(self, control: Any) -> None:
            self.control = control

        def open(self) -> None:
            self.control.opened(self)

        def on_message(self, message: str | bytes) -> None:
            self.control.received(self, message)

        def on_close(self) -> None:
            self.control.closed(self)

    class _Bridge(ZMQWebSocketBridge):
        # ZMQWebSocketBridge.__init__ listens on every interface (tornado's default address)
        # and picks its own ports; this one binds ``host`` and the ports it is given.
        def __init__(
            self,
            host: str,
            port: int,
            search: int,
            token: str | None = None,
            page: Callable[[], str] | None = None,
            control: Any = None,
        ) -> None:
            self.host = host
            self.token = token
            self.page = page
            self.control = control
            self.websocket_pool = set()
            self.app = self.make_app()
            self.ioloop = tornado.ioloop.IOLoop.current()
            self.zmq_socket, self.zmq_stream, _ = self.setup_zmq("tcp://127.0.0.1:*")
            self.zmq_url = self.zmq_socket.getsockopt_string(zmq.LAST_ENDPOINT)
            try:
                self.sockets, self.fileserver_port = _bind(host, port, search)
            except BaseException:
                self.zmq_stream.close()
                raise
            self.app.settings["robojac_port"] = self.fileserver_port  # for the guards
            self.http_server = tornado.httpserver.HTTPServer(self.app)
            self.http_server.add_sockets(self.sockets)
            self.web_url = f"http://{_url_host(host)}:{self.fileserver_port}/static/"
            if token is not None:
                self.web_url += f"?token={token}"
            self.tree = SceneTree()

        def make_app(self) -> tornado.web.Application:
            # meshcat's routes and robojac's; no access log (tornado logs every 404, such as
            # each browser's /favicon.ico, as a warning that reaches the terminal), no prints
            static = {"path": VIEWER_ROOT, "default_filename": VIEWER_HTML}
            routes: list[Any] = []
            if self.page is not None:
                routes.append((r"/static/(?:index\.html)?", _Page, {"page": self.page}))
            routes += [
                (r"/static/(.*)", _StaticFiles, static),
                (r"/robojac/(.*)", _StaticFiles, {"path": str(STATIC_ROOT)}),
                (r"/", _QuietWebSocketHandler, {"bridge": self}),
            ]
            if self.control is not None:
                routes.append((r"/control", _Control, {"control": self.control}))
            return tornado.web.Application(
                routes,
                log_function=lambda handler: None,
                robojac_token=self.token,
                robojac_host=self.host,
                robojac_port=None,  # set once bound
                websocket_max_message_size=MAX_MESSAGE_BYTES,
            )

        def forward_to_websockets(self, frames: list[bytes]) -> None:
            _, _, data = frames
            for websocket in list(self.websocket_pool):
                write_quietly(websocket, data, binary=True)

        def send_scene(self, websocket: Any) -> None:
            for node in walk(self.tree):
                for data in (node.object, *node.properties, node.transform, node.animation):
                    if data is not None and not write_quietly(websocket, data, binary=True):
                        return

        def shutdown(self) -> None:
            """Stop listening, drop the browsers, close zmq, stop the loop (loop thread)."""
            self.http_server.stop()
            sockets = list(self.websocket_pool)
            if self.control is not None:
                sockets += self.control.shutdown()
            for ws in sockets:
                with contextlib.suppress(Exception):
                    ws.close()
            self.websocket_pool.clear()
            self.zmq_stream.close(linger=0)
            self.ioloop.stop()

    return _Bridge


def _url_host(host: str) -> str:
    if host in ("", "0.0.0.0", "::"):
        return socket.gethostname()
    return f"[{host}]" if ":" in host else host


class MeshcatServer:
    """meshcat's web server and zmq bridge, run on a daemon thread of this process.

    Attributes:
        host: the interface the web server listens on.
        requested_port: the port asked for (0: any free port).
        port: the port it listens on.
        url: the viewer's address, ``http://host:port/static/`` (``?token=...`` with a token).
        zmq_url: where commands go (an ephemeral port on 127.0.0.1).
        token: the access token every request must carry, or None.
    """

    def __init__(
        self,
        host: str = DEFAULT_HOST,
        port: int = DEFAULT_PORT,
        *,
        strict_port: bool = False,
        token: str | None = None,
        page: Callable[[], str] | None = None,
        control: Any = None,
    ) -> None:
        """Starts serving; returns once the sockets are bound.

        Args:
            host: interface to listen on (``127.0.0.1``: this machine only).
            port: web port; 0 picks a free one.
            strict_port: raise when ``port`` is busy instead of trying the next ones.
            token: access token required of every request (None: none required).
            page: returns the HTML of the page at ``/static/`` (default: meshcat's own).
            control: handles the control channel ``/control`` (``opened(ws)``,
                ``received(ws, message)``, ``closed(ws)`` and ``shutdown() -> sockets``, all
                called on the server thread); None: no control channel.

        Raises:
            RobojacError: the port (and the next :data:`PORT_SEARCH`) cannot be bound.
        """
        if not isinstance(port, int) or not 0 <= port <= 65535:
            raise InvalidArgument(f"port must be an integer in 0..65535, got {port!r}")
        self.host = host
        self.requested_port = port
        self.token = token
        self._page = page
        self._control = control
        self._search = 0 if strict_port else PORT_SEARCH
        self._bridge: Any = None
        self._error: BaseException | None = None
        self._ready = threading.Event()
        self._lock = threading.Lock()
        self._closed = False
        _import_meshcat()  # here, not in the server thread: warning filters are global
        self._thread = threading.Thread(
            target=self._run, name=f"robojac-meshcat-{host}:{port}", daemon=True
        )
        self._thread.start()
        self._ready.wait()
        if self._error is not None:
            self._thread.join()
            raise self._error
        self.port: int = self._bridge.fileserver_port
        self.url: str = self._bridge.web_url
        self.zmq_url: str = self._bridge.zmq_url

    def _run(self) -> None:
        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        try:
            self._bridge = _bridge_class()(
                self.host,
                self.requested_port,
                self._search,
                token=self.token,
                page=self._page,
                control=self._control,
            )
        except BaseException as exc:
            self._error = exc
            self._ready.set()
            loop.close()
            return
        ioloop = self._bridge.ioloop
        self._ready.set()
        try:
            ioloop.start()
        finally:
            ioloop.close(all_fds=True)  # the websocket connections still open

    @property
    def running(self) -> bool:
        """Whether the server thread is serving."""
        return self._thread.is_alive() and not self._closed

    @property
    def browsers(self) -> int:
        """Number of browser tabs connected now."""
        return len(self._bridge.websocket_pool) if self._bridge is not None else 0

    def call_soon(self, fn: Callable[..., Any], *args: Any) -> None:
        """Run ``fn(*args)`` on the server thread (from any thread); nothing once closed."""
        if self.running:
            self._bridge.ioloop.add_callback(fn, *args)

    def close(self, timeout: float = 10.0) -> None:
        """Stop serving and close every socket. Safe to call twice."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        if self._thread.is_alive():
            self._bridge.ioloop.add_callback(self._bridge.shutdown)
            self._thread.join(timeout)

    def __repr__(self) -> str:
        state = "running" if self.running else "closed"
        return f"<MeshcatServer {self.url} {state}>"


def _connect_window(server: MeshcatServer) -> Any:
    """A meshcat ``ViewerWindow`` connected to ``server`` (no subprocess, no prints)."""
    import zmq
    from meshcat.visualizer import ViewerWindow

    # ViewerWindow.__init__ prints the URL, asks for it over zmq and then opens a second zmq
    # socket without closing the first; the attributes it sets are all it needs.
    window = ViewerWindow.__new__(ViewerWindow)
    window.server_proc = None
    window.zmq_url = server.zmq_url
    window.web_url = server.url
    window.zmq_socket = ViewerWindow.context.socket(zmq.REQ)
    window.zmq_socket.setsockopt(zmq.LINGER, 0)
    window.zmq_socket.setsockopt(zmq.RCVTIMEO, REQUEST_TIMEOUT_MS)
    window.zmq_socket.setsockopt(zmq.SNDTIMEO, REQUEST_TIMEOUT_MS)
    window.zmq_socket.connect(server.zmq_url)
    return window
