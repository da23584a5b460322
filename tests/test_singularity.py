"""`robojac.singularity`: ranks, manipulability and lost directions against the chapter's closed
forms, and the 6R classification at singular configurations derived analytically from the
Denavit-Hartenberg table (puma560) and the URDF (ur5), checked through Pinocchio's det J."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import cached_robot
from hypothesis import given, settings
from hypothesis import strategies as st

from robojac._io import to_jsonable
from robojac.exceptions import InvalidArgument
from robojac.jacobian import REFERENCES, jacobian
from robojac.singularity import (
    analyse_jacobian,
    classify,
    direction_words,
    singularity,
    task_rows,
)

PI = math.pi
angles = st.floats(-PI, PI, allow_nan=False)

# puma560: Corke's standard DH (robots/README.md)
A2, A3, D3, D4 = 0.4318, 0.0203, 0.15005, 0.4318
# ur5 (example-robot-data ur5_robot.urdf): upper arm, forearm, wrist_2 -> wrist_3 offset
UR_A2, UR_A3, UR_D5 = 0.425, 0.39225, 0.09465

L1, L2 = 0.7, 0.4
PLANAR_2R = f"""<?xml version="1.0"?>
<robot name="planar_2r">
  <link name="base"/>
  <link name="link1">
    <inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="tip"/>
  <joint name="q1" type="revolute">
    <parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="10" velocity="1"/>
  </joint>
  <joint name="q2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="{L1} 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="10" velocity="1"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/><child link="tip"/><origin xyz="{L2} 0 0"/>
  </joint>
