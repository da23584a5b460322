"""Planar mechanisms are analysed in their plane (issue 12, item 5).

Closed forms: a planar 2R arm (links l1, l2) has det J = l1 l2 sin q2 for its position task,
the book's planar 3R arm det J = l1 l2 sin theta2 for (x, y, Phi) (chapter 6), the RP arm of
exercise 6.3(ii) J = [[-(1+d) sin t, cos t], [(1+d) cos t, sin t]], det J = -(1 + d). Stretched
out (q2 = 0) the 2R arm is singular; with all six Jacobian rows it never is (rank 2 of 2).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import DATA, cached_robot

import robojac
from robojac.cli import main
from robojac.ik import solve_ik, target_pose
from robojac.planar import default_ik_axes, detect_plane, square_ik_axes
from robojac.propagation import propagate_errors
from robojac.singularity import singularity, task_for
from robojac.sweep import sweep

L1, L2 = 1.0, 0.7
BASE_RPY = (0.4, -0.7, 1.1)  # a plane not aligned with any world plane
BASE_XYZ = (0.3, -0.2, 0.5)


def arm_urdf(n: int = 2, *, rpy=(0.0, 0.0, 0.0), xyz=(0.0, 0.0, 0.0), tilt: float = 0.0) -> str:
    """A planar nR arm (links 1.0, 0.7, 0.5 m along x, axes z), its base turned by ``rpy``
    and moved by ``xyz``; ``tilt`` [rad] turns the last joint's axis about x."""
    lengths = [L1, L2, 0.5][:n]
    links = "".join(f'<link name="l{i}"/>' for i in range(n + 1))
    joints = [
        '<link name="world_base"/><joint name="mount" type="fixed"><parent link="world_base"/>'
        f'<child link="l0"/><origin xyz="{" ".join(map(str, xyz))}" '
        f'rpy="{" ".join(map(str, rpy))}"/></joint>'
    ]
    offset = 0.0
    for i in range(n):
        axis = "0 0 1" if i < n - 1 or tilt == 0 else f"0 {-math.sin(tilt)} {math.cos(tilt)}"
        joints.append(
            f'<joint name="q{i + 1}" type="revolute"><parent link="l{i}"/>'
            f'<child link="l{i + 1}"/><origin xyz="{offset} 0 0"/><axis xyz="{axis}"/>'
            '<limit lower="-3.14159" upper="3.14159" effort="1" velocity="1"/></joint>'
        )
        offset = lengths[i]
    tool = (
        '<link name="tool"/><joint name="tool_joint" type="fixed">'
        f'<parent link="l{n}"/><child link="tool"/><origin xyz="{offset} 0 0"/></joint>'
    )
    return f'<robot name="arm{n}r">{links}{"".join(joints)}{tool}</robot>'


@pytest.fixture(scope="module")
def arm2():
    return robojac.load(arm_urdf(2))


@pytest.fixture(scope="module")
def tilted2():
    return robojac.load(arm_urdf(2, rpy=BASE_RPY, xyz=BASE_XYZ))


@pytest.fixture(scope="module")
def tilted3():
    return robojac.load(arm_urdf(3, rpy=BASE_RPY, xyz=BASE_XYZ))


def base_rotation() -> np.ndarray:
    return pin.rpy.rpyToMatrix(*BASE_RPY)


def closed_form_2r(q) -> np.ndarray:
    """(2, 2) position Jacobian of the 2R arm in its own plane axes."""
    q1, q2 = q
    return np.array(
        [
            [-L1 * math.sin(q1) - L2 * math.sin(q1 + q2), -L2 * math.sin(q1 + q2)],
            [L1 * math.cos(q1) + L2 * math.cos(q1 + q2), L2 * math.cos(q1 + q2)],
        ]
    )


# --------------------------------------------------------------------------------------------
# detection


def test_detects_the_plane_of_the_book_robots_and_nothing_else():
    for name, dof, task in (("planar_3r", 3, ("x", "y", "rz")), ("rp_planar", 2, ("x", "y"))):
        plane = detect_plane(cached_robot(name))
        assert plane is not None and plane.aligned == 2 and plane.dof == dof
        assert plane.task == task and plane.world_axes() == task
        assert plane.normal.tolist() == [0.0, 0.0, 1.0]
    for name in ("puma560", "wrist_3r", "torus_3r", "ur5"):
        assert detect_plane(cached_robot(name)) is None, name
    assert detect_plane(robojac.load("planar_3r", floating_base=True)) is None


def test_detection_uses_a_tolerance():
    # a URDF's rounded axis (1e-9 off) is still parallel; 1e-3 off is not
    assert detect_plane(robojac.load(arm_urdf(2, tilt=1e-9))) is not None
    assert detect_plane(robojac.load(arm_urdf(2, tilt=1e-3))) is None


