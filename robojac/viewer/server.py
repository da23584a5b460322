"""The server: meshcat's zmq/websocket bridge on a thread of this process.

meshcat's own ``Visualizer()`` forks ``meshcat-server`` as a separate process (in its own
session, so it survives its parent being killed) and binds the web server on every interface.
:class:`MeshcatServer` instead runs the same bridge (``meshcat.servers.zmqserver``) on a thread
of *this* process: the HTTP/websocket socket is bound to ``host`` only, the zmq socket to an
ephemeral port on 127.0.0.1, and nothing outlives the process.
"""

from __future__ import annotations

import asyncio
import contextlib
import errno
import os
import socket
import threading
import warnings
from typing import Any

from robojac.exceptions import InvalidArgument, RobojacError

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 7000
"""meshcat's own default web port, so ``ssh -L 7000:127.0.0.1:7000`` works as documented."""

PORT_SEARCH = 50
"""How many ports after a busy one :class:`MeshcatServer` tries."""

REQUEST_TIMEOUT_MS = 30_000
"""How long a scene command waits for the server's answer [ms]."""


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
    from meshcat.servers.tree import SceneTree
    from meshcat.servers.zmqserver import (
        VIEWER_HTML,
        VIEWER_ROOT,
        StaticFileHandlerNoCache,
        WebSocketHandler,
        ZMQWebSocketBridge,
    )

    class _QuietWebSocketHandler(WebSocketHandler):
        # meshcat's handler prints "opened: <WebSocketHandler ...>" and "closed: ..." to
        # stderr for every browser tab: the same bookkeeping, without the prints
        def open(self) -> None:
            self.bridge.websocket_pool.add(self)
            self.bridge.send_scene(self)

        def on_close(self) -> None:
            self.bridge.websocket_pool.discard(self)

    class _Bridge(ZMQWebSocketBridge):
        # ZMQWebSocketBridge.__init__ listens on every interface (tornado's default address)
        # and picks its own ports; this one binds ``host`` and the ports it is given.
        def __init__(self, host: str, port: int, search: int) -> None:
            self.host = host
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
            self.http_server = tornado.httpserver.HTTPServer(self.app)
            self.http_server.add_sockets(self.sockets)
            self.web_url = f"http://{_url_host(host)}:{self.fileserver_port}/static/"
            self.tree = SceneTree()

        def make_app(self) -> tornado.web.Application:
            # meshcat's routes; no access log (tornado logs every 404, such as each browser's
            # /favicon.ico, as a warning that reaches the terminal) and no prints
            static = {"path": VIEWER_ROOT, "default_filename": VIEWER_HTML}
            return tornado.web.Application(
                [
                    (r"/static/(.*)", StaticFileHandlerNoCache, static),
                    (r"/", _QuietWebSocketHandler, {"bridge": self}),
                ],
                log_function=lambda handler: None,
            )

        def shutdown(self) -> None:
            """Stop listening, drop the browsers, close zmq, stop the loop (loop thread)."""
            self.http_server.stop()
            for ws in list(self.websocket_pool):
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
        url: the viewer's address, ``http://host:port/static/``.
        zmq_url: where commands go (an ephemeral port on 127.0.0.1).
    """

    def __init__(
        self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, *, strict_port: bool = False
    ) -> None:
        """Starts serving; returns once the sockets are bound.

        Args:
            host: interface to listen on (``127.0.0.1``: this machine only).
            port: web port; 0 picks a free one.
            strict_port: raise when ``port`` is busy instead of trying the next ones.

        Raises:
            RobojacError: the port (and the next :data:`PORT_SEARCH`) cannot be bound.
        """
        if not isinstance(port, int) or not 0 <= port <= 65535:
            raise InvalidArgument(f"port must be an integer in 0..65535, got {port!r}")
        self.host = host
        self.requested_port = port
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
            self._bridge = _bridge_class()(self.host, self.requested_port, self._search)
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
