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

Server lifecycle: robojac runs meshcat's bridge (``meshcat.servers.zmqserver``) on a thread of
*this* process (meshcat's own ``Visualizer()`` forks a server that outlives its parent): the
HTTP/websocket socket is bound to ``host`` only, the zmq socket to an ephemeral port on
127.0.0.1, and nothing outlives the process: :meth:`Viewer.close` (or leaving the ``with``
block, or garbage collection) stops the thread and closes every socket.

The package, one concept a module:

* :mod:`~robojac.viewer.geometry` — the visual geometry (meshes resolved, boxes for the
  missing);
* :mod:`~robojac.viewer.scene` — the meshcat plumbing, posing, the camera framing, the
  results drawn (:class:`CameraView`, :class:`ScrewAxis`, ...);
* :mod:`~robojac.viewer.overlays` — screws, frames, ellipsoid, lost directions, trace;
* :mod:`~robojac.viewer.reachmap` — a reachability map's voxels coloured by D
  (:meth:`Viewer.show_reach`, ``serve --reach DIR``);
* :mod:`~robojac.viewer.server` — the web server and its routes (the page, the scene's
  websocket, the control channel), the guards (the Host on the loopback, the access token, the
  websockets' Origin);
* :mod:`~robojac.viewer.control` — the control channel: browsers' messages validated, the
  newest pose computed, the state (pose, readouts, IK status) sent to every page;
* :mod:`~robojac.viewer.page` — the control page (``static/control.js``, ``control.css``);
* :mod:`~robojac.viewer.viewer` — the Python :class:`Viewer` that ties them together.

meshcat is imported here only, inside the functions that need it, so ``import robojac`` stays
fast.
"""

from robojac.viewer.geometry import visual_urdf
from robojac.viewer.overlays import OVERLAYS
from robojac.viewer.scene import CameraView, Ellipsoid, LostDirections, ScrewAxis
from robojac.viewer.server import DEFAULT_HOST, DEFAULT_PORT, MeshcatServer
from robojac.viewer.viewer import Viewer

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
