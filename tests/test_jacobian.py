"""Pinocchio frame Jacobians (robojac.jacobian): the chapter's own numbers, closed forms,
finite differences on the manifold, the relations between references, and the time derivative.

Where the chapter's printed formula or number disagrees with exact computation, the test asserts
the exact value and says so in a comment; docs/errata.md lists the misprints.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
from conftest import BOOK_ROBOTS, CONTINUOUS, ERD_ARMS, MIMIC, cached_robot
from hypothesis import given, settings
from hypothesis import strategies as st

import robojac
from robojac.exceptions import InvalidArgument
from robojac.jacobian import (
    REFERENCES,
    ROW_LABELS,
    all_references,
    check_reference,
    jacobian,
    jacobian_time_variation,
    numerical_all_references,
    numerical_jacobian,
    twist_to_screw,
)
from robojac.screws import transform_frame_to_world

PI = math.pi
L1, L2, L3 = 2.0, 1.0, 1.0  # planar_3r link lengths (section 6.3: l1 = 2, l2 = l3 = 1)
angles = st.floats(-PI, PI, allow_nan=False)


def xy_rows(q):
    """(vx, vy) rows of planar_3r's tool Jacobian: the chapter's J of section 6.1."""
    return jacobian(cached_robot("planar_3r"), q, reference="local_world_aligned")[:2]


def newton_rows(q):
    """(vx, vy, wz) rows: the chapter's J(theta) of the Newton example (x, y, Phi)."""
    return jacobian(cached_robot("planar_3r"), q, reference="local_world_aligned")[[0, 1, 5]]


def planar_fk(t):
    t1, t2, t3 = t
    return np.array(
        [
            L1 * math.cos(t1) + L2 * math.cos(t1 + t2) + L3 * math.cos(t1 + t2 + t3),
            L1 * math.sin(t1) + L2 * math.sin(t1 + t2) + L3 * math.sin(t1 + t2 + t3),
            t1 + t2 + t3,
        ]
    )


# -- the chapter's numbers (sections 6.1-6.3) ---------------------------------------------------


def test_planar_3r_home_is_singular_with_the_chapters_rows():
    # 6.2: J(0, 0, 0) = [[0, 0, 0], [l1 + l2 + l3, l2 + l3, l3]]: rank 1, singular
    J = xy_rows([0, 0, 0])
    np.testing.assert_allclose(J, [[0, 0, 0], [4, 2, 1]], atol=1e-15)
    assert np.linalg.matrix_rank(J, tol=1e-9) == 1
    # 6.2: an error of 0.1 rad in theta2 gives dy = 0.1 (l2 + l3) and no x error
    np.testing.assert_allclose(J @ [0, 0.1, 0], [0, 0.1 * (L2 + L3)], atol=1e-15)


def test_planar_3r_at_0_pi2_0_has_full_rank():
    # 6.2: J(0, pi/2, 0) = [[-l2 - l3, -l2 - l3, -l3], [l1, 0, 0]]
    J = xy_rows([0, PI / 2, 0])
    np.testing.assert_allclose(J, [[-2, -2, -1], [2, 0, 0]], atol=1e-15)
    assert np.linalg.matrix_rank(J, tol=1e-9) == 2
    np.testing.assert_allclose(J @ [0, 0.1, 0], [-0.1 * (L2 + L3), 0], atol=1e-15)


def test_newton_example_jacobian_at_theta0_matches_the_print():
    # 6.3: J(theta0) at theta0 = (pi/3, pi/6, pi/6), printed to 4 decimals (correct as printed)
    printed = [[-3.5981, -1.8660, -0.8660], [0.5000, -0.5000, -0.5000], [1, 1, 1]]
    np.testing.assert_allclose(newton_rows([PI / 3, PI / 6, PI / 6]), printed, atol=5e-5)


def test_newton_example_first_step_matches_the_print():
    # 6.3: f(theta0) = (0, 0.5981, 0) for the target (0.5, 3.0, 2pi/3); h0 = (0.5981, -1.6340,
    # 1.0359) and theta1 = (0.4491, 2.1576, -0.5123) to four decimals
    theta0 = np.array([PI / 3, PI / 6, PI / 6])
    f = planar_fk(theta0) - [0.5, 3.0, 2 * PI / 3]
    np.testing.assert_allclose(f, [0, 0.5981, 0], atol=5e-5)
    h = np.linalg.solve(newton_rows(theta0), f)
    np.testing.assert_allclose(h, [0.5981, -1.6340, 1.0359], atol=5e-5)
    np.testing.assert_allclose(theta0 - h, [0.4491, 2.1576, -0.5123], atol=5e-5)


