"""Kinematic regression tests for robot models: snapshot, regress, diff.

A *snapshot* records, for each robot, what a URDF edit can break: the joint table as written in
the URDF (names, types, parent and child links, axes, origins, limits, mimic), and at the zero
configuration plus ``samples`` seeded random configurations the world pose of every link frame,
the tool Jacobian (``local_world_aligned``) and its singular values. The configurations are
stored in the file, so a later run evaluates exactly the same joint positions.

:func:`regress` reloads each robot, evaluates it at the stored configurations and compares
within the file's tolerances; :func:`diff_robots` does the same between two robot sources
without a file. Both return a semantic diff: joints added, removed or renamed (same parent,
child, type and origin under a new name), changed types, axes ("flipped" when the axis is the
negative of the old one), origins (by how many mm and degrees), limits and mimic coefficients;
the largest displacement of each frame over the configurations; the change of the tool
Jacobian. When the degrees of freedom changed, configurations are carried over by joint name.

The joint table is read from the URDF text (what the user edits), not from Pinocchio, which
merges fixed joints into frames.

File format (``"format": "robojac-snapshot"``, ``"format_version": 1``), per robot::

    source, floating_base, xacro_args, tool_frame, samples, seed, dof_names,
    joints: [{name, type, parent, child, axis, xyz, rpy, limit, mimic}, ...]
    configurations: (n, dof) user joint positions [rad or m], row 0 the zero configuration
    frames: {link: (n, 7) rows x y z [m] qx qy qz qw (unit quaternion, qw >= 0)}
    tool: {frame, jacobian: (n, 6, dof), singular_values: (n, min(6, dof))}

Numbers are rounded to 12 significant digits (and to 0 below 1e-12), which keeps the files
small and stable; the default tolerances (1e-6 m, 1e-6 rad) are far above that rounding.
"""

from __future__ import annotations

import json
import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from robojac._io import atomic_write_text, format_table
from robojac._ties import first_max_index
from robojac.exceptions import InvalidArgument, SnapshotError
from robojac.model import Mimic, Robot, load

FORMAT = "robojac-snapshot"
FORMAT_VERSION = 1
DEFAULT_SAMPLES = 8
DEFAULT_SEED = 0
_SIG_DIGITS = 12
_ZERO = 1e-12

RobotLike = Robot | str | os.PathLike


# --------------------------------------------------------------------------------------------
# Typed records


@dataclass(frozen=True)
class Tolerances:
    """How far a recomputed snapshot may drift before it counts as a change.

    Attributes:
        position: frame positions and joint-origin translations [m]; prismatic limits [m].
        rotation: frame orientations, joint-origin rotations and axis directions [rad];
            revolute limits [rad].
        jacobian: entries of the tool Jacobian and its singular values [m/s or rad/s per unit
            joint rate].
    """

    position: float = 1e-6
    rotation: float = 1e-6
    jacobian: float = 1e-6

    def __post_init__(self) -> None:
        for name in ("position", "rotation", "jacobian"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise InvalidArgument(
                    f"tolerance {name!r} must be a finite number >= 0, got {value!r}"
                )

    def to_dict(self) -> dict:
        return {"position": self.position, "rotation": self.rotation, "jacobian": self.jacobian}


@dataclass(frozen=True)
class Limit:
    """A URDF ``<limit>``: position limits [rad or m], effort [N m or N], velocity [rad/s or
    m/s]; ``None`` where the attribute is absent."""

    lower: float | None = None
    upper: float | None = None
    effort: float | None = None
    velocity: float | None = None

    def to_dict(self) -> dict:
        return {
            "lower": self.lower,
            "upper": self.upper,
            "effort": self.effort,
            "velocity": self.velocity,
        }


@dataclass(frozen=True)
class JointRecord:
    """One URDF joint as the user wrote it (fixed joints included).

    Attributes:
        name: joint name.
        type: URDF type (``revolute``, ``continuous``, ``prismatic``, ``fixed``, ...); the
            free-flyer robojac adds for ``floating_base`` appears as ``root_joint``/``floating``.
        parent: parent link.
        child: child link.
        axis: (3,) unit axis in the joint frame, or None for joints without one (fixed,
            floating, planar).
        xyz: (3,) origin translation [m].
        rpy: (3,) origin roll, pitch, yaw [rad].
        limit: the ``<limit>`` element, or None.
        mimic: the ``<mimic>`` element, or None.
    """

    name: str
    type: str
    parent: str
    child: str
    axis: tuple[float, float, float] | None
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    limit: Limit | None = None
    mimic: Mimic | None = None

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "type": self.type,
            "parent": self.parent,
            "child": self.child,
            "axis": None if self.axis is None else [_round(v) for v in self.axis],
            "xyz": [_round(v) for v in self.xyz],
            "rpy": [_round(v) for v in self.rpy],
            "limit": None if self.limit is None else self.limit.to_dict(),
            "mimic": None if self.mimic is None else self.mimic.to_dict(),
        }

    def rotation(self) -> np.ndarray:
        """(3, 3) rotation of the joint origin (URDF fixed-axis roll-pitch-yaw)."""
        return pin.rpy.rpyToMatrix(*self.rpy)


@dataclass(frozen=True, eq=False)
class RobotSnapshot:
    """The kinematics of one robot at a set of configurations.

    Attributes:
        name: the robot's name (its key in the file).
        source: what to reload it from: a bundled or example-robot-data name, or a file path
            (relative to the snapshot file's folder once written).
        floating_base: whether a free-flyer was added.
        xacro_args: arguments a ``.xacro`` source was expanded with.
        tool_frame: the frame whose Jacobian is recorded.
        samples: number of seeded random configurations (the zero configuration comes first
            and is not counted).
        seed: seed of the random configurations.
        dof_names: (dof,) names of the degrees of freedom, the columns of ``configurations``.
        joints: the URDF joint table.
        frames: (nframes,) link frame names, the second axis of ``poses``.
        configurations: (n, dof) user joint positions [rad or m]; row 0 is zero.
        poses: (n, nframes, 7) world poses: x y z [m], quaternion qx qy qz qw (qw >= 0).
        jacobians: (n, 6, dof) tool Jacobians, ``local_world_aligned``, rows (v; omega)
            [m/s, rad/s per unit joint rate].
        singular_values: (n, min(6, dof)) singular values of ``jacobians`` [mixed units].
    """

    name: str
    source: str
    floating_base: bool
    xacro_args: Mapping[str, str]
    tool_frame: str
    samples: int
    seed: int
    dof_names: tuple[str, ...]
    joints: tuple[JointRecord, ...]
    frames: tuple[str, ...]
    configurations: np.ndarray
    poses: np.ndarray
    jacobians: np.ndarray
    singular_values: np.ndarray

    def to_dict(self, relative_to: str | os.PathLike | None = None) -> dict:
        """JSON form; a file ``source`` is written relative to ``relative_to`` when given."""
        source = self.source
        if relative_to is not None and os.path.isabs(source):
            try:
                source = Path(os.path.relpath(source, Path(relative_to).resolve())).as_posix()
            except ValueError:  # another drive on Windows: keep it absolute
                pass
        return {
            "source": source,
            "floating_base": self.floating_base,
            "xacro_args": dict(self.xacro_args),
            "tool_frame": self.tool_frame,
            "samples": self.samples,
            "seed": self.seed,
            "dof_names": list(self.dof_names),
            "joints": [j.to_dict() for j in self.joints],
            "configurations": _round_array(self.configurations),
            "frames": {f: _round_array(self.poses[:, i, :]) for i, f in enumerate(self.frames)},
            "tool": {
                "frame": self.tool_frame,
                "jacobian": _round_array(self.jacobians),
                "singular_values": _round_array(self.singular_values),
            },
        }


