"""Checks a URDF before Pinocchio sees it.

Pinocchio (through urdfdom) rejects many broken files with a bare "The XML stream does not
contain a valid URDF model", and silently accepts others it then gets wrong: a zero joint axis
builds a joint that cannot move, a mass that is not a number drops the link's inertia. This
module reads the file itself and reports every problem with the file line and the element it is
in, e.g. ``robot.urdf:12: joint 'j2': child link 'link9' does not exist``.

Errors are what makes the file unusable, or silently wrong, in Pinocchio; warnings are what
Pinocchio accepts but is probably not meant (non-unit axis, lower > upper, missing inertials,
meshes not found).

The XML is parsed with expat into a light tree that records each element's start line
(ElementTree does not keep line numbers), and every graph walk is iterative, so a cyclic file
cannot hang the check and a 5000-link chain cannot overflow the stack.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
import re
import xml.parsers.expat
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from robojac.exceptions import InvalidArgument, URDFError
from robojac.resources import MeshResolver

__all__ = ["JOINT_TYPES", "CheckResult", "Problem", "check_urdf"]

JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
"""The joint types of the URDF specification."""

_MOVING_1DOF = frozenset({"revolute", "continuous", "prismatic"})
_LIMITED = frozenset({"revolute", "prismatic"})
_INERTIA = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
# The number syntax urdfdom accepts (C++ stream extraction): no "nan", "inf", "0x10" or "1_0",
# all of which Python's float() would take.
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_AXIS_ZERO = 1e-12  # [-] below this norm the axis has no direction
_AXIS_UNIT_TOL = 1e-4  # [-] |norm - 1| above this is reported as a non-unit axis
_MAX_LISTED = 10  # names listed in one message before "and N more"
_MAX_SUGGESTIONS = 20  # "did you mean" lookups per file (each is O(number of links))


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a URDF.

    Attributes:
        message: what is wrong, starting with the element it is in, e.g.
            ``"joint 'j2': child link 'link9' does not exist"``.
        line: 1-based line in the file, None when unknown.
        element: the link, joint or robot it is in, e.g. ``"joint 'j2'"``; None when there is
            none (invalid XML, a nameless element).
    """

    message: str
    line: int | None
    element: str | None

    def to_dict(self) -> dict:
        """The problem as plain JSON-ready data."""
        return {"message": self.message, "line": self.line, "element": self.element}

    def where(self, file: str) -> str:
        """``file:line``, or ``file`` when the line is unknown."""
        return f"{file}:{self.line}" if self.line is not None else file


@dataclass(frozen=True)
class CheckResult:
    """The outcome of :func:`check_urdf`.

    Attributes:
        file: the checked path, or ``"<string>"``.
        errors: problems that make the file unusable or silently wrong: the causes in file
            order, then what follows from them (the tree's shape: several roots, a link with
            two parents, a cycle) in file order.
        warnings: problems Pinocchio accepts but that are probably unintended, in file order.
    """

    file: str
    errors: tuple[Problem, ...]
    warnings: tuple[Problem, ...]

    @property
    def ok(self) -> bool:
        """True when there is no error (warnings allowed)."""
        return not self.errors

    def to_dict(self) -> dict:
        """The result as plain JSON-ready data."""
        return {
            "file": self.file,
            "ok": self.ok,
            "errors": [p.to_dict() for p in self.errors],
            "warnings": [p.to_dict() for p in self.warnings],
        }

    def raise_for_errors(self) -> None:
        """Raises when there is an error.

        Raises:
            URDFError: message ``"<file>:<line>: <first error> (+N more: robojac check
                <file> lists them)"``, with every error in ``problems``.
        """
        if not self.errors:
            return
        first = self.errors[0]
        more = ""
        if len(self.errors) > 1:
            n = len(self.errors) - 1
            see = (
                "URDFError.problems lists them"
                if self.file == "<string>"
                else f"`robojac check {self.file}` lists them"
            )
            more = f" (+{n} more: {see})"
        raise URDFError(
            f"{first.where(self.file)}: {first.message}{more}", problems=self.errors, file=self.file
        )


class _Element:
    """An XML element and the line its start tag is on.

    It answers the few ElementTree calls the loader makes (``find``, ``findall``, ``get``), so
    that :func:`robojac.load` builds its joint table from this very parse.
    """

    __slots__ = ("attrib", "children", "line", "tag")

    def __init__(self, tag: str, attrib: dict[str, str], line: int):
        self.tag = tag
        self.attrib = attrib
        self.line = line
        self.children: list[_Element] = []

    def find(self, tag: str) -> _Element | None:
        for child in self.children:
            if child.tag == tag:
                return child
        return None

    def findall(self, tag: str) -> list[_Element]:
        return [child for child in self.children if child.tag == tag]

    def get(self, key: str, default: str | None = None) -> str | None:
        return self.attrib.get(key, default)


