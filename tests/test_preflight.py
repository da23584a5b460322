"""Tests for robojac.preflight (URDF checks) and robojac.resources (mesh filenames)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robojac.exceptions import RobojacError, URDFError
from robojac.preflight import JOINT_TYPES, CheckResult, Problem, check_urdf
from robojac.resources import MeshResolver, example_robot_data_dir, package_search_roots

BAD = Path(__file__).parent / "data" / "bad"

# file stem -> (severity, element, line, fragment of the message)
CASES = {
    "invalid_xml": (
        "error",
        None,
        7,
        "invalid XML: <child> is never closed: the end tag on line 8",
    ),
    "unclosed_link": (
        "error",
        None,
        10,
        "<link name='tip'> is never closed: the end tag on line 25 (column 3) does not match",
    ),
    "child_link_typo": (
        "error",
        "joint 'elbow'",
        13,
        "child link 'forearm' does not exist (did you mean 'fore'?)",
    ),
    "not_robot_root": ("error", None, 2, "root element is <model>"),
    "robot_no_name": ("error", "robot", 2, "has no name"),
    "no_links": ("error", "robot 'empty'", 2, "has no links"),
    "link_no_name": ("error", None, 4, "a <link> has no name"),
    "joint_no_name": ("error", None, 5, "a <joint> has no name"),
    "missing_parent_link": ("error", "joint 'j1'", 6, "parent link 'bsae' does not exist"),
    "missing_child_link": ("error", "joint 'j2'", 12, "child link 'link9' does not exist"),
    "missing_child_element": ("error", "joint 'j1'", 5, "has no <child>"),
    "duplicate_link": ("error", "link 'base'", 5, "defined twice (first on line 3)"),
    "duplicate_joint": ("error", "joint 'j1'", 11, "defined twice (first on line 6)"),
    "several_roots": ("error", "link 'camera'", 5, "3 root links"),
    "cycle": ("error", "joint 'ca'", 16, "a -> b -> c -> a"),
    "self_loop": ("error", "joint 'loop'", 10, "a -> a"),
    "two_parents": ("error", "link 'tool'", 22, "has 2 parents"),
    "unknown_joint_type": ("error", "joint 'j1'", 5, "unknown joint type 'revolut'"),
    "missing_joint_type": ("error", "joint 'j1'", 5, "has no type"),
    "missing_limit": ("error", "joint 'elbow'", 5, "needs a <limit>"),
    "limit_missing_lower": ("warning", "joint 'slider'", 8, "limits default to 0"),
    "limit_missing_effort": ("error", "joint 'elbow'", 8, "no effort"),
    "limit_not_numeric": ("error", "joint 'elbow'", 8, "'1.5rad' is not a number"),
    "lower_above_upper": ("warning", "joint 'elbow'", 8, "lower limit 1 > upper limit -1"),
    "negative_effort": ("error", "joint 'elbow'", 8, "effort limit is negative (-10)"),
    "negative_velocity_fixed": ("warning", "joint 'mount'", 8, "velocity limit is negative"),
    "origin_not_numeric": ("error", "joint 'elbow'", 8, "'abc' is not a number"),
    "origin_wrong_count": ("error", "joint 'elbow'", 8, "has 2 values, expected 3 numbers"),
    "origin_not_finite": ("error", "joint 'elbow'", 8, "'nan' is not a finite number"),
    "axis_not_numeric": ("error", "joint 'elbow'", 8, "'z' is not a number"),
    "zero_axis": ("error", "joint 'elbow'", 8, "axis is zero"),
    "non_unit_axis": ("warning", "joint 'elbow'", 8, "has norm 2, not 1; it will be normalised"),
    "mimic_missing_joint": ("error", "joint 'finger'", 9, "mimics joint 'thumb', which does not"),
    "mimic_self": ("error", "joint 'finger'", 9, "mimics itself"),
    "mimic_cycle": ("error", "joint 'ja'", 10, "mimic cycle: ja -> jb -> ja"),
    "mimic_not_numeric": ("error", "joint 'jb'", 15, "'two' is not a number"),
    "mass_not_numeric": ("error", "link 'tip'", 6, "'heavy' is not a number"),
    "mass_negative": ("warning", "link 'tip'", 6, "mass is negative (-2.5)"),
    "mass_zero": ("warning", "link 'tip'", 6, "mass is zero"),
    "inertial_no_mass": ("error", "link 'tip'", 5, "<inertial> has no <mass>"),
    "inertia_not_numeric": ("error", "link 'tip'", 7, "'1e-3.5' is not a number"),
    "inertia_missing_attribute": ("error", "link 'tip'", 7, "<inertia> has no izz"),
    "no_inertial": ("warning", "link 'tip'", 9, "has no <inertial>"),
    "missing_mesh": ("warning", "link 'tip'", 7, "'package://no_such_package/meshes/tip.stl'"),
    "missing_mesh_relative": ("warning", "link 'tip'", 7, "mesh 'meshes/tip.stl' not found"),
    "mesh_no_filename": ("error", "link 'tip'", 7, "<mesh> has no filename"),
    "box_size_wrong_count": ("error", "link 'tip'", 7, "has 2 values, expected 3 numbers"),
    "doctype_entity": ("error", None, 3, "<!ENTITY arm_length> declares an XML entity"),
    "safety_no_k_velocity": ("error", "joint 'elbow'", 9, "<safety_controller> has no k_velocity"),
    "dynamics_empty": ("error", "joint 'elbow'", 9, "<dynamics> has neither damping nor friction"),
    "xacro_unexpanded": ("warning", None, 3, "<xacro:property> is a xacro element"),
}


def test_every_bad_file_has_a_case():
    assert sorted(p.stem for p in BAD.glob("*.urdf")) == sorted(CASES)


@pytest.mark.parametrize("stem", sorted(CASES))
def test_bad_file_reports_culprit_and_line(stem):
    severity, element, line, fragment = CASES[stem]
    result = check_urdf(BAD / f"{stem}.urdf")
    problems = result.errors if severity == "error" else result.warnings
    matching = [p for p in problems if fragment in p.message]
    assert matching, f"no {severity} containing {fragment!r}: {result.to_dict()}"
    problem = matching[0]
    assert problem.line == line
    assert problem.element == element
    if element is not None:
        assert problem.message.startswith(element) or element in problem.message
    if severity == "error":
        assert not result.ok
    else:
        assert result.ok, result.errors


def test_the_first_error_is_the_cause_and_the_rest_are_listed_by_check():
    """A misspelt child link makes its link a second root: the missing link (the cause) comes
    first even though the root's line is earlier, and `(+N more)` says where to see the rest."""
    path = BAD / "child_link_typo.urdf"
    result = check_urdf(path)
    assert [p.element for p in result.errors] == ["joint 'elbow'", "link 'fore'"]
    assert result.errors[1].line < result.errors[0].line  # file order alone would invert them
    with pytest.raises(URDFError) as info:
        result.raise_for_errors()
    assert str(info.value) == (
        f"{path}:13: joint 'elbow': child link 'forearm' does not exist (did you mean 'fore'?) "
        f"(+1 more: `robojac check {path}` lists them)"
    )


