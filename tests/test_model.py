"""Loading robots, user joint positions <-> Pinocchio q, frames and the tool frame."""

from __future__ import annotations

import math
import time

import numpy as np
import pinocchio as pin
import pytest
from conftest import BOOK_ROBOTS, CONTINUOUS, DATA, ERD_ARMS, MIMIC, ROBOTS, cached_robot
from hypothesis import given, settings
from hypothesis import strategies as st

import robojac
from robojac.exceptions import (
    FrameNotFound,
    InvalidConfiguration,
    RobojacError,
    RobotNotFound,
    URDFError,
)
from robojac.model import available_robots

# -- loading ----------------------------------------------------------------------------------


@pytest.mark.parametrize("name", BOOK_ROBOTS + ERD_ARMS)
def test_robot_loads_with_pinocchio_sizes(name):
    robot = cached_robot(name)
    # independent reference: Pinocchio's own parser on the same file
    path = next(r.path for r in available_robots() if r.name == name)
    reference = pin.buildModelFromUrdf(str(path))
    assert (robot.nq, robot.nv) == (reference.nq, reference.nv)
    assert robot.model.njoints == reference.njoints
    robot.frame_id()  # the tool frame exists
    if name in BOOK_ROBOTS:
        assert robot.tool_frame == "tool"


def test_bundled_robots_are_listed():
    names = {r.name for r in available_robots()}
    assert set(BOOK_ROBOTS) <= names
    assert set(ERD_ARMS) <= names


def test_default_tool_frames_of_real_arms():
    # end of the longest chain, gripper/finger joints excluded, tool-like names preferred
    assert cached_robot("ur5").tool_frame == "tool0"
    assert cached_robot("panda").tool_frame == "panda_hand_tcp"
    assert robojac.load("ur5", tool="wrist_3_link").tool_frame == "wrist_3_link"


def test_load_from_string_and_path_agree():
    path = ROBOTS / "planar_3r.urdf"
    a = robojac.load(path)
    b = robojac.load(path.read_text())
    assert a.source == str(path) and b.source == "<string>"
    q = [0.3, -0.2, 0.5]
    np.testing.assert_allclose(a.frame_position(q), b.frame_position(q), atol=1e-15)


def test_puma560_zero_pose_matches_dh_table():
    # Corke's standard DH table: all-zero angles are the DH zero pose
    robot = cached_robot("puma560")
    np.testing.assert_allclose(
        robot.frame_position(np.zeros(6)), [0.4521, -0.15005, 0.6718 + 0.4318], atol=1e-12
    )


def test_floating_base_adds_six_dof():
    robot = robojac.load("ur5", floating_base=True)
    assert robot.dof == 12 and robot.nq == 13 and robot.nv == 12
    assert robot.joints[0].name == "root_joint" and robot.joints[0].type == "floating"
    assert robot.dof_names[:6] == [f"root_joint.{c}" for c in ("x", "y", "z", "rx", "ry", "rz")]


def test_xacro_with_arguments(tmp_path):
    xacro = tmp_path / "arm.urdf.xacro"
    xacro.write_text(
        """<?xml version="1.0"?>
<robot name="arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="length" default="1.0"/>
  <xacro:property name="l" value="$(arg length)"/>
  <link name="base"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1"
    iyz="0" izz="1"/></inertial></link>
  <link name="tool"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1"
    iyz="0" izz="1"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="tool"/>
    <origin xyz="${l} 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"""
    )
    assert robojac.load(xacro).frame_position([0])[0] == pytest.approx(1.0)
    robot = robojac.load(xacro, xacro_args={"length": "2.5"})
    assert robot.frame_position([0])[0] == pytest.approx(2.5)
    assert not any("xacro argument" in w for w in robot.warnings)
    # an argument the file does not declare: xacro ignores it, robojac says so
    robot = robojac.load(xacro, xacro_args={"lenght": "2.5", "length": "3"})
    assert robot.frame_position([0])[0] == pytest.approx(3.0)
    (note,) = [w for w in robot.warnings if "xacro argument" in w]
    assert note == (
        f"{xacro}: xacro argument 'lenght' is ignored: arm.urdf.xacro neither declares it "
        "(<xacro:arg>) nor reads it ($(arg ...))"
    )
    # an argument read with $(arg) but not declared counts as known
    used = tmp_path / "used.xacro"
    used.write_text(xacro.read_text().replace('<xacro:arg name="length" default="1.0"/>', ""))
    robot = robojac.load(used, xacro_args={"length": "2"})
    assert robot.frame_position([0])[0] == pytest.approx(2.0)
    assert not any("xacro argument" in w for w in robot.warnings)
    # on a plain URDF every xacro argument is ignored
    plain = robojac.load(ROBOTS / "planar_3r.urdf", xacro_args={"length": "2"})
    assert any("xacro argument 'length' is ignored" in w for w in plain.warnings)