# Prefixes every XML document has; "xmlns" itself declares the others.
_BUILTIN_PREFIXES = frozenset({"xml", "xmlns"})
_UNDECLARED_URI = "urn:robojac:undeclared-prefix:"


@dataclass
class _Parsed:
    """The result of :func:`_parse_xml`.

    Attributes:
        root: the root element.
        xacro: the first ``xacro:`` element, or None.
        undeclared: prefix -> (line, ``<tag>`` or ``attr=``) of its first use, for every
            namespace prefix used without an ``xmlns:`` declaration in scope, in order of use.
        data: the document with a declaration of each undeclared prefix added to the root's
            start tag (on the root's own line, so line numbers do not move), which namespace
            aware parsers (ElementTree, lxml) read; the input itself when nothing was added.
    """

    root: _Element
    xacro: _Element | None
    undeclared: dict[str, tuple[int, str]]
    data: bytes


class _XMLError(Exception):
    """Not well-formed XML: ``message`` (what and where it opened) at ``line``."""

    def __init__(self, message: str, line: int | None):
        super().__init__(message)
        self.message = message
        self.line = line


def _describe(element: _Element) -> str:
    name = element.attrib.get("name")
    return f"<{element.tag} name={name!r}>" if name is not None else f"<{element.tag}>"


# a tag or an attribute name with a colon, as bytes (in any ASCII-compatible encoding); may
# also match inside comments or text, which only costs the slower parse
_PREFIXED_NAME = re.compile(rb"<[A-Za-z_][\w.-]*:|\s[A-Za-z_][\w.-]*:[\w.-]*\s*=")


def _parse_xml(data: bytes, encoding: str | None) -> _Parsed:
    """Parses XML into :class:`_Element` nodes, as urdfdom reads it: a namespace prefix
    without a declaration is no error (its elements and attributes match no URDF tag), it is
    recorded in :attr:`_Parsed.undeclared`.

    Raises:
        _XMLError: the XML is not well formed; for a tag left open, the message names the
            element and the line it opened on.
    """
    parser = xml.parsers.expat.ParserCreate(encoding)
    stack: list[_Element] = []
    scopes: list[frozenset[str]] = [_BUILTIN_PREFIXES]
    roots: list[_Element] = []
    xacro: list[_Element] = []
    undeclared: dict[str, tuple[int, str]] = {}
    root_tag_end: list[int] = []  # byte offset just after the root's tag name

    def note(name: str, what: str, scope: frozenset[str]) -> None:
        prefix = name.partition(":")[0]
        if prefix not in scope and prefix not in undeclared:
            undeclared[prefix] = (parser.CurrentLineNumber, what)

    def start(tag: str, attrib: dict[str, str]) -> None:
        element = _Element(tag, attrib, parser.CurrentLineNumber)
        if stack:
            stack[-1].children.append(element)
        else:
            if not roots:
                root_tag_end.append(parser.CurrentByteIndex + 1 + len(tag.encode("utf-8")))
            roots.append(element)
        stack.append(element)
        # names with a colon are rare: the common element costs two `in` tests
        scope = scopes[-1]
        prefixed = [a for a in attrib if ":" in a] if attrib else ()
        if prefixed:
            declared = [a[6:] for a in prefixed if a.startswith("xmlns:")]
            if declared:
                scope = scope | frozenset(declared)
            for a in prefixed:
                note(a, f"attribute {a}", scope)
        scopes.append(scope)
        if ":" in tag:
            note(tag, f"<{tag}>", scope)
            if not xacro and tag.startswith("xacro:"):
                xacro.append(element)

    def end(_tag: str) -> None:
        stack.pop()
        scopes.pop()

    def start_plain(tag: str, attrib: dict[str, str]) -> None:
        element = _Element(tag, attrib, parser.CurrentLineNumber)
        (stack[-1].children if stack else roots).append(element)
        stack.append(element)

    def end_plain(_tag: str) -> None:
        stack.pop()

    def entity(name: str, *_args: object) -> None:
        # expat would expand it; urdfdom (tinyxml2) does not and reads "&name;" as text
        raise _XMLError(
            f"<!ENTITY {name}> declares an XML entity: urdfdom (Pinocchio's parser) does not "
            f"expand entities, so &{name}; would reach it as text; write the value itself",
            parser.CurrentLineNumber,
        )

    if _PREFIXED_NAME.search(data):
        parser.StartElementHandler = start
        parser.EndElementHandler = end
    else:  # no name with a colon anywhere: the namespace bookkeeping has nothing to find
        parser.StartElementHandler = start_plain
        parser.EndElementHandler = end_plain
    parser.EntityDeclHandler = entity
    try:
        parser.Parse(data, True)
    except xml.parsers.expat.ExpatError as err:
        reason = xml.parsers.expat.ErrorString(err.code)
        codes = xml.parsers.expat.errors.codes
        errors = xml.parsers.expat.errors
        if stack and err.code == codes[errors.XML_ERROR_TAG_MISMATCH]:
            raise _XMLError(
                f"invalid XML: {_describe(stack[-1])} is never closed: the end tag on line "
                f"{err.lineno} (column {err.offset + 1}) does not match it",
                stack[-1].line,
            ) from None
        if stack and err.code == codes[errors.XML_ERROR_NO_ELEMENTS]:
            raise _XMLError(
                f"invalid XML: {_describe(stack[-1])} is never closed: the file ends on line "
                f"{err.lineno} while it is open",
                stack[-1].line,
            ) from None
        raise _XMLError(f"invalid XML: {reason} (column {err.offset + 1})", err.lineno) from None
    if undeclared:
        declarations = "".join(f' xmlns:{p}="{_UNDECLARED_URI}{p}"' for p in undeclared).encode(
            "utf-8"
        )
        cut = root_tag_end[0]
        data = data[:cut] + declarations + data[cut:]
    return _Parsed(roots[0], xacro[0] if xacro else None, undeclared, data)


