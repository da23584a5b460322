"""A meshcat viewer served headlessly, with the analyses drawn on the robot.

``Viewer(robot)`` starts meshcat's web server (the websocket bridge of ``meshcat-server``) on
``host:port`` without opening a browser, loads the robot's visual geometry (``package://``
meshes resolved with :meth:`robojac.Robot.mesh_resolver`; a mesh that is missing or cannot be
read becomes a small box, with a warning, and the others stay meshes), poses it, and points the
camera at it::

    with robojac.Viewer(robojac.load("puma560"), port=7000) as viewer:
        viewer.display([0, 0.3, 0, 0, 0.5, 0])
        viewer.show_screws()
        viewer.show_ellipsoid()
        print(viewer.url)           # open it in a browser
        viewer.export("scene.html")  # or keep a self-contained copy

Server lifecycle: meshcat's own ``Visualizer()`` forks ``meshcat-server`` as a separate process
(in its own session, so it survives its parent being killed) and binds the web server on every
interface. robojac instead runs the same bridge (``meshcat.servers.zmqserver``) on a thread of
*this* process: the HTTP/websocket socket is bound to ``host`` only, the zmq socket to an
ephemeral port on 127.0.0.1, and nothing outlives the process: :meth:`Viewer.close` (or leaving
the ``with`` block, or garbage collection) stops the thread and closes every socket, and if the
process dies its sockets die with it.

Camera: meshcat 0.3.2's orbit controls always orbit the scene origin, so to put the robot in the
middle of the view the viewer translates the whole scene (robot, overlays, grid and world axes)
by ``-centre`` and places the camera at ``distance * direction`` from the origin, where the
distance makes the robot and the overlays shown fill about 85 % of a 4:3 view. Showing or hiding
an overlay refits the camera (to the robot as it was framed, plus what is shown then);
:meth:`Viewer.display` alone does not move it. Overlays are sized in proportion to the robot
(its size at the first framing), so the view never feeds back into what it frames.

Overlays (each redrawn by :meth:`Viewer.display` for the new configuration):

* :meth:`Viewer.show_screws` — each joint's screw axis, a line through ``u_i`` along ``v_i``,
  from the joint's own twist ``(omega_i; s_i)`` in the world (``v = omega``, ``u = v x s``);
  mimic followers are drawn too, lighter;
* :meth:`Viewer.show_frames` — the tool frame (and any others) as RGB axes;
* :meth:`Viewer.show_ellipsoid` — the translational (velocity) manipulability ellipsoid at the
  tool, axes ``U`` and semi-axes ``sigma`` of the SVD of the linear rows of the Jacobian;
* :meth:`Viewer.show_lost_directions` — at a singular configuration, the twist directions the
  tool has lost (linear part pink, angular part purple);
* :meth:`Viewer.animate` — a sequence of configurations (an IK trace) played as an animation,
  with the tool's path drawn.

meshcat is imported here only, inside the functions that need it, so ``import robojac`` stays
fast.
"""

from __future__ import annotations

import asyncio
import contextlib
import errno
import math
import os
import socket
import threading
import time
import warnings
import weakref
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from robojac._io import atomic_write_text
from robojac._ties import canonical_sign
from robojac.exceptions import InvalidArgument, RobojacError
from robojac.model import JointPositions, Robot, _capture_stderr

__all__ = [
    "DEFAULT_HOST",
    "DEFAULT_PORT",
    "OVERLAYS",
    "CameraView",
    "Ellipsoid",
    "LostDirections",
    "MeshcatServer",
    "ScrewAxis",
    "Viewer",
    "visual_urdf",
]

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 7000
"""meshcat's own default web port, so ``ssh -L 7000:127.0.0.1:7000`` works as documented."""

PORT_SEARCH = 50
"""How many ports after a busy one :class:`MeshcatServer` tries."""

OVERLAYS = ("screws", "ellipsoid", "frames", "lost", "trace")
"""Overlay names for ``--show`` and :meth:`Viewer.set_visible`."""

PLACEHOLDER_SIZE = 0.05
"""Edge [m] of the box drawn in place of a missing mesh."""

ROOT_NODE = "robojac"
_REQUEST_TIMEOUT_MS = 30_000

# The default view: from the front right, above (world axes, z up). Normalised in use.
_VIEW_DIRECTION = np.array([0.6, -1.0, 0.6])
_ASSUMED_ASPECT = 4.0 / 3.0  # width / height of the browser view the framing assumes
_FILL = 0.85  # fraction of the view the robot's bounding box spans
_FOV_DEG = 75.0  # meshcat's default camera

_COLORS = {
    "screw": 0xE6A100,
    "screw_follower": 0xF5D27A,  # a mimic follower's axis: the screw colour, lighter
    "screw_point": 0x6B4A00,
    "ellipsoid": 0x2A9D8F,
    "lost_linear": 0xE8178A,
    "lost_angular": 0x7B2CBF,
    "trace": 0x0077B6,
    "x": 0xE63946,
    "y": 0x2DC653,
    "z": 0x1D4ED8,
}


# --------------------------------------------------------------------------------------------
# Results


@dataclass(frozen=True)
class CameraView:
    """Where the camera looks from.

    The framed points are the robot's and those of the overlays shown.

    Attributes:
        centre: (3,) [m] world point the camera orbits (centred in the view on the framed
            points).
        position: (3,) [m] world position of the camera.
        radius: [m] half the diagonal of the framed points' bounding box.
        lower: (3,) [m] bounding box corner (world axes).
        upper: (3,) [m] opposite bounding box corner.
    """

    centre: np.ndarray
    position: np.ndarray
    radius: float
    lower: np.ndarray
    upper: np.ndarray

    def to_dict(self) -> dict:
        return {
            "centre": self.centre.tolist(),
            "position": self.position.tolist(),
            "radius": self.radius,
            "lower": self.lower.tolist(),
            "upper": self.upper.tolist(),
        }


