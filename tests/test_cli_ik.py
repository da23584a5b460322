"""`robojac ik` as a user sees it: the chapter's worked example with its trace table, the JSON
schema, exit codes, posture counts, and errors."""

from __future__ import annotations

import itertools
import json
import math
import subprocess
import sys

import numpy as np
from conftest import ROOT

from robojac.cli import main

BOOK = [
    "ik",
    "planar_3r",
    "--position",
    "0.5,3.0,0",
    "--rpy",
    "0,0,2*pi/3",
    "--axes",
    "x,y,rz",
    "--method",
    "newton",
    "--q0",
    "pi/3,pi/6,pi/6",
]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def closed_form_elbow_up():
    """The book example's exact answer: remove l3 = 1, then the 2R law of cosines."""
    phi = 2 * math.pi / 3
    wx, wy = 0.5 - math.cos(phi), 3.0 - math.sin(phi)
    t2 = math.acos((wx * wx + wy * wy - 4.0 - 1.0) / 4.0)
    t1 = math.atan2(wy, wx) - math.atan2(math.sin(t2), 2.0 + math.cos(t2))
    return [t1, t2, phi - t1 - t2]


def test_book_example_trace_table(capsys):
    code, out, _ = run(capsys, *BOOK, "--trace")
    assert code == 0
    lines = out.splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("i "))
    first = lines[header + 2].split()
    # iteration 0 of section 6.3: theta(0), f(theta(0)), h(0), as printed in the book
    theta0, f0, h0 = first[1:4], first[4:7], first[7:10]
    assert first[0] == "0"
    assert theta0 == ["1.0472", "0.5236", "0.5236"]
    assert f0 == ["0.0000", "0.5981", "0.0000"]
    assert h0 == ["0.5981", "-1.6340", "1.0359"]
    second = lines[header + 3].split()
    assert second[:7] == ["1", "0.4491", "2.1576", "-0.5123", "-0.0587", "-0.7559", "0.0000"]
    assert "theta(i+1) = theta(i) - h(i)" in out
    assert "solved: status converged" in out