def _without_undeclared(parsed: _Parsed) -> str:
    """The document with what urdfdom ignores removed: every element and attribute whose
    namespace prefix is undeclared. Namespace-aware readers of ``robot.urdf`` (ElementTree,
    yourdfpy, which refuses unknown tags inside <geometry>) then see what Pinocchio sees.

    Raises:
        xml.etree.ElementTree.ParseError: a name ElementTree cannot read even so (``a:b:c``).
    """
    import xml.etree.ElementTree as ET

    root = ET.fromstring(parsed.data)
    foreign = "{" + _UNDECLARED_URI
    for element in root.iter():
        for key in [k for k in element.attrib if k.startswith(foreign)]:
            del element.attrib[key]
        for child in [c for c in element if isinstance(c.tag, str) and c.tag.startswith(foreign)]:
            element.remove(child)
    return ET.tostring(root, encoding="unicode")


_NAMED_ELEMENT = re.compile(
    r"<(link|joint|robot)\b[^>]*?\bname\s*=\s*(['\"])(.*?)\2[^>]*?(/?)>", re.S
)


def _named_spans(text: str) -> list[tuple[str, str, int, int]]:
    """``(kind, name, start, end)`` of every <link>, <joint> and <robot> with a literal name
    (none computed by xacro: ``${...}``, ``$(...)``), as offsets into ``text``."""
    out = []
    for m in _NAMED_ELEMENT.finditer(text):
        kind, name = m.group(1), m.group(3)
        if "${" in name or "$(" in name:
            continue
        if m.group(4):  # <link name="x"/>
            end = m.end()
        elif kind == "robot":
            end = len(text)
        else:  # links do not hold links, nor joints joints
            close = text.find(f"</{kind}>", m.end())
            end = len(text) if close < 0 else close
        out.append((kind, name, m.start(), end))
    return out


