"""The scene: meshcat plumbing, the robot's visuals, posing, the camera and drawing helpers.

Camera: meshcat 0.3.2's orbit controls always orbit the scene origin, so to put the robot in the
middle of the view the viewer translates the whole scene (robot, overlays, grid and world axes)
by ``-centre`` and places the camera at ``distance * direction`` from the origin, where the
distance makes the robot and the overlays shown fill about 85 % of a 4:3 view. Showing or hiding
an overlay refits the camera (to the robot as it was framed, plus what is shown then);
:meth:`Viewer.display` alone does not move it. Overlays are sized in proportion to the robot
(its size at the first framing), so the view never feeds back into what it frames.
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
import pinocchio as pin

from robojac.exceptions import InvalidArgument, RobojacError
from robojac.model import JointPositions
from robojac.viewer.server import REQUEST_TIMEOUT_MS

ROOT_NODE = "robojac"

_F = TypeVar("_F")


def _locked(method: _F) -> _F:
    """Run a scene method holding the viewer's lock: the browsers' worker thread and the
    caller's thread share the robot's data and the zmq socket."""

    @functools.wraps(method)  # type: ignore[arg-type]
    def wrapper(self: Any, *args: Any, **kwargs: Any) -> Any:
        with self._lock:
            return method(self, *args, **kwargs)  # type: ignore[operator]

    return wrapper  # type: ignore[return-value]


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


def _pinocchio_meshcat_visualizer() -> type:
    """Pinocchio's ``MeshcatVisualizer`` (it turns geometry objects into meshcat objects),
    imported without the rest of ``pinocchio.visualize``.

    The package's ``__init__`` imports every visualiser, among them viser's, which imports
    trimesh and scipy: about 4 s to import and 0.5 s more to tear down at exit (``serve``
    would take that long to stop on SIGTERM). The two modules the meshcat visualiser needs are
    imported under a bare package; the bare package is then removed again, so that a later
    ``import pinocchio.visualize`` runs the real one (which reuses the two modules).
    """
    import importlib
    import importlib.util
    import sys
    import types

    name = "pinocchio.visualize"
    loaded = sys.modules.get(name)
    if loaded is not None and hasattr(loaded, "MeshcatVisualizer"):
        return loaded.MeshcatVisualizer
    module = sys.modules.get(f"{name}.meshcat_visualizer")
    if module is not None:
        return module.MeshcatVisualizer
    spec = importlib.util.find_spec(name)
    bare = types.ModuleType(name)
    bare.__path__ = list(spec.submodule_search_locations or [])
    bare.__package__ = name
    sys.modules[name] = bare
    try:
        base = importlib.import_module(f"{name}.base_visualizer")
        bare.BaseVisualizer = base.BaseVisualizer  # meshcat_visualizer: from . import ...
        module = importlib.import_module(f"{name}.meshcat_visualizer")
    finally:
        if sys.modules.get(name) is bare:
            del sys.modules[name]
        if getattr(pin, "visualize", None) is bare:
            delattr(pin, "visualize")
    return module.MeshcatVisualizer


# --------------------------------------------------------------------------------------------
# The scene's plumbing, posing and camera (a part of Viewer)


class _Scene:
    """What :class:`robojac.Viewer` does with the meshcat scene: sending commands, the robot's
    visuals, posing and the camera. Its state is set up by ``Viewer.__init__``."""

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
                f"{REQUEST_TIMEOUT_MS / 1000:g} s"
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
        MeshcatVisualizer = _pinocchio_meshcat_visualizer()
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

    @_locked
    def display(self, q: JointPositions | Any) -> None:
        """Pose the robot at ``q`` (user joint positions, or an object with ``.q``) and redraw
        the overlays that are shown. The first call points the camera at the robot; later
        calls leave the camera where it is (see :meth:`frame_camera`). The pages' control
        panels follow.

        For a closed-chain robot (``robot.loops``) the pose shown is always assembled: ``q``
        is the actuated joint positions (``loops.actuated`` order, or a dict of them by name),
        which are assembled continuing from the pose shown (the same branch), or every joint
        (a dict by name, a (dof,) vector such as :attr:`q`, or a
        :class:`robojac.loops.ClosedConfiguration`), which must close the loops.

        Raises:
            InvalidConfiguration: wrong length, unknown names, not finite;
            AssemblyError: a closed chain cannot be assembled at ``q`` (the pose shown stays).
        """
        closed_ik = self.robot.loops is not None and isinstance(getattr(q, "joints", None), dict)
        if closed_ik:  # a closed chain's IK result: every joint by name
            q = q.joints
        elif not _is_closed_configuration(q):
            q = getattr(q, "q", q)
        self._pose(self._tree_q(q))
        self._changed()

    def _tree_q(self, q: Any) -> np.ndarray:
        """(dof,) tree joint positions of what :meth:`display` accepts: for a closed chain,
        assembled (continuing from the pose shown) or checked closed."""
        loops = self.robot.loops
        if loops is None:
            return self.robot.as_array(q)
        from robojac.loops import check_closed, configuration

        every_joint = np.size(q) == self.robot.dof != len(loops.actuated)
        if isinstance(q, (list, tuple, np.ndarray)) and every_joint:
            return check_closed(self.robot, np.asarray(q, dtype=float)).joints.copy()
        start = getattr(self, "_q", None)
        return configuration(self.robot, q, start=start).joints.copy()

    def _changed(self, overlays: dict[str, bool] | None = None) -> None:
        """The scene changed from Python (the pose, or ``overlays`` shown or hidden): the
        :class:`Viewer` tells the pages."""

    def _pose(self, q: np.ndarray) -> None:
        """Pose the robot at user ``q`` (validated) and redraw the overlays shown."""
        self._q = q
        for path, T in self._visual_transforms(self._q).items():
            self._set_transform(path, T)
        if self.camera is None:
            self.frame_camera()
        self._redraw_overlays()

    @_locked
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
        theta = self._q if q is None else self._tree_q(q)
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
        if self.robot.loops is not None:
            return _closed_jacobian(self.robot, theta, self.frame, reference)
        return jacobian(self.robot, theta, self.frame, reference=reference)


def _is_closed_configuration(q: Any) -> bool:
    from robojac.loops import ClosedConfiguration

    return isinstance(q, ClosedConfiguration)


def _closed_jacobian(robot: Any, theta: np.ndarray, frame: str, reference: str) -> np.ndarray:
    """(6, n_a) Jacobian of a closed mechanism at the assembled tree configuration ``theta``:
    ``J_tree S`` with ``S = [I; -C_p^+ C_a]`` (:func:`robojac.loops.closed_jacobian`'s), the
    passive rates by a rank-revealing least-squares solve as :func:`robojac.singularity` does,
    so that at a parallel singularity the overlays still draw (the minimum-norm rates)."""
    from robojac.jacobian import tree_jacobian
    from robojac.loops import constraint_jacobian, least_squares_rate_map

    S = least_squares_rate_map(robot, constraint_jacobian(robot, theta))  # (dof, n_a)
    return tree_jacobian(robot, theta, frame, reference) @ S
