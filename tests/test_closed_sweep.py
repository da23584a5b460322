"""Sweeps and reports of closed-chain robots (robojac.closed_sweep): the assembled samples
against closed forms (the five-bar's circle intersection and Jacobian, the 3-RPR's inverse
kinematics and inverse Jacobian), the dropped samples against the five-bar's reachable set,
the passive block's measure against robojac.singularity, --workers, the planar task from the
mechanism's mobility, the CLI and the report."""

from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pytest
from conftest import ROBOTS

import robojac
from robojac.cli import main
from robojac.loops import AssemblyError, assemble, configuration
from robojac.sweep import sweep

# five_bar (robots/README.md): base revolutes at O1, O2, proximal links l1, distal links l2
O = np.array([[0.0, 0.0], [0.4, 0.0]])
L1, L2 = 0.3, 0.35

# planar_3rpr (exercise 6.2)
A = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 1.5]])
B = np.array([[-0.3, -0.2], [0.3, -0.2], [0.0, 0.3]])


@pytest.fixture(scope="module")
def five_sweep(five):
    return sweep(five, samples=1500, seed=3, keep_jacobians=True)


def _elbows(q: np.ndarray) -> np.ndarray:
    """(N, 2) motor angles -> (N, 2, 2) elbows E_i = O_i + l1 (cos q_i, sin q_i)."""
    return O + L1 * np.stack([np.cos(q), np.sin(q)], axis=-1)


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def test_five_bar_sweep_assemblies_are_the_closed_form_intersections(five, five_sweep):
    """Every assembled sample has its elbows at most 2 l2 apart, its tool at the closed-form
    intersection of the circles |P - E_i| = l2 on the reference assembly's side of the line
    E1 E2, and the Jacobian A^-1 B of the closed form (A rows P - E_i, B = diag((P - E_i) .
    dE_i/dq_i)); its manipulability is |det(A^-1 B)|."""
    res = five_sweep
    c = res.closed
    assert res.rows == ("vx", "vy") and res.dof_names == ("q1", "q2")
    assert c.drawn == 1500 and res.samples + c.dropped.shape[0] == 1500
    assert res.samples > 500  # 711 measured
    E = _elbows(res.q)
    d = np.linalg.norm(E[:, 1] - E[:, 0], axis=1)
    assert np.all(d <= 2 * L2 + 1e-12)
    ref = five.loops.reference
    E_ref = _elbows(ref[[0, 2]][None])[0]
    side = np.sign(_cross(E_ref[1] - E_ref[0], five.frame_position(ref)[:2] - E_ref[0]))
    u = (E[:, 1] - E[:, 0]) / d[:, None]
    h = np.sqrt(L2**2 - (d / 2) ** 2)
    P = (E[:, 0] + E[:, 1]) / 2 + side * h[:, None] * np.column_stack([-u[:, 1], u[:, 0]])
    np.testing.assert_allclose(res.positions[:, :2], P, atol=1e-9)
    dE = L1 * np.stack([-np.sin(res.q), np.cos(res.q)], axis=-1)  # (N, 2, 2)
    Amat = P[:, None, :] - E  # (N, 2, 2) rows P - E_i
    Bmat = np.einsum("nij,nij->ni", Amat, dE)  # (N, 2) diagonal
    J = np.linalg.solve(Amat, Bmat[:, :, None] * np.eye(2))
    np.testing.assert_allclose(res.jacobians, J, atol=1e-8 * np.max(np.abs(J)))
    np.testing.assert_allclose(res.manipulability, np.abs(np.linalg.det(J)), rtol=1e-8)
    # the assemblies close the loops and lie within every joint's limits
    for theta in c.joints[::50]:
        assert np.max(np.abs(robojac.loops.closure_residual(five, theta))) < 1e-9
        assert five.within_limits(theta)


