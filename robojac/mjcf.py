"""MuJoCo MJCF files: open trees and ``equality`` ``connect`` / ``weld`` loops.

Pinocchio 4.1 builds the tree and the loop constraints
(``pin.buildModelAndConstraintsFromMJCF`` -> model, ``PointAnchorConstraintModel`` list for
``connect``, ``FrameAnchorConstraintModel`` list for ``weld``). robojac reads each constraint's
``joint1_id`` / ``joint1_placement`` and ``joint2_id`` / ``joint2_placement`` and adds the two
anchors to the model as operational frames (``<name>_anchor1``, ``<name>_anchor2``; ``<name>``
the equality's name, or ``loop<i>``), so that a MJCF loop is a :class:`robojac.loops.
LoopClosure` like a sidecar's (``connect`` -> ``3d``, ``weld`` -> ``6d``). The actuated joints
are those the ``<actuator>`` elements drive (``joint=``). MuJoCo computes the second anchor at
the model's reference configuration ``qpos0`` (all zeros here), so that is the reference
assembly.

Pinocchio 4.1's parser reads only the first body directly under ``<worldbody>``: the others, their
joints and frames, vanish without a word. robojac therefore hands Pinocchio a copy whose
``<worldbody>`` holds one jointless body, ``mjcf_world``, wrapping all of them (a fixed body at
the world origin changes no kinematics), and says so in ``robot.warnings``.

``robot.urdf`` of a MJCF robot is a URDF written from the Pinocchio model (a link per body,
site and joint frame, the joints with Pinocchio's placements and axes): the joint-screw
construction (:mod:`robojac.screws`) reads it. With the ``mujoco`` package installed,
:func:`mujoco_jacobian` computes MuJoCo's own ``mj_jac`` for the audit: a third
implementation that shares no code with Pinocchio, from the original file.
"""

from __future__ import annotations

import re
import tempfile
import xml.parsers.expat
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robojac.exceptions import URDFError, _close_matches

if TYPE_CHECKING:
    from robojac.model import Robot

__all__ = ["WRAPPER_BODY", "is_mjcf", "load_mjcf", "mujoco_jacobian"]

WRAPPER_BODY = "mjcf_world"
"""The jointless body robojac wraps the bodies under ``<worldbody>`` in."""

_ACTUATORS = ("motor", "position", "velocity", "general", "intvelocity", "damper", "cylinder")


class _Element:
    __slots__ = ("attrib", "children", "line", "tag")

    def __init__(self, tag: str, attrib: dict[str, str], line: int):
        self.tag, self.attrib, self.line = tag, attrib, line
        self.children: list[_Element] = []

    def iter(self, tag: str):
        for child in self.children:
            if child.tag == tag:
                yield child
            yield from child.iter(tag)


def _parse(text: str, label: str) -> _Element:
    parser = xml.parsers.expat.ParserCreate()
    stack: list[_Element] = []
    roots: list[_Element] = []

    def start(tag: str, attrib: dict[str, str]) -> None:
        el = _Element(tag, attrib, parser.CurrentLineNumber)
        (stack[-1].children if stack else roots).append(el)
        stack.append(el)

    parser.StartElementHandler = start
    parser.EndElementHandler = lambda _tag: stack.pop()
    try:
        parser.Parse(text.encode("utf-8"), True)
    except xml.parsers.expat.ExpatError as exc:
        raise URDFError(f"{label}:{exc.lineno}: not well-formed XML: {exc}", file=label) from None
    return roots[0]


def is_mjcf(text: str) -> bool:
    """Whether XML text is a MJCF file (root element ``<mujoco>``)."""
    head = text.lstrip()
    if head.startswith("<?xml"):
        head = head[head.find("?>") + 2 :].lstrip()
    while head.startswith("<!--"):
        head = head[head.find("-->") + 3 :].lstrip()
    return head.startswith("<mujoco")