def test_truncated_file_names_the_element_left_open():
    text = (BAD.parent / "continuous_2r.urdf").read_text(encoding="utf-8")
    cut = text.index("<joint")
    cut = text.index("<limit", cut)  # inside the first joint
    result = check_urdf("<string>", text=text[:cut])
    (error,) = result.errors
    opened = text[:cut].count("\n") + 1  # the line of the cut
    joint_line = text[: text.index("<joint")].count("\n") + 1
    assert error.line == joint_line and error.line < opened
    assert "is never closed: the file ends on line" in error.message
    assert error.message.startswith("invalid XML: <joint name=")


@pytest.mark.parametrize("stem", ["doctype_entity", "safety_no_k_velocity", "dynamics_empty"])
def test_what_pinocchio_refuses_or_misreads_is_an_error_with_its_line(stem):
    """Found by tests/test_fuzz.py: Pinocchio refuses these files (or, for an entity used where
    urdfdom tolerates text, reads something else than preflight did), so preflight must."""
    import pinocchio as pin

    from robojac.model import _capture_stderr

    text = (BAD / f"{stem}.urdf").read_text(encoding="utf-8")
    with _capture_stderr(), pytest.raises((RuntimeError, ValueError)):
        pin.buildModelFromXML(text)
    assert not check_urdf(BAD / f"{stem}.urdf").ok