@dataclass(frozen=True)
class ScrewAxis:
    """A joint's screw axis as drawn, in world coordinates.

    Attributes:
        joint: the joint name.
        kind: ``revolute`` (a line through ``point`` along ``axis``) or ``prismatic``
            (``axis`` is the direction of translation, drawn through the joint origin).
        axis: (3,) unit vector v_i.
        point: (3,) [m] u_i = v_i x s_i, the point of the axis closest to the world origin
            (for a prismatic joint, the joint origin).
        anchor: (3,) [m] the point of the axis closest to the joint origin, where it is drawn.
        leader: for a mimic follower, the joint it follows (it has no user degree of freedom
            of its own); None otherwise.
    """

    joint: str
    kind: str
    axis: np.ndarray
    point: np.ndarray
    anchor: np.ndarray
    leader: str | None = None

    @property
    def label(self) -> str:
        """The joint's name, and for a follower whom it mimics: ``"j3 (mimics j1)"``."""
        return self.joint if self.leader is None else f"{self.joint} (mimics {self.leader})"

    def to_dict(self) -> dict:
        return {
            "joint": self.joint,
            "kind": self.kind,
            "axis": self.axis.tolist(),
            "point": self.point.tolist(),
            "anchor": self.anchor.tolist(),
            "leader": self.leader,
        }


@dataclass(frozen=True)
class Ellipsoid:
    """The translational manipulability (velocity) ellipsoid at a frame.

    Attributes:
        frame: the frame.
        centre: (3,) [m] the frame's origin in the world.
        axes: (3, 3) unit principal axes as columns (world axes, right-handed).
        radii: (3,) [m/s per rad/s] singular values of the linear rows of the
            ``local_world_aligned`` Jacobian, largest first (zeros for a planar arm).
        scale: [m per (m/s per rad/s)] factor the radii are drawn with.
    """

    frame: str
    centre: np.ndarray
    axes: np.ndarray
    radii: np.ndarray
    scale: float

    def to_dict(self) -> dict:
        return {
            "frame": self.frame,
            "centre": self.centre.tolist(),
            "axes": self.axes.tolist(),
            "radii": self.radii.tolist(),
            "scale": self.scale,
        }


@dataclass(frozen=True)
class LostDirections:
    """Twist directions a frame loses at a singular configuration.

    The *generic range* is the span of the Jacobian's columns at a configuration near ``q``
    (rank ``generic_rank``); a lost direction is a unit twist of that span which the Jacobian
    at ``q`` cannot produce (rank ``rank``).

    Attributes:
        frame: the frame.
        directions: (k, 6) unit twists ``(v; omega)`` in ``local_world_aligned`` axes,
            k = generic_rank - rank (0 rows away from singularities).
        singular_values: (dof,) singular values of the (6, dof) Jacobian at q, largest first.
        rank: rank of the Jacobian at q.
        generic_rank: rank near q.
    """

    frame: str
    directions: np.ndarray
    singular_values: np.ndarray
    rank: int
    generic_rank: int

    @property
    def singular(self) -> bool:
        """Whether any direction is lost."""
        return self.rank < self.generic_rank

    def to_dict(self) -> dict:
        return {
            "frame": self.frame,
            "directions": self.directions.tolist(),
            "singular_values": self.singular_values.tolist(),
            "rank": self.rank,
            "generic_rank": self.generic_rank,
        }


# --------------------------------------------------------------------------------------------
# Visual geometry: resolve meshes before Pinocchio sees them


def visual_urdf(robot: Robot, placeholder: float = PLACEHOLDER_SIZE) -> tuple[str, list[str]]:
    """The robot's URDF with every visual mesh resolved to an absolute path.

    Pinocchio's geometry builder throws on the first mesh it cannot find, so meshes are looked
    up first with :meth:`robojac.Robot.mesh_resolver`: a found mesh gets its absolute path, a
    missing one is replaced by a ``placeholder`` box (and named in a warning).

    Args:
        robot: the robot.
        placeholder: edge [m] of the replacement box.

    Returns:
        (URDF text, warnings), one warning per missing mesh.
    """
    root = ET.fromstring(robot.urdf)
    resolver = robot.mesh_resolver()
    messages: list[str] = []
    for link, geometry, mesh in _visual_meshes(root):
        filename = (mesh.get("filename") or "").strip()
        found = resolver.resolve(filename) if filename else None
        if found is not None:
            mesh.set("filename", str(found))
            continue
        where = ", ".join(str(d) for d in resolver.search_dirs(filename)) or "-"
        messages.append(
            f"link {link.get('name')!r}: visual mesh {filename!r} not found "
            f"(looked in {where}); {_drawn_as_box(placeholder)}"
        )
        _to_box(geometry, mesh, placeholder)
    return ET.tostring(root, encoding="unicode"), messages


def _visual_meshes(root: ET.Element) -> Iterator[tuple[ET.Element, ET.Element, ET.Element]]:
    """(link, geometry, mesh) of every ``<visual>`` mesh of the URDF tree ``root``.

    The caller may replace the mesh (:func:`_to_box`) before taking the next one."""
    for link in root.findall("link"):
        for visual in link.findall("visual"):
            geometry = visual.find("geometry")
            mesh = geometry.find("mesh") if geometry is not None else None
            if mesh is not None:
                yield link, geometry, mesh


def _to_box(geometry: ET.Element, mesh: ET.Element, edge: float) -> None:
    """Replace ``mesh`` in ``geometry`` by a cube of edge ``edge`` [m]."""
    geometry.remove(mesh)
    ET.SubElement(geometry, "box", size=f"{edge} {edge} {edge}")


def _drawn_as_box(edge: float) -> str:
    """How the warnings say a mesh was replaced (:func:`_to_box`)."""
    return f"drawn as a {edge * 100:g} cm box"


def _boxes_only(urdf: str, placeholder: float) -> str:
    """``urdf`` with every visual mesh replaced by a box (the last resort)."""
    root = ET.fromstring(urdf)
    for _, geometry, mesh in _visual_meshes(root):
        _to_box(geometry, mesh, placeholder)
    return ET.tostring(root, encoding="unicode")


def _cpp_reason(text: str) -> str:
    """The reason in a coal/Pinocchio C++ exception text, on one line.

    Such a text reads ``From file: ...  in function: ...  at line: ...  message: Could not
    load resource PATH  <assimp's reason>  Hint: ...``; the source location and the hint are
    noise to a user, the resource line repeats the path the caller already names.
    """
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    for i, line in enumerate(lines):
        if line.startswith("message:"):
            lines = [line[len("message:") :].strip(), *lines[i + 1 :]]
            break
    lines = [line for line in lines if line and not line.startswith("Hint:")]
    if len(lines) > 1 and lines[0].startswith("Could not load resource"):
        lines = lines[1:]
    return "; ".join(line.rstrip(".") for line in lines) or "no reason given"