def test_bad_xacro_names_the_file(tmp_path):
    bad = tmp_path / "bad.xacro"
    bad.write_text(
        '<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="r">'
        "<xacro:undefined_macro/></robot>"
    )
    with pytest.raises(URDFError, match="bad.xacro"):
        robojac.load(bad)


def test_unknown_sources():
    with pytest.raises(RobotNotFound, match="Did you mean: ur5"):
        robojac.load("ur55")
    with pytest.raises(RobotNotFound, match="no such file"):
        robojac.load("missing/robot.urdf")
    with pytest.raises(RobotNotFound, match="folder"):
        robojac.load(DATA)


def test_errors_share_one_root():
    for exc in (URDFError, RobotNotFound, FrameNotFound, InvalidConfiguration):
        assert issubclass(exc, RobojacError)


def test_cyclic_urdf_is_rejected_fast():
    start = time.perf_counter()
    with pytest.raises(URDFError, match="cycle"):
        robojac.load(DATA / "bad" / "cycle.urdf")
    # hang guard (not speed): urdfdom loops forever on some
    assert time.perf_counter() - start < 30.0


def test_bad_file_error_names_file_line_and_element():
    with pytest.raises(URDFError) as info:
        robojac.load(DATA / "bad" / "missing_child_link.urdf")
    text = str(info.value)
    assert "missing_child_link.urdf:" in text and "joint" in text and info.value.problems


def test_missing_mesh_loads_with_warning(tmp_path):
    urdf = (ROBOTS / "planar_3r.urdf").read_text()
    urdf = urdf.replace(
        "<visual>",
        '<visual><geometry><mesh filename="package://nowhere/m.stl"/></geometry></visual><visual>',
        1,
    )
    path = tmp_path / "planar_mesh.urdf"
    path.write_text(urdf)
    robot = robojac.load(path)
    assert robot.dof == 3
    assert any("nowhere/m.stl" in w for w in robot.warnings)


def test_example_robot_data_meshes_resolve():
    robot = cached_robot("ur5")
    resolver = robot.mesh_resolver()
    assert resolver.resolve("package://ur_description/meshes/ur5/visual/base.dae") is not None
    assert not [w for w in robot.warnings if "mesh" in w]


# -- joint positions --------------------------------------------------------------------------

angles = st.floats(-math.pi + 1e-6, math.pi - 1e-6)


@settings(max_examples=60, deadline=None)
@given(st.lists(angles, min_size=4, max_size=4))
def test_continuous_round_trip(theta):
    robot = cached_robot(CONTINUOUS)
    theta = np.array(theta)
    theta[3] = theta[3] / 20 + 0.1  # the prismatic joint, within [0, 0.2] m
    q = robot.to_pinocchio(theta)
    assert q.size == robot.nq == robot.dof + 2  # two continuous joints take (cos, sin)
    c1 = robot.joint("c1")
    assert q[c1.idx_q : c1.idx_q + 2] == pytest.approx([math.cos(theta[0]), math.sin(theta[0])])
    np.testing.assert_allclose(robot.from_pinocchio(q), theta, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3))
