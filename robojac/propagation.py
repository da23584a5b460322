"""Joint errors -> tool errors (chapter 6, section 6.2), to first order and through the true
forward kinematics.

An error ``dtheta`` in the joint positions moves the tool by ``dx = J dtheta`` to first order.
``J`` is the ``local_world_aligned`` frame Jacobian: rows ``(dp; dr)``, the displacement of the
frame's origin [m] and the rotation vector of the orientation change [rad], both in world axes.
The true deviation is measured the same way: ``dp = p(q + dtheta) - p(q)`` and
``dr = log3(R(q + dtheta) R(q)^T)``, so the two agree to second order in ``dtheta``.

API (results are frozen dataclasses with ``to_dict()``):

* :func:`propagate_errors` ``(robot, q, joint_errors, frame=None, kind="bound", *,
  monte_carlo=1000, seed=0) -> ErrorReport``:

  - ``kind="bound"``: ``joint_errors`` are bounds ``|dtheta_j| <= delta_j``. The worst case per
    task axis is ``sum_j |J_ij| delta_j``; ``position_error`` / ``orientation_error`` are the
    largest first-order ``|dp|`` / ``|dr|`` over the box (exact: the maximum of a convex
    function over a box is at a vertex; all ``2^(n-1)`` vertices are tried for up to 16 joints
    with a non-zero error, beyond that the bound ``sum_j |J_j| delta_j`` is reported).
  - ``kind="sigma"``: ``joint_errors`` are independent standard deviations. The tool
    covariance is ``J Sigma J^T`` (6, 6), ``Sigma = diag(sigma^2)``; ``position_error`` /
    ``orientation_error`` are the RMS values ``sqrt(trace)`` of its blocks, and the 1-sigma
    error ellipsoids (principal axes and semi-axis lengths) are given for position and for
    orientation. ``worst_case`` is then the per-axis stack-up ``sum_j |J_ij| sigma_j``.
  - a per-joint sensitivity table: joint ``j`` alone moves the tool by ``|J_p[:, j]| e_j`` [m]
    and turns it by ``|J_r[:, j]| e_j`` [rad]; its share of the total (of the variance for
    ``sigma``, exact since the joints are independent; of the stack-up for ``bound``); the most
    influential joint for position and for orientation.
  - a Monte Carlo check (``monte_carlo`` samples, uniform in the box or normal): every sample
    goes through the true forward kinematics and is compared with ``J dtheta``; the report says
    how large the first-order error is, absolutely and relative to the deviation itself.

* :func:`joint_error_effect` ``(robot, q, dtheta, frame=None) -> ErrorEffect``: one given
  joint error, first order and true. The chapter's example: ``planar_3r`` at home with
  ``dtheta = (0, 0.1, 0)`` gives ``dy = 0.1 (l2 + l3) = 0.2`` and no x error, to first order.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pinocchio as pin

from robojac._ties import canonical_sign, first_max_index, order_descending
from robojac.exceptions import InvalidArgument
from robojac.jacobian import jacobian
from robojac.model import JointPositions, Robot
from robojac.planar import Plane

__all__ = [
    "ErrorEffect",
    "ErrorEllipsoid",
    "ErrorReport",
    "JointSensitivity",
    "MonteCarloCheck",
    "joint_error_effect",
    "parse_joint_errors",
    "propagate_errors",
]

ErrorKind = Literal["bound", "sigma"]
KINDS: tuple[str, ...] = ("bound", "sigma")
LABELS: tuple[str, ...] = ("dx", "dy", "dz", "drx", "dry", "drz")
"""Task axes of the error vector: position [m] then rotation vector [rad], world axes."""

_MAX_VERTEX_JOINTS = 16
_CHI2_95_3DOF = 2.7954834829151074  # sqrt of the 95 % chi-square quantile, 3 degrees of freedom
# the same for 1, 2 and 3 degrees of freedom (sqrt(-2 ln 0.05) for 2)
SCALE_95 = {1: 1.959963984540054, 2: 2.447746830680816, 3: _CHI2_95_3DOF}

JointErrors = float | Sequence[float] | np.ndarray | Mapping[str, float]


# --------------------------------------------------------------------------------------------
# Results


@dataclass(frozen=True)
class ErrorEllipsoid:
    """A 1-sigma error ellipsoid ``{x : x^T C^-1 x <= 1}`` of a (k, k) covariance block ``C``
    (k = 3 for a full task; 2 for the position of a planar task, 1 for its rotation).

    Attributes:
        semi_axes: (k,) semi-axis lengths, descending [m or rad] (square roots of the
            eigenvalues of C). Multiply by :attr:`scale_95` (2.7955 in 3-D, 2.4477 in 2-D,
            1.96 in 1-D) for the 95 % ellipsoid of a normal error.
        axes: (3, k) unit principal directions as columns, in world axes.
    """

    semi_axes: np.ndarray
    axes: np.ndarray

    @property
    def scale_95(self) -> float:
        """Factor of the 95 % ellipsoid of a normal error of this dimension."""
        return SCALE_95.get(self.semi_axes.size, float("nan"))

    def to_dict(self) -> dict:
        return {
            "semi_axes": self.semi_axes.tolist(),
            "axes": self.axes.T.tolist(),  # one list per principal direction
            "scale_95": self.scale_95,
        }


@dataclass(frozen=True)
class JointSensitivity:
    """What one joint's error alone does to the tool.

    Attributes:
        joint: degree-of-freedom name.
        error: its error bound or standard deviation [rad or m].
        position: ``|J_p[:, j]| * error`` [m].
        orientation: ``|J_r[:, j]| * error`` [rad].
        position_share: its share of the position error in [0, 1] (of the variance for
            ``sigma``, of the stack-up for ``bound``).
        orientation_share: the same for orientation.
    """

    joint: str
    error: float
    position: float
    orientation: float
    position_share: float
    orientation_share: float

    def to_dict(self) -> dict:
        return {
            "joint": self.joint,
            "error": self.error,
            "position": self.position,
            "orientation": self.orientation,
            "position_share": self.position_share,
            "orientation_share": self.orientation_share,
        }


@dataclass(frozen=True)
class MonteCarloCheck:
    """First order against the true forward kinematics, over random joint errors.

    Attributes:
        samples: number of sampled joint errors; seed: the generator's seed.
        position_error: over the samples, the largest true ``|dp|`` (``bound``) or its RMS
            (``sigma``) [m]; orientation_error: the same for ``|dr|`` [rad].
        first_order_position_error, first_order_orientation_error: the same statistic of the
            first-order predictions ``J dtheta`` for the same samples.
        max_position_deviation: largest ``|dp_true - J_p dtheta|`` [m].
        max_orientation_deviation: largest ``|dr_true - J_r dtheta|`` [rad].
        relative_deviation: largest ``|dx_true - J dtheta|`` over the largest ``|J dtheta|``,
            position and orientation each, the larger of the two [-]: how far first order
            holds (about ``|dtheta| * curvature``; it shrinks linearly with the errors).
        worst_case_excess: (m,) per task row, by how much the largest true deviation exceeds the
            first-order ``worst_case`` [m, rad] (``bound`` only, else None): second-order
            terms, e.g. the x error of ``planar_3r`` at home that first order says is 0.
        covariance: (m, m) sample covariance of the true deviations (``sigma`` only).
        covariance_relative_error: ``||cov_true - J Sigma J^T||_F / ||J Sigma J^T||_F``
            (``sigma`` only; includes the sampling error, about ``sqrt(2 / samples)``).
    """

    samples: int
    seed: int | None
    position_error: float
    orientation_error: float
    first_order_position_error: float
    first_order_orientation_error: float
    max_position_deviation: float
    max_orientation_deviation: float
    relative_deviation: float
    worst_case_excess: np.ndarray | None = None
    covariance: np.ndarray | None = None
    covariance_relative_error: float | None = None

    def to_dict(self, labels: Sequence[str] = LABELS) -> dict:
        return {
            "samples": self.samples,
            "seed": self.seed,
            "position_error": self.position_error,
            "orientation_error": self.orientation_error,
            "first_order_position_error": self.first_order_position_error,
            "first_order_orientation_error": self.first_order_orientation_error,
            "max_position_deviation": self.max_position_deviation,
            "max_orientation_deviation": self.max_orientation_deviation,
            "relative_deviation": self.relative_deviation,
            "worst_case_excess": None
            if self.worst_case_excess is None
            else dict(zip(labels, self.worst_case_excess.tolist())),
            "covariance": None if self.covariance is None else self.covariance.tolist(),
            "covariance_relative_error": self.covariance_relative_error,
        }


@dataclass(frozen=True)
class ErrorReport:
    """Tool errors caused by joint errors at one configuration.

    Attributes:
        robot, frame: names.
        q: (n,) user joint positions [rad or m].
        kind: ``"bound"`` or ``"sigma"``.
        joint_names: (n,) degree-of-freedom names.
        joint_errors: (n,) bounds or standard deviations [rad or m].
        jacobian: (m, n) task rows of the ``local_world_aligned`` Jacobian (``labels``).
        labels: (m,) the task rows: ``dx dy dz drx dry drz`` (all six), a subset, or for a
            planar mechanism its planar task (``dx dy drz`` for the xy plane; ``du dv drn``
            along the plane axes of a tilted plane, see ``plane``).
        plane: the plane of a planar mechanism when its planar task was chosen by default.
        worst_case: (m,) ``sum_j |J_ij| e_j`` [m or rad per row].
        position_error: worst-case ``|dp|`` over the box (``bound``) or RMS ``|dp|``
            (``sigma``), first order [m].
        orientation_error: the same for the rotation ``|dr|`` [rad].
        worst_position_joint_errors: (n,) a box vertex giving ``position_error`` (``bound``,
            when found by vertex enumeration), else None.
        exact: False when ``position_error`` is the stack-up bound (more than 16 joints).
        covariance: (m, m) ``J Sigma J^T`` [m^2, m rad, rad^2] (``sigma`` only).
        ellipsoid_position, ellipsoid_orientation: 1-sigma ellipsoids (``sigma`` only).
        sensitivity: one :class:`JointSensitivity` per joint.
        most_influential_position, most_influential_orientation: joint names.
        monte_carlo: the check through the true forward kinematics (None if disabled).
    """

    robot: str
    frame: str
    q: np.ndarray
    kind: str
    joint_names: tuple[str, ...]
    joint_errors: np.ndarray
    jacobian: np.ndarray
    worst_case: np.ndarray
    position_error: float
    orientation_error: float
    worst_position_joint_errors: np.ndarray | None
    exact: bool
    covariance: np.ndarray | None
    ellipsoid_position: ErrorEllipsoid | None
    ellipsoid_orientation: ErrorEllipsoid | None
    sensitivity: tuple[JointSensitivity, ...]
    most_influential_position: str
    most_influential_orientation: str
    monte_carlo: MonteCarloCheck | None
    labels: tuple[str, ...] = LABELS
    plane: Plane | None = None

    def to_dict(self) -> dict:
        """What ``robojac errors --json`` prints."""
        ellipsoid = None
        if self.ellipsoid_position is not None and self.ellipsoid_orientation is not None:
            ellipsoid = {
                "position": self.ellipsoid_position.to_dict(),
                "orientation": self.ellipsoid_orientation.to_dict(),
            }
        if self.kind == "bound":
            meaning = (
                "first-order worst case over the joint-error box: position_error [m] = max "
                "|dp|, orientation_error [rad] = max |dr|; worst_case = sum_j |J_ij| e_j"
            )
        else:
            meaning = (
                "first order, independent joint standard deviations: position_error [m] and "
                "orientation_error [rad] are RMS values sqrt(trace(covariance block)); "
                "worst_case = sum_j |J_ij| sigma_j; ellipsoid semi-axes are 1-sigma"
            )
        return {
            "robot": self.robot,
            "frame": self.frame,
            "q": self.q.tolist(),
            "kind": self.kind,
            "meaning": meaning,
            "joint_errors": dict(zip(self.joint_names, self.joint_errors.tolist())),
            "position_error": self.position_error,
            "orientation_error": self.orientation_error,
            "exact": self.exact,
            "worst_position_joint_errors": None
            if self.worst_position_joint_errors is None
            else dict(zip(self.joint_names, self.worst_position_joint_errors.tolist())),
            "axes": list(self.labels),
            "planar": self.plane.to_dict() if self.plane is not None else None,
            "worst_case": dict(zip(self.labels, self.worst_case.tolist())),
            "covariance": None if self.covariance is None else self.covariance.tolist(),
            "ellipsoid": ellipsoid,
            "sensitivity": {
                "joints": [s.to_dict() for s in self.sensitivity],
                "most_influential": {
                    "position": self.most_influential_position,
                    "orientation": self.most_influential_orientation,
                },
            },
            "monte_carlo": None
            if self.monte_carlo is None
            else self.monte_carlo.to_dict(self.labels),
        }


@dataclass(frozen=True)
class ErrorEffect:
    """One joint error ``dtheta`` and the tool deviation it causes.

    Attributes:
        dtheta: (n,) the joint error [rad or m].
        first_order: (6,) ``J dtheta`` = (dp [m]; dr [rad]), world axes.
        true: (6,) the deviation through the forward kinematics, same layout.
        difference: (6,) ``true - first_order`` (second order in ``dtheta``).
    """

    dtheta: np.ndarray
    first_order: np.ndarray
    true: np.ndarray

    @property
    def difference(self) -> np.ndarray:
        return self.true - self.first_order

    def to_dict(self) -> dict:
        return {
            "dtheta": self.dtheta.tolist(),
            "first_order": dict(zip(LABELS, self.first_order.tolist())),
            "true": dict(zip(LABELS, self.true.tolist())),
            "difference": dict(zip(LABELS, self.difference.tolist())),
        }


# --------------------------------------------------------------------------------------------
# Input


def parse_joint_errors(
    robot: Robot, joint_errors: JointErrors, what: str = "joint error"
) -> np.ndarray:
    """Joint errors as a (dof,) array of finite numbers >= 0.

    Args:
        robot: the robot.
        joint_errors: one number (applies to every joint), ``dof`` numbers in
            ``robot.dof_names`` order, or a dict keyed by joint name (others 0).
        what: how to call them in messages.

    Raises:
        InvalidArgument: wrong count, unknown joint name, negative or non-finite value.
    """
    return _parse_errors(robot.name, robot.dof_names, joint_errors, what)


def _parse_errors(
    robot_name: str, names: Sequence[str], joint_errors: JointErrors, what: str
) -> np.ndarray:
    """:func:`parse_joint_errors` over the joints ``names`` (a closed chain's actuators)."""
    names = list(names)
    if isinstance(joint_errors, Mapping):
        out = np.zeros(len(names))
        index = {n: i for i, n in enumerate(names)}
        for key, value in joint_errors.items():
            if key not in index:
                raise InvalidArgument(
                    f"{what}: robot {robot_name!r} has no joint {key!r}; valid: {', '.join(names)}"
                )
            out[index[key]] = _number(value, what, key)
    else:
        try:
            arr = np.asarray(joint_errors, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InvalidArgument(f"{what}s must be numbers, got {joint_errors!r}") from None
        if arr.size == 1:
            arr = np.full(len(names), float(arr[0]))
        if arr.size != len(names):
            raise InvalidArgument(
                f"robot {robot_name!r} has {len(names)} degrees of freedom "
                f"({', '.join(names)}), got {arr.size} {what}s (give one value for all "
                "joints or one per joint)"
            )
        out = arr.copy()
    for name, v in zip(names, out):
        if not math.isfinite(v):
            raise InvalidArgument(f"{what} of {name!r} is {v}: it must be finite")
        if v < 0:
            raise InvalidArgument(f"{what} of {name!r} is {v:g}: it must be >= 0")
    return out


def _number(value, what: str, key: str) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InvalidArgument(f"{what} of {key!r} is not a number: {value!r}") from None


# --------------------------------------------------------------------------------------------
# True deviations


class _PoseSampler:
    """The frame's pose at perturbed configurations, in a private ``pin.Data``."""

    def __init__(self, robot: Robot, theta: np.ndarray, fid: int):
        self.model = robot.model
        self.data = robot.model.createData()
        self.fid = fid
        self.q0 = robot.to_pinocchio(theta)
        self.M = robot.velocity_map
        T0 = self._pose(self.q0)
        self.p0 = T0.translation.copy()
        self.R0t = T0.rotation.T.copy()

    def _pose(self, q: np.ndarray) -> pin.SE3:
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.fid]

    def deviation(self, dtheta: np.ndarray) -> np.ndarray:
        """(6,) (p - p0 [m]; log3(R R0^T) [rad]) after the joint error ``dtheta``.

        The error moves the configuration along the Jacobian's own coordinates
        (``pin.integrate`` of ``M dtheta``): the joint's position for every 1-DoF joint (a
        mimic follower moving with its leader), the base twist in its own frame for a
        free-flyer or planar base.
        """
        T = self._pose(pin.integrate(self.model, self.q0, self.M @ dtheta))
        out = np.empty(6)
        out[:3] = T.translation - self.p0
        out[3:] = pin.log3(T.rotation @ self.R0t)
        return out


class _ClosedPoseSampler(_PoseSampler):
    """A closed chain: an error of the actuators moves them, the loops close again (from the
    nominal assembly) and the frame's pose is read there."""

    def __init__(self, robot: Robot, config, fid: int):
        super().__init__(robot, config.joints, fid)
        self.robot = robot
        self.config = config

    def deviation(self, dtheta: np.ndarray) -> np.ndarray:
        from robojac.loops import assemble

        joints = assemble(self.robot, self.config.actuated + dtheta, start=self.config.joints)
        T = self._pose(self.robot.to_pinocchio(joints.joints))
        out = np.empty(6)
        out[:3] = T.translation - self.p0
        out[3:] = pin.log3(T.rotation @ self.R0t)
        return out


def joint_error_effect(
    robot: Robot, q: JointPositions, dtheta: Sequence[float] | np.ndarray, frame: str | None = None
) -> ErrorEffect:
    """The tool deviation caused by one joint error, first order and true.

    Args:
        robot: the robot.
        q: user joint positions (dof,) [rad or m].
        dtheta: (dof,) signed joint error [rad or m].
        frame: frame (default: the tool).

    Returns:
        An :class:`ErrorEffect` (rows ``dx dy dz drx dry drz``, world axes).
    """
    theta = robot.as_array(q)
    d = np.asarray(dtheta, dtype=float).reshape(-1)
    if d.size != robot.dof or not np.all(np.isfinite(d)):
        raise InvalidArgument(
            f"joint error: expected {robot.dof} finite numbers "
            f"({', '.join(robot.dof_names)}), got {dtheta!r}"
        )
    fid = robot.frame_id(frame)
    J = jacobian(robot, theta, frame, "local_world_aligned")
    true = _PoseSampler(robot, theta, fid).deviation(d)
    return ErrorEffect(dtheta=d, first_order=J @ d, true=true)


# --------------------------------------------------------------------------------------------
# Propagation


def propagate_errors(
    robot: Robot,
    q: JointPositions,
    joint_errors: JointErrors,
    frame: str | None = None,
    kind: ErrorKind = "bound",
    *,
    monte_carlo: int = 1000,
    seed: int | None = 0,
    axes: str | Sequence[str] | None = None,
) -> ErrorReport:
    """Propagate joint errors to the tool (see the module docstring).

    Args:
        robot: the robot.
        q: user joint positions (dof,) [rad or m] or a dict keyed by joint name. For a
            closed-chain robot: the actuated joints (or every joint by name); the errors are
            then the actuators' and the Monte Carlo check re-closes the loops for each sample.
        joint_errors: bounds (``kind="bound"``) or standard deviations (``kind="sigma"``)
            [rad or m]: one number for every joint, one per joint, or a dict by joint name.
        frame: frame (default: the tool).
        kind: ``"bound"`` or ``"sigma"``.
        monte_carlo: number of random joint errors pushed through the true forward
            kinematics (0: no check).
        seed: seed of the Monte Carlo generator (None: fresh entropy).
        axes: task rows (``"x,y,z"``, ``"all"``, ...; see :func:`robojac.singularity`);
            default: the planar task of a planar mechanism (``x, y, rz`` in its plane, or
            ``x, y``), else all six. Position errors are measured on the linear task rows,
            orientation errors on the angular ones.

    Returns:
        An :class:`ErrorReport`.

    Raises:
        InvalidArgument: bad errors, kind or sample count.
        FrameNotFound, InvalidConfiguration: bad frame or joint positions.
    """
    kind_ = str(kind).lower()
    if kind_ not in KINDS:
        raise InvalidArgument(f"unknown error kind {kind!r}; use one of: {', '.join(KINDS)}")
    if isinstance(monte_carlo, bool) or not isinstance(monte_carlo, (int, np.integer)):
        raise InvalidArgument(f"monte_carlo must be a whole number, got {monte_carlo!r}")
    if monte_carlo < 0:
        raise InvalidArgument(f"monte_carlo must be >= 0, got {monte_carlo}")
    fid = robot.frame_id(frame)
    frame_name = robot.model.frames[fid].name
    what = "joint error" if kind_ == "bound" else "joint sigma"
    from robojac.singularity import task_for

    task = task_for(robot, frame_name, "local_world_aligned", axes)
    labels = tuple(_error_label(lab) for lab in task.labels)
    lin = [i for i, lab in enumerate(task.labels) if lab[0] == "v"]
    ang = [i for i, lab in enumerate(task.labels) if lab[0] == "w"]
    if robot.loops is not None:  # a closed chain: errors of the actuators, loops re-closed
        from robojac.loops import configuration

        config = configuration(robot, q)
        theta = config.actuated
        names = tuple(robot.loops.actuated)
        errors = _parse_errors(robot.name, names, joint_errors, what)
        J6 = jacobian(robot, config, frame_name, "local_world_aligned")  # (6, n_a)
        sampler: _PoseSampler = _ClosedPoseSampler(robot, config, fid)
    else:
        theta = robot.as_array(q)
        names = tuple(robot.dof_names)
        errors = parse_joint_errors(robot, joint_errors, what)
        J6 = jacobian(robot, theta, frame_name, "local_world_aligned")  # (6, n)
        sampler = _PoseSampler(robot, theta, fid)
    J = task.apply(J6)  # (m, n)
    Jp, Jr = J[lin], J[ang]

    worst_case = np.abs(J) @ errors  # (m,)
    col_p = np.linalg.norm(Jp, axis=0) * errors  # (n,) [m]
    col_r = np.linalg.norm(Jr, axis=0) * errors  # (n,) [rad]

    covariance = ellipsoid_p = ellipsoid_r = None
    worst_vertex = None
    exact = True
    if kind_ == "bound":
        pos_err, worst_vertex, exact = _box_maximum(Jp, errors)
        rot_err, _, _ = _box_maximum(Jr, errors)
        share_p = _shares(col_p)
        share_r = _shares(col_r)
    else:
        covariance = (J * errors**2) @ J.T  # J diag(sigma^2) J^T, (m, m)
        covariance = (covariance + covariance.T) / 2
        C_p = covariance[np.ix_(lin, lin)]
        C_r = covariance[np.ix_(ang, ang)]
        pos_err = math.sqrt(max(float(np.trace(C_p)), 0.0)) if lin else 0.0
        rot_err = math.sqrt(max(float(np.trace(C_r)), 0.0)) if ang else 0.0
        # principal directions back in world axes through the task rows' directions
        ellipsoid_p = _ellipsoid(C_p, task.matrix[lin, :3]) if lin else None
        ellipsoid_r = _ellipsoid(C_r, task.matrix[ang, 3:]) if ang else None
        share_p = _shares(col_p**2)
        share_r = _shares(col_r**2)

    sensitivity = tuple(
        JointSensitivity(
            joint=n,
            error=float(e),
            position=float(p),
            orientation=float(r),
            position_share=float(sp),
            orientation_share=float(sr),
        )
        for n, e, p, r, sp, sr in zip(names, errors, col_p, col_r, share_p, share_r)
    )
    mc = None
    if monte_carlo > 0:
        mc = _monte_carlo(
            sampler, J, task.matrix, (lin, ang), errors, kind_, worst_case, covariance,
            monte_carlo, seed,
        )  # fmt: skip
    return ErrorReport(
        robot=robot.name,
        frame=frame_name,
        q=theta,
        kind=kind_,
        joint_names=names,
        joint_errors=errors,
        jacobian=J,
        worst_case=worst_case,
        position_error=float(pos_err),
        orientation_error=float(rot_err),
        worst_position_joint_errors=worst_vertex,
        exact=exact,
        covariance=covariance,
        ellipsoid_position=ellipsoid_p,
        ellipsoid_orientation=ellipsoid_r,
        sensitivity=sensitivity,
        most_influential_position=names[first_max_index(col_p)] if names else "",
        most_influential_orientation=names[first_max_index(col_r)] if names else "",
        monte_carlo=mc,
        labels=labels,
        plane=task.plane,
    )


def _error_label(row: str) -> str:
    """Task row label -> error label: ``vx`` -> ``dx``, ``wz`` -> ``drz``, ``wn`` -> ``drn``."""
    return ("d" if row[0] == "v" else "dr") + row[1:]


def _shares(values: np.ndarray) -> np.ndarray:
    total = float(np.sum(values))
    return values / total if total > 0 else np.zeros_like(values)


def _box_maximum(A: np.ndarray, bounds: np.ndarray) -> tuple[float, np.ndarray | None, bool]:
    """max |A x| over |x_j| <= bounds_j: (value, a maximising vertex, exact?)."""
    active = np.flatnonzero(bounds > 0)
    if active.size == 0:
        return 0.0, np.zeros_like(bounds), True
    if active.size > _MAX_VERTEX_JOINTS:
        return float(np.sum(np.linalg.norm(A[:, active], axis=0) * bounds[active])), None, False
    k = active.size
    # sign patterns with the first sign fixed (x and -x give the same norm): (2^(k-1), k)
    codes = np.arange(2 ** (k - 1))[:, None]
    signs = np.where((codes >> np.arange(k - 1)) & 1, -1.0, 1.0)
    signs = np.hstack([np.ones((signs.shape[0], 1)), signs])
    X = signs * bounds[active]  # (V, k)
    norms = np.linalg.norm(X @ A[:, active].T, axis=1)
    best = first_max_index(norms)
    vertex = np.zeros_like(bounds)
    vertex[active] = X[best]
    return float(norms[best]), vertex, True


def _ellipsoid(C: np.ndarray, directions: np.ndarray | None = None) -> ErrorEllipsoid:
    """The ellipsoid of a (k, k) covariance block; ``directions`` (k, 3) are the world
    directions of its rows (default: the world axes)."""
    w, V = np.linalg.eigh(C)
    order = order_descending(w)
    w = np.clip(w[order], 0.0, None)
    V = V[:, order]
    if directions is not None:
        V = directions.T @ V  # (3, k)
    for i in range(V.shape[1]):  # a deterministic sign: largest component positive
        V[:, i] = canonical_sign(V[:, i])
    return ErrorEllipsoid(semi_axes=np.sqrt(w), axes=V + 0.0)


def _monte_carlo(
    sampler: _PoseSampler,
    J: np.ndarray,
    task_matrix: np.ndarray,
    blocks: tuple[list[int], list[int]],
    errors: np.ndarray,
    kind: str,
    worst_case: np.ndarray,
    covariance: np.ndarray | None,
    samples: int,
    seed: int | None,
) -> MonteCarloCheck:
    rng = np.random.default_rng(seed)
    n = errors.size
    if kind == "bound":
        D = rng.uniform(-1.0, 1.0, size=(samples, n)) * errors
    else:
        D = rng.standard_normal(size=(samples, n)) * errors
    true = np.array([sampler.deviation(d) for d in D]) @ task_matrix.T  # (N, m)
    lin = D @ J.T  # (N, m)
    dev = true - lin
    p, r = blocks
    tp = np.linalg.norm(true[:, p], axis=1)
    tr = np.linalg.norm(true[:, r], axis=1)
    lp = np.linalg.norm(lin[:, p], axis=1)
    lr = np.linalg.norm(lin[:, r], axis=1)
    dp = np.linalg.norm(dev[:, p], axis=1)
    dr = np.linalg.norm(dev[:, r], axis=1)

    def stat(x: np.ndarray) -> float:
        return float(np.max(x)) if kind == "bound" else float(np.sqrt(np.mean(x**2)))

    rel = []
    for d, ref in ((dp, lp), (dr, lr)):
        top = float(np.max(ref))
        if top > 0:
            rel.append(float(np.max(d)) / top)
    excess = cov_true = cov_err = None
    if kind == "bound":
        excess = np.clip(np.max(np.abs(true), axis=0) - worst_case, 0.0, None)
    else:
        cov_true = true.T @ true / samples  # the mean error is 0 to first order
        norm = float(np.linalg.norm(covariance))
        cov_err = float(np.linalg.norm(cov_true - covariance)) / norm if norm > 0 else 0.0
    return MonteCarloCheck(
        samples=int(samples),
        seed=seed,
        position_error=stat(tp),
        orientation_error=stat(tr),
        first_order_position_error=stat(lp),
        first_order_orientation_error=stat(lr),
        max_position_deviation=float(np.max(dp)),
        max_orientation_deviation=float(np.max(dr)),
        relative_deviation=max(rel) if rel else 0.0,
        worst_case_excess=excess,
        covariance=cov_true,
        covariance_relative_error=cov_err,
    )
