"""Closed-chain inverse kinematics (robojac.parallel.solve_closed_ik, `robojac ik` on a closed
chain): methods, restarts, seeds, budgets and the JSON keys.

What is checked against something independent:

* answers against the five-bar's closed form (both distal links 0.35 m from the elbows
  ``E_i = B_i + 0.3 (cos q_i, sin q_i)``), the 3-RPR's closed-form leg lengths and the loop
  closure residual of the returned joints;
* lm's and dls's first step against the damped step computed here from the five-bar's
  closed-form Jacobian ``A dP = B dq`` (A rows (P - E_i), B = diag((P - E_i) . dE_i/dq_i)) and
  the two damping rules (lm: 1e-2 max diag(J J^T); dls: |f|^2 + 1e-4 max diag(J J^T));
* restarts: an out-of-reach target uses every restart allowed, a target the first start
  cannot reach is solved with restarts, and the same seed gives the same answer;
* the JSON keys against those the open-chain `robojac ik --json` prints in the same run.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pinocchio as pin
import pytest
from conftest import delta_leg_gaps

import robojac
from robojac.cli import main
from robojac.exceptions import InvalidArgument
from robojac.loops import closure_residual
from robojac.parallel import solve_closed_ik

BASES = (np.array([0.0, 0.0]), np.array([0.4, 0.0]))  # five_bar.urdf: q1, q2 positions [m]
PROXIMAL, DISTAL = 0.3, 0.35  # link lengths [m]
FAR = [2.0, 2.0, 0.0]  # beyond the five-bar's reach (0.4 + 0.3 + 0.35 from either base)
# reached by the five-bar (q1, q2 ~ (-1.07, 1.81)), but lm from the reference assembly stalls
HARD = [0.0532, 0.0749, 0.0]


def elbows(q) -> list[np.ndarray]:
    """The five-bar's elbow positions E_i (2,) [m] for actuator angles q (2,)."""
    return [b + PROXIMAL * np.array([math.cos(t), math.sin(t)]) for b, t in zip(BASES, q)]


def assert_five_bar_reaches(five, result, target) -> None:
    """The closed form: both distal links end at the target; the joints close the loop, and
    their forward kinematics put the tool there."""
    P = np.asarray(target, dtype=float)[:2]
    for E in elbows(result.q):
        assert abs(np.linalg.norm(P - E) - DISTAL) < 1e-9
    joints = np.array([result.joints[n] for n in five.dof_names])
    assert np.max(np.abs(closure_residual(five, joints))) < 1e-10
    tool = five.transform_frame_to_world(joints, "tool").translation
    assert np.allclose(tool[:2], P, atol=1e-9)
    assert five.within_limits(joints)


def five_bar_jacobian(q, P) -> np.ndarray:
    """(2, 2) dP/dq of the five-bar from its closed form A dP = B dq."""
    E = elbows(q)
    dE = [PROXIMAL * np.array([-math.sin(t), math.cos(t)]) for t in q]
    A = np.array([P - e for e in E])
    B = np.diag([(P - e) @ d for e, d in zip(E, dE)])
    return np.linalg.solve(A, B)


@pytest.mark.parametrize("method", ["lm", "dls", "newton"])
def test_each_method_reaches_the_closed_form(five, method):
    target = [0.2, 0.4, 0.0]
    result = solve_closed_ik(five, target, axes="x,y", method=method, restarts=0)
    assert result.success and result.status == "converged", result.status
    assert result.method == method and result.restarts == 0
    assert_five_bar_reaches(five, result, target)


def test_newton_gives_the_3rpr_closed_form_leg_lengths(rpr):
    p, phi = np.array([1.0, 0.62]), 0.55
    # the 3-RPR of exercise 6.2 (robots/README.md): base anchors A_i, platform points B_i,
    # rho_i = |p + R(phi) B_i - A_i|
    A = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 1.5]])
    B = np.array([[-0.3, -0.2], [0.3, -0.2], [0.0, 0.3]])
    R = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    lengths = [np.linalg.norm(p + R @ b - a) for a, b in zip(A, B)]
    target = pin.SE3(pin.rpy.rpyToMatrix(0, 0, phi), np.array([*p, 0.0]))
    result = solve_closed_ik(rpr, target, method="newton", restarts=0)
    assert result.success and result.axes == ("x", "y", "rz"), result.status
    assert np.allclose(result.q, lengths, atol=1e-9)


