"""Closed-chain robots in the viewer (planar_3rpr, five_bar): the pose shown is assembled (the
loops' frames coincide, and the closed forms of robots/README.md hold at it), display takes the
actuated joints or every joint by name, the overlays use the closed-chain Jacobian, the panel
has a slider per actuated joint whose moves carry the passive joints along, its readouts are
``robojac singularity ROBOT --q Q``'s, and an actuator value that cannot be assembled leaves the
robot where it was, saying why, with the server still serving."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest
from test_viewer import run_cli
from test_viewer_control import Page, scene_matrix

import robojac
from robojac.exceptions import AssemblyError, InvalidConfiguration
from robojac.loops import assemble
from robojac.viewer import Viewer
from robojac.viewer.control import joint_table

A = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 1.5]])  # planar_3rpr's base anchors
B = np.array([[-0.3, -0.2], [0.3, -0.2], [0.0, 0.3]])  # its platform points


def loops_closed(robot, q: np.ndarray) -> float:
    """The largest gap [m or rad] between the two frames of each loop at tree pose ``q``: their
    origins (3d) or their whole placements (6d), from Pinocchio's forward kinematics."""
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, robot.to_pinocchio(q))
    gap = 0.0
    for closure in robot.loops.closures:
        Ma = data.oMf[model.getFrameId(closure.frame_a)]
        Mb = data.oMf[model.getFrameId(closure.frame_b)]
        gap = max(gap, float(np.max(np.abs(Ma.translation - Mb.translation))))
        if closure.kind == "6d":
            gap = max(gap, float(np.max(np.abs(Ma.rotation - Mb.rotation))))
    return gap


def rpr_legs(robot, q: np.ndarray) -> np.ndarray:
    """planar_3rpr's leg lengths from the platform pose at ``q``: |p + R(phi) B_i - A_i|."""
    M = robot.transform_frame_to_world(q, "platform")
    p, R = M.translation[:2], M.rotation[:2, :2]
    return np.linalg.norm(p + B @ R.T - A, axis=1)


def five_bar_distal(robot, q: np.ndarray) -> np.ndarray:
    """five_bar's distal lengths |P - E_i|: E_i = base_i + 0.3 (cos q_i, sin q_i)."""
    P = robot.frame_position(q, "tool")[:2]
    q1, q2 = q[robot.dof_names.index("q1")], q[robot.dof_names.index("q2")]
    E1 = 0.3 * np.array([np.cos(q1), np.sin(q1)])
    E2 = np.array([0.4, 0.0]) + 0.3 * np.array([np.cos(q2), np.sin(q2)])
    return np.array([np.linalg.norm(P - E1), np.linalg.norm(P - E2)])


def shown_in_scene(viewer: Viewer, q: np.ndarray) -> bool:
    """Whether the scene's visual transforms are those of tree pose ``q``."""
    for path, T in viewer._visual_transforms(q).items():
        if not np.allclose(scene_matrix(viewer, path), T, atol=1e-9):
            return False
    viewer._back_to_shown()
    return True


def test_planar_3rpr_is_shown_assembled_at_its_actuators(rpr):
    legs = [0.95, 0.9, 0.7]
    with Viewer(rpr, port=0, q=legs) as v:
        q = v.q
        assert q.shape == (rpr.dof,)
        assert loops_closed(rpr, q) < 1e-9
        np.testing.assert_allclose(q[rpr.loops.actuated_index], legs, atol=1e-12)
        np.testing.assert_allclose(rpr_legs(rpr, q), legs, atol=1e-9)  # the closed form
        assert shown_in_scene(v, q)
        # not the unassembled tree: the passive joints moved off zero
        assert np.max(np.abs(q[rpr.loops.passive_index])) > 0.1
        # the actuated joints by name, continuing from the pose shown
        v.display({"rho1": 1.0, "rho2": 0.85, "rho3": 0.75})
        np.testing.assert_allclose(rpr_legs(rpr, v.q), [1.0, 0.85, 0.75], atol=1e-9)
        assert loops_closed(rpr, v.q) < 1e-9 and shown_in_scene(v, v.q)
        # every joint by name, and the viewer's own q back
        full = dict(zip(rpr.dof_names, q))
        v.display(full)
        np.testing.assert_array_equal(v.q, q)
        v.display(q)
        np.testing.assert_array_equal(v.q, q)
        # refused: an open tree pose, a wrong count, an actuator that cannot be assembled
        open_pose = q.copy()
        open_pose[0] += 0.1
        with pytest.raises(AssemblyError, match="open by"):
            v.display(open_pose)
        with pytest.raises(InvalidConfiguration, match="3 actuated joints"):
            v.display([1.0, 1.0])
        with pytest.raises(AssemblyError, match="cannot be assembled"):
            v.display([0.2, 0.9, 0.7])
        np.testing.assert_array_equal(v.q, q)  # the pose shown stays