@dataclass(frozen=True, eq=False)
class Snapshot:
    """A snapshot file's content.

    Attributes:
        robots: the recorded robots, in file order.
        tolerances: the tolerances :func:`regress` applies.
        robojac_version: robojac that recorded it.
        pinocchio_version: Pinocchio that recorded it.
    """

    robots: tuple[RobotSnapshot, ...]
    tolerances: Tolerances = field(default_factory=Tolerances)
    robojac_version: str = ""
    pinocchio_version: str = ""

    def robot(self, name: str) -> RobotSnapshot:
        """The record of robot ``name``; :class:`SnapshotError` lists the recorded names."""
        for r in self.robots:
            if r.name == name:
                return r
        raise SnapshotError(
            f"the snapshot has no robot {name!r}; it has: {', '.join(self.names) or 'none'}"
        )

    @property
    def names(self) -> list[str]:
        return [r.name for r in self.robots]

    def to_dict(self, relative_to: str | os.PathLike | None = None) -> dict:
        return {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "robojac_version": self.robojac_version,
            "pinocchio_version": self.pinocchio_version,
            "tolerances": self.tolerances.to_dict(),
            "robots": {r.name: r.to_dict(relative_to) for r in self.robots},
        }

    def to_json(self, relative_to: str | os.PathLike | None = None) -> str:
        """The file text: one joint or one sample per line."""
        return _dumps(self.to_dict(relative_to)) + "\n"


@dataclass(frozen=True)
class JointChange:
    """One difference in the joint table.

    Attributes:
        joint: the joint's old name (its new name for ``added``).
        kind: ``added``, ``removed``, ``renamed``, ``type``, ``parent``, ``child``, ``axis``,
            ``axis_flipped``, ``origin``, ``limit`` or ``mimic``.
        message: one sentence for people.
        old: the old value (JSON-able), or None.
        new: the new value (JSON-able), or None.
        translation: origin translation change [m] (``origin`` only), else None.
        rotation: origin rotation or axis angle change [rad] (``origin``, ``axis``), else None.
    """

    joint: str
    kind: str
    message: str
    old: Any = None
    new: Any = None
    translation: float | None = None
    rotation: float | None = None

    def to_dict(self) -> dict:
        return {
            "joint": self.joint,
            "kind": self.kind,
            "message": self.message,
            "old": self.old,
            "new": self.new,
            "translation": self.translation,
            "rotation": self.rotation,
        }


@dataclass(frozen=True)
class FrameChange:
    """How far one link frame moved over the compared configurations.

    Attributes:
        frame: link frame name.
        displacement: largest change of the frame origin's world position [m].
        rotation: largest change of the frame's world orientation (rotation angle) [rad].
        sample: the configuration with the largest displacement (0 = zero configuration),
            or of the largest rotation when the frame did not move.
    """

    frame: str
    displacement: float
    rotation: float
    sample: int

    def to_dict(self) -> dict:
        return {
            "frame": self.frame,
            "displacement": self.displacement,
            "rotation": self.rotation,
            "sample": self.sample,
        }


@dataclass(frozen=True)
class DiffResult:
    """The semantic diff of one robot against its snapshot (or of two robot versions).

    Attributes:
        name: robot name.
        old_source: where the reference came from (the snapshot's source or OLD).
        new_source: what was compared against it.
        tolerances: the tolerances applied.
        configurations: number of configurations compared (zero + seeded samples).
        joint_changes: the joint-table differences.
        notes: how configurations were carried over when joints changed, version differences.
        frames: one entry per link frame present in both versions, in the old order.
        frames_added: link frames only the new version has.
        frames_removed: link frames only the old version has.
        tool_frame: the frame whose Jacobian was compared.
        tool_missing: the old tool frame does not exist in the new version.
        jacobian_change: largest entry-wise change of the tool Jacobian over the
            configurations, over the degrees of freedom both versions share [m/s or rad/s per
            unit joint rate]; None when not comparable.
        jacobian_sample: configuration of ``jacobian_change``.
        singular_value_change: largest change of a singular value; None when the number of
            degrees of freedom changed.
    """

    name: str
    old_source: str
    new_source: str
    tolerances: Tolerances
    configurations: int
    joint_changes: tuple[JointChange, ...] = ()
    notes: tuple[str, ...] = ()
    frames: tuple[FrameChange, ...] = ()
    frames_added: tuple[str, ...] = ()
    frames_removed: tuple[str, ...] = ()
    tool_frame: str = ""
    tool_missing: bool = False
    jacobian_change: float | None = None
    jacobian_sample: int | None = None
    singular_value_change: float | None = None

    @property
    def moved_frames(self) -> tuple[FrameChange, ...]:
        """Frames that moved or turned beyond the tolerances."""
        tol = self.tolerances
        return tuple(
            f for f in self.frames if f.displacement > tol.position or f.rotation > tol.rotation
        )

    @property
    def jacobian_changed(self) -> bool:
        tol = self.tolerances.jacobian
        return (self.jacobian_change is not None and self.jacobian_change > tol) or (
            self.singular_value_change is not None and self.singular_value_change > tol
        )

    @property
    def ok(self) -> bool:
        """True when nothing changed beyond the tolerances."""
        return not (
            self.joint_changes
            or self.frames_added
            or self.frames_removed
            or self.tool_missing
            or self.moved_frames
            or self.jacobian_changed
        )

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "ok": self.ok,
            "old_source": self.old_source,
            "new_source": self.new_source,
            "tolerances": self.tolerances.to_dict(),
            "configurations": self.configurations,
            "joint_changes": [c.to_dict() for c in self.joint_changes],
            "notes": list(self.notes),
            "frames": [f.to_dict() for f in self.frames],
            "frames_added": list(self.frames_added),
            "frames_removed": list(self.frames_removed),
            "tool_frame": self.tool_frame,
            "tool_missing": self.tool_missing,
            "jacobian_change": self.jacobian_change,
            "jacobian_sample": self.jacobian_sample,
            "singular_value_change": self.singular_value_change,
        }

    def describe(self) -> str:
        """The diff for people: what changed in the joint table, then what moved."""
        tol = self.tolerances
        lim = f"{tol.position * 1e3:g} mm / {math.degrees(tol.rotation):.2g} deg"
        moved = self.moved_frames
        head = f"robot {self.name}: {'ok' if self.ok else 'CHANGED'}"
        lines = [
            head,
            f"  old: {self.old_source}",
            f"  new: {self.new_source}",
            f"  {self.configurations} configurations (zero + seeded samples), "
            f"tolerances {lim}, Jacobian {tol.jacobian:g}",
        ]
        lines += [f"  note: {n}" for n in self.notes]
        if self.joint_changes:
            k = len(self.joint_changes)
            lines.append(f"  joints ({k} change{'s' if k != 1 else ''}):")
            lines += [f"    {c.joint}: {c.message}" for c in self.joint_changes]
        if self.frames_removed:
            lines.append(f"  link frames removed: {', '.join(self.frames_removed)}")
        if self.frames_added:
            lines.append(f"  link frames added: {', '.join(self.frames_added)}")
        if moved:
            lines.append(f"  frames moved beyond {lim} (largest change over the configurations):")
            rows = [
                (f.frame, f.displacement * 1e3, math.degrees(f.rotation), str(f.sample))
                for f in moved
            ]
            table = format_table(rows, ["frame", "moved [mm]", "turned [deg]", "at sample"])
            lines += ["    " + t for t in table.splitlines()]
        still = [f.frame for f in self.frames if f not in moved]
        if still:
            lines.append(f"  frames within tolerance ({len(still)}): {', '.join(still)}")
        if self.tool_missing:
            lines.append(f"  tool frame {self.tool_frame!r} is gone: Jacobian not compared")
        elif self.jacobian_change is not None:
            verdict = "CHANGED" if self.jacobian_changed else "within tolerance"
            sv = (
                f"; singular values change by up to {self.singular_value_change:.3g}"
                if self.singular_value_change is not None
                else "; singular values not compared (the degrees of freedom changed)"
            )
            lines.append(
                f"  tool Jacobian ({self.tool_frame}, local_world_aligned): {verdict}, "
                f"max |dJ| = {self.jacobian_change:.3g} at sample {self.jacobian_sample}{sv}"
            )
        return "\n".join(lines)