def test_cycle_names_every_link_and_the_closing_joint():
    (problem,) = check_urdf(BAD / "cycle.urdf").errors
    assert problem.message == "joint 'ca': closes a kinematic cycle: a -> b -> c -> a"


def test_two_parents_names_both_parents_and_joints():
    (problem,) = check_urdf(BAD / "two_parents.urdf").errors
    for part in ("'left'", "'right'", "joint 'left_tool', line 17", "joint 'right_tool', line 22"):
        assert part in problem.message


def test_several_roots_lists_all_in_one_problem():
    (problem,) = check_urdf(BAD / "several_roots.urdf").errors
    assert "'base', 'camera', 'lidar'" in problem.message


def test_missing_link_suggests_close_names():
    result = check_urdf(BAD / "missing_parent_link.urdf")
    assert "did you mean 'base'?" in result.errors[0].message
    # the joint whose parent is missing still gives its child a parent: no "2 roots" cascade
    assert len(result.errors) == 1


def test_missing_mesh_names_folders_tried():
    (problem,) = [w for w in check_urdf(BAD / "missing_mesh.urdf").warnings if "mesh" in w.message]
    assert str(BAD / "no_such_package") in problem.message
    assert str(BAD.parent / "no_such_package") in problem.message


def test_check_meshes_false_skips_mesh_lookup():
    result = check_urdf(BAD / "missing_mesh.urdf", check_meshes=False)
    assert not [w for w in result.warnings if "mesh" in w.message]


def _ring(n: int) -> str:
    links = "".join(f'<link name="l{i}"/>' for i in range(n))
    joints = "".join(
        f'<joint name="j{i}" type="fixed"><parent link="l{i}"/><child link="l{(i + 1) % n}"/>'
        "</joint>"
        for i in range(n)
    )
    return f'<robot name="ring">{links}{joints}</robot>'


@pytest.mark.parametrize("source", ["cycle.urdf", "two_parents.urdf", "ring5000"])
def test_cyclic_and_two_parent_files_rejected_quickly(source):
    """Hang guard: graph checks are iterative and linear. The limit catches a hang or a
    quadratic walk (25 million steps for the ring), not a slow machine: alone the ring takes
    0.1-0.3 s, and 1.25-2.6 s while the full suite shared 2 cores at a load average of 6-8."""
    start = time.perf_counter()
    if source == "ring5000":
        result = check_urdf("<string>", text=_ring(5000))
    else:
        result = check_urdf(BAD / source)
    elapsed = time.perf_counter() - start
    assert not result.ok
    assert elapsed < 10.0


def _chain(n: int, close: bool = False) -> str:
    links = "\n".join(f'<link name="l{i}"/>' for i in range(n))
    joints = "\n".join(
        f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        for i in range(n - 1)
    )
    extra = '<joint name="back" type="fixed"><parent link="l{}"/><child link="l1"/></joint>'
    return (
        f'<robot name="chain">\n{links}\n{joints}\n{extra.format(n - 1) if close else ""}</robot>'
    )


def test_deep_chain_is_ok_without_recursion():
    result = check_urdf("<string>", text=_chain(5000))
    assert result.ok
    assert [w.element for w in result.warnings] == ["link 'l0'"]  # the no-inertial summary
    assert "5000 links have no <inertial>" in result.warnings[0].message
    assert "and 4990 more" in result.warnings[0].message


def test_deep_chain_with_back_edge_reports_long_cycle():
    result = check_urdf("<string>", text=_chain(5000, close=True))
    cycle = [e for e in result.errors if "cycle" in e.message]
    assert len(cycle) == 1
    assert cycle[0].element == "joint 'back'"
    path = " -> ".join(f"l{i}" for i in [*range(1, 5000), 1])
    assert cycle[0].message == f"joint 'back': closes a kinematic cycle: {path}"
    # l1 also has two parents (j0 and back)
    assert any(e.element == "link 'l1'" and "2 parents" in e.message for e in result.errors)


