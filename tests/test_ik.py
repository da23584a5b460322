"""Inverse kinematics: the chapter's worked Newton-Raphson example (section 6.3) against its
printed numbers and the exact closed form, lm/dls convergence, singular starts, joint limits,
continuous and mimic joints, exercise 6.1's posture counts, and the batched solver.

Every expected number comes from the book, from a closed form written out here, or from a
forward-kinematics evaluation independent of the solver (the chapter's formulas in numpy, or
``Robot.transform_frame_to_world`` on the returned joint positions).
"""

from __future__ import annotations

import itertools
import math
import sys
from pathlib import Path
from unittest import mock

import numpy as np
import pinocchio as pin
import pytest
from conftest import CONTINUOUS, MIMIC, cached_robot
from hypothesis import given, settings
from hypothesis import strategies as st

import robojac
from robojac.exceptions import InvalidArgument, InvalidConfiguration, RobojacError
from robojac.ik import IKResult, parse_axes, solve_ik, solve_ik_batch, target_pose

NUMBA = "numba"
AXES6 = ("x", "y", "z", "rx", "ry", "rz")
KINEMATICS = ["pinocchio", NUMBA]  # the two loops of solve_ik's lm / dls

# -- the chapter's planar 3R (l1 = 2, l2 = 1, l3 = 1), in numpy --------------------------------

L1, L2, L3 = 2.0, 1.0, 1.0
THETA0 = np.array([math.pi / 3, math.pi / 6, math.pi / 6])
GOAL = np.array([0.5, 3.0, 2 * math.pi / 3])  # x*, y*, Phi*


def book_fk(t):
    """(x, y, Phi) of the planar arm: section 6.1's kinematic equations."""
    a, b, c = t[0], t[0] + t[1], t[0] + t[1] + t[2]
    return np.array(
        [
            L1 * math.cos(a) + L2 * math.cos(b) + L3 * math.cos(c),
            L1 * math.sin(a) + L2 * math.sin(b) + L3 * math.sin(c),
            c,
        ]
    )


def book_f(t):
    """The chapter's f1, f2, f3 (section 6.3)."""
    return book_fk(t) - GOAL


def book_jacobian(t):
    """The chapter's J with rows (x, y, Phi), partial derivatives written out by hand."""
    a, b, c = t[0], t[0] + t[1], t[0] + t[1] + t[2]
    sa, sb, sc = math.sin(a), math.sin(b), math.sin(c)
    ca, cb, cc = math.cos(a), math.cos(b), math.cos(c)
    return np.array(
        [
            [-L1 * sa - L2 * sb - L3 * sc, -L2 * sb - L3 * sc, -L3 * sc],
            [L1 * ca + L2 * cb + L3 * cc, L2 * cb + L3 * cc, L3 * cc],
            [1.0, 1.0, 1.0],
        ]
    )


def closed_form_planar(x, y, phi):
    """Both exact solutions: remove l3, then the 2R law of cosines on the wrist point."""
    wx, wy = x - L3 * math.cos(phi), y - L3 * math.sin(phi)
    c2 = (wx * wx + wy * wy - L1 * L1 - L2 * L2) / (2 * L1 * L2)
    out = []
    for sign in (1.0, -1.0):
        t2 = sign * math.acos(c2)
        t1 = math.atan2(wy, wx) - math.atan2(L2 * math.sin(t2), L1 + L2 * math.cos(t2))
        out.append(np.array([t1, t2, phi - t1 - t2]))
    return out


def book_example(**kwargs) -> IKResult:
    robot = cached_robot("planar_3r")
    target = target_pose([GOAL[0], GOAL[1], 0.0], rpy=[0.0, 0.0, GOAL[2]])
    return solve_ik(robot, target, axes="x,y,rz", method="newton", q0=THETA0, trace=True, **kwargs)


def wrap(a):
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


# -- section 6.3, iteration by iteration -------------------------------------------------------


def test_book_first_jacobian_residual_and_step():
    first = book_example().trace[0]
    np.testing.assert_allclose(first.q, THETA0, atol=1e-15)
    printed_J = [[-3.5981, -1.8660, -0.8660], [0.5000, -0.5000, -0.5000], [1, 1, 1]]
    np.testing.assert_allclose(first.jacobian, printed_J, atol=5e-5)
    np.testing.assert_allclose(first.residual, [0.0000, 0.5981, 0.0000], atol=5e-5)
    # h(0) is printed "to four decimal places" and it is: J h = f solved exactly gives it
    np.testing.assert_allclose(first.step, [0.5981, -1.6340, 1.0359], atol=5e-5)
    np.testing.assert_allclose(THETA0 - first.step, [0.4491, 2.1576, -0.5123], atol=5e-5)


def test_every_trace_row_is_the_chapters_f_and_j():
    for row in book_example().trace:
        np.testing.assert_allclose(row.residual, book_f(row.q), atol=1e-12)
        np.testing.assert_allclose(row.jacobian, book_jacobian(row.q), atol=1e-12)
        if row.step is not None:  # Gauss elimination: J h = f
            np.testing.assert_allclose(row.jacobian @ row.step, row.residual, atol=1e-12)


def test_book_second_iteration_erratum():
    """docs/errata-ik.md: f(theta(1)) is printed right, J(theta(1)) has two misprints and the
    printed h(1) solves neither the printed nor the correct system."""
    second = book_example().trace[1]
    np.testing.assert_allclose(second.residual, [-0.059, -0.756, 0.0], atol=5e-4)
    printed_J1 = np.array([[2.2441, -1.3758, -0.8660], [0.4413, -1.4603, -0.5000], [1, 1, 1]])
    correct = book_jacobian(np.array([0.4491, 2.1576, -0.5123]))
    assert correct[0, 0] == pytest.approx(-2.2441, abs=1e-4)  # printed +2.2441: sign lost
    assert correct[1, 1] == pytest.approx(-1.3603, abs=1e-4)  # printed -1.4603: a digit
    np.testing.assert_allclose(second.jacobian, correct, atol=2e-4)  # theta(1) is rounded
    printed_h1 = np.array([-0.1606, 0.5493, -0.3887])
    f1 = np.array([-0.059, -0.756, 0.0])
    assert np.abs(printed_J1 @ printed_h1 - f1).max() > 0.1
    assert np.abs(correct @ printed_h1 - f1).max() > 0.05
    # what Newton really takes at theta(1) (the step of the correct J h = f)
    np.testing.assert_allclose(second.step, [-0.2010, 0.6586, -0.4576], atol=1e-4)


def test_book_later_iterates():
    """The printed f at the printed theta(2), theta(3), theta(4) are right (the residual is
    the chapter's); theta(3) does not follow from theta(2) (erratum), theta(4) does follow
    from the printed theta(3)."""
    robot = cached_robot("planar_3r")
    printed = {
        2: ([0.6097, 1.6083, -0.1236], [0.0367, -0.1910, 0.0]),
        3: ([0.6789, 1.4106, 0.0049], [0.0608, -0.0096, 0.0]),
        4: ([0.6984, 1.4329, -0.0369], [0.0001, -0.0010, 0.0]),
    }
    target = target_pose([GOAL[0], GOAL[1], 0.0], rpy=[0.0, 0.0, GOAL[2]])

    def one_step(theta):
        r = solve_ik(
            robot, target, axes="x,y,rz", method="newton", q0=theta, max_iterations=1, trace=True
        )
        return r.trace[0]

    for k, (theta, f) in printed.items():
        row = one_step(np.array(theta))
        np.testing.assert_allclose(row.residual, f, atol=1.5e-4, err_msg=f"f(theta({k}))")
    newton_3 = np.array(printed[2][0]) - one_step(np.array(printed[2][0])).step
    assert np.abs(newton_3 - printed[3][0]).max() > 0.01  # erratum: theta(3) misprinted
    newton_4 = np.array(printed[3][0]) - one_step(np.array(printed[3][0])).step
    np.testing.assert_allclose(newton_4, printed[4][0], atol=1e-4)


def test_book_example_converges_to_the_exact_closed_form():
    result = book_example()
    assert result.success and result.status == "converged"
    exact = closed_form_planar(*GOAL)
    assert exact[0][1] > 0 > exact[1][1]  # elbow up / elbow down
    np.testing.assert_allclose(result.q, exact[0], atol=1e-10)
    np.testing.assert_allclose(book_fk(result.q), GOAL, atol=1e-10)
    # the chapter's printed answer, to the two decimals it claims
    np.testing.assert_allclose(result.q, [0.6984, 1.4329, -0.0369], atol=5e-3)


def test_newton_converges_quadratically():
    norms = [np.linalg.norm(row.residual) for row in book_example().trace]
    assert norms[-1] <= 1e-10
    near = [(a, b) for a, b in itertools.pairwise(norms) if a < 0.1 and b > 0]
    assert len(near) >= 2
    for a, b in near:
        assert b <= 2.0 * a * a, (a, b)


def test_newton_refuses_a_non_square_task():
    robot = cached_robot("planar_3r")
    with pytest.raises(InvalidArgument, match="square") as info:
        solve_ik(robot, [0.5, 3.0, 0.0], axes="x,y", method="newton")
    # issue 12, item 5: the message names the axes that would make it square
    assert "axes x,y,rz with a target rotation would make it square" in str(info.value)
    with pytest.raises(InvalidArgument, match="axes x,y,rz .--axes x,y,rz. would make it"):
        solve_ik(robot, target_pose([0.5, 3.0, 0.0], rpy=[0, 0, 1]), axes="x,y", method="newton")
    # a spherical wrist: its position Jacobian never has rank 3, its rotation one does
    with pytest.raises(InvalidArgument, match="axes rx,ry,rz with a target rotation would"):
        solve_ik(cached_robot("wrist_3r"), [0.5, 3.0, 0.0], axes="x,y", method="newton")
    # more joints than a task can have axes: no choice of axes helps, lm or dls does
    panda = cached_robot("panda")
    assert panda.dof > 6
    with pytest.raises(InvalidArgument, match="square") as info:
        solve_ik(panda, target_pose([0.4, 0.0, 0.5]), method="newton")
    message = str(info.value)
    assert "at most 6 axes" in message and "'lm' or 'dls'" in message
    assert "choose" not in message


def test_newton_stops_on_a_singular_jacobian():
    robot = cached_robot("planar_3r")
    target = target_pose([2.5, 1.5, 0.0], rpy=[0, 0, math.pi / 4])
    result = solve_ik(robot, target, axes="x,y,rz", method="newton", q0=[0, 0, 0])
    assert result.status == "singular" and not result.success
    np.testing.assert_allclose(result.q, 0.0)


# -- the residual, its frame and its Jacobian --------------------------------------------------


def test_residual_is_world_position_and_rotation_error_with_exact_jacobian():
    robot = cached_robot("ur5")
    rng = np.random.default_rng(7)
    target = robot.transform_frame_to_world(robot.random_configuration(rng))
    theta = robot.random_configuration(rng)
    row = solve_ik(robot, target, q0=theta, max_iterations=1, trace=True).trace[0]

    def f(t):
        T = robot.transform_frame_to_world(t)
        return np.concatenate(
            [T.translation - target.translation, pin.log3(T.rotation @ target.rotation.T)]
        )

    np.testing.assert_allclose(row.q, theta)
    np.testing.assert_allclose(row.residual, f(theta), atol=1e-12)
    eps = 1e-6
    fd = np.column_stack(
        [(f(theta + eps * e) - f(theta - eps * e)) / (2 * eps) for e in np.eye(robot.dof)]
    )
    np.testing.assert_allclose(row.jacobian, fd, atol=1e-7)


