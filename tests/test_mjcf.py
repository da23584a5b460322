"""MJCF files (robojac.mjcf): open trees and equality connect/weld loops through Pinocchio's
MJCF parser, every body under <worldbody> kept, preflight with lines, the audit against
MuJoCo's own mj_jac, and Pinocchio's constraint models agreeing with robojac's closures."""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import DATA

import robojac
from robojac.cli import main
from robojac.exceptions import URDFError
from robojac.loops import configuration, constraint_jacobian, rate_map
from robojac.mjcf import WRAPPER_BODY, _wrapped

MJCF = DATA / "mjcf"
ARM = MJCF / "arm_3r.xml"
FOUR_BAR = MJCF / "four_bar.xml"
WELD = MJCF / "weld_linkage.xml"


def test_every_body_under_the_worldbody_is_kept():
    """Pinocchio 4.1 alone reads only the first body under <worldbody> (the conveyor and its
    slide vanish); robojac wraps them and says so."""
    alone = pin.buildModelFromMJCF(str(ARM))
    assert "belt" not in list(alone.names)  # the parser's limitation this guards against
    robot = robojac.load(ARM)
    assert robot.dof_names == ["j1", "j2", "j3", "belt"]
    assert {"conveyor", "belt_mark", "tool", WRAPPER_BODY} <= set(robot.frame_names)
    assert any("Pinocchio 4.1 would read only the first" in w for w in robot.warnings)
    assert robot.loops is None and robot.tool_frame == "tool"


def test_open_mjcf_tree_kinematics_in_closed_form():
    """The 3R arm: j1 about z at height 0.2, j2 and j3 about y (link3 turned 30 deg about z
    first), links 0.3 and 0.25, the tool site 0.35 along link3's x and 0.02 up."""
    robot = robojac.load(ARM)
    rng = np.random.default_rng(0)
    for q in rng.uniform(-1, 1, (5, 4)):

        def rz(t):
            return pin.rpy.rpyToMatrix(0, 0, t)

        def ry(t):
            return pin.rpy.rpyToMatrix(0, t, 0)

        R2 = rz(q[0]) @ ry(q[1])
        R3 = R2 @ rz(math.radians(30)) @ ry(q[2])
        p = np.array([0, 0, 0.3]) + R2 @ [0.3, 0, 0] + R3 @ [0.35, 0, 0.02]
        assert np.allclose(robot.frame_position(q), p, atol=1e-12)
        mark = robot.frame_position(q, "belt_mark")
        assert np.allclose(mark, [0.55 + q[3], 0, 0.01], atol=1e-12)


def test_mjcf_ranges_are_degrees_for_hinges_and_metres_for_slides():
    """MuJoCo's angle unit (degrees by default) applies to hinges only; Pinocchio 4.1 also
    converts the slide's range (to +-0.0087 m), which robojac puts back."""
    robot = robojac.load(ARM)
    assert robot.joint("j2").upper[0] == pytest.approx(math.radians(120))
    assert robot.joint("belt").lower[0] == pytest.approx(-0.5)
    assert robot.joint("belt").upper[0] == pytest.approx(0.5)
    mujoco = pytest.importorskip("mujoco")
    m = mujoco.MjModel.from_xml_path(str(ARM))
    assert np.allclose(m.jnt_range, np.column_stack([robot.lower, robot.upper]))


@pytest.mark.parametrize("path", [ARM, FOUR_BAR, WELD])
def test_audit_passes_with_mujoco_as_a_third_implementation(path):
    pytest.importorskip("mujoco")
    result = robojac.audit(path, "all", samples=4)
    assert result.ok, result.max_error
    assert result.mujoco_vs_pinocchio is not None and result.mujoco_vs_pinocchio < 1e-12


def test_mujoco_jacobian_is_independent_of_pinocchio():
    """mj_jac disagrees with a deliberately wrong Pinocchio model: the comparison can fail."""
    pytest.importorskip("mujoco")
    from robojac.mjcf import mujoco_jacobian

    robot = robojac.load(ARM)
    q = [0.3, -0.4, 0.8, 0.1]
    Jm = mujoco_jacobian(robot, q, "tool")
    J = robojac.jacobian(robot, q, "tool")
    assert np.allclose(Jm, J, atol=1e-12)
    shorter = robojac.load(ARM)
    shorter.model.jointPlacements[3] = pin.SE3(
        shorter.model.jointPlacements[3].rotation, np.array([0.29, 0, 0])
    )
    shorter.invalidate()
    assert np.abs(mujoco_jacobian(shorter, q, "tool") - robojac.jacobian(shorter, q)).max() > 1e-3


