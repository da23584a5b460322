"""Singularities (chapter 6, section 6.2): SVD metrics, lost directions, classification.

A configuration is *singular* when the Jacobian has less than maximal rank: to first order the
tool cannot move in some direction. :func:`singularity` measures how close a configuration is
to that and says what is lost::

    report = robojac.singularity(robot, q)                 # full twist, local_world_aligned
    report = robojac.singularity(planar, q)                # a planar arm: x, y, rz in its plane
    report = robojac.singularity(planar, q, axes="x,y")    # only the rows vx, vy
    report.rank, report.singular, report.singular_values, report.lost_directions[0].text

API (all results are frozen dataclasses with ``to_dict()``):

* :func:`singularity` ``(robot, q, frame=None, reference="local_world_aligned", axes=None,
  rtol=1e-9, geometry_tol=1e-6) -> SingularityReport``.
* :func:`task_for` ``(robot, frame, reference, axes) -> Task``: the task an analysis uses:
  ``axes`` when given, else the planar task of a planar mechanism (:mod:`robojac.planar`: x, y
  and the rotation about the normal, in the plane's axes; x, y below three degrees of freedom),
  else all six rows. Every analysis (errors, sweep, report) takes its task from here.
* :func:`task_rows` ``(reference, axes) -> (row indices, row labels)``: which rows of a
  :func:`robojac.jacobian` matrix a task keeps (``x y z`` the linear rows, ``rx ry rz`` the
  angular rows, whatever the row order of the reference).
* :func:`analyse_jacobian` ``(J, ...) -> SingularityReport``: the same numbers for a Jacobian
  you already have (no robot, no classification); :func:`classify` ``(robot, q, frame)`` the
  6R classification alone.
* :func:`rank_threshold` ``(singular_values, rtol)``: the absolute threshold below which a
  singular value counts as zero (``rtol * sigma_max``).

Definitions. ``J`` is the (m, n) task Jacobian (m selected rows, n = ``robot.dof``) and
``sigma_1 >= ... >= sigma_k`` its k = min(m, n) singular values. The rank counts the
``sigma_i > rtol * sigma_1``; the configuration is singular when rank < k. Yoshikawa's
manipulability is ``sqrt(det(J J^T))`` for m <= n; for m > n (more task rows than joints, where
that determinant is always 0) robojac reports ``sqrt(det(J^T J))``; both equal the product of
the k singular values. The translational and rotational manipulabilities use only the linear or
only the angular rows among the selected ones. The condition number is ``sigma_1 / sigma_k``
(infinite at an exact singularity; JSON ``null``), its inverse ``sigma_k / sigma_1`` lies in
[0, 1]. ``sigma_k`` is the distance to singularity: the smallest change of J (2-norm) that
makes it singular.

Lost directions are the left singular vectors of the vanishing singular values: task
velocities the joints cannot produce, to first order. When m > n the unreachable directions
form a larger space (m - rank); the lost ones are then taken as the part of it that the
Jacobian's own derivatives point into (the directions the range moves into as the arm leaves
the singularity), so that, e.g., ``planar_3r`` at home with all six rows loses "translation
along +x" and not an arbitrary mix of the never-reachable z, rx, ry. The null space is spanned
by the right singular vectors of the vanishing singular values (and, for redundant arms, the
n - m extra ones): joint motions that do not move the tool.

Classification of 6R arms (:func:`classify`). For an arm whose axes 2 and 3 are parallel,
whose axes 4 and 5 meet at a point ``e`` and axes 5 and 6 at a point ``w``, and which either
has a spherical wrist (axes 4, 5, 6 concurrent: ``e = w``, the Puma) or has axes 2, 3 and 4
parallel (the UR family), the determinant factors exactly as::

    det J = -sign(v2 . v3) * C * t_wrist * d_elbow * d_shoulder,
    C = |u3 - u2|_perp * |v1 x v2|  [m]

* ``t_wrist = v4 . (v5 x v6)`` [-]: the wrist axes are coplanar; with axis 5 perpendicular to 4
  and 6 this is the sine of the angle between axes 4 and 6, 0 when they are aligned
  (Puma theta5 = 0, UR q5 = 0 or pi). Dependent joints: 4 and 6 (coaxial for a spherical
  wrist; for the UR, axes 2, 3, 4 and 6 are then four parallel lines).
* ``d_elbow`` [m]: signed distance of ``e`` from the plane of axes 2 and 3. The arm is
  stretched or folded: the wrist centre (Puma) or axis 4 (UR) lies in the plane of the
  upper-arm axes. For the Puma (standard DH, ``a3``, ``d4``) this is
  ``a3 sin(theta3) + d4 cos(theta3) = 0``, theta3 = atan2(-d4, a3) or that plus pi; for the UR
  q3 = 0 or pi. Dependent joints: 2, 3 (and 4 for the UR).
* ``d_shoulder`` [m]: signed distance of ``w`` from the plane through axis 1 parallel to axis 2
  (the plane containing axes 1 and 2 when they meet, as on the UR). Without a shoulder offset
  this is "the wrist centre on the joint-1 axis"; the Puma's offset d3 keeps the wrist centre
  d3 away from axis 1, so there it lies in that plane, beside the axis. Dependent joints:
  1, 2, 3 (and 4).

Derivation: take the Jacobian as twists about ``w``. For the spherical wrist the wrist columns
are pure rotations ``(0; v_i)``, so det J = det(A) det[v4 v5 v6] with A the wrist-centre
velocities of joints 1-3; with ``h = v2 = v3``, ``[h x a] x [h x b] = h (h . (a x b))`` splits
det(A) into the shoulder and elbow factors. For the UR, subtracting column 2 from columns 3
and 4 leaves pure translations in the arm plane, and a Laplace expansion gives the same three
factors (the elbow one the area of the triangle u2, u3, u4). ``SingularityReport.
classification.factorization_error`` compares the product with Pinocchio's det J at the given
configuration, so a mis-detected architecture cannot go unnoticed.

A kind is reported when the report is singular and its normalised measure (``t_wrist``, or a
distance divided by the arm's length scale) is below ``geometry_tol``; if none is, the nearest
kind is named. ``classification.nearest`` always names the closest singularity kind, also at
regular configurations.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as _pin

from robojac._io import zero_to_rounding
from robojac._ties import canonical_sign, first_min_index, order_descending
from robojac.exceptions import InvalidArgument
from robojac.jacobian import ROW_LABELS, Reference, check_reference, jacobian
from robojac.model import JointPositions, Robot
from robojac.planar import Plane

__all__ = [
    "AXES",
    "Classification",
    "LostDirection",
    "NullMotion",
    "SingularKind",
    "SingularityReport",
    "Task",
    "analyse_jacobian",
    "classify",
    "for_display",
    "rank_threshold",
    "singularity",
    "task_for",
    "task_rows",
]

AXES: tuple[str, ...] = ("x", "y", "z", "rx", "ry", "rz")
"""Task axis names: ``x y z`` linear rows, ``rx ry rz`` angular rows."""

_AXIS_ALIASES = {
    "vx": "x",
    "vy": "y",
    "vz": "z",
    "sx": "x",
    "sy": "y",
    "sz": "z",
    "wx": "rx",
    "wy": "ry",
    "wz": "rz",
}

DEFAULT_RTOL = 1e-9
DEFAULT_GEOMETRY_TOL = 1e-6
_WORD_SINGLE = 0.999  # a unit vector this close to one component is said as that component
_WORD_MIN = 0.05  # components below this are left out of the words (the vector has them)


# --------------------------------------------------------------------------------------------
# Results


@dataclass(frozen=True)
class LostDirection:
    """A task direction the tool cannot move in, to first order.

    Attributes:
        vector: (m,) unit vector over the task rows (``labels``); the sign is chosen so that
            its largest component is positive (the opposite direction is lost too).
        labels: (m,) row labels (``vx ... wz``, or ``wx ... sz`` for the screw reference).
        singular_value: the (vanishing) singular value it belongs to [mixed units].
        text: the direction in words, e.g. ``"no translation along +x"``, ``"no rotation
            about z"`` or ``"no motion along (0.71 vx + 0.71 wz)"``.
    """

    vector: np.ndarray
    labels: tuple[str, ...]
    singular_value: float
    text: str

    @property
    def components(self) -> dict[str, float]:
        return {lab: float(v) for lab, v in zip(self.labels, self.vector)}

    def to_dict(self) -> dict:
        return {
            "text": self.text,
            "vector": self.components,
            "singular_value": float(self.singular_value),
        }


@dataclass(frozen=True)
class NullMotion:
    """A joint motion that does not move the tool (a right singular vector of J).

    Attributes:
        vector: (n,) unit joint-rate vector [rad/s or m/s per unit], in ``robot.dof_names``
            order; the largest component is positive.
        joints: (n,) joint (degree-of-freedom) names.
        dominant: names of the joints with a component of at least 0.1 x the largest.
        singular_value: its singular value (0 for the extra directions of a redundant arm).
    """

    vector: np.ndarray
    joints: tuple[str, ...]
    dominant: tuple[str, ...]
    singular_value: float

    @property
    def by_joint(self) -> dict[str, float]:
        return {name: float(v) for name, v in zip(self.joints, self.vector)}

    @property
    def text(self) -> str:
        return ", ".join(f"{name} {self.by_joint[name]:+.3f}" for name in self.dominant)

    def to_dict(self) -> dict:
        return {
            "joints": self.by_joint,
            "dominant": list(self.dominant),
            "singular_value": float(self.singular_value),
            "text": self.text,
        }


@dataclass(frozen=True)
class SingularKind:
    """One of the three 6R singularity kinds with its geometric measure.

    Attributes:
        kind: ``"wrist"``, ``"elbow"`` or ``"shoulder"``.
        measure: ``t_wrist`` [-] or a signed distance [m] (see the module docstring).
        unit: ``"-"`` or ``"m"``.
        normalised: |measure| divided by the arm's length scale for distances [-].
        singular: whether this kind holds at the configuration (see module docstring).
        joints: names of the dependent joints.
        description: what the geometry is, in words.
    """

    kind: str
    measure: float
    unit: str
    normalised: float
    singular: bool
    joints: tuple[str, ...]
    description: str

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "measure": float(self.measure),
            "unit": self.unit,
            "normalised": float(self.normalised),
            "singular": bool(self.singular),
            "joints": list(self.joints),
            "description": self.description,
        }


@dataclass(frozen=True)
class Classification:
    """Wrist / elbow / shoulder classification of a 6R arm from its joint lines.

    Attributes:
        architecture: ``"spherical wrist"`` (Puma-like) or ``"parallel axes 2-3-4"`` (UR-like),
            or None when the arm is neither (then ``note`` says why and ``details`` is empty).
        kinds: the singularity kinds that hold (empty at a regular configuration).
        nearest: the kind with the smallest normalised measure (None if unclassified).
        details: the three :class:`SingularKind` measures, wrist, elbow, shoulder.
        length_scale: the arm's length scale used to normalise distances [m].
        factor: ``C`` of ``det J = -sign(v2 . v3) C t_wrist d_elbow d_shoulder`` [m].
        factorization_error: |det J - that product| / (C * length_scale^2) at this
            configuration [-]: about 1e-16 when the architecture is right.
        note: explanation when unclassified, else "".
    """

    architecture: str | None
    kinds: tuple[str, ...] = ()
    nearest: str | None = None
    details: tuple[SingularKind, ...] = ()
    length_scale: float = float("nan")
    factor: float = float("nan")
    factorization_error: float = float("nan")
    note: str = ""

    @property
    def dependent_joints(self) -> tuple[str, ...]:
        """Joints named by the kinds that hold, in joint order."""
        names: list[str] = []
        for d in self.details:
            if d.kind in self.kinds:
                names += [j for j in d.joints if j not in names]
        return tuple(names)

    def to_dict(self) -> dict:
        return {
            "architecture": self.architecture,
            "kinds": list(self.kinds),
            "nearest": self.nearest,
            "dependent_joints": list(self.dependent_joints),
            "details": [d.to_dict() for d in self.details],
            "length_scale": _finite_or_none(self.length_scale),
            "factor": _finite_or_none(self.factor),
            "factorization_error": _finite_or_none(self.factorization_error),
            "note": self.note,
        }


@dataclass(frozen=True)
class SingularityReport:
    """How singular a configuration is, and what it loses.

    Attributes:
        robot: robot name.
        frame: the analysed frame.
        reference: the Jacobian's reference (see :mod:`robojac.jacobian`).
        labels: (m,) labels of the selected task rows.
        q: (dof,) user joint positions [rad or m].
        jacobian: (m, n) task Jacobian [m/s or rad/s per unit joint rate].
        singular_values: (k,) k = min(m, n), descending [mixed m/s, rad/s per unit rate].
        rank: number of singular values above ``threshold``.
        rtol: the relative rank tolerance.
        threshold: absolute rank threshold ``rtol * sigma_1``.
        singular: rank < k.
        manipulability: product of the k singular values (``sqrt(det(J J^T))`` for m <= n).
        manipulability_translation: the same for the linear rows (None if none selected).
        manipulability_rotation: the same for the angular rows (None if none selected).
        condition_number: sigma_1 / sigma_k (inf at an exact singularity).
        inverse_condition: sigma_k / sigma_1 in [0, 1].
        determinant: det J when m == n, else None.
        distance_to_singularity: sigma_k.
        lost_directions: one per missing rank (k - rank of them).
        null_space: joint motions that do not move the tool (n - rank of them).
        classification: for 6R arms with a full 6-row task on the last link, else None.
        plane: the plane of a planar mechanism when its planar task was chosen by default
            (see :func:`task_for`), else None.
    """

    robot: str
    frame: str
    reference: str
    labels: tuple[str, ...]
    q: np.ndarray
    jacobian: np.ndarray
    singular_values: np.ndarray
    rank: int
    rtol: float
    threshold: float
    singular: bool
    manipulability: float
    manipulability_translation: float | None
    manipulability_rotation: float | None
    condition_number: float
    inverse_condition: float
    determinant: float | None
    distance_to_singularity: float
    lost_directions: tuple[LostDirection, ...] = ()
    null_space: tuple[NullMotion, ...] = ()
    classification: Classification | None = field(default=None)
    plane: Plane | None = None

    def to_dict(self) -> dict:
        """What ``robojac singularity --json`` prints (an infinite condition number is null)."""
        return {
            "robot": self.robot,
            "frame": self.frame,
            "reference": self.reference,
            "axes": list(self.labels),
            "q": self.q.tolist(),
            "rank": int(self.rank),
            "singular": bool(self.singular),
            "singular_values": self.singular_values.tolist(),
            "manipulability": float(self.manipulability),
            "manipulability_translation": _float_or_none(self.manipulability_translation),
            "manipulability_rotation": _float_or_none(self.manipulability_rotation),
            "condition_number": _finite_or_none(self.condition_number),
            "inverse_condition": float(self.inverse_condition),
            "determinant": _float_or_none(self.determinant),
            "distance_to_singularity": float(self.distance_to_singularity),
            "rtol": float(self.rtol),
            "threshold": float(self.threshold),
            "lost_directions": [d.to_dict() for d in self.lost_directions],
            "null_space": [m.to_dict() for m in self.null_space],
            "classification": self.classification.to_dict() if self.classification else None,
            "planar": self.plane.to_dict() if self.plane is not None else None,
        }


def for_display(report: SingularityReport) -> dict:
    """The report's numbers for people: each value that is zero to rounding relative to what
    it is compared with (``robojac._io.zero_to_rounding``) becomes 0.

    Singular values and sigma_min are compared with sigma_max; the manipulabilities and det J
    (products of singular values) with the same product with the smallest singular value
    replaced by sigma_max; the inverse condition with 1 (and the condition number is then
    infinite); the classification's distances with the arm's length scale. ``to_dict()`` (and
    so ``--json``) keeps the raw numbers.

    Returns:
        A dict with the keys of :meth:`SingularityReport.to_dict` for those numbers, plus
        ``sigma_max`` and ``classification``: ``{kind: measure}``.
    """
    s = report.singular_values
    sigma_max = float(s[0]) if s.size else 0.0
    J = report.jacobian
    lin = [i for i, lab in enumerate(report.labels) if _is_linear(lab)]
    ang = [i for i, lab in enumerate(report.labels) if not _is_linear(lab)]

    def product(value: float | None, rows: list[int] | None = None) -> float | None:
        if value is None:
            return None
        sv = s if rows is None else np.linalg.svd(J[rows], compute_uv=False)
        scale = float(sv[0] * np.prod(sv[:-1])) if sv.size else None
        return zero_to_rounding(value, scale)

    inverse = zero_to_rounding(report.inverse_condition, 1.0)
    classes = {}
    if report.classification is not None:
        c = report.classification
        for d in c.details:
            classes[d.kind] = zero_to_rounding(d.measure, c.length_scale if d.unit == "m" else 1)
    return {
        "singular_values": np.array([zero_to_rounding(v, sigma_max) for v in s]),
        "sigma_max": sigma_max,
        "manipulability": product(report.manipulability),
        "manipulability_translation": product(report.manipulability_translation, lin),
        "manipulability_rotation": product(report.manipulability_rotation, ang),
        "condition_number": report.condition_number if inverse > 0 else math.inf,
        "inverse_condition": inverse,
        "distance_to_singularity": zero_to_rounding(report.distance_to_singularity, sigma_max),
        "determinant": product(report.determinant),
        "classification": classes,
    }


def _float_or_none(x: float | None) -> float | None:
    return None if x is None else float(x)


def _finite_or_none(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


# --------------------------------------------------------------------------------------------
# Task rows


def task_rows(
    reference: str = "local_world_aligned", axes: str | Sequence[str] | None = None
) -> tuple[list[int], tuple[str, ...]]:
    """Rows of a :func:`robojac.jacobian` matrix that a task keeps.

    Args:
        reference: the Jacobian's reference (decides the row order).
        axes: ``None`` or ``"all"`` (all six rows), a comma-separated string ``"x,y,rz"`` or a
            sequence of names from ``x y z rx ry rz`` (aliases ``vx ... wz``, ``sx sy sz``), in
            the order the rows should appear.

    Returns:
        (row indices, row labels) — the labels are the reference's (``vx`` or ``sx`` ...).

    Raises:
        InvalidArgument: unknown or repeated axis name, or no axis.
    """
    ref = check_reference(reference)
    labels = ROW_LABELS[ref]
    linear0 = 3 if ref == "screw" else 0
    angular0 = 0 if ref == "screw" else 3
    index = {"x": linear0, "y": linear0 + 1, "z": linear0 + 2}
    index |= {"rx": angular0, "ry": angular0 + 1, "rz": angular0 + 2}
    if axes is None or (isinstance(axes, str) and axes.strip().lower() == "all"):
        return list(range(6)), tuple(labels)
    names = [a.strip() for a in axes.split(",")] if isinstance(axes, str) else list(axes)
    rows: list[int] = []
    for raw in names:
        name = str(raw).strip().lower()
        name = _AXIS_ALIASES.get(name, name)
        if name not in index:
            raise InvalidArgument(f"unknown task axis {raw!r}; use a subset of: {', '.join(AXES)}")
        if index[name] in rows:
            raise InvalidArgument(f"task axis {raw!r} given twice")
        rows.append(index[name])
    if not rows:
        raise InvalidArgument(f"no task axes given; use a subset of: {', '.join(AXES)}")
    return rows, tuple(labels[r] for r in rows)


def _is_linear(label: str) -> bool:
    return label[0] in "vs"


@dataclass(frozen=True)
class Task:
    """Which combinations of a Jacobian's six rows an analysis keeps.

    Attributes:
        labels: (m,) row labels: the reference's (``vx ... wz`` or ``wx ... sz``) for a subset
            of rows; for a planar mechanism whose plane is not along a world axis, ``vu vv wn``
            (``su sv wn`` for the screw reference): the velocity along the plane axes ``e1``,
            ``e2`` and the rotation rate about the normal ``n`` (see :attr:`plane`).
        matrix: (m, 6) the task rows as combinations of the reference's rows [-].
        rows: the row indices when the task is a subset of rows, else None.
        plane: the detected plane when the planar task was chosen by default (no ``axes``
            given), else None.
    """

    labels: tuple[str, ...]
    matrix: np.ndarray
    rows: tuple[int, ...] | None
    plane: Plane | None = None

    def apply(self, J: np.ndarray) -> np.ndarray:
        """(6, n) Jacobian in the task's reference -> (m, n) task Jacobian."""
        J = np.asarray(J)
        return J[list(self.rows)] if self.rows is not None else self.matrix @ J

    def to_dict(self) -> dict:
        return {
            "axes": list(self.labels),
            "matrix": self.matrix.tolist(),
            "planar": self.plane.to_dict() if self.plane is not None else None,
        }