def test_target_pose_conventions():
    r, p, y = 0.3, -0.4, 1.1
    Rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    Ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    Rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    T = target_pose([1, 2, 3], rpy=[r, p, y])
    np.testing.assert_allclose(T.rotation, Rz @ Ry @ Rx, atol=1e-15)
    np.testing.assert_allclose(T.translation, [1, 2, 3])
    a = 0.7
    Q = target_pose([0, 0, 0], quaternion=[2 * math.cos(a / 2), 0, 0, 2 * math.sin(a / 2)])
    Rz_a = [[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]]
    np.testing.assert_allclose(Q.rotation[:2, :2], Rz_a, atol=1e-15)
    with pytest.raises(InvalidArgument):
        target_pose([0, 0, 0], rpy=[0, 0, 0], quaternion=[1, 0, 0, 0])
    with pytest.raises(InvalidArgument):
        target_pose([0, 0, 0], rotation=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(InvalidArgument):
        target_pose([0, 0], rpy=[0, 0, 0])


def test_axes_are_validated_and_ordered():
    assert parse_axes("rz, x,y") == ("x", "y", "rz")
    assert parse_axes(None, has_rotation=False) == ("x", "y", "z")
    assert len(parse_axes(None)) == 6
    for bad in ("x,w", "x,x", "", "x,,y"):
        with pytest.raises(InvalidArgument):
            parse_axes(bad)
    with pytest.raises(InvalidArgument, match="rotation"):
        parse_axes("x,rz", has_rotation=False)


def test_bad_arguments_are_robojac_errors():
    robot = cached_robot("planar_3r")
    for kwargs in (
        {"method": "gauss"},
        {"max_iterations": 0},
        {"restarts": -1},
        {"tol": 0.0},
        {"position_tolerance": -1e-6},
        {"orientation_tolerance": -1e-6},
        {"orientation_tolerance": 0.0},
        {"orientation_tolerance": float("nan")},
    ):
        with pytest.raises(RobojacError):
            solve_ik(robot, [1.0, 1.0, 0.0], axes="x,y", **kwargs)
        with pytest.raises(RobojacError):
            solve_ik_batch(robot, [[1.0, 1.0, 0.0]], axes="x,y", **kwargs)
    with pytest.raises(InvalidConfiguration):
        solve_ik(robot, [1.0, 1.0, 0.0], axes="x,y", q0=[0.0, 0.0])
    with pytest.raises(InvalidArgument):
        solve_ik(robot, "not a target")


# -- lm / dls ----------------------------------------------------------------------------------


@pytest.mark.parametrize("kinematics", KINEMATICS)
@pytest.mark.parametrize("method", ["lm", "dls"])
def test_lm_and_dls_reach_a_random_ur5_pose(method, kinematics):
    robot = cached_robot("ur5")
    rng = np.random.default_rng(3)
    for _ in range(5):
        target = robot.transform_frame_to_world(robot.random_configuration(rng))
        q0 = robot.random_configuration(rng)
        result = solve_ik(robot, target, method=method, q0=q0, kinematics=kinematics)
        assert result.success, result.status
        T = robot.transform_frame_to_world(result.q)  # independent check
        assert np.linalg.norm(T.translation - target.translation) <= 1e-6
        assert np.linalg.norm(pin.log3(T.rotation @ target.rotation.T)) <= 1e-6


@pytest.mark.parametrize("method", ["lm", "dls"])
def test_trace_rows_follow_the_step_rule_across_wraps_and_restarts(method):
    """theta(i+1) = theta(i) - h(i) within each start, with the iterates as the solver had
    them (a joint that ran past -pi is not shifted by 2 pi in the trace; only the answer is
    tidied), restarts and the polish labelled, and every residual the chapter's f of its row."""
    robot = cached_robot("planar_3r")
    # restarts 1-3 start from the seeds nearest the target, the 4th from a random configuration
    result = solve_ik(
        robot, [5.0, 0.0, 0.0], axes="x,y", method=method, q0=[0.3, 0.2, 0.1], restarts=4,
        trace=True,
    )  # fmt: skip
    rows = result.trace
    assert {r.start for r in rows} == {0, 1, 2, 3, 4} and result.restarts == 4
    assert len({(r.start, r.polish, r.iteration) for r in rows}) == len(rows)  # labels unique
    for a, b in itertools.pairwise(rows):
        if a.step is None:  # a start ends: the next row begins another start (or the polish)
            assert (b.start, b.polish) != (a.start, a.polish)
            continue
        assert (b.start, b.polish) == (a.start, a.polish) and b.iteration == a.iteration + 1
        np.testing.assert_allclose(b.q, a.q - a.step, atol=1e-12)
    for r in rows:
        np.testing.assert_allclose(r.residual, (book_fk(r.q) - [5.0, 0.0, 0.0])[:2], atol=1e-12)
    assert max(np.abs(r.q).max() for r in rows) > math.pi  # an iterate ran past a full turn
    assert np.all(np.abs(result.q) <= math.pi)  # the answer is tidied
    np.testing.assert_allclose(wrap(result.q), 0.0, atol=1e-4)  # stretched along x


def test_lm_error_falls_monotonically_within_a_start():
    robot = cached_robot("puma560")
    rng = np.random.default_rng(11)
    target = robot.transform_frame_to_world(robot.random_configuration(rng))
    q0 = robot.random_configuration(rng)
    result = solve_ik(robot, target, q0=q0, trace=True, restarts=0)
    assert result.success and result.restarts == 0
    norms = [np.linalg.norm(r.residual) for r in result.trace]
    assert all(b <= a for a, b in itertools.pairwise(norms))
    assert norms[-1] <= 1e-10 < norms[0]


def test_lm_from_the_singular_zero_of_planar_3r():
    robot = cached_robot("planar_3r")
    x, y, phi = 2.5, 1.5, math.pi / 4
    target = target_pose([x, y, 0.0], rpy=[0, 0, phi])
    result = solve_ik(robot, target, axes="x,y,rz", q0=[0, 0, 0], trace=True, restarts=0)
    assert np.linalg.matrix_rank(result.trace[0].jacobian, tol=1e-9) == 2  # singular start
    assert result.success
    np.testing.assert_allclose(book_fk(result.q)[:2], [x, y], atol=1e-9)
    assert wrap(book_fk(result.q)[2] - phi) == pytest.approx(0.0, abs=1e-9)
    assert any(np.allclose(result.q, s, atol=1e-8) for s in closed_form_planar(x, y, phi))


def test_lm_from_the_puma_wrist_singularity():
    robot = cached_robot("puma560")
    target = robot.transform_frame_to_world([0.4, -0.6, 0.3, 1.0, 0.8, -0.5])
    q0 = [0.1, 0.2, -0.3, 0.4, 0.0, 0.5]  # theta5 = 0: axes 4 and 6 line up
    result = solve_ik(robot, target, q0=q0, trace=True, restarts=0)
    sv = np.linalg.svd(result.trace[0].jacobian, compute_uv=False)
    assert sv[-1] < 1e-12 * sv[0]
    assert result.success and result.restarts == 0
    T = robot.transform_frame_to_world(result.q)
    assert np.linalg.norm(T.translation - target.translation) <= 1e-9
    assert np.linalg.norm(pin.log3(T.rotation @ target.rotation.T)) <= 1e-9


@pytest.mark.parametrize(
    ("method", "kinematics"),
    [("lm", "pinocchio"), ("dls", "pinocchio"), ("newton", "auto")]
    + [(m, "numba") for m in ("lm", "dls")],
)
def test_unreachable_target_gives_best_effort_without_exception(method, kinematics):
    robot = cached_robot("planar_3r")
    axes = "x,y" if method != "newton" else "x,y,rz"
    target = [5.0, 0.0, 0.0] if method != "newton" else target_pose([5, 0, 0])
    result = solve_ik(
        robot, target, axes=axes, method=method, q0=[0.3, 0.2, 0.1], restarts=3,
        kinematics=kinematics,
    )  # fmt: skip
    assert not result.success
    assert result.status in ("unreachable", "max_iterations", "singular", "diverged")
    if method != "newton":  # the closest point of the workspace is the arm stretched along x
        assert result.position_error == pytest.approx(1.0, abs=1e-6)
        np.testing.assert_allclose(wrap(result.q), 0.0, atol=1e-4)


SINGULAR_ROOT = target_pose([4.0, 0.0, 0.0], rpy=[0.0, 0.0, 0.0])  # planar_3r stretched: q = 0


@pytest.mark.parametrize("kinematics", KINEMATICS)
def test_dls_keeps_going_while_it_heads_for_a_singular_root(kinematics):
    """x = 4, y = 0, Phi = 0 only at q = 0 (2 cos a + cos b + cos c = 4), where J has rank 2:
    dls's error falls like 1 / iterations there, never halving in 5 iterations. It used to
    stall, restart 50 times and say "unreachable" 7.6e-6 m short."""
    robot = cached_robot("planar_3r")
    result = solve_ik(
        robot, SINGULAR_ROOT, axes="x,y,rz", method="dls", q0=[0.1, 0.2, 0.1],
        kinematics=kinematics,
    )  # fmt: skip
    assert result.success, (result.status, result.position_error)
    assert result.restarts == 0
    np.testing.assert_allclose(book_fk(result.q), [4.0, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(result.q, 0.0, atol=5e-3)  # a singular root: |q|^2 ~ |f|


@pytest.mark.parametrize("kinematics", ["pinocchio", NUMBA])
def test_batch_dls_keeps_going_while_it_heads_for_a_singular_root(kinematics):
    robot = cached_robot("planar_3r")
    result = solve_ik_batch(
        robot, [SINGULAR_ROOT] * 20, axes="x,y,rz", method="dls", q0=[0.1, 0.2, 0.1],
        kinematics=kinematics,
    )  # fmt: skip
    assert result.success.all(), set(result.status)
    assert result.restarts.max() == 0


def test_heading_to_zero_tells_a_slow_fall_to_zero_from_a_minimum():
    from robojac.ik.damped import _HISTORY, _PLATEAU_WINDOW, heading_to_zero

    def _heading_to_zero(seq, it):  # the rule reads a ring of the last _HISTORY values
        ring = [math.nan] * _HISTORY
        for j in range(it + 1):
            ring[j % _HISTORY] = seq[j]
        return heading_to_zero(ring, it)

    k = np.arange(1, 200, dtype=float)
    # |f| ~ 1 / k and 1 / sqrt(k) some way into a slow approach to a singular root
    powers = [list(1.0 / (k + 30) ** p) for p in (1, 2, 4)]
    minimum = list(0.3 + 0.7 * 0.8**k)  # geometric onto a non-zero minimum E* = 0.3
    flat = [0.3] * len(k)
    for it in range(2 * _PLATEAU_WINDOW, len(k)):
        assert all(_heading_to_zero(power, it) for power in powers)
        assert not _heading_to_zero(flat, it)
        # what is left to fall, 0.7 * 0.8^k, against a quarter of E
        assert _heading_to_zero(minimum, it) == (minimum[it] - 0.3 >= 0.25 * minimum[it])
    assert not _heading_to_zero(powers[0], 2 * _PLATEAU_WINDOW - 1)  # two windows needed


@pytest.mark.parametrize("kinematics", KINEMATICS)
@pytest.mark.parametrize("method", ["lm", "dls"])
def test_unreachable_only_with_evidence_of_a_minimum(method, kinematics):
    """The stretched arm (q = 0) is the closest point to any (x, 0) with x > 4, a local
    minimum with J^T f = 0 exactly: 0.5 m beyond reach is "unreachable"; 1e-5 m beyond reach
    is the same minimum but an error too small to be evidence: lm stalls there, dls is still
    creeping towards it (a singular point) when the budget runs out."""
    robot = cached_robot("planar_3r")
    kw = {"axes": "x,y", "method": method, "kinematics": kinematics, "restarts": 3}
    far = solve_ik(robot, [4.5, 0.0, 0.0], q0=[0.3, 0.2, 0.1], **kw)
    assert far.status == "unreachable" and far.position_error == pytest.approx(0.5, abs=1e-6)
    near = solve_ik(robot, [4.0 + 1e-5, 0.0, 0.0], q0=[0.3, 0.2, 0.1], **kw)
    assert not near.success
    assert near.status == ("stalled" if method == "lm" else "max_iterations"), near.status
    assert near.position_error == pytest.approx(1e-5, rel=0.5)


@pytest.mark.parametrize("kinematics", ["pinocchio", NUMBA])
def test_batch_unreachable_only_with_evidence_of_a_minimum(kinematics):
    robot = cached_robot("planar_3r")
    targets = [[4.5, 0.0, 0.0], [4.0 + 1e-5, 0.0, 0.0], [2.0, 1.0, 0.0]] * 10
    result = solve_ik_batch(robot, targets, axes="x,y", restarts=3, kinematics=kinematics)
    assert result.status == ("unreachable", "stalled", "converged") * 10


def test_success_is_decided_by_the_independent_check():
    robot = cached_robot("ur5")
    target = robot.transform_frame_to_world([0.3, -1.0, 1.2, -0.5, 1.0, 0.2])
    # a tolerance so loose that the solver "converges" where it starts
    result = solve_ik(robot, target, q0=[0, -0.5, 0.5, 0, 0.5, 0], tol=100.0)
    assert result.iterations == 0
    assert not result.success and result.status == "check_failed"
    assert result.position_error > 1e-3


@pytest.mark.parametrize("kinematics", KINEMATICS)
def test_budgets_end_a_solve_with_their_status(kinematics):
    robot = cached_robot("planar_3r")
    far = [5.0, 0.0, 0.0]
    kw = {"axes": "x,y", "kinematics": kinematics}
    assert solve_ik(robot, far, max_iterations=3, **kw).status == "max_iterations"
    assert solve_ik(robot, far, max_time=1e-9, **kw).status == "max_time"


def test_q0_by_joint_name_and_another_frame():
    robot = cached_robot("puma560")
    goal = robot.frame_position([0.2, -0.4, 0.5, 0, 0, 0], "wrist_centre")
    result = solve_ik(robot, goal, frame="wrist_centre", q0={"j2": -0.3})
    assert result.success and result.axes == ("x", "y", "z") and result.frame == "wrist_centre"
    np.testing.assert_allclose(robot.frame_position(result.q, "wrist_centre"), goal, atol=1e-9)


# -- one joint, one task row ------------------------------------------------------------------

ONE_JOINT_URDF = """<?xml version="1.0"?>
<robot name="one_r">
  <link name="base"/>
  <link name="arm"/>
  <link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="arm"/><child link="tool"/>
    <origin xyz="1 0 0"/>
  </joint>
</robot>
"""


@pytest.fixture(scope="module")
def one_joint(tmp_path_factory):
    """A revolute joint about z with the tool 1 m along x: the tool is (cos q, sin q, 0)."""
    path = tmp_path_factory.mktemp("one_joint") / "one_r.urdf"
    path.write_text(ONE_JOINT_URDF)
    return robojac.load(str(path))


ONE_JOINT_GOAL = (0.6, 0.8)  # a point of the unit circle: q = atan2(0.8, 0.6)


@pytest.mark.parametrize(
    ("method", "axes", "kinematics"),
    [("lm", None, "pinocchio"), ("dls", None, "pinocchio"), ("lm", "x,y", "pinocchio")]
    + [("dls", "y", "pinocchio"), ("newton", "rz", "pinocchio"), ("newton", "y", "pinocchio")]
    + [(m, None, "numba") for m in ("lm", "dls")],
)
def test_one_joint_robot_solves_to_atan2(one_joint, method, axes, kinematics):
    """Pinocchio returns (6,) Jacobians when nv == 1 (and eigenpy a (1, 1) matrix for a
    one-row system): every method must still solve."""
    x, y = ONE_JOINT_GOAL
    q = math.atan2(y, x)
    target = target_pose([x, y, 0.0], rpy=[0.0, 0.0, q])
    trace = kinematics != "numba"  # a trace comes from the Python loop
    result = solve_ik(
        one_joint, target, method=method, axes=axes, q0=[0.3], kinematics=kinematics, trace=trace
    )
    assert result.success and result.status == "converged"
    np.testing.assert_allclose(result.q, [q], atol=1e-9)
    assert all(row.jacobian.shape == (len(result.axes), 1) for row in result.trace)


@pytest.mark.parametrize("kinematics", ["pinocchio", NUMBA])
def test_one_joint_robot_batch(one_joint, kinematics):
    angles = np.linspace(-2.5, 2.5, 40)
    targets = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(40)])
    result = solve_ik_batch(one_joint, targets, axes="x,y", kinematics=kinematics)
    assert result.success.all()
    np.testing.assert_allclose(result.q[:, 0], np.arctan2(targets[:, 1], targets[:, 0]), atol=1e-9)


@pytest.mark.parametrize("kinematics", KINEMATICS)
@pytest.mark.parametrize("method", ["lm", "dls"])
def test_one_row_task_on_planar_3r(method, kinematics):
    """Only x = 1.5: any posture with book_fk(q)[0] = 1.5 is an answer."""
    robot = cached_robot("planar_3r")
    result = solve_ik(robot, [1.5, 0.0, 0.0], axes="x", method=method, kinematics=kinematics)
    assert result.success
    assert book_fk(result.q)[0] == pytest.approx(1.5, abs=1e-9)


# -- joint limits ------------------------------------------------------------------------------


@settings(max_examples=12, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1), reachable=st.booleans(), name=st.sampled_from(["panda", "ur5"])
)
def test_limits_are_never_violated(seed, reachable, name):  # fmt: skip
    """The Python loop, with every iterate of the trace checked too."""
    robot = cached_robot(name)
    rng = np.random.default_rng(seed)
    if reachable:
        target = robot.transform_frame_to_world(robot.random_configuration(rng))
    else:  # anywhere in a box larger than the workspace
        target = target_pose(rng.uniform(-1.5, 1.5, 3), rpy=rng.uniform(-3, 3, 3))
    lo, hi = robot.lower, robot.upper
    q0 = rng.uniform(lo - 1.0, hi + 1.0)  # possibly outside the limits: lm clips the start
    result = solve_ik(robot, target, q0=q0, restarts=2, trace=True)
    assert np.all(result.q >= lo) and np.all(result.q <= hi)
    assert result.within_limits
    # the trace shows the iterates as the solver had them: a joint whose range spans a full
    # turn is not stopped at its limits (only the answer is brought back into them)
    stopped = hi - lo < 2 * math.pi - 1e-9
    for row in result.trace:
        q = row.q[stopped]
        assert np.all(q >= lo[stopped] - 1e-12) and np.all(q <= hi[stopped] + 1e-12)
    if result.success:
        T = robot.transform_frame_to_world(result.q)
        assert np.linalg.norm(T.translation - target.translation) <= 1e-6
        assert np.linalg.norm(pin.log3(T.rotation @ target.rotation.T)) <= 1e-6


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    reachable=st.booleans(),
    name=st.sampled_from(["panda", "ur5"]),
    method=st.sampled_from(["lm", "dls"]),
)
def test_limits_are_never_violated_by_the_compiled_loop(seed, reachable, name, method):  # fmt: skip
    robot = cached_robot(name)
    rng = np.random.default_rng(seed)
    if reachable:
        target = robot.transform_frame_to_world(robot.random_configuration(rng))
    else:
        target = target_pose(rng.uniform(-1.5, 1.5, 3), rpy=rng.uniform(-3, 3, 3))
    lo, hi = robot.lower, robot.upper
    q0 = rng.uniform(lo - 1.0, hi + 1.0)
    result = solve_ik(robot, target, q0=q0, restarts=2, method=method, kinematics="numba")
    assert np.all(result.q >= lo) and np.all(result.q <= hi) and result.within_limits
    if result.success:
        T = robot.transform_frame_to_world(result.q)
        assert np.linalg.norm(T.translation - target.translation) <= 1e-6
        assert np.linalg.norm(pin.log3(T.rotation @ target.rotation.T)) <= 1e-6


