"""The chapter's joint-screw construction (robojac.screws), checked against closed forms from
the chapter, against Pinocchio (an independent implementation: the screws never call its
kinematics) and by the chapter's exercises as Hypothesis properties."""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from conftest import BOOK_ROBOTS, CONTINUOUS, ERD_ARMS, MIMIC, cached_robot
from hypothesis import given, settings
from hypothesis import strategies as st

import robojac
from robojac.exceptions import FrameNotFound, InvalidArgument
from robojac.jacobian import jacobian
from robojac.screws import (
    _tree,
    adjoint_screw,
    angular_jacobian,
    joint_screws,
    link_transforms,
    planar_jacobian,
    planar_joint_rotation,
    rotation_about_axis,
    screw_jacobian,
    skew,
    transform_frame_to_world,
)

ALL = (*BOOK_ROBOTS, *ERD_ARMS, "double_pendulum_continuous", CONTINUOUS, MIMIC)
angles = st.floats(-math.pi, math.pi, allow_nan=False)
SETTINGS = settings(max_examples=40, deadline=None)


def pin_screw(robot, q, frame=None):
    """Pinocchio's WORLD Jacobian in the book's row order, computed here directly."""
    qp = robot.to_pinocchio(q)
    data = robot.model.createData()
    pin.computeJointJacobians(robot.model, data, qp)
    pin.updateFramePlacements(robot.model, data)
    J = pin.getFrameJacobian(robot.model, data, robot.frame_id(frame), pin.WORLD)
    J = J @ robot.velocity_map
    return np.vstack([J[3:], J[:3]])


def Rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def Ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


# -- against Pinocchio -----------------------------------------------------------------------


@pytest.mark.parametrize("floating", [False, True])
@pytest.mark.parametrize("name", ALL)
def test_screw_jacobian_equals_pinocchio_world_on_every_frame(name, floating):
    robot = cached_robot(name, floating)
    for q in robot.random_configurations(3, 7):
        for frame in robot.frame_names:
            S = screw_jacobian(robot, q, frame)
            assert S.shape == (6, robot.dof)
            np.testing.assert_allclose(S, pin_screw(robot, q, frame), atol=1e-12)


@pytest.mark.parametrize("floating", [False, True])
@pytest.mark.parametrize("name", ALL)
def test_numpy_forward_kinematics_equals_pinocchio(name, floating):
    robot = cached_robot(name, floating)
    q = robot.random_configuration(3)
    T = link_transforms(robot, q)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.to_pinocchio(q))
    for f in robot.model.frames:
        if f.name in T:
            np.testing.assert_allclose(
                T[f.name], data.oMf[robot.frame_id(f.name)].homogeneous, atol=1e-12
            )
    # joint-named frames sit at the child link's frame (moving and fixed joints alike)
    for j in robot.joints:
        if j.name != "root_joint":
            np.testing.assert_allclose(
                transform_frame_to_world(robot, q, j.name),
                data.oMf[robot.frame_id(j.name)].homogeneous,
                atol=1e-12,
            )


def test_origins_follow_the_urdf_rpy_convention():
    # URDF: R = Rz(yaw) Ry(pitch) Rx(roll), applied after the translation xyz
    robot = cached_robot("puma560")
    tree = _tree(robot.urdf)
    checked = 0
    for el in ET.fromstring(robot.urdf).iter("joint"):
        o = el.find("origin")
        if o is None:
            continue
        r, p, y = (float(v) for v in o.get("rpy", "0 0 0").split())
        T = np.eye(4)
        T[:3, :3] = Rz(y) @ Ry(p) @ Rx(r)
        T[:3, 3] = [float(v) for v in o.get("xyz", "0 0 0").split()]
        np.testing.assert_allclose(tree.joints[el.get("name")].origin, T, atol=1e-15)
        checked += abs(r) + abs(p) + abs(y) > 0
    assert checked >= 3  # the test is not vacuous


# -- the joint screws (section 6.6) -----------------------------------------------------------