@pytest.mark.parametrize("method", ["dls", "newton"])
def test_the_delta_satisfies_its_leg_equations_with_each_method(method):
    """|Rz(-gamma_i) p + (r, 0, 0) - E_i(t_i)| = l_b (robots/README.md: hips at radius 0.2 m,
    upper arms 0.2 m, forearms 0.45 m, platform radius 0.05 m) for the returned hips."""
    delta = robojac.load("delta")
    p = np.array([-0.06, 0.04, -0.33])
    result = solve_closed_ik(delta, p, method=method, restarts=0)
    assert result.success and result.method == method, result.status
    assert max(abs(g) for g in delta_leg_gaps(p, result.q)) < 1e-9
    joints = np.array([result.joints[n] for n in delta.dof_names])
    assert np.max(np.abs(closure_residual(delta, joints))) < 1e-10


@pytest.mark.parametrize("method", ["lm", "dls"])
def test_the_first_step_is_the_methods_damped_step(five, method):
    """One step from the reference: qa - J^T (J J^T + lambda I)^-1 f with lm's or dls's
    damping, J the closed-form Jacobian (lm takes the step only if the error falls: it does
    here, the target being 2 cm from the tool)."""
    loops = five.loops
    q = loops.reference[loops.actuated_index]
    P = five.transform_frame_to_world(loops.reference, "tool").translation[:2]
    target = np.array([P[0] + 0.02, P[1] - 0.01, 0.0])
    J = five_bar_jacobian(q, P)
    f = P - target[:2]
    scale = float((J * J).sum(1).max())
    damping = 1e-2 * scale if method == "lm" else f @ f + 1e-4 * scale
    expected = q - J.T @ np.linalg.solve(J @ J.T + damping * np.eye(2), f)
    one = solve_closed_ik(five, target, axes="x,y", method=method, restarts=0, max_iterations=1)
    assert one.iterations == 1 and one.status == "max_iterations"
    assert np.allclose(one.q, expected, atol=1e-9)
    lm, dls = (
        solve_closed_ik(five, target, axes="x,y", method=m, restarts=0, max_iterations=1)
        for m in ("lm", "dls")
    )
    assert np.max(np.abs(lm.q - dls.q)) > 1e-4  # the two dampings take different steps


def test_out_of_reach_uses_every_restart_allowed(five):
    for restarts in (0, 1, 4):
        result = solve_closed_ik(five, FAR, axes="x,y", restarts=restarts)
        assert not result.success and result.restarts == restarts
        assert result.status == "stalled"
    # the best effort is the point of the workspace (within 0.3 + 0.35 of both bases) nearest
    # the target: leg 1 at full stretch towards FAR, a point that leg 2 reaches too
    far, reach = np.array(FAR[:2]), PROXIMAL + DISTAL
    stretched = BASES[0] + reach * (far - BASES[0]) / np.linalg.norm(far - BASES[0])
    assert np.linalg.norm(stretched - BASES[1]) < reach
    nearest = float(np.linalg.norm(far - stretched))
    joints = np.array([result.joints[n] for n in five.dof_names])
    tool = five.transform_frame_to_world(joints, "tool").translation[:2]
    assert result.position_error == pytest.approx(nearest, abs=1e-6)
    assert np.allclose(tool, stretched, atol=1e-4)  # a flat minimum: ~sqrt of the error


def test_restarts_solve_what_the_first_start_cannot(five):
    alone = solve_closed_ik(five, HARD, axes="x,y", restarts=0)
    assert not alone.success and alone.restarts == 0
    helped = solve_closed_ik(five, HARD, axes="x,y", restarts=20, seed=1)
    assert helped.success, helped.status
    assert 1 <= helped.restarts < 20  # restarts stop at the first verified answer
    assert_five_bar_reaches(five, helped, HARD)