</robot>
"""


def planar_2r():
    return cached_robot(PLANAR_2R)


# --------------------------------------------------------------------------------------------
# The chapter's planar arm (section 6.2)


def test_planar_3r_home_has_rank_1_in_xy():
    robot = cached_robot("planar_3r")
    r = singularity(robot, [0, 0, 0], axes="x,y")
    assert r.rank == 1 and r.singular
    # J(0,0,0) = [[0, 0, 0], [l1 + l2 + l3, l2 + l3, l3]] = [[0,0,0],[4,2,1]]
    assert r.singular_values == pytest.approx([math.sqrt(16 + 4 + 1), 0.0], abs=1e-12)
    assert r.manipulability == pytest.approx(0.0, abs=1e-12)
    assert len(r.lost_directions) == 1
    assert r.lost_directions[0].text == "no translation along +x"
    assert np.abs(r.lost_directions[0].vector) == pytest.approx([1, 0], abs=1e-12)
    # the null space: motions with 4 a + 2 b + c = 0 (and nothing else matters in x)
    J = np.array([[0, 0, 0], [4, 2, 1.0]])
    assert len(r.null_space) == 2
    for m in r.null_space:
        assert J @ m.vector == pytest.approx([0, 0], abs=1e-12)


def test_planar_3r_at_0_pi2_0_has_rank_2():
    robot = cached_robot("planar_3r")
    r = singularity(robot, [0, PI / 2, 0], axes=("x", "y"))
    assert r.rank == 2 and not r.singular and r.lost_directions == ()
    # J(0, pi/2, 0) = [[-(l2 + l3), -(l2 + l3), -l3], [l1, 0, 0]] = [[-2, -2, -1], [2, 0, 0]]
    J = np.array([[-2.0, -2.0, -1.0], [2.0, 0.0, 0.0]])
    assert r.manipulability == pytest.approx(math.sqrt(np.linalg.det(J @ J.T)), rel=1e-12)
    assert r.manipulability_translation == pytest.approx(r.manipulability, rel=1e-12)
    assert r.manipulability_rotation is None


def test_planar_3r_position_and_angle_task():
    robot = cached_robot("planar_3r")
    home = singularity(robot, [0, 0, 0], axes="x,y,rz")
    assert home.rank == 2 and home.singular
    assert home.lost_directions[0].text == "no translation along +x"
    bent = singularity(robot, [0, PI / 2, 0], axes="x,y,rz")
    assert bent.rank == 3 and not bent.singular
    # det [[-2,-2,-1],[2,0,0],[1,1,1]] = -2 * det[[-2,-1],[1,1]] = -2 * (-1) = 2
    assert bent.determinant == pytest.approx(2.0, rel=1e-12)


def test_all_six_rows_lose_x_not_the_never_reachable_directions():
    """With 6 rows and 3 joints the unreachable space is 4-D at home; the lost direction is
    the one the arm has elsewhere (x), not z, rx or ry which it never has."""
    robot = cached_robot("planar_3r")
    r = singularity(robot, [0, 0, 0])
    assert r.rank == 2 and r.singular
    assert r.lost_directions[0].text == "no translation along +x"


@settings(max_examples=60, deadline=None)
@given(q1=angles, q2=angles)
def test_planar_2r_manipulability_is_l1_l2_sin_q2(q1, q2):
    r = singularity(planar_2r(), [q1, q2], axes="x,y")
    assert r.manipulability == pytest.approx(L1 * L2 * abs(math.sin(q2)), abs=1e-12)
    assert r.determinant == pytest.approx(L1 * L2 * math.sin(q2), abs=1e-12)


def test_planar_2r_stretched_and_folded_are_singular():
    for q2 in (0.0, PI, -PI):
        r = singularity(planar_2r(), [0.3, q2], axes="x,y")
        assert r.singular and r.rank == 1
        # stretched or folded along (cos 0.3, sin 0.3): only the radial motion is lost
        lost = r.lost_directions[0].vector
        assert abs(lost @ [math.cos(0.3), math.sin(0.3)]) == pytest.approx(1.0, abs=1e-9)


# --------------------------------------------------------------------------------------------
# The spherical wrist (section 6.5)


@settings(max_examples=80, deadline=None)
@given(
    t1=angles,
    t3=angles,
    t2=st.one_of(
        st.sampled_from([0.0, PI, -PI]),
        angles.filter(lambda t: abs(math.sin(t)) > 1e-3),
    ),
)
def test_wrist_3r_singular_exactly_when_sin_theta2_is_0(t1, t2, t3):
    robot = cached_robot("wrist_3r")
    r = singularity(robot, [t1, t2, t3], axes="rx,ry,rz")
    # angular Jacobian [[0, -s1, c1 s2], [0, c1, s1 s2], [1, 0, c2]]: det = -sin(theta2)
    assert r.determinant == pytest.approx(-math.sin(t2), abs=1e-12)
    assert r.manipulability == pytest.approx(abs(math.sin(t2)), abs=1e-12)
    singular = abs(math.sin(t2)) < 1e-12
    assert r.singular is singular
    assert r.rank == (2 if singular else 3)
    if singular:
        # axes 1 and 3 coincide: no rotation about (c1, s1, 0), the direction normal to both
        # remaining axes z and (-s1, c1, 0)
        lost = r.lost_directions[0].vector
        assert abs(lost @ [math.cos(t1), math.sin(t1), 0.0]) == pytest.approx(1.0, abs=1e-9)
        assert r.lost_directions[0].text.startswith("no rotation about")


def test_wrist_3r_all_six_rows_lose_the_same_rotation():
    robot = cached_robot("wrist_3r")
    t1 = 0.3
    r = singularity(robot, [t1, 0.0, 0.5])
    assert r.singular and r.rank == 2
    w = r.lost_directions[0].vector[3:]
    assert abs(w @ [math.cos(t1), math.sin(t1), 0]) / np.linalg.norm(w) == pytest.approx(
        1.0, abs=1e-6
    )


# --------------------------------------------------------------------------------------------
# puma560


def puma_shoulder_theta2(theta3: float) -> float:
    """theta2 putting the wrist centre in the plane of axis 1 and axis 2's direction.

    In DH frame 1 the wrist centre is (a2 c2 + a3 c23 - d4 s23, a2 s2 + a3 s23 + d4 c23, d3);
    its radial part r = c2 (a2 + a3 c3 - d4 s3) - s2 (a3 s3 + d4 c3) vanishes at this theta2.
    """
    c3, s3 = math.cos(theta3), math.sin(theta3)
    return math.atan2(A2 + A3 * c3 - D4 * s3, A3 * s3 + D4 * c3)


PUMA_ELBOW_STRETCHED = math.atan2(-D4, A3)  # a3 s3 + d4 c3 = 0, wrist centre beyond axis 3
PUMA_ELBOW_FOLDED = math.atan2(D4, -A3)

PUMA_CASES = [
    ("wrist", [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], ("j4", "j6")),
    ("wrist", [0.4, -0.6, 0.9, 1.2, 0.0, -0.7], ("j4", "j6")),
    ("elbow", [0.2, 0.3, PUMA_ELBOW_STRETCHED, 0.5, 0.7, 0.1], ("j2", "j3")),
    ("elbow", [-0.5, 0.8, PUMA_ELBOW_FOLDED, -0.4, -0.9, 1.0], ("j2", "j3")),
    ("shoulder", [0.0, puma_shoulder_theta2(0.0), 0.0, 0.3, 0.6, 0.2], ("j1", "j2", "j3")),
    ("shoulder", [1.1, puma_shoulder_theta2(0.7), 0.7, -0.8, 1.2, 0.4], ("j1", "j2", "j3")),
]


@pytest.mark.parametrize(("kind", "q", "joints"), PUMA_CASES)
def test_puma560_classified_at_known_singularities(kind, q, joints):
    robot = cached_robot("puma560")
    r = singularity(robot, q)
    assert abs(r.determinant) < 1e-12 and r.rank == 5 and r.singular
    c = r.classification
    assert c.architecture == "spherical wrist"
    assert c.kinds == (kind,) and c.nearest == kind
    assert c.dependent_joints == joints
    others = [d for d in c.details if d.kind != kind]
    # > 1e-4, not more: folded, the wrist centre comes within |a2 - sqrt(a3^2 + d4^2)| =
    # 0.5 mm of axis 2, so the Puma's folded elbow is nearly a shoulder singularity too
    assert all(not d.singular and d.normalised > 1e-4 for d in others)


def test_puma560_shoulder_puts_the_wrist_centre_in_the_axis_1_axis_2_plane():
    """Independent of the classifier: through the forward kinematics, at theta1 = 0 the
    plane through axis 1 (world z) parallel to axis 2 is x = 0."""
    robot = cached_robot("puma560")
    q = [0.0, puma_shoulder_theta2(0.7), 0.7, -0.8, 1.2, 0.4]
    wc = robot.frame_position(q, "wrist_centre")
    assert wc[0] == pytest.approx(0.0, abs=1e-12)
    assert abs(wc[1]) == pytest.approx(D3, abs=1e-12)  # the offset keeps it off the axis


def test_puma560_generic_configuration_is_regular():
    robot = cached_robot("puma560")
    r = singularity(robot, [0.3, 0.2, 0.4, 0.5, 0.6, 0.7])
    assert not r.singular and r.rank == 6 and abs(r.determinant) > 1e-3
    assert r.lost_directions == () and r.null_space == ()
    assert r.classification.kinds == () and r.classification.nearest in (
        "wrist",
        "elbow",
        "shoulder",
    )


def test_puma560_det_is_the_closed_form_product():
    """|det J| = a2 |s5| |a3 s3 + d4 c3| |a2 c2 + a3 c23 - d4 s23| (wrist x elbow x shoulder),
    and the classifier's measures are those factors."""
    robot = cached_robot("puma560")
    for q in robot.random_configurations(20, np.random.default_rng(5)):
        _, t2, t3, _, t5, _ = q
        elbow = A3 * math.sin(t3) + D4 * math.cos(t3)
        shoulder = A2 * math.cos(t2) + A3 * math.cos(t2 + t3) - D4 * math.sin(t2 + t3)
        r = singularity(robot, q)
        closed = A2 * abs(math.sin(t5)) * abs(elbow) * abs(shoulder)
        assert abs(r.determinant) == pytest.approx(closed, rel=1e-9, abs=1e-15)
        m = {d.kind: d.measure for d in r.classification.details}
        assert abs(m["wrist"]) == pytest.approx(abs(math.sin(t5)), abs=1e-12)
        assert abs(m["elbow"]) == pytest.approx(abs(elbow), abs=1e-12)
        assert abs(m["shoulder"]) == pytest.approx(abs(shoulder), abs=1e-12)
        assert r.classification.factor == pytest.approx(A2, rel=1e-12)
        assert r.classification.factorization_error < 1e-12