def test_joint_screws_of_planar_3r_at_home():
    robot = cached_robot("planar_3r")
    screws = joint_screws(robot, [0, 0, 0])
    assert [s.name for s in screws] == ["j1", "j2", "j3"]
    for s, x in zip(screws, (0.0, 2.0, 3.0)):  # joints at (0,0), (l1,0), (l1+l2,0)
        np.testing.assert_allclose(s.axis, [0, 0, 1])
        np.testing.assert_allclose(s.point, [x, 0, 0], atol=1e-15)
        assert s.pitch == 0.0
        # (v; u x v) with u = (x, 0, 0), v = z: u x v = (0, -x, 0)
        np.testing.assert_allclose(s.screw, [0, 0, 1, 0, -x, 0], atol=1e-15)
    d = screws[0].to_dict()
    assert d["pitch"] == 0.0 and d["leader"] is None and len(d["screws"]) == 1


@given(theta=angles, d=st.floats(-0.5, 1.5))
@SETTINGS
def test_rp_planar_prismatic_column_is_zero_then_axis(theta, d):
    # exercise 6.3: a sliding joint's column is (0; v); v is the rotated x axis
    robot = cached_robot("rp_planar")
    S = screw_jacobian(robot, [theta, d])
    v = np.array([math.cos(theta), math.sin(theta), 0.0])
    np.testing.assert_allclose(S[:, 1], np.concatenate([np.zeros(3), v]), atol=1e-14)
    np.testing.assert_allclose(S[:, 0], [0, 0, 1, 0, 0, 0], atol=1e-14)  # j1 through origin
    prismatic = joint_screws(robot, [theta, d])[1]
    assert prismatic.type == "prismatic" and math.isinf(prismatic.pitch)
    assert prismatic.to_dict()["pitch"] is None
    # exercise 6.3(ii): Q = ((1 + d) cos theta, (1 + d) sin theta), differentiated by hand
    Jq = np.array(
        [
            [-(1 + d) * math.sin(theta), math.cos(theta)],
            [(1 + d) * math.cos(theta), math.sin(theta)],
        ]
    )
    np.testing.assert_allclose(planar_jacobian(robot, [theta, d]), Jq, atol=1e-13)


def test_mimic_follower_adds_to_its_leader_column():
    # j3 follows j1 with multiplier 0.5; finger_right follows finger_left with -1
    robot = cached_robot(MIMIC)
    q = [0.3, -0.4, 0.02]
    screws = {s.name: s for s in joint_screws(robot, q)}
    assert screws["j3"].leader == "j1" and screws["j3"].multiplier == 0.5
    S = screw_jacobian(robot, q)  # tool is on link3: chain j1, j2, j3
    np.testing.assert_allclose(S[:, 0], screws["j1"].screw + 0.5 * screws["j3"].screw, atol=1e-15)
    np.testing.assert_allclose(S[:, 1], screws["j2"].screw, atol=1e-15)
    np.testing.assert_allclose(S[:, 2], 0.0)  # the fingers do not move the tool
    # the mimic angle is 0.5 * 0.3 + 0.1: link3 is rotated about y by j2 + j3 = -0.4 + 0.25
    R = link_transforms(robot, q)["link3"][:3, :3]
    np.testing.assert_allclose(R, Rz(0.3) @ Ry(-0.4 + 0.25), atol=1e-15)
    right = screw_jacobian(robot, q, "right_finger")
    np.testing.assert_allclose(right[:, 2], -screws["finger_right"].screw, atol=1e-15)


def test_floating_base_columns_are_the_adjoint_of_the_body_twist():
    robot = cached_robot("planar_3r", True)
    q = robot.random_configuration(11)
    T = link_transforms(robot, q)["base_link"]
    S = screw_jacobian(robot, q)
    # Pinocchio's free-flyer velocity is the base body twist (v; omega): screw (omega; v)
    basis = np.zeros((6, 6))
    basis[3:, :3] = np.eye(3)
    basis[:3, 3:] = np.eye(3)
    np.testing.assert_allclose(S[:, :6], adjoint_screw(T) @ basis, atol=1e-14)
    # the base pose is (exp(r), t) of the user coordinates (x, y, z, rx, ry, rz)
    np.testing.assert_allclose(T[:3, 3], q[:3])
    np.testing.assert_allclose(T[:3, :3], pin.exp3(q[3:6]), atol=1e-14)


PLANAR_JOINT_URDF = """<robot name="planar_joint">
  <link name="base"/><link name="cart"/><link name="arm"/>
  <joint name="slide" type="planar"><parent link="base"/><child link="cart"/>
    <origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.5"/><axis xyz="0 0 1"/></joint>
  <joint name="elbow" type="revolute"><parent link="cart"/><child link="arm"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"""