def test_the_same_seed_gives_the_same_answer(five):
    first, again = (solve_closed_ik(five, HARD, axes="x,y", restarts=20, seed=7) for _ in range(2))
    assert first.success and again.success
    assert first.restarts == again.restarts and first.iterations == again.iterations
    assert np.array_equal(first.q, again.q) and first.joints == again.joints
    # the seed is what the restarts draw from: some seed takes another path
    paths = {
        (r.restarts, tuple(np.round(r.q, 9)))
        for r in (solve_closed_ik(five, HARD, axes="x,y", restarts=20, seed=s) for s in range(6))
    }
    assert len(paths) > 1


def test_bad_options_are_refused_by_name(five):
    with pytest.raises(InvalidArgument, match="unknown IK method 'gauss'"):
        solve_closed_ik(five, [0.2, 0.4, 0.0], method="gauss")
    with pytest.raises(InvalidArgument, match="restarts must be"):
        solve_closed_ik(five, [0.2, 0.4, 0.0], restarts=-1)
    with pytest.raises(InvalidArgument, match="newton needs a square task.*x, y, z"):
        solve_closed_ik(five, [0.2, 0.4, 0.0], axes="x,y,z", method="newton", restarts=0)
    with pytest.raises(InvalidArgument, match="restarts=3: method newton runs one start"):
        solve_closed_ik(five, [0.2, 0.4, 0.0], axes="x,y", method="newton", restarts=3)


# --------------------------------------------------------------------------------------------
# the command


def run_json(capsys, argv) -> tuple[int, dict]:
    code = main([*argv, "--json"])
    return code, json.loads(capsys.readouterr().out)


def test_cli_passes_method_restarts_and_seed_through(capsys, five):
    argv = ["ik", "five_bar", "--position", ",".join(map(str, HARD))]
    code, alone = run_json(capsys, [*argv, "--restarts", "0"])
    assert code == 1 and alone["restarts"] == 0 and not alone["success"]
    code, out = run_json(capsys, [*argv, "--restarts", "20", "--seed", "7", "--method", "dls"])
    assert code == 0 and out["method"] == "dls" and out["success"]
    api = solve_closed_ik(five, HARD, axes="x,y", method="dls", restarts=20, seed=7)
    assert out["restarts"] == api.restarts >= 1 and out["q"] == api.q.tolist()
    code, out = run_json(capsys, [*argv, "--restarts", "20", "--seed", "7", "--method", "dls"])
    assert out["q"] == api.q.tolist()  # the same seed, the same answer
    argv = ["ik", "five_bar", "--position", "0.2,0.4,0", "--method", "newton"]
    code, out = run_json(capsys, argv)
    assert code == 0 and out["method"] == "newton" and out["restarts"] == 0


def test_cli_json_has_the_open_chain_keys(capsys):
    code, serial = run_json(capsys, ["ik", "planar_3r", "--position", "2,1,0"])
    assert code == 0
    code, closed = run_json(capsys, ["ik", "five_bar", "--position", "0.2,0.4,0"])
    assert code == 0
    # a closed chain has no trace and no list of postures (both flags are refused)
    assert set(serial) - {"trace", "solutions"} <= set(closed)
    assert {"robot", "joints", "inverse_jacobian"} <= set(closed)
    for key in ("iterations", "restarts"):
        assert type(closed[key]) is int
    assert closed["method"] == serial["method"] == "lm"


def test_cli_tol_is_the_solvers_stopping_rule(capsys):
    """--tol 1e-3 stops the solver 1e-3 from the target: the check then refuses the answer
    (it was replaced by 1e-12 before)."""
    code, out = run_json(capsys, ["ik", "five_bar", "--position", "0.2,0.4,0", "--tol", "1e-3"])
    assert code == 1 and out["status"] == "check_failed" and out["restarts"] == 0
    assert 1e-6 < out["position_error"] <= 1e-3


@pytest.mark.parametrize(
    "flags, named",
    [
        (["--method", "newton", "--axes", "x,y,z"], "--method newton|method newton"),
        (["--method", "newton", "--restarts", "3"], "--restarts"),
        (["--method", "newton", "--seed", "3"], "--seed"),
        (["--trace"], "--trace"),
        (["--all-solutions"], "--all-solutions"),
    ],
)
def test_cli_refuses_flags_it_cannot_honour_by_name(capsys, flags, named):
    assert main(["ik", "five_bar", "--position", "0.2,0.4,0", *flags]) == 1
    captured = capsys.readouterr()
    assert captured.out == ""
    assert re.search(named, captured.err), captured.err