def test_newton_example_jacobian_at_theta1_exact_values():
    # 6.3 prints J(theta1) = [[2.2441, -1.3758, -0.8660], [0.4413, -1.4603, -0.5000], [1, 1, 1]].
    # ERRATUM (docs/errata.md): exact computation gives J11 = -2.2441 (sign lost) and
    # J22 = -1.3603 (digit misprinted), at the printed theta1 and at the exact one alike.
    exact = [[-2.2441, -1.3758, -0.8660], [0.4413, -1.3603, -0.5000], [1, 1, 1]]
    np.testing.assert_allclose(newton_rows([0.4491, 2.1576, -0.5123]), exact, atol=1e-4)
    theta0 = np.array([PI / 3, PI / 6, PI / 6])
    f = planar_fk(theta0) - [0.5, 3.0, 2 * PI / 3]
    theta1 = theta0 - np.linalg.solve(newton_rows(theta0), f)
    np.testing.assert_allclose(newton_rows(theta1), exact, atol=1e-4)


def test_newton_example_iterates_with_robojacs_jacobian():
    # 6.3's Newton-Raphson run with robojac's Jacobian equals the run with the closed-form J
    # (the chapter's formula with its signs corrected) step by step, and converges.
    # ERRATUM (docs/errata.md): the printed h(1) = (-0.1606, 0.5493, -0.3887) and theta(3) =
    # (0.6789, 1.4106, 0.0049) do not follow from the previous printed iterate; exact Newton
    # steps give h(1) = (-0.2010, 0.6586, -0.4576) and theta(3) = (0.6987, 1.4345, -0.0387).
    target = np.array([0.5, 3.0, 2 * PI / 3])

    def closed_form(t):
        t1, t12, t123 = t[0], t[0] + t[1], t[0] + t[1] + t[2]
        return np.array(
            [
                [
                    -2 * math.sin(t1) - math.sin(t12) - math.sin(t123),
                    -math.sin(t12) - math.sin(t123),
                    -math.sin(t123),
                ],
                [
                    2 * math.cos(t1) + math.cos(t12) + math.cos(t123),
                    math.cos(t12) + math.cos(t123),
                    math.cos(t123),
                ],
                [1.0, 1.0, 1.0],
            ]
        )

    theta = np.array([PI / 3, PI / 6, PI / 6])
    steps = []
    for _ in range(6):
        f = planar_fk(theta) - target
        np.testing.assert_allclose(newton_rows(theta), closed_form(theta), atol=1e-12)
        h = np.linalg.solve(newton_rows(theta), f)
        steps.append(h)
        theta = theta - h
    np.testing.assert_allclose(planar_fk(theta), target, atol=1e-12)
    np.testing.assert_allclose(steps[1], [-0.2010, 0.6586, -0.4576], atol=1e-4)
    assert abs(steps[1][0] - (-0.1606)) > 0.04  # the printed h(1) is not a Newton step
    # the printed theta(4) = (0.6984, 1.4329, -0.0369) is close to the exact root
    np.testing.assert_allclose(theta, [0.6984, 1.4329, -0.0369], atol=1.5e-3)


@given(t1=angles, t2=angles, t3=angles)
@settings(max_examples=40, deadline=None)
def test_section_6_1_partial_derivatives_exact_signs(t1, t2, t3):
    # 6.1 (repeated in 6.4) prints dx/dtheta2 = l2 sin(t1+t2) - l3 sin(t1+t2+t3) and
    # dx/dtheta3 = l3 sin(t1+t2+t3). ERRATUM: both lost a minus sign; differentiating
    # x = l1 c1 + l2 c12 + l3 c123 gives the values below (and the Newton example's printed
    # J13 = sin(t1+t2+t3) should be -sin(t1+t2+t3) too).
    s12, s123 = math.sin(t1 + t2), math.sin(t1 + t2 + t3)
    c12, c123 = math.cos(t1 + t2), math.cos(t1 + t2 + t3)
    exact = np.array(
        [
            [-L1 * math.sin(t1) - L2 * s12 - L3 * s123, -L2 * s12 - L3 * s123, -L3 * s123],
            [L1 * math.cos(t1) + L2 * c12 + L3 * c123, L2 * c12 + L3 * c123, L3 * c123],
        ]
    )
    np.testing.assert_allclose(xy_rows([t1, t2, t3]), exact, atol=1e-12)
    # and independently of both: central differences of the chapter's x(theta), y(theta)
    h = 1e-6
    fd = np.column_stack(
        [
            (planar_fk(np.add([t1, t2, t3], h * e)) - planar_fk(np.add([t1, t2, t3], -h * e)))[:2]
            / (2 * h)
            for e in np.eye(3)
        ]
    )
    np.testing.assert_allclose(exact, fd, atol=1e-8)