def _map_xacro_lines(result: CheckResult, expanded: str, source: str) -> CheckResult:
    """Moves each problem's line from the expanded document to the user's .xacro file.

    A problem is placed by the element it is in: the innermost <link>, <joint> or <robot> of
    the expanded document around its line, found by name in the .xacro (written there
    literally, once), and then the same occurrence of the problem line's own tag inside it (the
    third <origin> of the joint's expansion is the third of its source). A problem whose element
    xacro made (a macro, an included file) keeps no line and says which line of the expanded
    document it is on.
    """
    line_starts = [0]
    for m in re.finditer("\n", expanded):
        line_starts.append(m.end())
    expanded_spans = _named_spans(expanded)
    source_spans: dict[tuple[str, str], list[tuple[int, int]]] = {}
    for kind, name, start, end in _named_spans(source):
        source_spans.setdefault((kind, name), []).append((start, end))

    def line_of(text: str, offset: int) -> int:
        return text.count("\n", 0, offset) + 1

    def moved(problem: Problem) -> Problem:
        if problem.line is None or not 1 <= problem.line <= len(line_starts):
            return problem
        at = line_starts[problem.line - 1]
        stop = expanded.find("\n", at)
        line_text = expanded[at : stop if stop >= 0 else len(expanded)]
        own = [sp for sp in expanded_spans if at <= sp[2] < at + len(line_text)]
        inner = own or [sp for sp in expanded_spans if sp[2] <= at < sp[3]]
        inner.sort(key=lambda sp: (sp[0] == "robot", -sp[2]))
        if inner:
            kind, name, start, _ = inner[0]
            places = source_spans.get((kind, name), [])
            if len(places) == 1:
                src_start, src_end = places[0]
                if own:
                    return dataclasses.replace(problem, line=line_of(source, src_start))
                tag = re.search(r"<([\w:.-]+)", line_text)
                if tag is not None:
                    pattern = re.compile(rf"<{re.escape(tag.group(1))}\b")
                    k = len(pattern.findall(expanded, start, at))
                    found = list(pattern.finditer(source, src_start, src_end))
                    if k < len(found):
                        return dataclasses.replace(problem, line=line_of(source, found[k].start()))
                return dataclasses.replace(problem, line=line_of(source, src_start))
        return dataclasses.replace(
            problem,
            line=None,
            message=f"{problem.message} (line {problem.line} of the expanded xacro document)",
        )

    return dataclasses.replace(
        result,
        errors=tuple(moved(p) for p in result.errors),
        warnings=tuple(moved(p) for p in result.warnings),
    )


def _python_float(text: str) -> float | None:
    """``float(text)`` when it is not finite ("nan", "inf"), else None: not a URDF number."""
    try:
        value = float(text)
    except ValueError:
        return None
    return None if math.isfinite(value) else value


def _format_number(x: float) -> str:
    return f"{x:g}"


def _listed(names: Sequence[str]) -> str:
    shown = ", ".join(repr(n) for n in names[:_MAX_LISTED])
    rest = len(names) - _MAX_LISTED
    return f"{shown} and {rest} more" if rest > 0 else shown


@dataclass(frozen=True)
class _Joint:
    name: str
    label: str
    line: int
    kind: str | None
    parent: str | None
    child: str | None
    end_lines: dict[str, int]  # "parent"/"child" -> line of that element
    mimic: str | None
    mimic_line: int | None