@settings(max_examples=150, deadline=None)
@given(
    st.integers(1, 7).flatmap(
        lambda n: st.tuples(
            st.just(n),
            st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=9),
        )
    )
)
def test_ok_exactly_when_the_joints_form_a_tree(graph):
    n, edges = graph
    links = "".join(f'<link name="l{i}"/>' for i in range(n))
    joints = "".join(
        f'<joint name="j{k}" type="fixed"><parent link="l{a}"/><child link="l{b}"/></joint>'
        for k, (a, b) in enumerate(edges)
    )
    result = check_urdf("<string>", text=f'<robot name="g">{links}{joints}</robot>')
    # a tree: every link but one has exactly one parent, and following parents never loops
    parent_count = [sum(1 for _, b in edges if b == i) for i in range(n)]
    parent = {b: a for a, b in edges}
    roots = [i for i in range(n) if parent_count[i] == 0]
    is_tree = len(roots) == 1 and all(c <= 1 for c in parent_count)
    if is_tree:
        for i in range(n):
            seen, node = set(), i
            while node in parent and node not in seen:
                seen.add(node)
                node = parent[node]
            is_tree = is_tree and node == roots[0]
    assert result.ok == is_tree, result.to_dict()


@settings(max_examples=100, deadline=None)
@given(st.data())
def test_any_shuffled_tree_is_ok(data):
    n = data.draw(st.integers(1, 30))
    names = data.draw(st.permutations([f"link{i}" for i in range(n)]))
    edges = [(names[data.draw(st.integers(0, i - 1))], names[i]) for i in range(1, n)]
    edges = data.draw(st.permutations(edges))
    links = "".join(f'<link name="{name}"/>' for name in data.draw(st.permutations(names)))
    joints = "".join(
        f'<joint name="j{k}" type="continuous"><parent link="{a}"/><child link="{b}"/></joint>'
        for k, (a, b) in enumerate(edges)
    )
    result = check_urdf("<string>", text=f'<robot name="t">{links}{joints}</robot>')
    assert result.ok, result.errors


def test_string_source_and_to_dict():
    text = (BAD / "missing_child_link.urdf").read_text()
    result = check_urdf("<string>", text=text)
    assert result.file == "<string>"
    data = result.to_dict()
    assert json.loads(json.dumps(data)) == data
    assert data["ok"] is False
    assert data["errors"][0] == {
        "message": "joint 'j2': child link 'link9' does not exist "
        "(did you mean 'link2' or 'link1'?)",
        "line": 12,
        "element": "joint 'j2'",
    }
    assert set(data) == {"file", "ok", "errors", "warnings"}


def test_text_with_a_path_source_resolves_relative_meshes_from_its_folder(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "tip.stl").write_text("solid x\nendsolid x\n")
    text = (BAD / "missing_mesh_relative.urdf").read_text()
    here = check_urdf(tmp_path / "robot.urdf.xacro", text=text)
    assert not [w for w in here.warnings if "mesh" in w.message]
    assert here.file == str(tmp_path / "robot.urdf.xacro")


def test_text_declared_latin1_given_as_str():
    text = '<?xml version="1.0" encoding="ISO-8859-1"?>\n<robot name="r\u00e9"><link name="b"/>'
    text += "</robot>"
    assert check_urdf("<string>", text=text).ok


def test_unreadable_file_is_an_error_not_an_exception(tmp_path):
    result = check_urdf(tmp_path / "nope.urdf")
    assert not result.ok
    assert result.errors[0].line is None
    assert "cannot read" in result.errors[0].message


def test_raise_for_errors_names_file_line_and_count():
    result = check_urdf(BAD / "missing_parent_link.urdf")
    with pytest.raises(URDFError) as info:
        result.raise_for_errors()
    assert str(info.value) == (
        f"{BAD / 'missing_parent_link.urdf'}:6: joint 'j1': parent link 'bsae' does not exist "
        "(did you mean 'base'?)"
    )
    assert info.value.problems == result.errors
    assert info.value.file == str(BAD / "missing_parent_link.urdf")
    assert isinstance(info.value, RobojacError)

    several = CheckResult("f.urdf", (Problem("a", 3, None), Problem("b", None, None)), ())
    with pytest.raises(
        URDFError, match=r"^f\.urdf:3: a \(\+1 more: `robojac check f\.urdf` lists them\)$"
    ):
        several.raise_for_errors()
    CheckResult("f.urdf", (), (Problem("w", 1, None),)).raise_for_errors()  # warnings only