def task_for(
    robot: Robot,
    frame: str | None = None,
    reference: str = "local_world_aligned",
    axes: str | Sequence[str] | None = None,
) -> Task:
    """The task of an analysis: ``axes`` when given (see :func:`task_rows`), else the planar
    task of a planar mechanism (:func:`robojac.planar.detect_plane`: ``x, y, rz`` in its plane
    with three or more degrees of freedom, ``x, y`` with fewer), else all six rows.

    ``axes="all"`` asks for the six rows of any robot.
    """
    from robojac.planar import detect_plane

    ref = check_reference(reference)
    plane = detect_plane(robot, frame) if axes is None else None
    if plane is None:
        rows, labels = task_rows(ref, axes)
        return Task(labels, np.eye(6)[rows], tuple(rows))
    E = plane.axes
    if ref == "local":  # the plane's axes in the frame's own axes (constant: it turns about n)
        data = robot.model.createData()
        fid = robot.frame_id(frame)
        pin_q = robot.to_pinocchio(np.zeros(robot.dof))
        _pin.framesForwardKinematics(robot.model, data, pin_q)
        E = data.oMf[fid].rotation.T @ E
    m = len(plane.task)
    unit = [int(np.argmax(np.abs(E[:, i]))) for i in range(3)]
    if all(abs(E[unit[i], i] - 1.0) <= 1e-12 for i in range(3)):  # along +x, +y or +z
        names = ["xyz"[unit[0]], "xyz"[unit[1]], "r" + "xyz"[unit[2]]][:m]
        rows, labels = task_rows(ref, names)
        return Task(labels, np.eye(6)[rows], tuple(rows), plane)
    lin0, ang0 = (3, 0) if ref == "screw" else (0, 3)
    M = np.zeros((m, 6))
    M[0, lin0 : lin0 + 3] = E[:, 0]
    M[1, lin0 : lin0 + 3] = E[:, 1]
    if m == 3:
        M[2, ang0 : ang0 + 3] = E[:, 2]
    p = ROW_LABELS[ref][lin0][0]
    labels = (f"{p}u", f"{p}v", "wn")[:m]
    return Task(labels, M, None, plane)


