"""``robojac place``: inverse reachability from a map, confirmed by IK. The planar_3r case is
built so that one candidate sees every task pose exactly on a map sample, where the map's
count must equal the annulus closed form; every confirmed ``q`` is checked by an independent
forward kinematics from the chosen base."""

from __future__ import annotations

import json
import math

import numpy as np
import pinocchio as pin
import pytest

import robojac
from robojac.cli import main
from robojac.place import place, read_task
from robojac.reach import reachability_map
from robojac.reach_io import write_reach


def _base(x: float, y: float, yaw: float, z: float = 0.0) -> np.ndarray:
    B = np.eye(4)
    B[:3, :3] = pin.rpy.rpyToMatrix(0, 0, yaw)
    B[:3, 3] = (x, y, z)
    return B


def _check_confirmed(robot, result, tasks, frame, axes_rows):
    data = robot.model.createData()
    fid = robot.frame_id(frame)
    for p in result.ranking:
        B = _base(p.x, p.y, p.yaw, result.floor)
        for T, q in zip(tasks, p.q):
            if np.isnan(q).any():
                continue
            pin.framesForwardKinematics(robot.model, data, robot.to_pinocchio(q))
            W = B @ data.oMf[fid].homogeneous  # the frame in the world, from that base
            assert np.linalg.norm((W[:3, 3] - T[:3, 3])[axes_rows]) <= 1e-6


@pytest.fixture(scope="module")
def planar():
    robot = robojac.load("planar_3r")
    return robot, reachability_map(robot, resolution=0.25, orientations=16)


def test_planar_map_count_is_exact_on_samples_and_the_best_is_confirmed(planar):
    robot, m = planar
    yaw = 2 * math.pi * 3 / 16
    B = _base(0.5, 0.25, yaw)
    # task poses: map samples (voxel centre, angle k) reachable by the closed form, away from
    # the annulus boundary, seen from B
    rng = np.random.default_rng(2)
    picks = []
    phis = np.arctan2(m.rotations[:, 1, 0], m.rotations[:, 0, 0])
    while len(picks) < 6:
        v, k = int(rng.integers(m.voxels)), int(rng.integers(16))
        w = m.centers[v, :2] - np.array([math.cos(phis[k]), math.sin(phis[k])])
        r = np.hypot(*w)
        if 1.05 < r < 2.95:
            H = np.eye(4)
            H[:3, :3], H[:3, 3] = m.rotations[k], m.centers[v]
            picks.append(B @ H)
    tasks = np.array(picks)
    result = place(robot, m, tasks, yaw_steps=16, confirm=3)
    c = result.candidates
    at_B = (np.abs(c[:, 0] - 0.5) < 1e-9) & (np.abs(c[:, 1] - 0.25) < 1e-9)
    at_B &= np.abs(c[:, 2] - yaw) < 1e-9
    assert at_B.sum() == 1
    assert c[at_B, 3][0] == 6  # every task pose lands on a reachable map sample
    assert result.best.map_reached == 6 and result.best.reached == 6
    _check_confirmed(robot, result, tasks, None, [0, 1])
    # a pose the closed form says is out of reach is out of the count
    far = tasks.copy()
    far[:, 0, 3] += 20.0
    with pytest.raises(robojac.InvalidArgument, match="reach bound"):
        place(robot, m, np.concatenate([tasks, far[:1]]), yaw_steps=16)


def test_cli_place_ur5(tmp_path, capsys):
    robot = robojac.load("ur5")
    m = reachability_map(robot, resolution=0.2, orientations=8, frame="tool0")
    write_reach(m, tmp_path / "map")
    tasks = [
        {"position": [1.3, 0.2, 0.3], "rpy": [math.pi, 0, 0]},
        {"position": [1.4, 0.3, 0.35], "rpy": [math.pi, 0, 0.5]},
        {"position": [1.2, 0.4, 0.5], "quaternion": [0.7071068, 0.7071068, 0, 0]},
    ]
    (tmp_path / "task.json").write_text(json.dumps(tasks))
    code = main(["place", "ur5", "--reach", str(tmp_path / "map"), "--task",
                 str(tmp_path / "task.json"), "--yaw-steps", "12", "--json"])  # fmt: skip
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["tasks"] == 3 and out["best"]["reached"] >= 2
    assert (tmp_path / "map" / "place.png").read_bytes()[:4] == b"\x89PNG"
    best = out["best"]
    B = _base(best["x"], best["y"], best["yaw"])
    data = robot.model.createData()
    T = read_task(tmp_path / "task.json")
    for Tk, q in zip(T, best["q"]):
        if q is None:
            continue
        pin.framesForwardKinematics(robot.model, data, robot.to_pinocchio(np.array(q)))
        W = B @ data.oMf[robot.frame_id("tool0")].homogeneous
        assert np.allclose(W, Tk, atol=1e-6)
    assert main(["place", "ur5", "--reach", str(tmp_path / "map"), "--task",
                 str(tmp_path / "task.json")]) == 0  # fmt: skip
    assert "best: x =" in capsys.readouterr().out