class _Checker:
    """Collects the problems of one parsed URDF."""

    def __init__(self) -> None:
        self.errors: list[Problem] = []
        # errors that follow from others (tree shape: roots, two parents, cycles), listed
        # after every cause so that the first error is a cause
        self.consequences: list[Problem] = []
        self.warnings: list[Problem] = []
        self._suggestions_left = _MAX_SUGGESTIONS

    def error(
        self, element: str | None, message: str, line: int | None, *, consequence: bool = False
    ) -> None:
        text = f"{element}: {message}" if element else message
        (self.consequences if consequence else self.errors).append(Problem(text, line, element))

    def warn(
        self, element: str | None, message: str, line: int | None, *, prefix: bool = True
    ) -> None:
        text = f"{element}: {message}" if element and prefix else message
        self.warnings.append(Problem(text, line, element))

    def did_you_mean(self, name: str, valid: Sequence[str]) -> str:
        if self._suggestions_left <= 0:
            return ""
        self._suggestions_left -= 1
        close = difflib.get_close_matches(name, valid, n=3, cutoff=0.6)
        return f" (did you mean {' or '.join(repr(c) for c in close)}?)" if close else ""

    # Numbers ---------------------------------------------------------------------------

    def numbers(
        self, element: str, node: _Element, attr: str, count: int, *, required: bool = False
    ) -> tuple[float, ...] | None:
        """The ``count`` finite numbers of ``node.attrib[attr]``, or None (problem reported).

        A missing attribute is reported only when ``required``; otherwise None is returned.
        """
        raw = node.attrib.get(attr)
        if raw is None:
            if required:
                self.error(element, f"<{node.tag}> has no {attr} attribute", node.line)
            return None
        pieces = raw.split()
        if len(pieces) != count:
            expected = f"{count} numbers" if count > 1 else "a number"
            where = f'<{node.tag} {attr}="{raw}">'
            self.error(element, f"{where} has {len(pieces)} values, expected {expected}", node.line)
            return None
        values = []
        for piece in pieces:
            value = float(piece) if _NUMBER.fullmatch(piece) else _python_float(piece)
            if value is None or not math.isfinite(value):
                what = "a number" if value is None else "a finite number"
                where = f'<{node.tag} {attr}="{raw}">'
                self.error(element, f"{where}: {piece!r} is not {what}", node.line)
                return None
            values.append(value)
        return tuple(values)

    def number(
        self, element: str, node: _Element, attr: str, *, required: bool = False
    ) -> float | None:
        values = self.numbers(element, node, attr, 1, required=required)
        return values[0] if values else None

    def origin(self, element: str, parent: _Element) -> None:
        node = parent.find("origin")
        if node is not None:
            self.numbers(element, node, "xyz", 3)
            self.numbers(element, node, "rpy", 3)

    # Links -----------------------------------------------------------------------------

    def link(self, label: str, node: _Element, meshes: list[tuple[str, str, int]]) -> bool:
        """Checks one link; returns whether it has an ``<inertial>``."""
        inertial = node.find("inertial")
        if inertial is not None:
            self.inertial(label, inertial)
        for kind in ("visual", "collision"):
            for shape in node.findall(kind):
                self.origin(label, shape)
                geometry = shape.find("geometry")
                if geometry is None:
                    self.error(label, f"<{kind}> has no <geometry>", shape.line)
                else:
                    self.geometry(label, geometry, meshes)
        return inertial is not None

    def inertial(self, label: str, node: _Element) -> None:
        # urdfdom reports these as errors and Pinocchio then drops the whole <inertial>
        # (the link becomes massless) without failing: treat them as errors.
        self.origin(label, node)
        mass = node.find("mass")
        if mass is None:
            self.error(label, "<inertial> has no <mass>", node.line)
        else:
            value = self.number(label, mass, "value", required=True)
            if value is not None and value < 0:
                self.warn(label, f"mass is negative ({_format_number(value)})", mass.line)
            elif value == 0:
                self.warn(label, "mass is zero", mass.line)
        inertia = node.find("inertia")
        if inertia is None:
            self.error(label, "<inertial> has no <inertia>", node.line)
        else:
            for attr in _INERTIA:
                self.number(label, inertia, attr, required=True)

    def geometry(self, label: str, node: _Element, meshes: list[tuple[str, str, int]]) -> None:
        for shape in node.children:
            if shape.tag == "mesh":
                filename = shape.attrib.get("filename")
                if filename is None or not filename.strip():
                    self.error(label, "<mesh> has no filename", shape.line)
                else:
                    meshes.append((filename, label, shape.line))
                self.numbers(label, shape, "scale", 3)
            elif shape.tag == "box":
                self.numbers(label, shape, "size", 3, required=True)
            elif shape.tag == "cylinder":
                self.number(label, shape, "radius", required=True)
                self.number(label, shape, "length", required=True)
            elif shape.tag == "sphere":
                self.number(label, shape, "radius", required=True)

    # Joints ----------------------------------------------------------------------------

    def joint(self, label: str, name: str, node: _Element) -> _Joint:
        kind = node.attrib.get("type")
        if kind is None:
            self.error(label, f"has no type (valid: {', '.join(JOINT_TYPES)})", node.line)
        elif kind not in JOINT_TYPES:
            hint = self.did_you_mean(kind, JOINT_TYPES)
            self.error(
                label,
                f"unknown joint type {kind!r}{hint}; valid: {', '.join(JOINT_TYPES)}",
                node.line,
            )
        ends: dict[str, str | None] = {}
        end_lines: dict[str, int] = {}
        for end in ("parent", "child"):
            tag = node.find(end)
            ends[end] = None
            if tag is None:
                self.error(label, f"has no <{end}> link", node.line)
                continue
            end_lines[end] = tag.line
            if not tag.attrib.get("link", "").strip():
                self.error(label, f"<{end}> has no link attribute", tag.line)
            else:
                ends[end] = tag.attrib["link"]
        self.origin(label, node)
        self.axis(label, kind, node)
        self.limit(label, kind, node)
        # urdfdom refuses the whole model over these (the fuzz test found each one)
        dynamics = node.find("dynamics")
        if dynamics is not None:
            if "damping" not in dynamics.attrib and "friction" not in dynamics.attrib:
                self.error(label, "<dynamics> has neither damping nor friction", dynamics.line)
            self.number(label, dynamics, "damping")
            self.number(label, dynamics, "friction")
        safety = node.find("safety_controller")
        if safety is not None:
            self.number(label, safety, "k_velocity", required=True)
            for attr in ("k_position", "soft_lower_limit", "soft_upper_limit"):
                self.number(label, safety, attr)
        calibration = node.find("calibration")
        if calibration is not None:
            self.number(label, calibration, "rising")
            self.number(label, calibration, "falling")
        mimic_node = node.find("mimic")
        mimic = None
        if mimic_node is not None:
            mimic = mimic_node.attrib.get("joint", "").strip() or None
            if mimic is None:
                self.error(label, "<mimic> has no joint attribute", mimic_node.line)
            self.number(label, mimic_node, "multiplier")
            self.number(label, mimic_node, "offset")
        return _Joint(
            name=name,
            label=label,
            line=node.line,
            kind=kind,
            parent=ends["parent"],
            child=ends["child"],
            end_lines=end_lines,
            mimic=mimic,
            mimic_line=mimic_node.line if mimic_node is not None else None,
        )

    def axis(self, label: str, kind: str | None, node: _Element) -> None:
        axis = node.find("axis")
        if axis is None:
            return  # URDF default (1, 0, 0)
        xyz = self.numbers(label, axis, "xyz", 3)
        if xyz is None or kind not in _MOVING_1DOF:
            return
        norm = math.sqrt(sum(v * v for v in xyz))
        if norm < _AXIS_ZERO:
            self.error(
                label,
                f"axis is zero ({axis.attrib['xyz']}): Pinocchio would build a {kind} joint "
                "that cannot move",
                axis.line,
            )
        elif abs(norm - 1.0) > _AXIS_UNIT_TOL:
            self.warn(
                label,
                f"axis ({axis.attrib['xyz']}) has norm {norm:.6g}, not 1; it will be normalised",
                axis.line,
            )

    def limit(self, label: str, kind: str | None, node: _Element) -> None:
        limit = node.find("limit")
        if limit is None:
            if kind in _LIMITED:
                self.error(label, f"a {kind} joint needs a <limit> element", node.line)
            return
        lower = self.number(label, limit, "lower")
        upper = self.number(label, limit, "upper")
        # urdfdom requires effort and velocity on every <limit>, whatever the joint type.
        effort = self.number(label, limit, "effort", required=True)
        velocity = self.number(label, limit, "velocity", required=True)
        if kind in _LIMITED:
            missing = [a for a in ("lower", "upper") if a not in limit.attrib]
            if missing:
                self.warn(
                    label,
                    f"<limit> lacks {' and '.join(missing)}: limits default to 0",
                    limit.line,
                )
            # A missing bound is 0; an unparsable one (already an error) is not compared.
            lo = lower if lower is not None else (0.0 if "lower" in missing else None)
            hi = upper if upper is not None else (0.0 if "upper" in missing else None)
            if lo is not None and hi is not None and lo > hi:
                self.warn(
                    label,
                    f"lower limit {_format_number(lo)} > upper limit {_format_number(hi)}",
                    limit.line,
                )
        for attr, value in (("effort", effort), ("velocity", velocity)):
            if value is not None and value < 0:
                message = f"{attr} limit is negative ({_format_number(value)})"
                if kind in _MOVING_1DOF:
                    # Pinocchio 3/4 refuses the model ("min_effort greater than max_effort").
                    self.error(label, f"{message}: Pinocchio rejects it", limit.line)
                else:
                    self.warn(label, message, limit.line)


