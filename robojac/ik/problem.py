"""The residual: what IK needs of a robot and a frame (:class:`_Static`, cached), and one target's
f(theta) and df/dtheta on Pinocchio (:class:`_Problem`).
"""

from __future__ import annotations

import math
import operator
import threading
import weakref
from typing import Any

import numpy as np
import pinocchio as pin

from robojac.exceptions import InvalidArgument
from robojac.ik.kernel import _ChainKinematics, _Kernel, _numba_module
from robojac.ik.restarts import _SEED_RESTARTS, _SEED_ROTATION_WEIGHT, _SEED_STREAM, _SEEDS
from robojac.ik.targets import AXES, _target_vectors
from robojac.model import Robot
from robojac.planar import detect_plane

_SUPPORTED_JOINTS = ("revolute", "continuous", "prismatic")
_PLAIN_JOINTS = ("revolute", "prismatic")


class _Static:
    """What IK needs of a robot and a frame, built once per (robot, frame) and cached."""

    def __init__(self, robot: Robot, fid: int):
        if robot.loops is not None:  # the tree's IK would ignore the loops: a wrong "success"
            raise InvalidArgument(
                f"robot {robot.name!r} is a closed chain ({len(robot.loops.closures)} loop "
                "closures): solve_ik and solve_ik_batch would solve its tree with the loops "
                "open; use robojac.parallel.solve_closed_ik (what `robojac ik` runs on it)"
            )
        for j in robot.joints:
            if j.type not in _SUPPORTED_JOINTS:
                raise InvalidArgument(
                    f"inverse kinematics supports revolute, continuous and prismatic joints; "
                    f"joint {j.name!r} of robot {robot.name!r} is {j.type}"
                )
        if robot.dof == 0:
            raise InvalidArgument(f"robot {robot.name!r} has no degree of freedom to solve for")
        self._robot_ref = weakref.ref(robot)  # the cache must not keep robots alive
        self.fid = fid
        self.frame = robot.model.frames[fid].name
        self.dof = robot.dof
        self.lower = robot.lower
        self.upper = robot.upper
        self.bounded = np.isfinite(self.lower) | np.isfinite(self.upper)
        self.continuous = np.zeros(self.dof, dtype=bool)
        self.angular = np.zeros(self.dof, dtype=bool)
        for j in robot.joints:
            if j.dof_index is not None:
                self.continuous[j.dof_index] = j.type == "continuous"
                self.angular[j.dof_index] = j.type in ("revolute", "continuous")
        self.revolute = self.angular & ~self.continuous
        self.has_revolute = bool(self.revolute.any())
        self.has_continuous = bool(self.continuous.any())
        # revolute joints whose range spans a full turn wrap round instead of stopping
        self.wraps = self.angular & self.bounded & (self.upper - self.lower >= 2 * math.pi - 1e-9)
        self.clipped = self.bounded & ~self.wraps
        self.has_clipped = bool(self.clipped.any())
        self.has_wraps = bool(self.wraps.any())
        self.clip_lower = np.where(self.clipped, self.lower, -np.inf)
        self.clip_upper = np.where(self.clipped, self.upper, np.inf)
        self.clip_lower_list = self.clip_lower.tolist()  # for the limit rule, joint by joint
        self.clip_upper_list = self.clip_upper.tolist()
        self.lower_list = self.lower.tolist()  # for checks of one q without numpy's overhead
        self.upper_list = self.upper.tolist()
        self.revolute_list = np.flatnonzero(self.revolute).tolist()
        self.wraps_list = self.wraps.tolist()
        # Robot.random_configurations' sampling box (unlimited joints: [-pi, pi]), so that
        # random starts need not run its loop over the joints
        self.sample_lower = np.where(np.isfinite(self.lower), self.lower, -math.pi)
        self.sample_span = (
            np.where(np.isfinite(self.upper), self.upper, math.pi) - self.sample_lower
        )
        # the user joints that move the frame: its parent joint's supports, a mimic follower
        # standing for its leader; restarts (seeded and random) set only these (the others, e.g.
        # another leg or the fingers, keep their start) and postures are told apart by these only
        by_name = {j.name: j for j in robot.joints}
        supports = set(robot.model.supports[robot.model.frames[fid].parentJoint])
        self.support = np.zeros(self.dof, dtype=bool)
        for j in robot.joints:
            if j.pin_id in supports:
                lead = j if j.mimic is None else by_name[j.mimic.leader]
                self.support[lead.dof_index : lead.dof_index + j.nv] = True
        self.all_support = bool(self.support.all())
        self.fixed_columns = np.flatnonzero(~self.support)
        self.model = robot.model
        # the solvers' pin.Data (_Problem.evaluate, _Static.seed_table), apart from the robot's
        # own so that IK never disturbs its cached kinematics
        self.data = robot.model.createData()
        # the independent check's own pin.Data (check.verify, _batch_finish): no solver uses it
        self.check_data = robot.model.createData()
        # one solve of this (robot, frame) at a time (solve_ik, solve_ik_batch hold it): the data
        # above, the kernel's workspace and the problems' buffers are shared by its solves, and
        # Python may switch threads between any two of their steps
        self.lock = threading.RLock()
        self._kernel: _Kernel | bool | None = False  # False: not built yet
        self._planar: bool | None = None
        self._seeds: tuple[np.ndarray, np.ndarray, float, np.ndarray] | None = None
        self._seed_w: dict[tuple[str, ...], np.ndarray | None] = {}
        self._tasks: dict[tuple[str, ...], dict] = {}
        self._classes: dict[tuple[str, ...], type[_Problem]] = {}
        M = robot.velocity_map
        self.M = None if M.shape[0] == M.shape[1] and np.array_equal(M, np.eye(len(M))) else M
        self.plain = robot.nq == robot.dof and all(
            j.type in _PLAIN_JOINTS and j.mimic is None for j in robot.joints
        )
        self._lin: tuple[np.ndarray, ...] | None = None
        self._cs: tuple[np.ndarray, ...] | None = None
        if not self.plain:
            self._build_q_map(robot)

    def _build_q_map(self, robot: Robot) -> None:
        lin: list[tuple[int, int, float, float]] = []
        cs: list[tuple[int, int, float, float]] = []
        by_name = {j.name: j for j in robot.joints}
        for j in robot.joints:
            if j.mimic is None:
                col, mul, off = j.dof_index, 1.0, 0.0
            else:
                col = by_name[j.mimic.leader].dof_index
                mul, off = j.mimic.multiplier, j.mimic.offset
            (cs if j.type == "continuous" else lin).append((j.idx_q, col, mul, off))
        for rows, name in ((lin, "_lin"), (cs, "_cs")):
            if rows:
                iq, col, mul, off = (np.array(v) for v in zip(*rows))
                setattr(self, name, (iq.astype(int), col.astype(int), mul, off))

    def q_pin(self, theta: np.ndarray) -> np.ndarray:
        """User joint positions theta (..., dof) -> Pinocchio q (..., nq), row by row as
        :meth:`Robot.to_pinocchio` maps them (tested equal); theta itself when the map is the
        identity."""
        if self.plain:
            return theta
        q = np.empty((*theta.shape[:-1], self.model.nq))
        qT = q.T  # joints first, whatever the shape (indexing q[..., iq] costs twice as much)
        if self._lin is not None:
            iq, col, mul, off = self._lin
            qT[iq] = (mul * theta.take(col, -1) + off).T
        if self._cs is not None:
            iq, col, mul, off = self._cs
            a = (mul * theta.take(col, -1) + off).T
            qT[iq] = np.cos(a)
            qT[iq + 1] = np.sin(a)
        return q

    def planar(self) -> bool:
        """Whether the robot is a planar mechanism for this frame
        (:func:`robojac.planar.detect_plane`), found on first use."""
        if self._planar is None:
            self._planar = detect_plane(self.robot, self.frame) is not None
        return self._planar

    def kernel(self) -> _Kernel | None:
        """The compiled lm/dls for this chain (None for a chain it does not model), built on
        first use."""
        if self._kernel is False:
            chain = _ChainKinematics.build(self)
            self._kernel = None if chain is None else _Kernel(self, _numba_module(), chain)
        return self._kernel  # type: ignore[return-value]

    def seed_table(self) -> tuple[np.ndarray, np.ndarray]:
        """The restart seeds: (_SEEDS, dof) configurations uniform within the limits (as
        :func:`_random_starts`, from the fixed stream _SEED_STREAM) and (_SEEDS, 12) the frame's
        pose at each by Pinocchio, laid out as a target vector (position, transposed rotation
        row-major). Built on first use (~3 ms)."""
        if self._seeds is None:
            rng = np.random.default_rng(_SEED_STREAM)
            theta = self.sample_lower + self.sample_span * rng.random((_SEEDS, self.dof))
            H = _frame_poses(self, self.q_pin(theta), self.data)
            poses = _target_vectors(H[:, :3, 3], H[:, :3, :3])
            p = poses[:, :3]
            spread = float(((p - p.mean(0)) ** 2).sum(1).max())
            self._seeds = (theta, poses, spread if spread > 0 else 1.0, poses.T.copy())
        return self._seeds[0], self._seeds[1]

    def seed_poses_T(self) -> np.ndarray:
        """(12, _SEEDS): :meth:`seed_table`'s poses, a seed a column (the kernel's layout)."""
        self.seed_table()
        return self._seeds[3]  # type: ignore[index]

    def seed_weights(self, task: dict) -> np.ndarray | None:
        """(12,) weights of the squared differences between a seed's pose vector and a target
        vector (see _SEED_ROTATION_WEIGHT), or None when the task has no row they measure
        (then every restart is random)."""
        axes = task["axes"]
        if axes not in self._seed_w:
            self.seed_table()
            w = np.zeros(12)
            w[task["pos_index"]] = 1.0
            if len(task["rot_rows"]) == 3:
                w[3:] = _SEED_ROTATION_WEIGHT * self._seeds[2]  # type: ignore[index]
            self._seed_w[axes] = w if w.any() else None
        return self._seed_w[axes]

    def nearest_seeds(
        self, task: dict, targets: np.ndarray, kernel: _Kernel | None = None
    ) -> np.ndarray:
        """(n, K) rows of the seed table nearest each target vector of targets (n, 12),
        nearest first, K = _SEED_RESTARTS; (n, 0) when :meth:`seed_weights` is None. With a
        ``kernel``, its compiled ranking (``_numba.nearest_seeds``, ~1 us a target against
        numpy's ~15 us; the two agree but for rounding, tested)."""
        w = self.seed_weights(task)
        targets = np.atleast_2d(targets)
        if w is None:
            return np.empty((len(targets), 0), dtype=np.int64)
        _, poses = self.seed_table()
        K = _SEED_RESTARTS
        if kernel is not None:
            P = self.seed_poses_T()
            return np.array([kernel.mod.nearest_seeds(P, w, t, K) for t in targets])
        cols = np.flatnonzero(w)
        out = np.empty((len(targets), K), dtype=np.int64)
        for a in range(0, len(targets), 64):  # (64, _SEEDS, 12) at most at a time
            diff = poses[None, :, cols] - targets[a : a + 64, None, cols]
            d = (diff * diff) @ w[cols]  # (n, _SEEDS)
            part = np.argpartition(d, K - 1, axis=1)[:, :K]
            order = np.argsort(np.take_along_axis(d, part, 1), axis=1, kind="stable")
            out[a : a + 64] = np.take_along_axis(part, order, 1)
        return out

    def seed_starts(self, rows: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """Seeds ``rows`` (n,) as starts (n, dof): their joints that move the frame, theta's
        (n, dof) for the others."""
        out = np.array(theta, dtype=float)
        sup = self.support
        out[:, sup] = self.seed_table()[0][rows][:, sup]
        return out

    def task(self, axes: tuple[str, ...]) -> dict:
        """What a task's axes imply (row indices, flags), cached per axes."""
        info = self._tasks.get(axes)
        if info is None:
            rows = np.array([AXES.index(a) for a in axes], dtype=np.int64)
            pos_rows = [int(i) for i in rows if i < 3]
            rot_rows = [int(i) for i in rows if i >= 3]
            info = {
                "axes": axes,
                "rows": rows,
                "pos_rows": pos_rows,
                "rot_rows": rot_rows,
                "pos_index": np.array(pos_rows, dtype=int),
                "rot_index": np.array(rot_rows, dtype=int) - 3,
                "m": len(axes),
                "full": axes == AXES,
                "pos_only": not rot_rows,
                "has_pos": bool(pos_rows),
                "has_rot": bool(rot_rows),
            }
            self._tasks[axes] = info
        return info

    def problem_class(self, axes: tuple[str, ...]) -> type[_Problem]:
        """The :class:`_Problem` subclass of this (robot, frame) on these axes, made once per
        axes: this object's attributes and the task's (:meth:`task`, also as ``task_info``)
        are its class attributes, shared and read-only, so that a problem sets only its target
        (copying the ~90 shared attributes into every problem cost ~3 us a solve)."""
        cls = self._classes.get(axes)
        if cls is None:
            attrs = {**self.__dict__, **self.task(axes), "task_info": self.task(axes)}
            attrs["st"] = self
            del attrs["_classes"]
            cls = type(f"_Problem[{self.frame}: {' '.join(axes)}]", (_Problem,), attrs)
            self._classes[axes] = cls
        return cls

    @property
    def robot(self) -> Robot:
        robot = self._robot_ref()
        if robot is None:  # pragma: no cover - callers hold the robot
            raise RuntimeError("the robot of this IK cache entry is gone")
        return robot


# H.T's flat indices of a target vector's entries: (H03, H13, H23), then the columns of R
_POSE_TO_VECTOR = np.array([12, 13, 14, 0, 1, 2, 4, 5, 6, 8, 9, 10])

_STATIC_CACHE: dict[tuple[int, int], tuple[weakref.ref, _Static]] = {}


_BY_ARGUMENT: dict[tuple[int, str | None], tuple[weakref.ref, _Static]] = {}


def _static(robot: Robot, frame: str | None) -> _Static:
    """The IK cache entry of (robot, frame), made on first use (then found by the frame
    argument as given, without resolving the name again)."""
    try:
        hit = _BY_ARGUMENT.get((id(robot), frame))
    except TypeError:  # an unhashable frame: robot.frame_id refuses it
        hit = None
    if hit is not None and hit[0]() is robot:
        return hit[1]
    st = _static_of_id(robot, robot.frame_id(frame))
    _BY_ARGUMENT[(id(robot), frame)] = (weakref.ref(robot), st)
    weakref.finalize(robot, _BY_ARGUMENT.pop, (id(robot), frame), None).atexit = False
    return st


def _static_of_id(robot: Robot, fid: int) -> _Static:
    key = (id(robot), fid)
    hit = _STATIC_CACHE.get(key)
    if hit is not None and hit[0]() is robot:
        return hit[1]
    st = _Static(robot, fid)
    _STATIC_CACHE[key] = (weakref.ref(robot), st)
    weakref.finalize(robot, _STATIC_CACHE.pop, key, None).atexit = False
    return st


class _Problem:
    """Robot + frame + task axes + target; evaluates f(theta) and df/dtheta quickly.

    Works in user joint positions theta (dof,). For revolute, continuous and prismatic joints a
    user coordinate is also the tangent coordinate, so ``theta - h`` is a valid step and the user
    Jacobian is ``J_pin @ velocity_map``.
    """

    st: _Static  # the shared attributes: class attributes of problem_class's subclass
    task_info: dict  # the task's flags (:meth:`_Static.task`)
    kernel: _Kernel | None = None  # set by the caller that wants the compiled loop
    kvec: np.ndarray | None = None  # the kernel's target and settings, see _Kernel.kvec
    kvec_key: tuple | None = None

    def __new__(
        cls, robot: Robot, frame: str | None, axes: tuple[str, ...], target: pin.SE3
    ) -> _Problem:
        prob = object.__new__(_static(robot, frame).problem_class(axes))
        H = target.homogeneous
        prob._set_target(H[:3, 3], H[:3, :3])
        return prob

    @classmethod
    def for_target(
        cls, st: _Static, axes: tuple[str, ...], position: np.ndarray, rotation: np.ndarray
    ) -> _Problem:
        """The problem of one target: ``position`` (3,) [m], ``rotation`` (3, 3)."""
        prob = object.__new__(st.problem_class(axes))
        prob._set_target(position, rotation)
        return prob

    @classmethod
    def for_pose(cls, st: _Static, axes: tuple[str, ...], H: np.ndarray) -> _Problem:
        """The problem of one target given as its (4, 4) homogeneous matrix H."""
        return cls.for_pose_of(st.problem_class(axes), H)

    @staticmethod
    def for_pose_of(problem_class: type[_Problem], H: np.ndarray) -> _Problem:
        """:meth:`for_pose` with the class of :meth:`_Static.problem_class` already found."""
        prob = object.__new__(problem_class)
        prob._set_vector(H.T.take(_POSE_TO_VECTOR))
        return prob

    def _set_target(self, position: np.ndarray, rotation: np.ndarray) -> None:
        vec = np.empty(12)  # _target_vectors' layout, for one target without its overhead
        vec[:3] = position
        vec[3:].reshape(3, 3)[:] = rotation.T
        self._set_vector(vec)

    def _set_vector(self, vec: np.ndarray) -> None:
        """The target as its vector (12,): position, then the transposed rotation row-major."""
        self.target_vec = vec

    @property
    def p_target(self) -> np.ndarray:
        """(3,) the target position [m] (a view of ``target_vec``)."""
        return self.target_vec[:3]

    @property
    def R_target_T(self) -> np.ndarray:
        """(3, 3) the target rotation, transposed (a view of ``target_vec``)."""
        return self.target_vec[3:].reshape(3, 3)

    def evaluate(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """-> (f (m,), df/dtheta (m, dof)) at theta, see the module docstring."""
        J = pin.computeFrameJacobian(
            self.model, self.data, self.st.q_pin(theta), self.fid, pin.LOCAL_WORLD_ALIGNED
        )  # (6, nv); also places the frame in data.oMf
        if J.ndim == 1:  # Pinocchio returns (6,) when nv == 1
            J = J.reshape(6, 1)
        if self.M is not None:
            J = J @ self.M
        oMf = self.data.oMf[self.fid]
        if self.pos_only:
            e = oMf.translation - self.p_target
            if self.m == 3:
                return e, J[:3]
            return e[self.rows], J[self.rows]
        Re = oMf.rotation @ self.R_target_T
        e = np.empty(6)
        e[:3] = oMf.translation - self.p_target
        e[3:] = pin.log3(Re)
        J[3:] = (pin.Jlog3(Re) @ Re.T) @ J[3:]  # Jl^-1(f_rot) omega
        if self.full:
            return e, J
        return e[self.rows], J[self.rows]

    def clip(self, theta: np.ndarray) -> np.ndarray:
        return np.minimum(np.maximum(theta, self.lower), self.upper)

    def inside(self, q: np.ndarray) -> bool:
        """Whether q (dof,) is within the joint limits."""
        ql = q.tolist()
        return all(map(operator.le, self.lower_list, ql)) and all(
            map(operator.le, ql, self.upper_list)
        )

    def tidy(self, theta: np.ndarray) -> np.ndarray:
        """Same pose, tidier numbers: continuous joints wrapped to [-pi, pi), revolute joints
        outside their limits shifted by a multiple of 2 pi into them when one fits."""
        q = np.array(theta, dtype=float)
        if self.has_continuous:
            c = self.continuous
            q[c] = (q[c] + math.pi) % (2 * math.pi) - math.pi
        if self.has_revolute:  # Python floats: a numpy scalar per joint costs more than this
            ql = q.tolist()
            lower, upper = self.lower_list, self.upper_list
            moved = False
            for i in self.revolute_list:
                x = ql[i]
                if lower[i] <= x <= upper[i]:
                    continue
                k = math.ceil((lower[i] - x) / (2 * math.pi))
                shifted = x + 2 * math.pi * k
                if shifted <= upper[i]:
                    ql[i] = shifted
                elif self.wraps_list[i]:  # a range of 2 pi less rounding: the same angle, clipped
                    ql[i] = min(max(shifted - 2 * math.pi, lower[i]), upper[i])
                else:
                    continue
                moved = True
            if moved:
                q = np.array(ql)
        return q


def _frame_poses(st: _Static, Qp: np.ndarray, data: Any) -> np.ndarray:
    """(n, 4, 4) Pinocchio's placement of the frame at configurations Qp (n, nq), computed in
    ``data``: ``forwardKinematics`` and ``updateFramePlacement`` row by row."""
    model, fid = st.model, st.fid
    fk, place = pin.forwardKinematics, pin.updateFramePlacement
    poses: list[np.ndarray] = []  # one array at the end: ~10 % less than writing H[k] by rows
    add = poses.append
    for q in Qp:
        fk(model, data, q)
        add(place(model, data, fid).homogeneous)  # one conversion per pose
    return np.concatenate(poses).reshape(len(Qp), 4, 4)  # ~0.1 us a pose less than np.array