@pytest.mark.parametrize("kinematics", KINEMATICS)
def test_solutions_against_a_limit_are_found_within_it(kinematics):
    robot = cached_robot("panda")
    q = robot.random_configuration(5)
    q[3] = robot.upper[3]  # joint 4 at its upper limit (-0.0698 rad)
    q[5] = robot.lower[5]
    target = robot.transform_frame_to_world(q)
    result = solve_ik(robot, target, q0=robot.random_configuration(6), kinematics=kinematics)
    assert result.success and robot.within_limits(result.q)


# -- continuous and mimic joints ---------------------------------------------------------------


@pytest.mark.parametrize("kinematics", KINEMATICS)
def test_continuous_joints_solve_and_are_wrapped(kinematics):
    robot = cached_robot(CONTINUOUS)
    rng = np.random.default_rng(2)
    for _ in range(4):
        q = robot.random_configuration(rng)
        goal = robot.frame_position(q)
        q0 = robot.random_configuration(rng) + np.array([6.0, 0.0, -6.0, 0.0])  # many turns
        result = solve_ik(robot, goal, q0=q0, kinematics=kinematics)
        assert result.success
        np.testing.assert_allclose(robot.frame_position(result.q), goal, atol=1e-9)
        assert -math.pi <= result.q[0] < math.pi and -math.pi <= result.q[2] < math.pi


@pytest.mark.parametrize("kinematics", KINEMATICS)
def test_mimic_followers_move_with_their_leader(kinematics):
    robot = cached_robot(MIMIC)
    rng = np.random.default_rng(4)
    for _ in range(3):
        q = robot.random_configuration(rng)
        target = robot.transform_frame_to_world(q)
        q0 = robot.random_configuration(rng)
        result = solve_ik(robot, target, axes="x,y,z", q0=q0, kinematics=kinematics)
        assert result.success
        assert len(result.q) == robot.dof == 3  # the follower is not a variable
        T = robot.transform_frame_to_world(result.q)  # applies j3 = 0.5 j1 + 0.1
        np.testing.assert_allclose(T.translation, target.translation, atol=1e-9)


@pytest.fixture(scope="module")
def mimic_tight(tmp_path_factory):
    """mimic_gripper with the follower j3 (= 0.5 j1 + 0.1) limited to [-0.2, 0.2], so the
    leader j1 may only move within [-0.6, 0.2]."""
    text = Path(MIMIC).read_text()
    start = text.index('<joint name="j3"')
    full = 'lower="-3.14159265358979" upper="3.14159265358979"'
    at = text.index(full, start)
    text = text[:at] + 'lower="-0.2" upper="0.2"' + text[at + len(full) :]
    path = tmp_path_factory.mktemp("mimic_tight") / "mimic_tight.urdf"
    path.write_text(text)
    return robojac.load(str(path))


def follower_j3(q):
    return 0.5 * q[0] + 0.1


@pytest.mark.parametrize(
    ("method", "kinematics"),
    [("lm", "pinocchio"), ("dls", "pinocchio")] + [(m, "numba") for m in ("lm", "dls")],
)
def test_mimic_follower_limits_bound_the_answer(mimic_tight, method, kinematics):
    """The tool's orientation is Rz(j1) Ry(j2 + j3): a full pose fixes j1 to 2.0 or 2.0 - pi,
    and both put j3 = 0.5 j1 + 0.1 outside [-0.2, 0.2]: no answer within the limits exists,
    so none may be claimed, and the best effort keeps the follower within its limits."""
    loose = cached_robot(MIMIC)  # the same kinematics with j3 in [-pi, pi]
    for j1, solvable in ((2.0, False), (-0.3, True)):
        target = loose.transform_frame_to_world([j1, 0.7, 0.01])
        result = solve_ik(mimic_tight, target, method=method, kinematics=kinematics, restarts=5)
        assert -0.2 <= follower_j3(result.q) <= 0.2, result.q
        assert result.within_limits
        assert result.success is solvable, (j1, result.status)
        if solvable:
            T = loose.transform_frame_to_world(result.q)
            assert np.linalg.norm(T.translation - target.translation) <= 1e-6
            assert np.linalg.norm(pin.log3(T.rotation @ target.rotation.T)) <= 1e-6
            assert result.q[0] == pytest.approx(j1, abs=1e-6)
    batch = solve_ik_batch(
        mimic_tight, [loose.transform_frame_to_world([j, 0.7, 0.0]) for j in (2.0, -0.3)] * 20,
        method=method, restarts=5,
    )  # fmt: skip
    assert np.all((follower_j3(batch.q.T) >= -0.2) & (follower_j3(batch.q.T) <= 0.2))
    assert batch.success.tolist() == [False, True] * 20