def test_planar_and_urdf_floating_joints_match_pinocchio():
    robot = robojac.load(PLANAR_JOINT_URDF)
    assert robot.dof == 4
    for q in robot.random_configurations(4, 3):
        for frame in ("cart", "arm"):
            np.testing.assert_allclose(
                screw_jacobian(robot, q, frame), pin_screw(robot, q, frame), atol=1e-12
            )
    floating = PLANAR_JOINT_URDF.replace('type="planar"', 'type="floating"')
    robot = robojac.load(floating)
    for q in robot.random_configurations(4, 3):
        np.testing.assert_allclose(
            screw_jacobian(robot, q, "arm"), pin_screw(robot, q, "arm"), atol=1e-12
        )


def test_world_frame_and_root_have_zero_jacobian():
    robot = cached_robot("puma560")
    q = robot.random_configuration(0)
    for frame in ("universe", "base_link"):
        assert not screw_jacobian(robot, q, frame).any()


def test_unknown_frame_lists_close_matches():
    robot = cached_robot("planar_3r")
    with pytest.raises(FrameNotFound, match="Did you mean: tool"):
        screw_jacobian(robot, [0, 0, 0], "tol")


# -- the planar form (section 6.4) and the angular form (section 6.5) -------------------------


@given(t1=angles, t2=angles, t3=angles)
@SETTINGS
def test_planar_form_is_the_chapter_formula_and_the_general_one(t1, t2, t3):
    robot = cached_robot("planar_3r")
    l1, l2, l3 = 2.0, 1.0, 1.0
    # the joint positions j_i and end point (x, y) of section 6.4
    j = [
        (0.0, 0.0),
        (l1 * math.cos(t1), l1 * math.sin(t1)),
        (l1 * math.cos(t1) + l2 * math.cos(t1 + t2), l1 * math.sin(t1) + l2 * math.sin(t1 + t2)),
    ]
    x = j[2][0] + l3 * math.cos(t1 + t2 + t3)
    y = j[2][1] + l3 * math.sin(t1 + t2 + t3)
    expected = np.array([[jy - y for _, jy in j], [x - jx for jx, _ in j]])
    P = planar_jacobian(robot, [t1, t2, t3])
    np.testing.assert_allclose(P, expected, atol=1e-12)
    # the general construction: linear velocity of the point p is s + omega x p
    S = screw_jacobian(robot, [t1, t2, t3])
    p = np.array([x, y, 0.0])
    v = S[3:] + np.cross(S[:3].T, p).T
    np.testing.assert_allclose(P, v[:2], atol=1e-12)
    np.testing.assert_allclose(v[2], 0.0, atol=1e-12)


@given(t1=angles, t2=angles, t3=angles)
@SETTINGS
def test_wrist_3r_angular_jacobian_is_the_closed_form_of_6_5(t1, t2, t3):
    robot = cached_robot("wrist_3r")
    s1, c1, s2, c2 = math.sin(t1), math.cos(t1), math.sin(t2), math.cos(t2)
    closed = np.array([[0, -s1, c1 * s2], [0, c1, s1 * s2], [1, 0, c2]])
    np.testing.assert_allclose(angular_jacobian(robot, [t1, t2, t3]), closed, atol=1e-14)
    np.testing.assert_allclose(screw_jacobian(robot, [t1, t2, t3])[:3], closed, atol=1e-14)
    # the wrist axes all pass through the origin, so every s = u x v vanishes
    np.testing.assert_allclose(screw_jacobian(robot, [t1, t2, t3])[3:], 0.0, atol=1e-14)


@pytest.mark.parametrize("name", [*ALL, "planar_3r+floating"])
def test_angular_form_equals_general_and_pinocchio(name):
    floating = name.endswith("+floating")
    robot = cached_robot(name.split("+")[0], floating)
    q = robot.random_configuration(5)
    A = angular_jacobian(robot, q)
    np.testing.assert_allclose(A, screw_jacobian(robot, q)[:3], atol=1e-14)
    np.testing.assert_allclose(A, pin_screw(robot, q)[:3], atol=1e-12)