def test_a_tilted_plane_is_found_with_its_normal(tilted2):
    plane = detect_plane(tilted2)
    n = base_rotation()[:, 2]
    assert plane.aligned is None and plane.dof == 2
    np.testing.assert_allclose(plane.normal, n, atol=1e-15)
    E = plane.axes
    np.testing.assert_allclose(E.T @ E, np.eye(3), atol=1e-15)
    np.testing.assert_allclose(np.cross(E[:, 0], E[:, 1]), n, atol=1e-15)
    # the tool stays in the plane through its zero-configuration position
    for q in tilted2.random_configurations(5, 1):
        assert abs(n @ (tilted2.frame_position(q) - plane.point)) < 1e-12


# --------------------------------------------------------------------------------------------
# singularity


@pytest.mark.parametrize("seed", range(5))
def test_2r_arm_task_is_its_position_and_det_is_l1_l2_sin_q2(arm2, seed):
    q = np.random.default_rng(seed).uniform(-3, 3, 2)
    r = singularity(arm2, q)
    assert r.labels == ("vx", "vy") and r.plane is not None
    assert r.determinant == pytest.approx(L1 * L2 * math.sin(q[1]), abs=1e-12)
    np.testing.assert_allclose(r.jacobian, closed_form_2r(q), atol=1e-12)


def test_stretched_2r_arm_is_singular_by_default_and_regular_in_six_rows(arm2):
    r = singularity(arm2, [0.0, 0.0])
    assert r.singular and r.rank == 1
    assert r.lost_directions[0].text == "no translation along +x"  # it cannot move along itself
    full = singularity(arm2, [0.0, 0.0], axes="all")
    assert not full.singular and full.rank == 2 and full.plane is None


@pytest.mark.parametrize("seed", range(5))
def test_book_planar_robots_closed_forms(seed):
    rng = np.random.default_rng(seed)
    t = rng.uniform(-3, 3, 3)
    r = singularity(cached_robot("planar_3r"), t)
    assert r.labels == ("vx", "vy", "wz")
    assert r.determinant == pytest.approx(2.0 * 1.0 * math.sin(t[1]), abs=1e-12)  # l1 l2 sin
    explicit = singularity(cached_robot("planar_3r"), t, axes="x,y,rz")
    np.testing.assert_array_equal(r.singular_values, explicit.singular_values)
    theta, d = rng.uniform(-3, 3), rng.uniform(-0.5, 1.5)
    r = singularity(cached_robot("rp_planar"), [theta, d])
    expected = [
        [-(1 + d) * math.sin(theta), math.cos(theta)],
        [(1 + d) * math.cos(theta), math.sin(theta)],
    ]
    np.testing.assert_allclose(r.jacobian, expected, atol=1e-12)
    assert r.determinant == pytest.approx(-(1 + d), abs=1e-12)


@pytest.mark.parametrize("reference", ["local_world_aligned", "world", "local", "screw"])
def test_tilted_2r_arm_gives_the_plane_results(tilted2, reference):
    for q in [np.zeros(2), *tilted2.random_configurations(4, 2)]:
        r = singularity(tilted2, q, reference=reference)
        assert r.labels in (("vu", "vv"), ("su", "sv"))
        assert r.plane is not None
        s = np.linalg.svd(closed_form_2r(q), compute_uv=False)
        if reference in ("local_world_aligned", "local"):
            np.testing.assert_allclose(r.singular_values, s, atol=1e-12)
            assert r.determinant == pytest.approx(L1 * L2 * math.sin(q[1]), abs=1e-12)
        else:  # the linear rows are the velocity of the body point at the world origin
            J6 = robojac.jacobian(tilted2, q, None, reference)
            rows = slice(0, 3) if reference == "world" else slice(3, 6)
            plane = detect_plane(tilted2)
            np.testing.assert_allclose(r.jacobian, plane.axes[:, :2].T @ J6[rows], atol=1e-12)
    assert singularity(tilted2, [0.3, 0.0]).singular


def test_tilted_3r_arm_task_includes_the_rotation_about_the_normal(tilted3):
    q = [0.2, 0.9, -0.4]
    r = singularity(tilted3, q)
    assert r.labels == ("vu", "vv", "wn")
    plain = singularity(robojac.load(arm_urdf(3)), q)
    assert plain.labels == ("vx", "vy", "wz")
    np.testing.assert_allclose(r.singular_values, plain.singular_values, atol=1e-12)
    assert r.determinant == pytest.approx(plain.determinant, abs=1e-12)
    assert r.determinant == pytest.approx(L1 * L2 * math.sin(0.9), abs=1e-12)
    task = task_for(tilted3)
    n = base_rotation()[:, 2]
    np.testing.assert_allclose(task.matrix[2, 3:], n, atol=1e-15)  # wn: rotation about n