def test_problem_to_dict():
    assert Problem("m", None, "link 'x'").to_dict() == {
        "message": "m",
        "line": None,
        "element": "link 'x'",
    }


def test_all_joint_types_accepted():
    joints = "".join(
        f'<link name="c{k}"/><joint name="j{k}" type="{t}"><parent link="b"/>'
        f'<child link="c{k}"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>'
        for k, t in enumerate(JOINT_TYPES)
    )
    assert check_urdf("<string>", text=f'<robot name="r"><link name="b"/>{joints}</robot>').ok


# Good files from example-robot-data -------------------------------------------------------

ERD = example_robot_data_dir()
GOOD = [
    "ur_description/urdf/ur5_robot.urdf",
    "panda_description/urdf/panda.urdf",
    "talos_data/robots/talos_left_arm.urdf",
]


def test_example_robot_data_found_without_importing_it():
    code = (
        "import sys, robojac.resources as r; d = r.example_robot_data_dir(); "
        "print(d, 'pinocchio' in sys.modules, 'example_robot_data' in sys.modules)"
    )
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[1])}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    ).stdout.split()
    # `import robojac` brings Pinocchio (the core analyses are imported eagerly), but finding the
    # share folder must not import example_robot_data (slow, and it drags in its loaders)
    assert out[2] == "False"
    if ERD is not None:
        assert out[0] == str(ERD)


@pytest.mark.skipif(ERD is None, reason="example-robot-data not installed")
@pytest.mark.parametrize("relative", GOOD)
def test_example_robot_data_urdf_is_ok_and_meshes_resolve(relative):
    path = ERD / relative
    result = check_urdf(path)
    assert result.ok, result.errors
    assert not [w for w in result.warnings if "mesh" in w.message], result.warnings
    text = path.read_text()
    assert "package://" in text
    # every mesh resolves through the package search, and Pinocchio's roots find it too
    resolver = MeshResolver(path)
    roots = package_search_roots(path, ())
    filenames = {
        part.split('"', 1)[0]
        for part in text.split('filename="')[1:]
        if part.startswith("package://")
    }
    assert filenames
    for filename in filenames:
        found = resolver.resolve(filename)
        assert found is not None and found.is_file(), filename
        rest = filename[len("package://") :].lstrip("/")
        assert any((root / rest).is_file() for root in roots), filename


# MeshResolver ------------------------------------------------------------------------------