@pytest.mark.parametrize("name", ["planar_3r", "rp_planar"])
def test_planar_form_equals_pinocchio_local_world_aligned(name):
    robot = cached_robot(name)
    for q in robot.random_configurations(5, 2):
        P = planar_jacobian(robot, q)
        J = jacobian(robot, q, reference="local_world_aligned")
        np.testing.assert_allclose(P, J[:2], atol=1e-12)


def test_planar_form_refuses_a_spatial_robot():
    with pytest.raises(InvalidArgument, match=r"joint 'j2' .* out of the xy plane"):
        planar_jacobian(cached_robot("wrist_3r"), [0.1, 0.2, 0.3])


def test_planar_form_negates_columns_of_a_minus_z_axis():
    text = cached_robot("planar_3r").urdf
    flipped = re.sub(r'(<joint name="j2".*?<axis xyz=")0 0 1', r"\g<1>0 0 -1", text, flags=re.S)
    assert flipped != text
    robot = robojac.load(flipped)
    q = [0.2, 0.3, -0.4]
    P = planar_jacobian(robot, q)
    np.testing.assert_allclose(P, jacobian(robot, q)[:2], atol=1e-12)
    # turning j2 by -0.3 about -z is turning it by +0.3 about +z
    P_up = planar_jacobian(cached_robot("planar_3r"), [0.2, -0.3, -0.4])
    np.testing.assert_allclose(P[:, 1], -P_up[:, 1], atol=1e-12)


# -- the chapter's exercises as properties ----------------------------------------------------

unit_vectors = st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)).filter(
    lambda v: np.linalg.norm(v) > 0.1
)
points = st.tuples(st.floats(-2, 2), st.floats(-2, 2), st.floats(-2, 2))


@given(v=unit_vectors, u=points, rpy=st.tuples(angles, angles, angles), t=points)
@SETTINGS
def test_exercise_6_6_adjoint_moves_a_revolute_screw(v, u, rpy, t):
    # moving a joint (v, u) by (R, t) gives the joint (R v, R u + t); its screw
    # (R v; (R u + t) x R v) must be [[R, 0], [T R, R]] (v; u x v), T = [t]
    v = np.asarray(v) / np.linalg.norm(v)
    u, t = np.asarray(u), np.asarray(t)
    R = Rz(rpy[2]) @ Ry(rpy[1]) @ Rx(rpy[0])
    moved = np.concatenate([R @ v, np.cross(R @ u + t, R @ v)])
    M = np.zeros((6, 6))
    M[:3, :3] = R
    M[3:, :3] = np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]]) @ R
    M[3:, 3:] = R
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    np.testing.assert_allclose(adjoint_screw(T), M, atol=1e-15)
    np.testing.assert_allclose(M @ np.concatenate([v, np.cross(u, v)]), moved, atol=1e-12)


def _moved(urdf: str, xyz, rpy) -> str:
    """The same robot on a new root link, its old root placed at (xyz, rpy)."""
    root = ET.fromstring(urdf)
    children = {j.find("child").get("link") for j in root.iter("joint")}
    old_root = next(
        link.get("name") for link in root.iter("link") if link.get("name") not in children
    )
    x = " ".join(repr(float(c)) for c in xyz)
    r = " ".join(repr(float(c)) for c in rpy)
    extra = (
        f'<link name="moved_root"/><joint name="mount" type="fixed"><parent link="moved_root"/>'
        f'<child link="{old_root}"/><origin xyz="{x}" rpy="{r}"/></joint>'
    )
    return urdf.replace("</robot>", extra + "</robot>")


@given(xyz=points, rpy=st.tuples(angles, angles, angles), data=st.data())
@settings(max_examples=15, deadline=None)
def test_exercise_6_6_moving_the_whole_robot_moves_every_screw(xyz, rpy, data):
    base = cached_robot(data.draw(st.sampled_from(["puma560", "rp_planar", "torus_3r"])))
    moved = robojac.load(_moved(base.urdf, xyz, rpy), tool=base.tool_frame)
    q = base.random_configuration(data.draw(st.integers(0, 1000)))
    T = np.eye(4)
    T[:3, :3] = Rz(rpy[2]) @ Ry(rpy[1]) @ Rx(rpy[0])
    T[:3, 3] = xyz
    expected = adjoint_screw(T) @ screw_jacobian(base, q)
    np.testing.assert_allclose(screw_jacobian(moved, q), expected, atol=1e-12)
    np.testing.assert_allclose(pin_screw(moved, q), expected, atol=1e-12)