# --------------------------------------------------------------------------------------------
# The SVD metrics


def rank_threshold(singular_values: np.ndarray, rtol: float = DEFAULT_RTOL) -> float:
    """Absolute threshold ``rtol * sigma_1`` under which a singular value counts as zero."""
    s = np.asarray(singular_values, dtype=float)
    return float(rtol * s[0]) if s.size else 0.0


def _product_of_singular_values(J: np.ndarray) -> float:
    if J.size == 0:
        return 0.0
    return float(np.prod(np.linalg.svd(J, compute_uv=False)))


def analyse_jacobian(
    J: np.ndarray,
    *,
    labels: Sequence[str] | None = None,
    joint_names: Sequence[str] | None = None,
    rtol: float = DEFAULT_RTOL,
    derivatives: np.ndarray | None = None,
    robot: str = "",
    frame: str = "",
    reference: str = "local_world_aligned",
    q: np.ndarray | None = None,
) -> SingularityReport:
    """The SVD metrics of a task Jacobian you already have.

    Args:
        J: (m, n) task Jacobian.
        labels: (m,) row labels (default ``r0, r1, ...``).
        joint_names: (n,) column names (default ``q0, q1, ...``).
        rtol: relative rank tolerance.
        derivatives: optional (n, m, n) partial derivatives dJ/dq_k, used to choose the lost
            directions when m > n (see the module docstring).
        robot, frame, reference, q: recorded in the report.

    Returns:
        A :class:`SingularityReport` without classification.
    """
    J = np.asarray(J, dtype=float)
    if J.ndim != 2:
        raise InvalidArgument(f"a Jacobian must be a 2-D array, got shape {J.shape}")
    if not (rtol >= 0 and math.isfinite(rtol)):
        raise InvalidArgument(f"rtol must be a finite number >= 0, got {rtol}")
    m, n = J.shape
    labels = tuple(labels) if labels is not None else tuple(f"r{i}" for i in range(m))
    joint_names = (
        tuple(joint_names) if joint_names is not None else tuple(f"q{i}" for i in range(n))
    )
    k = min(m, n)
    U, s, Vt = np.linalg.svd(J)  # U (m, m), s (k,), Vt (n, n)
    threshold = rank_threshold(s, rtol)
    rank = int(np.sum(s > threshold)) if s.size and s[0] > 0 else 0
    sigma_min = float(s[-1]) if k else 0.0
    sigma_max = float(s[0]) if k else 0.0
    cond = sigma_max / sigma_min if sigma_min > 0 else math.inf
    inv_cond = sigma_min / sigma_max if sigma_max > 0 else 0.0

    lin = [i for i, lab in enumerate(labels) if _is_linear(lab)]
    ang = [i for i, lab in enumerate(labels) if not _is_linear(lab)]
    lost_vectors = _lost_directions(U, s, rank, k, m, n, derivatives)
    lost = tuple(
        _lost(vec, labels, float(s[rank + i]) if rank + i < k else 0.0)
        for i, vec in enumerate(lost_vectors)
    )
    null = []
    for i in range(rank, n):
        vec = canonical_sign(Vt[i])
        top = np.max(np.abs(vec))
        dominant = tuple(nm for nm, v in zip(joint_names, vec) if abs(v) >= 0.1 * top)
        sv = float(s[i]) if i < k else 0.0
        null.append(NullMotion(vec, joint_names, dominant, sv))
    return SingularityReport(
        robot=robot,
        frame=frame,
        reference=reference,
        labels=labels,
        q=np.zeros(n) if q is None else np.asarray(q, dtype=float),
        jacobian=J,
        singular_values=s,
        rank=rank,
        rtol=float(rtol),
        threshold=threshold,
        singular=rank < k,
        manipulability=float(np.prod(s)) if k else 0.0,
        manipulability_translation=_product_of_singular_values(J[lin]) if lin else None,
        manipulability_rotation=_product_of_singular_values(J[ang]) if ang else None,
        condition_number=cond,
        inverse_condition=inv_cond,
        determinant=float(np.linalg.det(J)) if m == n else None,
        distance_to_singularity=sigma_min,
        lost_directions=lost,
        null_space=tuple(null),
    )