# --------------------------------------------------------------------------------------------
# errors, sweep, report


def test_errors_use_the_planar_task(arm2, tilted2):
    r = propagate_errors(arm2, [0.3, 0.8], 0.01, kind="sigma", monte_carlo=200)
    assert r.labels == ("dx", "dy") and r.ellipsoid_orientation is None
    J = closed_form_2r([0.3, 0.8])
    np.testing.assert_allclose(r.covariance, 1e-4 * J @ J.T, atol=1e-16)
    assert r.position_error == pytest.approx(0.01 * np.linalg.norm(J), rel=1e-12)
    assert r.ellipsoid_position.semi_axes == pytest.approx(
        0.01 * np.linalg.svd(J, compute_uv=False), rel=1e-9
    )
    t = propagate_errors(tilted2, [0.3, 0.8], 0.01, kind="sigma", monte_carlo=200)
    assert t.labels == ("du", "dv") and t.plane is not None
    assert t.position_error == pytest.approx(r.position_error, rel=1e-12)
    # the principal directions are world vectors in the tilted plane
    n = base_rotation()[:, 2]
    assert np.abs(n @ t.ellipsoid_position.axes).max() < 1e-12
    assert t.monte_carlo.relative_deviation < 0.05


@pytest.mark.parametrize("reference", ["local_world_aligned", "screw"])
def test_sweep_of_a_tilted_arm_matches_the_closed_form(tilted2, reference):
    res = sweep(tilted2, samples=300, seed=1, reference=reference, progress=False)
    assert res.plane is not None and res.rows in (("vu", "vv"), ("su", "sv"))
    for q, s in zip(res.q[:40], res.singular_values[:40]):
        expected = singularity(tilted2, q, reference=reference).singular_values
        np.testing.assert_allclose(s, expected, rtol=1e-9, atol=1e-12)
    if reference == "local_world_aligned":
        closed = np.array([abs(L1 * L2 * math.sin(q2)) for _, q2 in res.q])
        np.testing.assert_allclose(res.manipulability, closed, rtol=1e-9, atol=1e-12)


def test_sweep_finds_the_2r_arm_near_singular(arm2):
    res = sweep(arm2, samples=2000, seed=0, progress=False)
    # sigma_min / sigma_max of the closed form, independently
    inv = []
    for q in res.q:
        s = np.linalg.svd(closed_form_2r(q), compute_uv=False)
        inv.append(s[-1] / s[0])
    expected = np.mean(np.array(inv) < res.near_singular_threshold)
    assert expected > 0.005
    assert res.summary().near_singular_fraction == pytest.approx(expected, abs=1e-12)
    full = sweep(arm2, samples=2000, seed=0, progress=False, axes="all")
    assert full.summary().near_singular_fraction < res.summary().near_singular_fraction


def test_cli_report_and_sweep_on_a_stretched_2r_arm(tmp_path, capsys):
    path = tmp_path / "arm2r.urdf"
    path.write_text(arm_urdf(2))
    out = tmp_path / "rep"
    argv = ["report", str(path), "-o", str(out), "--q", "0,0", "--samples", "300"]
    assert main([*argv, "--audit-samples", "1"]) == 0
    content = json.loads((out / "report.json").read_text())
    (sing,) = content["singularity"]
    assert sing["singular"] and sing["rank"] == 1 and sing["axes"] == ["vx", "vy"]
    assert sing["planar"]["task"] == ["x", "y"]
    assert content["sweep"]["near_singular_count"] > 0
    assert "planar mechanism" in (out / "index.html").read_text()
    out2 = tmp_path / "rep_all"
    argv2 = ["report", str(path), "-o", str(out2), "--q", "0,0", "--samples", "300"]
    assert main([*argv2, "--audit-samples", "1", "--axes", "all"]) == 0
    (sing,) = json.loads((out2 / "report.json").read_text())["singularity"]
    assert not sing["singular"] and sing["rank"] == 2 and sing["planar"] is None
    capsys.readouterr()
    assert main(["singularity", str(path), "--q", "0,0"]) == 0
    text = capsys.readouterr().out
    assert "planar mechanism" in text and "rank 1 of 2: SINGULAR" in text
    assert main(["sweep", str(path), "--samples", "500"]) == 0
    text = capsys.readouterr().out
    assert "planar mechanism" in text and "rows vx vy" in text
    assert main(["errors", str(path), "--q", "0,0.5", "--joint-error", "0.01"]) == 0
    assert "task rows dx dy" in capsys.readouterr().out