def test_puma560_wrist_null_motion_turns_j4_against_j6():
    r = singularity(cached_robot("puma560"), [0, 0, 0, 0, 0, 0])
    (m,) = r.null_space
    s = 1 / math.sqrt(2)
    assert m.vector == pytest.approx([0, 0, 0, s, 0, -s], abs=1e-9)
    assert m.dominant == ("j4", "j6")
    J = r.jacobian
    assert np.linalg.norm(J @ m.vector) < 1e-12
    # the lost direction is orthogonal to every column
    assert np.linalg.norm(r.lost_directions[0].vector @ J) < 1e-12


@pytest.mark.parametrize("reference", REFERENCES)
def test_rank_and_det_do_not_depend_on_the_reference(reference):
    robot = cached_robot("puma560")
    q = [0.1, 0.2, PUMA_ELBOW_STRETCHED, 0.3, 0.4, 0.5]
    r = singularity(robot, q, reference=reference)
    assert r.rank == 5 and r.classification.kinds == ("elbow",)
    q2 = [0.3, 0.2, 0.4, 0.5, 0.6, 0.7]
    base = singularity(robot, q2).determinant
    assert abs(singularity(robot, q2, reference=reference).determinant) == pytest.approx(
        abs(base), rel=1e-10
    )


# --------------------------------------------------------------------------------------------
# ur5