def _touch(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("solid\nendsolid\n")
    return path


@pytest.fixture
def tree(tmp_path, monkeypatch):
    """A workspace: ws/src/my_robot/{urdf,meshes}, ws/src/other_pkg, pkgs/tool_pkg, ros/a, ros/b."""
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    urdf = _touch(tmp_path / "ws" / "src" / "my_robot" / "urdf" / "robot.urdf")
    _touch(tmp_path / "ws" / "src" / "my_robot" / "meshes" / "base.stl")
    _touch(tmp_path / "ws" / "src" / "my_robot" / "urdf" / "local" / "rel.stl")
    _touch(tmp_path / "ws" / "src" / "other_pkg" / "meshes" / "other.stl")
    _touch(tmp_path / "pkgs" / "tool_pkg" / "meshes" / "tool.stl")
    _touch(tmp_path / "ros" / "b" / "ros_pkg" / "meshes" / "ros.stl")
    (tmp_path / "ros" / "a").mkdir()
    return tmp_path, urdf


def test_resolver_package_dirs_as_package_or_parent(tree):
    root, urdf = tree
    mesh = root / "pkgs" / "tool_pkg" / "meshes" / "tool.stl"
    for dirs in ([root / "pkgs" / "tool_pkg"], [root / "pkgs"], [str(root / "pkgs")]):
        assert MeshResolver(urdf, dirs).resolve("package://tool_pkg/meshes/tool.stl") == mesh
    assert MeshResolver(urdf).resolve("package://tool_pkg/meshes/tool.stl") is None


def test_resolver_ancestors(tree):
    root, urdf = tree
    resolver = MeshResolver(urdf)
    src = root / "ws" / "src"
    # an ancestor named like the package is the package
    assert resolver.resolve("package://my_robot/meshes/base.stl") == (
        src / "my_robot" / "meshes" / "base.stl"
    )
    # an ancestor holding the package
    assert resolver.resolve("package://other_pkg/meshes/other.stl") == (
        src / "other_pkg" / "meshes" / "other.stl"
    )
    # "package:///pkg/..." (empty host) and model:// are read the same way
    assert resolver.resolve("package:///other_pkg/meshes/other.stl") is not None
    assert resolver.resolve("model://other_pkg/meshes/other.stl") is not None


def test_resolver_ros_package_path(tree, monkeypatch):
    root, urdf = tree
    filename = "package://ros_pkg/meshes/ros.stl"
    assert MeshResolver(urdf).resolve(filename) is None
    monkeypatch.setenv(
        "ROS_PACKAGE_PATH", os.pathsep.join([str(root / "ros" / "a"), str(root / "ros" / "b")])
    )
    resolver = MeshResolver(urdf)
    assert resolver.resolve(filename) == root / "ros" / "b" / "ros_pkg" / "meshes" / "ros.stl"
    assert root / "ros" / "a" in package_search_roots(urdf, ())


def test_resolver_paths_and_file_urls(tree):
    root, urdf = tree
    resolver = MeshResolver(urdf)
    mesh = root / "ws" / "src" / "my_robot" / "urdf" / "local" / "rel.stl"
    assert resolver.resolve("local/rel.stl") == mesh
    assert resolver.resolve(str(mesh)) == mesh
    assert resolver.resolve(f"file://{mesh}") == mesh
    assert resolver.resolve(f"file://{mesh}".replace("rel.stl", "r%65l.stl")) == mesh
    assert resolver.resolve("local/missing.stl") is None
    assert resolver.search_dirs("local/missing.stl") == [mesh.parent]
    assert resolver.resolve("https://example.com/x.stl") is None
    assert resolver.resolve("") is None


def test_resolver_search_dirs_and_order(tree):
    root, urdf = tree
    _touch(root / "pkgs" / "my_robot" / "meshes" / "base.stl")  # shadows the workspace copy
    resolver = MeshResolver(urdf, [root / "pkgs"])
    assert resolver.resolve("package://my_robot/meshes/base.stl") == (
        root / "pkgs" / "my_robot" / "meshes" / "base.stl"
    )
    tried = resolver.search_dirs("package://nothing/x.stl")
    assert tried[0] == root / "pkgs" / "nothing"
    assert root / "ws" / "src" / "my_robot" / "urdf" / "nothing" in tried
    assert root / "nothing" in tried


def test_package_search_roots_order_and_pinocchio_layout(tree):
    root, urdf = tree
    roots = package_search_roots(urdf, [root / "pkgs" / "tool_pkg"])
    # the user's package folder, then its parent (Pinocchio only tries <dir>/pkg/sub)
    assert roots[:2] == [root / "pkgs" / "tool_pkg", root / "pkgs"]
    assert roots[2] == urdf.parent
    assert roots.index(root / "ws" / "src") < roots.index(root)
    assert len(roots) == len(set(roots))
    assert any((r / "tool_pkg/meshes/tool.stl").is_file() for r in roots)
    assert any((r / "my_robot/meshes/base.stl").is_file() for r in roots)
    # no URDF (a string): no ancestors
    assert not any(root in r.parents or r == root for r in package_search_roots(None, ()))


@pytest.mark.parametrize("source, text", [(None, None), (12, None), ("x.urdf", 12)])
def test_check_urdf_refuses_arguments_of_the_wrong_kind(source, text):
    from robojac.exceptions import InvalidArgument

    with pytest.raises(InvalidArgument):
        check_urdf(source, text=text)