def test_connect_loop_four_bar():
    """One equality connect: mobility 1 (3 tree joints, rank 2: the z row is redundant); every
    assembly keeps the coupler's end at the rocker's length from the rocker pivot."""
    robot = robojac.load(FOUR_BAR)
    loops = robot.loops
    assert loops.actuated == ("crank_joint",) and loops.mobility == 1
    assert loops.constraint_rank == 2
    (closure,) = loops.closures
    assert (closure.frame_a, closure.frame_b, closure.kind) == (
        "coupler_rocker_anchor1",
        "coupler_rocker_anchor2",
        "3d",
    )
    for crank in (-0.3, 0.0, 0.4):
        theta = configuration(robot, [crank]).joints
        end = robot.frame_position(theta, "coupler_rocker_anchor1")
        E = 0.1 * np.array([-math.sin(crank), math.cos(crank)])
        assert np.linalg.norm(end[:2] - E) == pytest.approx(0.3, abs=1e-12)
        assert np.linalg.norm(end[:2] - [0.35, 0]) == pytest.approx(math.hypot(0.05, 0.1))


def test_weld_loop_is_a_6d_closure():
    robot = robojac.load(WELD)
    (closure,) = robot.loops.closures
    assert closure.kind == "6d" and robot.loops.constraint_rank == 3
    assert robot.loops.mobility == 1


@pytest.mark.parametrize("path", [FOUR_BAR, WELD])
def test_pinocchio_constraint_models_agree_with_robojac(path):
    """Pinocchio's own PointAnchor/FrameAnchorConstraintModel (built from the same file):
    its constraint_position_error vanishes at robojac's assemblies, and its constraint
    Jacobian annihilates robojac's rate map S (the motions robojac allows are the ones
    Pinocchio's constraint allows)."""
    robot = robojac.load(path)
    with tempfile.TemporaryDirectory() as tmp:
        wrapped = Path(tmp) / "robot.xml"
        wrapped.write_text(_wrapped(path.read_text()))
        model, points, welds = pin.buildModelAndConstraintsFromMJCF(str(wrapped))
    (c,) = list(points) + list(welds)
    data = model.createData()
    cdata = c.createData()
    for crank in (-0.2, 0.1, 0.35):
        config = configuration(robot, [crank])
        qp = robot.to_pinocchio(config.joints)
        pin.computeJointJacobians(model, data, qp)
        pin.updateFramePlacements(model, data)
        c.calc(model, data, cdata)
        assert np.abs(cdata.constraint_position_error).max() < 1e-12
        Jc = c.jacobian(model, data, cdata)
        assert np.abs(Jc @ rate_map(robot, config)).max() < 1e-12
        assert np.linalg.matrix_rank(Jc, 1e-9) == np.linalg.matrix_rank(
            constraint_jacobian(robot, config.joints), 1e-9
        )


def test_inspect_json_of_a_mjcf_loop(capsys):
    assert main(["inspect", str(FOUR_BAR), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["dof"] == 1 and out["tree_dof"] == 3 and out["actuated"] == ["crank_joint"]
    assert out["loops"][0]["type"] == "3d"


def _write(tmp_path, text: str):
    path = tmp_path / "robot.xml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "old, new, line, words",
    [
        ('body2="rocker"', 'body2="rockr"', 21, ["no body 'rockr'", "Did you mean: rocker"]),
        ('<motor name="crank_motor" joint="crank_joint"/>', "", 23, ["<actuator>: no actuated"]),
        (
            '<motor name="crank_motor" joint="crank_joint"/>',
            '<motor joint="crank_joint"/><motor joint="rocker_joint"/>',
            23,
            ["<actuator>: 2 actuated joints for a mechanism of mobility 1"],
        ),
        (
            '<connect name="coupler_rocker"',
            '<joint joint1="crank_joint" joint2="rocker_joint"/><connect name="coupler_rocker"',
            21,
            ["<equality><joint>: robojac closes loops of <connect> and <weld> only"],
        ),
        ('type="hinge" axis="0 0 1" range', 'type="ball" range', 7, ["type 'ball'"]),
    ],
)
def test_mjcf_preflight_names_file_and_line(tmp_path, old, new, line, words):
    text = FOUR_BAR.read_text()
    assert old in text
    path = _write(tmp_path, text.replace(old, new, 1))
    with pytest.raises(URDFError) as info:
        robojac.load(path)
    message = str(info.value)
    assert message.startswith(f"{path}:{line}:"), message
    for w in words:
        assert w in message, message


def test_mjcf_include_is_refused_by_name(tmp_path):
    path = _write(tmp_path, '<mujoco model="m"><include file="arm.xml"/><worldbody/></mujoco>')
    with pytest.raises(URDFError, match=r"robot.xml:1: <include file='arm.xml'>"):
        robojac.load(path)


def test_mjcf_with_a_comment_naming_the_worldbody(tmp_path):
    text = '<!-- <worldbody> --><mujoco model="m"><worldbody><!-- </worldbody> -->' + (
        '<body name="a"><joint name="j" type="hinge"/><geom size="0.1"/></body>'
        '<body name="b" pos="1 0 0"><joint name="k" type="slide"/><geom size="0.1"/></body>'
        "</worldbody></mujoco>"
    )
    robot = robojac.load(_write(tmp_path, text))
    assert robot.dof_names == ["j", "k"]