def _preflight(root: _Element, label: str) -> tuple[dict, list[str]]:
    """Checks the MJCF before Pinocchio sees it. -> (facts with lines, warnings)."""
    from robojac.loops_file import _Problems  # the sidecar's collector: file:line problems

    problems = _Problems(label)
    warnings: list[str] = []
    if root.tag != "mujoco":
        problems.add(f"the root element is <{root.tag}>, not <mujoco>", root.line)
        problems.raise_if_any()
    for inc in root.iter("include"):
        problems.add(
            f"<include file={inc.attrib.get('file', '')!r}>: robojac reads one MJCF file; "
            "merge the included file first",
            inc.line,
            "include",
        )
    worlds = [c for c in root.children if c.tag == "worldbody"]
    if not worlds:
        problems.add("no <worldbody>", root.line)
    problems.raise_if_any()
    bodies = {b.attrib.get("name", ""): b for b in root.iter("body")}
    top = [c for w in worlds for c in w.children if c.tag == "body"]
    if len(top) > 1:
        names = ", ".join(repr(b.attrib.get("name", "?")) for b in top)
        warnings.append(
            f"{label}:{top[1].line}: {len(top)} bodies directly under <worldbody> ({names}): "
            f"Pinocchio 4.1 would read only the first; robojac wraps them in one fixed body "
            f"{WRAPPER_BODY!r}"
        )
    for j in root.iter("joint"):
        kind = j.attrib.get("type", "hinge")
        if kind not in ("hinge", "slide", "free"):
            problems.add(
                f"joint {j.attrib.get('name', '?')!r}: type {kind!r} is not supported (robojac "
                "takes hinge, slide and free joints)",
                j.line,
                j.attrib.get("name"),
            )
    loops = []
    equality = [c for c in root.children if c.tag == "equality"]
    for eq in equality:
        for c in eq.children:
            if c.tag not in ("connect", "weld"):
                problems.add(
                    f"<equality><{c.tag}>: robojac closes loops of <connect> and <weld> only",
                    c.line,
                    c.tag,
                )
                continue
            if "site1" in c.attrib or "site2" in c.attrib:
                problems.add(
                    f"<{c.tag}> by sites: robojac reads body-based {c.tag} constraints "
                    "(body1, body2, anchor) only",
                    c.line,
                    c.tag,
                )
                continue
            for key in ("body1", "body2"):
                name = c.attrib.get(key)
                if key == "body1" and not name:
                    problems.add(f"<{c.tag}> has no body1", c.line, c.tag)
                elif name and name != "world" and name not in bodies:
                    _, hint = _close_matches(name, list(bodies))
                    problems.add(f"<{c.tag}> {key}: no body {name!r}.{hint}", c.line, c.tag)
            loops.append((c.attrib.get("name") or f"loop{len(loops) + 1}", c.tag, c.line))
    actuated = []
    actuator_line = None
    for act in (c for c in root.children if c.tag == "actuator"):
        actuator_line = actuator_line or act.line
        for a in act.children:
            if a.tag not in _ACTUATORS:
                continue
            joint = a.attrib.get("joint")
            if not joint:
                problems.add(
                    f"<{a.tag}> {a.attrib.get('name', '')!r} drives no joint (tendon, site and "
                    "body transmissions are not supported)",
                    a.line,
                    a.tag,
                )
                continue
            actuated.append((joint, a.line))
    problems.raise_if_any()
    return {
        "loops": loops,
        "actuated": actuated,
        "actuated_line": actuator_line or root.line,
        "wrap": len(top) > 1,
    }, warnings


def _wrapped(text: str) -> str:
    """``text`` with every child of ``<worldbody>`` inside one jointless body (comments, which
    may mention the tags, are skipped)."""
    tags = [
        m
        for m in re.finditer(r"<!--.*?-->|<worldbody\b[^>]*>|</worldbody\s*>", text, re.S)
        if not m.group().startswith("<!--")
    ]
    opening = next((m for m in tags if m.group().startswith("<worldbody")), None)
    closing = next((m for m in tags if m.group().startswith("</")), None)
    if opening is None or closing is None or opening.group().endswith("/>"):
        return text
    return (
        text[: opening.end()]
        + f'<body name="{WRAPPER_BODY}">'
        + text[opening.end() : closing.start()]
        + "</body>"
        + text[closing.start() :]
    )


def _build(text: str, label: str, floating_base: bool) -> tuple[pin.Model, list, list]:
    from robojac.model import _capture_stderr

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "robot.xml"
        path.write_text(text, encoding="utf-8")
        try:
            with _capture_stderr() as err:
                if floating_base:
                    model, points, frames = pin.buildModelAndConstraintsFromMJCF(
                        str(path), pin.JointModelFreeFlyer()
                    )
                else:
                    model, points, frames = pin.buildModelAndConstraintsFromMJCF(str(path))
        except Exception as exc:  # Pinocchio raises ValueError/RuntimeError
            reason = err.text().strip()
            raise URDFError(
                f"{label}: Pinocchio could not build the MJCF model: {exc}"
                + (f" (parser said: {reason})" if reason else ""),
                file=label,
            ) from None
    return model, list(points), list(frames)