def test_bad_task_files_and_robots(tmp_path, planar, capsys):
    _robot, m = planar
    write_reach(m, tmp_path / "map")
    bad = tmp_path / "bad.json"
    bad.write_text('[{"position": [1, 2, 0]}, {"position": [1, 2], "rpy": [0, 0, 0]}]')
    assert main(["place", "planar_3r", "--reach", str(tmp_path / "map"), "--task", str(bad)]) == 1
    assert "pose 1" in capsys.readouterr().err
    bad.write_text("{nope")
    assert main(["place", "planar_3r", "--reach", str(tmp_path / "map"), "--task", str(bad)]) == 1
    assert "not JSON" in capsys.readouterr().err
    bad.write_text('[{"position": [1, 0, 0]}]')
    assert main(["place", "ur5", "--reach", str(tmp_path / "map"), "--task", str(bad)]) == 1
    assert "not 'ur5'" in capsys.readouterr().err
    assert main(["place", "ur5", "--reach", str(tmp_path), "--task", str(bad)]) == 1
    assert "no reachability map" in capsys.readouterr().err


def test_nearest_orientation_and_ranking_ties_go_to_the_first_entry():
    """Entries equal but for rounding are tied (robojac._ties's rule) and go to the first: a
    second map sample 1e-13 (relatively) nearer the target than the first, a candidate's mean
    manipulability 0.1 + 0.2 against another's 0.3 (plain argmax / lexsort pick the later)."""
    from types import SimpleNamespace

    from robojac.place import _Lookup, _rank

    R = pin.rpy.rpyToMatrix(0.1, -0.4, 0.7)
    Rk = np.stack([R, R * (1 + 1e-13), -R])
    m = SimpleNamespace(centers=np.zeros((1, 3)), resolution=0.1, rotations=Rk, kind="pose")
    assert _Lookup(m).orientation(np.stack([R, -R])).tolist() == [0, 2]
    reached = np.array([1, 2, 1, 2])
    manip = np.array([0.9, 0.3, 0.2, 0.1 + 0.2])
    assert manip[3] > manip[1]  # IEEE double: 0.30000000000000004
    assert _rank(reached, manip).tolist() == [1, 3, 0, 2]


def _planar_tasks(m, dz=None):
    """Four task poses on the planar map's plane (z = the plane's height), at angles about z;
    ``dz``: {index: height offset [m]}."""
    plane = m.centers[0, 2]
    out = []
    for i, (x, y, phi) in enumerate([(1.5, 0.5, 0.3), (1.0, 1.5, 1.2), (2.0, -0.5, -0.4),
                                     (0.5, 2.0, 2.0)]):  # fmt: skip
        H = _base(x, y, phi, plane + (dz or {}).get(i, 0.0))
        out.append(H)
    return np.array(out)


def test_place_refuses_task_poses_off_a_planar_maps_plane(planar, tmp_path, capsys):
    """A planar robot cannot leave its plane: a task pose above or below it, or tilted out of
    it, is refused by index (it used to be moved onto the plane silently, and the confirmation
    then reported as reached a pose the robot misses by the offset). Off by less than the
    map's position tolerance (1e-6 m) is on the plane."""
    robot, m = planar
    plane = float(m.centers[0, 2])
    tol = m.budget["position_tolerance"]
    assert tol == 1e-6
    ok = place(robot, m, _planar_tasks(m, {2: 0.4 * tol}), yaw_steps=8, confirm=1)
    assert ok.best.reached is not None
    with pytest.raises(robojac.InvalidArgument, match="task pose 2 ") as exc:
        place(robot, m, _planar_tasks(m, {2: 1e-3}), yaw_steps=8)
    msg = str(exc.value)
    assert f"{plane + 1e-3:.6g} m above the floor" in msg
    assert f"plane is at {plane:.6g} m" in msg and "off by 0.001 m" in msg
    with pytest.raises(robojac.InvalidArgument, match="task pose 1 .*off by -0.02 m"):
        place(robot, m, _planar_tasks(m, {1: -0.02, 3: 0.5}), yaw_steps=8)
    # the floor counts: the same poses, the floor raised by 0.1 m, are below the plane
    with pytest.raises(robojac.InvalidArgument, match="task pose 0 .*floor 0.1 m"):
        place(robot, m, _planar_tasks(m), yaw_steps=8, floor=0.1)
    # tilted out of the plane by 0.01 rad
    tilted = _planar_tasks(m)
    tilted[3, :3, :3] = tilted[3, :3, :3] @ pin.rpy.rpyToMatrix(0.01, 0, 0)
    with pytest.raises(robojac.InvalidArgument, match="task pose 3 is tilted 0.573 deg"):
        place(robot, m, tilted, yaw_steps=8)
    # the CLI: exit 1, the pose named; every pose 0.3 m up: the hint names the floor that fits
    write_reach(m, tmp_path / "map")
    up = _planar_tasks(m) + 0.0
    up[:, 2, 3] += 0.3
    (tmp_path / "task.json").write_text(json.dumps([H.tolist() for H in up]))
    args = ["place", "planar_3r", "--reach", str(tmp_path / "map"), "--task",
            str(tmp_path / "task.json"), "--yaw-steps", "8", "--confirm", "1"]  # fmt: skip
    assert main(args) == 1
    err = capsys.readouterr().err
    assert "task pose 0 " in err and f"--floor {0.3:.6g} puts the plane there" in err
    assert main([*args, "--floor", "0.3", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["floor"] == 0.3