def test_restarts_leave_the_joints_off_the_frames_chain_alone():
    """panda's finger does not move panda_hand_tcp: restarts (an unreachable target forces
    them) perturb the arm only; the finger keeps its start in every iterate."""
    robot = cached_robot("panda")
    finger = robot.dof_names.index("panda_finger_joint1")
    q0 = np.zeros(robot.dof)
    q0[finger] = 0.03
    q0[3] = -1.5  # within panda_joint4's limits
    far = target_pose([2.0, 0.0, 0.5])
    result = solve_ik(robot, far, q0=q0, restarts=4, trace=True)
    assert result.restarts == 4 and not result.success
    assert {row.q[finger] for row in result.trace} == {0.03}
    arm = [row.q[:finger] for row in result.trace]
    assert len({tuple(np.round(q, 6)) for q in arm}) > 5  # the arm did move about
    for kinematics in ("pinocchio", "numba"):
        batch = solve_ik_batch(robot, [far] * 20, q0=q0, restarts=4, kinematics=kinematics)
        assert batch.restarts.min() == 4
        assert np.all(batch.q[:, finger] == 0.03), kinematics


def _brute_force_nearest(robot, seeds, position, rotation, axes, k=3):
    """The seeds whose tool poses (robot.transform_frame_to_world of each, not the table) are
    nearest a target: squared error over the task's position axes plus, when it has all three
    rotation axes, 0.1 x (the largest squared distance of a seed position from their mean) x
    |R - R*|_F^2."""
    poses = [robot.transform_frame_to_world(q) for q in seeds]
    P = np.array([T.translation for T in poses])
    pos = [i for i, a in enumerate("xyz") if a in axes]
    d = ((P[:, pos] - position[pos]) ** 2).sum(1)
    if {"rx", "ry", "rz"} <= set(axes):
        spread = ((P - P.mean(0)) ** 2).sum(1).max()
        d += 0.1 * spread * np.array([((T.rotation - rotation) ** 2).sum() for T in poses])
    return list(np.argsort(d, kind="stable")[:k])


def test_seed_table_is_pinocchio_fk_of_its_configurations():
    robot = cached_robot("panda")
    st = robojac.ik.problem._static(robot, None)
    seeds, poses = st.seed_table()
    assert seeds.shape == (512, robot.dof) and poses.shape == (512, 12)
    assert np.all((seeds >= robot.lower) & (seeds <= robot.upper))
    for k in (0, 1, 200, 511):
        T = robot.transform_frame_to_world(seeds[k])
        np.testing.assert_allclose(poses[k, :3], T.translation, atol=1e-12)
        np.testing.assert_allclose(poses[k, 3:], T.rotation.T.reshape(9), atol=1e-12)
    again = robojac.ik.problem._Static(robot, robot.frame_id(None)).seed_table()[0]
    np.testing.assert_array_equal(again, seeds)  # a fixed stream: the same table every time


@pytest.mark.parametrize(
    "name, axes",
    [("panda", None), ("ur5", "x,y,z"), ("ur5", "x,z,rz"), ("panda", "x,y,z,rx,ry,rz")],
)
def test_nearest_seeds_by_a_brute_force_distance(name, axes):
    """The Python ranking and the kernel's against the distance written out here (on the
    partial-rotation task x,z,rz only the positions count)."""
    robot = cached_robot(name)
    st = robojac.ik.problem._static(robot, None)
    task = st.task(parse_axes(axes))
    seeds, _ = st.seed_table()
    rng = np.random.default_rng(5)
    for q in robot.random_configurations(4, rng):
        T = robot.transform_frame_to_world(q)
        vec = np.concatenate([T.translation, T.rotation.T.reshape(9)])
        expected = _brute_force_nearest(robot, seeds, T.translation, T.rotation, task["axes"])
        assert list(st.nearest_seeds(task, vec)[0]) == expected
        assert list(st.nearest_seeds(task, vec, st.kernel())[0]) == expected


def test_a_task_without_a_measured_row_restarts_at_random():
    robot = cached_robot("ur5")
    st = robojac.ik.problem._static(robot, None)
    task = st.task(parse_axes("rx,rz"))
    assert st.seed_weights(task) is None
    assert st.nearest_seeds(task, np.zeros(12)).shape == (1, 0)


def test_first_restarts_start_from_the_nearest_seeds():
    """planar_3r cannot reach (5, 0) (reach 4): every start stalls. Starts 1-3 begin at the
    seeds nearest the target, in that order; start 4 at a random configuration."""
    robot = cached_robot("planar_3r")
    st = robojac.ik.problem._static(robot, None)
    seeds, _ = st.seed_table()
    goal = np.array([5.0, 0.0, 0.0])
    nearest = _brute_force_nearest(robot, seeds, goal, np.eye(3), ("x", "y"))
    for method in ("lm", "dls"):
        result = solve_ik(
            robot, goal, axes="x,y", method=method, q0=[0.3, 0.2, 0.1], restarts=4, trace=True
        )
        first = {}
        for row in result.trace:
            first.setdefault((row.start, row.polish), row.q)
        for r in (1, 2, 3):
            np.testing.assert_array_equal(first[(r, False)], seeds[nearest[r - 1]])
        assert not any(np.array_equal(first[(4, False)], s) for s in seeds)


@pytest.mark.parametrize("kinematics", ["pinocchio", NUMBA])
def test_seeded_restarts_are_the_same_in_batch_and_single_solves(kinematics):
    """With at most 3 restarts no random start is drawn: batch and single solves of unreachable
    targets (every start stalls) start from the same seeds and end alike, restarts and
    iterations included; on panda the finger (off the tool's chain) keeps its start."""
    robot = cached_robot("panda")
    finger = robot.dof_names.index("panda_finger_joint1")
    rng = np.random.default_rng(8)
    far = [target_pose([1.2 + 0.3 * k, 0.1 * k, 0.4]) for k in range(4)]
    starts = robot.random_configurations(4, rng)
    batch = solve_ik_batch(robot, far, q0=starts, restarts=3, kinematics=kinematics)
    for k in range(4):
        one = solve_ik(robot, far[k], q0=starts[k], restarts=3, kinematics=kinematics)
        assert not one.success and one.restarts == batch.restarts[k] == 3
        assert one.iterations == batch.iterations[k]
        np.testing.assert_allclose(batch.q[k], one.q, atol=1e-9)
        assert batch.q[k, finger] == starts[k, finger]


@pytest.mark.parametrize("seeded", [True, False])
def test_every_path_spends_exactly_the_restarts_allowed(seeded, monkeypatch):
    """Out of reach every start stalls: single solves (both loops) and batches (numpy, kernel)
    use exactly ``restarts`` restarts, the seeded ones and the random ones after them (whose
    pool the kernel draws in a second round). ``seeded=False``: a task with no distance to rank
    seeds by (seed_weights None), every restart random."""
    if not seeded:
        monkeypatch.setattr(robojac.ik.problem._Static, "seed_weights", lambda self, task: None)
    robot = cached_robot("panda")
    far = [target_pose([1.5 + 0.2 * k, 0.0, 0.5]) for k in range(3)]
    kinds = ["pinocchio", "numba"]
    for restarts in (2, 5, 12):
        for kin in kinds:
            one = solve_ik(robot, far[0], restarts=restarts, kinematics=kin)
            assert (one.success, one.restarts) == (False, restarts), kin
        for kin in kinds:
            batch = solve_ik_batch(robot, far, restarts=restarts, kinematics=kin)
            assert not batch.success.any() and list(batch.restarts) == [restarts] * 3, kin


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # |f|^2 ~ 1e400 overflows
def test_a_target_beyond_floating_point_reach_ends_unreachable():
    """A coordinate of 1e200 (on an axis outside the task, too) overflows every seed distance:
    the ranking still names rows of the table and the solve ends without a crash."""
    robot = cached_robot("ur5")
    for axes in ("x,y", "x,y,z"):
        target = [5.0, 0.2, 1e200]
        for kin in ["pinocchio", "numba"]:
            assert not solve_ik(robot, target, axes=axes, restarts=4, kinematics=kin).success
        for kin in ["pinocchio", "numba"]:
            batch = solve_ik_batch(robot, [target] * 2, axes=axes, restarts=4, kinematics=kin)
            assert not batch.success.any() and list(batch.restarts) == [4, 4]
    st = robojac.ik.problem._static(robot, None)
    task = st.task(parse_axes("x,y"))
    vec = np.array([5.0, 0.2, 1e200, *np.eye(3).reshape(9)])
    assert set(st.nearest_seeds(task, vec)[0]) <= set(range(512))
    assert set(st.nearest_seeds(task, vec, st.kernel())[0]) <= set(range(512))


@pytest.mark.parametrize("kinematics", KINEMATICS)
def test_all_solutions_count_postures_of_the_frames_joints_only(kinematics):
    """mimic_gripper: the tool's orientation is Rz(j1) Ry(j2 + j3), its second column
    (-sin j1, cos j1, 0) fixes j1, then j2 + j3 and so j2 (a full-turn range: modulo 2 pi).
    One posture; the finger does not move the tool and keeps its start."""
    robot = cached_robot(MIMIC)
    q = np.array([0.3, 0.5, 0.02])
    target = robot.transform_frame_to_world(q)
    q0 = [0.0, 0.0, 0.01]
    result = solve_ik(robot, target, q0=q0, all_solutions=True, restarts=20, kinematics=kinematics)
    assert result.success and len(result.solutions) == 1
    np.testing.assert_allclose(result.solutions[0][:2], q[:2], atol=1e-9)
    assert result.solutions[0][2] == 0.01


# -- exercise 6.1: postures of the torus robots ------------------------------------------------


def torus_postures(point, l1, l2=1.5, l3=1.0):
    """Closed-form IK of exercise 6.1's robot (robots/README.md):
    P = (rho c1, rho s1, -(l2 s2 + l3 s23)), rho = l1 + l2 c2 + l3 c23, with rho = +-r."""
    x, y, z = point
    r = math.hypot(x, y)
    out = []
    for sign in (1.0, -1.0):
        rho = sign * r
        t1 = math.atan2(sign * y, sign * x)
        a, b = rho - l1, -z
        c3 = (a * a + b * b - l2 * l2 - l3 * l3) / (2 * l2 * l3)
        if abs(c3) > 1:
            continue
        for s in (1.0, -1.0):
            t3 = s * math.acos(c3)
            t2 = math.atan2(b, a) - math.atan2(l3 * math.sin(t3), l2 + l3 * math.cos(t3))
            out.append(wrap([t1, t2, t3]))
    return out


def torus_fk(t, l1, l2=1.5, l3=1.0):
    rho = l1 + l2 * math.cos(t[1]) + l3 * math.cos(t[1] + t[2])
    z = -(l2 * math.sin(t[1]) + l3 * math.sin(t[1] + t[2]))
    return np.array([rho * math.cos(t[0]), rho * math.sin(t[0]), z])


@pytest.mark.parametrize(
    ("name", "l1", "point", "count"),
    [("torus_3r", 3.0, (2.5, 1.2, 0.8), 2), ("torus_3r_short", 1.0, (0.6, 0.5, 0.5), 4)],
)
def test_torus_posture_count(name, l1, point, count):
    exact = torus_postures(point, l1)
    assert len(exact) == count
    robot = cached_robot(name)
    result = solve_ik(robot, list(point), all_solutions=True, restarts=60, seed=1)
    assert result.success and len(result.solutions) == count
    for s in result.solutions:
        np.testing.assert_allclose(torus_fk(s, l1), point, atol=1e-9)
        assert any(np.abs(wrap(s - e)).max() < 1e-6 for e in exact)
    for e in exact:
        assert any(np.abs(wrap(s - e)).max() < 1e-6 for s in result.solutions)


def test_all_solutions_of_the_book_example_are_both_elbows():
    robot = cached_robot("planar_3r")
    target = target_pose([GOAL[0], GOAL[1], 0.0], rpy=[0.0, 0.0, GOAL[2]])
    result = solve_ik(robot, target, axes="x,y,rz", all_solutions=True, restarts=20)
    assert len(result.solutions) == 2
    for e in closed_form_planar(*GOAL):
        assert any(np.abs(wrap(s - e)).max() < 1e-8 for s in result.solutions)


def test_to_dict_matches_the_cli_json_schema():
    d = book_example().to_dict()
    assert set(d) == {
        "success",
        "status",
        "q",
        "iterations",
        "restarts",
        "position_error",
        "orientation_error",
        "within_limits",
        "method",
        "frame",
        "axes",
        "trace",
        "solutions",
    }
    assert set(d["trace"][0]) == {"iteration", "start", "polish", "q", "residual", "step"}
    assert d["trace"][-1]["step"] is None
    assert d["success"] is True and isinstance(d["q"], list)