def _slide_ranges(model: pin.Model, root: _Element) -> None:
    """Pinocchio 4.1 converts a slide joint's range from degrees like a hinge's (``range="-0.5
    0.5"`` becomes +-0.0087 m); MuJoCo applies the angle unit to hinge and ball joints only. Put
    the file's lengths back."""
    for j in root.iter("joint"):
        if j.attrib.get("type") != "slide" or "range" not in j.attrib:
            continue
        name = j.attrib.get("name", "")
        if not model.existJointName(name):
            continue
        values = j.attrib["range"].split()
        if len(values) != 2:
            continue
        jm = model.joints[model.getJointId(name)]
        lo, hi = (float(v) for v in values)
        lower, upper = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
        lower[jm.idx_q], upper[jm.idx_q] = lo, hi
        model.lowerPositionLimit, model.upperPositionLimit = lower, upper


def _joint_kind(model: pin.Model, jid: int) -> tuple[str, np.ndarray]:
    """-> (URDF joint type, (3,) axis in the joint frame)."""
    jm = model.joints[jid]
    short = jm.shortname()
    if short == "JointModelFreeFlyer":
        return "floating", np.zeros(3)
    if jm.nv != 1 or jm.nq != 1:
        raise URDFError(f"joint {model.names[jid]!r}: {short} has no URDF counterpart")
    jd = jm.createData()
    jm.calc(jd, np.zeros(1))
    S = np.asarray(jd.S).reshape(6)
    if np.linalg.norm(S[3:]) > 1e-12:
        return "revolute", S[3:] / np.linalg.norm(S[3:])
    return "prismatic", S[:3] / np.linalg.norm(S[:3])


def _origin(T: pin.SE3) -> str:
    xyz = " ".join(repr(float(v)) for v in T.translation)
    rpy = " ".join(repr(float(v)) for v in pin.rpy.matrixToRpy(T.rotation))
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def _urdf(model: pin.Model, name: str) -> str:
    """A URDF with the kinematics of ``model``: link ``universe`` at the world, a link per
    joint frame (the body on it when it sits at the joint), and a fixed link per other body,
    site and anchor frame."""
    link_of = {0: "universe"}
    used = {"universe"}
    for jid in range(1, model.njoints):
        on = [
            f.name
            for f in model.frames
            if f.parentJoint == jid
            and f.type == pin.FrameType.BODY
            and f.placement.isIdentity(1e-12)
        ]
        link = on[0] if on and on[0] not in used else f"{model.names[jid]}_frame"
        link_of[jid] = link
        used.add(link)
    lines = [f'<robot name="{name}">', '  <link name="universe"/>']
    for jid in range(1, model.njoints):
        lines.append(f'  <link name="{link_of[jid]}"/>')
        kind, axis = _joint_kind(model, jid)
        jm = model.joints[jid]
        lo = float(model.lowerPositionLimit[jm.idx_q])
        hi = float(model.upperPositionLimit[jm.idx_q])
        body = [
            f'  <joint name="{model.names[jid]}" type="{kind}">',
            f'    <parent link="{link_of[model.parents[jid]]}"/>',
            f'    <child link="{link_of[jid]}"/>',
            "    " + _origin(model.jointPlacements[jid]),
        ]
        if kind != "floating":
            body.append(f'    <axis xyz="{" ".join(repr(float(a)) for a in axis)}"/>')
            # an unlimited hinge: robojac samples it in [-pi, pi] either way
            lo = lo if np.isfinite(lo) and abs(lo) < 1e10 else -np.pi
            hi = hi if np.isfinite(hi) and abs(hi) < 1e10 else np.pi
            body.append(f'    <limit lower="{lo!r}" upper="{hi!r}" effort="1" velocity="1"/>')
        body.append("  </joint>")
        lines += body
    for f in model.frames:
        if f.type in (pin.FrameType.JOINT,) or f.name in used:
            continue
        if f.type == pin.FrameType.FIXED_JOINT and f.name == "universe":
            continue
        used.add(f.name)
        lines.append(f'  <link name="{f.name}"/>')
        lines += [
            f'  <joint name="{f.name}_fixed" type="fixed">',
            f'    <parent link="{link_of[f.parentJoint]}"/>',
            f'    <child link="{f.name}"/>',
            "    " + _origin(f.placement),
            "  </joint>",
        ]
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def _add_anchor(model: pin.Model, name: str, joint: int, placement: pin.SE3) -> str:
    parent = next(
        (i for i, f in enumerate(model.frames) if f.parentJoint == joint), 0
    )  # the joint's (or the universe's) first frame
    model.addFrame(pin.Frame(name, joint, parent, pin.SE3(placement), pin.FrameType.OP_FRAME))
    return name