@given(data=st.data())
@settings(max_examples=25, deadline=None)
def test_exercise_6_5_rdot_at_zero_is_antisymmetric_and_is_omega_cross(data):
    # R(t) = R_tool(q + t dq) R_tool(q)^T is a one-parameter family with R(0) = I
    robot = cached_robot(data.draw(st.sampled_from(["wrist_3r", "puma560", "ur5"])))
    q = robot.random_configuration(data.draw(st.integers(0, 1000)))
    dq = np.array(data.draw(st.lists(st.floats(-2, 2), min_size=robot.dof, max_size=robot.dof)))
    h = 1e-6
    R0 = transform_frame_to_world(robot, q)[:3, :3]

    def R(t):
        return transform_frame_to_world(robot, q + t * dq)[:3, :3] @ R0.T

    np.testing.assert_allclose(R(0.0), np.eye(3), atol=1e-15)
    Rdot = (R(h) - R(-h)) / (2 * h)
    np.testing.assert_allclose(Rdot, -Rdot.T, atol=1e-8)
    omega = screw_jacobian(robot, q)[:3] @ dq
    np.testing.assert_allclose(Rdot, skew(omega), atol=1e-8)


@given(axis=unit_vectors, angle=angles)
@SETTINGS
def test_rodrigues_rotation_is_a_rotation_about_its_axis(axis, angle):
    a = np.asarray(axis) / np.linalg.norm(axis)
    R = rotation_about_axis(a, angle)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(R @ a, a, atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-14)
    np.testing.assert_allclose(np.trace(R), 1 + 2 * math.cos(angle), atol=1e-13)
    np.testing.assert_allclose(R, pin.exp3(angle * a), atol=1e-14)  # an independent formula


@given(
    v=unit_vectors,
    u=points,
    pitch=st.floats(-2, 2),
    theta=angles,
    rate=st.floats(-3, 3),
)
@SETTINGS
def test_section_6_6_s_is_tdot_only_at_theta_zero(v, u, pitch, theta, rate):
    # A screw motion T(theta) = (R, t), t = theta p/2pi v + (I - R) u (section 2.6). Every point
    # moves as xdot = omega x x + s with the joint screw's s = u x omega + p/2pi v thetadot.
    # The chapter writes s = tdot, true at theta = 0 (where it evaluates it); elsewhere
    # s = tdot - omega x t (docs/errata.md, a clarification).
    v = np.asarray(v) / np.linalg.norm(v)
    u = np.asarray(u)

    def t_of(th):
        return th * pitch / (2 * math.pi) * v + (np.eye(3) - rotation_about_axis(v, th)) @ u

    h = 1e-6
    tdot = (t_of(theta + h * rate) - t_of(theta - h * rate)) / (2 * h)
    omega = rate * v
    s = np.cross(u, omega) + rate * pitch / (2 * math.pi) * v
    np.testing.assert_allclose(s, tdot - np.cross(omega, t_of(theta)), atol=1e-8)
    tdot0 = (t_of(h * rate) - t_of(-h * rate)) / (2 * h)
    np.testing.assert_allclose(s, tdot0, atol=1e-8)


# one revolute joint with a general origin and axis, and a tool frame off the axis
ONE_REVOLUTE_XYZ, ONE_REVOLUTE_RPY = (0.3, -0.2, 0.5), (0.4, -0.7, 1.1)
ONE_REVOLUTE_AXIS = (0.6, 0.0, 0.8)
TOOL_XYZ, TOOL_RPY = (0.4, 0.1, -0.2), (0.2, 0.3, -0.5)


def _xyz(v):
    return " ".join(map(str, v))


ONE_REVOLUTE_URDF = f"""<robot name="one_revolute">
  <link name="base"/><link name="arm"/><link name="tool"/>
  <joint name="hinge" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="{_xyz(ONE_REVOLUTE_XYZ)}" rpy="{_xyz(ONE_REVOLUTE_RPY)}"/>
    <axis xyz="{_xyz(ONE_REVOLUTE_AXIS)}"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="arm"/><child link="tool"/>
    <origin xyz="{_xyz(TOOL_XYZ)}" rpy="{_xyz(TOOL_RPY)}"/></joint>
</robot>"""