@dataclass(frozen=True)
class RegressionResult:
    """The outcome of :func:`regress`: one :class:`DiffResult` per robot of the file.

    Attributes:
        path: the snapshot file.
        results: one diff per recorded robot, in file order.
        notes: file-level remarks (recorded with other robojac/Pinocchio versions).
    """

    path: str
    results: tuple[DiffResult, ...]
    notes: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        """True when every robot matches its snapshot."""
        return all(r.ok for r in self.results)

    @property
    def changed(self) -> list[str]:
        """Names of the robots that changed."""
        return [r.name for r in self.results if not r.ok]

    def result(self, name: str) -> DiffResult:
        for r in self.results:
            if r.name == name:
                return r
        raise InvalidArgument(
            f"{self.path} has no robot {name!r}; it has: " + ", ".join(r.name for r in self.results)
        )

    def to_dict(self) -> dict:
        return {
            "path": self.path,
            "ok": self.ok,
            "notes": list(self.notes),
            "robots": [r.to_dict() for r in self.results],
        }

    def describe(self) -> str:
        parts = [f"snapshot {self.path}"] + [f"note: {n}" for n in self.notes]
        parts += [r.describe() for r in self.results]
        n = len(self.results)
        if self.ok:
            parts.append(f"OK: {n} robot{'s match' if n != 1 else ' matches'} the snapshot")
        else:
            parts.append(
                f"FAILED: {len(self.changed)} of {n} robots changed ({', '.join(self.changed)}); "
                "if the change is intended, refresh the file with "
                f"`robojac snapshot ROBOT... -o {self.path} --update`"
            )
        return "\n".join(parts)


# --------------------------------------------------------------------------------------------
# Recording


def snapshot(
    robots: RobotLike | Sequence[RobotLike],
    *,
    samples: int = DEFAULT_SAMPLES,
    seed: int = DEFAULT_SEED,
    tolerances: Tolerances | None = None,
    floating_base: bool = False,
    xacro_args: Mapping[str, str] | None = None,
) -> Snapshot:
    """Record the kinematics of one or more robots.

    Args:
        robots: a :class:`Robot`, a source :func:`robojac.load` accepts, or a sequence of them.
        samples: number of seeded random configurations besides the zero configuration
            (for a closed chain: assemblies near its reference assembly, which replaces zero;
            the tree's kinematics are recorded there, the closed-chain Jacobian is not).
        seed: seed of the random configurations (each robot draws from its own generator, so
            its samples do not depend on the other robots in the file).
        tolerances: what :func:`regress` will allow; default :class:`Tolerances`.
        floating_base: passed to :func:`robojac.load` for sources (not for Robot objects).
        xacro_args: passed to :func:`robojac.load` for ``.xacro`` sources.

    Returns:
        A :class:`Snapshot`; write it with :func:`write_snapshot`.

    Raises:
        InvalidArgument: ``samples`` < 0, or two robots with the same name.
        RobotNotFound, URDFError: a source cannot be loaded.
    """
    if isinstance(robots, (Robot, str, os.PathLike)):
        robots = [robots]
    if not isinstance(robots, Sequence):
        raise InvalidArgument(
            f"snapshot: robots must be a robot, a source or a list, got {robots!r}"
        )
    samples = _check_count(samples)
    records: list[RobotSnapshot] = []
    for item in robots:
        robot = _as_robot(item, floating_base=floating_base, xacro_args=xacro_args)
        if any(r.name == robot.name for r in records):
            raise InvalidArgument(
                f"two robots are named {robot.name!r} ({robot.source}); a snapshot keys robots "
                "by name, so put them in separate files"
            )
        configurations = _configurations(robot, samples, seed)
        records.append(
            _record(
                robot,
                configurations,
                samples=samples,
                seed=seed,
                xacro_args=dict(xacro_args or {}) if not isinstance(item, Robot) else {},
            )
        )
    return Snapshot(
        robots=tuple(records),
        tolerances=tolerances or Tolerances(),
        robojac_version=_robojac_version(),
        pinocchio_version=pin.__version__,
    )


