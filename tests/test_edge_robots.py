"""Robots at the edges: one moving joint (Pinocchio returns (6,) instead of (6, 1) Jacobians),
and every analysis on them, checked against the closed form of a 1 m pendulum."""

from __future__ import annotations

import math

import numpy as np
import pytest

import robojac
from robojac.cli import main

ONE_JOINT = """<robot name="pendulum">
  <link name="base"/><link name="arm"/><link name="tool"/>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="t" type="fixed"><parent link="arm"/><child link="tool"/>
    <origin xyz="1 0 0"/></joint>
</robot>"""


@pytest.fixture(scope="module")
def pendulum() -> robojac.Robot:
    return robojac.load(ONE_JOINT)


@pytest.mark.parametrize("theta", [0.0, 0.3, -0.9])
def test_one_joint_jacobian_is_the_pendulum_closed_form(pendulum, theta):
    J = robojac.jacobian(pendulum, [theta])
    assert J.shape == (6, 1)
    np.testing.assert_allclose(J[:, 0], [-math.sin(theta), math.cos(theta), 0, 0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(
        robojac.screw_jacobian(pendulum, [theta]),
        robojac.jacobian(pendulum, [theta], reference="screw"),
        atol=1e-12,
    )
    dJ = robojac.jacobian_time_variation(pendulum, [theta], [1.0])
    np.testing.assert_allclose(dJ[:2, 0], [-math.cos(theta), -math.sin(theta)], atol=1e-12)


def test_one_joint_analyses(pendulum, tmp_path):
    report = robojac.singularity(pendulum, [0.2], axes=["x", "y"])
    assert report.rank == 1
    # a pendulum is planar: its task is the tip's position in its plane, |J| = |v| = 1
    result = robojac.sweep(pendulum, samples=20, seed=0)
    assert result.rows == ("vx", "vy") and result.plane is not None
    np.testing.assert_allclose(result.manipulability, 1.0, rtol=1e-9)
    result = robojac.sweep(pendulum, samples=20, seed=0, axes="all")
    np.testing.assert_allclose(result.manipulability, 1.0 * np.sqrt(2), rtol=1e-9)  # |(v; w)|
    assert robojac.audit(pendulum, samples=3).ok
    assert main(["report", one_joint_file(tmp_path), "-o", str(tmp_path / "rep")]) == 0
    assert (tmp_path / "rep" / "index.html").stat().st_size > 1000


def one_joint_file(tmp_path) -> str:
    path = tmp_path / "pendulum.urdf"
    path.write_text(ONE_JOINT)
    return str(path)


def test_floating_base_columns_are_the_base_twist_and_errors_follow_them():
    # the free-flyer's columns are Pinocchio's tangent (base-frame) velocities; an error in
    # "root_joint.x" moves the base along its own x axis, which after a quarter turn about z is
    # world y, and the Monte Carlo check through the true kinematics agrees with first order
    robot = robojac.load("ur5", floating_base=True)
    q = robot.as_array({"root_joint.rz": math.pi / 2})
    J = robojac.jacobian(robot, q)
    np.testing.assert_allclose(J[:3, 0], [0, 1, 0], atol=1e-12)
    errors = np.zeros(robot.dof)
    errors[0] = 0.01
    report = robojac.propagate_errors(robot, q, errors, monte_carlo=50, seed=0)
    np.testing.assert_allclose(report.worst_case[:3], [0, 0.01, 0], atol=1e-12)
    assert report.monte_carlo.relative_deviation < 1e-9