def test_five_bar_is_shown_assembled(five):
    with Viewer(five, port=0, q=[1.6, 1.3]) as v:
        assert loops_closed(five, v.q) < 1e-9
        np.testing.assert_allclose(five_bar_distal(five, v.q), [0.35, 0.35], atol=1e-9)
        assert shown_in_scene(v, v.q)


@pytest.mark.parametrize(
    "name, actuated", [("planar_3rpr", [0.95, 0.9, 0.7]), ("five_bar", [1.6, 1.3])]
)
def test_overlays_use_the_closed_chain_jacobian(name, actuated):
    robot = robojac.load(name)
    with Viewer(robot, port=0, q=actuated) as v:
        J = robojac.jacobian(robot, actuated)  # (6, n_a)
        assert J.shape == (6, len(robot.loops.actuated))
        e = v.show_ellipsoid()
        S = np.linalg.svd(J[:3], compute_uv=False)
        np.testing.assert_allclose(e.radii[: S.size], S, rtol=1e-9, atol=1e-12)
        # the same Jacobian by finite differences on the constraint manifold
        np.testing.assert_allclose(
            v._jacobian(v.q), robojac.numerical_jacobian(robot, actuated), atol=1e-6
        )
        lost = v.show_lost_directions()
        assert lost.rank == np.linalg.matrix_rank(J, tol=1e-6 * S.max())
        axes = v.show_screws()
        assert [a.joint for a in axes] == list(robot.dof_names)  # a screw per tree joint


def test_panel_sliders_are_the_actuators_and_move_the_passive_joints(rpr):
    rows = joint_table(rpr)
    assert [r["name"] for r in rows if not r.get("passive")] == list(rpr.loops.actuated)
    passive = [rpr.dof_names[i] for i in rpr.loops.passive_index]
    assert [r["name"] for r in rows if r.get("passive")] == passive
    with Viewer(rpr, port=0, q=[0.95, 0.9, 0.7]) as v:
        page = Page(v.url)
        try:
            before = np.array(page.state["q"])
            page.send(type="pose", q={"rho2": 0.8})
            state = page.state_for()
            q = np.array(state["q"])
            assert state["status"] == ""
            np.testing.assert_allclose(rpr_legs(rpr, q), [0.95, 0.8, 0.7], atol=1e-9)
            assert loops_closed(rpr, q) < 1e-9
            moved = np.abs(q - before)[rpr.loops.passive_index]
            assert moved.max() > 1e-3  # the passive joints followed
            np.testing.assert_array_equal(v.q, q)
            assert shown_in_scene(v, q)
            # a passive joint is not a slider
            page.send(type="pose", q={"a1": 0.3})
            assert "passive" in page.next("error")["message"]
            # a value that cannot be assembled: the pose stays, the status says why
            page.send(type="pose", q={"rho1": 0.2})
            state = page.state_for()
            assert "cannot be assembled" in state["status"]
            np.testing.assert_array_equal(np.array(state["q"]), q)
            np.testing.assert_array_equal(v.q, q)
            # the server goes on: the next pose is shown
            page.send(type="pose", q={"rho1": 1.0})
            state = page.state_for()
            assert state["status"] == ""
            np.testing.assert_allclose(rpr_legs(rpr, np.array(state["q"])), [1.0, 0.8, 0.7])
        finally:
            page.close()


