"""Closed chains (robojac.loops): the sidecar file and its preflight, assembly, and the
closed-chain Jacobian against closed forms (3-RPR inverse kinematics and inverse Jacobian,
five-bar, delta) and against finite differences on the constraint manifold."""

from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pytest
from conftest import ROBOTS, delta_leg_gaps

import robojac
from robojac.cli import main
from robojac.exceptions import InvalidConfiguration, URDFError
from robojac.loops import (
    AssemblyError,
    assemble,
    closure_residual,
    configuration,
    constraint_jacobian,
    numerical_closed_jacobian,
    rate_map,
)

CLOSED = ("planar_3rpr", "five_bar", "delta")

# planar_3rpr (exercise 6.2): the geometry
A = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 1.5]])
B = np.array([[-0.3, -0.2], [0.3, -0.2], [0.0, 0.3]])


def rot2(phi: float) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


def rpr_lengths(p: np.ndarray, phi: float) -> np.ndarray:
    """Closed-form inverse kinematics rho_i = |p + R(phi) B_i - A_i|."""
    return np.linalg.norm(p + B @ rot2(phi).T - A, axis=1)


def rpr_inverse_jacobian(p: np.ndarray, phi: float) -> np.ndarray:
    """(3, 3) d rho / d(x, y, phi): row i = (n_i, (R B_i) x n_i), n_i the unit leg vector."""
    RB = B @ rot2(phi).T
    legs = p + RB - A
    n = legs / np.linalg.norm(legs, axis=1, keepdims=True)
    return np.column_stack([n, RB[:, 0] * n[:, 1] - RB[:, 1] * n[:, 0]])


def platform_pose(robot, theta) -> tuple[np.ndarray, float]:
    T = robot.transform_frame_to_world(theta, "platform")
    return T.translation[:2].copy(), math.atan2(T.rotation[1, 0], T.rotation[0, 0])


# --------------------------------------------------------------------------------------------
# the description


@pytest.mark.parametrize("name", CLOSED)
def test_bundled_closed_chains_load_with_their_sidecar(name):
    robot = robojac.load(name)
    loops = robot.loops
    assert loops is not None and loops.source.endswith(f"{name}.loops.yaml")
    assert loops.mobility == len(loops.actuated)
    assert np.max(np.abs(closure_residual(robot, loops.reference))) < 1e-9


def test_redundant_constraints_are_counted_by_rank():
    """A planar loop closed in 3-D: the five-bar's point closure has 3 rows, rank 2 (its z row
    is identically 0); the 3-RPR's two 6-D closures have 12 rows, rank 6."""
    five = robojac.load("five_bar")
    C = constraint_jacobian(five, five.loops.reference)
    assert C.shape == (3, 4) and np.allclose(C[2], 0)
    assert five.loops.constraint_rank == 2 and five.loops.mobility == 2
    rpr = robojac.load("planar_3rpr")
    assert rpr.loops.size == 12 and rpr.loops.constraint_rank == 6
    assert rpr.loops.mobility == 3


