"""Reachability maps: the planar_3r closed form, no false positives (an independent forward
kinematics), the reach bound against a forward-kinematics sweep, determinism across chunkings
and workers, the files (npz, json, Reuleaux's HDF5 layout, PNG) and the command line."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

import robojac
from robojac.cli import main
from robojac.reach import (
    ReachError,
    approach_rotations,
    fibonacci_directions,
    reachability_map,
    reachable,
    workspace_bound,
)
from robojac.reach_io import read_reach, write_reach

L1, L2, L3 = 2.0, 1.0, 1.0  # planar_3r (robots/planar_3r.urdf)


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=True))


@pytest.fixture(scope="module")
def planar_map():
    return reachability_map(robojac.load("planar_3r"), resolution=0.25, orientations=16)


@pytest.fixture(scope="module")
def ur5_map():
    return reachability_map(robojac.load("ur5"), resolution=0.2, orientations=8, frame="tool0")


def test_planar_3r_agrees_with_the_annulus_closed_form(planar_map):
    m = planar_map
    assert m.kind == "planar" and m.axes == ("x", "y", "rz")
    assert m.centers.shape[1] == 3 and np.all(m.centers[:, 2] == 0)
    phi = np.arctan2(m.rotations[:, 1, 0], m.rotations[:, 0, 0])  # R = Rz(phi) (R0 = I)
    assert np.allclose(np.sort(np.mod(phi, 2 * np.pi)), 2 * np.pi * np.arange(16) / 16)
    # reachable exactly when the wrist point lies in the annulus l1 - l2 <= r <= l1 + l2
    wx = m.centers[:, None, 0] - L3 * np.cos(phi)[None]
    wy = m.centers[:, None, 1] - L3 * np.sin(phi)[None]
    r = np.hypot(wx, wy)
    truth = (r >= L1 - L2) & (r <= L1 + L2)
    near = (np.abs(r - (L1 - L2)) < 1e-3) | (np.abs(r - (L1 + L2)) < 1e-3)
    assert near.sum() < 0.01 * r.size
    wrong = (truth != m.reachable) & ~near
    assert not wrong.any(), f"{wrong.sum()} poses disagree with the closed form"
    assert np.allclose(m.index, 100 * m.reachable.sum(1) / 16)


def _check_no_false_positives(robot, m, frame):
    fid = robot.frame_id(frame)
    data = robot.model.createData()
    v, k = np.nonzero(m.reachable)
    assert len(v) > 0
    rows = [{"x": 0, "y": 1, "z": 2}[a] for a in m.axes if a in "xyz"]
    for vi, ki in zip(v, k):
        q = m.q[vi, ki]
        assert np.all(q >= robot.lower - 1e-12) and np.all(q <= robot.upper + 1e-12)
        pin.framesForwardKinematics(robot.model, data, robot.to_pinocchio(q))
        H = data.oMf[fid]
        assert np.linalg.norm((H.translation - m.centers[vi])[rows]) <= 1e-6
        if m.kind == "pose":
            assert np.linalg.norm(pin.log3(H.rotation @ m.rotations[ki].T)) <= 1e-6
        elif m.kind == "planar":
            d = np.arctan2(H.rotation[1, 0], H.rotation[0, 0]) - np.arctan2(
                m.rotations[ki][1, 0], m.rotations[ki][0, 0]
            )
            assert abs((d + np.pi) % (2 * np.pi) - np.pi) <= 1e-6
    assert np.all(np.isnan(m.q[~m.reachable]))


def test_no_false_positives_planar(planar_map):
    _check_no_false_positives(robojac.load("planar_3r"), planar_map, None)


def test_no_false_positives_ur5(ur5_map):
    m = ur5_map
    assert m.kind == "pose" and m.rotations.shape == (8, 3, 3)
    assert 0.05 < m.fraction_reachable < 0.9
    _check_no_false_positives(robojac.load("ur5"), m, "tool0")
    assert np.all(m.manipulability[m.index > 0] > 0)
    assert np.all(m.manipulability_mean <= m.manipulability + 1e-15)


@pytest.mark.parametrize(
    "name",
    ["ur5", "panda", "puma560", "planar_3r", "rp_planar", "wrist_3r", "continuous_2r", "mimic"],
)
def test_reach_bound_holds_every_sampled_position(name, data_dir):
    source = {
        "continuous_2r": data_dir / "continuous_2r.urdf",
        "mimic": data_dir / "mimic_gripper.urdf",
    }.get(name, name)
    robot = robojac.load(source)
    ws = workspace_bound(robot)
    Q = robot.random_configurations(2000, np.random.default_rng(3))
    P = np.array([robot.frame_position(q) for q in Q])
    d = np.linalg.norm(P - ws.base, axis=1)
    assert d.max() <= ws.radius + 1e-9
    assert d.max() >= 0.5 * ws.radius  # a bound, but not a vacuous one


def test_directions_are_unit_and_spread():
    d = fibonacci_directions(50)
    assert np.allclose(np.linalg.norm(d, axis=1), 1)
    assert np.linalg.norm(d.mean(0)) < 0.02  # evenly spread: the mean is near the centre
    gaps = np.sort(d @ d.T, axis=1)[:, -2]  # nearest neighbour's cosine
    assert np.arccos(gaps.max()) > 0.2  # no two directions nearly coincide
    R = approach_rotations(d, rolls=3)
    assert R.shape == (150, 3, 3)
    assert np.allclose(R @ np.transpose(R, (0, 2, 1)), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(R), 1)
    assert np.allclose(R[::3, :, 2], d)  # z axis along each direction


def test_reachable_fk_poses_and_far_poses():
    robot = robojac.load("ur5")
    Q = robot.random_configurations(300, np.random.default_rng(5))
    T = np.array([robot.transform_frame_to_world(q, "tool0").homogeneous for q in Q])
    r = reachable(robot, T, "tool0")
    assert r.reachable.mean() >= 0.99
    far = T.copy()
    far[:, :3, 3] *= 5.0  # beyond the reach bound: nothing may be reached
    ws = workspace_bound(robot, "tool0")
    outside = np.linalg.norm(far[:, :3, 3] - ws.base, axis=1) > ws.radius
    r2 = reachable(robot, far[outside][:40], "tool0", restarts=3)
    assert not r2.reachable.any() and np.all(np.isnan(r2.q))


def test_reachable_starts_from_the_q0_given():
    """From q0 = the joints the targets came from, every pose is reached by its first start;
    a q0 of the wrong shape is refused by name."""
    robot = robojac.load("ur5")
    Q = robot.random_configurations(50, np.random.default_rng(8))
    T = np.array([robot.transform_frame_to_world(q, "tool0").homogeneous for q in Q])
    r = reachable(robot, T, "tool0", q0=Q, restarts=0)
    assert r.reachable.all() and (r.starts == 1).all()
    for k in range(len(Q)):  # the first start converges where it began: on Q[k]'s pose
        np.testing.assert_allclose(
            robot.transform_frame_to_world(r.q[k], "tool0").homogeneous, T[k], atol=1e-9
        )
    with pytest.raises(robojac.RobojacError, match="q0"):
        reachable(robot, T, "tool0", q0=Q[:3])


def test_reachable_answers_depend_on_the_block_only():
    robot = robojac.load("ur5")
    rng = np.random.default_rng(9)
    T = np.tile(np.eye(4), (120, 1, 1))
    T[:, :3, 3] = rng.uniform(-0.9, 0.9, (120, 3))
    T[:, :3, :3] = approach_rotations(fibonacci_directions(120))
    ids = np.repeat([4, 1, 7], 40)
    whole = reachable(robot, T, "tool0", blocks=ids, restarts=6)
    for b in (1, 4, 7):
        sel = ids == b
        part = reachable(robot, T[sel], "tool0", blocks=ids[sel], restarts=6)
        assert _same(part.reachable, whole.reachable[sel])
        assert _same(part.q, whole.q[sel])


def test_map_is_identical_across_chunkings_and_workers():
    robot = robojac.load("planar_3r")
    kw = dict(resolution=0.4, orientations=12)
    a = reachability_map(robot, **kw, chunk_poses=4096)
    b = reachability_map(robot, **kw, chunk_poses=100)
    c = reachability_map(robot, **kw, chunk_poses=300, workers=2)
    assert a.chunks < b.chunks and c.workers == 2
    for other in (b, c):
        assert _same(a.reachable, other.reachable)
        assert _same(a.q, other.q)
        assert _same(a.manipulability, other.manipulability)


def test_panda_and_puma_maps():
    for name, frame in (("panda", None), ("puma560", None)):
        robot = robojac.load(name)
        m = reachability_map(robot, resolution=0.35, orientations=6, frame=frame, restarts=4)
        assert m.kind == "pose" and m.q.shape == (m.voxels, 6, robot.dof)
        assert m.reachable.any()
        _check_no_false_positives(robot, m, frame)


def test_position_only_map():
    robot = robojac.load("ur5")
    m = reachability_map(robot, resolution=0.25, orientations=50, axes="x,y,z")
    assert m.kind == "position" and m.rotations.shape == (1, 3, 3)
    assert set(np.unique(m.index)) <= {0.0, 100.0}
    _check_no_false_positives(robot, m, None)


def test_bad_arguments():
    ur5 = robojac.load("ur5")
    with pytest.raises(robojac.InvalidArgument, match="resolution"):
        reachability_map(ur5, resolution=0)
    with pytest.raises(robojac.InvalidArgument, match="orientations"):
        reachability_map(ur5, orientations=0)
    with pytest.raises(robojac.InvalidArgument, match="axes"):
        reachability_map(ur5, axes="x,y")
    with pytest.raises(robojac.InvalidArgument, match="not planar"):
        reachability_map(ur5, axes="x,y,rz")
    with pytest.raises(robojac.InvalidArgument, match="floating base"):
        reachability_map(robojac.load("ur5", floating_base=True))
    with pytest.raises(robojac.FrameNotFound):
        reachability_map(ur5, frame="nope")


def test_files_npz_json_h5_png(planar_map, tmp_path):
    import h5py

    m = planar_map
    files = write_reach(m, tmp_path)
    with np.load(files["npz"]) as z:
        V, K = m.reachable.shape
        assert z["centers"].shape == (V, 3) and z["rotations"].shape == (K, 3, 3)
        assert z["reachable"].dtype == bool and z["q"].shape == (V, K, 3)
        assert z["index"].shape == (V,) and z["manipulability"].shape == (V,)
    summary = json.loads(files["json"].read_text())
    for key in ("robot", "frame", "resolution", "orientations", "voxels", "poses",
                "fraction_reachable", "seconds", "poses_per_second", "restarts",
                "max_iterations", "position_tolerance", "orientation_tolerance"):  # fmt: skip
        assert key in summary
    assert summary["poses"] == m.reachable.size
    with h5py.File(files["h5"], "r") as f:
        spheres = f["/Spheres/sphere_dataset"][()]
        poses = f["/Poses/poses_dataset"][()]
        res = f["/Spheres/sphere_dataset"].attrs["Resolution"]
    assert spheres.dtype == np.float64 and spheres.shape == ((m.index > 0).sum(), 4)
    assert np.allclose(res, 0.25) and res.dtype == np.float32
    assert np.allclose(spheres[:, 3], m.index[m.index > 0])
    assert poses.dtype == np.float32 and poses.shape == (m.reachable.sum(), 10)
    v, k = np.nonzero(m.reachable)
    assert np.allclose(poses[:, :3], m.centers[v], atol=1e-6)
    for row, kk in zip(poses[:50], k[:50]):  # x, y, z, w quaternions of the rotations
        R = pin.Quaternion(float(row[9]), *map(float, row[6:9])).toRotationMatrix()
        assert np.allclose(R, m.rotations[kk], atol=1e-6)
    for kind in ("slices", "histogram"):
        assert files[kind].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    back = read_reach(tmp_path)
    assert _same(back.reachable, m.reachable) and _same(back.q, m.q)


def test_cli_reach_json_and_refusal(tmp_path, capsys):
    out = tmp_path / "map"
    args = ["reach", "planar_3r", "--resolution", "0.5", "--orientations", "8"]
    assert main([*args, "--workers", "1", "-o", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["voxels"] > 0 and summary["orientations_per_voxel"] == 8
    assert (out / "reach.h5").is_file() and (out / "chunks").is_dir()
    # the same arguments (output flags aside): every chunk reused
    assert main([*args, "--workers", "1", "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert f"resumed: {summary['chunks']} of {summary['chunks']} chunks already done" in err
    # different map-defining arguments: refused, the map left as it was
    before = (out / "reach.npz").read_bytes()
    assert main([*args[:-1], "9", "--workers", "1", "-o", str(out)]) == 1
    assert "different arguments (orientations)" in capsys.readouterr().err
    assert (out / "reach.npz").read_bytes() == before
    assert main([*args[:-1], "9", "--workers", "1", "-o", str(out), "--overwrite"]) == 0
    assert json.loads((out / "reach.json").read_text())["orientations"] == 9


def test_checkpoint_refuses_foreign_reach_files(tmp_path):
    (tmp_path / "reach.npz").write_bytes(b"mine")
    with pytest.raises(ReachError, match="did not record"):
        reachability_map(
            robojac.load("planar_3r"), resolution=1.0, orientations=4, checkpoint=tmp_path
        )
    assert (tmp_path / "reach.npz").read_bytes() == b"mine"


def test_report_adds_the_map(planar_map, tmp_path, capsys):
    write_reach(planar_map, tmp_path / "map")
    out = tmp_path / "report"
    code = main(["report", "planar_3r", "-o", str(out), "--samples", "200",
                 "--reach", str(tmp_path / "map")])  # fmt: skip
    assert code == 0
    content = json.loads((out / "report.json").read_text())
    assert content["reach"]["poses_reachable"] == int(planar_map.reachable.sum())
    assert {"reach_slices", "reach_index"} <= set(content["plots"])
    page = (out / "index.html").read_text()
    assert 'id="reach"' in page and "slices through the base coloured by D" in page
    capsys.readouterr()
    assert main(["report", "ur5", "-o", str(out), "--reach", str(tmp_path / "map")]) == 1
    assert "a map of robot 'planar_3r', not 'ur5'" in capsys.readouterr().err
    assert main(["report", "ur5", "-o", str(out), "--reach", str(tmp_path)]) == 1


def test_cli_reach_warns_when_the_task_has_more_axes_than_the_robot_moves(tmp_path, capsys):
    """A 3-dof gripper under the default full-pose task: the warning names --axes x,y,z; the
    table prints poses per second as a whole number."""
    from conftest import DATA

    urdf = str(DATA / "mimic_gripper.urdf")
    args = ["reach", urdf, "--resolution", "0.2", "--orientations", "4", "--workers", "1"]
    assert main([*args, "-o", str(tmp_path / "full")]) == 0
    captured = capsys.readouterr()
    assert "--axes x,y,z maps positions only" in captured.err
    line = next(x for x in captured.out.splitlines() if "poses per second" in x)
    assert line.split()[-1].replace(",", "").isdigit(), line
    assert main([*args, "--axes", "x,y,z", "-o", str(tmp_path / "pos")]) == 0
    assert "maps positions only" not in capsys.readouterr().err


def test_a_slice_midway_between_two_layers_is_the_lower_one():
    """robojac._ties's rule: (k + 1/2) h is as near k h as (k + 1) h; in floats some of these
    come out nearer the upper layer (1.5 * 0.05 = 0.07500000000000001), yet the slice drawn
    is the lower layer for every k."""
    from robojac.reach_io import _layer

    h = 0.05
    for k in range(-8, 8):
        centers = np.zeros((2, 3))
        centers[:, 2] = (k * h, (k + 1) * h)
        assert _layer(centers, 2, (k + 0.5) * h, h).tolist() == [True, False], k