def _urdf_origin(xyz, rpy):
    T = np.eye(4)
    T[:3, :3] = Rz(rpy[2]) @ Ry(rpy[1]) @ Rx(rpy[0])  # URDF: fixed-axis roll, pitch, yaw
    T[:3, 3] = xyz
    return T


def _twist_by_differences(pose, theta, h=1e-6):
    """(omega, tdot, t) of a body pose (R(theta), t(theta)) at unit joint rate, by central
    differences: [omega] = Rdot R^T."""
    Tp, Tm, T0 = pose(theta + h), pose(theta - h), pose(theta)
    W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T0[:3, :3].T
    omega = np.array([W[2, 1], W[0, 2], W[1, 0]])
    return omega, (Tp[:3, 3] - Tm[:3, 3]) / (2 * h), T0[:3, 3]


@pytest.mark.parametrize("theta", [0.0, 0.7, -2.1])
def test_joint_screws_s_is_tdot_minus_omega_x_t_on_a_one_joint_urdf(theta):
    # robojac's own construction (joint_screws) against the link transforms composed here by
    # hand from the URDF numbers (origin, then the rotation about the axis, then the fixed tool
    # joint) and differentiated numerically: s = tdot - omega x t for any frame on the body
    robot = robojac.load(ONE_REVOLUTE_URDF)
    axis = np.array(ONE_REVOLUTE_AXIS)
    origin = _urdf_origin(ONE_REVOLUTE_XYZ, ONE_REVOLUTE_RPY)
    tool = _urdf_origin(TOOL_XYZ, TOOL_RPY)

    def arm(th):
        R = np.eye(4)
        R[:3, :3] = pin.exp3(th * axis)
        return origin @ R

    def tool_pose(th):
        return arm(th) @ tool

    for frame, pose in (("arm", arm), ("tool", tool_pose)):  # the hand poses are the model's
        np.testing.assert_allclose(
            robot.transform_frame_to_world([theta], frame).homogeneous, pose(theta), atol=1e-14
        )
    (hinge,) = joint_screws(robot, [theta])
    assert hinge.name == "hinge" and hinge.screws.shape == (6, 1)
    S = hinge.screw
    for pose in (arm, tool_pose):
        omega, tdot, t = _twist_by_differences(pose, theta)
        np.testing.assert_allclose(S[:3], omega, atol=1e-8)
        np.testing.assert_allclose(S[3:], tdot - np.cross(omega, t), atol=1e-8)
    omega, tdot, t = _twist_by_differences(tool_pose, theta)
    assert np.abs(np.cross(omega, t)).max() > 0.1  # s is not tdot: the omega x t term counts


def test_joint_screws_s_is_tdot_minus_omega_x_t_on_ur5():
    # each joint alone moves its child link by a screw motion; the link's pose from Pinocchio's
    # forward kinematics (not robojac's numpy one), differentiated numerically
    robot = cached_robot("ur5")
    data = robot.model.createData()
    for q in robot.random_configurations(3, 11):
        for js in joint_screws(robot, q):
            jid = robot.joint(js.name).pin_id

            def pose(th, js=js, q=q, jid=jid):
                qk = np.array(q, dtype=float)
                qk[js.dof_index] = th
                pin.forwardKinematics(robot.model, data, robot.to_pinocchio(qk))
                return data.oMi[jid].homogeneous

            omega, tdot, t = _twist_by_differences(pose, q[js.dof_index])
            np.testing.assert_allclose(js.screw[:3], omega, atol=1e-8, err_msg=js.name)
            np.testing.assert_allclose(
                js.screw[3:], tdot - np.cross(omega, t), atol=1e-8, err_msg=js.name
            )


# -- a URDF planar joint moves in the plane normal to its <axis> (issue 12, item 6) ----------


def planar_joint_urdf(axis: str | None, rpy: str = "0.3 -0.2 0.5") -> str:
    axis_el = f'<axis xyz="{axis}"/>' if axis is not None else ""
    return PLANAR_JOINT_URDF.replace('<axis xyz="0 0 1"/></joint>', f"{axis_el}</joint>").replace(
        'rpy="0.3 -0.2 0.5"', f'rpy="{rpy}"'
    )