def ur_shoulder_q2(q3: float, q4: float) -> float:
    """q2 putting the wrist point (where axes 5 and 6 meet) in the plane of axes 1 and 2.

    From the URDF at q1 = 0: the upper arm points along (c2, 0, -s2), the forearm along
    (c23, 0, -s23), and wrist_2 -> wrist_3 (0.09465) along (-s234, 0, -c234); axes 1 and 2
    span the plane x = 0, so x_w = a2 c2 + a3 c23 - d5 s234 = 0.
    """

    def x_w(q2: float) -> float:
        return UR_A2 * math.cos(q2) + UR_A3 * math.cos(q2 + q3) - UR_D5 * math.sin(q2 + q3 + q4)

    # x_w = A cos q2 + B sin q2 with A = x_w(0), B = x_w(pi/2)
    A, B = x_w(0.0), x_w(PI / 2)
    return math.atan2(A, -B)


UR_CASES = [
    ("wrist", [0.1, -1.2, 1.0, 0.4, 0.0, 0.5]),
    ("wrist", [-0.7, -0.5, -1.4, 1.1, PI, -0.3]),
    ("elbow", [0.1, -1.0, 0.0, 0.4, 0.7, 0.5]),
    ("elbow", [0.6, 0.4, PI, -0.9, -1.1, 0.2]),
    ("shoulder", [0.0, ur_shoulder_q2(PI / 2, 0.0), PI / 2, 0.0, PI / 2, 0.3]),
    ("shoulder", [0.9, ur_shoulder_q2(1.2, -0.6), 1.2, -0.6, 0.8, -1.0]),
]
UR_JOINTS = {
    "wrist": ("shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_3_joint"),
    "elbow": ("shoulder_lift_joint", "elbow_joint", "wrist_1_joint"),
    "shoulder": ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint"),
}


@pytest.mark.parametrize(("kind", "q"), UR_CASES)
def test_ur5_classified_at_known_singularities(kind, q):
    robot = cached_robot("ur5")
    r = singularity(robot, q)
    assert abs(r.determinant) < 1e-12 and r.rank == 5 and r.singular
    c = r.classification
    assert c.architecture == "parallel axes 2-3-4"
    assert c.kinds == (kind,)
    assert c.dependent_joints == UR_JOINTS[kind]
    assert all(not d.singular and d.normalised > 1e-3 for d in c.details if d.kind != kind)


def test_ur5_shoulder_wrist_point_in_the_axis_1_2_plane():
    robot = cached_robot("ur5")
    q = [0.0, ur_shoulder_q2(1.2, -0.6), 1.2, -0.6, 0.8, -1.0]
    # 1e-9, not 1e-12: the URDF writes pi/2 as 1.57079632679
    assert robot.frame_position(q, "wrist_3_link")[0] == pytest.approx(0.0, abs=1e-9)


def test_ur5_generic_configuration_is_regular():
    r = singularity(cached_robot("ur5"), [0.3, -1.1, 1.4, -0.5, 0.9, 0.2])
    assert not r.singular and r.rank == 6 and r.classification.kinds == ()