def load_mjcf(
    text: str,
    path: Path | None,
    label: str,
    *,
    floating_base: bool = False,
    tool: str | None = None,
) -> Robot:
    """Build a :class:`~robojac.model.Robot` (with :class:`~robojac.loops.Loops` when the file
    has ``equality`` loops) from MJCF text. See the module docstring.

    Raises:
        URDFError: malformed XML, unsupported elements (named, with line), Pinocchio's refusal,
            loops without actuators or with more actuators than the mobility.
    """
    import xml.etree.ElementTree as ET

    from robojac.exceptions import FrameNotFound
    from robojac.model import Robot, _default_tool, _joint_table

    root = _parse(text, label)
    facts, warnings = _preflight(root, label)
    source = _wrapped(text) if facts["wrap"] else text
    model, points, welds = _build(source, label, floating_base)
    _slide_ranges(model, root)
    kinds = {"connect": "3d", "weld": "6d"}
    lines = {n: line for n, _, line in facts["loops"]}
    closures = []
    constraints = [("connect", c) for c in points] + [("weld", c) for c in welds]
    declared = {"connect": [n for n, t, _ in facts["loops"] if t == "connect"]}
    declared["weld"] = [n for n, t, _ in facts["loops"] if t == "weld"]
    for tag, c in constraints:
        # Pinocchio lists connects, then welds, each in file order
        name = declared[tag].pop(0) if declared[tag] else f"loop{len(closures) + 1}"
        a = _add_anchor(model, f"{name}_anchor1", c.joint1_id, c.joint1_placement)
        b = _add_anchor(model, f"{name}_anchor2", c.joint2_id, c.joint2_placement)
        closures.append((a, b, kinds[tag], lines.get(name)))
    robot_name = root.attrib.get("model") or (path.stem if path is not None else "mjcf")
    urdf = _urdf(model, robot_name)
    xml_root = ET.fromstring(urdf)
    joints = _joint_table(model, xml_root, floating_base)
    frame_names = {f.name for f in model.frames}
    if tool is not None:
        if tool not in frame_names:
            raise FrameNotFound(tool, robot_name, [f.name for f in model.frames])
        tool_frame = tool
    elif "tool" in frame_names:
        tool_frame = "tool"
    else:
        tool_frame = _default_tool(xml_root, frame_names)
    robot = Robot(
        name=robot_name,
        source=label,
        path=path,
        urdf=urdf,
        model=model,
        joints=joints,
        tool_frame=tool_frame,
        floating_base=floating_base,
        warnings=tuple(warnings),
        package_dirs=(),
        mjcf=text,
    )
    if closures:
        from robojac.loops_file import build_loops

        spec = {
            "loops": closures,
            "actuated": facts["actuated"],
            "actuated_line": facts["actuated_line"],
            "reference": {},
            "reference_line": None,
        }
        terms = {"name_mot": "<actuator>", "closed_loop": "<equality>", "reference": "qpos0"}
        robot.loops = build_loops(robot, spec, label, terms=terms)
    return robot


def mujoco_jacobian(robot: Robot, theta: Any, frame: str) -> np.ndarray | None:
    """MuJoCo's ``mj_jac`` for the body or site ``frame`` at tree joint positions ``theta``:
    (6, dof) rows (v; omega) in world axes, v the velocity of the frame's origin (Pinocchio's
    local-world-aligned), columns in ``robot.dof_names`` order. None when ``mujoco`` is not
    installed, the robot is not from MJCF, MuJoCo's compiler refuses the file (e.g. massless
    moving bodies, which Pinocchio's kinematics do not mind) or has no body or site of that
    name.
    """
    text = getattr(robot, "mjcf", None)
    if text is None:
        return None
    try:
        import mujoco
    except ImportError:
        return None
    m = _mujoco_model(robot, text)
    if m is None:
        return None
    d = mujoco.MjData(m)
    theta = robot.as_array(theta)
    for j in robot.joints:
        if j.type not in ("revolute", "prismatic"):
            return None
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j.name)
        if jid < 0:
            return None
        d.qpos[m.jnt_qposadr[jid]] = theta[j.dof_index]
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, frame)
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, frame)
    if bid >= 0:
        point, body = d.xpos[bid].copy(), bid
    elif sid >= 0:
        point, body = d.site_xpos[sid].copy(), int(m.site_bodyid[sid])
    else:
        return None
    jacp = np.zeros((3, m.nv))
    jacr = np.zeros((3, m.nv))
    mujoco.mj_jac(m, d, jacp, jacr, point, body)
    out = np.zeros((6, robot.dof))
    for j in robot.joints:
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j.name)
        col = m.jnt_dofadr[jid]
        out[:3, j.dof_index] = jacp[:, col]
        out[3:, j.dof_index] = jacr[:, col]
    return out


def _mujoco_model(robot: Robot, text: str):
    cached = robot.__dict__.get("_mujoco_model")
    if cached is None:
        import mujoco

        try:
            cached = mujoco.MjModel.from_xml_string(text)
        except ValueError:  # MuJoCo's compiler refuses it (e.g. massless moving bodies)
            cached = False
        robot.__dict__["_mujoco_model"] = cached
    return cached or None
