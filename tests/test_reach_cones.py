"""Capability maps: the cone of reachable approach directions per voxel (robojac.reach_cones)
and Reuleaux's ``/Capability`` dataset in ``reach.h5``.

The fits are checked on reachable rows built from known direction sets (a cap of directions
within a given angle of an axis, one direction, none, all, an arc of planar angles), against
what the set is, not against numbers the fit produced: the axis within the lattice's spacing
of the cap's axis, the half-angle within the spacing of the cap's, and the cone holding
exactly the reachable directions (shape fit error 0). The h5 is read back with h5py against
the names and column layout of Reuleaux's own source."""

from __future__ import annotations

import json
import math

import h5py
import numpy as np
import pytest

import robojac
from robojac.reach import approach_rotations, fibonacci_directions, reachability_map
from robojac.reach_cones import capability_cones, fit_cones, rotation_x_to
from robojac.reach_io import h5_bytes, read_reach, write_reach


def _spacing(n: int) -> float:
    """A Fibonacci lattice of n directions: the side of the patch each holds, sqrt(4 pi / n)
    [rad] (the sphere's area shared evenly)."""
    return math.sqrt(4 * math.pi / n)


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    return math.acos(float(np.clip(np.dot(a, b) / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))


def _cap(U: np.ndarray, axis, half_deg: float) -> np.ndarray:
    a = np.asarray(axis, dtype=float)
    a /= np.linalg.norm(a)
    return np.degrees(np.arccos(np.clip(U @ a, -1, 1))) <= half_deg


@pytest.mark.parametrize(
    ("n", "axis", "half_deg"),
    [
        (400, [1, 0, 0], 30),
        (2000, [1, 0, 0], 30),
        (400, [1, 2, -2], 60),
        (400, [0, 1, 0], 90),
        (400, [0, -1, 1], 150),
    ],
)
def test_a_cap_of_directions_gives_its_axis_and_angle(n, axis, half_deg):
    U = fibonacci_directions(n)
    reached = _cap(U, axis, half_deg)
    got_axis, got_angle, err = fit_cones(U, reached[None])
    h = _spacing(n)
    assert _angle(got_axis[0], np.asarray(axis, float)) <= h / 2
    assert abs(got_angle[0] - math.radians(half_deg)) <= h
    assert abs(np.linalg.norm(got_axis[0]) - 1) < 1e-12
    # the cone holds exactly the reachable directions: Zacharias' SFE = (r + v) / R = 0
    inside = np.arccos(np.clip(U @ got_axis[0], -1, 1)) <= got_angle[0]
    assert np.array_equal(inside, reached)
    assert err[0] == 0.0


def test_one_direction_none_and_all():
    n = 50
    U = fibonacci_directions(n)
    rows = np.zeros((3, n), dtype=bool)
    rows[0, 17] = True  # one direction
    rows[2] = True  # every direction
    axis, angle, err = fit_cones(U, rows)
    # one direction: the cone about it, halfway to its nearest neighbour
    assert np.allclose(axis[0], U[17], atol=1e-12)
    others = np.delete(U, 17, axis=0)
    nearest = float(np.min(np.arccos(np.clip(others @ U[17], -1, 1))))
    assert angle[0] == pytest.approx(nearest / 2, abs=1e-12)
    assert err[0] == 0.0
    # none: no cone
    assert np.isnan(axis[1]).all() and np.isnan(angle[1]) and np.isnan(err[1])
    # all: the full sphere, any axis
    assert np.isnan(axis[2]).all() and angle[2] == math.pi and err[2] == 0.0


def test_every_direction_but_one_is_a_cone_pointing_away_from_it():
    """The sphere is kept for voxels reached from everywhere: one missing direction gives the
    cone that leaves out just that one, about its opposite."""
    n = 400
    U = fibonacci_directions(n)
    reached = np.ones(n, dtype=bool)
    reached[123] = False
    axis, angle, err = fit_cones(U, reached[None])
    assert angle[0] < math.pi and err[0] == 0.0
    assert _angle(axis[0], -U[123]) <= _spacing(n)
    inside = np.arccos(np.clip(U @ axis[0], -1, 1)) <= angle[0]
    assert np.array_equal(inside, reached)


def test_the_fit_error_counts_what_the_cone_gets_wrong():
    """A cap with one direction well inside it missing and the direction opposite the cap
    reached: the best cone is the cap, wrong twice (the far direction outside it, r = 1, the
    hole inside it, v = 1): a cone that left the hole out would leave out the reached
    directions round it too, one that took the far direction in would take in the hundreds
    of unreached ones between. SFE = (r + v) / R = 2 / R."""
    n = 400
    U = fibonacci_directions(n)
    reached = _cap(U, [0, 0, 1], 40)
    inner = np.flatnonzero(reached)
    hole = inner[np.argsort(-U[inner, 2])[len(inner) // 3]]  # well inside the cap
    far = int(np.argmin(U[:, 2]))  # the lattice's bottom
    reached[hole], reached[far] = False, True
    _axis, angle, err = fit_cones(U, reached[None])
    assert err[0] == pytest.approx(2 / reached.sum())
    assert abs(angle[0] - math.radians(40)) <= _spacing(n)


def test_rolls_count_a_direction_reached_by_any_of_them():
    n, rolls = 200, 3
    U = fibonacci_directions(n)
    R = approach_rotations(U, rolls)
    cap = _cap(U, [0, 1, 1], 45)
    reachable = np.zeros((1, n * rolls), dtype=bool)
    reachable[0, np.flatnonzero(cap) * rolls + 2] = True  # the last roll of each
    cones = capability_cones("pose", R, reachable, n, rolls)
    assert cones.kind == "cone" and np.array_equal(cones.reached[0], cap)
    assert np.allclose(cones.directions, U)
    assert _angle(cones.axis[0], np.array([0.0, 1, 1])) <= _spacing(n) / 2
    assert abs(cones.angle[0] - math.radians(45)) <= _spacing(n)


def test_planar_arcs_of_angles():
    k = 72  # 5 degree steps
    phi = 2 * math.pi * np.arange(k) / k
    R0 = np.eye(3)
    Rz = np.zeros((k, 3, 3))
    Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1], Rz[:, 2, 2] = (
        np.cos(phi), -np.sin(phi), np.sin(phi), np.cos(phi), 1.0,
    )  # fmt: skip
    # 90 +- 45 degrees, and an arc across +-180: 180 +- 30 degrees
    d = np.degrees(phi)
    rows = np.stack([np.abs(d - 90) <= 45, np.abs(((d - 180) + 180) % 360 - 180) <= 30])
    cones = capability_cones("planar", Rz @ R0, rows, k, 1)
    assert cones.kind == "arc"
    step = math.radians(360 / k)
    for axis, angle, want_axis, want in zip(cones.axis, cones.angle, [(0, 1), (-1, 0)], [45, 30]):
        assert axis[2] == 0.0
        assert _angle(axis[:2], np.array(want_axis, float)) <= step / 2
        assert abs(angle - math.radians(want)) <= step
    assert np.all(cones.error == 0.0)


def test_rotation_x_to_takes_x_onto_the_axis():
    rng = np.random.default_rng(4)
    a = rng.normal(size=(20, 3))
    a = np.vstack([a, [[1, 0, 0], [-1, 0, 0], [0, 0, -1]]])
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    R = rotation_x_to(a)
    assert np.allclose(R[:, :, 0], a, atol=1e-12)
    assert np.allclose(R @ np.transpose(R, (0, 2, 1)), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(R), 1.0)


def _quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """(x, y, z, w) -> R, written out (not the writer's Pinocchio)."""
    x, y, z, w = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


@pytest.fixture(scope="module")
def ur5_map():
    return reachability_map(robojac.load("ur5"), resolution=0.25, orientations=20, frame="tool0")


def test_reach_h5_holds_reuleaux_capability_dataset(ur5_map, tmp_path):
    """Names, shapes, types and columns as Reuleaux's map_creator writes and reads them
    (ros-industrial-attic/reuleaux: map_creator/src/hdf5_dataset.cpp saveCapMapsToDataset /
    h5ToVectorCap: group "/Capability", dataset "capability_dataset", (S, 10) native double,
    float attribute "Resolution" on the dataset; map_creator/src/create_capability_map.cpp and
    load_capability_map.cpp: columns identifier (1 cone, 2 sphere), ri, angleSFE, position
    x, y, z, orientation x, y, z, w). Read at hdf5_dataset.cpp 8598a6d, create_capability_map.cpp
    b360595, load_capability_map.cpp 541a283; sphere_discretization.cpp 348043b's
    createConeCloud opens the cone along -x of the quaternion, make_sphere_poses puts each
    pose's x axis towards the sphere's centre: x is the approach direction)."""
    m = ur5_map
    write_reach(m, tmp_path / "map")
    cones = m.capability_cones()
    with h5py.File(tmp_path / "map" / "reach.h5", "r") as f:
        assert set(f) == {"Spheres", "Poses", "Capability"}
        ds = f["/Capability/capability_dataset"]
        assert ds.dtype == np.float64 and ds.ndim == 2 and ds.shape[1] == 10
        res = ds.attrs["Resolution"]
        assert res.dtype == np.float32 and res.shape == (1,) and res[0] == np.float32(0.25)
        cap = ds[()]
        spheres = f["/Spheres/sphere_dataset"][()]
    keep = np.flatnonzero(m.index > 0)
    assert len(cap) == len(keep) == len(spheres) > 0
    # the same voxels and D as /Spheres, and as the map
    assert np.allclose(cap[:, 3:6], spheres[:, :3]) and np.allclose(cap[:, 1], spheres[:, 3])
    assert np.allclose(cap[:, 1], 100.0 * m.reachable[keep].sum(1) / m.reachable.shape[1])
    ident = cap[:, 0]
    assert set(np.unique(ident)) <= {1.0, 2.0}
    every = cones.reached[keep].all(axis=1)
    assert np.array_equal(ident == 2.0, every)
    # spheres as Reuleaux writes them: angle 0, quaternion (0, 0, 0, 1)
    assert np.all(cap[every, 2] == 0.0) and np.allclose(cap[every, 6:], [0, 0, 0, 1])
    # cones: the quaternion's x axis is the cone axis, the angle in degrees
    for row, v in zip(cap[~every], keep[~every]):
        R = _quat_to_matrix(row[6:])
        assert np.allclose(R[:, 0], cones.axis[v], atol=1e-6)
        assert row[2] == pytest.approx(math.degrees(cones.angle[v]))
        assert 0 < row[2] < 180
        # the cone holds every reachable direction but a share SFE of them
        inside = np.arccos(np.clip(cones.directions @ R[:, 0], -1, 1)) <= math.radians(row[2])
        r_v = np.sum(cones.reached[v] & ~inside) + np.sum(~cones.reached[v] & inside)
        assert r_v / cones.reached[v].sum() == pytest.approx(cones.error[v], abs=1e-6)


def test_cones_in_npz_summary_and_cli(ur5_map, tmp_path, capsys):
    from robojac.cli.reach import format_reach

    m = ur5_map
    write_reach(m, tmp_path / "map")
    with np.load(tmp_path / "map" / "reach.npz") as z:
        assert z["cone_axis"].shape == (m.voxels, 3)
        assert z["cone_angle"].shape == z["cone_error"].shape == (m.voxels,)
        assert np.array_equal(z["cone_angle"], m.capability_cones().angle, equal_nan=True)
    back = read_reach(tmp_path / "map")
    c0, c1 = m.capability_cones(), back.capability_cones()
    for a, b in ((c0.axis, c1.axis), (c0.angle, c1.angle), (c0.error, c1.error)):
        assert np.array_equal(a, b, equal_nan=True)
    s = m.to_dict()
    some = np.isfinite(c0.angle)
    part = some & (c0.angle < math.pi)
    assert s["capability_kind"] == "cone"
    assert s["capability_voxels_all_directions"] == int((c0.reached.all(1)).sum())
    assert s["capability_cone_angle_mean_deg"] == pytest.approx(np.degrees(c0.angle[part]).mean())
    assert np.isnan(c0.angle[m.index == 0]).all()
    assert f"{part.sum()} cones, mean half-angle" in format_reach(s)


def test_planar_and_position_maps_have_no_reuleaux_capability():
    p = reachability_map(robojac.load("planar_3r"), resolution=0.5, orientations=8)
    import io

    with h5py.File(io.BytesIO(h5_bytes(p)), "r") as f:
        assert "Capability" not in f and "Spheres" in f
    assert p.capability_cones().kind == "arc"
    q = reachability_map(robojac.load("planar_3r"), resolution=0.5, orientations=1, axes="x,y,z")
    c = q.capability_cones()
    assert c.kind == "none" and np.isnan(c.angle).all()
    assert q.to_dict()["capability_cone_angle_mean_deg"] is None


def test_cli_reach_prints_the_cones(tmp_path, capsys):
    from robojac.cli import main

    out = tmp_path / "map"
    args = ["reach", "ur5", "--frame", "tool0", "--resolution", "0.3", "--orientations", "8",
            "--workers", "1", "-o", str(out)]  # fmt: skip
    assert main([*args, "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    with np.load(out / "reach.npz") as z:
        angle, err, reach = z["cone_angle"], z["cone_error"], z["reachable"]
    part = np.isfinite(angle) & (angle < math.pi)
    assert s["capability_kind"] == "cone"
    assert s["capability_voxels_all_directions"] == int(reach.all(axis=1).sum())
    assert s["capability_cone_angle_mean_deg"] == pytest.approx(np.degrees(angle[part]).mean())
    assert s["capability_cone_error_mean"] == pytest.approx(np.nanmean(err))
    assert main(args) == 0  # resumed: the table
    text = capsys.readouterr().out
    row = next(line for line in text.splitlines() if line.startswith("capability"))
    assert s["capability_voxels_cones"] == int(part.sum()) > 0
    mean = s["capability_cone_angle_mean_deg"]
    assert f"{part.sum()} cones, mean half-angle {mean:.1f} deg" in row
    assert f"; {s['capability_voxels_all_directions']} voxels reached from every direction" in row


def test_a_map_written_before_the_cones_gets_them_fitted_on_reading(ur5_map, tmp_path):
    m = ur5_map
    write_reach(m, tmp_path / "map")
    npz = tmp_path / "map" / "reach.npz"
    with np.load(npz) as z:
        old = {k: z[k] for k in z.files if not k.startswith("cone_")}
    np.savez_compressed(npz, **old)
    back = read_reach(tmp_path / "map").capability_cones()
    want = fit_cones(m.capability_cones().directions, m.capability_cones().reached)
    for a, b in zip((back.axis, back.angle, back.error), want):
        assert np.array_equal(a, b, equal_nan=True)


def test_cones_fitted_by_the_workers_equal_a_fit_of_the_whole_map():
    """reachability_map fits each chunk's cones where the chunk is solved; assembled, they are
    the fit of the whole map's reachable rows (chunks of 40 voxels: several per map)."""
    robot = robojac.load("ur5")
    m = reachability_map(robot, resolution=0.25, orientations=20, frame="tool0", chunk_poses=800)
    assert m.chunks > 1 and "_cones_fitted" in m.__dict__
    got = m.capability_cones()
    whole = capability_cones(m.kind, m.rotations, m.reachable, m.orientations, m.rolls)
    # the same cuts and fit errors; angles and axes to the last bits (numpy's vectorised sums
    # round differently over 40 voxels than over the whole map: 4e-16 seen)
    np.testing.assert_array_equal(got.error, whole.error)
    np.testing.assert_allclose(got.angle, whole.angle, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(got.axis, whole.axis, rtol=1e-12, atol=1e-14)
    assert np.array_equal(np.isnan(got.angle), np.isnan(whole.angle))
    assert np.isfinite(got.angle).any()