def _lost_directions(
    U: np.ndarray,
    s: np.ndarray,
    rank: int,
    k: int,
    m: int,
    n: int,
    derivatives: np.ndarray | None,
) -> list[np.ndarray]:
    lost = k - rank
    if lost <= 0:
        return []
    if m <= n or derivatives is None:
        return [U[:, i] for i in range(rank, k)]
    # m > n: the unreachable space N (m - rank) also holds directions no configuration
    # reaches; keep the part the derivative columns point into.
    N = U[:, rank:]  # (m, m - rank)
    D = np.concatenate(list(np.asarray(derivatives)), axis=1)  # (m, n * n)
    P = N.T @ D
    Up, sp, _ = np.linalg.svd(P, full_matrices=False)
    if sp.size < lost or sp[lost - 1] <= 1e-9 * max(float(s[0]), 1e-300):
        return [U[:, i] for i in range(rank, k)]
    return [N @ Up[:, i] for i in range(lost)]


def _lost(vec: np.ndarray, labels: tuple[str, ...], sv: float) -> LostDirection:
    vec = canonical_sign(vec / np.linalg.norm(vec))
    return LostDirection(vec, labels, sv, direction_words(vec, labels))


def direction_words(vec: np.ndarray, labels: Sequence[str]) -> str:
    """A lost task direction in words.

    ``"no translation along +x"`` / ``"no rotation about z"`` for a single component;
    ``"no translation along (0.71 x + 0.71 y)"``, ``"no rotation about (...)"`` for a pure
    translation or rotation; ``"no motion along (0.71 vx + 0.71 wz)"`` for a mixed one
    (components of at least 0.05, largest first).
    """
    vec = np.asarray(vec, dtype=float)
    order = order_descending(np.abs(vec))
    top = int(order[0])
    axis = labels[top][1:]
    if abs(vec[top]) >= _WORD_SINGLE:
        sign = "+" if vec[top] > 0 else "-"
        if _is_linear(labels[top]):
            return f"no translation along {sign}{axis}"
        return f"no rotation about {axis}" if sign == "+" else f"no rotation about -{axis}"
    keep = [int(i) for i in order if abs(vec[i]) >= _WORD_MIN]
    kinds = {_is_linear(labels[i]) for i in keep}
    if len(kinds) == 1:
        names = [labels[i][1:] for i in keep]
        what = "no translation along" if kinds == {True} else "no rotation about"
    else:
        names = [labels[i] for i in keep]
        what = "no motion along"
    terms = []
    for j, (i, name) in enumerate(zip(keep, names)):
        c = vec[i]
        if j == 0:
            terms.append(f"{c:.2f} {name}")
        else:
            terms.append(f"{'+' if c >= 0 else '-'} {abs(c):.2f} {name}")
    return f"{what} ({' '.join(terms)})"