def pin_child_pose(robot, x):
    """Pinocchio's pose of link ``cart`` in the joint frame, at planar coordinates x."""
    data = robot.model.createData()
    q = np.concatenate([x, [0.0]])  # the elbow at 0
    pin.framesForwardKinematics(robot.model, data, robot.to_pinocchio(q))
    origin = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 0.5), np.array([0.1, 0.2, 0.3]))
    return origin.inverse() * data.oMf[robot.frame_id("cart")]


@pytest.mark.parametrize(
    "axis, normal",
    [("1 0 0", [1, 0, 0]), ("0 1 0", [0, 1, 0]), ("0 0 -2", [0, 0, -1]), (None, [1, 0, 0])],
)
def test_planar_joint_moves_in_the_plane_normal_to_its_axis(axis, normal):
    # finite differences of Pinocchio's forward kinematics, in the joint frame: every planar
    # coordinate moves the child link within the plane normal to the axis (the URDF default
    # axis is 1 0 0), and the rotation turns about that normal
    robot = robojac.load(planar_joint_urdf(axis))
    n = np.array(normal, dtype=float)
    h = 1e-6
    rng = np.random.default_rng(0)
    for x in [np.zeros(3), rng.uniform(-1, 1, 3)]:
        T0 = pin_child_pose(robot, x)
        for k in range(3):
            dx = np.zeros(3)
            dx[k] = h
            Tp, Tm = pin_child_pose(robot, x + dx), pin_child_pose(robot, x - dx)
            velocity = (Tp.translation - Tm.translation) / (2 * h)
            omega = pin.log3(Tp.rotation @ Tm.rotation.T) / (2 * h)
            assert abs(velocity @ n) < 1e-8, (k, velocity)
            assert np.linalg.norm(np.cross(omega, n)) < 1e-8, (k, omega)
            if k < 2:  # translations: unit speed in the plane, no rotation
                assert np.linalg.norm(velocity) == pytest.approx(1.0, abs=1e-8)
                assert np.linalg.norm(omega) < 1e-8
            else:  # the rotation coordinate: unit rate about the normal
                assert omega @ n == pytest.approx(1.0, abs=1e-8)
        assert abs(T0.translation @ n) < 1e-12  # the child origin stays in the plane


def test_planar_joint_with_axis_z_is_pinocchios_own():
    # axis 0 0 1: the model is exactly what Pinocchio builds (nothing turned)
    robot = robojac.load(PLANAR_JOINT_URDF)
    plain = pin.buildModelFromXML(PLANAR_JOINT_URDF)
    for a, b in zip(robot.model.jointPlacements, plain.jointPlacements):
        assert a == b
    np.testing.assert_array_equal(planar_joint_rotation([0, 0, 1]), np.eye(3))


@pytest.mark.parametrize("axis", ["1 0 0", "0 1 0", "0.3 -0.4 0.5", None])
def test_planar_joint_screws_match_pinocchio_for_any_axis(axis):
    robot = robojac.load(planar_joint_urdf(axis))
    for q in robot.random_configurations(4, 3):
        for frame in ("cart", "arm"):
            np.testing.assert_allclose(
                screw_jacobian(robot, q, frame), pin_screw(robot, q, frame), atol=1e-12
            )
            np.testing.assert_allclose(
                transform_frame_to_world(robot, q, frame),
                robot.transform_frame_to_world(q, frame).homogeneous,
                atol=1e-12,
            )


def test_planar_joint_rotation_is_a_rotation_onto_the_axis():
    for axis in ([1, 0, 0], [0, 1, 0], [0, 0, -1], [1, 1, 0], [0.3, -0.4, 0.5]):
        E = planar_joint_rotation(axis)
        np.testing.assert_allclose(E.T @ E, np.eye(3), atol=1e-15)
        assert np.linalg.det(E) == pytest.approx(1.0)
        np.testing.assert_allclose(E[:, 2], np.array(axis) / np.linalg.norm(axis))
    np.testing.assert_allclose(planar_joint_rotation([1, 0, 0])[:, :2], [[0, 0], [1, 0], [0, 1]])


def test_planar_joint_with_a_zero_axis_is_refused():
    with pytest.raises(robojac.URDFError, match="planar joint 'slide' has axis '0 0 0'"):
        robojac.load(planar_joint_urdf("0 0 0"))