def _mesh_problem(path: str) -> str | None:
    """Why coal (Pinocchio's mesh loader) cannot read the mesh file ``path``, or None."""
    try:
        import coal
    except ImportError:  # pragma: no cover - Pinocchio built against hpp-fcl (before coal)
        import hppfcl as coal
    with _capture_stderr() as err:
        try:
            coal.MeshLoader().load(path, np.ones(3))
        except Exception as exc:  # coal raises ValueError/RuntimeError with a C++ trace
            return _cpp_reason(f"{exc}\n{err.text()}")
    return None


def _box_unreadable_meshes(urdf: str, placeholder: float) -> tuple[str, list[str]]:
    """``urdf`` (meshes resolved, see :func:`visual_urdf`) with each visual mesh that cannot be
    read replaced by a ``placeholder`` box; one message per mesh file, with the reason."""
    root = ET.fromstring(urdf)
    problems: dict[str, str | None] = {}
    users: dict[str, list[str]] = {}
    for link, geometry, mesh in _visual_meshes(root):
        filename = (mesh.get("filename") or "").strip()
        if filename not in problems:
            problems[filename] = _mesh_problem(filename)
        if problems[filename] is None:
            continue
        users.setdefault(filename, []).append(str(link.get("name")))
        _to_box(geometry, mesh, placeholder)
    messages = []
    for filename, links in users.items():
        names = list(dict.fromkeys(links))
        named = ("link " if len(names) == 1 else "links ") + ", ".join(map(repr, names))
        messages.append(
            f"{named}: visual mesh {filename!r} cannot be read ({problems[filename]}); "
            f"{_drawn_as_box(placeholder)}"
        )
    return ET.tostring(root, encoding="unicode"), messages


class _GeometryError(Exception):
    """Pinocchio could not build the visual geometry model; ``reason`` is on one line."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def _geometry_model(robot: Robot, urdf: str) -> pin.GeometryModel:
    dirs = [str(p) for p in robot.package_dirs]
    with _capture_stderr() as err:  # assimp and urdfdom write to fd 2: keep it off the terminal
        try:
            return pin.buildGeomFromUrdfString(robot.model, urdf, pin.VISUAL, package_dirs=dirs)
        except (RuntimeError, ValueError) as exc:
            failure = f"{exc}\n"
    raise _GeometryError(_cpp_reason(failure + err.text()))


def _build_visual_model(robot: Robot) -> tuple[pin.GeometryModel, list[str]]:
    """The visual geometry, every mesh that cannot be used replaced by a box, and one message
    per replaced mesh (missing, or unreadable with the loader's reason).

    Pinocchio's builder throws on the first mesh it cannot load, so when it does each mesh is
    tried alone and only the failing ones become boxes."""
    text, messages = visual_urdf(robot)
    try:
        return _geometry_model(robot, text), messages
    except _GeometryError:
        pass
    text, unreadable = _box_unreadable_meshes(text, PLACEHOLDER_SIZE)
    messages += unreadable
    try:
        return _geometry_model(robot, text), messages
    except _GeometryError as exc:  # not one mesh's fault: give up on meshes
        messages.append(
            f"Pinocchio could not load the visual geometry ({exc.reason}); every mesh is "
            f"{_drawn_as_box(PLACEHOLDER_SIZE)}"
        )
        return _geometry_model(robot, _boxes_only(text, PLACEHOLDER_SIZE)), messages


# --------------------------------------------------------------------------------------------
# The server: meshcat's zmq/websocket bridge on a thread of this process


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
    window.zmq_socket.setsockopt(zmq.RCVTIMEO, _REQUEST_TIMEOUT_MS)
    window.zmq_socket.setsockopt(zmq.SNDTIMEO, _REQUEST_TIMEOUT_MS)
    window.zmq_socket.connect(server.zmq_url)
    return window


# --------------------------------------------------------------------------------------------
# Small geometry helpers (numpy only)


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 0 else v


def _rotation_y_to(direction: np.ndarray) -> np.ndarray:
    """(3, 3) rotation taking +y (three.js cylinders) onto ``direction``."""
    d = _unit(np.asarray(direction, dtype=float))
    return pin.Quaternion.FromTwoVectors(np.array([0.0, 1.0, 0.0]), d).toRotationMatrix()


def _homogeneous(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def _translation(p: np.ndarray) -> np.ndarray:
    return _homogeneous(np.eye(3), p)


def _aabb_corners(geometry_object: pin.GeometryObject) -> np.ndarray:
    """(8, 3) corners of the object's local bounding box (scaled), or the origin."""
    geom = geometry_object.geometry
    try:
        geom.computeLocalAABB()
        lo = np.asarray(geom.aabb_local.min_, dtype=float)
        hi = np.asarray(geom.aabb_local.max_, dtype=float)
    except (AttributeError, RuntimeError):
        return np.zeros((1, 3))
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        return np.zeros((1, 3))
    scale = np.asarray(geometry_object.meshScale, dtype=float)
    corners = np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )
    return corners * scale


def _fit_camera(points: np.ndarray, direction: np.ndarray) -> CameraView:
    """Camera placement so that ``points`` (N, 3) fill the view, looking along -direction.

    The orbit centre is chosen so that the points' extent across the view is symmetric about
    it; the distance is the smallest at which every point lies within :data:`_FILL` of the
    vertical field of view and of the horizontal one (for a 4:3 view).
    """
    lower = points.min(axis=0)
    upper = points.max(axis=0)
    radius = max(float(np.linalg.norm(upper - lower)) / 2, 1e-3)
    back = _unit(np.asarray(direction, dtype=float))  # from the centre towards the camera
    right = np.cross(-back, np.array([0.0, 0.0, 1.0]))
    if np.linalg.norm(right) < 1e-9:  # looking straight down or up
        right = np.array([1.0, 0.0, 0.0])
    right = _unit(right)
    up = np.cross(right, -back)
    centre = (lower + upper) / 2
    rel = points - centre
    across, high = rel @ right, rel @ up
    centre = centre + right * (across.max() + across.min()) / 2 + up * (high.max() + high.min()) / 2
    tan_v = math.tan(math.radians(_FOV_DEG) / 2) * _FILL
    tan_h = tan_v * _ASSUMED_ASPECT
    distance = 0.0
    for step in range(5):  # perspective makes near parts look bigger: re-centre on the image
        rel = points - centre
        depth = rel @ back  # towards the camera
        distance = float(
            np.max(
                np.concatenate(
                    [depth + np.abs(rel @ right) / tan_h, depth + np.abs(rel @ up) / tan_v]
                )
            )
        )
        distance = max(distance, float(depth.max()) + 0.05 * radius)
        if step == 4:
            break
        x = (rel @ right) / (distance - depth)  # image coordinates, tangent units
        y = (rel @ up) / (distance - depth)
        centre = centre + distance * (
            right * (x.max() + x.min()) / 2 + up * (y.max() + y.min()) / 2
        )
    return CameraView(
        centre=centre, position=centre + distance * back, radius=radius, lower=lower, upper=upper
    )