@given(t1=angles, t2=angles, t3=angles)
@settings(max_examples=40, deadline=None)
def test_torus_3r_exercise_6_1_jacobian_and_its_determinant(t1, t2, t3):
    # P = (rho c1, rho s1, -(l2 s2 + l3 s23)), rho = l1 + l2 c2 + l3 c23 (robots/README.md)
    l1, l2, l3 = 3.0, 1.5, 1.0
    s1, c1 = math.sin(t1), math.cos(t1)
    a = l2 * math.sin(t2) + l3 * math.sin(t2 + t3)
    b = l2 * math.cos(t2) + l3 * math.cos(t2 + t3)
    rho = l1 + b
    by_hand = np.array(
        [
            [-rho * s1, -a * c1, -l3 * math.sin(t2 + t3) * c1],
            [rho * c1, -a * s1, -l3 * math.sin(t2 + t3) * s1],
            [0.0, -b, -l3 * math.cos(t2 + t3)],
        ]
    )
    J = jacobian(cached_robot("torus_3r"), [t1, t2, t3], reference="local_world_aligned")[:3]
    np.testing.assert_allclose(J, by_hand, atol=1e-12)
    # exercise 6.1(iii): det J = rho l2 l3 sin(t3): singular on the tori t3 = 0, pi and on rho = 0
    np.testing.assert_allclose(np.linalg.det(J), rho * l2 * l3 * math.sin(t3), atol=1e-10)


# -- finite differences on the manifold --------------------------------------------------------

FD_ROBOTS = (*BOOK_ROBOTS, *ERD_ARMS, "double_pendulum_continuous", CONTINUOUS, MIMIC)


@pytest.mark.parametrize("floating", [False, True])
@pytest.mark.parametrize("name", FD_ROBOTS)
def test_jacobian_equals_finite_differences_in_every_reference(name, floating):
    robot = cached_robot(name, floating)
    for q in robot.random_configurations(2, 21):
        for ref in REFERENCES:
            J = jacobian(robot, q, reference=ref)
            N = numerical_jacobian(robot, q, reference=ref)
            np.testing.assert_allclose(J, N, atol=1e-6, err_msg=f"{name} {ref}")