# -- many targets at once ----------------------------------------------------------------------


@pytest.mark.parametrize(
    "axes", [AXES6, ("x", "y", "z"), ("x", "rz"), ("rx", "ry"), ("y", "rx", "ry", "rz"), ("ry",)]
)
def test_single_check_errors_equal_pinocchio_log3(axes):
    """verify's errors, both ways check.pose_errors runs (Python floats, and compiled in
    _numba.pose_check with the limits test), against numpy + pin.log3 of R R*^T on the task's
    rows: random poses, tiny angles, and angles near a half turn, where the vector part of
    R R*^T no longer fixes the axis."""
    from robojac.ik.check import verify
    from robojac.ik.kernel import _numba_module
    from robojac.ik.problem import _Problem, _static

    robot = cached_robot("ur5")
    st = _static(robot, None)
    rng = np.random.default_rng(5)
    rels = [*rng.normal(size=(30, 3)), np.array([1e-9, -2e-9, 0.0]), np.zeros(3)]
    rels += [np.array([0.3, -0.4, math.sqrt(1 - 0.25)]) * (math.pi - t) for t in (1e-2, 1e-4, 1e-7)]
    rows = [AXES6.index(a) for a in axes]
    for k, rel in enumerate(rels):
        target = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
        T = pin.SE3(pin.exp3(rel) @ target.rotation, target.translation + rng.normal(size=3))
        e = np.concatenate(
            [T.translation - target.translation, pin.log3(T.rotation @ target.rotation.T)]
        )
        pos = [i for i in rows if i < 3]
        rot = [i for i in rows if i >= 3]
        q = robot.random_configuration(k)  # verify's FK pose is T: the placement is patched
        if k % 2:
            q[k % robot.dof] = robot.upper[k % robot.dof] + 0.1  # outside a limit
        for kernel in (None, st.kernel()):
            prob = _Problem.for_pose(st, axes, target.homogeneous)
            prob.kernel = kernel
            with mock.patch.object(pin, "updateFramePlacement", return_value=T):
                ok, pe, oe, inside = verify(prob, q, 1e-6, 1e-6)
            assert inside == robot.within_limits(q)
            assert (pe is None) == (not pos) and (oe is None) == (not rot)
            assert ok == (inside and (pe or 0.0) <= 1e-6 and (oe or 0.0) <= 1e-6)
            if pos:
                assert pe == pytest.approx(np.linalg.norm(e[pos]), rel=1e-12, abs=1e-15), k
            if rot:
                assert oe == pytest.approx(np.linalg.norm(e[rot]), rel=1e-9, abs=1e-12), k
    assert "pose_check" in dir(_numba_module())  # the compiled twin ran


@pytest.mark.parametrize("name", ["ur5", "panda"])
@pytest.mark.parametrize("axes", [AXES6, ("x", "y", "z"), ("x", "rz"), ("rx", "ry"), ("ry",)])
def test_batch_check_errors_equal_pinocchio_log3(axes, name):
    """The batch's independent check, both ways it runs (check.pose_errors in Python floats,
    and compiled in _numba.pose_check_many), against pin.log3 of R R*^T on the task's
    rows at Pinocchio's frame poses: random targets, tiny angles, angles near a half turn, and
    answers outside a limit (Panda) or beyond a full turn (UR5, whose joints all turn fully:
    brought back into the limits first)."""
    from robojac.ik.check import _batch_finish
    from robojac.ik.options import options
    from robojac.ik.problem import _static

    robot = cached_robot(name)
    st = _static(robot, None)
    rng = np.random.default_rng(8)
    rels = [*rng.normal(size=(20, 3)), np.array([1e-9, -2e-9, 0.0]), np.zeros(3)]
    rels += [np.array([0.3, -0.4, math.sqrt(1 - 0.25)]) * (math.pi - t) for t in (1e-2, 1e-4, 1e-7)]
    n = len(rels)
    Q = robot.random_configurations(n, rng)
    if name == "panda":
        Q[1, 2] = robot.upper[2] + 0.1  # outside a limit
    else:
        Q[1, 0] = robot.lower[0] - 0.5  # a full-turn joint beyond its limit: wrapped
        Q[2, 0] = robot.upper[0] + 1e-3
    frames = [robot.transform_frame_to_world(q) for q in Q]
    P = np.array([T.translation + 1e-3 * rng.normal(size=3) for T in frames])
    Rt = np.array([pin.exp3(-rel) @ T.rotation for rel, T in zip(rels, frames)])
    P[0], Rt[0] = frames[0].translation, frames[0].rotation  # an exact answer
    opts = options(method="lm")
    zeros = np.zeros(n, dtype=np.int64)
    rows = [AXES6.index(a) for a in axes]
    pos, rot = [i for i in rows if i < 3], [i for i in rows if i >= 3]
    results = [
        _batch_finish(st, axes, opts, NUMBA, P, Rt, Q, zeros, zeros, zeros, classify=False,
                      kernel=kernel)
        for kernel in (None, st.kernel())
    ]  # fmt: skip
    for res in results:
        for k in range(n):
            T = robot.transform_frame_to_world(res.q[k])
            e = np.concatenate([T.translation - P[k], pin.log3(T.rotation @ Rt[k].T)])
            pe, oe = np.linalg.norm(e[pos]), np.linalg.norm(e[rot])
            inside = robot.within_limits(res.q[k])
            assert res.within_limits[k] == inside
            if pos:
                assert res.position_error[k] == pytest.approx(pe, rel=1e-12, abs=1e-15), k
            if rot:
                assert res.orientation_error[k] == pytest.approx(oe, rel=1e-9, abs=1e-12), k
            assert res.success[k] == (inside and pe <= 1e-6 and oe <= 1e-6), k
    floats, compiled = results
    np.testing.assert_array_equal(floats.q, compiled.q)
    assert floats.success[0]  # the exact answer
    if name == "panda":
        assert not floats.within_limits[1] and floats.within_limits[2:].all()
    else:
        assert floats.within_limits.all()
        turns = (floats.q[1:3, 0] - Q[1:3, 0]) / (2 * math.pi)  # whole turns, not none
        np.testing.assert_allclose(turns, np.round(turns), atol=1e-12)
        assert np.all(np.abs(turns) > 0.5)


@pytest.mark.parametrize("kinematics", ["pinocchio", NUMBA])
def test_batch_solves_many_targets(kinematics):
    robot = cached_robot("ur5")
    rng = np.random.default_rng(21)
    n = 40
    Q = robot.random_configurations(n, rng)
    poses = [robot.transform_frame_to_world(q) for q in Q]
    result = solve_ik_batch(
        robot, poses, q0=robot.random_configurations(n, rng), kinematics=kinematics
    )
    assert len(result) == n and result.kinematics == kinematics
    assert result.success.all() and result.success_rate == 1.0
    for k in range(n):
        T = robot.transform_frame_to_world(result.q[k])
        assert np.linalg.norm(T.translation - poses[k].translation) <= 1e-6
        assert np.linalg.norm(pin.log3(T.rotation @ poses[k].rotation.T)) <= 1e-6
    one = result[3]
    assert isinstance(one, IKResult) and one.success and one.status == "converged"
    d = result.to_dict()
    assert d["count"] == n and len(d["results"]) == n


def test_the_independent_check_has_a_data_no_solver_uses():
    from robojac.ik.problem import _Problem, _static

    robot = cached_robot("panda")
    st = _static(robot, None)
    prob = _Problem(robot, None, ("x", "y", "z"), pin.SE3.Identity())
    assert st.check_data is not st.data and st.check_data is not robot.data
    assert prob.data is st.data  # the solvers'
    assert prob.check_data is st.check_data  # solve_ik's check; solve_ik_batch's reads st


@pytest.mark.parametrize("kinematics", ["pinocchio", "numpy"])
def test_python_loop_batch_is_single_solves(kinematics):
    """Without the kernel a batch is solve_ik's Python loop target after target ("numpy", the
    name of a numpy-batched copy of the method that is gone, means the same): the same
    iterations, restarts and answers wherever no random restart was drawn (the batch draws its
    random starts from one stream for all targets)."""
    robot = cached_robot("panda")
    rng = np.random.default_rng(31)
    n = 30
    poses = [robot.transform_frame_to_world(q) for q in robot.random_configurations(n, rng)]
    starts = robot.random_configurations(n, rng)
    batch = solve_ik_batch(robot, poses, q0=starts, kinematics=kinematics)
    assert batch.success.all() and batch.kinematics == "pinocchio"
    compared = 0
    for k in range(n):
        one = solve_ik(robot, poses[k], q0=starts[k], kinematics="pinocchio")
        if one.restarts <= 3:
            compared += 1
            assert (batch.restarts[k], batch.iterations[k]) == (one.restarts, one.iterations)
            np.testing.assert_array_equal(batch.q[k], one.q)
    assert compared >= 25, compared


@pytest.mark.parametrize("kinematics", ["pinocchio", NUMBA])
def test_batch_flags_the_unreachable_targets_only(kinematics):
    robot = cached_robot("planar_3r")
    positions = np.array([[2.0, 1.0, 0.0], [5.0, 0.0, 0.0], [0.5, -2.5, 0.0], [1.0, 1.0, 0.3]])
    result = solve_ik_batch(robot, positions, restarts=3, kinematics=kinematics)
    assert result.axes == ("x", "y", "z")
    assert result.success.tolist() == [True, False, True, False]
    assert result.position_error[1] == pytest.approx(1.0, abs=1e-6)
    assert result.position_error[3] == pytest.approx(0.3, abs=1e-6)  # z is out of the plane
    assert result.status[1] in ("unreachable", "max_iterations")
    assert np.all(result.q >= robot.lower) and np.all(result.q <= robot.upper)


def test_batch_without_polish_skips_it_alike_on_both_back_ends():
    """polish=False, on the compiled and on the Python loop: the targets every start of which
    stalled end at their best start's end point (fewer iterations than with the polish, which
    runs that start on); the other targets get the same answers. (The two loops draw their
    random restarts in another order, so they are compared each with itself.)"""
    robot = cached_robot("ur5")
    rng = np.random.default_rng(3)
    goals = [robot.transform_frame_to_world(q) for q in robot.random_configurations(10, 4)]
    goals += [target_pose(rng.uniform(-1.5, 1.5, 3), rpy=rng.uniform(-3, 3, 3)) for _ in range(20)]
    kw = dict(restarts=4, seed=7, classify=False)
    runs = {
        (kin, polish): solve_ik_batch(robot, goals, kinematics=kin, polish=polish, **kw)
        for kin in ("pinocchio", NUMBA)
        for polish in (True, False)
    }
    for kin in ("pinocchio", NUMBA):
        on, off = runs[kin, True], runs[kin, False]
        stalled = ~off.success
        assert stalled.sum() >= 5
        assert (off.iterations[stalled] < on.iterations[stalled]).all()  # no polish
        np.testing.assert_array_equal(on.q[~stalled], off.q[~stalled])
        np.testing.assert_array_equal(on.iterations[~stalled], off.iterations[~stalled])


@pytest.mark.parametrize("kinematics", ["pinocchio", NUMBA])
def test_batch_without_classification_gives_the_same_answers(kinematics):
    """classify=False: the same success, q, errors, iterations and restarts; a refused answer
    is 'failed' instead of its reason (which needs a Jacobian per target)."""
    robot = cached_robot("ur5")
    rng = np.random.default_rng(3)
    reach = robot.random_configurations(20, 4)
    goals = [robot.transform_frame_to_world(q) for q in reach]
    goals += [target_pose(rng.uniform(-1.5, 1.5, 3), rpy=rng.uniform(-3, 3, 3)) for _ in range(20)]
    kw = dict(restarts=4, seed=7, kinematics=kinematics)
    a = solve_ik_batch(robot, goals, **kw)
    b = solve_ik_batch(robot, goals, classify=False, **kw)
    assert 0 < a.success.sum() < len(goals)  # both kinds of answer are compared
    np.testing.assert_array_equal(a.success, b.success)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.iterations, b.iterations)
    np.testing.assert_array_equal(a.restarts, b.restarts)
    np.testing.assert_array_equal(a.position_error, b.position_error)
    np.testing.assert_array_equal(a.orientation_error, b.orientation_error)
    assert all(s == "failed" for s, ok in zip(b.status, b.success) if not ok)
    assert all(s == "converged" for s, ok in zip(b.status, b.success) if ok)
    assert {s for s, ok in zip(a.status, a.success) if not ok} <= {
        "unreachable",
        "stalled",
        "max_iterations",
    }