def _find_cycles(
    links: Sequence[str], children: dict[str, list[tuple[str, _Joint]]]
) -> list[tuple[list[str], _Joint]]:
    """Every cycle closed by a back edge of an iterative depth-first search.

    Returns:
        ``(path, joint)`` pairs: ``path`` is ``[a, b, ..., a]`` and ``joint`` the one that
        closes it.
    """
    white, grey, black = 0, 1, 2
    colour = dict.fromkeys(links, white)
    cycles = []
    for start in links:
        if colour[start] != white:
            continue
        colour[start] = grey
        path = [start]
        position = {start: 0}
        iterators = [iter(children.get(start, ()))]
        while iterators:
            step = next(iterators[-1], None)
            if step is None:
                iterators.pop()
                done = path.pop()
                del position[done]
                colour[done] = black
                continue
            child, joint = step
            if colour[child] == white:
                colour[child] = grey
                position[child] = len(path)
                path.append(child)
                iterators.append(iter(children.get(child, ())))
            elif colour[child] == grey:
                cycles.append(([*path[position[child] :], child], joint))
    return cycles


def _find_mimic_cycles(mimics: dict[str, str]) -> list[list[str]]:
    """Cycles of "joint mimics joint" (each joint mimics at most one), self-mimics excluded."""
    state: dict[str, int] = {}  # 1 on the current walk, 2 finished
    cycles = []
    for start in mimics:
        if start in state:
            continue
        walk = []
        on_walk: dict[str, int] = {}
        name: str | None = start
        while name is not None and name not in state:
            state[name] = 1
            on_walk[name] = len(walk)
            walk.append(name)
            target = mimics.get(name)
            name = target if target != name else None
        if name is not None and state.get(name) == 1 and name in on_walk:
            cycles.append([*walk[on_walk[name] :], name])
        for visited in walk:
            state[visited] = 2
    return cycles


