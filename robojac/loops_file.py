"""Loop descriptions from files: the ``ROBOT.loops.yaml`` sidecar beside a URDF, and the checks
every loop description (sidecar or MJCF) goes through before it becomes
:class:`robojac.loops.Loops`.

The sidecar's keys follow Gepetto's example-parallel-robots ``robot.yaml``::

    closed_loop: [[platform_b2, leg2_end], [platform_b3, leg3_end]]  # frame pairs
    type: [6d, 6d]                 # 3d (origins coincide) or 6d (frames coincide), per loop
    name_mot: [rho1, rho2, rho3]   # the actuated joints
    reference: {a1: 0.519, ...}    # robojac: an (approximate) assembled configuration

``reference`` gives tree joint positions close to one assembly (joints left out are 0); robojac
closes the loops from there at load time (moving the passive joints, else all of them), and
every assembly for given actuator positions continues from it to the nearest solution.
Problems are reported with file and line (``preflight.Problem``): YAML errors, unknown keys,
unknown frames or joints (with close matches), a loop with no actuated joint on its cycle, a
reference that does not close, fewer or more actuators than the mobility.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from robojac.exceptions import RobojacError, RobotNotFound, URDFError, _close_matches
from robojac.loops import CLOSURE_TOL, LoopClosure, Loops, _Closure, _newton, _rank

if TYPE_CHECKING:
    from robojac.model import Robot

__all__ = [
    "SIDECAR_SUFFIX",
    "build_loops",
    "find_sidecar",
    "load_sidecar",
    "parse_sidecar",
    "sidecar_path",
]

SIDECAR_SUFFIX = ".loops.yaml"
"""A URDF ``ROBOT.urdf`` takes its loops from ``ROBOT.loops.yaml`` beside it."""

_KINDS = ("3d", "6d")


def sidecar_path(urdf: Path) -> Path:
    """``ROBOT.loops.yaml`` beside ``ROBOT.urdf``."""
    return urdf.with_name(urdf.stem + SIDECAR_SUFFIX)


class _Problems:
    def __init__(self, file: str, terms: dict[str, str] | None = None):
        self.file = file
        self.errors: list = []
        self.terms = terms or {}

    def add(self, message: str, line: int | None, element: str | None = None) -> None:
        from robojac.preflight import Problem

        for key, term in self.terms.items():  # a MJCF says <actuator>, not name_mot
            message = message.replace(f"{key}:", f"{term}:").replace(f"in {key}", f"in {term}")
        self.errors.append(Problem(message, line, element))

    def raise_if_any(self) -> None:
        if self.errors:
            from robojac.preflight import CheckResult

            CheckResult(self.file, tuple(self.errors), ()).raise_for_errors()


def _line(node: Any) -> int:
    return int(node.start_mark.line) + 1


def _scalar_list(node: Any, what: str, problems: _Problems) -> list[tuple[str, int]] | None:
    import yaml

    if not isinstance(node, yaml.SequenceNode):
        problems.add(f"{what} must be a list", _line(node), what)
        return None
    out = []
    for item in node.value:
        if not isinstance(item, yaml.ScalarNode):
            problems.add(f"{what}: every entry must be a name", _line(item), what)
            return None
        out.append((str(item.value), _line(item)))
    return out


def parse_sidecar(path: Path, text: str | None = None) -> dict:
    """Read a loops sidecar into plain data with line numbers (no robot needed).

    Returns:
        ``{"loops": [(frame_a, frame_b, kind, line)], "actuated": [(name, line)],
        "actuated_line": int, "reference": {name: (value, line)}, "reference_line": int}``.

    Raises:
        URDFError: not YAML, unknown keys, wrong shapes (with file and line).
    """
    import yaml

    label = str(path)
    if text is None:
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise RobotNotFound(f"{label}: no such loops file") from None
        except OSError as exc:
            raise URDFError(f"{label}: cannot read: {exc.strerror}", file=label) from None
    problems = _Problems(label)
    try:
        root = yaml.compose(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problems.add(
            f"not valid YAML: {getattr(exc, 'problem', exc)}",
            mark.line + 1 if mark else None,
        )
        problems.raise_if_any()
    if not isinstance(root, yaml.MappingNode):
        problems.add(
            "a loops file is a mapping with keys closed_loop, type, name_mot (and reference)",
            _line(root) if root is not None else 1,
        )
        problems.raise_if_any()
    fields = {}
    for key, value in root.value:
        name = str(key.value)
        if name not in ("closed_loop", "type", "name_mot", "reference"):
            _, hint = _close_matches(name, ["closed_loop", "type", "name_mot", "reference"])
            problems.add(
                f"unknown key {name!r}.{hint} Valid: closed_loop, type, name_mot, reference",
                _line(key),
                name,
            )
            continue
        fields[name] = (value, _line(key))
    for key in ("closed_loop", "type", "name_mot"):
        if key not in fields:
            problems.add(f"missing key {key!r}", 1, key)
    problems.raise_if_any()

    loops_node, loops_line = fields["closed_loop"]
    pairs: list[tuple[str, str, int]] = []
    if not isinstance(loops_node, yaml.SequenceNode) or not loops_node.value:
        problems.add("closed_loop must be a non-empty list of [frame, frame] pairs", loops_line)
    else:
        for item in loops_node.value:
            names = _scalar_list(item, "closed_loop", problems)
            if names is None:
                continue
            if len(names) != 2:
                problems.add(
                    f"closed_loop: a loop is a pair of frame names, got {len(names)} names",
                    _line(item),
                    "closed_loop",
                )
                continue
            pairs.append((names[0][0], names[1][0], _line(item)))
    kinds = _scalar_list(fields["type"][0], "type", problems) or []
    for kind, line in kinds:
        if kind.lower() not in _KINDS:
            problems.add(
                f"type: {kind!r} is not a closure type; use 3d (origins coincide) or 6d "
                "(frames coincide)",
                line,
                "type",
            )
    if kinds and pairs and len(kinds) != len(loops_node.value):
        problems.add(
            f"type has {len(kinds)} entries for {len(loops_node.value)} loops in closed_loop",
            fields["type"][1],
            "type",
        )
    actuated = _scalar_list(fields["name_mot"][0], "name_mot", problems) or []
    reference: dict[str, tuple[float, int]] = {}
    reference_line = None
    if "reference" in fields:
        node, reference_line = fields["reference"]
        if not isinstance(node, yaml.MappingNode):
            problems.add("reference must be a mapping {joint: position}", reference_line)
        else:
            from robojac._io import parse_number

            for k, v in node.value:
                try:
                    value = parse_number(str(v.value)) if isinstance(v, yaml.ScalarNode) else None
                except RobojacError:
                    value = None
                if value is None or not math.isfinite(value):
                    problems.add(
                        f"reference: joint {k.value!r} has no finite number", _line(v), "reference"
                    )
                    continue
                reference[str(k.value)] = (value, _line(k))
    problems.raise_if_any()
    return {
        "loops": [(a, b, kinds[i][0].lower(), line) for i, (a, b, line) in enumerate(pairs)],
        "actuated": actuated,
        "actuated_line": fields["name_mot"][1],
        "reference": reference,
        "reference_line": reference_line,
    }


def _cycle(robot: Robot, frame_a: str, frame_b: str) -> tuple[str, ...]:
    """Moving joints (with a degree of freedom) on the tree path between two frames."""
    model = robot.model

    def chain(fid: int) -> list[int]:
        out = []
        j = model.frames[fid].parentJoint
        while j > 0:
            out.append(j)
            j = model.parents[j]
        return out

    ca = chain(robot.frame_id(frame_a))
    cb = chain(robot.frame_id(frame_b))
    common = set(ca) & set(cb)
    ids = sorted((set(ca) | set(cb)) - common)
    movable = set(robot.dof_names)
    return tuple(model.names[j] for j in ids if model.names[j] in movable)


def build_loops(
    robot: Robot, spec: dict, source: str, *, terms: dict[str, str] | None = None
) -> Loops:
    """Check a parsed sidecar against the robot and assemble its reference configuration.

    Raises:
        URDFError: with file and line: unknown frames or joints, an actuated joint that is not
            a 1-DoF joint, a loop with no actuated joint on its cycle, a reference assembly
            that does not close, more (or fewer) actuated joints than the mobility.
    """
    problems = _Problems(source, terms)
    frames = robot.frame_names
    for j in robot.joints:
        if j.type in ("floating", "planar") or j.mimic is not None:
            problems.add(
                f"joint {j.name!r} is a {'mimic' if j.mimic else j.type} joint: robojac's "
                "closed chains take revolute, continuous and prismatic joints only",
                spec["actuated_line"],
                j.name,
            )
    problems.raise_if_any()
    closures = []
    for a, b, kind, line in spec["loops"]:
        bad = [f for f in (a, b) if f not in frames]
        for f in bad:
            _, hint = _close_matches(f, frames)
            problems.add(f"closed_loop: robot {robot.name!r} has no frame {f!r}.{hint}", line, f)
        if bad:
            continue
        if a == b:
            problems.add(f"closed_loop: a loop joins frame {a!r} to itself", line, a)
            continue
        closures.append(LoopClosure(a, b, kind, _cycle(robot, a, b), line))
    names = robot.dof_names
    actuated = []
    for name, line in spec["actuated"]:
        if name not in names:
            _, hint = _close_matches(name, names)
            problems.add(
                f"name_mot: robot {robot.name!r} has no joint {name!r}.{hint} "
                f"Valid: {', '.join(names)}",
                line,
                name,
            )
        elif name in actuated:
            problems.add(f"name_mot: joint {name!r} is listed twice", line, name)
        else:
            actuated.append(name)
    if not spec["actuated"]:
        problems.add("name_mot: no actuated joint is named", spec["actuated_line"], "name_mot")
    problems.raise_if_any()
    for cl in closures:
        if not cl.joints:
            problems.add(
                f"closed_loop: frames {cl.frame_a!r} and {cl.frame_b!r} are on the same body: "
                "the loop has no joint",
                cl.line,
                cl.name,
            )
        elif not set(cl.joints) & set(actuated):
            problems.add(
                f"closed_loop: loop {cl.name} names no actuated joint: none of its joints "
                f"({', '.join(cl.joints)}) is in name_mot",
                cl.line,
                cl.name,
            )
    theta0 = np.zeros(robot.dof)
    for name, (value, line) in spec["reference"].items():
        if name not in names:
            _, hint = _close_matches(name, names)
            problems.add(f"reference: robot {robot.name!r} has no joint {name!r}.{hint}", line)
            continue
        theta0[names.index(name)] = value
    problems.raise_if_any()

    a_idx = np.array([names.index(n) for n in actuated], dtype=int)
    p_idx = np.array([i for i in range(robot.dof) if names[i] not in actuated], dtype=int)
    closure = _Closure(robot, closures)
    # the reference is approximate: close it by moving the passive joints, else (more
    # actuators than the mechanism can take, a rough reference) all of them; minimum-norm
    # steps stay near what the file gives
    theta, norm = _newton(closure, theta0, p_idx, max_iter=100)
    if norm > CLOSURE_TOL:
        theta, _ = _newton(closure, theta0, np.arange(robot.dof), max_iter=100)
    c, C = closure.residual(theta, jacobian=True)
    where = spec["reference_line"] or spec["actuated_line"]
    if float(np.max(np.abs(c))) > CLOSURE_TOL:
        problems.add(
            f"reference: the loops cannot be closed from the reference configuration "
            f"(residual {float(np.max(np.abs(c))):.3g} m or rad); "
            "give joint positions near an assembly",
            where,
            "reference",
        )
        problems.raise_if_any()
    rank = _rank(C)
    mobility = robot.dof - rank
    if len(actuated) != mobility:
        more = len(actuated) > mobility
        problems.add(
            f"name_mot: {len(actuated)} actuated joints for a mechanism of mobility {mobility} "
            f"({robot.dof} tree joints, constraint rank {rank}): "
            + (
                "more actuators than the mechanism can move independently"
                if more
                else "fewer actuators than its mobility (the closed-chain Jacobian needs one "
                "actuator per degree of freedom)"
            ),
            spec["actuated_line"],
            "name_mot",
        )
    elif _rank(C[:, p_idx]) < p_idx.size:
        problems.add(
            "name_mot: at the reference assembly the actuated joints do not determine the "
            "passive ones (a parallel singularity, or actuators that cannot drive the loops); "
            "choose other actuated joints or another reference",
            spec["actuated_line"],
            "name_mot",
        )
    problems.raise_if_any()
    return Loops(
        closures=tuple(closures),
        actuated=tuple(actuated),
        reference=theta,
        mobility=mobility,
        constraint_rank=rank,
        source=source,
        actuated_index=a_idx,
        passive_index=p_idx,
    )


def load_sidecar(robot: Robot, path: Path) -> Loops:
    """Parse, check and assemble ``path`` for ``robot`` (see :func:`build_loops`)."""
    return build_loops(robot, parse_sidecar(path), str(path))


def find_sidecar(urdf: Path | None) -> Path | None:
    """The loops file beside a URDF, or None (no file, or a URDF given as a string)."""
    if urdf is None:
        return None
    p = sidecar_path(urdf)
    return p if p.is_file() else None