@pytest.mark.parametrize("kinematics", ["pinocchio", NUMBA])
def test_batch_respects_limits_and_mimic_joints(kinematics):
    robot = cached_robot(MIMIC)
    Q = robot.random_configurations(15, 8)
    goals = np.array([robot.frame_position(q) for q in Q])
    q0 = robot.random_configurations(15, 9)
    result = solve_ik_batch(robot, goals, q0=q0, kinematics=kinematics)
    assert result.success.all()
    assert np.all(result.q >= robot.lower) and np.all(result.q <= robot.upper)
    for k in range(len(Q)):
        np.testing.assert_allclose(robot.frame_position(result.q[k]), goals[k], atol=1e-9)


def test_batch_rejects_newton_and_bad_targets():
    robot = cached_robot("planar_3r")
    with pytest.raises(InvalidArgument, match="newton"):
        solve_ik_batch(robot, [[1.0, 1.0, 0.0]], method="newton")
    with pytest.raises(InvalidArgument):
        solve_ik_batch(robot, np.zeros((2, 5)))
    with pytest.raises(InvalidArgument):
        solve_ik_batch(robot, [])


def test_se3_targets_must_hold_a_rotation():
    """pin.SE3 stores any 3x3 matrix; 2 I, a reflection or NaN are not poses (the (4, 4) path
    already refused them)."""
    robot = cached_robot("ur5")
    p = np.array([0.4, 0.2, 0.3])
    bad = [
        pin.SE3(2.0 * np.eye(3), p),
        pin.SE3(np.diag([1.0, 1.0, -1.0]), p),
        pin.SE3(pin.rpy.rpyToMatrix(0.1, 0.2, 0.3) + 1e-4, p),
        pin.SE3(np.eye(3), np.array([np.nan, 0.0, 0.0])),
    ]
    good = pin.SE3(pin.rpy.rpyToMatrix(0.1, 0.2, 0.3), p)
    for T in bad:
        with pytest.raises(InvalidArgument, match="rotation"):
            solve_ik(robot, T)
        with pytest.raises(InvalidArgument, match="pose 1"):
            solve_ik_batch(robot, [good, T])
        with pytest.raises(InvalidArgument, match="rotation|finite"):
            solve_ik(robot, T.homogeneous)
    solve_ik(robot, good)  # a rotation within rounding is accepted


@pytest.mark.parametrize("name", ["panda", CONTINUOUS, MIMIC, "ur5"])
def test_fast_joint_map_equals_robot_to_pinocchio(name):
    from robojac.ik.problem import _static

    robot = cached_robot(name)
    st = _static(robot, None)
    Q = robot.random_configurations(10, 1) * 3.0  # beyond the limits too
    for q in Q:
        np.testing.assert_allclose(st.q_pin(q), robot.to_pinocchio(q), atol=1e-15)
    expected = [robot.to_pinocchio(q) for q in Q]
    np.testing.assert_allclose(st.q_pin(Q), expected, atol=1e-15)  # many rows at once
    stacked = st.q_pin(Q.reshape(2, 5, robot.dof))  # any leading shape
    np.testing.assert_allclose(stacked.reshape(10, -1), expected, atol=1e-15)


@pytest.mark.parametrize("name", ["panda", CONTINUOUS, MIMIC, "rp_planar"])
def test_random_starts_are_robot_random_configurations(name):
    from robojac.ik.problem import _static
    from robojac.ik.restarts import _LazyRng, _random_starts

    robot = cached_robot(name)
    st = _static(robot, None)
    for seed in (0, 7):
        expected = robot.random_configurations(9, np.random.default_rng(seed))
        expected[:, ~st.support] = 0.0  # joints that do not move the frame keep the base
        np.testing.assert_array_equal(_random_starts(st, _LazyRng(seed), 9), expected)
        np.testing.assert_array_equal(_random_starts(st, _LazyRng(seed), 9), expected)  # cached
    if not st.all_support:
        base = np.full(robot.dof, 0.01)
        starts = _random_starts(st, _LazyRng(0), 9, base)
        assert np.all(starts[:, ~st.support] == 0.01)


def test_unsupported_joints_are_named():
    robot = cached_robot("ur5", floating_base=True)
    with pytest.raises(InvalidArgument, match="root_joint"):
        solve_ik(robot, [0.3, 0.2, 0.4])


@pytest.mark.parametrize("kinematics", ["pinocchio", NUMBA])
def test_batch_dls_and_a_time_budget(kinematics):
    robot = cached_robot("puma560")
    Q = robot.random_configurations(20, 12)
    poses = np.array([robot.transform_frame_to_world(q).homogeneous for q in Q])
    q0 = robot.random_configurations(20, 13)
    result = solve_ik_batch(robot, poses, method="dls", q0=q0, kinematics=kinematics)
    assert result.success.all() and result.method == "dls"
    for k in range(len(Q)):
        T = robot.transform_frame_to_world(result.q[k])
        np.testing.assert_allclose(T.homogeneous, poses[k], atol=1e-6)
    late = solve_ik_batch(robot, poses[:3], max_time=1e-9, kinematics=kinematics)
    assert late.status == ("max_time",) * 3 and not late.success.any()


# -- the compiled kernel (numba) ---------------------------------------------------------------

FIXTURES = ["ur5", "panda", "puma560", "planar_3r", "rp_planar", CONTINUOUS, MIMIC]


def kernel_of(robot, frame=None):
    from robojac.ik.problem import _static

    kernel = _static(robot, frame).kernel()
    assert kernel is not None
    return kernel


@pytest.mark.parametrize("name", FIXTURES)
def test_kernel_kinematics_equals_pinocchio(name):
    robot = cached_robot(name)
    kernel = kernel_of(robot)
    Q = robot.random_configurations(25, 17)
    Q[:5] *= 3.0  # beyond the limits too (continuous joints, many turns)
    for q in Q:
        p, R, J = kernel.mod.chain_kinematics(q, kernel.mf)
        T = robot.transform_frame_to_world(q)
        np.testing.assert_allclose(p, T.translation, atol=1e-12)
        np.testing.assert_allclose(R, T.rotation, atol=1e-12)
        np.testing.assert_allclose(J, robojac.jacobian(robot, q), atol=1e-12)


def test_kernel_kinematics_of_another_frame():
    robot = cached_robot("puma560")
    kernel = kernel_of(robot, "wrist_centre")
    for q in robot.random_configurations(10, 3):
        p, _, J = kernel.mod.chain_kinematics(q, kernel.mf)
        np.testing.assert_allclose(p, robot.frame_position(q, "wrist_centre"), atol=1e-12)
        expected = robojac.jacobian(robot, q, frame="wrist_centre")
        np.testing.assert_allclose(J, expected, atol=1e-12)


@pytest.mark.parametrize(
    ("name", "axes"),
    [("ur5", AXES_ALL := ("x", "y", "z", "rx", "ry", "rz")), ("panda", ("x", "y", "z", "rz")),
     ("planar_3r", ("x", "y", "rz")), (MIMIC, ("x", "y", "z")), (CONTINUOUS, ("x", "y"))],
)  # fmt: skip
def test_kernel_residual_and_jacobian_equal_the_python_loop(name, axes):
    from robojac.ik.problem import _Problem

    robot = cached_robot(name)
    kernel = kernel_of(robot)
    rng = np.random.default_rng(5)
    target = robot.transform_frame_to_world(robot.random_configuration(rng))
    prob = _Problem(robot, None, axes, target)
    rows = prob.rows.astype(float)
    for q in robot.random_configurations(15, rng):
        f, J = kernel.mod.task(q, prob.target_vec, rows, prob.has_rot, kernel.mf)
        f_py, J_py = prob.evaluate(q)  # Pinocchio's computeFrameJacobian, log3 and Jlog3
        np.testing.assert_allclose(f, f_py, atol=1e-12)
        np.testing.assert_allclose(J, J_py, atol=1e-10)


@pytest.mark.parametrize("dof", [6, 7, 9])
def test_kernel_unrolled_solve_equals_the_loop_and_numpy(dof):
    """_damped_solve6 (generated, scripts/gen_ik_solve6.py) is the loop version written out:
    the same bits, and it solves (Jf Jf^T + damping I) y = f (numpy's answer where that is
    well conditioned)."""
    from robojac.ik import _numba

    rng = np.random.default_rng(dof)
    for trial in range(40):
        J = rng.normal(size=(6, dof))
        if trial % 4 == 0:
            J[:, 0] = J[:, 1]  # rank-deficient: only the damping keeps it definite
        f = rng.normal(size=6)
        frozen = (rng.random(dof) < 0.3).astype(float)
        damping = 10.0 ** rng.uniform(-9, 1)
        for use_frozen in (False, True):
            y6 = _numba.damped_solve(J, frozen, use_frozen, damping, f, True)
            y = _numba.damped_solve(J, frozen, use_frozen, damping, f, False)
            np.testing.assert_array_equal(y6, y)
            Jf = J * (1.0 - frozen) if use_frozen else J
            A = Jf @ Jf.T + damping * np.eye(6)
            # Cholesky is backward stable: the residual is eps-small relative to |A| |y| even
            # where (rank-deficient J, damping 1e-9) y itself is ill-conditioned
            residual = np.linalg.norm(A @ y6 - f)
            assert residual <= 1e-12 * np.linalg.norm(A) * np.linalg.norm(y6) + 1e-14
            if damping > 1e-3:
                np.testing.assert_allclose(y6, np.linalg.solve(A, f), rtol=1e-9, atol=1e-12)
    J = np.zeros((6, dof))  # not positive definite without damping: NaN, no exception
    assert np.isnan(_numba.damped_solve(J, np.zeros(dof), False, 0.0, np.ones(6), True)).all()