def _unit_sphere_points(n_lat: int = 12, n_lon: int = 24) -> np.ndarray:
    """(N, 3) points on the unit sphere (poles, then latitude rings), to bound an ellipsoid."""
    lat = np.linspace(0.0, math.pi, n_lat + 1)[1:-1]
    lon = np.linspace(0.0, 2 * math.pi, n_lon, endpoint=False)
    rings = np.stack(
        [
            np.outer(np.sin(lat), np.cos(lon)).ravel(),
            np.outer(np.sin(lat), np.sin(lon)).ravel(),
            np.repeat(np.cos(lat), n_lon),
        ],
        axis=1,
    )
    return np.vstack([[[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]], rings])


_SPHERE_POINTS = _unit_sphere_points()


def _nice_step(x: float) -> float:
    """The number of the form 1, 2 or 5 times a power of ten nearest below ``x``."""
    power = 10 ** math.floor(math.log10(x))
    for m in (5, 2, 1):
        if m * power <= x:
            return m * power
    return power


def _configurations(trace: Any) -> list[Any]:
    """Configurations of an IK result (``.trace``), of iterates (``.q``) or plain vectors."""
    items = getattr(trace, "trace", trace)
    if callable(items):  # numpy arrays have a trace() method: they are the configurations
        items = trace
    if items is not trace and (items is None or (hasattr(items, "__len__") and not len(items))):
        # an IK result solved without trace=True has trace () (or None)
        raise InvalidArgument(
            "animate(): the result has no trace: solve with trace=True to record the iterates"
        )
    if isinstance(items, np.ndarray) and items.ndim == 1:
        raise InvalidArgument("animate() wants a sequence of configurations, got one vector")
    out = [getattr(item, "q", item) for item in items]
    if not out:
        raise InvalidArgument("animate(): no configurations given")
    return out


# --------------------------------------------------------------------------------------------
# The viewer


