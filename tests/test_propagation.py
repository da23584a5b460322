"""`robojac.propagate_errors`: the chapter's examples of section 6.2, closed-form covariances of
the planar arm, exact box maxima against brute force, and first order against the true forward
kinematics (the gap must shrink like the square of the joint errors)."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from conftest import cached_robot
from hypothesis import given, settings
from hypothesis import strategies as st

from robojac._io import to_jsonable
from robojac.exceptions import InvalidArgument
from robojac.jacobian import jacobian
from robojac.propagation import joint_error_effect, propagate_errors

PI = math.pi
L1, L2, L3 = 2.0, 1.0, 1.0  # planar_3r


def planar_xy(q):
    """The chapter's kinematic equations of the planar arm's end point."""
    t1, t2, t3 = q
    return np.array(
        [
            L1 * math.cos(t1) + L2 * math.cos(t1 + t2) + L3 * math.cos(t1 + t2 + t3),
            L1 * math.sin(t1) + L2 * math.sin(t1 + t2) + L3 * math.sin(t1 + t2 + t3),
        ]
    )


# --------------------------------------------------------------------------------------------
# Section 6.2


def test_home_error_in_theta2_gives_y_error_and_no_x_error():
    robot = cached_robot("planar_3r")
    effect = joint_error_effect(robot, [0, 0, 0], [0, 0.1, 0])
    # first order: dy = 0.1 (l2 + l3) = 0.2, dx = 0; the angle turns by 0.1
    assert effect.first_order == pytest.approx([0, 0.1 * (L2 + L3), 0, 0, 0, 0.1], abs=1e-14)
    # the true end point, from the chapter's equations
    true_xy = planar_xy([0, 0.1, 0]) - planar_xy([0, 0, 0])
    assert effect.true[:2] == pytest.approx(true_xy, abs=1e-14)
    assert effect.true[5] == pytest.approx(0.1, abs=1e-14)
    # second order: |dx| = (l2 + l3)(1 - cos 0.1) <= (l2 + l3) 0.1^2 / 2
    assert abs(effect.difference[0]) <= (L2 + L3) * 0.1**2 / 2
    assert abs(effect.difference[1]) <= (L2 + L3) * 0.1**3 / 6


def test_bent_error_in_theta2_gives_x_error_and_no_y_error():
    robot = cached_robot("planar_3r")
    q = [0, PI / 2, 0]
    effect = joint_error_effect(robot, q, [0, 0.1, 0])
    assert effect.first_order[:2] == pytest.approx([-0.1 * (L2 + L3), 0.0], abs=1e-14)
    true_xy = planar_xy([0, PI / 2 + 0.1, 0]) - planar_xy(q)
    assert effect.true[:2] == pytest.approx(true_xy, abs=1e-14)
    assert np.max(np.abs(effect.difference[:2])) <= (L2 + L3) * 0.1**2 / 2


def test_bound_report_reproduces_the_chapter():
    robot = cached_robot("planar_3r")
    r = propagate_errors(robot, [0, 0, 0], [0, 0.1, 0], kind="bound", monte_carlo=200)
    # planar_3r is planar: its task is the chapter's (x, y, Phi), rows dx dy drz
    assert r.labels == ("dx", "dy", "drz") and r.plane is not None
    # |J| e with J(0,0,0) = [[0,0,0],[4,2,1]] (+ the angle row [1,1,1])
    assert r.worst_case == pytest.approx([0, 0.2, 0.1], abs=1e-14)
    full = propagate_errors(robot, [0, 0, 0], [0, 0.1, 0], monte_carlo=0, axes="all")
    assert full.worst_case == pytest.approx([0, 0.2, 0, 0, 0, 0.1], abs=1e-14)
    assert full.plane is None and full.position_error == pytest.approx(0.2, abs=1e-14)
    assert r.position_error == pytest.approx(0.2, abs=1e-14)
    assert r.orientation_error == pytest.approx(0.1, abs=1e-14)
    assert r.most_influential_position == "j2"
    # first order says no x error; the true kinematics has one of second order
    mc = r.monte_carlo
    assert 0 < mc.worst_case_excess[0] <= (L2 + L3) * 0.1**2 / 2
    bent = propagate_errors(robot, [0, PI / 2, 0], [0, 0.1, 0], monte_carlo=0)
    assert bent.worst_case[:2] == pytest.approx([0.1 * (L2 + L3), 0.0], abs=1e-14)
    assert bent.monte_carlo is None


# --------------------------------------------------------------------------------------------
# Bounds: per-axis stack-up and the exact box maximum


def test_box_maximum_equals_brute_force_over_the_vertices():
    robot = cached_robot("ur5")
    q = [0.3, -1.1, 1.4, -0.5, 0.9, 0.2]
    e = np.array([1e-3, 2e-3, 1.5e-3, 1e-3, 3e-3, 0.5e-3])
    r = propagate_errors(robot, q, e, monte_carlo=0)
    J = jacobian(robot, q)
    vertices = np.array(list(itertools.product([-1, 1], repeat=6))) * e
    assert r.position_error == pytest.approx(
        np.max(np.linalg.norm(vertices @ J[:3].T, axis=1)), rel=1e-12
    )
    assert r.orientation_error == pytest.approx(
        np.max(np.linalg.norm(vertices @ J[3:].T, axis=1)), rel=1e-12
    )
    assert np.linalg.norm(J[:3] @ r.worst_position_joint_errors) == pytest.approx(
        r.position_error, rel=1e-12
    )
    assert r.worst_case == pytest.approx(np.abs(J) @ e, rel=1e-12)
    # the norm of the box image is below the stack-up of the per-joint contributions
    assert r.position_error <= sum(s.position for s in r.sensitivity) + 1e-15


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**31),
    scale=st.floats(1e-4, 1e-2),
)
def test_true_deviations_stay_within_the_first_order_box_up_to_second_order(seed, scale):
    robot = cached_robot("puma560")
    q = robot.random_configuration(np.random.default_rng(seed))
    r = propagate_errors(robot, q, scale, monte_carlo=50, seed=seed)
    mc = r.monte_carlo
    # true max |dp| over samples <= first-order box maximum + O(scale^2)
    reach = 1.5  # [m] an upper bound of the puma's lever arms
    assert mc.position_error <= r.position_error + reach * (6 * scale) ** 2
    assert np.all(mc.worst_case_excess[:3] <= reach * (6 * scale) ** 2)


# --------------------------------------------------------------------------------------------
# Standard deviations: covariance, ellipsoids, sensitivity


def test_sigma_covariance_and_ellipsoid_closed_form():
    robot = cached_robot("planar_3r")
    sigma = 0.01
    r = propagate_errors(robot, [0, PI / 2, 0], sigma, kind="sigma", monte_carlo=0)
    # J_xy(0, pi/2, 0) = [[-2, -2, -1], [2, 0, 0]]: J J^T = [[9, -4], [-4, 4]]
    C = r.covariance  # the planar task (x, y, rz)
    assert C.shape == (3, 3)
    assert C[:2, :2] == pytest.approx(sigma**2 * np.array([[9, -4], [-4, 4]]), abs=1e-16)
    assert C[2, 2] == pytest.approx(3 * sigma**2, abs=1e-16)  # angle row [1, 1, 1]
    assert C[0, 2] == pytest.approx(-5 * sigma**2, abs=1e-16)
    full = propagate_errors(robot, [0, PI / 2, 0], sigma, kind="sigma", monte_carlo=0, axes="all")
    assert full.covariance[5, 5] == pytest.approx(3 * sigma**2, abs=1e-16)
    assert full.covariance[0, 5] == pytest.approx(-5 * sigma**2, abs=1e-16)
    assert full.ellipsoid_position.semi_axes[2] == pytest.approx(0.0, abs=1e-12)
    assert r.position_error == pytest.approx(sigma * math.sqrt(13), rel=1e-12)
    assert r.orientation_error == pytest.approx(sigma * math.sqrt(3), rel=1e-12)
    # eigenvalues of [[9, -4], [-4, 4]]: (13 +- sqrt(89)) / 2
    big, small = (13 + math.sqrt(89)) / 2, (13 - math.sqrt(89)) / 2
    ell = r.ellipsoid_position
    assert ell.semi_axes == pytest.approx(sigma * np.sqrt([big, small]), abs=1e-12)
    assert ell.axes.shape == (3, 2) and ell.scale_95 == pytest.approx(2.4477468306808)
    major = ell.axes[:, 0]  # in world axes, in the xy plane
    assert major[2] == 0.0
    M = np.array([[9, -4], [-4, 4.0]])
    assert M @ major[:2] == pytest.approx(big * major[:2], abs=1e-9)
    assert r.ellipsoid_orientation.semi_axes == pytest.approx([sigma * math.sqrt(3)], abs=1e-12)
    assert r.ellipsoid_orientation.axes[:, 0].tolist() == [0.0, 0.0, 1.0]
    # variance shares: column norms^2 = 8, 4, 1 (of 13)
    shares = [s.position_share for s in r.sensitivity]
    assert shares == pytest.approx([8 / 13, 4 / 13, 1 / 13], rel=1e-12)
    assert r.most_influential_position == "j1"


def test_sigma_monte_carlo_covariance_agrees():
    robot = cached_robot("ur5")
    q = [0.3, -1.1, 1.4, -0.5, 0.9, 0.2]
    r = propagate_errors(robot, q, 1e-3, kind="sigma", monte_carlo=4000, seed=3)
    mc = r.monte_carlo
    # sampling error of a covariance from N samples is about sqrt(2 / N) = 2 %
    assert mc.covariance_relative_error < 0.08
    assert mc.position_error == pytest.approx(r.position_error, rel=0.05)
    assert mc.orientation_error == pytest.approx(r.orientation_error, rel=0.05)


# --------------------------------------------------------------------------------------------
# First order against the true forward kinematics: second order


@pytest.mark.parametrize("name", ["puma560", "ur5", "planar_3r"])
def test_first_order_gap_scales_like_eps_squared(name):
    robot = cached_robot(name)
    q = robot.random_configuration(np.random.default_rng(4))
    gaps = {}
    for eps in (1e-2, 1e-3):
        r = propagate_errors(robot, q, eps, monte_carlo=100, seed=9)
        gaps[eps] = (r.monte_carlo.max_position_deviation, r.monte_carlo.max_orientation_deviation)
    # same seed: the same normalised samples, scaled by eps; the gap goes like eps^2
    ratio_p = gaps[1e-2][0] / gaps[1e-3][0]
    assert 80 < ratio_p < 120
    if gaps[1e-3][1] > 1e-15:
        assert 80 < gaps[1e-2][1] / gaps[1e-3][1] < 120


def test_first_order_gap_through_an_independent_forward_kinematics():
    """The same law with the pose taken straight from `transform_frame_to_world`."""
    import pinocchio as pin

    robot = cached_robot("puma560")
    q = np.array([0.3, 0.2, 0.4, 0.5, 0.6, 0.7])
    J = jacobian(robot, q)
    T0 = robot.transform_frame_to_world(q)
    d = np.random.default_rng(1).uniform(-1, 1, 6)
    gaps = []
    for eps in (1e-2, 1e-3, 1e-4):
        T = robot.transform_frame_to_world(q + eps * d)
        true = np.concatenate(
            [T.translation - T0.translation, pin.log3(T.rotation @ T0.rotation.T)]
        )
        gap = np.linalg.norm(true - J @ (eps * d))
        effect = joint_error_effect(robot, q, eps * d)
        assert effect.true == pytest.approx(true, abs=1e-15)
        gaps.append(gap)
    assert 80 < gaps[0] / gaps[1] < 120 and 80 < gaps[1] / gaps[2] < 120


def test_relative_deviation_shrinks_linearly():
    robot = cached_robot("puma560")
    q = [0.3, 0.2, 0.4, 0.5, 0.6, 0.7]
    a = propagate_errors(robot, q, 1e-2, monte_carlo=100).monte_carlo.relative_deviation
    b = propagate_errors(robot, q, 1e-3, monte_carlo=100).monte_carlo.relative_deviation
    assert 8 < a / b < 12 and b < 1e-2


# --------------------------------------------------------------------------------------------
# Input and output


def test_one_value_applies_to_every_joint_and_dicts_name_joints():
    robot = cached_robot("planar_3r")
    r = propagate_errors(robot, [0, 0, 0], 0.01, monte_carlo=0)
    assert r.joint_errors == pytest.approx([0.01, 0.01, 0.01])
    r = propagate_errors(robot, [0, 0, 0], {"j2": 0.1}, monte_carlo=0)
    assert r.joint_errors == pytest.approx([0, 0.1, 0])


@pytest.mark.parametrize(
    ("errors", "kwargs", "match"),
    [
        ([0.1, 0.1], {}, "3 degrees of freedom"),
        ([0.1, -0.1, 0], {}, "'j2' is -0.1: it must be >= 0"),
        ([0.1, float("nan"), 0], {}, "finite"),
        ({"j9": 0.1}, {}, "no joint 'j9'"),
        (0.1, {"kind": "gauss"}, "unknown error kind"),
        (0.1, {"monte_carlo": -5}, "monte_carlo"),
    ],
)
def test_bad_inputs_name_the_culprit(errors, kwargs, match):
    with pytest.raises(InvalidArgument, match=match):
        propagate_errors(cached_robot("planar_3r"), [0, 0, 0], errors, **kwargs)


def test_to_dict_has_the_cli_keys_and_is_json():
    for kind in ("bound", "sigma"):
        r = propagate_errors(cached_robot("ur5"), [0.1] * 6, 1e-3, kind=kind, monte_carlo=20)
        d = r.to_dict()
        assert {
            "position_error",
            "orientation_error",
            "worst_case",
            "covariance",
            "ellipsoid",
            "sensitivity",
            "monte_carlo",
        } <= set(d)
        json.dumps(to_jsonable(d), allow_nan=False)
        assert (d["covariance"] is None) == (kind == "bound")
        assert len(d["sensitivity"]["joints"]) == 6
        assert d["sensitivity"]["most_influential"]["position"] in r.joint_names