def test_inspect_json_lists_loops_actuated_and_mobility(capsys):
    assert main(["inspect", "planar_3rpr", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["dof"] == 3 and out["tree_dof"] == 9
    assert out["actuated"] == ["rho1", "rho2", "rho3"]
    assert [lp["frames"] for lp in out["loops"]] == [
        ["platform_b2", "leg2_end"],
        ["platform_b3", "leg3_end"],
    ]
    assert out["loops"][0]["type"] == "6d"
    assert set(out["loops"][0]["joints"]) == {"a1", "rho1", "b1", "a2", "rho2", "b2"}


def test_an_open_chain_has_no_loop_keys(capsys):
    assert main(["inspect", "planar_3r", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "loops" not in out and out["dof"] == 3


def _copy(tmp_path, name, sidecar: str):
    shutil.copy(ROBOTS / f"{name}.urdf", tmp_path / f"{name}.urdf")
    (tmp_path / f"{name}.loops.yaml").write_text(sidecar)
    return tmp_path / f"{name}.urdf"


GOOD_5BAR = (
    "closed_loop: [[tool, distal2_end]]\n"
    "type: [3d]\n"
    "name_mot: [q1, q2]\n"
    "reference: {q1: 1.7, p1: -1.06, q2: 1.2, p2: 1.24}\n"
)


@pytest.mark.parametrize(
    "text, line, words",
    [
        (GOOD_5BAR.replace("[[tool,", "[[toool,"), 1, ["no frame 'toool'", "Did you mean: tool"]),
        (GOOD_5BAR.replace("name_mot: [q1, q2]", "name_mot: []"), 3, ["no actuated joint"]),
        (GOOD_5BAR.replace("[q1, q2]", "[q1, q2, p1]"), 3, ["3 actuated joints", "mobility 2"]),
        (GOOD_5BAR.replace("[q1, q2]", "[q1]"), 3, ["fewer actuators", "mobility 2"]),
        (GOOD_5BAR.replace("[q1, q2]", "[q1, q7]"), 3, ["no joint 'q7'"]),
        (GOOD_5BAR.replace("[3d]", "[4d]"), 2, ["'4d' is not a closure type"]),
        (GOOD_5BAR.replace("type:", "typo:"), 2, ["unknown key 'typo'"]),
        (GOOD_5BAR.replace("p1: -1.06", "p1: abc"), 4, ["joint 'p1' has no finite number"]),
        (GOOD_5BAR.replace("p1: -1.06", "p7: 1"), 4, ["no joint 'p7'"]),
        ("closed_loop: [[tool, distal2_end]\n", 2, ["not valid YAML"]),
        (
            "closed_loop: [[tool, distal2_end], [distal1, tool]]\ntype: [3d, 3d]\n"
            "name_mot: [q1, q2]\n",
            1,
            ["same body"],
        ),
    ],
)
def test_sidecar_preflight_names_file_and_line(tmp_path, text, line, words):
    path = _copy(tmp_path, "five_bar", text)
    with pytest.raises(URDFError) as info:
        robojac.load(path)
    message = str(info.value)
    assert message.startswith(f"{tmp_path / 'five_bar.loops.yaml'}:{line}:"), message
    for w in words:
        assert w in message, message


def test_a_loop_that_names_no_actuated_joint_is_refused(tmp_path):
    """The delta's second loop closes leg 2 onto the platform carried by leg 1; with only
    leg 3's hip actuated, neither hip of that loop's cycle is a motor."""
    text = (
        (ROBOTS / "delta.loops.yaml")
        .read_text()
        .replace("name_mot: [hip1, hip2, hip3]", "name_mot: [hip3, elbow3_x, wrist3_x]")
    )
    path = _copy(tmp_path, "delta", text)
    with pytest.raises(URDFError, match=r"delta.loops.yaml:3: closed_loop: loop .* names no"):
        robojac.load(path)


def test_load_takes_an_explicit_loops_file(tmp_path):
    shutil.copy(ROBOTS / "five_bar.urdf", tmp_path / "linkage.urdf")
    (tmp_path / "my_loops.yaml").write_text(GOOD_5BAR)
    assert robojac.load(tmp_path / "linkage.urdf").loops is None
    robot = robojac.load(tmp_path / "linkage.urdf", loops=tmp_path / "my_loops.yaml")
    assert robot.loops.actuated == ("q1", "q2")
    with pytest.raises(robojac.RobotNotFound, match="no such loops file"):
        robojac.load(tmp_path / "linkage.urdf", loops=tmp_path / "missing.yaml")


# --------------------------------------------------------------------------------------------
# assembly


def test_3rpr_assembly_matches_the_closed_form_inverse_kinematics(rpr):
    """Poses around the reference (p = (1, 0.6), phi = 0.6): the leg lengths from
    rho_i = |p + R(phi) B_i - A_i|, assembled, put the platform back at (p, phi)."""
    rng = np.random.default_rng(1)
    for _ in range(10):
        p = np.array([1.0, 0.6]) + rng.uniform(-0.25, 0.25, 2)
        phi = 0.6 + rng.uniform(-0.3, 0.3)
        config = assemble(rpr, rpr_lengths(p, phi))
        assert config.residual < 1e-9
        p_got, phi_got = platform_pose(rpr, config.joints)
        assert np.allclose(p_got, p, atol=1e-9) and abs(phi_got - phi) < 1e-9


def test_assembly_out_of_reach_is_a_clear_error(rpr):
    with pytest.raises(AssemblyError, match=r"cannot be assembled at rho1=2\.5, rho2=0\.2"):
        assemble(rpr, [2.5, 0.2, 0.2])


def test_assembly_continues_on_the_reference_branch():
    """Two assemblies of the five-bar for the same motors: elbows out (the reference) and, from
    a start on the other branch, elbows in; each continues to its own nearest solution."""
    five = robojac.load("five_bar")
    out = assemble(five, [1.6, 1.3])
    P = five.frame_position(out.joints)
    # the other circle intersection: mirror P across the line through the two elbows
    E = np.array(
        [
            [0.3 * math.cos(1.6), 0.3 * math.sin(1.6)],
            [0.4 + 0.3 * math.cos(1.3), 0.3 * math.sin(1.3)],
        ]
    )
    d = (E[1] - E[0]) / np.linalg.norm(E[1] - E[0])
    rel = P[:2] - E[0]
    mirror = E[0] + 2 * (rel @ d) * d - rel
    # a start on the elbows-in branch: angles pointing at the mirrored point
    start = np.array(
        [
            1.6,
            math.atan2(*(mirror - E[0])[::-1]) - 1.6,
            1.3,
            math.atan2(*(mirror - E[1])[::-1]) - 1.3,
        ]
    )
    inward = assemble(five, [1.6, 1.3], start=start)
    assert np.allclose(five.frame_position(inward.joints)[:2], mirror, atol=1e-9)
    assert np.all(np.abs(out.joints - inward.joints)[[1, 3]] > 1e-3)


def test_configuration_takes_actuated_or_every_joint_by_name(rpr):
    rho = rpr_lengths(np.array([1.0, 0.7]), 0.1)
    by_position = configuration(rpr, rho)
    by_name = configuration(rpr, dict(zip(("rho1", "rho2", "rho3"), rho)))
    assert np.allclose(by_position.joints, by_name.joints)
    full = configuration(rpr, by_position.by_name)
    assert np.allclose(full.actuated, rho)
    broken = dict(by_position.by_name, b3=by_position.by_name["b3"] + 0.01)
    with pytest.raises(AssemblyError, match="leave loop platform_b3~leg3_end"):
        configuration(rpr, broken)
    with pytest.raises(InvalidConfiguration, match="missing rho3"):
        configuration(rpr, {"rho1": 1.0, "rho2": 1.0})
    with pytest.raises(InvalidConfiguration, match="3 actuated joints"):
        configuration(rpr, [1.0, 1.0])


# --------------------------------------------------------------------------------------------
# the closed-chain Jacobian


def test_3rpr_jacobian_inverts_the_closed_form_inverse_jacobian(rpr):
    """Exercise 6.2: the platform Jacobian (rows vx, vy, wz; columns rho1..3) times the inverse
    Jacobian d rho / d(x, y, phi) is the identity."""
    rng = np.random.default_rng(2)
    for _ in range(8):
        p = np.array([1.0, 0.6]) + rng.uniform(-0.25, 0.25, 2)
        phi = 0.6 + rng.uniform(-0.3, 0.3)
        J = robojac.jacobian(rpr, rpr_lengths(p, phi), "platform")
        assert J.shape == (6, 3)
        assert np.allclose(J[[2, 3, 4]], 0, atol=1e-12)
        K = rpr_inverse_jacobian(p, phi)
        assert np.allclose(K @ J[[0, 1, 5]], np.eye(3), atol=1e-9)


def test_five_bar_jacobian_matches_the_closed_form():
    """|P - E_i| = l2 with E_i = O_i + l1 (cos q_i, sin q_i): (P - E_i).(dP - dE_i) = 0, so
    A dP = B dq with A rows (P - E_i), B = diag((P - E_i) . l1 (-sin q_i, cos q_i))."""
    five = robojac.load("five_bar")
    O = np.array([[0.0, 0.0], [0.4, 0.0]])
    for q in ([1.7, 1.2], [1.9, 1.0], [1.5, 0.7], [2.2, 1.4]):
        J = robojac.jacobian(five, q)
        P = five.frame_position(configuration(five, q).joints)[:2]
        E = O + 0.3 * np.column_stack([np.cos(q), np.sin(q)])
        dE = 0.3 * np.column_stack([-np.sin(q), np.cos(q)])
        Amat = P - E
        Bmat = np.diag(np.sum((P - E) * dE, axis=1))
        assert np.allclose(J[:2], np.linalg.solve(Amat, Bmat), atol=1e-10)


def test_delta_jacobian_matches_the_closed_form():
    """Delta (3-RUU): in leg i's frame (the base turned by gamma_i = 0, 120, 240 deg) the wrist
    point W_i = Rz(-gamma_i) p + (r, 0, 0) stays l_b from the elbow
    E_i = (R + l_a cos t_i, 0, -l_a sin t_i): with n_i = W_i - E_i,
    n_i . (Rz(-gamma_i) dp - dE_i/dt_i dt_i) = 0. The platform only translates."""
    delta = robojac.load("delta")
    R, r, la = 0.2, 0.05, 0.2
    for t in ([0.4, 0.4, 0.4], [0.3, 0.5, 0.45], [0.6, 0.35, 0.2]):
        config = configuration(delta, t)
        J = robojac.jacobian(delta, config)
        p = delta.frame_position(config.joints, "platform")
        rows, diag = [], []
        for i, ti in enumerate(t):
            g = 2 * math.pi * i / 3
            Rz = np.array(
                [[math.cos(g), -math.sin(g), 0], [math.sin(g), math.cos(g), 0], [0, 0, 1]]
            )
            W = Rz.T @ p + np.array([r, 0, 0])
            E = np.array([R + la * math.cos(ti), 0, -la * math.sin(ti)])
            assert abs(np.linalg.norm(W - E) - 0.45) < 1e-9
            n = W - E
            rows.append(Rz @ n)
            diag.append(n @ np.array([-la * math.sin(ti), 0, -la * math.cos(ti)]))
        assert np.allclose(J[:3], np.linalg.solve(np.array(rows), np.diag(diag)), atol=1e-10)
        assert np.allclose(J[3:], 0, atol=1e-10)


@pytest.mark.parametrize("name", CLOSED)
@pytest.mark.parametrize("reference", ["local_world_aligned", "world", "local", "screw"])
def test_closed_jacobian_matches_differences_on_the_constraint_manifold(name, reference):
    """Move one actuator by +-h, close the loops again (from the nearby assembly), difference
    the tool pose: the columns of the closed-chain Jacobian."""
    robot = robojac.load(name)
    rng = np.random.default_rng(3)
    base = robot.loops.reference[robot.loops.actuated_index]
    q = base + rng.uniform(-0.05, 0.05, base.size)
    J = robojac.jacobian(robot, q, reference=reference)
    fd = numerical_closed_jacobian(robot, q, reference=reference)
    assert np.allclose(J, fd, atol=1e-7)


def test_rate_map_keeps_the_loops_closed(rpr):
    config = configuration(rpr, rpr.loops.reference[rpr.loops.actuated_index])
    S = rate_map(rpr, config)
    C = constraint_jacobian(rpr, config.joints)
    assert np.allclose(C @ S, 0, atol=1e-12)
    assert np.allclose(S[rpr.loops.actuated_index], np.eye(3))


def test_cli_jacobian_of_a_closed_chain(capsys):
    assert main(["jacobian", "five_bar", "--q", "q2=1.0,q1=1.9", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["columns"] == ["q1", "q2"] and out["q"] == [1.9, 1.0]
    assert set(out["joints"]) == {"q1", "p1", "q2", "p2"}
    five = robojac.load("five_bar")
    assert np.allclose(out["jacobian"], robojac.jacobian(five, [1.9, 1.0]))
    # every joint by name, as the JSON gives them back
    full = ",".join(f"{k}={v!r}" for k, v in out["joints"].items())
    assert main(["jacobian", "five_bar", "--q", full, "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert np.allclose(again["jacobian"], out["jacobian"], atol=1e-12)
    assert main(["jacobian", "five_bar", "--q", "pi,0"]) == 1  # elbows 1 m apart
    assert "cannot be assembled" in capsys.readouterr().err


# --------------------------------------------------------------------------------------------
# singularities (Gosselin-Angeles)


def _rpr_joints(p, phi) -> dict:
    """Every joint of planar_3rpr for the platform at (p, phi), in closed form."""
    RB = B @ rot2(phi).T
    out = {}
    for i in range(3):
        leg = p + RB[i] - A[i]
        a = math.atan2(leg[1], leg[0])
        out.update(
            {f"a{i + 1}": a, f"rho{i + 1}": float(np.linalg.norm(leg)), f"b{i + 1}": phi - a}
        )
    return out


def test_3rpr_parallel_singularity_where_the_legs_meet(rpr):
    """At phi = 0, p = (1, 0.5) the three leg lines meet at c = (1, 3/7): with the actuators
    locked the platform turns about c, so its twist (vx, vy, wz) is along
    (-(p_y - c_y), p_x - c_x, 1) (type II, Gosselin-Angeles)."""
    p = np.array([1.0, 0.5])
    report = robojac.singularity(rpr, _rpr_joints(p, 0.0), axes="x,y,rz")
    c = report.classification
    assert c.architecture == "parallel mechanism" and c.kinds == ("parallel",)
    assert report.singular and len(report.lost_directions) == 1
    centre = np.array([1.0, 3 / 7])
    expected = np.array([-(p[1] - centre[1]), p[0] - centre[0], 1.0])
    expected /= np.linalg.norm(expected)
    assert abs(abs(report.lost_directions[0].vector @ expected) - 1) < 1e-9
    assert "actuators locked" in report.lost_directions[0].text
    regular = robojac.singularity(rpr, _rpr_joints(np.array([1.0, 0.6]), 0.6), axes="x,y,rz")
    assert not regular.singular and regular.classification.kinds == ()


def _five_bar_joints(q1: float, p1: float, *, aligned: bool = False) -> dict:
    """Every joint of five_bar with leg 1 at (q1, p1); leg 2 solved in closed form (its elbow on
    the circle of radius l1 about O2 at distance l2 from P; ``aligned``: the elbow on the
    line E1 P instead, distal links collinear, p1 then chosen by the solve)."""
    l1, l2 = 0.3, 0.35
    O2 = np.array([0.4, 0.0])
    E1 = l1 * np.array([math.cos(q1), math.sin(q1)])
    if aligned:
        # E2 = E1 + 2 l2 u(psi) with |E2 - O2| = l1: scan psi for the root, then bisect
        def g(psi):
            return np.linalg.norm(E1 + 2 * l2 * np.array([math.cos(psi), math.sin(psi)]) - O2) - l1

        lo = math.atan2(*(O2 - E1)[::-1])  # E2 nearest O2: inside the circle
        hi = lo + 1.5
        assert g(lo) < 0 < g(hi)
        for _ in range(200):
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if g(lo) * g(mid) > 0 else (lo, mid)
        psi = (lo + hi) / 2
        p1 = psi - q1
    P = E1 + l2 * np.array([math.cos(q1 + p1), math.sin(q1 + p1)])
    d = P - O2
    # E2 = O2 + l1 u(q2) with |P - E2| = l2: the angle of d minus the triangle's angle
    cos_beta = (l1**2 + d @ d - l2**2) / (2 * l1 * np.linalg.norm(d))
    q2 = math.atan2(d[1], d[0]) - math.acos(np.clip(cos_beta, -1, 1))
    E2 = O2 + l1 * np.array([math.cos(q2), math.sin(q2)])
    p2 = math.atan2(*(P - E2)[::-1]) - q2
    return {"q1": q1, "p1": p1, "q2": q2, "p2": p2}


def test_five_bar_serial_singularity_with_leg_1_stretched():
    """p1 = 0: the tool is at full reach of leg 1: it cannot move along the leg, and turning
    q1 alone (with p1 following) does not move it (type I)."""
    five = robojac.load("five_bar")
    q1 = 1.0
    report = robojac.singularity(five, _five_bar_joints(q1, 0.0), axes="x,y")
    assert report.classification.kinds == ("serial",)
    (lost,) = report.lost_directions
    assert abs(abs(lost.vector @ [math.cos(q1), math.sin(q1)]) - 1) < 1e-9
    (null,) = report.null_space
    assert null.dominant == ("q1",)


def test_five_bar_parallel_singularity_with_the_distal_links_aligned():
    """E1, P, E2 on one line: with both motors locked the tool moves across that line."""
    five = robojac.load("five_bar")
    joints = _five_bar_joints(2.0, 0.0, aligned=True)
    report = robojac.singularity(five, joints, axes="x,y")
    assert report.classification.kinds == ("parallel",)
    psi = joints["q1"] + joints["p1"]
    (lost,) = report.lost_directions
    assert abs(abs(lost.vector @ [-math.sin(psi), math.cos(psi)]) - 1) < 1e-9
    assert set(report.classification.details[1].joints) <= {"p1", "p2"}


def test_singularity_json_of_a_closed_chain(capsys):
    assert main(["singularity", "five_bar", "--axes", "x,y", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["classification"]["architecture"] == "parallel mechanism"
    assert [d["kind"] for d in out["classification"]["details"]] == ["serial", "parallel"]
    assert out["q"] == [1.7, 1.2]


def test_closed_chain_singularity_defaults_to_the_planar_task(rpr, capsys):
    """A planar closed chain is analysed in its plane by default, as a serial planar arm is (and
    as its error report is): the five-bar with leg 1 stretched is singular in (x, y) although its
    six rows (wz moves) keep rank 2; the 3-RPR's default is its (x, y, rz) task."""
    five = robojac.load("five_bar")
    joints = _five_bar_joints(1.0, 0.0)
    default = robojac.singularity(five, joints)
    explicit = robojac.singularity(five, joints, axes="x,y")
    assert default.plane is not None and default.labels == explicit.labels == ("vx", "vy")
    assert default.singular and default.classification.kinds == ("serial",)
    assert not robojac.singularity(five, joints, axes="all").singular
    q = _rpr_joints(np.array([1.0, 0.6]), 0.6)
    a, b = robojac.singularity(rpr, q), robojac.singularity(rpr, q, axes="x,y,rz")
    assert a.labels == b.labels == ("vx", "vy", "wz")
    assert np.allclose(a.singular_values, b.singular_values, rtol=1e-12, atol=0)
    assert main(["singularity", "planar_3rpr", "--q", "0.9,0.85,0.7"]) == 0
    assert "planar mechanism" in capsys.readouterr().out


def test_3rpr_inverse_jacobian_in_closed_form(rpr):
    from robojac.parallel import inverse_jacobian

    p, phi = np.array([0.9, 0.7]), 0.5
    K = inverse_jacobian(rpr, rpr_lengths(p, phi), axes="x,y,rz")
    assert np.allclose(K, rpr_inverse_jacobian(p, phi), atol=1e-10)


# --------------------------------------------------------------------------------------------
# the audit on loops


@pytest.mark.parametrize("name", CLOSED)
def test_audit_passes_on_every_bundled_closed_chain(name):
    result = robojac.audit(name, samples=6, seed=4)
    assert result.ok, result.max_error
    assert result.closed_chain_vs_manifold is not None
    assert result.closed_chain_vs_manifold < 1e-8
    assert set(result.max_error) == {
        "screw_vs_pinocchio",
        "finite_difference_vs_pinocchio",
        "closed_chain_vs_manifold",
    }
    assert result.worst["closed_chain_vs_manifold"].joint in robojac.load(name).loops.actuated


def test_audit_catches_a_closed_chain_jacobian_that_ignores_the_passive_joints(monkeypatch):
    """A rate map without its passive rows (every passive joint still) is the tree's actuated
    columns: the manifold differences disagree by O(1)."""
    import robojac.loops as loops

    real = loops.rate_map

    def broken(robot, config):
        S = real(robot, config)
        S[robot.loops.passive_index] = 0
        return S

    monkeypatch.setattr(loops, "rate_map", broken)
    result = robojac.audit("five_bar", samples=2)
    assert not result.ok and result.passed["closed_chain_vs_manifold"] is False
    assert result.passed["screw_vs_pinocchio"] and result.closed_chain_vs_manifold > 0.01


def test_cli_audit_of_a_closed_chain(capsys):
    assert main(["audit", "delta", "--samples", "3"]) == 0
    out = capsys.readouterr().out
    assert "closed chain vs manifold differences" in out
    assert "the reference assembly + 3 assemblies near it" in out


# --------------------------------------------------------------------------------------------
# inverse kinematics of a parallel robot (exercise 6.2's route)


def test_3rpr_ik_returns_the_closed_form_leg_lengths(rpr):
    import pinocchio as pin

    from robojac.parallel import solve_closed_ik

    rng = np.random.default_rng(6)
    for _ in range(5):
        p = np.array([1.0, 0.6]) + rng.uniform(-0.2, 0.2, 2)
        phi = 0.6 + rng.uniform(-0.25, 0.25)
        target = pin.SE3(pin.rpy.rpyToMatrix(0, 0, phi), np.array([*p, 0.0]))
        result = solve_closed_ik(rpr, target, axes="x,y,rz")
        assert result.success, result.status
        assert np.allclose(result.q, rpr_lengths(p, phi), atol=1e-9)
        assert np.allclose(result.inverse_jacobian, rpr_inverse_jacobian(p, phi), atol=1e-9)
        assert set(result.joints) == set(rpr.dof_names)


def test_closed_chain_ik_defaults_to_the_planar_task(rpr, capsys):
    """As for a serial planar arm, a target in the plane of a planar closed chain is solved in
    its planar task: the 3-RPR's pose in (x, y, rz) gives the closed-form leg lengths; the
    five-bar (2 dof) with a pose target solves its position (x, y), where the six rows traded
    position for an orientation it cannot reach; a target off the plane keeps the full task."""
    import pinocchio as pin

    from robojac.parallel import solve_closed_ik

    p, phi = np.array([1.05, 0.55]), 0.5
    result = solve_closed_ik(rpr, pin.SE3(pin.rpy.rpyToMatrix(0, 0, phi), np.array([*p, 0.0])))
    assert result.axes == ("x", "y", "rz") and result.success
    assert np.allclose(result.q, rpr_lengths(p, phi), atol=1e-9)
    five = robojac.load("five_bar")
    P = np.array([0.2, 0.4, 0.0])
    result = solve_closed_ik(five, pin.SE3(pin.rpy.rpyToMatrix(0, 0, 1.0), P))
    assert result.axes == ("x", "y") and result.success, result.status
    tool = five.transform_frame_to_world(list(result.joints.values()), "tool").translation
    assert np.allclose(tool, P, atol=1e-9)
    assert solve_closed_ik(five, np.array([0.2, 0.4, 0.1])).axes == ("x", "y", "z")
    assert main(["ik", "five_bar", "--position", "0.2,0.4,0", "--rpy", "0,0,1"]) == 0
    out = capsys.readouterr().out
    assert "planar mechanism" in out
    assert "target position (0.2000, 0.4000, 0.0000) m, rpy (0.0000, 0.0000, 1.0000) rad" in out


def test_tree_ik_and_reachability_refuse_a_closed_chain(rpr, capsys, tmp_path):
    """solve_ik / solve_ik_batch solve a tree: on the 3-RPR they 'solved' a target with the
    loops open (leg 1 alone). They, reachable and reachability_map refuse it by name; `robojac
    ik` runs the closed-chain solver and `robojac reach` says it does not handle loops."""
    from robojac.exceptions import RobojacError
    from robojac.reach import reachable

    target = np.array([1.0, 0.6, 0.0])
    for call in (
        lambda: robojac.solve_ik(rpr, target),
        lambda: robojac.solve_ik_batch(rpr, target[None]),
        lambda: reachable(rpr, target[None]),
        lambda: robojac.reachability_map(rpr, resolution=0.5, orientations=2),
    ):
        with pytest.raises(RobojacError, match="closed chain"):
            call()
    argv = ["reach", "five_bar", "--resolution", "0.2", "--orientations", "2", "--workers", "1"]
    assert main([*argv, "-o", str(tmp_path / "map")]) == 1
    assert "does not handle closed chains" in capsys.readouterr().err


def test_delta_ik_satisfies_the_closed_form_leg_equations():
    """|Rz(-gamma_i) p + (r, 0, 0) - E_i(t_i)| = l_b for the target p and the returned hips."""
    from robojac.parallel import solve_closed_ik

    delta = robojac.load("delta")
    for p in ([0.05, -0.03, -0.4], [-0.06, 0.04, -0.33], [0.0, 0.08, -0.45]):
        result = solve_closed_ik(delta, p)
        assert result.success, result.status
        assert max(abs(g) for g in delta_leg_gaps(p, result.q)) < 1e-9


def test_cli_ik_of_a_closed_chain_round_trips_through_q(capsys):
    argv = ["ik", "planar_3rpr", "--position", "0.95,0.65,0", "--rpy", "0,0,0.45"]
    assert main([*argv, "--axes", "x,y,rz", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["success"] and len(out["q"]) == 3 and len(out["joints"]) == 9
    assert np.allclose(out["q"], rpr_lengths(np.array([0.95, 0.65]), 0.45), atol=1e-9)
    full = ",".join(f"{k}={v!r}" for k, v in out["joints"].items())
    assert main(["jacobian", "planar_3rpr", "--q", full, "--json"]) == 0
    J = np.array(json.loads(capsys.readouterr().out)["jacobian"])
    assert np.allclose(np.array(out["inverse_jacobian"]) @ J[[0, 1, 5]], np.eye(3), atol=1e-9)
    # the full configuration is also a start
    assert main([*argv, "--q0", full]) == 0
    assert "rho1" in capsys.readouterr().out
    assert main(["ik", "delta", "--position", "0.5,0,-0.4", "--restarts", "2"]) == 1
    assert "no solution found" in capsys.readouterr().err
    assert main(["ik", "delta", "--position", "0,0,-0.4", "--trace"]) == 1
    assert "--trace is not available" in capsys.readouterr().err
    # a time budget is kept: one already spent stops the solver before its first step
    assert main(["ik", "delta", "--position", "0,0,-0.4", "--max-time", "1e-9"]) == 1
    assert "no solution found (max_time)" in capsys.readouterr().err


# --------------------------------------------------------------------------------------------
# error propagation through the actuators


def test_3rpr_error_propagation_through_the_closed_form_jacobian(rpr):
    """Actuator errors e: the worst case per axis is |J| e with J the inverse of the closed-form
    inverse Jacobian; the Monte Carlo check (each sample re-assembled) agrees to first order."""
    p, phi = np.array([1.0, 0.6]), 0.6
    e = np.array([1e-3, 2e-3, 5e-4])
    # the planar task by default (x, y, rz: the mechanism's mobility is 3); all six on request
    report = robojac.propagate_errors(rpr, rpr_lengths(p, phi), e, monte_carlo=200)
    J = np.linalg.inv(rpr_inverse_jacobian(p, phi))  # rows x, y, phi
    assert report.labels == ("dx", "dy", "drz")
    assert np.allclose(report.worst_case, np.abs(J) @ e, atol=1e-12)
    assert report.joint_names == ("rho1", "rho2", "rho3")
    assert report.monte_carlo.relative_deviation < 0.01
    full = robojac.propagate_errors(rpr, rpr_lengths(p, phi), e, monte_carlo=0, axes="all")
    assert np.allclose(full.worst_case[[0, 1, 5]], np.abs(J) @ e, atol=1e-12)
    sigma = robojac.propagate_errors(
        rpr, rpr_lengths(p, phi), e, kind="sigma", monte_carlo=0, axes="all"
    )
    assert np.allclose(sigma.covariance[np.ix_([0, 1, 5], [0, 1, 5])], J @ np.diag(e**2) @ J.T)


def test_cli_errors_of_a_closed_chain(capsys):
    assert main(["errors", "delta", "--joint-error", "hip1=0.001", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["joint_errors"] == {"hip1": 0.001, "hip2": 0.0, "hip3": 0.0}
    assert main(["errors", "delta", "--joint-error", "elbow1_y=0.001"]) == 1
    assert "has no joint 'elbow1_y'" in capsys.readouterr().err


def test_cli_check_reads_the_sidecar_and_mjcf(capsys, tmp_path):
    from conftest import DATA

    path = _copy(tmp_path, "five_bar", GOOD_5BAR.replace("distal2_end", "distal2_endd"))
    assert main(["check", str(path), str(DATA / "mjcf" / "four_bar.xml"), "--json"]) == 1
    results = json.loads(capsys.readouterr().out)
    # one result per file given, ok exactly when load succeeds: the URDF's fails in its loops
    # file, which the result names with the line
    assert [r["ok"] for r in results] == [False, True]
    assert results[0]["file"].endswith("five_bar.loops.yaml")
    assert results[0]["errors"][0]["line"] == 1
    assert "no frame 'distal2_endd'" in results[0]["errors"][0]["message"]


def test_inspect_table_names_the_loops_and_the_q_order(capsys):
    assert main(["inspect", "delta"]) == 0
    out = capsys.readouterr().out
    assert "mobility 3 (tree dof 15, constraint rank 12)" in out
    assert "the order of --q: hip1, hip2, hip3" in out
    assert "loop platform_b2 = leg2_end (6d)" in out


@pytest.mark.parametrize("name", CLOSED)
def test_a_closed_chain_snapshot_records_assemblies(name):
    """The stored configurations (tree joint positions, 12 significant digits) are the
    reference assembly and seeded assemblies near it: every loop closed to rounding."""
    from conftest import ROOT

    data = json.loads((ROOT / "tests" / "snapshots" / f"{name}.json").read_text())
    (record,) = data["robots"].values()
    robot = robojac.load(name)
    configs = np.array(record["configurations"])
    assert np.allclose(configs[0], robot.loops.reference, atol=1e-11)
    for theta in configs:
        assert np.abs(closure_residual(robot, theta)).max() < 1e-10


def test_numerical_jacobian_of_a_closed_chain_differences_on_the_manifold(rpr):
    q = rpr_lengths(np.array([0.9, 0.7]), 0.5)
    fd = robojac.numerical_jacobian(rpr, q, "platform", "local")
    assert fd.shape == (6, 3)
    assert np.allclose(fd, robojac.jacobian(rpr, q, "platform", "local"), atol=1e-8)


def test_delta_serial_singularity_where_leg_1_has_no_lever():
    """Along hip1 = t (hips 2 and 3 at 0.4), leg 1's entry of B, b1 = n1 . dE1/dt1, changes sign
    between -1.45 and -1.6 (at t = -1.498: the elbow raised, the forearm folded back along the
    upper arm's line): there the platform cannot move along n1 (A dp = B dt gives n1 . dp = 0
    whatever the rates) and hip 1 alone moves without moving it (type I)."""
    delta = robojac.load("delta")
    R, r, la = 0.2, 0.05, 0.2

    def leg1(t, start=None):
        config = configuration(delta, [t, 0.4, 0.4], start=start)
        p = delta.frame_position(config.joints, "platform")
        W = p + np.array([r, 0, 0])  # leg 1's frame is the base's (gamma_1 = 0)
        E = np.array([R + la * math.cos(t), 0, -la * math.sin(t)])
        dE = np.array([-la * math.sin(t), 0, -la * math.cos(t)])
        return config, W - E, float((W - E) @ dE)

    lo, hi = -1.45, -1.6
    c_lo, _, b_lo = leg1(lo)
    _, _, b_hi = leg1(hi, c_lo.joints)
    assert b_lo * b_hi < 0
    start = c_lo.joints
    for _ in range(50):
        mid = (lo + hi) / 2
        c_mid, n1, b_mid = leg1(mid, start)
        if b_mid * b_lo > 0:
            lo, b_lo, start = mid, b_mid, c_mid.joints
        else:
            hi = mid
    report = robojac.singularity(delta, c_mid, axes="x,y,z")
    assert report.classification.kinds == ("serial",)
    (lost,) = report.lost_directions
    assert abs(abs(lost.vector @ (n1 / np.linalg.norm(n1))) - 1) < 1e-6
    (null,) = report.null_space
    assert null.dominant == ("hip1",)