def test_generated_solve_is_up_to_date():
    import subprocess

    script = Path(__file__).resolve().parent.parent / "scripts" / "gen_ik_solve6.py"
    run = subprocess.run([sys.executable, str(script), "--check"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr


@pytest.mark.parametrize(
    "angle",
    [0.0, 1e-7, 1e-4 - 1e-12, 1e-4 + 1e-12, 0.5, math.pi / 2 - 1e-9, math.pi / 2 + 1e-9, 2.5,
     math.pi - 1e-3 - 1e-9, math.pi - 1e-3 + 1e-9, math.pi - 1e-7],
)  # fmt: skip
def test_kernel_rotation_rows_across_its_branches(angle):
    """The residual's rotation rows log3(R R*^T) and their Jacobian Jl^-1(f_rot) omega against
    Pinocchio's log3 and Jlog3 (the Python loop) at rotation errors of chosen angles, on each
    side of every switch of the kernel's formulas (series below 1e-4, the cotangent's two forms
    at pi/2, the axis from the symmetric part beyond pi - 1e-3)."""
    from robojac.ik.problem import _Problem

    robot = cached_robot("ur5")
    kernel = kernel_of(robot)
    rng = np.random.default_rng(9)
    for q in robot.random_configurations(4, rng):
        T = robot.transform_frame_to_world(q)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        # R R*^T = exp3(angle axis): the target's rotation is exp3(-angle axis) R
        target = pin.SE3(pin.exp3(-angle * axis) @ T.rotation, T.translation + 0.1)
        prob = _Problem(robot, None, parse_axes(None), target)
        f, J = kernel.mod.task(q, prob.target_vec, prob.rows.astype(float), True, kernel.mf)
        f_py, J_py = prob.evaluate(q)
        np.testing.assert_allclose(np.linalg.norm(f[3:]), angle, atol=1e-12)
        np.testing.assert_allclose(f, f_py, atol=1e-12)
        np.testing.assert_allclose(J, J_py, atol=1e-9 if angle > 3 else 1e-11)


def test_kernel_sincos_equals_the_library():
    """The kinematics' own sine and cosine against math.sin and math.cos: within 3e-16 over
    many turns (joint angles of continuous joints wander), exact at 0, NaN for NaN and inf,
    the library's beyond 1e15."""
    sincos = robojac.ik.kernel._numba_module().sincos
    rng = np.random.default_rng(4)
    xs = np.concatenate(
        [rng.uniform(-1, 1, 4000), rng.uniform(-200, 200, 4000), np.arange(-64, 65) * math.pi / 4]
    )
    for x in xs:
        s, c = sincos(float(x))
        assert abs(s - math.sin(x)) <= 3e-16 and abs(c - math.cos(x)) <= 3e-16, x
    assert sincos(0.0) == (0.0, 1.0) and sincos(1e-300) == (1e-300, 1.0)
    for bad in (math.nan, math.inf, -math.inf):
        assert all(math.isnan(v) for v in sincos(bad))
    for big in (1e15, -3e17, 1e20, 1e300):  # the library's own answers out there
        assert sincos(big) == (math.sin(big), math.cos(big))


def test_kernel_log3_equals_pinocchio():
    from robojac.ik import _numba

    rng = np.random.default_rng(0)
    vecs = list(rng.normal(size=(200, 3)))
    vecs += [np.array([0, 0, math.pi - 1e-7]), np.array([1e-9, 0, 0]), np.zeros(3)]
    vecs += [np.array([1.0, 1.0, 0.0]) / math.sqrt(2) * (math.pi - 1e-5)]
    vecs += [v / np.linalg.norm(v) * (math.pi - 1e-4) for v in rng.normal(size=(20, 3))]
    for v in vecs:
        R = pin.exp3(v)
        np.testing.assert_allclose(_numba.log3(R), pin.log3(R), atol=1e-10)


@pytest.mark.parametrize("name", ["ur5", "panda", "puma560", MIMIC])
def test_compiled_and_python_loops_take_the_same_steps(name):
    """Operation for operation the same algorithm: on seeded targets both loops end at the same
    joint positions after as many iterations and restarts (rounding may part them on a rare
    target, so a few mismatches are allowed, never a different verdict on success)."""
    robot = cached_robot(name)
    rng = np.random.default_rng(23)
    axes = "x,y,z" if name == MIMIC else None
    same = 0
    n = 12
    for _ in range(n):
        target = robot.transform_frame_to_world(robot.random_configuration(rng))
        q0 = robot.random_configuration(rng)
        a = solve_ik(robot, target, q0=q0, axes=axes, kinematics="numba")
        b = solve_ik(robot, target, q0=q0, axes=axes, kinematics="pinocchio")
        assert a.success and b.success and a.status == b.status == "converged"
        if (a.iterations, a.restarts) == (b.iterations, b.restarts) and np.allclose(
            a.q, b.q, atol=1e-8
        ):
            same += 1
    assert same >= n - 2, same


@pytest.mark.parametrize("method", ["lm", "dls"])
@pytest.mark.parametrize("name", ["ur5", "panda", "puma560", CONTINUOUS, MIMIC])
def test_both_back_ends_run_the_same_method_start_by_start(name, method):
    """One start of the damped method on the same problems, once on Pinocchio's kinematics (the
    Python loop) and once compiled (the chain kernel): the same reason, the same number of
    iterations and the same end point, for reachable targets, targets out of reach (stalls
    against limits and plateaus) and the polish (``plateau=False``); the two kinematics differ
    by rounding only, which may part them on a rare start (at most one in 30 here)."""
    from robojac.ik.damped import _ATTEMPT_CAP, _descend
    from robojac.ik.options import IKOptions
    from robojac.ik.problem import _Problem, _static

    opts = IKOptions(method, tol=1e-10)

    robot = cached_robot(name)
    st = _static(robot, None)
    rng = np.random.default_rng(41)
    axes = ("x", "y", "z") if name in (MIMIC, CONTINUOUS) else AXES6
    targets = [robot.transform_frame_to_world(q) for q in robot.random_configurations(20, rng)]
    far = pin.SE3(np.eye(3), np.array([3.0, 0.5, 0.4]))
    targets += [far] * 10
    starts = robot.random_configurations(len(targets), rng)
    reasons = set()
    differ = 0
    for k, (T, q0) in enumerate(zip(targets, starts)):
        ends = []
        for kernel in (None, st.kernel()):
            prob = _Problem(robot, None, axes, T)
            prob.kernel = kernel
            att = _descend(
                prob, prob.clip(q0), opts, budget=_ATTEMPT_CAP, deadline=None,
                cap=_ATTEMPT_CAP, plateau=k % 4 != 3,  # every fourth start as the polish runs
            )  # fmt: skip
            ends.append(att)
        a, b = ends
        reasons.add(a.reason)
        if (a.reason, a.iterations) != (b.reason, b.iterations) or not np.allclose(
            a.theta, b.theta, atol=1e-8
        ):
            differ += 1
    assert differ <= 1, differ
    assert {"converged", "stalled"} <= reasons  # both kinds of end were compared


def test_compiled_batch_equals_single_solves():
    robot = cached_robot("panda")
    rng = np.random.default_rng(31)
    Q = robot.random_configurations(30, rng)
    poses = [robot.transform_frame_to_world(q) for q in Q]
    starts = robot.random_configurations(30, rng)
    batch = solve_ik_batch(robot, poses, q0=starts, kinematics="numba")
    assert batch.kinematics == "numba" and batch.success.all()
    compared = 0
    for k in range(len(Q)):
        one = solve_ik(robot, poses[k], q0=starts[k], kinematics="numba")
        if one.restarts <= 3:  # the same starts (the first, then seeds), the same loop
            compared += 1
            assert batch.restarts[k] == one.restarts
            assert batch.iterations[k] == one.iterations
            np.testing.assert_allclose(batch.q[k], one.q, atol=1e-12)
    assert compared >= 20, compared  # not vacuous (27 of the 30 today)


@pytest.mark.parametrize("kinematics", ["pinocchio", NUMBA])
def test_batch_clips_q0_as_solve_ik_does(kinematics):
    """A start beyond the range of a full-turn joint (ur5: [-2 pi, 2 pi]) is clipped into it by
    solve_ik_batch as by solve_ik, so both start from the same point."""
    robot = cached_robot("ur5")
    rng = np.random.default_rng(4)
    n = 60
    poses = [robot.transform_frame_to_world(q) for q in robot.random_configurations(n, rng)]
    starts = robot.random_configurations(n, rng)
    starts[:, 0], starts[:, 3] = 7.5, -8.0
    batch = solve_ik_batch(robot, poses, q0=starts, kinematics=kinematics)
    assert batch.success.all()
    single = "numba" if kinematics == "numba" else "pinocchio"
    compared = same = 0
    for k in range(n):
        one = solve_ik(robot, poses[k], q0=starts[k], kinematics=single)
        if one.restarts == 0 and batch.restarts[k] == 0:
            compared += 1
            same += one.iterations == batch.iterations[k] and np.allclose(
                one.q, batch.q[k], atol=1e-9
            )
    assert compared >= 20, compared
    assert same >= compared - 3, (same, compared)  # 2 of 36 when the batch did not clip


def test_compiled_all_solutions_count_the_postures():
    robot = cached_robot("torus_3r_short")
    result = solve_ik(
        robot, [0.6, 0.5, 0.5], all_solutions=True, restarts=60, seed=1, kinematics="numba"
    )
    assert result.success and len(result.solutions) == 4


def test_kinematics_argument_is_validated():
    robot = cached_robot("planar_3r")
    with pytest.raises(InvalidArgument, match="kinematics"):
        solve_ik(robot, [1.0, 1.0, 0.0], axes="x,y", kinematics="cuda")
    with pytest.raises(InvalidArgument, match="kinematics"):
        solve_ik_batch(robot, [[1.0, 1.0, 0.0]], kinematics="cuda")
    with pytest.raises(InvalidArgument, match="trace"):
        solve_ik(robot, [1.0, 1.0, 0.0], axes="x,y", trace=True, kinematics="numba")
    target = target_pose([2.5, 1.5, 0.0], rpy=[0, 0, 1.0])
    with pytest.raises(InvalidArgument, match="newton"):
        solve_ik(robot, target, axes="x,y,rz", method="newton", kinematics="numba")


def test_auto_switches_to_the_kernel_after_enough_targets(monkeypatch):
    import robojac.ik.kernel as ik
    from robojac.ik.problem import _static

    monkeypatch.setattr(ik, "_NUMBA", None)  # as in a fresh process
    monkeypatch.setattr(ik, "_auto_targets", 0)
    robot = robojac.load("planar_3r")
    st = _static(robot, None)
    assert ik._auto_kernel(st, 1) is None  # one target: not worth numba's import
    assert ik._auto_kernel(st, ik._AUTO_AFTER) is not None  # a large batch is
    assert ik._auto_kernel(st, 1) is not None  # and once loaded it stays in use


def test_kernel_names_the_rules_it_compiles():
    """numba's cache is keyed to _numba.py alone: it must name the rules it compiles from
    damped.py, so that an edit of a rule recompiles the kernel instead of loading stale code."""
    from robojac.ik import _numba, damped

    digest = damped.rules_digest()
    assert digest == _numba.RULES_SHA256, f"set RULES_SHA256 = {digest!r} in robojac/ik/_numba.py"


def test_kernel_load_covers_every_signature_solves_use():
    """_numba.load() compiles or loads (announcing it when slow) every entry point with the
    argument types of the real calls: solves and batches (restarts, seeds, polish) add none."""
    from robojac.ik import _numba

    _numba.load()
    entry = [_numba.descend, _numba.nearest_seeds, _numba._descend_many, _numba._solve_many]
    entry += [_numba.solve_one, _numba.solve_pose, _numba.workspace_shape, _numba.pose_check]
    entry += [_numba.pose_check_many]
    before = {f: set(f.signatures) for f in entry}
    robot = cached_robot("panda")
    far = target_pose([1.5, 0.0, 0.5])
    near = robot.transform_frame_to_world(robot.random_configuration(2))
    solve_ik(robot, far, restarts=5, kinematics="numba")
    solve_ik(robot, near, kinematics="numba")
    starts = robot.random_configurations(2, np.random.default_rng(3))
    frozen = starts[0].copy()
    frozen.setflags(write=False)
    for q0 in (starts[0], starts[:, ::1][1], frozen, np.repeat(starts[1], 2)[::2]):  # strided
        solve_ik(robot, near, q0=q0, kinematics="numba")  # remembered: solve_pose, or not
        solve_ik(robot, near.homogeneous, q0=q0, kinematics="numba")
    solve_ik_batch(robot, [far, near] * 3, restarts=12, kinematics="numba")
    solve_ik_batch(robot, [[1.5, 0.0, 0.5]] * 2, method="dls", restarts=2, kinematics="numba")
    assert {f: set(f.signatures) for f in entry} == before


def test_slow_kernel_loading_says_so_on_stderr(monkeypatch, capsys):
    """Loading (or compiling) the kernel never happens silently: past _SLOW seconds one line
    on stderr says what is going on, and an entry point that slow (a compilation) has the
    others compiled with it; a fast load prints nothing and loads what was asked only."""
    import time as _time

    from robojac.ik import _numba

    slow = {"a": lambda: _time.sleep(0.4), "b": lambda: None}  # a: as a compile would
    monkeypatch.setattr(_numba, "_EXERCISES", slow)
    monkeypatch.setattr(_numba, "_loaded", set())
    monkeypatch.setattr(_numba, "_SLOW", 0.05)
    assert _numba.load(("a",)) >= 0.4
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("robojac: loading the compiled IK solver")
    assert _numba._loaded == {"a", "b"}
    assert _numba.load(("a",)) == 0.0  # loaded already: nothing to do
    monkeypatch.setattr(_numba, "_EXERCISES", {"a": lambda: None, "b": lambda: None})
    monkeypatch.setattr(_numba, "_loaded", set())
    monkeypatch.setattr(_numba, "_SLOW", 5.0)
    _numba.load(("a",))
    assert capsys.readouterr().err == ""
    assert _numba._loaded == {"a"}


@pytest.mark.parametrize("kinematics", ["pinocchio", NUMBA])
def test_solves_from_two_threads_on_one_robot_judge_their_own_answers(kinematics):
    """Two threads solving targets on one robot at once, Python switching threads every
    microsecond (a solve's steps share the robot's IK data, the check's and the kernel's
    buffers): every verdict agrees with a fresh Pinocchio forward kinematics of the answer
    returned (without the lock of _Static a few of 600 did not)."""
    robot = robojac.load("ur5")  # its own: the threads and nothing else use it
    frame = robot.model.getFrameId(robot.tool_frame)
    Q = robot.random_configurations(600, np.random.default_rng(3))
    targets = [robot.transform_frame_to_world(q) for q in Q]
    far = target_pose([3.0, 0.0, 0.0])  # refused: a verdict of the other kind
    targets[::50] = [far] * len(targets[::50])
    solve_ik(robot, targets[1], kinematics=kinematics)  # the plan, the kernel, the seeds
    wrong: list[tuple[int, bool, float, float]] = []

    def solve(first: int) -> None:
        data = robot.model.createData()  # this thread's own judge
        for k in range(first, len(targets), 2):
            res = solve_ik(robot, targets[k], restarts=3, kinematics=kinematics)
            pin.forwardKinematics(robot.model, data, robot.to_pinocchio(res.q))
            M = pin.updateFramePlacement(robot.model, data, frame)
            pe = float(np.linalg.norm(M.translation - targets[k].translation))
            oe = float(np.linalg.norm(pin.log3(M.rotation @ targets[k].rotation.T)))
            if res.success != (pe <= 1e-6 and oe <= 1e-6 and robot.within_limits(res.q)):
                wrong.append((k, res.success, pe, oe))

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        import threading

        threads = [threading.Thread(target=solve, args=(j,)) for j in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(interval)
    assert wrong == []


_THREADED_BATCHES = """if True:
    import json
    import threading

    import numba
    import numpy as np

    import robojac

    robot = robojac.load("ur5")
    Q = robot.random_configurations(300, np.random.default_rng(3))
    targets = [robot.transform_frame_to_world(q) for q in Q]
    solved = {}

    def batch(k):
        res = robojac.solve_ik_batch(robot, targets, kinematics="numba", seed=k)
        solved[k] = int(res.success.sum())

    threads = [threading.Thread(target=batch, args=(k,)) for k in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    print(json.dumps({"layer": numba.threading_layer(), "solved": solved}))
"""


def test_batches_from_several_threads_on_numbas_fallback_threading_layer():
    """Three Python threads solving batches at once, on numba's fallback threading layer
    (workqueue, where neither TBB nor OpenMP is found), which aborts the process when two
    threads launch parallel code at the same time: the batches' launches take turns
    (``_numba._parallel``; without it the process aborted), and each solves every target."""
    import json
    import os
    import subprocess

    env = {**os.environ, "NUMBA_THREADING_LAYER": "workqueue"}
    run = subprocess.run(
        [sys.executable, "-c", _THREADED_BATCHES], capture_output=True, text=True, env=env
    )
    assert run.returncode == 0, run.stderr[-2000:]
    out = json.loads(run.stdout.splitlines()[-1])
    assert out["layer"] == "workqueue"
    assert out["solved"] == {"0": 300, "1": 300, "2": 300}


_FRESH_BATCH = """if True:
    import json
    import sys

    import numba
    import numpy as np

    import robojac
    from robojac.ik import _numba

    robot = robojac.load("ur5")
    Q = robot.random_configurations(20, np.random.default_rng(3))
    res = robojac.solve_ik_batch(robot, [robot.transform_frame_to_world(q) for q in Q],
                                 kinematics="numba")
    out = {"ok": bool(res.success.all()), "loaded": sorted(_numba._loaded),
           "scipy_linalg": "scipy.linalg" in sys.modules}

    @numba.njit
    def dot(a, b):
        return np.dot(a, b)

    a, v = np.arange(6.0).reshape(2, 3), np.array([0.5, -1.0, 2.0])
    out["matrix_error"] = float(np.abs(dot(a, a.T) - a @ a.T).max())
    out["vv"] = float(dot(v, v))
    # an entry point loaded after numba's registries (the compilation of dot) were refreshed
    out["single"] = bool(robojac.solve_ik(robot, robot.transform_frame_to_world(Q[0]),
                                          kinematics="numba").success)
    out["loaded_after"] = sorted(_numba._loaded)
    print(json.dumps(out))
"""


def test_fresh_process_batch_loads_its_entry_point_and_numba_keeps_blas():
    """In a fresh process a batch loads the machine code it calls, not every entry point, and
    without numba's registries (they import scipy.linalg); numba code of the same process that
    needs them, and BLAS (np.dot of matrices, of vectors), still compiles and agrees with numpy,
    and an entry point loaded after that still solves."""
    import importlib.util
    import json
    import subprocess

    run = subprocess.run([sys.executable, "-c", _FRESH_BATCH], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout.splitlines()[-1])
    assert out["ok"]
    assert {"solve_many", "pose_check_many"} <= set(out["loaded"])  # the solver, the check
    batch = {"workspace_shape", "solve_many", "descend_many", "pose_check_many"}
    assert set(out["loaded"]) <= batch
    if importlib.util.find_spec("scipy") is not None:
        assert not out["scipy_linalg"]
    assert out["matrix_error"] <= 1e-12
    assert out["vv"] == pytest.approx(0.25 + 1.0 + 4.0, abs=1e-12)
    assert out["single"] and "solve_one" in out["loaded_after"]


_FRESH_SINGLES = """if True:
    import json
    import sys

    import robojac
    from robojac.ik import _numba

    robot = robojac.load("ur5")
    targets = [robot.transform_frame_to_world(q) for q in robot.random_configurations(3, 4)]
    ok = [robojac.solve_ik(robot, T, kinematics="numba").success for T in targets]
    print(json.dumps({"ok": all(ok), "loaded": sorted(_numba._loaded),
                      "scipy_linalg": "scipy.linalg" in sys.modules}))
"""


def test_fresh_process_single_solves_load_their_entry_points_without_numbas_registries():
    """In a fresh process a loop of single solves (the first sets up, the next are remembered
    and start with solve_pose) loads the machine code it calls without numba's typing
    registries (they import scipy.linalg: ~0.25 s more on the second solve)."""
    import importlib.util
    import json
    import subprocess

    run = subprocess.run([sys.executable, "-c", _FRESH_SINGLES], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout.splitlines()[-1])
    assert out["ok"]
    assert {"solve_one", "solve_pose", "pose_check"} <= set(out["loaded"])
    if importlib.util.find_spec("scipy") is not None:
        assert not out["scipy_linalg"]


def test_batch_check_tidies_full_turn_joints_as_single_solves_do():
    """The batch's independent check brings angles of full-turn joints (the UR5's, +-2 pi) that
    a solver left outside their range back by whole turns, as ``_Problem.tidy`` (single solves,
    joint by joint) does, and judges the tidied q: the same pose, so every answer succeeds."""
    from robojac.ik.check import _batch_finish
    from robojac.ik.options import options
    from robojac.ik.problem import _Problem, _static

    robot = cached_robot("ur5")
    st = _static(robot, None)
    assert st.has_wraps
    rng = np.random.default_rng(5)
    Q = robot.random_configurations(40, rng)
    poses = np.array([robot.transform_frame_to_world(q).homogeneous for q in Q])
    turns = rng.integers(-2, 3, size=Q.shape)
    turns[::2] = 0  # half of the answers inside already
    theta = Q + 2 * math.pi * turns
    P, Rt = poses[:, :3, 3], poses[:, :3, :3]
    it = np.zeros(len(Q), dtype=np.int64)
    res = _batch_finish(st, AXES6, options(), "numba", P, Rt, theta, it, it, it)
    assert res.success.all() and res.within_limits.all()
    for k in range(len(Q)):
        prob = _Problem.for_target(st, AXES6, P[k], Rt[k])
        np.testing.assert_allclose(res.q[k], prob.tidy(theta[k]), atol=1e-12)
    assert (np.abs(res.q - theta) > 1.0).any()  # not vacuous: some angles were moved


@pytest.mark.parametrize("name, axes", [("ur5", None), ("panda", None), ("ur5", "x,y,z,rz")])
def test_a_solve_with_remembered_setup_equals_one_without(name, axes):
    """solve_ik remembers the set-up of its compiled path per arguments (solve._PLANS): the
    second and later solves with the same arguments skip it. Each such answer is the one a
    solve without a remembered set-up gives (the same q, iterations, restarts, status)."""
    from robojac.ik import solve as solve_mod

    robot = cached_robot(name)
    rng = np.random.default_rng(17)
    targets = [robot.transform_frame_to_world(q) for q in robot.random_configurations(12, rng)]
    targets.append(target_pose([3.0, 0.0, 0.5], rpy=[0.1, 0.2, 0.3]))  # out of reach: restarts
    starts = robot.random_configurations(len(targets), rng)
    solve_ik(robot, targets[0], q0=starts[0], axes=axes, kinematics=NUMBA)  # loads the kernel
    planned = [
        solve_ik(robot, t, q0=s, axes=axes, kinematics=NUMBA) for t, s in zip(targets, starts)
    ]
    assert any(k[0] == id(robot) for k in solve_mod._PLANS)
    fresh = []
    for t, s in zip(targets, starts):
        solve_mod._PLANS.clear()
        fresh.append(solve_ik(robot, t, q0=s, axes=axes, kinematics=NUMBA))
    # a pin.SE3 target takes the kernel's solve_pose first (solve._posed); a (4, 4) matrix
    # and a default start the other remembered path
    matrices = [solve_ik(robot, t.homogeneous, q0=s, axes=axes, kinematics=NUMBA)
                for t, s in zip(targets, starts)]  # fmt: skip
    neutral = [solve_ik(robot, t, axes=axes, kinematics=NUMBA) for t in targets[:4]]
    solve_mod._PLANS.clear()
    neutral_fresh = []
    for t in targets[:4]:
        solve_mod._PLANS.clear()
        neutral_fresh.append(solve_ik(robot, t, axes=axes, kinematics=NUMBA))
    pairs = [*zip(planned, fresh), *zip(matrices, fresh), *zip(neutral, neutral_fresh)]
    for a, b in pairs:
        np.testing.assert_array_equal(a.q, b.q)
        assert (a.iterations, a.restarts, a.status, a.success) == (
            b.iterations,
            b.restarts,
            b.status,
            b.success,
        )
        assert a.position_error == b.position_error
        assert a.orientation_error == b.orientation_error
    assert planned[-1].restarts > 0 and sum(r.success for r in planned) >= len(targets) - 1


def test_a_remembered_setup_still_refuses_bad_targets_and_starts():
    """The kernel's solve_pose refuses what the general path refuses (a pin.SE3 without a
    rotation, or not finite; a start not finite or of the wrong size), and the general path then
    says what is wrong, as without a remembered set-up."""
    from robojac.ik import solve as solve_mod

    robot = cached_robot("ur5")
    good = robot.transform_frame_to_world(robot.random_configuration(3))
    q0 = robot.random_configuration(4)
    solve_ik(robot, good, q0=q0, kinematics=NUMBA)
    solve_ik(robot, good, q0=q0, kinematics=NUMBA)
    assert any(k[0] == id(robot) for k in solve_mod._PLANS)
    sheared = pin.SE3(good.rotation @ np.diag([1.0, 1.0, 1.01]), good.translation)
    flipped = pin.SE3(good.rotation @ np.diag([1.0, 1.0, -1.0]), good.translation)
    far = pin.SE3(good.rotation, np.array([np.nan, 0.0, 0.0]))
    for bad in (sheared, flipped, far):
        with pytest.raises(InvalidArgument, match="rotation matrix"):
            solve_ik(robot, bad, q0=q0, kinematics=NUMBA)
    for start in (np.full(robot.dof, np.nan), np.append(q0, 0.0), np.array([np.inf, *q0[1:]])):
        with pytest.raises(InvalidConfiguration):
            solve_ik(robot, good, q0=start, kinematics=NUMBA)
    assert solve_ik(robot, good, q0=q0, kinematics=NUMBA).success  # still planned and fine