@pytest.mark.parametrize(("name", "floating"), [("ur5", False), ("ur5", True), (MIMIC, True)])
def test_numerical_all_references_is_numerical_jacobian_in_each_reference(name, floating):
    # one set of perturbed poses for all four references: bitwise what numerical_jacobian gives
    robot = cached_robot(name, floating)
    frames = (None, robot.frame_names[len(robot.frame_names) // 2])
    for q in robot.random_configurations(2, 5):
        for frame in frames:
            for eps in (1e-6, 1e-5):
                N = numerical_all_references(robot, q, frame, eps)
                assert set(N) == set(REFERENCES)
                for ref in REFERENCES:
                    expected = numerical_jacobian(robot, q, frame, ref, eps=eps)
                    np.testing.assert_array_equal(N[ref], expected, err_msg=f"{name} {ref}")
                np.testing.assert_array_equal(N["screw"], twist_to_screw(N["world"]))


@pytest.mark.parametrize("name", ["puma560", "ur5", CONTINUOUS, MIMIC])
def test_local_world_aligned_equals_differences_of_numpy_kinematics(name):
    # finite differences of robojac's own numpy forward kinematics: no Pinocchio involved
    robot = cached_robot(name)
    q = robot.random_configuration(4)
    h = 1e-6
    T0 = transform_frame_to_world(robot, q)
    J = np.zeros((6, robot.dof))
    for k in range(robot.dof):
        Tp = transform_frame_to_world(robot, q + h * np.eye(robot.dof)[k])
        Tm = transform_frame_to_world(robot, q - h * np.eye(robot.dof)[k])
        J[:3, k] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        W = (Tp[:3, :3] - Tm[:3, :3]) @ T0[:3, :3].T / (2 * h)  # [omega], to first order
        J[3:, k] = [W[2, 1], W[0, 2], W[1, 0]]
    np.testing.assert_allclose(jacobian(robot, q), J, atol=1e-7)


# -- relations between the references ------------------------------------------------------------


@pytest.mark.parametrize("name", ["puma560", "ur5", MIMIC])
def test_references_are_related_by_the_frame_pose(name):
    robot = cached_robot(name)
    q = robot.random_configuration(9)
    J = all_references(robot, q)
    T = robot.transform_frame_to_world(q)
    R, p = T.rotation, T.translation
    Z = np.zeros((3, 3))
    Rb = np.block([[R, Z], [Z, R]])
    # LOCAL_WORLD_ALIGNED = LOCAL rotated to world axes
    np.testing.assert_allclose(J["local_world_aligned"], Rb @ J["local"], atol=1e-12)
    # WORLD: velocity of the point at the world origin: v_o = v_p - omega x p
    v_o = J["local_world_aligned"][:3] - np.cross(J["local_world_aligned"][3:].T, p).T
    np.testing.assert_allclose(J["world"][:3], v_o, atol=1e-12)
    np.testing.assert_allclose(J["world"][3:], J["local_world_aligned"][3:], atol=1e-12)
    # SCREW is WORLD with the rows in the book's (omega; s) order
    np.testing.assert_allclose(J["screw"], np.vstack([J["world"][3:], J["world"][:3]]))
    for ref in REFERENCES:
        np.testing.assert_array_equal(jacobian(robot, q, reference=ref), J[ref])


def test_twist_to_screw_is_an_involution_on_batches():
    A = np.arange(2 * 6 * 3, dtype=float).reshape(2, 6, 3)
    np.testing.assert_array_equal(twist_to_screw(twist_to_screw(A)), A)
    np.testing.assert_array_equal(twist_to_screw(A)[:, :3], A[:, 3:])


def test_row_labels_and_reference_names():
    assert ROW_LABELS["screw"] == ("wx", "wy", "wz", "sx", "sy", "sz")
    assert ROW_LABELS["world"][:3] == ("vx", "vy", "vz")
    assert check_reference("WORLD") == "world"
    assert check_reference("local-world-aligned") == "local_world_aligned"
    with pytest.raises(InvalidArgument, match="use one of: world, local"):
        check_reference("global")


def test_mimic_leader_column_includes_its_follower():
    robot = cached_robot(MIMIC)
    q = [0.4, 0.2, 0.01]
    data = robot.model.createData()
    qp = robot.to_pinocchio(q)
    pin.computeJointJacobians(robot.model, data, qp)
    pin.updateFramePlacements(robot.model, data)
    Jp = pin.getFrameJacobian(robot.model, data, robot.frame_id(), pin.LOCAL_WORLD_ALIGNED)
    j1, j3 = robot.joint("j1"), robot.joint("j3")
    expected = Jp[:, j1.idx_v] + 0.5 * Jp[:, j3.idx_v]  # <mimic multiplier="0.5">
    np.testing.assert_allclose(jacobian(robot, q)[:, 0], expected, atol=1e-15)


def test_call_order_and_stale_data_are_not_the_users_problem():
    robot = robojac.load("puma560")
    fresh = robojac.load("puma560")
    qa, qb = robot.random_configurations(2, 5)
    robot.update(qb, jacobians=False)  # kinematics without Jacobians at another q
    Ja = jacobian(robot, qa)
    robot.transform_frame_to_world(qb)
    np.testing.assert_array_equal(jacobian(robot, qa), Ja)
    np.testing.assert_allclose(Ja, jacobian(fresh, qa), atol=0)
    named = jacobian(robot, {"j2": PI / 2, "j5": 0.3})
    np.testing.assert_array_equal(named, jacobian(robot, [0, PI / 2, 0, 0, 0.3, 0]))


# -- the time derivative ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "name,floating",
    [
        ("ur5", False),
        ("ur5", True),
        (CONTINUOUS, False),
        ("double_pendulum_continuous", False),
        ("kinova", False),
        (MIMIC, False),
    ],
)
def test_time_variation_equals_differences_along_a_joint_velocity(name, floating):
    # dJ/dt along q(t) = q (+) t dq, moved on the manifold with pin.integrate so that continuous
    # joints and the free-flyer move along their tangent
    robot = cached_robot(name, floating)
    rng = np.random.default_rng(3)
    q = robot.random_configuration(8)
    dq = rng.normal(size=robot.dof)
    q0 = robot.to_pinocchio(q)
    v = robot.velocity_map @ dq
    h = 1e-5

    def at(t):
        return robot.from_pinocchio(pin.integrate(robot.model, q0, t * v))

    for ref in REFERENCES:
        fd = (jacobian(robot, at(h), reference=ref) - jacobian(robot, at(-h), reference=ref)) / (
            2 * h
        )
        dJ = jacobian_time_variation(robot, q, dq, reference=ref)
        assert np.abs(fd).max() > 1e-3  # not vacuous
        np.testing.assert_allclose(dJ, fd, atol=1e-6, err_msg=ref)


def test_time_variation_rejects_a_wrong_velocity_length():
    robot = cached_robot("planar_3r")
    with pytest.raises(InvalidArgument, match="expected 3 numbers, got 2"):
        jacobian_time_variation(robot, [0, 0, 0], [1, 2])


# -- the flat API ---------------------------------------------------------------------------------


def test_flat_jacobian_survives_an_import_of_the_submodule():
    # robojac.jacobian and robojac.audit are modules and functions: importing a submodule must
    # not replace the flat function (it did while robojac/__init__.py imported lazily)
    code = (
        "import robojac\n"
        "import robojac.jacobian\n"
        "robot = robojac.load('planar_3r')\n"
        "robojac.audit(robot, samples=0)\n"  # imports robojac.jacobian as a dependency
        "robojac.jacobian(robot, [0, 0, 0])\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