def test_ur5_det_is_the_closed_form_product():
    """|det J| = a2 a3 |s3| |s5| |a2 c2 + a3 c23 - d5 s234|."""
    robot = cached_robot("ur5")
    for q in robot.random_configurations(20, np.random.default_rng(7)):
        _, q2, q3, q4, q5, _ = q
        shoulder = UR_A2 * math.cos(q2) + UR_A3 * math.cos(q2 + q3) - UR_D5 * math.sin(q2 + q3 + q4)
        closed = UR_A2 * UR_A3 * abs(math.sin(q3) * math.sin(q5) * shoulder)
        r = singularity(robot, q)
        assert abs(r.determinant) == pytest.approx(closed, rel=1e-9, abs=1e-15)
        assert r.classification.factorization_error < 1e-12


# --------------------------------------------------------------------------------------------
# Not classified, edge cases, words, JSON


def test_classification_needs_a_6r_arm_and_a_frame_on_the_last_link():
    assert singularity(cached_robot("planar_3r"), [0, 0, 0]).classification is None
    puma = cached_robot("puma560")
    c = classify(puma, [0] * 6, "wrist_centre")
    assert c.architecture is None and "last joint" in c.note
    # the wrist centre frame moves with joint 3 only: always rank-deficient, not classified
    r = singularity(puma, [0.3, 0.2, 0.4, 0.5, 0.6, 0.7], frame="wrist_centre")
    assert r.rank == 3 and r.singular and r.classification.architecture is None


def test_task_rows_and_bad_arguments():
    assert task_rows("local_world_aligned", "x,y,rz") == ([0, 1, 5], ("vx", "vy", "wz"))
    assert task_rows("screw", ["x", "rz"]) == ([3, 2], ("sx", "wz"))
    robot = cached_robot("planar_3r")
    with pytest.raises(InvalidArgument, match="unknown task axis 'q'"):
        singularity(robot, [0, 0, 0], axes="x,q")
    with pytest.raises(InvalidArgument, match="twice"):
        singularity(robot, [0, 0, 0], axes="x,x")
    with pytest.raises(InvalidArgument, match="rtol"):
        singularity(robot, [0, 0, 0], rtol=-1)
    with pytest.raises(InvalidArgument, match="reference"):
        singularity(robot, [0, 0, 0], reference="body")


def test_rank_tolerance_is_configurable():
    robot = cached_robot("puma560")
    q = [0.3, 0.2, 0.4, 0.5, 1e-6, 0.7]  # 1e-6 rad from the wrist singularity
    assert not singularity(robot, q).singular
    r = singularity(robot, q, rtol=1e-4)
    assert r.singular and r.classification.kinds == ("wrist",)


def test_direction_words():
    labels = ("vx", "vy", "vz", "wx", "wy", "wz")
    assert direction_words(np.eye(6)[0], labels) == "no translation along +x"
    assert direction_words(-np.eye(6)[1], labels) == "no translation along -y"
    assert direction_words(np.eye(6)[5], labels) == "no rotation about z"
    s = 1 / math.sqrt(2)
    assert direction_words([s, 0, 0, 0, 0, s], labels) == "no motion along (0.71 vx + 0.71 wz)"
    assert direction_words([0.6, -0.8, 0, 0, 0, 0], labels) == (
        "no translation along (-0.80 y + 0.60 x)"
    )


def test_analyse_jacobian_zero_matrix():
    r = analyse_jacobian(np.zeros((2, 3)))
    assert r.rank == 0 and r.singular and len(r.lost_directions) == 2
    assert r.condition_number == math.inf and r.to_dict()["condition_number"] is None


def test_to_dict_has_the_cli_keys_and_is_json():
    r = singularity(cached_robot("puma560"), [0, 0, 0, 0, 0, 0])
    d = r.to_dict()
    assert {
        "rank",
        "singular",
        "singular_values",
        "manipulability",
        "manipulability_translation",
        "manipulability_rotation",
        "condition_number",
        "lost_directions",
        "null_space",
        "classification",
    } <= set(d)
    json.dumps(to_jsonable(d), allow_nan=False)
    assert d["classification"]["kinds"] == ["wrist"]
    assert d["lost_directions"][0]["text"].startswith("no ")