def test_mimic_followers_follow_their_leader(theta):
    robot = cached_robot(MIMIC)
    assert robot.dof == 3 and robot.nv == 5
    q = robot.to_pinocchio(theta)
    j1, j3 = robot.joint("j1"), robot.joint("j3")
    assert j3.mimic.leader == "j1" and j3.dof_index is None
    assert q[j3.idx_q] == pytest.approx(0.5 * q[j1.idx_q] + 0.1)
    left, right = robot.joint("finger_left"), robot.joint("finger_right")
    assert q[right.idx_q] == pytest.approx(-q[left.idx_q])
    np.testing.assert_allclose(robot.from_pinocchio(q), theta, atol=1e-15)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-2, 2), min_size=3, max_size=3),
    st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(
        lambda r: 1e-6 < np.linalg.norm(r) < 1
    ),
    st.lists(angles, min_size=6, max_size=6),
)
def test_floating_base_round_trip(xyz, rotvec, arm):
    robot = cached_robot("ur5", True)
    theta = np.concatenate([xyz, np.array(rotvec) * 3.0, arm])
    q = robot.to_pinocchio(theta)
    assert np.linalg.norm(q[3:7]) == pytest.approx(1.0)
    # the base pose is (exp3(r), t), checked against Pinocchio's own placement of the base
    robot.update(theta, jacobians=False)
    base = robot.data.oMi[1]
    np.testing.assert_allclose(base.translation, xyz, atol=1e-12)
    np.testing.assert_allclose(base.rotation, pin.exp3(np.array(rotvec) * 3.0), atol=1e-12)
    np.testing.assert_allclose(robot.from_pinocchio(q), theta, atol=1e-9)


def test_dict_positions_by_name():
    robot = cached_robot("planar_3r")
    np.testing.assert_allclose(robot.as_array({"j2": 0.5}), [0, 0.5, 0])
    with pytest.raises(InvalidConfiguration, match="no joint 'j4'"):
        robot.as_array({"j4": 1.0})
    with pytest.raises(InvalidConfiguration, match="mimic joint following 'j1'"):
        cached_robot(MIMIC).as_array({"j3": 1.0})


@pytest.mark.parametrize(
    ("q", "message"),
    [
        ([0, 0], "has 3 degrees of freedom .* got 2"),
        ([0, math.nan, 0], "'j2' .* is nan"),
        ([0, 0, math.inf], "'j3' .* is inf"),
        ("abc", "must be numbers"),
    ],
)
def test_bad_positions_raise(q, message):
    with pytest.raises(InvalidConfiguration, match=message):
        cached_robot("planar_3r").as_array(q)


def test_user_jacobian_includes_mimic_followers():
    # independent of pin.integrate and of the velocity map: finite differences of the tool
    # position in user coordinates, where moving j1 also moves its follower j3
    robot = cached_robot(MIMIC)
    q = np.array([0.3, -0.4, 0.02])
    J = robojac.jacobian(robot, q)
    eps = 1e-6
    for k in range(robot.dof):
        dq = np.zeros(robot.dof)
        dq[k] = eps
        fd = (robot.frame_position(q + dq) - robot.frame_position(q - dq)) / (2 * eps)
        np.testing.assert_allclose(J[:3, k], fd, atol=1e-8)


def test_random_configurations_respect_limits():
    robot = cached_robot("panda")
    qs = robot.random_configurations(200, rng=1)
    assert qs.shape == (200, robot.dof)
    assert np.all(qs >= robot.lower) and np.all(qs <= robot.upper)
    np.testing.assert_array_equal(qs, robot.random_configurations(200, rng=1))  # seeded
    # robot.lower / upper are Pinocchio's own limits (no mimic follower narrows panda's arm)
    leaders = {j.mimic.leader for j in robot.joints if j.mimic is not None}
    for j in robot.joints:
        if j.mimic is None and j.name not in leaders:
            iq = robot.model.joints[j.pin_id].idx_q
            assert robot.lower[j.dof_index] == robot.model.lowerPositionLimit[iq]
            assert robot.upper[j.dof_index] == robot.model.upperPositionLimit[iq]