def write_snapshot(
    path: str | os.PathLike, data: Snapshot | Mapping, *, update: bool = False
) -> str:
    """Write a snapshot file atomically, refusing to replace a different one.

    Args:
        path: the file; its folder is created when missing.
        data: a :class:`Snapshot` (file sources are stored relative to the file's folder) or
            the dict of one.
        update: replace an existing file whose content differs.

    Returns:
        ``"created"``, ``"updated"`` or ``"unchanged"`` (the file already had this content and
        was not touched).

    Raises:
        SnapshotError: the file exists, differs, and ``update`` is False.
    """
    target = Path(path)
    if isinstance(data, Snapshot):
        text = data.to_json(relative_to=target.parent)
    else:
        text = _dumps(dict(data)) + "\n"
    existed = target.exists()
    if existed:
        try:
            old = target.read_bytes()
        except OSError as exc:
            raise SnapshotError(
                f"{target}: cannot read the existing file: {exc.strerror}"
            ) from None
        if old == text.encode("utf-8"):
            return "unchanged"
        if not update:
            raise SnapshotError(
                f"{target} exists and differs from the new snapshot; not overwritten. "
                "Pass --update (update=True) to replace it, or `robojac regress "
                f"{target}` to see what changed"
            )
    atomic_write_text(target, text)
    return "updated" if existed else "created"