def test_book_example_json(capsys):
    code, out, _ = run(capsys, *BOOK, "--trace", "--json")
    data = json.loads(out)
    assert code == 0
    assert set(data) == {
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
    assert data["success"] is True and data["status"] == "converged" and data["restarts"] == 0
    assert data["within_limits"] is True and data["method"] == "newton"
    assert data["frame"] == "tool" and data["axes"] == ["x", "y", "rz"]
    np.testing.assert_allclose(data["q"], closed_form_elbow_up(), atol=1e-10)
    first = data["trace"][0]
    assert set(first) == {"iteration", "start", "polish", "q", "residual", "step"}
    np.testing.assert_allclose(first["residual"], [0.0, 0.5981, 0.0], atol=5e-5)
    np.testing.assert_allclose(first["step"], [0.5981, -1.6340, 1.0359], atol=5e-5)
    assert data["trace"][-1]["step"] is None
    assert data["iterations"] == len(data["trace"]) - 1
    assert data["position_error"] <= 1e-10 and data["orientation_error"] <= 1e-10


def test_no_solution_exits_1_with_the_best_effort(capsys):
    code, out, err = run(capsys, "ik", "planar_3r", "--position", "5,0,0", "--axes", "x,y")
    assert code == 1
    assert "no solution found" in err and "NOT solved" in out
    code, out, _ = run(capsys, "ik", "planar_3r", "--position", "5,0,0", "--axes", "x,y", "--json")
    data = json.loads(out)
    assert code == 1 and data["success"] is False
    assert abs(data["position_error"] - 1.0) < 1e-6  # the arm stretched towards (5, 0)


def test_lm_on_ur5_with_a_quaternion(capsys):
    # a pose of the UR5 tool: rotation pi about x, i.e. the quaternion (0, 1, 0, 0)
    code, out, _ = run(
        capsys, "ik", "ur5", "--position", "0.4,0.2,0.3", "--quat", "0,1,0,0", "--json"
    )
    data = json.loads(out)
    assert code == 0 and data["success"] and data["trace"] == [] and data["solutions"] == []
    import robojac

    robot = robojac.load("ur5")
    T = robot.transform_frame_to_world(data["q"])  # independent forward kinematics
    np.testing.assert_allclose(T.translation, [0.4, 0.2, 0.3], atol=1e-9)
    np.testing.assert_allclose(T.rotation, np.diag([1.0, -1.0, -1.0]), atol=1e-9)


def test_all_solutions_counts_the_four_postures_of_the_short_torus(capsys):
    argv = ["ik", "torus_3r_short", "--position", "0.6,0.5,0.5", "--all-solutions"]
    code, out, _ = run(capsys, *argv, "--json")
    data = json.loads(out)
    assert code == 0 and len(data["solutions"]) == 4
    code, out, _ = run(capsys, *argv)
    assert code == 0 and "4 distinct solutions" in out


def test_usage_errors_exit_1_with_one_line(capsys):
    code, _, err = run(capsys, "ik", "ur5", "--position", "0.4,0.2,0.3", "--method", "newton")
    assert code == 1 and "square" in err and len(err.strip().splitlines()) == 1
    assert "error:" in err
    argv = ["ik", "panda", "--position", "0.4,0,0.5", "--rpy", "pi,0,0", "--method", "newton"]
    code, _, err = run(capsys, *argv)
    assert code == 1 and "square" in err and "'lm' or 'dls'" in err and "choose" not in err
    code, _, err = run(capsys, "ik", "ur5", "--position", "0.4,0.2", "--json")
    assert code == 1 and "--position" in err
    code, _, err = run(capsys, "ik", "planar_3r", "--position", "1,1,0", "--axes", "x,q")
    assert code == 1 and "unknown axis" in err
    code, _, err = run(capsys, "ik", "planar_3r", "--position", "1,1,0", "--q0", "1,2")
    assert code == 1 and "3 degrees of freedom" in err


def test_newton_refuses_restarts_and_seed_it_would_ignore(capsys):
    """newton runs one start: --restarts and --seed are refused by name (exit 1) instead of
    being ignored, except with --all-solutions, whose random starts they set."""
    for flag, value in (("--restarts", "5"), ("--seed", "3")):
        code, out, err = run(capsys, *BOOK, flag, value)
        assert code == 1 and out == "" and flag in err and "lm or dls" in err
    assert run(capsys, *BOOK)[0] == 0
    extra = ["--all-solutions", "--restarts", "5", "--seed", "3", "--json"]
    first, second = (run(capsys, *BOOK, *extra) for _ in range(2))
    assert first[0] == second[0] == 0
    solutions = json.loads(first[1])["solutions"]
    assert len(solutions) >= 1 and solutions == json.loads(second[1])["solutions"]


def test_module_entry_point_exit_code():
    proc = subprocess.run(
        [sys.executable, "-m", "robojac", *BOOK],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert "0.6989" in proc.stdout and "1.4319" in proc.stdout and "-0.0364" in proc.stdout


def test_success_tolerances_follow_a_loose_tol(capsys):
    """--tol is the solver's stopping rule; success is judged by the position and orientation
    tolerances, so a tol looser than 1e-6 needs looser success tolerances to succeed."""
    argv = ["ik", "ur5", "--position", "0.4,0.2,0.3", "--rpy", "pi,0,0", "--tol", "1e-3"]
    code, out, _ = run(capsys, *argv, "--json")
    assert code == 1 and json.loads(out)["status"] == "check_failed"
    loose = ["--position-tolerance", "1e-3", "--orientation-tolerance", "1e-3"]
    code, out, _ = run(capsys, *argv, *loose, "--json")
    data = json.loads(out)
    assert code == 0 and data["success"]
    import pinocchio as pin

    import robojac

    T = robojac.load("ur5").transform_frame_to_world(data["q"])  # independent forward kinematics
    assert np.linalg.norm(T.translation - [0.4, 0.2, 0.3]) <= 1e-3
    assert np.linalg.norm(pin.log3(T.rotation @ np.diag([1.0, -1.0, -1.0]))) <= 1e-3
    code, _, err = run(capsys, *argv, "--orientation-tolerance", "-1e-3")
    assert code == 1 and "orientation_tolerance must be positive" in err


def test_json_explains_a_check_failed(capsys):
    """A loose --tol stops the solver where the check refuses it: the JSON says which frame,
    method and axes were judged, and whether the joints were within their limits."""
    argv = ["ik", "ur5", "--position", "0.4,0.2,0.3", "--axes", "x,y,z", "--tol", "1e-2"]
    code, out, _ = run(capsys, *argv, "--json")
    data = json.loads(out)
    assert code == 1 and data["status"] == "check_failed"
    assert data["within_limits"] is True and data["method"] == "lm"
    assert data["frame"] == "tool0" and data["axes"] == ["x", "y", "z"]
    assert data["position_error"] > 1e-6 and data["orientation_error"] is None


def test_trace_table_labels_restarts_and_shows_raw_iterates(capsys):
    """With restarts a start column appears; within a start each printed row is the previous
    one minus its h (to the printed decimals), also where a joint has passed -pi (in start 4,
    the first random one after the three seeded restarts)."""
    argv = ["ik", "planar_3r", "--position", "5,0,0", "--axes", "x,y", "--restarts", "4"]
    code, out, _ = run(capsys, *argv, "--q0", "0.3,0.2,0.1", "--trace")
    assert code == 1
    lines = out.splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("start "))
    rows = []
    for line in lines[header + 2 :]:
        if not line.strip() or line.startswith("theta"):
            break
        cells = line.split()
        polish = cells[1] == "polish"
        cells = [cells[0] + " polish", *cells[2:]] if polish else cells
        rows.append((cells[0], int(cells[1]), [float(x) for x in cells[2:] if x != "-"]))
    assert {r[0] for r in rows} >= {"0", "1", "2", "3", "4"}
    assert any(abs(v) > math.pi for r in rows for v in r[2][:3])  # not shifted by 2 pi
    for (start_a, _, a), (start_b, _, b) in itertools.pairwise(rows):
        if len(a) == 5:  # h(i) is "-": the start ends here
            assert start_b != start_a
            continue
        assert start_b == start_a
        np.testing.assert_allclose(b[:3], np.array(a[:3]) - a[5:8], atol=3e-4)
    assert "within a start" in out