# -- frames -----------------------------------------------------------------------------------


def test_unknown_frame_lists_close_matches():
    robot = cached_robot("ur5")
    with pytest.raises(FrameNotFound, match="Did you mean: tool0"):
        robot.frame_id("tool1")
    assert robot.frame_id("tool0") < robot.model.nframes


def test_stale_data_is_never_read():
    robot = robojac.load("planar_3r")
    a = robot.frame_position([0, 0, 0])
    b = robot.frame_position([math.pi / 2, 0, 0])
    np.testing.assert_allclose(a, [4, 0, 0], atol=1e-12)
    np.testing.assert_allclose(b, [0, 4, 0], atol=1e-12)
    J = robojac.jacobian(robot, [0, math.pi / 2, 0])  # after an FK-only update
    np.testing.assert_allclose(J[:2], [[-2, -2, -1], [2, 0, 0]], atol=1e-12)


def test_robot_without_moving_joints_gives_clear_errors(tmp_path):
    # Pinocchio's Jacobian routines crash the process when nv == 0; robojac must refuse first
    urdf = """<robot name="statue">
      <link name="base"/><link name="tip"/>
      <joint name="weld" type="fixed"><parent link="base"/><child link="tip"/>
        <origin xyz="0 0 1"/></joint></robot>"""
    robot = robojac.load(urdf)
    assert robot.dof == 0
    np.testing.assert_allclose(robot.frame_position([], "tip"), [0, 0, 1])
    for analysis in (robojac.jacobian, robojac.singularity):
        with pytest.raises(RobojacError, match="no moving joints"):
            analysis(robot, [])
    with pytest.raises(RobojacError, match="no degree of freedom"):
        robojac.sweep(robot, samples=3)
    snap = robojac.snapshot(robot, samples=1)  # poses only
    assert snap is not None


@pytest.mark.parametrize(
    ("name", "tool"),
    [("tiago", "arm_tool_link"), ("pr2", "r_gripper_tool_frame"), ("baxter", "right_gripper")],
)
def test_default_tool_of_branched_robots_is_on_the_longest_arm(name, tool):
    # the longest chain, not the branching link (whose Jacobian would be identically zero)
    robot = robojac.load(name)
    assert robot.tool_frame == tool
    assert np.abs(robojac.jacobian(robot, robot.random_configuration(0))).max() > 0.1


def test_mimic_follower_limits_bound_the_leader():
    # j3 = 0.5 * j1 + 0.1 limited to [-0.2, 0.2] allows only j1 in [-0.6, 0.2]
    text = (DATA / "mimic_gripper.urdf").read_text()
    start = text.index('<joint name="j3"')
    end = text.index("</joint>", start)
    block = text[start:end]
    import re

    tight = re.sub(r'lower="[^"]*"', 'lower="-0.2"', block)
    tight = re.sub(r'upper="[^"]*"', 'upper="0.2"', tight)
    robot = robojac.load(text[:start] + tight + text[end:])
    j1 = robot.joint("j1").dof_index
    assert robot.lower[j1] == pytest.approx(-0.6) and robot.upper[j1] == pytest.approx(0.2)
    assert not robot.within_limits([1.0, 0.0, 0.0])
    qs = robot.random_configurations(100, rng=0)
    follower = 0.5 * qs[:, j1] + 0.1
    assert np.all(np.abs(follower) <= 0.2 + 1e-12)


def test_with_tool_keeps_the_warnings_once():
    # j2 = j1 can never reach [5, 6] with j1 in [-1, 1]: a load warning, which a copy with
    # another tool must not repeat
    urdf = """<robot name="m">
    <link name="a"/><link name="b"/><link name="c"/>
    <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 0 1"/>
    <limit lower="5" upper="6" effort="1" velocity="1"/><mimic joint="j1"/></joint>
    </robot>"""
    robot = robojac.load(urdf)
    notes = [w for w in robot.warnings if "j2" in w]
    assert len(notes) == 1
    assert robot.with_tool("b").with_tool("c").warnings == robot.warnings