def read_snapshot(path: str | os.PathLike) -> Snapshot:
    """Read and validate a snapshot file (never writes to it).

    Raises:
        SnapshotError: missing, unreadable, not JSON (e.g. truncated), not a robojac snapshot,
            an unknown format version, or inconsistent content; the message names the file and
            the problem.
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise SnapshotError(
            f"{p}: no such snapshot file (create it with `robojac snapshot ROBOT -o {p}`)"
        ) from None
    except OSError as exc:
        raise SnapshotError(f"{p}: cannot read: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SnapshotError(f"{p}: not a text file ({exc.reason} at byte {exc.start})") from None
    if not text.strip():
        raise SnapshotError(f"{p}: the file is empty, not a robojac snapshot")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        # every snapshot ends with its closing brace; one that does not was cut short
        hint = "" if text.rstrip().endswith("}") else " (the file ends early: truncated?)"
        raise SnapshotError(
            f"{p}: not valid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}{hint}"
        ) from None
    return _snapshot_from_dict(data, p)


# --------------------------------------------------------------------------------------------
# Comparing


def regress(
    path: str | os.PathLike,
    robots: Mapping[str, RobotLike] | None = None,
    *,
    tolerances: Tolerances | None = None,
) -> RegressionResult:
    """Recompute every robot of a snapshot file and compare it with the recording.

    Args:
        path: the snapshot file.
        robots: ``{name: source or Robot}`` to compare instead of the recorded source (e.g. an
            edited copy of the URDF). Other robots are reloaded from their recorded source; a
            relative file source is resolved from the snapshot file's folder.
        tolerances: override the tolerances stored in the file.

    Returns:
        A :class:`RegressionResult`; ``.ok`` is False when anything changed.

    Raises:
        SnapshotError: the file is missing, corrupt or of an unknown version, or ``robots``
            names a robot the file does not have.
        RobotNotFound, URDFError: a robot cannot be reloaded.
    """
    if not isinstance(path, str | os.PathLike):
        raise InvalidArgument(f"regress: path must be a snapshot file path, got {path!r}")
    p = Path(path)
    snap = read_snapshot(p)
    overrides = dict(robots or {})
    for name in overrides:
        if name not in snap.names:
            raise SnapshotError(
                f"{p}: no robot {name!r} to replace; the file has: {', '.join(snap.names)}"
            )
    tol = tolerances or snap.tolerances
    notes = []
    if snap.pinocchio_version and snap.pinocchio_version != pin.__version__:
        notes.append(
            f"recorded with Pinocchio {snap.pinocchio_version}, compared with {pin.__version__}"
        )
    if snap.robojac_version and snap.robojac_version != _robojac_version():
        notes.append(
            f"recorded with robojac {snap.robojac_version}, compared with {_robojac_version()}"
        )
    results = []
    for rec in snap.robots:
        if rec.name in overrides:
            item = overrides[rec.name]
            robot = _as_robot(item, floating_base=rec.floating_base, xacro_args=rec.xacro_args)
        else:
            robot = _reload(rec, p.parent)
        results.append(compare(rec, robot, tolerances=tol))
    return RegressionResult(path=str(p), results=tuple(results), notes=tuple(notes))


def diff_robots(
    old: RobotLike,
    new: RobotLike,
    *,
    samples: int = DEFAULT_SAMPLES,
    seed: int = DEFAULT_SEED,
    tolerances: Tolerances | None = None,
    floating_base: bool = False,
) -> DiffResult:
    """The semantic diff between two versions of a robot, without a snapshot file.

    Both are evaluated at the same configurations: the zero configuration and ``samples``
    seeded samples drawn within OLD's limits, carried over to NEW by joint name.

    Args:
        old: the reference (Robot or source).
        new: the version to compare (Robot or source).
        samples: seeded random configurations besides zero.
        seed: their seed.
        tolerances: default :class:`Tolerances`.
        floating_base: passed to :func:`robojac.load` for sources.
    """
    samples = _check_count(samples)
    old_robot = _as_robot(old, floating_base=floating_base)
    new_robot = _as_robot(new, floating_base=floating_base)
    rec = _record(old_robot, _configurations(old_robot, samples, seed), samples=samples, seed=seed)
    return compare(rec, new_robot, tolerances=tolerances)


def compare(
    old: RobotSnapshot, robot: Robot, *, tolerances: Tolerances | None = None
) -> DiffResult:
    """Compare a recorded robot with a (possibly edited) robot at the recorded configurations.

    Args:
        old: the recording.
        robot: the robot now; its tool frame is set to the recorded one when it still exists.
        tolerances: default :class:`Tolerances`.
    """
    tol = tolerances or Tolerances()
    new_joints = _joint_records(robot)
    changes, renamed = _diff_joints(old.joints, new_joints, tol)
    notes: list[str] = []
    configurations, columns = _carry_over(old, robot, renamed, notes)

    tool_missing = old.tool_frame not in robot.frame_names
    if not tool_missing:
        robot = robot.with_tool(old.tool_frame)
    new = _record(robot, configurations, samples=old.samples, seed=old.seed, joints=new_joints)

    new_index = {f: i for i, f in enumerate(new.frames)}
    frames = []
    for i, name in enumerate(old.frames):
        j = new_index.get(name)
        if j is None:
            continue
        dp = np.linalg.norm(new.poses[:, j, :3] - old.poses[:, i, :3], axis=1)  # (n,) [m]
        dr = _quaternion_angle(old.poses[:, i, 3:], new.poses[:, j, 3:])  # (n,) [rad]
        # samples whose changes differ by less than the tolerances are tied: the first wins
        worst = (
            first_max_index(dp, rtol=0.0, atol=tol.position)
            if dp.max() > tol.position
            else first_max_index(dr, rtol=0.0, atol=tol.rotation)
        )
        frames.append(FrameChange(name, float(dp.max()), float(dr.max()), worst))
    old_set = set(old.frames)
    frames_added = tuple(f for f in new.frames if f not in old_set)
    frames_removed = tuple(f for f in old.frames if f not in new_index)

    jac = jac_sample = sv = None
    if not tool_missing and old.configurations.shape[0]:
        old_cols = [c for c, _ in columns]
        new_cols = [c for _, c in columns]
        # common columns are compared with each other; a column only one side has (a joint
        # added, removed or no longer moving) is compared with zero: it is all change
        old_only = [c for c in range(old.jacobians.shape[2]) if c not in set(old_cols)]
        new_only = [c for c in range(new.jacobians.shape[2]) if c not in set(new_cols)]
        dJ = np.concatenate(
            [
                np.abs(new.jacobians[:, :, new_cols] - old.jacobians[:, :, old_cols]),
                np.abs(old.jacobians[:, :, old_only]),
                np.abs(new.jacobians[:, :, new_only]),
            ],
            axis=2,
        )  # (n, 6, k)
        per_sample = dJ.reshape(dJ.shape[0], -1).max(axis=1) if dJ.size else np.zeros(len(dJ))
        jac = float(per_sample.max())
        jac_sample = first_max_index(per_sample, rtol=0.0, atol=tol.jacobian)
        if old.singular_values.shape == new.singular_values.shape:
            sv = float(np.abs(new.singular_values - old.singular_values).max(initial=0.0))
    elif tool_missing:
        notes.append(
            f"the recorded tool frame {old.tool_frame!r} does not exist any more "
            f"(the new default would be {robot.tool_frame!r})"
        )
    return DiffResult(
        name=old.name,
        old_source=old.source,
        new_source=robot.source,
        tolerances=tol,
        configurations=int(old.configurations.shape[0]),
        joint_changes=tuple(changes),
        notes=tuple(notes),
        frames=tuple(frames),
        frames_added=frames_added,
        frames_removed=frames_removed,
        tool_frame=old.tool_frame,
        tool_missing=tool_missing,
        jacobian_change=jac,
        jacobian_sample=jac_sample,
        singular_value_change=sv,
    )


# --------------------------------------------------------------------------------------------
# Internals: recording


def _robojac_version() -> str:
    import robojac

    return robojac.__version__


def _check_count(samples: int) -> int:
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 0:
        raise InvalidArgument(f"samples must be an integer >= 0, got {samples!r}")
    return int(samples)


def _as_robot(
    item: RobotLike, *, floating_base: bool = False, xacro_args: Mapping[str, str] | None = None
) -> Robot:
    if isinstance(item, Robot):
        return item
    return load(item, floating_base=floating_base, xacro_args=dict(xacro_args or {}) or None)


def _reload(rec: RobotSnapshot, folder: Path) -> Robot:
    source = rec.source
    if source == "<string>":
        raise SnapshotError(
            f"robot {rec.name!r} was recorded from a URDF string; give its source with "
            f"--robot {rec.name}=FILE (robots={{{rec.name!r}: ...}})"
        )
    candidate = folder / source
    looks_like_file = any(s in source for s in ("/", "\\", ".urdf", ".xacro", ".xml"))
    if looks_like_file and not os.path.isabs(source) and candidate.exists():
        source = str(candidate)
    return load(source, floating_base=rec.floating_base, xacro_args=dict(rec.xacro_args) or None)


def _configurations(robot: Robot, samples: int, seed: int) -> np.ndarray:
    """(samples + 1, dof): zero, then seeded samples within the limits, rounded as stored. A
    closed chain: its reference assembly, then seeded assemblies near it (tree joint
    positions; the snapshot records the tree's kinematics there)."""
    if robot.loops is not None:
        from robojac.loops import sample_assemblies

        return _round_np(sample_assemblies(robot, samples, seed))
    rng = np.random.default_rng(seed)
    q = np.vstack([robot.neutral()[None, :], robot.random_configurations(samples, rng)])
    return _round_np(q)


def _record(
    robot: Robot,
    configurations: np.ndarray,
    *,
    samples: int,
    seed: int,
    xacro_args: Mapping[str, str] | None = None,
    joints: tuple[JointRecord, ...] | None = None,
) -> RobotSnapshot:
    """``joints``: ``_joint_records(robot)`` when the caller has it already (it parses the
    URDF)."""
    # link frames by index: a link and a joint may share a name (z1's gripperStator)
    fids = [i for i, f in enumerate(robot.model.frames) if f.type == pin.FrameType.BODY]
    frames = tuple(robot.model.frames[i].name for i in fids)
    tool = robot.frame_id()
    n = configurations.shape[0]
    k = min(6, robot.dof)
    poses = np.zeros((n, len(frames), 7))
    jacobians = np.zeros((n, 6, robot.dof))
    svs = np.zeros((n, k))
    M = robot.velocity_map
    for s, q in enumerate(configurations):
        robot.update(q, jacobians=robot.nv > 0)  # a robot without joints has only poses
        for i, fid in enumerate(fids):
            T = robot.data.oMf[fid]
            quat = pin.Quaternion(T.rotation).coeffs()  # (x, y, z, w)
            if quat[3] < 0:
                quat = -quat
            poses[s, i, :3] = T.translation
            poses[s, i, 3:] = quat
        if robot.nv == 0:
            continue
        J = (
            pin.getFrameJacobian(
                robot.model, robot.data, tool, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            ).reshape(6, robot.nv)
            @ M
        )  # (6, dof)
        jacobians[s] = J
        if k:
            svs[s] = np.linalg.svd(J, compute_uv=False)
    return RobotSnapshot(
        name=robot.name,
        source=robot.source,
        floating_base=robot.floating_base,
        xacro_args=dict(xacro_args or {}),
        tool_frame=robot.tool_frame,
        samples=samples,
        seed=seed,
        dof_names=tuple(robot.dof_names),
        joints=_joint_records(robot) if joints is None else joints,
        frames=frames,
        configurations=np.array(configurations, dtype=float).reshape(n, robot.dof),
        poses=_round_np(poses),
        jacobians=_round_np(jacobians),
        singular_values=_round_np(svs),
    )


def _floats(text: str | None, default: tuple[float, float, float]) -> tuple[float, float, float]:
    if text is None:
        return default
    values = [float(v) for v in text.split()]
    return (values[0], values[1], values[2]) if len(values) == 3 else default


def _attr_float(el: ET.Element, name: str) -> float | None:
    value = el.get(name)
    if value is None:
        return None
    try:
        return float(value)
    except ValueError:
        return None


def _joint_records(robot: Robot) -> tuple[JointRecord, ...]:
    """The URDF joint table of ``robot`` (fixed joints included), in file order."""
    root = ET.fromstring(robot.urdf)
    out: list[JointRecord] = []
    if robot.floating_base:
        j = robot.joints[0]
        out.append(JointRecord(j.name, "floating", j.parent, j.child, None, (0, 0, 0), (0, 0, 0)))
    for el in root.findall("joint"):
        kind = el.get("type", "")
        origin = el.find("origin")
        xyz = _floats(origin.get("xyz") if origin is not None else None, (0.0, 0.0, 0.0))
        rpy = _floats(origin.get("rpy") if origin is not None else None, (0.0, 0.0, 0.0))
        axis = None
        if kind in ("revolute", "continuous", "prismatic"):
            axis_el = el.find("axis")
            a = np.array(_floats(axis_el.get("xyz") if axis_el is not None else None, (1, 0, 0)))
            norm = float(np.linalg.norm(a))
            a = a / norm if norm > 0 else a
            axis = (float(a[0]), float(a[1]), float(a[2]))
        limit_el = el.find("limit")
        limit = (
            Limit(*(_attr_float(limit_el, k) for k in ("lower", "upper", "effort", "velocity")))
            if limit_el is not None
            else None
        )
        mimic_el = el.find("mimic")
        mimic = None
        if mimic_el is not None:
            multiplier = _attr_float(mimic_el, "multiplier")
            offset = _attr_float(mimic_el, "offset")
            mimic = Mimic(
                leader=mimic_el.get("joint", ""),
                multiplier=1.0 if multiplier is None else multiplier,
                offset=0.0 if offset is None else offset,
            )
        parent = el.find("parent")
        child = el.find("child")
        out.append(
            JointRecord(
                name=el.get("name", ""),
                type=kind,
                parent=parent.get("link", "") if parent is not None else "",
                child=child.get("link", "") if child is not None else "",
                axis=axis,
                xyz=xyz,
                rpy=rpy,
                limit=limit,
                mimic=mimic,
            )
        )
    return tuple(out)


# --------------------------------------------------------------------------------------------
# Internals: the joint diff


def _fmt(v: Sequence[float] | float | None) -> str:
    if v is None:
        return "none"
    if isinstance(v, (int, float)):
        return f"{v:.6g}"
    return " ".join(f"{x:.6g}" for x in v)


def _origin_delta(a: JointRecord, b: JointRecord) -> tuple[float, float]:
    """(translation [m], rotation angle [rad]) between two joint origins."""
    dt = float(np.linalg.norm(np.subtract(b.xyz, a.xyz)))
    dr = float(np.linalg.norm(pin.log3(a.rotation().T @ b.rotation())))
    return dt, dr


def _same_place(a: JointRecord, b: JointRecord, tol: Tolerances) -> bool:
    dt, dr = _origin_delta(a, b)
    return (
        a.parent == b.parent
        and a.child == b.child
        and a.type == b.type
        and dt <= tol.position
        and dr <= tol.rotation
    )


def _diff_joints(
    old: Sequence[JointRecord], new: Sequence[JointRecord], tol: Tolerances
) -> tuple[list[JointChange], dict[str, str]]:
    """-> (changes, {old name: new name} for renamed joints)."""
    new_by_name = {j.name: j for j in new}
    old_names = {j.name for j in old}
    changes: list[JointChange] = []
    renamed: dict[str, str] = {}
    unmatched_new = [j for j in new if j.name not in old_names]
    pairs: list[tuple[JointRecord, JointRecord]] = []
    for j in old:
        if j.name in new_by_name:
            pairs.append((j, new_by_name[j.name]))
            continue
        twin = next((n for n in unmatched_new if _same_place(j, n, tol)), None)
        if twin is not None:
            unmatched_new.remove(twin)
            renamed[j.name] = twin.name
            changes.append(
                JointChange(
                    j.name,
                    "renamed",
                    f"renamed to {twin.name!r} (same parent {j.parent!r}, child {j.child!r}, "
                    f"type {j.type} and origin)",
                    j.name,
                    twin.name,
                )
            )
            pairs.append((j, twin))
        else:
            changes.append(
                JointChange(
                    j.name,
                    "removed",
                    f"removed ({j.type}, {j.parent} -> {j.child})",
                    j.to_dict(),
                    None,
                )
            )
    for n in unmatched_new:
        changes.append(
            JointChange(
                n.name, "added", f"added ({n.type}, {n.parent} -> {n.child})", None, n.to_dict()
            )
        )
    for a, b in pairs:
        changes += _diff_joint(a, b, tol)
    order = {j.name: i for i, j in enumerate(old)}
    changes.sort(key=lambda c: order.get(c.joint, len(order)))
    return changes, renamed


def _diff_joint(a: JointRecord, b: JointRecord, tol: Tolerances) -> list[JointChange]:
    out: list[JointChange] = []
    name = a.name
    if a.type != b.type:
        out.append(JointChange(name, "type", f"type {a.type} -> {b.type}", a.type, b.type))
    for side in ("parent", "child"):
        va, vb = getattr(a, side), getattr(b, side)
        if va != vb:
            out.append(JointChange(name, side, f"{side} link {va!r} -> {vb!r}", va, vb))
    if a.axis is not None and b.axis is not None:
        cos = float(np.clip(np.dot(a.axis, b.axis), -1.0, 1.0))
        angle = math.acos(cos)
        if math.pi - angle <= tol.rotation:
            out.append(
                JointChange(
                    name,
                    "axis_flipped",
                    f"axis flipped ({_fmt(a.axis)} -> {_fmt(b.axis)}): the joint now turns the "
                    "other way",
                    list(a.axis),
                    list(b.axis),
                    rotation=angle,
                )
            )
        elif angle > tol.rotation:
            out.append(
                JointChange(
                    name,
                    "axis",
                    f"axis turned {math.degrees(angle):.4g} deg ({_fmt(a.axis)} -> {_fmt(b.axis)})",
                    list(a.axis),
                    list(b.axis),
                    rotation=angle,
                )
            )
    dt, dr = _origin_delta(a, b)
    if dt > tol.position or dr > tol.rotation:
        parts = []
        if dt > tol.position:
            parts.append(f"moved {dt * 1e3:.4g} mm (xyz {_fmt(a.xyz)} -> {_fmt(b.xyz)})")
        if dr > tol.rotation:
            parts.append(f"rotated {math.degrees(dr):.4g} deg (rpy {_fmt(a.rpy)} -> {_fmt(b.rpy)})")
        out.append(
            JointChange(
                name,
                "origin",
                "origin " + " and ".join(parts),
                {"xyz": list(a.xyz), "rpy": list(a.rpy)},
                {"xyz": list(b.xyz), "rpy": list(b.rpy)},
                translation=dt,
                rotation=dr,
            )
        )
    out += _diff_limit(a, b, tol)
    if (a.mimic is None) != (b.mimic is None):
        what = (
            f"now mimics {b.mimic.leader!r}" if b.mimic is not None else "no longer a mimic joint"
        )
        out.append(
            JointChange(
                name,
                "mimic",
                what,
                a.mimic.to_dict() if a.mimic else None,
                b.mimic.to_dict() if b.mimic else None,
            )
        )
    elif (
        a.mimic is not None
        and b.mimic is not None
        and (
            a.mimic.leader != b.mimic.leader
            or abs(a.mimic.multiplier - b.mimic.multiplier) > 1e-9
            or abs(a.mimic.offset - b.mimic.offset) > tol.rotation
        )
    ):
        out.append(
            JointChange(
                name,
                "mimic",
                f"mimic {_mimic_text(a.mimic)} -> {_mimic_text(b.mimic)}",
                a.mimic.to_dict(),
                b.mimic.to_dict(),
            )
        )
    return out


def _mimic_text(m: Mimic) -> str:
    return f"{m.multiplier:g}*{m.leader}{m.offset:+g}"


_LIMIT_UNITS = {
    "prismatic": {"lower": "m", "upper": "m", "effort": "N", "velocity": "m/s"},
    "revolute": {"lower": "rad", "upper": "rad", "effort": "N m", "velocity": "rad/s"},
}


def _diff_limit(a: JointRecord, b: JointRecord, tol: Tolerances) -> list[JointChange]:
    la, lb = a.limit or Limit(), b.limit or Limit()
    units = _LIMIT_UNITS.get(b.type, _LIMIT_UNITS["revolute"])
    position_tol = tol.position if b.type == "prismatic" else tol.rotation
    out = []
    for key in ("lower", "upper", "effort", "velocity"):
        va, vb = getattr(la, key), getattr(lb, key)
        if va is None and vb is None:
            continue
        if va is not None and vb is not None:
            allowed = position_tol if key in ("lower", "upper") else 1e-9 * max(1.0, abs(va))
            if abs(va - vb) <= allowed:
                continue
            msg = f"{key} limit {_fmt(va)} -> {_fmt(vb)} {units[key]}"
        elif va is None:
            msg = f"{key} limit added: {_fmt(vb)} {units[key]}"
        else:
            msg = f"{key} limit removed (was {_fmt(va)} {units[key]})"
        out.append(JointChange(a.name, "limit", msg, {key: va}, {key: vb}))
    return out


def _carry_over(
    old: RobotSnapshot, robot: Robot, renamed: Mapping[str, str], notes: list[str]
) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """The old configurations in the new robot's coordinates, matched by joint name.

    Returns:
        (n, new dof) configurations and the (old column, new column) pairs of the degrees of
        freedom both versions share.
    """
    old_names = list(old.dof_names)
    new_names = list(robot.dof_names)
    n = old.configurations.shape[0]
    if old_names == new_names:
        return old.configurations.copy(), [(i, i) for i in range(len(old_names))]
    # a renamed joint keeps its samples; a free-flyer's components follow their joint
    to_new = {}
    for o in old_names:
        joint, dot, component = o.partition(".")  # "root_joint.x" for a free-flyer
        if o in renamed:
            to_new[o] = renamed[o]
        elif dot and joint in renamed:
            to_new[o] = f"{renamed[joint]}.{component}"
        else:
            to_new[o] = o
    new_index = {name: i for i, name in enumerate(new_names)}
    columns = [(i, new_index[to_new[o]]) for i, o in enumerate(old_names) if to_new[o] in new_index]
    q = np.zeros((n, len(new_names)))
    for i, k in columns:
        q[:, k] = old.configurations[:, i]
    dropped = [o for o in old_names if to_new[o] not in new_index]
    mapped_new = {k for _, k in columns}
    fresh = [name for k, name in enumerate(new_names) if k not in mapped_new]
    shared_old_order = [to_new[o] for o in old_names if to_new[o] in new_index]
    shared_new_order = [name for name in new_names if name in set(shared_old_order)]
    parts = [
        f"degrees of freedom changed ({len(old_names)} -> {len(new_names)}): "
        "configurations carried over by joint name"
    ]
    if any(to_new[o] != o for o in old_names if to_new[o] in new_index):
        parts.append(
            "renamed: "
            + ", ".join(
                f"{o} -> {to_new[o]}"
                for o in old_names
                if to_new[o] != o and to_new[o] in new_index
            )
        )
    if shared_old_order != shared_new_order:
        parts.append(f"new order: {', '.join(new_names)}")
    if dropped:
        parts.append(f"no longer free (samples dropped): {', '.join(dropped)}")
    if fresh:
        parts.append(f"new (held at 0): {', '.join(fresh)}")
    if len(old_names) == len(new_names) and not dropped and not fresh:
        parts[0] = "joint names or order changed: configurations carried over by joint name"
    notes.append("; ".join(parts))
    return q, columns


# --------------------------------------------------------------------------------------------
# Internals: numbers and JSON


def _round(x: float) -> float:
    x = float(x)
    if not math.isfinite(x):
        raise SnapshotError(f"cannot store a non-finite number ({x}) in a snapshot")
    if abs(x) < _ZERO:
        return 0.0
    return float(f"{x:.{_SIG_DIGITS}g}")


_round_vec = np.vectorize(_round, otypes=[float])


def _round_np(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    return _round_vec(a) if a.size else a.copy()


def _round_array(a: np.ndarray) -> list:
    return _round_np(a).tolist()


def _quaternion_angle(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """Rotation angle [rad] between (n, 4) unit quaternions (x, y, z, w), row by row."""
    va, wa = qa[:, :3], qa[:, 3]
    vb, wb = qb[:, :3], qb[:, 3]
    # conj(a) * b
    w = wa * wb + np.einsum("ij,ij->i", va, vb)
    v = wa[:, None] * vb - wb[:, None] * va - np.cross(va, vb)
    return 2.0 * np.arctan2(np.linalg.norm(v, axis=1), np.abs(w))


def _depth(value: Any) -> int:
    if isinstance(value, dict):
        return 1 + max((_depth(v) for v in value.values()), default=0)
    if isinstance(value, list):
        return 1 + max((_depth(v) for v in value), default=0)
    return 0


def _dumps(value: Any, indent: int = 0) -> str:
    """JSON with short containers on one line: a list of numbers, a joint entry."""
    d = _depth(value)
    if d == 0 or (isinstance(value, list) and d <= 1) or (isinstance(value, dict) and d <= 2):
        return json.dumps(value, separators=(", ", ": "), allow_nan=False)
    pad = "  " * (indent + 1)
    end = "  " * indent
    if isinstance(value, dict):
        items = [f"{pad}{json.dumps(str(k))}: {_dumps(v, indent + 1)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + end + "}"
    items = [pad + _dumps(v, indent + 1) for v in value]
    return "[\n" + ",\n".join(items) + "\n" + end + "]"


# --------------------------------------------------------------------------------------------
# Internals: reading a file


class _Reader:
    """Validates the parsed JSON of a snapshot and names what is wrong and where."""

    def __init__(self, path: Path):
        self.path = path

    def fail(self, where: str, what: str) -> SnapshotError:
        loc = f" ({where})" if where else ""
        return SnapshotError(f"{self.path}: {what}{loc}; the file was left untouched")

    def get(self, obj: Any, key: str, kind: type | tuple[type, ...], where: str) -> Any:
        if not isinstance(obj, dict):
            raise self.fail(where, "expected a JSON object")
        if key not in obj:
            raise self.fail(where, f"missing key {key!r}")
        value = obj[key]
        if kind is float:
            kind = (int, float)
        if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
            names = kind.__name__ if isinstance(kind, type) else "/".join(k.__name__ for k in kind)
            raise self.fail(f"{where}.{key}", f"{key!r} should be {names}, got {value!r:.60}")
        return value

    def array(self, value: Any, shape: tuple[int | None, ...], where: str) -> np.ndarray:
        try:
            a = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise self.fail(where, "not a rectangular array of numbers") from None
        if a.size == 0 and len(shape) > a.ndim:
            a = a.reshape(tuple(0 if s is None else s for s in shape))
        ok = a.ndim == len(shape) and all(s is None or s == t for s, t in zip(shape, a.shape))
        if not ok:
            want = "x".join("n" if s is None else str(s) for s in shape)
            raise self.fail(where, f"array of shape {a.shape}, expected {want}")
        if not np.all(np.isfinite(a)):
            raise self.fail(where, "contains a non-finite number")
        return a


def _snapshot_from_dict(data: Any, path: Path) -> Snapshot:
    r = _Reader(path)
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise r.fail("", f'not a robojac snapshot (no "format": "{FORMAT}")')
    version = data.get("format_version")
    if version != FORMAT_VERSION:
        newer = isinstance(version, int) and version > FORMAT_VERSION
        raise r.fail(
            "format_version",
            f"unsupported snapshot format version {version!r} (this robojac reads version "
            f"{FORMAT_VERSION}"
            + ("; the file was written by a newer robojac" if newer else "")
            + ")",
        )
    tol = r.get(data, "tolerances", dict, "")
    try:
        tolerances = Tolerances(
            **{
                k: float(r.get(tol, k, float, "tolerances"))
                for k in ("position", "rotation", "jacobian")
            }
        )
    except InvalidArgument as exc:
        raise r.fail("tolerances", str(exc)) from None
    robots = r.get(data, "robots", dict, "")
    if not robots:
        raise r.fail("robots", "no robots recorded")
    records = tuple(_robot_from_dict(name, rd, r) for name, rd in robots.items())
    return Snapshot(
        robots=records,
        tolerances=tolerances,
        robojac_version=str(data.get("robojac_version", "")),
        pinocchio_version=str(data.get("pinocchio_version", "")),
    )


def _robot_from_dict(name: str, d: Any, r: _Reader) -> RobotSnapshot:
    w = f"robots.{name}"
    if not isinstance(d, dict):
        raise r.fail(w, "expected a JSON object")
    dof_names = r.get(d, "dof_names", list, w)
    if not all(isinstance(x, str) for x in dof_names):
        raise r.fail(f"{w}.dof_names", "names must be strings")
    dof = len(dof_names)
    q = r.array(r.get(d, "configurations", list, w), (None, dof), f"{w}.configurations")
    n = q.shape[0]
    if n == 0:
        raise r.fail(f"{w}.configurations", "no configurations")
    frames_d = r.get(d, "frames", dict, w)
    frames = tuple(frames_d)
    poses = np.zeros((n, len(frames), 7))
    for i, f in enumerate(frames):
        poses[:, i, :] = r.array(frames_d[f], (n, 7), f"{w}.frames.{f}")
    tool = r.get(d, "tool", dict, w)
    jac = r.array(r.get(tool, "jacobian", list, f"{w}.tool"), (n, 6, dof), f"{w}.tool.jacobian")
    sv = r.array(
        r.get(tool, "singular_values", list, f"{w}.tool"),
        (n, min(6, dof)),
        f"{w}.tool.singular_values",
    )
    joints = tuple(
        _joint_from_dict(j, r, f"{w}.joints[{k}]")
        for k, j in enumerate(r.get(d, "joints", list, w))
    )
    xargs = d.get("xacro_args") or {}
    if not isinstance(xargs, dict):
        raise r.fail(f"{w}.xacro_args", "expected a JSON object")
    return RobotSnapshot(
        name=name,
        source=r.get(d, "source", str, w),
        floating_base=r.get(d, "floating_base", bool, w),
        xacro_args={str(k): str(v) for k, v in xargs.items()},
        tool_frame=r.get(tool, "frame", str, f"{w}.tool"),
        samples=r.get(d, "samples", int, w),
        seed=r.get(d, "seed", int, w),
        dof_names=tuple(dof_names),
        joints=joints,
        frames=frames,
        configurations=q,
        poses=poses,
        jacobians=jac,
        singular_values=sv,
    )


def _vec3(r: _Reader, value: Any, where: str) -> tuple[float, float, float]:
    a = r.array(value, (3,), where)
    return (float(a[0]), float(a[1]), float(a[2]))


def _joint_from_dict(d: Any, r: _Reader, w: str) -> JointRecord:
    axis = d.get("axis") if isinstance(d, dict) else None
    limit = d.get("limit") if isinstance(d, dict) else None
    mimic = d.get("mimic") if isinstance(d, dict) else None
    lim = None
    if limit is not None:
        if not isinstance(limit, dict):
            raise r.fail(f"{w}.limit", "expected a JSON object or null")
        values = []
        for k in ("lower", "upper", "effort", "velocity"):
            v = limit.get(k)
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))):
                raise r.fail(f"{w}.limit.{k}", f"expected a number or null, got {v!r:.60}")
            values.append(None if v is None else float(v))
        lim = Limit(*values)
    mim = None
    if mimic is not None:
        mim = Mimic(
            leader=r.get(mimic, "leader", str, f"{w}.mimic"),
            multiplier=float(r.get(mimic, "multiplier", float, f"{w}.mimic")),
            offset=float(r.get(mimic, "offset", float, f"{w}.mimic")),
        )
    return JointRecord(
        name=r.get(d, "name", str, w),
        type=r.get(d, "type", str, w),
        parent=r.get(d, "parent", str, w),
        child=r.get(d, "child", str, w),
        axis=None if axis is None else _vec3(r, axis, f"{w}.axis"),
        xyz=_vec3(r, r.get(d, "xyz", list, w), f"{w}.xyz"),
        rpy=_vec3(r, r.get(d, "rpy", list, w), f"{w}.rpy"),
        limit=lim,
        mimic=mim,
    )