def test_five_bar_sweep_drops_what_cannot_be_assembled(five, five_sweep):
    """Every sample whose elbows are more than 2 l2 apart (no intersection) is dropped. Of the
    dropped samples within reach, most cannot be assembled on the reference's assembly mode
    within the passive joints' limits by robojac.loops.assemble from the reference either;
    the flood fill through neighbouring samples misses a few that the straight line reaches
    (measured: 5 of 40 at 1500 samples, 4 of 40 at 5000; one of them with the elbows 0.12 m
    apart, near the E1 = E2 parallel singularity): at most a quarter may be such misses."""
    c = five_sweep.closed
    drawn = np.vstack([five_sweep.q, c.dropped])
    E = _elbows(drawn)
    far = np.linalg.norm(E[:, 1] - E[:, 0], axis=1) > 2 * L2
    d_dropped = np.linalg.norm(np.diff(_elbows(c.dropped), axis=1)[:, 0], axis=1)
    assert np.sum(d_dropped > 2 * L2) == far.sum() > 0
    within = c.dropped[d_dropped < 2 * L2 - 1e-3]
    assert within.shape[0] > 0 and c.dropped_outside_limits > 0
    ref = five.loops.reference
    E_ref = _elbows(ref[[0, 2]][None])[0]
    side = np.sign(_cross(E_ref[1] - E_ref[0], five.frame_position(ref)[:2] - E_ref[0]))
    missed = 0
    for qa in within[:16]:
        try:
            config = assemble(five, qa)
        except AssemblyError:
            continue
        E = _elbows(qa[None])[0]
        same_mode = np.sign(_cross(E[1] - E[0], five.frame_position(config.joints)[:2] - E[0]))
        missed += bool(same_mode == side and five.within_limits(config.joints))
    assert missed <= 4
    summary = five_sweep.summary()
    assert summary.closed.dropped == c.dropped.shape[0]
    assert summary.closed.assembled == five_sweep.samples


def _platform(robot, theta) -> tuple[np.ndarray, float]:
    T = robot.transform_frame_to_world(theta, "platform")
    return T.translation[:2].copy(), math.atan2(T.rotation[1, 0], T.rotation[0, 0])


def test_3rpr_sweep_against_the_closed_form_inverse_kinematics_and_jacobian(rpr):
    """At every assembled sample: the leg lengths are rho_i = |p + R(phi) B_i - A_i| of the
    platform pose (p, phi) there, and the closed-form inverse Jacobian times the sweep's
    Jacobian (rows vx, vy, wz: the planar task) is the identity."""
    res = sweep(rpr, samples=800, seed=1, frame="platform", keep_jacobians=True)
    assert res.rows == ("vx", "vy", "wz") and res.samples > 100  # 242 measured
    worst_ik = worst_inverse = 0.0
    for qa, theta, J in zip(res.q, res.closed.joints, res.jacobians):
        p, phi = _platform(rpr, theta)
        c, s = math.cos(phi), math.sin(phi)
        RB = B @ np.array([[c, -s], [s, c]]).T
        legs = p + RB - A
        worst_ik = max(worst_ik, float(np.max(np.abs(np.linalg.norm(legs, axis=1) - qa))))
        n = legs / np.linalg.norm(legs, axis=1, keepdims=True)
        K = np.column_stack([n, RB[:, 0] * n[:, 1] - RB[:, 1] * n[:, 0]])
        worst_inverse = max(worst_inverse, float(np.max(np.abs(K @ J - np.eye(3)))))
    assert worst_ik < 1e-9 and worst_inverse < 1e-7


def test_3rpr_sweep_counts_near_parallel_singular_samples_as_singularity_does(rpr):
    """The sweep's sigma_min / sigma_max of C_p is the parallel measure of
    robojac.singularity at the same assembly; the count below the threshold follows."""
    res = sweep(rpr, samples=400, seed=2, near_singular=0.05)
    c = res.closed
    for k in np.linspace(0, res.samples - 1, 5).astype(int):
        report = robojac.singularity(rpr, dict(zip(rpr.dof_names, c.joints[k])))
        parallel = report.classification.details[1]
        assert parallel.kind == "parallel"
        assert abs(parallel.measure - c.parallel_inverse_condition[k]) < 1e-9
    s = res.summary().closed
    assert s.near_parallel_count == int(np.sum(c.parallel_inverse_condition < 0.05))
    assert s.near_parallel_threshold == 0.05


def test_delta_sweep_matches_the_closed_chain_jacobian_at_each_sample():
    """Two implementations: the sweep's batched J_t S from its own continuation, and
    robojac.jacobian at the same actuators (assembled from the reference on its own)."""
    delta = robojac.load("delta")
    res = sweep(delta, samples=200, seed=4, keep_jacobians=True, axes="x,y,z")
    assert res.closed.dropped.shape[0] == 0 and res.samples == 200
    for k in range(0, 200, 40):
        J = robojac.jacobian(delta, res.q[k])[:3]
        np.testing.assert_allclose(res.jacobians[k], J, atol=1e-9)


def test_given_configurations_are_the_actuated_joints(five):
    res = sweep(five, configurations=[[1.7, 1.2], [math.pi, 0.0], [1.6, 1.3]])
    assert res.samples == 2 and res.closed.dropped.tolist() == [[math.pi, 0.0]]
    with pytest.raises(robojac.InvalidConfiguration, match=r"\(N, 2\) \(q1, q2\)"):
        sweep(five, configurations=np.zeros((3, 4)))


