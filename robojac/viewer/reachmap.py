"""A reachability map drawn in the viewer: the voxels that reach at least one pose, coloured by
the reachability index D (a part of :class:`robojac.Viewer`).

:meth:`Viewer.show_reach` takes a :class:`robojac.reach.ReachabilityMap` or the folder
``robojac reach`` wrote (``reach.npz`` and ``reach.json``) and draws one point per voxel with
``D > 0`` at the voxel's centre, as a meshcat ``PointCloud`` (square points one voxel side
wide) under the robot's world node, the frame the map was computed in (the robot's base).

Colour scale (the same as ``reach_slices.png``): matplotlib's ``viridis`` over D from 0 to
100 %, ``colour = viridis(D / 100)``; D = 100 is yellow ``#fde725``, D = 50 teal ``#21918c``,
D near 0 dark purple ``#440154``. The page's panel shows the scale as a legend and a toggle
(``data-overlay="reach"``) when a map is shown.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robojac.exceptions import InvalidArgument
from robojac.viewer.scene import _locked, _Scene

COLORMAP = "viridis"
"""The matplotlib colour map of D (as the map's PNG slices)."""

LEGEND_TICKS = (0.0, 25.0, 50.0, 75.0, 100.0)
"""The D values [%] the panel's legend labels."""


def index_colors(index: np.ndarray) -> np.ndarray:
    """(N, 3) RGB in 0..1 of reachability indices D (N,) [%]: ``viridis(D / 100)``."""
    from matplotlib import colormaps

    d = np.clip(np.asarray(index, dtype=float) / 100.0, 0.0, 1.0)
    return np.asarray(colormaps[COLORMAP](d))[:, :3]


def _hex(rgb: np.ndarray) -> str:
    return "#" + "".join(f"{round(float(c) * 255):02x}" for c in rgb)


def legend() -> list[dict[str, Any]]:
    """The colour scale as ``[{"index": D, "color": "#rrggbb"}, ...]`` at :data:`LEGEND_TICKS`."""
    colors = index_colors(np.array(LEGEND_TICKS))
    return [{"index": d, "color": _hex(c)} for d, c in zip(LEGEND_TICKS, colors)]


@dataclass(frozen=True)
class ReachCloud:
    """A reachability map as drawn.

    Attributes:
        robot: the map's robot; ``frame`` the frame it placed.
        source: the folder read, or None for a map given as an object.
        points: (N, 3) [m] centres of the voxels with D > 0 (world = the robot's base frame).
        index: (N,) their reachability index D [%].
        colors: (N, 3) RGB in 0..1, ``viridis(D / 100)``.
        resolution: [m] voxel side (the points' drawn size).
        voxels: number of voxels of the map (reachable or not).
    """

    robot: str
    frame: str
    source: str | None
    points: np.ndarray
    index: np.ndarray
    colors: np.ndarray
    resolution: float
    voxels: int

    def summary(self) -> dict[str, Any]:
        """What the panel shows: the counts, the frame and the legend."""
        return {
            "robot": self.robot,
            "frame": self.frame,
            "source": self.source,
            "shown": len(self.points),
            "voxels": self.voxels,
            "resolution": self.resolution,
            "index_max": float(self.index.max()) if self.index.size else 0.0,
            "legend": legend(),
        }

    def to_dict(self) -> dict[str, Any]:
        return {
            **self.summary(),
            "points": self.points.tolist(),
            "index": self.index.tolist(),
            "colors": self.colors.tolist(),
        }


def load_map(robot: Any, map_or_dir: Any) -> tuple[Any, str | None]:
    """A :class:`ReachabilityMap` of ``robot`` from a map or a folder, and the folder's name.

    Raises:
        InvalidArgument: no map in the folder, a broken one, or a map of another robot.
    """
    from robojac.reach import ReachabilityMap
    from robojac.reach_io import read_reach

    source = None
    if isinstance(map_or_dir, (str, os.PathLike)):
        source = str(map_or_dir)
        if not Path(map_or_dir).is_dir():
            raise InvalidArgument(f"--reach {source}: no such folder (a `robojac reach -o` folder)")
        m = read_reach(map_or_dir)
    elif isinstance(map_or_dir, ReachabilityMap):
        m = map_or_dir
    else:
        raise InvalidArgument(
            "show_reach() takes a ReachabilityMap or the folder `robojac reach -o DIR` wrote, "
            f"got {type(map_or_dir).__name__}"
        )
    where = source if source is not None else "the map"
    if m.robot != robot.name or (m.dof_names and tuple(m.dof_names) != tuple(robot.dof_names)):
        raise InvalidArgument(
            f"{where}: a reachability map of robot {m.robot!r} "
            f"(joints {', '.join(m.dof_names) or '?'}), not of {robot.name!r}"
        )
    centers = np.asarray(m.centers, dtype=float)
    index = np.asarray(m.index, dtype=float)
    if centers.ndim != 2 or centers.shape[1:] != (3,) or index.shape != (len(centers),):
        raise InvalidArgument(
            f"{where}: centers {centers.shape} and index {index.shape} do not match "
            "(expected (V, 3) and (V,))"
        )
    if not (np.all(np.isfinite(centers)) and np.all(np.isfinite(index))):
        raise InvalidArgument(f"{where}: the map holds non-finite centres or indices")
    return m, source


class _Reach(_Scene):
    """The reachability map of :class:`robojac.Viewer` (see the module docstring)."""

    @_locked
    def show_reach(self, map_or_dir: Any) -> ReachCloud:
        """Draw a reachability map's voxels with D > 0, coloured by D (see the module
        docstring), and refit the camera to include them. A map shown before is replaced.

        Args:
            map_or_dir: a :class:`robojac.reach.ReachabilityMap` of this robot, or the folder
                ``robojac reach ROBOT -o DIR`` wrote.

        Returns:
            The :class:`ReachCloud` drawn.

        Raises:
            InvalidArgument: a missing or broken folder, or a map of another robot.
        """
        m, source = load_map(self.robot, map_or_dir)
        keep = np.asarray(m.index, dtype=float) > 0
        points = np.asarray(m.centers, dtype=float)[keep]
        index = np.asarray(m.index, dtype=float)[keep]
        cloud = ReachCloud(
            robot=m.robot,
            frame=m.frame,
            source=source,
            points=points,
            index=index,
            colors=index_colors(index),
            resolution=float(m.resolution),
            voxels=len(m.centers),
        )
        self._reach = cloud
        self._draw_reach()
        self._refit()
        self._changed({"reach": True})
        return cloud

    @property
    def reach(self) -> ReachCloud | None:
        """The reachability map shown (:meth:`show_reach`), or None."""
        return getattr(self, "_reach", None)

    def _draw_reach(self) -> None:
        import meshcat.geometry as mg

        cloud = self._reach
        self._delete("reach")
        if len(cloud.points):
            geometry = mg.PointsGeometry(
                cloud.points.T.astype(np.float32), cloud.colors.T.astype(np.float32)
            )
            self._set_object(
                "reach", mg.Points(geometry, mg.PointsMaterial(size=0.8 * cloud.resolution))
            )
        self._reach_visible = True
        self._set_extent("reach", cloud.points)

    def _show_reach_quietly(self, visible: bool) -> None:
        """The panel's toggle: show or hide the drawn map (not redrawn, camera unmoved)."""
        if self.reach is None:
            raise InvalidArgument("no reachability map is shown (serve --reach DIR)")
        self._reach_visible = bool(visible)
        self._send(self._node("reach").set_property, "visible", bool(visible))