# -- undeclared namespace prefixes (issue 12, item 1) ----------------------------------------

UNDECLARED = DATA / "undeclared_prefixes.urdf"


def _strip_prefixed(text: str) -> str:
    """The file without what urdfdom ignores, written independently of robojac: every
    element whose tag has a prefix (with its content) and every prefixed attribute, removed
    from the text with regular expressions (the test file has no nested same-name tags)."""
    import re

    text = re.sub(r"<(\w+):(\w+)\b[^>]*/>", "", text)
    text = re.sub(r"<(\w+):(\w+)\b[^>]*>.*?</\1:\2>", "", text, flags=re.S)
    return re.sub(r'\s\w+:\w+="[^"]*"', "", text)


def test_undeclared_prefixes_load_as_urdfdom_reads_them():
    """A Fetch-like file with Gazebo and xacro leftovers (<sensor:camera>, <xacro:property>,
    foo:bar="1") and no xmlns: robojac loads it, with the same model Pinocchio builds from the
    file stripped of the prefixed content, and one warning per prefix with its first line."""
    text = UNDECLARED.read_text(encoding="utf-8")
    stripped = _strip_prefixed(text)
    assert "sensor:" not in stripped and "xacro:" not in stripped and "foo:" not in stripped
    reference = pin.buildModelFromXML(stripped)
    robot = robojac.load(UNDECLARED)
    assert list(robot.model.names) == list(reference.names)
    q = np.array([0.4, -0.3])
    data = reference.createData()
    pin.framesForwardKinematics(reference, data, q)
    tool = reference.getFrameId(robot.tool_frame)
    assert robot.transform_frame_to_world(q).isApprox(data.oMf[tool], 1e-12)
    lines = text.splitlines()
    warned = {}
    for prefix in ("sensor", "foo", "xacro"):
        hits = [w for w in robot.warnings if f"'{prefix}'" in w or f"<{prefix}:" in w]
        assert len(hits) == 1, (prefix, robot.warnings)
        line = int(hits[0].split(":")[1])
        assert f"{prefix}:" in lines[line - 1]  # the first line that uses it
        assert all(f"{prefix}:" not in earlier for earlier in lines[: line - 1])
        warned[prefix] = hits[0]
    assert "not declared" in warned["sensor"] and "<sensor:camera>" in warned["sensor"]
    assert "attribute foo:bar" in warned["foo"]
    # robot.urdf stays readable by namespace-aware parsers (the viewer's, yourdfpy's)
    import xml.etree.ElementTree as ET

    assert [j.get("name") for j in ET.fromstring(robot.urdf).findall("joint")] == [
        "head_pan_joint",
        "head_tilt_joint",
        "head_camera_rgb_optical_joint",
    ]
    assert "sensor" not in robot.urdf and "foo" not in robot.urdf and "xacro" not in robot.urdf
    assert robojac.audit(robot).ok


def test_undeclared_prefix_in_a_string_source_and_a_declared_one():
    base = '<link name="a"/><link name="b"/><joint name="j" type="continuous">'
    base += '<parent link="a"/><child link="b"/></joint>'
    robot = robojac.load(f'<robot name="r"><gazebo:plugin x="1"/>{base}</robot>')
    assert robot.dof == 1
    assert any("namespace prefix 'gazebo' is not declared" in w for w in robot.warnings)
    declared = f'<robot name="r" xmlns:gazebo="urn:g"><gazebo:plugin/>{base}</robot>'
    assert not any("namespace" in w for w in robojac.load(declared).warnings)