@pytest.mark.parametrize(
    "name, start, move, actuated",
    [
        ("five_bar", [1.6, 1.3], {"q1": 1.7}, "1.7,1.3"),
        ("planar_3rpr", [0.95, 0.9, 0.7], {"rho2": 0.85}, "0.95,0.85,0.7"),
    ],
)
def test_readouts_equal_the_singularity_command(name, start, move, actuated):
    robot = robojac.load(name)
    with Viewer(robot, port=0, q=start) as v:
        page = Page(v.url)
        try:
            page.send(type="pose", q=move)
            state = page.state_for()
        finally:
            page.close()
    # the copied q (every joint by name) read back by the command
    assert state["q_text"].startswith(f"{robot.dof_names[0]}=")
    code, out, err = run_cli("singularity", name, "--q", state["q_text"], "--json")
    assert code == 0, err
    report = json.loads(out)
    values = state["values"]
    assert values["rank"] == report["rank"]
    assert values["singular"] == report["singular"]
    assert values["manipulability"] == pytest.approx(report["manipulability"], rel=1e-9)
    assert values["sigma_min"] == pytest.approx(report["distance_to_singularity"], rel=1e-9)
    assert state["readouts"]["manipulability"].startswith(f"{report['manipulability']:.6g}")
    # and by its actuated joints (assembled from the reference: the same branch here)
    code, out, _ = run_cli("singularity", name, "--q", actuated, "--json")
    assert json.loads(out)["manipulability"] == pytest.approx(values["manipulability"], rel=1e-9)


def test_serve_a_closed_chain(tmp_path):
    code, out, err = run_cli(
        "serve", "planar_3rpr", "--q", "0.95,0.9,0.7", "--port", "0", "--no-wait", "--json",
        "--show", "screws,ellipsoid,frames",
    )  # fmt: skip
    assert code == 0, err
    rpr = robojac.load("planar_3rpr")
    q = np.array(json.loads(out)["q"])
    assert loops_closed(rpr, q) < 1e-9
    np.testing.assert_allclose(rpr_legs(rpr, q), [0.95, 0.9, 0.7], atol=1e-9)
    code, _, err = run_cli("serve", "planar_3rpr", "--q", "0.2,0.9,0.7", "--port", "0")
    assert code == 1 and "cannot be assembled" in err and "Traceback" not in err


def test_the_scene_holds_no_unassembled_pose(rpr):
    # the first pose the scene ever received is the assembled one (not the tree at zero)
    with Viewer(rpr, port=0) as v:
        assert loops_closed(rpr, v.q) < 1e-9
        np.testing.assert_allclose(v.q, rpr.loops.reference, atol=1e-12)
        assert shown_in_scene(v, v.q)


def test_the_ik_target_is_solved_by_the_closed_chain_solver(rpr):
    goal = assemble(rpr, [1.0, 0.85, 0.75]).joints
    M = rpr.transform_frame_to_world(goal, "tool")
    rpy = pin.rpy.matrixToRpy(M.rotation)
    target = dict(zip(("x", "y", "z"), M.translation.tolist()))
    target |= dict(zip(("roll", "pitch", "yaw"), np.asarray(rpy).tolist()))
    with Viewer(rpr, port=0, q=[0.95, 0.9, 0.7]) as v:
        page = Page(v.url)
        try:
            page.send(type="ik", target=target, mode="solve")
            state = page.state_for()
        finally:
            page.close()
    assert state["ik_status"] == "solved"
    q = np.array(state["q"])
    assert loops_closed(rpr, q) < 1e-9
    np.testing.assert_allclose(rpr_legs(rpr, q), [1.0, 0.85, 0.75], atol=1e-6)


def test_display_takes_a_closed_ik_result_as_its_joints(rpr):
    from robojac.parallel import solve_closed_ik

    goal = assemble(rpr, [1.0, 0.85, 0.75]).joints
    result = solve_closed_ik(rpr, rpr.transform_frame_to_world(goal, "tool"))
    assert result.success
    with Viewer(rpr, port=0) as v:
        v.display(result)
        np.testing.assert_allclose(v.q, rpr.as_array(result.joints), atol=0)
        np.testing.assert_allclose(rpr_legs(rpr, v.q), [1.0, 0.85, 0.75], atol=1e-6)