# --------------------------------------------------------------------------------------------
# IK


def test_ik_defaults_to_the_planar_task():
    robot = cached_robot("planar_3r")
    q = [0.4, 0.9, -0.6]
    T = robot.transform_frame_to_world(q)
    r = solve_ik(robot, T, seed=0)
    assert r.axes == ("x", "y", "rz") and r.success
    np.testing.assert_allclose(robot.transform_frame_to_world(r.q).homogeneous, T.homogeneous,
                               atol=1e-6)  # fmt: skip
    r = solve_ik(robot, T.translation, seed=0)
    assert r.axes == ("x", "y") and r.success
    off = solve_ik(
        robot, T.translation + np.array([0, 0, 0.3]), seed=0
    )  # off the plane: unreachable
    assert off.axes == ("x", "y", "z") and not off.success
    # newton works by default on a square planar task
    two = cached_robot("rp_planar")
    r = solve_ik(two, [1.2, 0.9, 0.0], method="newton", q0=[0.5, 0.2])
    assert r.axes == ("x", "y") and r.success
    assert square_ik_axes(two) == "x,y" and square_ik_axes(robot, has_rotation=False) is None


def test_ik_on_a_tilted_plane(tilted3):
    n = base_rotation()[:, 2]
    k = int(np.argmax(np.abs(n)))
    axes = default_ik_axes(tilted3, has_rotation=True)
    assert axes.split(",")[-1] == "r" + "xyz"[k] and "xyz"[k] not in axes.split(",")[:2]
    q = [0.3, -0.8, 0.5]
    T = tilted3.transform_frame_to_world(q)
    r = solve_ik(tilted3, T, seed=1)
    assert r.success
    # success on three world rows means the whole pose: the tool is held in the plane
    np.testing.assert_allclose(tilted3.transform_frame_to_world(r.q).homogeneous, T.homogeneous,
                               atol=1e-6)  # fmt: skip
    tilted_target = target_pose(T.translation, rotation=pin.exp3(0.2 * np.cross(n, [1, 0, 0])))
    assert default_ik_axes(tilted3, None, T.translation, tilted_target.rotation) is None


def test_a_planar_joint_and_a_parallel_revolute_joint_are_planar():
    # a base on a URDF planar joint with axis x (it moves in its y-z plane, item 6) carrying a
    # revolute joint about x: the tool moves in a y-z plane; 4 DoF, task y, z, rx
    urdf = """<robot name="cart_arm">
      <link name="base"/><link name="cart"/><link name="arm"/><link name="tool"/>
      <joint name="slide" type="planar"><parent link="base"/><child link="cart"/>
        <origin xyz="0.1 0.2 0.3"/><axis xyz="1 0 0"/></joint>
      <joint name="elbow" type="revolute"><parent link="cart"/><child link="arm"/>
        <origin xyz="0 0.5 0"/><axis xyz="1 0 0"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="tip" type="fixed"><parent link="arm"/><child link="tool"/>
        <origin xyz="0 0.4 0"/></joint>
    </robot>"""
    robot = robojac.load(urdf)
    plane = detect_plane(robot)
    assert plane is not None and plane.aligned == 0 and plane.dof == 4
    assert plane.world_axes() == ("y", "z", "rx")
    r = singularity(robot, [0.1, 0.2, 0.3, 0.4])
    assert r.labels == ("vy", "vz", "wx") and r.rank == 3
    # an elbow about z leaves the plane: not planar
    bent = urdf.replace(
        '<origin xyz="0 0.5 0"/><axis xyz="1 0 0"/>', '<origin xyz="0 0.5 0"/><axis xyz="0 0 1"/>'
    )
    assert detect_plane(robojac.load(bent)) is None


def test_a_closed_chains_plane_counts_its_mobility_not_its_tree(capsys):
    """The MJCF four-bar's tool rides on crank and coupler (2 tree joints), but the loop leaves
    one degree of freedom (mobility 1): the plane says 1, and so does the printed note."""
    four = robojac.load(DATA / "mjcf" / "four_bar.xml")
    assert four.loops.mobility == 1
    plane = robojac.detect_plane(four)
    assert plane is not None and plane.dof == 1 and plane.task == ("x", "y")
    assert main(["singularity", str(DATA / "mjcf" / "four_bar.xml"), "--q", "0.3"]) == 0
    assert "(x, y; 1 degree of freedom)" in capsys.readouterr().out
    assert robojac.detect_plane(robojac.load("planar_3rpr")).dof == 3