def test_load_names_the_cause_first():
    """issue 12, item 3: `load` (and so `inspect`) reported `link 'fore': 2 root links`."""
    path = DATA / "bad" / "child_link_typo.urdf"
    with pytest.raises(URDFError) as info:
        robojac.load(path)
    message = str(info.value)
    assert message.startswith(f"{path}:13: joint 'elbow': child link 'forearm' does not exist")
    assert message.endswith(f"(+1 more: `robojac check {path}` lists them)")
    assert [p.element for p in info.value.problems] == ["joint 'elbow'", "link 'fore'"]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"source": None},
        {"source": 123},
        {"source": ["planar_3r"]},
        {"source": "planar_3r", "package_dirs": "/tmp"},
        {"source": "planar_3r", "package_dirs": [None]},
        {"source": "planar_3r", "tool": 5},
        {"source": "planar_3r", "xacro_args": ["a=1"]},
        {"source": "planar_3r", "xacro_args": {"a": 1}},
        {"source": "planar_3r", "floating_base": "yes"},
    ],
)
def test_load_refuses_arguments_of_the_wrong_kind(kwargs):
    """Found by a sweep of the public functions with bad arguments: each was a TypeError."""
    with pytest.raises(robojac.InvalidArgument):
        robojac.load(**kwargs)


def test_load_accepts_urdf_bytes_and_refuses_non_utf8():
    text = (ROBOTS / "planar_3r.urdf").read_bytes()
    assert robojac.load(text).dof == 3
    with pytest.raises(URDFError, match="<bytes>: not UTF-8"):
        robojac.load(b"<robot name='\xff'/>")


def test_robot_methods_refuse_bad_arguments():
    robot = cached_robot("planar_3r")
    with pytest.raises(robojac.JointNotFound):
        robot.joint(3)
    for n in (-1, 1.5, "3", None):
        with pytest.raises(robojac.InvalidArgument):
            robot.random_configurations(n)
    with pytest.raises(InvalidConfiguration):
        robot.from_pinocchio("0,0,0")


# -- names of example-robot-data (issue 12, item 7) --------------------------------------------


def _erd_loaders():
    from example_robot_data import robots_loader

    return robots_loader.ROBOTS


def test_ur_names_load_the_ur_they_name():
    """example-robot-data maps ``ur3`` to its UR5 loader; the UR3's shoulder sits d1 = 0.1519 m
    above the base, the UR5's 0.089159 m and the UR10's 0.1273 m (Universal Robots' published
    DH parameters)."""
    for name, d1 in (("ur3", 0.1519), ("ur5", 0.089159), ("ur10", 0.1273)):
        robot = robojac.load(name)
        assert robot.path.name == f"{name}_robot.urdf"
        shoulder = robot.transform_frame_to_world(robot.neutral(), "shoulder_link")
        assert shoulder.translation == pytest.approx([0, 0, d1], abs=1e-9), name


def test_every_listed_name_loads_its_own_urdf():
    """Each example-robot-data name `robojac list` shows loads the file its loader reads when
    the loader is that name's own; when the loader is another name's (ur3 -> UR5Loader), the
    file named for it in the loader's folder. Either way the model is Pinocchio's of that file."""
    loaders = _erd_loaders()
    names_of = {}
    for name, cls in loaders.items():
        names_of.setdefault(cls, []).append(name)
    listed = [r for r in available_robots() if r.origin == "example-robot-data"]
    assert len(listed) > 50
    for source in listed:
        cls = loaders[source.name]
        shared = len(names_of[cls]) > 1 and cls.__name__.lower() != (
            source.name.replace("_", "") + "loader"
        )
        if shared:
            assert source.path.stem in (source.name, f"{source.name}_robot"), source
            assert source.path.parent.name == cls.urdf_subpath
        else:
            assert source.path.name == cls.urdf_filename, source
        try:
            robot = robojac.load(source.name)
        except URDFError as exc:  # a broken file (alex_psyonic_hands' mimics): refused by name
            assert str(source.path) in str(exc)
            continue
        reference = pin.buildModelFromUrdf(str(source.path))
        assert list(robot.model.names) == list(reference.names), source.name