def _check_tree(
    checker: _Checker,
    robot_label: str,
    robot: _Element,
    links: dict[str, _Element],
    joints: Sequence[_Joint],
) -> None:
    """Links exist, one parent each, no cycle, exactly one root.

    ``joints`` holds every <joint>, nameless and duplicated ones too, so that one broken joint
    does not also make its child look like a second root.
    """
    link_names = list(links)
    children: dict[str, list[tuple[str, _Joint]]] = {}
    parents: dict[str, list[_Joint]] = {}
    has_parent: set[str] = set()
    for joint in joints:
        label = joint.label
        if joint.child is not None:
            has_parent.add(joint.child)
        ok = True
        for end, link in (("parent", joint.parent), ("child", joint.child)):
            if link is not None and link not in links:
                hint = checker.did_you_mean(link, link_names)
                line = joint.end_lines.get(end, joint.line)
                checker.error(label, f"{end} link {link!r} does not exist{hint}", line)
                ok = False
        if ok and joint.parent is not None and joint.child is not None:
            children.setdefault(joint.parent, []).append((joint.child, joint))
            parents.setdefault(joint.child, []).append(joint)

    for child, via in parents.items():
        if len(via) > 1:
            listed = " and ".join(
                f"{j.parent!r} ({j.label}, line {j.line})" for j in via[:_MAX_LISTED]
            )
            checker.error(
                f"link {child!r}",
                f"has {len(via)} parents: {listed}; a URDF must be a tree",
                via[1].line,
                consequence=True,
            )

    for path, joint in _find_cycles(link_names, children):
        checker.error(
            joint.label,
            f"closes a kinematic cycle: {' -> '.join(path)}",
            joint.line,
            consequence=True,
        )

    if not links:
        checker.error(robot_label, "has no links", robot.line)
        return
    roots = [name for name in link_names if name not in has_parent]
    if len(roots) > 1:
        first_extra = links[roots[1]]
        checker.error(
            f"link {roots[1]!r}",
            f"{len(roots)} root links (links no joint points to): {_listed(roots)}; "
            "a URDF has exactly one, connect the others with joints",
            first_extra.line,
            consequence=True,
        )


def _check_mimics(checker: _Checker, joints: dict[str, _Joint]) -> None:
    mimics = {}
    for joint in joints.values():
        if joint.mimic is None:
            continue
        label = joint.label
        if joint.mimic == joint.name:
            checker.error(label, "mimics itself", joint.mimic_line)
        elif joint.mimic not in joints:
            hint = checker.did_you_mean(joint.mimic, list(joints))
            checker.error(
                label, f"mimics joint {joint.mimic!r}, which does not exist{hint}", joint.mimic_line
            )
        else:
            mimics[joint.name] = joint.mimic
    for cycle in _find_mimic_cycles(mimics):
        first = joints[cycle[0]]
        checker.error(
            f"joint {first.name!r}",
            f"mimic cycle: {' -> '.join(cycle)}",
            first.mimic_line,
        )