def _cut_five_bar(tmp_path):
    """The five-bar cut at the elbow of leg 2 instead of at the tool: the tool rides on the
    reversed distal link 2, three joints from the base (q1, p1, p3), mobility still 2."""
    urdf = """<robot name="cut_five_bar">
  <link name="base"/><link name="prox1"/><link name="dist1"/><link name="dist2r"/>
  <link name="prox2"/><link name="tool_link"/><link name="e2a"/><link name="e2b"/>
  <joint name="q1" type="revolute"><parent link="base"/><child link="prox1"/>
    <axis xyz="0 0 1"/><limit lower="-3.2" upper="3.2" effort="1" velocity="1"/></joint>
  <joint name="p1" type="revolute"><parent link="prox1"/><child link="dist1"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.3" upper="6.3" effort="1" velocity="1"/></joint>
  <joint name="p3" type="revolute"><parent link="dist1"/><child link="dist2r"/>
    <origin xyz="0.35 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.3" upper="6.3" effort="1" velocity="1"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="dist2r"/><child link="tool_link"/>
    <origin xyz="0.1 0 0"/></joint>
  <joint name="e2a_joint" type="fixed"><parent link="dist2r"/><child link="e2a"/>
    <origin xyz="0.35 0 0"/></joint>
  <joint name="q2" type="revolute"><parent link="base"/><child link="prox2"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.2" upper="3.2" effort="1" velocity="1"/></joint>
  <joint name="e2b_joint" type="fixed"><parent link="prox2"/><child link="e2b"/>
    <origin xyz="0.3 0 0"/></joint>
</robot>
"""
    # the five-bar's reference assembly (robots/five_bar.loops.yaml), leg 2 reversed
    q1, p1, q2, p2 = 1.7, -1.0603200431, 1.2, 1.2365760573
    p3 = (q2 + p2 + math.pi) - (q1 + p1)
    loops = (
        "closed_loop: [[e2a, e2b]]\ntype: [3d]\nname_mot: [q1, q2]\n"
        f"reference: {{q1: {q1}, p1: {p1}, p3: {p3}, q2: {q2}}}\n"
    )
    (tmp_path / "cut.urdf").write_text(urdf)
    (tmp_path / "cut.loops.yaml").write_text(loops)
    return robojac.load(tmp_path / "cut.urdf", tool="tool_link")


def test_planar_task_follows_the_mechanisms_mobility(five, rpr, tmp_path):
    """The planar task has as many rows as the mechanism can move the frame: five_bar
    (mobility 2) x, y; planar_3rpr (mobility 3) x, y, rz; a five-bar whose tool is three
    joints from the base still x, y (its path alone would say x, y, rz)."""
    from robojac.planar import detect_plane
    from robojac.singularity import task_for

    assert task_for(five).labels == ("vx", "vy")
    assert task_for(rpr).labels == ("vx", "vy", "wz")
    cut = _cut_five_bar(tmp_path)
    assert cut.loops.mobility == 2
    plane = detect_plane(cut)
    assert plane.joints == ("q1", "p1", "p3") and plane.dof == 2
    assert task_for(cut).labels == ("vx", "vy")
    report = robojac.singularity(cut, [1.7, 1.2])
    assert report.labels == ("vx", "vy") and report.plane is not None
    assert robojac.singularity(five, [1.7, 1.2]).labels == ("vx", "vy")
    assert robojac.singularity(rpr, rpr.loops.reference[rpr.loops.actuated_index]).labels == (
        "vx",
        "vy",
        "wz",
    )
    res = sweep(cut, samples=200, seed=0)
    assert res.rows == ("vx", "vy") and res.samples > 0


def test_sweep_workers_ship_the_loops_file(tmp_path):
    """A closed chain loaded from a path (the workers get its URDF text and the loops file's
    text): two workers give exactly the one-process result (blocks start from the reference
    on their own)."""
    for suffix in (".urdf", ".loops.yaml"):
        shutil.copy(ROBOTS / f"five_bar{suffix}", tmp_path / f"linkage{suffix}")
    robot = robojac.load(tmp_path / "linkage.urdf")
    one = sweep(robot, samples=4200, seed=5)
    two = sweep(robot, samples=4200, seed=5, workers=2)
    assert two.workers == 2
    np.testing.assert_array_equal(two.q, one.q)
    np.testing.assert_array_equal(two.closed.dropped, one.closed.dropped)
    np.testing.assert_allclose(two.singular_values, one.singular_values, rtol=1e-12)