def test_a_name_built_in_python_is_refused_with_the_reason(capsys):
    """example-robot-data's talos_legs keeps the leg joints of talos_reduced.urdf in Python: no
    file on disk is that robot, so robojac refuses the name instead of loading the whole Talos."""
    if "talos_legs" not in _erd_loaders():
        pytest.skip("this example-robot-data has no talos_legs")
    with pytest.raises(RobotNotFound, match="builds 'talos_legs' in Python from talos_reduced"):
        robojac.load("talos_legs")
    from robojac.cli import main

    assert main(["list", "--json"]) == 0
    entries = {e["name"]: e for e in __import__("json").loads(capsys.readouterr().out)}
    assert "in Python" in entries["talos_legs"]["refused"]
    assert entries["ur3"]["refused"] is None and entries["ur3"]["path"].endswith("ur3_robot.urdf")


XACRO_WITH_PROBLEMS = """<?xml version="1.0"?>
<robot name="arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="l" value="0.5"/>
  <xacro:macro name="plain_link" params="name">
    <link name="${name}"/>
  </xacro:macro>
  <link name="base"/>
  <xacro:plain_link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/>
    <child link="tipp"/><origin xyz="${l} 0 0"/><axis xyz="0 0 2"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


def test_xacro_problems_point_into_the_xacro_file(tmp_path):
    """issue 12, item 4: a 12-line .xacro reported lines of the expanded document (past its
    end). Each problem now names a line of the user's file holding the culprit's tag, or, for
    an element a macro made, says its line is in the expanded document."""
    path = tmp_path / "arm.urdf.xacro"
    path.write_text(XACRO_WITH_PROBLEMS)
    lines = XACRO_WITH_PROBLEMS.splitlines()
    with pytest.raises(URDFError) as info:
        robojac.load(path)
    cause, consequence = info.value.problems
    assert "child link 'tipp' does not exist" in cause.message
    assert '<child link="tipp"/>' in lines[cause.line - 1]
    assert str(info.value).startswith(f"{path}:{cause.line}: joint 'j1'")
    # link 'tip' comes from the macro: no line of the .xacro is its own
    assert consequence.element == "link 'tip'" and consequence.line is None
    assert "of the expanded xacro document" in consequence.message
    from robojac.model import _expand_xacro

    expanded = _expand_xacro(path, None)[0].splitlines()
    n = int(consequence.message.split("(line ")[-1].split()[0])
    assert '<link name="tip"/>' in expanded[n - 1]

    from robojac.preflight import check_urdf

    fixed = XACRO_WITH_PROBLEMS.replace('"tipp"', '"tip"')
    path.write_text(fixed)
    robot = robojac.load(path)
    axis = next(w for w in robot.warnings if "norm 2" in w)
    inertial = next(w for w in robot.warnings if "no <inertial>" in w)
    assert "<axis" in fixed.splitlines()[int(axis.split(":")[1]) - 1]
    assert '<link name="base"/>' in fixed.splitlines()[int(inertial.split(":")[1]) - 1]
    # check_urdf on the expanded text alone still speaks of the expanded lines
    raw = check_urdf(path, text=_expand_xacro(path, None)[0])
    assert any(w.line > len(fixed.splitlines()) for w in raw.warnings)


def test_string_sources_never_escape_as_os_errors():
    """Found while fuzzing string sources: a URDF string with a byte-order mark was taken for a
    path (OSError 'File name too long'), as was any long non-XML string; '~nouser/x.urdf'
    raised RuntimeError from expanduser."""
    text = (ROBOTS / "planar_3r.urdf").read_text(encoding="utf-8")
    assert robojac.load("\ufeff" + text.replace("\n", "\r\n")).dof == 3
    with pytest.raises(RobotNotFound, match="neither a URDF string"):
        robojac.load("x" * 5000)
    with pytest.raises(RobotNotFound, match="no such file"):
        robojac.load("~no_such_user_robojac/x.urdf")