class Viewer:
    """A robot in meshcat, served to browsers, with the analyses as overlays.

    Attributes:
        robot: the robot shown.
        frame: the frame the tool overlays (ellipsoid, lost directions) are drawn at.
        server: the :class:`MeshcatServer`.
        warnings: what loading the geometry noticed (missing meshes, unsupported files).
        camera: where the camera was placed (see :meth:`frame_camera`).
    """

    def __init__(
        self,
        robot: Robot,
        *,
        host: str = DEFAULT_HOST,
        port: int = DEFAULT_PORT,
        strict_port: bool = False,
        frame: str | None = None,
        q: JointPositions | None = None,
    ) -> None:
        """Starts the server, loads the geometry and shows the robot at ``q``.

        Args:
            robot: the robot.
            host: interface the web server listens on; the default serves this machine only
                (use SSH port forwarding from elsewhere, see the README).
            port: web port; 0 picks a free one. A busy port moves to the next free one
                (``viewer.port`` says which) unless ``strict_port``.
            strict_port: raise :class:`RobojacError` when ``port`` is busy.
            frame: frame for the tool overlays; default ``robot.tool_frame``.
            q: the configuration to show first; default the zero configuration.

        Raises:
            RobojacError: the port cannot be bound; FrameNotFound: unknown ``frame``.
        """
        self.robot = robot
        self.frame = robot.tool_frame if frame is None else frame
        robot.frame_id(self.frame)
        self.warnings: list[str] = []
        self.camera: CameraView | None = None
        # overlay name -> the options display() redraws it with (the trace is not redrawn)
        self._overlays: dict[str, dict[str, Any]] = {}
        # (N, 3) world points bounding each overlay drawn, for the camera framing
        self._extents: dict[str, np.ndarray] = {}
        self._subject: np.ndarray | None = None  # (N, 3) robot points the camera frames
        self._direction: np.ndarray | None = None  # towards the camera; None: the default
        self._robot_radius: float | None = None  # [m] the robot's size, fixed at first framing
        self._ellipsoid_scale: float | None = None
        self._q = robot.neutral() if q is None else robot.as_array(q)

        self.server = MeshcatServer(host, port, strict_port=strict_port)
        self._finalizer = weakref.finalize(self, self.server.close)
        try:
            meshcat = _import_meshcat()
            self._window = _connect_window(self.server)
            self._vis = meshcat.Visualizer(window=self._window)
            self._root = self._vis[ROOT_NODE]
            self._visual_model, messages = _build_visual_model(robot)
            self.warnings += messages
            self._visual_data = self._visual_model.createData()
            self._load_geometry()
            self._style_scene()
            self.display(self._q)
        except BaseException:
            self.close()
            raise
        for message in self.warnings:
            warnings.warn(message, UserWarning, stacklevel=2)

    # -- lifecycle ------------------------------------------------------------------------------

    @property
    def url(self) -> str:
        """The address to open in a browser."""
        return self.server.url

    @property
    def host(self) -> str:
        return self.server.host

    @property
    def port(self) -> int:
        """The web port served (may differ from the one asked for, see ``requested_port``)."""
        return self.server.port

    @property
    def requested_port(self) -> int:
        return self.server.requested_port

    @property
    def meshcat(self) -> Any:
        """The underlying ``meshcat.Visualizer`` (root of the scene), for custom drawing."""
        return self._vis

    @property
    def q(self) -> np.ndarray:
        """The configuration shown (user joint positions)."""
        return self._q.copy()

    def close(self) -> None:
        """Stop the server and close every socket. Safe to call twice."""
        window = getattr(self, "_window", None)
        if window is not None:
            with contextlib.suppress(Exception):
                window.zmq_socket.close(linger=0)
            self._window = None
        server = getattr(self, "server", None)
        if server is not None:
            server.close()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<Viewer {self.robot.name!r} at {self.url}>"

    def wait_for_browser(self, timeout: float | None = None) -> bool:
        """Block until a browser has connected (True) or ``timeout`` [s] passed (False)."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.server.browsers == 0:
            if deadline is not None and time.monotonic() >= deadline:
                return False
            time.sleep(0.05)
        return True

    # -- meshcat plumbing -----------------------------------------------------------------------

    def _send(self, fn: Any, *args: Any) -> Any:
        import zmq

        if self._window is None:
            raise RobojacError("the viewer is closed")
        try:
            return fn(*args)
        except zmq.Again:
            raise RobojacError(
                f"the meshcat server at {self.url} did not answer within "
                f"{_REQUEST_TIMEOUT_MS / 1000:g} s"
            ) from None

    def _node(self, path: str) -> Any:
        return self._root[path]

    def _set_object(self, path: str, geometry: Any, material: Any = None) -> None:
        node = self._node(path)
        self._send(node.set_object, geometry, material)

    def _set_transform(self, path: str, T: np.ndarray) -> None:
        node = self._node(path)
        self._send(node.set_transform, np.asarray(T, dtype=float))

    def _delete(self, path: str) -> None:
        node = self._node(path)
        self._send(node.delete)

    def _style_scene(self) -> None:
        background = self._vis["/Background"]
        self._send(background.set_property, "top_color", [0.97, 0.97, 0.98])
        self._send(background.set_property, "bottom_color", [0.80, 0.82, 0.86])

    def _load_geometry(self) -> None:
        from pinocchio.visualize import MeshcatVisualizer

        helper = MeshcatVisualizer(self.robot.model, None, self._visual_model)
        helper.viewer = self._vis
        helper.viewerVisualGroupName = f"{ROOT_NODE}/robot/visuals"
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            for obj in self._visual_model.geometryObjects:
                helper.loadViewerGeometryObject(obj, pin.GeometryType.VISUAL)
        for w in caught:
            self.warnings.append(str(w.message).replace("\n", " "))

    def _place_geometry(self, q: np.ndarray) -> None:
        """Frame placements (``robot.data.oMf``) and visual placements (``oMg``) at user q."""
        self.robot.update(q, jacobians=False)
        pin.updateGeometryPlacements(
            self.robot.model, self.robot.data, self._visual_model, self._visual_data
        )

    def _back_to_shown(self) -> None:
        """Leave ``robot.data`` at the configuration shown after computing at another one.

        The viewer's own readers update first and do not need it: it is for callers that
        share the robot (``viewer.robot``) and read its data, and it keeps the robot's cache
        at the configuration the next overlay is drawn for."""
        self.robot.update(self._q, jacobians=False)

    def _visual_transforms(self, q: np.ndarray, scaled: bool = True) -> dict[str, np.ndarray]:
        """Node path (under the root) -> 4x4 transform of every visual at user q (times the
        mesh scale, unless ``scaled`` is false: animation keyframes hold no scale)."""
        self._place_geometry(q)
        out = {}
        for gid, obj in enumerate(self._visual_model.geometryObjects):
            T = self._visual_data.oMg[gid].homogeneous
            if scaled:
                T = T @ np.diag([*obj.meshScale, 1.0])
            out[f"robot/visuals/{obj.name}"] = T
        return out

    def _robot_points(self, q: np.ndarray) -> np.ndarray:
        """(N, 3) world points bounding the robot at q: visual boxes and frame origins."""
        self._place_geometry(q)
        points = []
        for gid, obj in enumerate(self._visual_model.geometryObjects):
            M = self._visual_data.oMg[gid]
            points.append(_aabb_corners(obj) @ M.rotation.T + M.translation)
        for f in range(self.robot.model.nframes):
            points.append(self.robot.data.oMf[f].translation[None, :])
        return np.vstack(points)

    # -- posing and the camera ------------------------------------------------------------------

    def display(self, q: JointPositions | Any) -> None:
        """Pose the robot at ``q`` (user joint positions, or an object with ``.q``) and redraw
        the overlays that are shown. The first call points the camera at the robot; later
        calls leave the camera where it is (see :meth:`frame_camera`)."""
        q = getattr(q, "q", q)
        self._q = self.robot.as_array(q)
        for path, T in self._visual_transforms(self._q).items():
            self._set_transform(path, T)
        if self.camera is None:
            self.frame_camera()
        for name, options in list(self._overlays.items()):
            getattr(self, _DRAW_METHODS[name])(**options)

    def frame_camera(
        self, q: JointPositions | None = None, direction: Sequence[float] | None = None
    ) -> CameraView:
        """Point the camera at the robot and the overlays shown so that they fill the view.

        The camera keeps framing the robot at ``q`` as overlays are shown and hidden (each
        :meth:`show_screws`, :meth:`show_ellipsoid`, ... or :meth:`hide` refits it to the
        robot and what is shown then); :meth:`display` alone does not move it.

        Args:
            q: configuration to frame (default: the one shown).
            direction: (3,) world direction from the robot towards the camera (default: front
                right, above).

        Returns:
            The :class:`CameraView` set.
        """
        theta = self._q if q is None else self.robot.as_array(q)
        if direction is not None:
            direction = np.asarray(direction, dtype=float)
        return self._frame(self._robot_points(theta), direction)

    def _refit(self) -> None:
        """Frame the camera's subject again, with the overlays shown now."""
        if self._subject is not None:
            self._frame(self._subject, self._direction)

    def _frame(self, subject: np.ndarray, direction: np.ndarray | None) -> CameraView:
        """Point the camera at ``subject`` (N, 3) (robot points) and the overlays' extents."""
        self._subject, self._direction = subject, direction
        if self._robot_radius is None:
            extent = subject.max(axis=0) - subject.min(axis=0)
            self._robot_radius = max(float(np.linalg.norm(extent)) / 2, 1e-3)
        points = np.vstack([subject, *self._extents.values()])
        view = _fit_camera(points, _VIEW_DIRECTION if direction is None else direction)
        self._back_to_shown()
        # meshcat 0.3.2 orbits the scene origin: shift the scene instead of the target
        shift = _translation(-view.centre)
        self._send(self._root.set_transform, shift)
        offset = view.position - view.centre
        distance = float(np.linalg.norm(offset))
        # meshcat's 20 m grid is the wrong size for most robots (and its lines that pass
        # behind the camera vanish in software WebGL): draw a floor sized to the robot
        self._send(self._vis["/Grid"].set_property, "visible", False)
        self._draw_floor(view, float(np.hypot(offset[0], offset[1])), float(subject[:, 2].min()))
        axes_scale = 0.3 * self._size() / 0.5  # meshcat's world axes are 0.5 m long
        self._send(self._vis["/Axes"].set_transform, shift @ np.diag([axes_scale] * 3 + [1.0]))
        camera = self._vis["/Cameras/default/rotated/<object>"]
        # the camera's parent frame is y-up (three.js): world (x, y, z) is (x, z, -y) there
        self._send(camera.set_property, "position", [offset[0], offset[2], -offset[1]])
        self._send(camera.set_property, "near", max(distance / 1000, 1e-4))
        self._send(camera.set_property, "far", distance * 100)
        self.camera = view
        return view

    def _draw_floor(self, view: CameraView, reach: float, lowest: float) -> None:
        """A square grid under the robot (at z = min(0, ``lowest``), the robot's lowest point:
        an overlay reaching lower does not sink it), inside ``reach`` [m] of the orbit centre so
        that no line passes behind the camera."""
        import meshcat.geometry as mg

        half = max(min(1.6 * view.radius, 0.95 * reach), 1e-3)
        spacing = _nice_step(half / 5)
        n = int(half // spacing)
        cx = round(view.centre[0] / spacing) * spacing
        cy = round(view.centre[1] / spacing) * spacing
        z = min(0.0, lowest)
        ticks = np.arange(-n, n + 1) * spacing
        segments = []
        for t in ticks:
            segments += [[cx + t, cy - n * spacing, z], [cx + t, cy + n * spacing, z]]
            segments += [[cx - n * spacing, cy + t, z], [cx + n * spacing, cy + t, z]]
        vertices = np.asarray(segments, dtype=np.float32).T  # (3, 2 * lines)
        self._set_object(
            "floor",
            mg.LineSegments(mg.PointsGeometry(vertices), mg.LineBasicMaterial(color=0x9AA0A8)),
        )

    # -- overlays -------------------------------------------------------------------------------

    def set_visible(self, name: str, visible: bool = True) -> None:
        """Show or hide ``robot`` or an overlay (``screws``, ``ellipsoid``, ``frames``,
        ``lost``, ``trace``) without recomputing it."""
        if name not in ("robot", *OVERLAYS):
            raise InvalidArgument(
                f"unknown scene part {name!r}; use one of: robot, {', '.join(OVERLAYS)}"
            )
        self._send(self._node(name).set_property, "visible", bool(visible))

    def hide(self, name: str) -> None:
        """Remove overlay ``name`` (it is no longer redrawn by :meth:`display`) and refit the
        camera to what remains."""
        if name not in OVERLAYS:
            raise InvalidArgument(f"unknown overlay {name!r}; use one of: {', '.join(OVERLAYS)}")
        self._overlays.pop(name, None)
        self._delete(name)
        if self._extents.pop(name, None) is not None:
            self._refit()

    def show(self, names: str | Iterable[str]) -> dict[str, Any]:
        """Show overlays by name (``--show`` on the command line): one name (``"screws"``) or
        several. Not ``trace``: :meth:`animate` draws it from the configurations. The camera
        is refitted once, to the robot and every overlay shown.

        Returns:
            Name -> what its ``show_*`` method returns (the screw axes, the
            :class:`Ellipsoid`, None for frames, the :class:`LostDirections`).
        """
        names = [names] if isinstance(names, str) else list(names)
        valid = ", ".join(o for o in OVERLAYS if o != "trace")
        for name in names:
            if name == "trace":
                raise InvalidArgument(
                    "show('trace'): the trace is drawn by animate(configurations) (an IK result "
                    f"solved with trace=True, or a list of joint vectors); show takes {valid}"
                )
            if name not in _DRAW_METHODS:
                raise InvalidArgument(f"unknown overlay {name!r}; use one of: {valid}")
        drawn = {name: getattr(self, _DRAW_METHODS[name])() for name in names}
        self._refit()
        return drawn

    def _set_extent(self, name: str, points: Iterable[np.ndarray] | np.ndarray) -> None:
        """Record the world points (N, 3) bounding what overlay ``name`` draws (the framing
        takes them in); none: the overlay takes no room."""
        array = np.asarray(list(points) if not isinstance(points, np.ndarray) else points)
        if array.size:
            self._extents[name] = array.reshape(-1, 3)
        else:
            self._extents.pop(name, None)

    def _size(self) -> float:
        """[m] the robot's size (half its bounding box diagonal at the first framing): overlays
        are drawn in proportion to it."""
        return self._robot_radius if self._robot_radius is not None else 1.0

    def _material(self, color: int, opacity: float = 1.0) -> Any:
        import meshcat.geometry as mg

        if opacity < 1.0:
            return mg.MeshLambertMaterial(color=color, opacity=opacity, transparent=True)
        return mg.MeshLambertMaterial(color=color)

    def _rod(
        self, path: str, start: np.ndarray, end: np.ndarray, radius: float, color: int
    ) -> None:
        """A cylinder from ``start`` to ``end`` (world points)."""
        import meshcat.geometry as mg

        d = np.asarray(end, dtype=float) - np.asarray(start, dtype=float)
        length = float(np.linalg.norm(d))
        if length <= 0:
            return
        self._set_object(path, mg.Cylinder(length, radius), self._material(color))
        self._set_transform(path, _homogeneous(_rotation_y_to(d), (start + end) / 2))

    def _arrow(
        self, path: str, start: np.ndarray, vector: np.ndarray, radius: float, color: int
    ) -> None:
        """A shaft and a cone head from ``start`` along ``vector`` (world)."""
        import meshcat.geometry as mg

        length = float(np.linalg.norm(vector))
        if length <= 0:
            return
        d = vector / length
        head = min(0.3 * length, 6 * radius)
        shaft_end = start + d * (length - head)
        self._rod(f"{path}/shaft", start, shaft_end, radius, color)
        cone = mg.Cylinder(head, radiusTop=0.0, radiusBottom=2.5 * radius)
        self._set_object(f"{path}/head", cone, self._material(color))
        self._set_transform(
            f"{path}/head", _homogeneous(_rotation_y_to(d), shaft_end + d * head / 2)
        )

    def _sphere(self, path: str, centre: np.ndarray, radius: float, color: int) -> None:
        import meshcat.geometry as mg

        self._set_object(path, mg.Sphere(radius), self._material(color))
        self._set_transform(path, _translation(centre))

    def _jacobian(self, theta: np.ndarray, reference: str = "local_world_aligned") -> np.ndarray:
        """(6, dof) Jacobian of the viewer's frame; a robot without joints has (6, 0) (asking
        Pinocchio for it crashes the process)."""
        from robojac.jacobian import jacobian

        if self.robot.nv == 0:
            return np.zeros((6, 0))
        return jacobian(self.robot, theta, self.frame, reference=reference)

    def screw_axes(self, q: JointPositions | None = None) -> list[ScrewAxis]:
        """Every 1-DoF joint's screw axis at ``q`` (default: shown), mimic followers included.

        A joint's screw is its own column of Pinocchio's world Jacobian (``getJointJacobian``
        in ``WORLD``, column ``idx_v``): its unit twist ``(s; omega)`` about the world origin,
        ``(omega; s)`` in the book's order. Not the user Jacobian's column
        (``jacobian(reference="screw")``): with mimic joints a leader's user column is the sum
        of its own twist and its followers' (``J_pin @ velocity_map``), which lies along no
        joint, and a follower has no column. For a revolute joint the axis is
        ``v = omega / |omega|`` and ``u = v x s / |omega|`` (the point of the axis closest to
        the world origin); for a prismatic joint ``v = s / |s|``. Joints with several degrees
        of freedom (free-flyer, planar) are skipped.
        """
        theta = self._q if q is None else self.robot.as_array(q)
        out: list[ScrewAxis] = []
        if self.robot.nv == 0:  # Pinocchio's Jacobians crash the process without joints
            return out
        model, data = self.robot.model, self.robot.data
        self.robot.update(theta)  # joint Jacobians too
        for joint in self.robot.joints:
            if joint.nv != 1:
                continue
            J = pin.getJointJacobian(model, data, joint.pin_id, pin.WORLD)  # (6, nv) (v; omega)
            twist = np.asarray(J).reshape(6, model.nv)[:, joint.idx_v]
            s, omega = twist[:3], twist[3:]
            origin = data.oMi[joint.pin_id].translation.copy()
            leader = joint.mimic.leader if joint.mimic is not None else None
            if np.linalg.norm(omega) > 1e-9:
                v = omega / np.linalg.norm(omega)
                u = np.cross(v, s / np.linalg.norm(omega))
                anchor = u + v * float(v @ (origin - u))
                out.append(ScrewAxis(joint.name, "revolute", v, u, anchor, leader))
            elif np.linalg.norm(s) > 1e-9:
                v = s / np.linalg.norm(s)
                out.append(ScrewAxis(joint.name, "prismatic", v, origin, origin, leader))
        self._back_to_shown()
        return out

    def show_screws(self, length: float | None = None) -> list[ScrewAxis]:
        """Draw each joint's screw axis: a line through ``u_i`` along ``v_i`` (revolute; drawn
        centred on the point nearest the joint) or an arrow along ``v_i`` (prismatic). A mimic
        follower's axis is drawn lighter, its scene node named ``<i>_<joint>_mimics_<leader>``.
        The camera is refitted to include the axes.

        Args:
            length: drawn length [m] of each axis (default: 60 % of the robot's size).

        Returns:
            The axes drawn, see :meth:`screw_axes`.
        """
        axes = self._draw_screws(length)
        self._refit()
        return axes

    def _draw_screws(self, length: float | None = None) -> list[ScrewAxis]:
        axes = self.screw_axes()
        self._overlays["screws"] = {"length": length}
        size = self._size()
        length = 0.6 * size if length is None else float(length)
        radius = 0.008 * size
        self._delete("screws")
        ends = []
        for i, axis in enumerate(axes):
            path = f"screws/{i}_{axis.joint}"
            color = _COLORS["screw"]
            if axis.leader is not None:
                path += f"_mimics_{axis.leader}"
                color = _COLORS["screw_follower"]
            if axis.kind == "revolute":
                half = axis.axis * length / 2
                self._rod(f"{path}/line", axis.anchor - half, axis.anchor + half, radius, color)
                self._sphere(f"{path}/point", axis.anchor, 2.2 * radius, _COLORS["screw_point"])
                ends += [axis.anchor - half, axis.anchor + half]
            else:
                self._arrow(path, axis.anchor, axis.axis * length / 2, radius, color)
                ends += [axis.anchor, axis.anchor + axis.axis * length / 2]
        self._set_extent("screws", ends)
        return axes

    def show_frames(self, frames: Sequence[str] | None = None, length: float | None = None) -> None:
        """Draw frames as red/green/blue (x/y/z) axes; default the viewer's tool frame. The
        camera is refitted to include them.

        Args:
            frames: frame names.
            length: axis length [m] (default: 15 % of the robot's size).
        """
        self._draw_frames(frames, length)
        self._refit()

    def _draw_frames(
        self, frames: Sequence[str] | None = None, length: float | None = None
    ) -> None:
        self._overlays["frames"] = {"frames": frames, "length": length}
        names = [self.frame] if frames is None else list(frames)
        ids = [self.robot.frame_id(name) for name in names]
        size = self._size()
        length = 0.15 * size if length is None else float(length)
        radius = 0.008 * size
        self.robot.update(self._q, jacobians=False)
        self._delete("frames")
        ends = []
        for name, fid in zip(names, ids):
            M = self.robot.data.oMf[fid]
            ends.append(M.translation.copy())
            for k, axis in enumerate("xyz"):
                self._arrow(
                    f"frames/{name}/{axis}",
                    M.translation.copy(),
                    M.rotation[:, k] * length,
                    radius,
                    _COLORS[axis],
                )
                ends.append(M.translation + M.rotation[:, k] * length)
        self._set_extent("frames", ends)

    def ellipsoid(self, q: JointPositions | None = None) -> Ellipsoid:
        """The translational manipulability ellipsoid of the viewer's frame at ``q``."""
        theta = self._q if q is None else self.robot.as_array(q)
        Jv = self._jacobian(theta)[:3]
        U, S, _ = np.linalg.svd(Jv, full_matrices=True)  # U (3, 3), S (min(3, dof),)
        radii = np.zeros(3)
        radii[: S.size] = S
        if np.linalg.det(U) < 0:
            U[:, 2] = -U[:, 2]
        centre = self.robot.transform_frame_to_world(theta, self.frame).translation.copy()
        if self._ellipsoid_scale is None:
            # the largest semi-axis is drawn at 35 % of the robot's size, once: later
            # configurations use the same scale so that sizes compare
            self._ellipsoid_scale = 0.35 * self._size() / max(float(radii.max()), 1e-9)
        self._back_to_shown()
        return Ellipsoid(self.frame, centre, U, radii, self._ellipsoid_scale)

    def show_ellipsoid(self, opacity: float = 0.45) -> Ellipsoid:
        """Draw the translational manipulability (velocity) ellipsoid at the tool frame.

        The semi-axes are the singular values of the linear rows of the Jacobian, times
        :attr:`Ellipsoid.scale` (fixed at the first call), and at least 2 % of the largest so
        that a flat ellipsoid (a planar arm) shows as a disc. The camera is refitted to
        include it.
        """
        e = self._draw_ellipsoid(opacity)
        self._refit()
        return e

    def _draw_ellipsoid(self, opacity: float = 0.45) -> Ellipsoid:
        import meshcat.geometry as mg

        e = self.ellipsoid()
        drawn = np.maximum(e.radii * e.scale, 0.02 * float(e.radii.max()) * e.scale)
        drawn = np.maximum(drawn, 1e-6)
        self._delete("ellipsoid")
        self._set_object(
            "ellipsoid", mg.Ellipsoid(drawn.tolist()), self._material(_COLORS["ellipsoid"], opacity)
        )
        self._set_transform("ellipsoid", _homogeneous(e.axes, e.centre))
        self._overlays["ellipsoid"] = {"opacity": opacity}
        self._set_extent("ellipsoid", e.centre + (_SPHERE_POINTS * drawn) @ e.axes.T)
        return e

    def lost_directions(self, q: JointPositions | None = None, tol: float = 1e-6) -> LostDirections:
        """The twist directions the viewer's frame loses at ``q`` (see :class:`LostDirections`).

        Args:
            q: configuration (default: shown).
            tol: singular values below ``tol * sigma_max`` count as zero.
        """
        theta = self._q if q is None else self.robot.as_array(q)
        J = self._jacobian(theta)  # (6, dof)
        S = np.linalg.svd(J, compute_uv=False)
        smax = max(float(S.max()) if S.size else 0.0, 1e-12)
        threshold = tol * smax
        rank = int(np.count_nonzero(np.greater(S, threshold)))
        # the generic range: the span of the Jacobian a little away from q (seeded)
        rng = np.random.default_rng(0)
        step = rng.normal(size=theta.size)
        step *= 1e-3 / max(float(np.linalg.norm(step)), 1e-12)
        Jn = self._jacobian(theta + step)
        Un, Sn, _ = np.linalg.svd(Jn)
        generic = int(np.sum(Sn > tol * max(float(Sn.max()) if Sn.size else 0.0, 1e-12)))
        directions = np.zeros((0, 6))
        if generic > rank:
            B = Un[:, :generic]  # (6, r) basis of the generic range
            Ub, _, _ = np.linalg.svd(B.T @ J)  # (r, r): J at q inside that range
            directions = (B @ Ub[:, rank:generic]).T  # (k, 6)
            for k in range(directions.shape[0]):  # deterministic signs
                directions[k] = canonical_sign(directions[k])
        self._back_to_shown()
        return LostDirections(self.frame, directions, S, rank, max(generic, rank))

    def show_lost_directions(self, tol: float = 1e-6) -> LostDirections:
        """Draw, at the tool, the directions lost at the shown (singular) configuration: the
        linear part of each lost twist as a pink arrow, the angular part (an axis of rotation)
        as a purple one. Draws nothing away from singularities. The camera is refitted to
        include the arrows."""
        lost = self._draw_lost_directions(tol)
        self._refit()
        return lost

    def _draw_lost_directions(self, tol: float = 1e-6) -> LostDirections:
        lost = self.lost_directions(tol=tol)
        origin = self.robot.transform_frame_to_world(self._q, self.frame).translation.copy()
        size = self._size()
        self._delete("lost")
        ends = []
        for k, twist in enumerate(lost.directions):
            for part, vec in (("linear", twist[:3]), ("angular", twist[3:])):
                if np.linalg.norm(vec) > 0.05:
                    self._arrow(
                        f"lost/{k}/{part}",
                        origin,
                        0.45 * size * vec,
                        0.012 * size,
                        _COLORS[f"lost_{part}"],
                    )
                    ends += [origin, origin + 0.45 * size * vec]
        self._overlays["lost"] = {"tol": tol}
        self._set_extent("lost", ends)
        return lost

    def animate(
        self, trace: Any, fps: float = 4.0, repetitions: int = 1, *, frame_camera: bool = True
    ) -> list[np.ndarray]:
        """Play configurations as an animation and draw the tool's path through them.

        Args:
            trace: a sequence of user configurations, of objects with ``.q`` (IK iterates), or
                an object with ``.trace`` (an IK result solved with ``trace=True``).
            fps: configurations per second.
            repetitions: how many times the browser plays it.
            frame_camera: point the camera at the whole motion (not only the shown pose) and
                the overlays shown; False leaves the camera where it is.

        Returns:
            The configurations played. The robot is left at the last one.
        """
        import meshcat.animation as ma

        configs = [self.robot.as_array(q) for q in _configurations(trace)]
        if fps <= 0:
            raise InvalidArgument(f"animate(): fps must be positive, got {fps}")
        tool = [self.robot.frame_position(q, self.frame) for q in configs]
        size = self._size()
        self._delete("trace")
        for i, p in enumerate(tool):
            self._sphere(f"trace/points/{i}", p, 0.015 * size, _COLORS["trace"])
            if i:
                self._rod(f"trace/path/{i}", tool[i - 1], p, 0.006 * size, _COLORS["trace"])
        self._set_extent("trace", tool)
        if frame_camera:
            motion = np.vstack([self._robot_points(q) for q in configs])
            self._frame(motion, self._direction)
        # keyframes on the visual nodes; one keyframe per configuration
        anim = ma.Animation(default_framerate=fps)
        for i, q in enumerate(configs):
            with anim.at_frame(self._root, i) as frame:
                for path, T in self._visual_transforms(q, scaled=False).items():
                    frame[path].set_transform(T)
        self.display(configs[-1])
        self._send(self._vis.set_animation, anim, True, repetitions)
        return configs

    # -- export ---------------------------------------------------------------------------------

    def static_html(self) -> str:
        """A self-contained HTML page of the current scene (opens without a server)."""
        return self._send(self._vis.static_html)

    def export(self, path: str | os.PathLike) -> Path:
        """Write :meth:`static_html` to ``path`` atomically; returns the path."""
        target = Path(path)
        atomic_write_text(target, self.static_html())
        return target


_DRAW_METHODS = {
    "screws": "_draw_screws",
    "ellipsoid": "_draw_ellipsoid",
    "frames": "_draw_frames",
    "lost": "_draw_lost_directions",
}
"""Overlay name -> the method that draws it without moving the camera (``trace`` is drawn by
:meth:`Viewer.animate`)."""
