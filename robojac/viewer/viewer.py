"""The Python ``Viewer``: a robot served to browsers, with the analyses as overlays.

The page it serves (``viewer.url``) is the meshcat scene with a control panel
(:mod:`robojac.viewer.page`): sliders, live readouts, overlay toggles, an IK target. Every
page of one viewer shows the same pose; Python sees the pose the browsers set (:attr:`Viewer.q`)
and may be told of each change (:meth:`Viewer.on_change`).
"""

from __future__ import annotations

import contextlib
import os
import threading
import time
import warnings
import weakref
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from robojac._io import atomic_write_text
from robojac.model import JointPositions, Robot
from robojac.viewer.control import ControlChannel
from robojac.viewer.geometry import _build_visual_model
from robojac.viewer.overlays import _Overlays
from robojac.viewer.page import control_page
from robojac.viewer.reachmap import _Reach
from robojac.viewer.scene import ROOT_NODE, CameraView, _locked
from robojac.viewer.server import (
    DEFAULT_HOST,
    DEFAULT_PORT,
    MeshcatServer,
    _connect_window,
    _import_meshcat,
    needs_token,
    new_token,
)


class Viewer(_Overlays, _Reach):
    """A robot in meshcat, served to browsers, with the analyses as overlays.

    The page at :attr:`url` has a control panel (sliders, readouts, overlay toggles, an IK
    target, see :mod:`robojac.viewer.page`; a reachability map's toggle and legend once
    :meth:`show_reach` drew one); every page shows the same pose, :attr:`q` is the
    pose shown (set from Python or from a page) and :meth:`on_change` registers a callback for
    the poses pages set. Off the loopback the URL carries an access token (:attr:`token`).
    The viewer's methods may be called from any thread (they hold the viewer's lock).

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
        token: str | None = None,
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
            q: the configuration to show first (and the panel's reset); default the zero
                configuration (a closed chain: the actuated joints or every joint, as
                :meth:`display` takes them; default its reference assembly).
            token: the access token every request must carry (in ``viewer.url``); default a
                new random one when ``host`` is not the loopback, none on the loopback.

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
        if robot.loops is not None:  # a closed chain: shown assembled (the reference one)
            self._q = robot.loops.reference.copy()
        else:
            self._q = robot.neutral()
        if q is not None:
            self._q = self._tree_q(q)
        self._lock = threading.RLock()  # the browsers' worker and the caller share the scene
        self._window = None
        if token is None and needs_token(host):
            token = new_token()

        self._control = ControlChannel(self, self._q)
        try:
            self.server = MeshcatServer(
                host,
                port,
                strict_port=strict_port,
                token=token,
                page=_page_of(weakref.ref(self)),
                control=self._control,
            )
        except BaseException:
            self._control.stop()
            raise
        self._finalizer = weakref.finalize(self, _close, self._control, self.server)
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
    def token(self) -> str | None:
        """The access token requests must carry (it is in :attr:`url`), or None."""
        return self.server.token

    @property
    def q(self) -> np.ndarray:
        """The configuration shown (user joint positions): the last one set from Python or
        from a browser's panel. For a closed-chain robot every tree joint's position (dof,)
        of the assembled pose (``q[robot.loops.actuated_index]`` are the actuators);
        :meth:`display` takes it back."""
        return self._q.copy()

    @property
    def pages(self) -> int:
        """Number of pages whose control panel is connected now."""
        return self._control.pages

    def on_change(self, callback: Callable[[np.ndarray], None]) -> Callable[[np.ndarray], None]:
        """Call ``callback(q)`` after each pose a browser sets (a slider, an IK solve, reset),
        once the robot is shown there; ``q`` is the (dof,) user joint positions. It runs on
        the viewer's worker thread (a slow callback delays the next pose; poses asked for
        meanwhile are dropped but the newest); an exception it raises is printed and the
        viewer goes on. Returns ``callback``, so it can be used as a decorator."""
        self._control.on_change(callback)
        return callback

    def remove_callback(self, callback: Callable[[np.ndarray], None]) -> None:
        """Stop calling a callback registered with :meth:`on_change`."""
        self._control.remove_callback(callback)

    def _changed(self, overlays: dict[str, bool] | None = None) -> None:
        control = getattr(self, "_control", None)
        if control is not None:
            control.refresh(overlays)

    def _display_quietly(self, q: np.ndarray) -> None:
        """Pose the robot (the browsers' worker: it tells the pages itself)."""
        self._pose(q)

    def close(self) -> None:
        """Stop the server and close every socket. Safe to call twice."""
        control = getattr(self, "_control", None)
        if control is not None:
            control.stop()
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

    # -- export ---------------------------------------------------------------------------------

    @_locked
    def static_html(self) -> str:
        """A self-contained HTML page of the current scene (opens without a server)."""
        return self._send(self._vis.static_html)

    def export(self, path: str | os.PathLike) -> Path:
        """Write :meth:`static_html` to ``path`` atomically; returns the path."""
        target = Path(path)
        atomic_write_text(target, self.static_html())
        return target


def _close(control: ControlChannel, server: MeshcatServer) -> None:
    """What garbage collection of a viewer still open stops."""
    control.stop()
    server.close()


def _page_of(viewer: weakref.ref) -> Callable[[], str]:
    """The page's HTML for the server (a weak reference: the server keeps no viewer alive)."""

    def page() -> str:
        shown = viewer()
        return control_page(shown) if shown is not None else "<!DOCTYPE html><p>closed</p>"

    return page