def test_report_matches_numpy_on_the_pinocchio_jacobian():
    robot = cached_robot("ur5")
    q = [0.3, -1.1, 1.4, -0.5, 0.9, 0.2]
    J = jacobian(robot, q)
    s = np.linalg.svd(J, compute_uv=False)
    r = singularity(robot, q)
    assert r.singular_values == pytest.approx(s, rel=1e-12)
    assert r.manipulability == pytest.approx(math.sqrt(np.linalg.det(J @ J.T)), rel=1e-9)
    assert r.manipulability_translation == pytest.approx(
        math.sqrt(np.linalg.det(J[:3] @ J[:3].T)), rel=1e-9
    )
    assert r.condition_number == pytest.approx(s[0] / s[-1], rel=1e-12)
    assert r.inverse_condition == pytest.approx(s[-1] / s[0], rel=1e-12)
    assert r.distance_to_singularity == pytest.approx(s[-1], rel=1e-12)


def test_kinova_spherical_wrist_with_axis_3_against_axis_2():
    """A third 6R arm, whose axis 3 points against axis 2: det J still equals the product of
    the three measures (the classifier's own check against Pinocchio's det J)."""
    robot = cached_robot("kinova")
    for q in robot.random_configurations(10, np.random.default_rng(11)):
        c = singularity(robot, q).classification
        assert c.architecture == "spherical wrist"
        assert c.factorization_error < 1e-9


# --------------------------------------------------------------------------------------------
# t3_wrist (exercise 6.4): a three-roll wrist, successive axes inclined at alpha = 60 deg


T3_ALPHA = math.radians(60)


def _t3_axes(t1: float, t2: float) -> np.ndarray:
    """(3, 3) columns w1, w2, w3: w1 = z, w2 = Rz(t1) Rx(a) z, w3 = Rz(t1) Rx(a) Rz(t2) Rx(a) z."""

    def rz(t):
        c, s = math.cos(t), math.sin(t)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])

    def rx(t):
        c, s = math.cos(t), math.sin(t)
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])

    z = np.array([0.0, 0.0, 1.0])
    R1 = rz(t1) @ rx(T3_ALPHA)
    return np.column_stack([z, R1 @ z, R1 @ rz(t2) @ rx(T3_ALPHA) @ z])


def test_t3_wrist_jacobian_in_closed_form():
    """The three axes meet at the origin: the angular rows are the axes w_i, the tool point p
    (0.1 along the last axis) moves with w_i x p; det of the angular part is
    w1 . (w2 x w3) = sin(alpha)^2 sin(theta2)."""
    robot = cached_robot("t3_wrist")
    for t in np.random.default_rng(5).uniform(-math.pi, math.pi, (10, 3)):
        W = _t3_axes(t[0], t[1])
        J = jacobian(robot, t)
        p = robot.frame_position(t)
        assert np.allclose(J[3:], W, atol=1e-12)
        assert np.allclose(J[:3], np.cross(W.T, p).T, atol=1e-12)
        assert np.allclose(p, 0.1 * W[:, 2], atol=1e-12)
        det = np.linalg.det(J[3:])
        assert det == pytest.approx(math.sin(T3_ALPHA) ** 2 * math.sin(t[1]), abs=1e-12)


@pytest.mark.parametrize("t2", [0.0, math.pi, -math.pi])
def test_t3_wrist_is_singular_where_its_axes_are_coplanar(t2):
    """theta2 = 0 or pi puts the three axes in one plane (at pi, axes 1 and 3 coincide): the
    orientation loses the direction normal to that plane."""
    robot = cached_robot("t3_wrist")
    q = [0.4, t2, -0.7]
    r = singularity(robot, q, axes="rx,ry,rz")
    assert r.singular and r.rank == 2
    W = _t3_axes(0.4, t2)
    normal = np.cross(W[:, 0], W[:, 1])
    normal /= np.linalg.norm(normal)
    assert abs(abs(r.lost_directions[0].vector @ normal) - 1) < 1e-9
    assert abs(np.linalg.det(W)) < 1e-12
    regular = singularity(robot, [0.4, 0.5, -0.7], axes="rx,ry,rz")
    assert not regular.singular