# --------------------------------------------------------------------------------------------
# The robot-level entry point


def singularity(
    robot: Robot,
    q: JointPositions,
    frame: str | None = None,
    reference: Reference = "local_world_aligned",
    axes: str | Sequence[str] | None = None,
    *,
    rtol: float = DEFAULT_RTOL,
    geometry_tol: float = DEFAULT_GEOMETRY_TOL,
) -> SingularityReport:
    """Singular values, rank, manipulability, lost directions and (6R) classification.

    Args:
        robot: the robot.
        q: user joint positions (dof,) [rad or m] or a dict keyed by joint name.
        frame: analysed frame (default ``robot.tool_frame``).
        reference: Jacobian reference: ``"local_world_aligned"`` (default), ``"world"``,
            ``"local"`` or ``"screw"``. Singular values depend on it (units mix m and rad), the
            rank and ``det J`` (for a full 6-row task) do not.
        axes: task rows, e.g. ``"x,y"`` or ``("x", "y", "rz")``, or ``"all"``. Default: the
            planar task for a planar mechanism (:func:`task_for`; ``report.plane`` says so),
            else all six rows. See :func:`task_rows`.
        rtol: relative rank tolerance: a singular value below ``rtol * sigma_1`` is zero.
        geometry_tol: tolerance of the 6R classification's normalised measures.

    Returns:
        A :class:`SingularityReport`. For a closed-chain robot (``robot.loops``): over the
        actuated joints, ``q`` the actuated joints or every joint by name, classified as
        ``serial`` / ``parallel`` (Gosselin-Angeles; see :mod:`robojac.parallel`).

    Raises:
        InvalidArgument: bad reference, axes or tolerance.
        FrameNotFound, InvalidConfiguration: bad frame or joint positions.
    """
    if robot.loops is not None:  # a parallel mechanism: Gosselin-Angeles kinds
        from robojac.parallel import closed_singularity

        return closed_singularity(
            robot, q, frame, reference, axes, rtol=rtol, geometry_tol=geometry_tol
        )
    ref = check_reference(reference)
    theta = robot.as_array(q)
    frame_name = robot.tool_frame if frame is None else frame
    task = task_for(robot, frame_name, ref, axes)
    labels = task.labels
    J = task.apply(jacobian(robot, theta, frame_name, ref))  # (m, dof)
    m, n = J.shape
    derivatives = None
    if m > n:
        # Only needed to choose among unreachable directions; cheap (2n Jacobians).
        s = np.linalg.svd(J, compute_uv=False)
        if s.size and np.sum(s > rank_threshold(s, rtol)) < min(m, n):
            derivatives = _jacobian_derivatives(robot, theta, frame_name, ref, task)
    report = analyse_jacobian(
        J,
        labels=labels,
        joint_names=robot.dof_names,
        rtol=rtol,
        derivatives=derivatives,
        robot=robot.name,
        frame=frame_name,
        reference=ref,
        q=theta,
    )
    report = replace(report, plane=task.plane)
    classification = None
    if m == 6 and _is_6r(robot):
        classification = classify(
            robot, theta, frame_name, geometry_tol=geometry_tol, singular=report.singular
        )
    if classification is not None:
        report = replace(report, classification=classification)
    return report


