"""The overlays drawn on the robot: screw axes, frames, the manipulability ellipsoid, the lost
directions and an animated trace (a part of :class:`robojac.Viewer`).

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

Each is redrawn by :meth:`Viewer.display` for the new configuration.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from robojac._ties import canonical_sign
from robojac.exceptions import InvalidArgument
from robojac.model import JointPositions
from robojac.viewer.scene import (
    _COLORS,
    _SPHERE_POINTS,
    Ellipsoid,
    LostDirections,
    ScrewAxis,
    _configurations,
    _homogeneous,
    _locked,
    _Scene,
)

OVERLAYS = ("screws", "ellipsoid", "frames", "lost", "trace")
"""Overlay names for ``--show`` and :meth:`Viewer.set_visible`."""


class _Overlays(_Scene):
    """The overlays of :class:`robojac.Viewer` (drawn through :class:`_Scene`'s plumbing)."""

    # -- overlays -------------------------------------------------------------------------------

    @_locked
    def set_visible(self, name: str, visible: bool = True) -> None:
        """Show or hide ``robot``, an overlay (``screws``, ``ellipsoid``, ``frames``,
        ``lost``, ``trace``) or the reachability map (``reach``, see
        :meth:`~robojac.Viewer.show_reach`) without recomputing it."""
        if name not in ("robot", "reach", *OVERLAYS):
            raise InvalidArgument(
                f"unknown scene part {name!r}; use one of: robot, reach, {', '.join(OVERLAYS)}"
            )
        if name == "reach":
            self._show_reach_quietly(visible)
            self._changed({"reach": bool(visible)})
            return
        self._send(self._node(name).set_property, "visible", bool(visible))

    @_locked
    def hide(self, name: str) -> None:
        """Remove overlay ``name`` (it is no longer redrawn by :meth:`display`) and refit the
        camera to what remains."""
        if name not in OVERLAYS:
            raise InvalidArgument(f"unknown overlay {name!r}; use one of: {', '.join(OVERLAYS)}")
        framed = name in self._extents
        self._hide_quietly(name)
        if framed:
            self._refit()
        self._changed({name: False})

    def _hide_quietly(self, name: str) -> None:
        """Remove overlay ``name`` without moving the camera or telling the pages."""
        self._overlays.pop(name, None)
        self._delete(name)
        self._extents.pop(name, None)

    def _show_quietly(self, name: str) -> None:
        """Draw overlay ``name`` without moving the camera or telling the pages."""
        getattr(self, _DRAW_METHODS[name])()

    @_locked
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
        self._changed(dict.fromkeys(names, True))
        return drawn

    @_locked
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
        theta = self._q if q is None else self._tree_q(q)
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

    @_locked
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
        self._changed({"screws": True})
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

    @_locked
    def show_frames(self, frames: Sequence[str] | None = None, length: float | None = None) -> None:
        """Draw frames as red/green/blue (x/y/z) axes; default the viewer's tool frame. The
        camera is refitted to include them.

        Args:
            frames: frame names.
            length: axis length [m] (default: 15 % of the robot's size).
        """
        self._draw_frames(frames, length)
        self._refit()
        self._changed({"frames": True})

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

    @_locked
    def ellipsoid(self, q: JointPositions | None = None) -> Ellipsoid:
        """The translational manipulability ellipsoid of the viewer's frame at ``q``."""
        theta = self._q if q is None else self._tree_q(q)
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

    @_locked
    def show_ellipsoid(self, opacity: float = 0.45) -> Ellipsoid:
        """Draw the translational manipulability (velocity) ellipsoid at the tool frame.

        The semi-axes are the singular values of the linear rows of the Jacobian, times
        :attr:`Ellipsoid.scale` (fixed at the first call), and at least 2 % of the largest so
        that a flat ellipsoid (a planar arm) shows as a disc. The camera is refitted to
        include it.
        """
        e = self._draw_ellipsoid(opacity)
        self._refit()
        self._changed({"ellipsoid": True})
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

    @_locked
    def lost_directions(self, q: JointPositions | None = None, tol: float = 1e-6) -> LostDirections:
        """The twist directions the viewer's frame loses at ``q`` (see :class:`LostDirections`).

        Args:
            q: configuration (default: shown).
            tol: singular values below ``tol * sigma_max`` count as zero.
        """
        theta = self._q if q is None else self._tree_q(q)
        J = self._jacobian(theta)  # (6, dof)
        S = np.linalg.svd(J, compute_uv=False)
        smax = max(float(S.max()) if S.size else 0.0, 1e-12)
        threshold = tol * smax
        rank = int(np.count_nonzero(np.greater(S, threshold)))
        # the generic range: the span of the Jacobian a little away from q (seeded)
        Jn = self._jacobian(self._near(theta))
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

    def _near(self, theta: np.ndarray) -> np.ndarray:
        """A configuration 1e-3 (rad or m) from ``theta`` in a seeded direction: for a closed
        chain the actuators move and the loops are closed again (``theta`` itself when no
        neighbour assembles)."""
        rng = np.random.default_rng(0)
        loops = self.robot.loops
        n = theta.size if loops is None else len(loops.actuated)
        step = rng.normal(size=n)
        step *= 1e-3 / max(float(np.linalg.norm(step)), 1e-12)
        if loops is None:
            return theta + step
        from robojac.loops import AssemblyError, assemble

        for sign in (1.0, -1.0):
            try:
                actuated = theta[loops.actuated_index] + sign * step
                return assemble(self.robot, actuated, start=theta).joints
            except AssemblyError:
                continue
        return theta

    @_locked
    def show_lost_directions(self, tol: float = 1e-6) -> LostDirections:
        """Draw, at the tool, the directions lost at the shown (singular) configuration: the
        linear part of each lost twist as a pink arrow, the angular part (an axis of rotation)
        as a purple one. Draws nothing away from singularities. The camera is refitted to
        include the arrows."""
        lost = self._draw_lost_directions(tol)
        self._refit()
        self._changed({"lost": True})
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

    @_locked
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

        configs = []
        shown = self._q
        try:
            for q in _configurations(trace):  # a closed chain: each assembled from the last
                configs.append(self._tree_q(q))
                if self.robot.loops is not None:
                    self._q = configs[-1]
        finally:
            self._q = shown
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

    def _redraw_overlays(self) -> None:
        """Redraw the overlays shown, for the configuration shown (camera unmoved)."""
        for name, options in list(self._overlays.items()):
            getattr(self, _DRAW_METHODS[name])(**options)


_DRAW_METHODS = {
    "screws": "_draw_screws",
    "ellipsoid": "_draw_ellipsoid",
    "frames": "_draw_frames",
    "lost": "_draw_lost_directions",
}
"""Overlay name -> the method that draws it without moving the camera (``trace`` is drawn by
:meth:`Viewer.animate`)."""
