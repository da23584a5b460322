"""The robot's visual geometry: meshes resolved before Pinocchio sees them.

A mesh that is missing or that Pinocchio's loader cannot read becomes a small box, with a
warning naming the mesh and the reason, and the other meshes stay meshes.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterator

import numpy as np
import pinocchio as pin

from robojac.model import Robot, _capture_stderr

PLACEHOLDER_SIZE = 0.05
"""Edge [m] of the box drawn in place of a missing mesh."""


def visual_urdf(robot: Robot, placeholder: float = PLACEHOLDER_SIZE) -> tuple[str, list[str]]:
    """The robot's URDF with every visual mesh resolved to an absolute path.

    Pinocchio's geometry builder throws on the first mesh it cannot find, so meshes are looked
    up first with :meth:`robojac.Robot.mesh_resolver`: a found mesh gets its absolute path, a
    missing one is replaced by a ``placeholder`` box (and named in a warning).

    Args:
        robot: the robot.
        placeholder: edge [m] of the replacement box.

    Returns:
        (URDF text, warnings), one warning per missing mesh.
    """
    root = ET.fromstring(robot.urdf)
    resolver = robot.mesh_resolver()
    messages: list[str] = []
    for link, geometry, mesh in _visual_meshes(root):
        filename = (mesh.get("filename") or "").strip()
        found = resolver.resolve(filename) if filename else None
        if found is not None:
            mesh.set("filename", str(found))
            continue
        where = ", ".join(str(d) for d in resolver.search_dirs(filename)) or "-"
        messages.append(
            f"link {link.get('name')!r}: visual mesh {filename!r} not found "
            f"(looked in {where}); {_drawn_as_box(placeholder)}"
        )
        _to_box(geometry, mesh, placeholder)
    return ET.tostring(root, encoding="unicode"), messages


def _visual_meshes(root: ET.Element) -> Iterator[tuple[ET.Element, ET.Element, ET.Element]]:
    """(link, geometry, mesh) of every ``<visual>`` mesh of the URDF tree ``root``.

    The caller may replace the mesh (:func:`_to_box`) before taking the next one."""
    for link in root.findall("link"):
        for visual in link.findall("visual"):
            geometry = visual.find("geometry")
            mesh = geometry.find("mesh") if geometry is not None else None
            if mesh is not None:
                yield link, geometry, mesh


def _to_box(geometry: ET.Element, mesh: ET.Element, edge: float) -> None:
    """Replace ``mesh`` in ``geometry`` by a cube of edge ``edge`` [m]."""
    geometry.remove(mesh)
    ET.SubElement(geometry, "box", size=f"{edge} {edge} {edge}")


def _drawn_as_box(edge: float) -> str:
    """How the warnings say a mesh was replaced (:func:`_to_box`)."""
    return f"drawn as a {edge * 100:g} cm box"


def _boxes_only(urdf: str, placeholder: float) -> str:
    """``urdf`` with every visual mesh replaced by a box (the last resort)."""
    root = ET.fromstring(urdf)
    for _, geometry, mesh in _visual_meshes(root):
        _to_box(geometry, mesh, placeholder)
    return ET.tostring(root, encoding="unicode")


def _cpp_reason(text: str) -> str:
    """The reason in a coal/Pinocchio C++ exception text, on one line.

    Such a text reads ``From file: ...  in function: ...  at line: ...  message: Could not
    load resource PATH  <assimp's reason>  Hint: ...``; the source location and the hint are
    noise to a user, the resource line repeats the path the caller already names.
    """
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    for i, line in enumerate(lines):
        if line.startswith("message:"):
            lines = [line[len("message:") :].strip(), *lines[i + 1 :]]
            break
    lines = [line for line in lines if line and not line.startswith("Hint:")]
    if len(lines) > 1 and lines[0].startswith("Could not load resource"):
        lines = lines[1:]
    return "; ".join(line.rstrip(".") for line in lines) or "no reason given"


def _mesh_problem(path: str) -> str | None:
    """Why coal (Pinocchio's mesh loader) cannot read the mesh file ``path``, or None."""
    try:
        import coal
    except ImportError:  # pragma: no cover - Pinocchio built against hpp-fcl (before coal)
        import hppfcl as coal
    with _capture_stderr() as err:
        try:
            coal.MeshLoader().load(path, np.ones(3))
        except Exception as exc:  # coal raises ValueError/RuntimeError with a C++ trace
            return _cpp_reason(f"{exc}\n{err.text()}")
    return None


def _box_unreadable_meshes(urdf: str, placeholder: float) -> tuple[str, list[str]]:
    """``urdf`` (meshes resolved, see :func:`visual_urdf`) with each visual mesh that cannot be
    read replaced by a ``placeholder`` box; one message per mesh file, with the reason."""
    root = ET.fromstring(urdf)
    problems: dict[str, str | None] = {}
    users: dict[str, list[str]] = {}
    for link, geometry, mesh in _visual_meshes(root):
        filename = (mesh.get("filename") or "").strip()
        if filename not in problems:
            problems[filename] = _mesh_problem(filename)
        if problems[filename] is None:
            continue
        users.setdefault(filename, []).append(str(link.get("name")))
        _to_box(geometry, mesh, placeholder)
    messages = []
    for filename, links in users.items():
        names = list(dict.fromkeys(links))
        named = ("link " if len(names) == 1 else "links ") + ", ".join(map(repr, names))
        messages.append(
            f"{named}: visual mesh {filename!r} cannot be read ({problems[filename]}); "
            f"{_drawn_as_box(placeholder)}"
        )
    return ET.tostring(root, encoding="unicode"), messages


class _GeometryError(Exception):
    """Pinocchio could not build the visual geometry model; ``reason`` is on one line."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def _geometry_model(robot: Robot, urdf: str) -> pin.GeometryModel:
    dirs = [str(p) for p in robot.package_dirs]
    with _capture_stderr() as err:  # assimp and urdfdom write to fd 2: keep it off the terminal
        try:
            return pin.buildGeomFromUrdfString(robot.model, urdf, pin.VISUAL, package_dirs=dirs)
        except (RuntimeError, ValueError) as exc:
            failure = f"{exc}\n"
    raise _GeometryError(_cpp_reason(failure + err.text()))


def _build_visual_model(robot: Robot) -> tuple[pin.GeometryModel, list[str]]:
    """The visual geometry, every mesh that cannot be used replaced by a box, and one message
    per replaced mesh (missing, or unreadable with the loader's reason).

    Pinocchio's builder throws on the first mesh it cannot load, so when it does each mesh is
    tried alone and only the failing ones become boxes."""
    text, messages = visual_urdf(robot)
    try:
        return _geometry_model(robot, text), messages
    except _GeometryError:
        pass
    text, unreadable = _box_unreadable_meshes(text, PLACEHOLDER_SIZE)
    messages += unreadable
    try:
        return _geometry_model(robot, text), messages
    except _GeometryError as exc:  # not one mesh's fault: give up on meshes
        messages.append(
            f"Pinocchio could not load the visual geometry ({exc.reason}); every mesh is "
            f"{_drawn_as_box(PLACEHOLDER_SIZE)}"
        )
        return _geometry_model(robot, _boxes_only(text, PLACEHOLDER_SIZE)), messages