def _check_robot(
    checker: _Checker,
    parsed: _Parsed,
    resolver_path: Path | None,
    package_dirs: Sequence,
    check_meshes: bool,
) -> None:
    root, xacro = parsed.root, parsed.xacro
    for prefix, (line, what) in parsed.undeclared.items():
        if prefix == "xacro" and xacro is not None:
            continue  # the xacro warning below says it
        checker.warn(
            None,
            f"namespace prefix {prefix!r} is not declared (first used in {what}); its elements "
            "and attributes are ignored, as urdfdom ignores them",
            line,
        )
    if root.tag != "robot":
        checker.error(None, f"the root element is <{root.tag}>, not <robot>", root.line)
        return
    robot_name = root.attrib.get("name", "").strip()
    robot_label = f"robot {robot_name!r}" if robot_name else "robot"
    if not robot_name:
        checker.error("robot", "has no name", root.line)

    if xacro is not None:
        undeclared = " (its prefix is not declared)" if "xacro" in parsed.undeclared else ""
        checker.warn(
            None,
            f"<{xacro.tag}> is a xacro element{undeclared}: expand the file with xacro first; "
            "urdfdom ignores it",
            xacro.line,
        )

    links: dict[str, _Element] = {}
    joints: dict[str, _Joint] = {}  # the first joint of each name
    all_joints: list[_Joint] = []
    no_inertial: list[tuple[str, int]] = []
    meshes: list[tuple[str, str, int]] = []
    for node in root.children:
        if node.tag not in ("link", "joint"):
            continue
        name = node.attrib.get("name", "").strip()
        label = f"{node.tag} {name!r}" if name else f"unnamed {node.tag}"
        if not name:
            checker.error(None, f"a <{node.tag}> has no name", node.line)
        if node.tag == "link":
            if name in links:
                checker.error(
                    label, f"is defined twice (first on line {links[name].line})", node.line
                )
            has_inertial = checker.link(label, node, meshes)
            if name and name not in links:
                links[name] = node
                if not has_inertial:
                    no_inertial.append((name, node.line))
        else:
            if name in joints:
                checker.error(
                    label, f"is defined twice (first on line {joints[name].line})", node.line
                )
            joint = checker.joint(label, name, node)
            all_joints.append(joint)
            if name and name not in joints:
                joints[name] = joint

    _check_tree(checker, robot_label, root, links, all_joints)
    _check_mimics(checker, joints)

    if no_inertial:
        names = [n for n, _ in no_inertial]
        first, line = no_inertial[0]
        if len(names) == 1:
            message = f"link {first!r} has no <inertial> (zero mass in dynamics)"
        else:
            message = f"{len(names)} links have no <inertial> (zero mass in dynamics): "
            message += _listed(names)
        checker.warn(f"link {first!r}", message, line, prefix=False)

    if check_meshes and meshes:
        resolver = MeshResolver(resolver_path, package_dirs)
        seen: set[str] = set()
        for filename, label, line in meshes:
            if filename in seen:
                continue
            seen.add(filename)
            if resolver.resolve(filename) is None:
                tried = ", ".join(str(d) for d in resolver.search_dirs(filename)) or "nowhere"
                checker.warn(label, f"mesh {filename!r} not found; looked in: {tried}", line)


def _by_line(problems: list[Problem]) -> tuple[Problem, ...]:
    return tuple(sorted(problems, key=lambda p: (p.line is None, p.line or 0)))


def check_urdf(
    source: str | Path,
    *,
    text: str | bytes | None = None,
    package_dirs: Sequence[str | Path] = (),
    check_meshes: bool = True,
) -> CheckResult:
    """Checks a URDF file (or string) for everything that would break or mislead Pinocchio.

    Args:
        source: the URDF file; with ``text``, only the name shown in messages and the file
            whose folder relative mesh paths and ``package://`` look-ups start from
            (``"<string>"`` when there is none).
        text: the XML itself, e.g. an expanded xacro; read from ``source`` when None.
        package_dirs: extra folders for ``package://`` mesh names (see
            :class:`robojac.resources.MeshResolver`).
        check_meshes: whether to warn about mesh files that cannot be found.

    Raises:
        InvalidArgument: ``source`` is not a path or ``text`` not str/bytes.

    Returns:
        The errors (causes first) and warnings, in file order. Never raises for a bad file: an
        unreadable file is an error of the result; call :meth:`CheckResult.raise_for_errors`
        to raise.
    """
    return _check(source, text=text, package_dirs=package_dirs, check_meshes=check_meshes)[0]


def _check(
    source: str | Path,
    *,
    text: str | bytes | None = None,
    package_dirs: Sequence[str | Path] = (),
    check_meshes: bool = True,
) -> tuple[CheckResult, _Parsed | None]:
    """:func:`check_urdf`, and the parse it made (None when the XML is unreadable), from
    which :func:`robojac.load` builds the robot: one parse, so one verdict."""
    if not isinstance(source, str | os.PathLike):
        raise InvalidArgument(f"check_urdf() takes a file path, got {source!r}")
    if text is not None and not isinstance(text, str | bytes):
        raise InvalidArgument(f"text must be str or bytes, got {type(text).__name__}")
    file = str(source)
    checker = _Checker()
    resolver_path: Path | None = None if file == "<string>" else Path(source)
    encoding = None
    if text is None:
        try:
            data = Path(source).read_bytes()
        except OSError as err:
            checker.error(None, f"cannot read {file}: {err.strerror or err}", None)
            return CheckResult(file, tuple(checker.errors), ()), None
    elif isinstance(text, str):
        data, encoding = text.encode("utf-8"), "utf-8"  # overrides the XML declaration
    else:
        data = text

    try:
        parsed = _parse_xml(data, encoding)
    except _XMLError as err:
        checker.error(None, err.message, err.line)
        return CheckResult(file, tuple(checker.errors), ()), None

    _check_robot(checker, parsed, resolver_path, package_dirs, check_meshes)
    errors = _by_line(checker.errors) + _by_line(checker.consequences)
    return CheckResult(file, errors, _by_line(checker.warnings)), parsed