def test_engine_spec_of_a_closed_chain_rebuilds_its_loops(tmp_path):
    from robojac.engine import robot_spec, worker_robot

    for suffix in (".urdf", ".loops.yaml"):
        shutil.copy(ROBOTS / f"five_bar{suffix}", tmp_path / f"linkage{suffix}")
    robot = robojac.load(tmp_path / "linkage.urdf")
    spec = robot_spec(robot)
    (tmp_path / "linkage.loops.yaml").unlink()  # the worker needs only the spec
    again = worker_robot(spec)
    assert again.loops is not None and again.loops.actuated == ("q1", "q2")
    np.testing.assert_allclose(again.loops.reference, robot.loops.reference, atol=1e-12)


def test_cli_sweep_of_a_closed_chain(capsys, tmp_path):
    assert main(["sweep", "five_bar", "--samples", "300", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    c = out["closed_chain"]
    assert c["drawn"] == 300 and c["assembled"] + c["dropped"] == 300
    assert out["samples"] == c["assembled"] and out["dof_names"] == ["q1", "q2"]
    assert out["rows"] == ["vx", "vy"] and c["mobility"] == 2
    assert set(c["passive_sigma_min"]) >= {"min", "median", "max"}
    assert main(["sweep", "five_bar", "--samples", "300", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert f"300 drawn, {c['assembled']} assembled, {c['dropped']} dropped" in text
    assert "near parallel-singular" in text
    with np.load(tmp_path / "sweep.npz") as z:
        assert z["joints"].shape == (c["assembled"], 4)
        assert z["dropped"].shape == (c["dropped"], 2)


def test_open_chain_sweep_json_has_no_closed_chain(capsys):
    assert main(["sweep", "planar_3r", "--samples", "50", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["closed_chain"] is None


def test_report_of_a_closed_chain(tmp_path, capsys):
    from robojac.report import write_report

    five = robojac.load("five_bar")
    result = write_report(
        five,
        tmp_path / "r",
        frame=None,
        random_configurations=1,
        sweep_samples=300,
        audit_samples=1,
        monte_carlo=50,
    )
    content = result.content
    assert content["robot"]["actuated"] == ["q1", "q2"] and content["robot"]["dof"] == 2
    first = content["configurations"][0]
    assert first["label"] == "reference assembly" and first["q"] == [1.7, 1.2]
    assert set(first["joints"]) == {"q1", "p1", "q2", "p2"}
    assert content["audit"]["ok"]
    sing = content["singularity"][0]
    assert sing["classification"]["architecture"] == "parallel mechanism"
    sensitivity = content["errors"]["reports"][0]["sensitivity"]["joints"]
    assert [s["joint"] for s in sensitivity] == ["q1", "q2"]
    assert content["sweep"]["closed_chain"]["drawn"] == 300
    page = result.index_html.read_text()
    assert "closed chain" in page and "tool~distal2_end" in page and "dropped" in page
    # the CLI: --q takes the actuated joints by name
    out = tmp_path / "cli"
    args = ["report", "planar_3rpr", "-o", str(out), "--samples", "200", "--audit-samples", "1"]
    assert main([*args, "--q", "rho1=0.9,rho2=0.85,rho3=0.7", "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["configurations"][0]["q"] == [0.9, 0.85, 0.7]
    assert printed["singularity"][0]["axes"] == ["vx", "vy", "wz"]
    expected = configuration(robojac.load("planar_3rpr"), [0.9, 0.85, 0.7]).by_name
    assert printed["configurations"][0]["joints"] == pytest.approx(expected, abs=1e-12)


def test_mjcf_four_bar_sweep_assembles_what_assemble_does():
    """A MJCF loop of mobility 1: along the crank the straight-line continuation of
    robojac.loops.assemble is the only path, so a sample is assembled by the sweep exactly when
    assemble closes it from the reference within the joints' limits; the engine's spec carries
    the MJCF text (its equality loop) to the workers."""
    from conftest import DATA

    from robojac.engine import robot_spec, worker_robot

    bar = robojac.load(DATA / "mjcf" / "four_bar.xml")
    res = sweep(bar, samples=120, seed=0)
    drawn = np.concatenate([res.q[:, 0], res.closed.dropped[:, 0]])
    assembled = set(res.q[:, 0].tolist())
    for x in drawn:
        try:
            ok = bar.within_limits(assemble(bar, [x]).joints)
        except AssemblyError:
            ok = False
        assert ok == (x in assembled), x
    assert 0 < res.samples < 120
    again = worker_robot(robot_spec(bar))
    assert again.loops is not None and again.loops.actuated == bar.loops.actuated