def _jacobian_derivatives(
    robot: Robot, theta: np.ndarray, frame: str, ref: str, task: Task, h: float = 1e-6
) -> np.ndarray:
    out = []
    for k in range(robot.dof):
        dq = np.zeros(robot.dof)
        dq[k] = h
        Jp = task.apply(jacobian(robot, theta + dq, frame, ref))
        Jm = task.apply(jacobian(robot, theta - dq, frame, ref))
        out.append((Jp - Jm) / (2 * h))
    robot.update(theta)  # leave the robot's kinematics at q
    return np.array(out)  # (n, m, n)


# --------------------------------------------------------------------------------------------
# 6R classification


def _is_6r(robot: Robot) -> bool:
    return (
        robot.dof == 6
        and len(robot.joints) == 6
        and all(j.type in ("revolute", "continuous") and j.mimic is None for j in robot.joints)
    )


def _joint_lines(robot: Robot, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(6, 3) world axis directions v_i and (6, 3) points u_i on them, at ``theta``."""
    robot.update(theta)
    V = np.empty((6, 3))
    P = np.empty((6, 3))
    for i, j in enumerate(robot.joints):
        M = robot.data.oMi[j.pin_id]
        V[i] = M.rotation @ j.axis
        P[i] = M.translation
    return V, P


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """3-vector cross product (``np.cross`` costs ~10 us of argument handling per call)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def _closest_points(
    u1: np.ndarray, v1: np.ndarray, u2: np.ndarray, v2: np.ndarray
) -> tuple[np.ndarray, float]:
    """Midpoint of the common perpendicular of two non-parallel lines and their distance."""
    n = _cross(v1, v2)
    A = np.column_stack([v1, -v2, n])
    t = np.linalg.solve(A, u2 - u1)
    p1 = u1 + t[0] * v1
    p2 = u2 + t[1] * v2
    return (p1 + p2) / 2, float(np.linalg.norm(p1 - p2))


def classify(
    robot: Robot,
    q: JointPositions,
    frame: str | None = None,
    *,
    geometry_tol: float = DEFAULT_GEOMETRY_TOL,
    singular: bool | None = None,
) -> Classification:
    """Wrist / elbow / shoulder classification of a 6R arm (see the module docstring).

    Args:
        robot: a robot with six revolute joints (no mimic joints).
        q: user joint positions (6,) [rad].
        frame: the analysed frame; it must move with the last joint.
        geometry_tol: tolerance of the normalised measures.
        singular: whether the rank test found the configuration singular; if None it is
            taken from ``|det J|`` (the full-twist Jacobian) against ``1e-9 sigma_1^6``.

    Returns:
        A :class:`Classification`; ``architecture`` is None (with a ``note``) for arms this
        geometry does not cover.
    """
    theta = robot.as_array(q)
    if not _is_6r(robot):
        return Classification(None, note="classification needs six revolute joints")
    fid = robot.frame_id(frame)
    if robot.model.frames[fid].parentJoint != robot.joints[-1].pin_id:
        return Classification(
            None, note=f"frame {robot.model.frames[fid].name!r} does not move with the last joint"
        )
    V, P = _joint_lines(robot, theta)
    names = [j.name for j in robot.joints]
    scale = _length_scale(robot, P, fid)
    ang_tol = 1e-6  # [rad] structural: URDFs round pi/2

    def parallel(i: int, j: int) -> bool:
        return float(np.linalg.norm(_cross(V[i], V[j]))) < ang_tol

    if not parallel(1, 2):
        return Classification(None, note="axes 2 and 3 are not parallel", length_scale=scale)
    if parallel(0, 1):
        return Classification(None, note="axes 1 and 2 are parallel", length_scale=scale)
    if parallel(3, 4) or parallel(4, 5):
        return Classification(
            None, note="axis 5 is parallel to axis 4 or 6 (no wrist point)", length_scale=scale
        )
    e, d45 = _closest_points(P[3], V[3], P[4], V[4])
    w, d56 = _closest_points(P[4], V[4], P[5], V[5])
    len_tol = 1e-6 * scale
    if d45 > len_tol or d56 > len_tol:
        return Classification(
            None,
            note="axes 4-5 or 5-6 do not intersect (no wrist point)",
            length_scale=scale,
        )
    spherical = float(np.linalg.norm(e - w)) <= len_tol
    ur_like = parallel(2, 3)
    if spherical:
        architecture = "spherical wrist"
    elif ur_like:
        architecture = "parallel axes 2-3-4"
    else:
        return Classification(
            None,
            note="neither a spherical wrist nor parallel axes 2, 3, 4",
            length_scale=scale,
        )

    h = V[1] / np.linalg.norm(V[1])
    t_wrist = float(V[3] @ _cross(V[4], V[5]))
    u23 = P[2] - P[1]
    u23_perp = u23 - (u23 @ h) * h
    n23 = _cross(h, u23_perp)
    n23_norm = float(np.linalg.norm(n23))
    if n23_norm < len_tol:
        return Classification(None, note="axes 2 and 3 coincide", length_scale=scale)
    d_elbow = float((e - P[1]) @ (n23 / n23_norm))
    n12 = _cross(V[0], V[1])
    n12_norm = float(np.linalg.norm(n12))
    d_shoulder = float((w - P[0]) @ (n12 / n12_norm))
    factor = float(np.linalg.norm(u23_perp)) * n12_norm

    J6 = jacobian(robot, theta, robot.model.frames[fid].name, "world")
    det = float(np.linalg.det(J6))
    # axis 3 may point against axis 2 (e.g. Kinova): column 3 then changes sign
    sign23 = 1.0 if float(V[1] @ V[2]) > 0 else -1.0
    product = -sign23 * factor * t_wrist * d_elbow * d_shoulder
    fact_err = abs(det - product) / (factor * scale**2)
    if singular is None:
        s = np.linalg.svd(J6, compute_uv=False)
        singular = bool(s[-1] <= DEFAULT_RTOL * s[0])

    j = names
    if spherical:
        wrist_joints = (j[3], j[5])
        wrist_text = (
            f"wrist: axes of {j[3]} and {j[5]} aligned (coaxial through the wrist centre), "
            f"{j[4]} at 0 or pi"
        )
        elbow_joints = (j[1], j[2])
        elbow_text = (
            f"elbow: arm stretched or folded, the wrist centre in the plane of the "
            f"{j[1]} and {j[2]} axes"
        )
        shoulder_joints = (j[0], j[1], j[2])
        shoulder_text = (
            f"shoulder: the wrist centre in the plane through the {j[0]} axis parallel to the "
            f"{j[1]} axis (on the {j[0]} axis when there is no shoulder offset)"
        )
    else:
        wrist_joints = (j[1], j[2], j[3], j[5])
        wrist_text = (
            f"wrist: axes of {j[3]} and {j[5]} aligned ({j[4]} at 0 or pi): four parallel "
            f"axes {j[1]}, {j[2]}, {j[3]}, {j[5]}"
        )
        elbow_joints = (j[1], j[2], j[3])
        elbow_text = (
            f"elbow: arm stretched or folded, the parallel axes {j[1]}, {j[2]}, {j[3]} in one plane"
        )
        shoulder_joints = (j[0], j[1], j[2], j[3])
        shoulder_text = (
            f"shoulder: the wrist point (where the {j[4]} and {j[5]} axes meet) in the plane "
            f"of the {j[0]} and {j[1]} axes"
        )
    raw = (
        ("wrist", t_wrist, "-", abs(t_wrist), wrist_joints, wrist_text),
        ("elbow", d_elbow, "m", abs(d_elbow) / scale, elbow_joints, elbow_text),
        ("shoulder", d_shoulder, "m", abs(d_shoulder) / scale, shoulder_joints, shoulder_text),
    )
    nearest = raw[first_min_index([r[3] for r in raw])][0]
    holds = [r[0] for r in raw if r[3] <= geometry_tol] if singular else []
    if singular and not holds:
        holds = [nearest]
    details = tuple(
        SingularKind(kind, measure, unit, norm, kind in holds, joints, text)
        for kind, measure, unit, norm, joints, text in raw
    )
    return Classification(
        architecture=architecture,
        kinds=tuple(holds),
        nearest=nearest,
        details=details,
        length_scale=scale,
        factor=factor,
        factorization_error=fact_err,
    )


def _length_scale(robot: Robot, P: np.ndarray, fid: int) -> float:
    """Sum of the distances between consecutive joint origins and the frame [m]."""
    tool = robot.data.oMf[fid].translation
    pts = np.vstack([P, tool])
    scale = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
    return scale if scale > 0 else 1.0
