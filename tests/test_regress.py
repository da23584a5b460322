"""Kinematic regression tests (robojac.regress): each kind of URDF edit is detected and
described, with the measured effect checked against closed forms; unchanged models pass;
snapshot files are validated and never damaged; and the project's own snapshots guard the
bundled robots and the example-robot-data arms."""

from __future__ import annotations

import importlib
import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from conftest import BOOK_ROBOTS, CLOSED_ROBOTS, ERD_ARMS, MIMIC, ROBOTS, ROOT

import robojac
from robojac.exceptions import InvalidArgument, SnapshotError
from robojac.regress import (
    Tolerances,
    diff_robots,
    read_snapshot,
    regress,
    snapshot,
    write_snapshot,
)

SNAPSHOTS = ROOT / "tests" / "snapshots"
PLANAR = (ROBOTS / "planar_3r.urdf").read_text()
L1, L2, L3 = 2.0, 1.0, 1.0  # planar_3r link lengths [m] (robots/README.md)


# --------------------------------------------------------------------------------------------
# helpers


def edit_joint(text: str, joint: str, old: str, new: str) -> str:
    """Replace ``old`` by ``new`` inside the ``<joint name="joint">`` element only, exactly
    once, so a test cannot silently compare an unedited file."""
    m = re.search(rf'<joint name="{joint}".*?</joint>', text, flags=re.DOTALL)
    assert m, f"no joint {joint}"
    block = m.group(0)
    assert block.count(old) == 1, f"{old!r} is not in joint {joint} exactly once"
    return text[: m.start()] + block.replace(old, new) + text[m.end() :]


def write(tmp_path: Path, text: str, name: str = "planar_3r.urdf") -> Path:
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def planar_snapshot(tmp_path_factory) -> Path:
    """A snapshot of the bundled planar_3r (zero + 8 seeded configurations)."""
    path = tmp_path_factory.mktemp("snap") / "planar.json"
    write_snapshot(path, snapshot("planar_3r", samples=8, seed=0))
    return path


def stored_configurations(path: Path, robot: str) -> np.ndarray:
    return np.array(json.loads(path.read_text())["robots"][robot]["configurations"])


def check_variant(planar_snapshot: Path, tmp_path: Path, text: str):
    result = regress(planar_snapshot, {"planar_3r": write(tmp_path, text)})
    (robot,) = result.results
    return result, robot


def frame(robot, name: str):
    return next(f for f in robot.frames if f.frame == name)


def planar_tool(q1: float, q2: float, q3: float) -> np.ndarray:
    """The book's planar 3R forward kinematics (section 6.1)."""
    return np.array(
        [
            L1 * math.cos(q1) + L2 * math.cos(q1 + q2) + L3 * math.cos(q1 + q2 + q3),
            L1 * math.sin(q1) + L2 * math.sin(q1 + q2) + L3 * math.sin(q1 + q2 + q3),
        ]
    )


def wrapped(angle: np.ndarray) -> np.ndarray:
    """|angle| folded into [0, pi]: the rotation angle of a turn by ``angle``."""
    a = np.mod(np.abs(angle), 2 * math.pi)
    return np.minimum(a, 2 * math.pi - a)


# --------------------------------------------------------------------------------------------
# each kind of edit is detected and described


def test_unchanged_model_passes(planar_snapshot, tmp_path):
    """Editing only what has no kinematic effect (a colour, a comment) passes."""
    text = PLANAR.replace('rgba="0.9 0.5 0.1 1"', 'rgba="1 0 0 1"').replace(
        "<robot ", "<!-- edited -->\n<robot "
    )
    assert text != PLANAR
    result, robot = check_variant(planar_snapshot, tmp_path, text)
    assert result.ok and robot.ok, result.describe()
    assert robot.joint_changes == () and robot.jacobian_change == 0.0
    assert all(f.displacement == 0.0 and f.rotation == 0.0 for f in robot.frames)
    assert "robot planar_3r: ok" in result.describe()
    assert regress(planar_snapshot).ok  # and the recorded (bundled) source itself


def test_origin_moved_1mm(planar_snapshot, tmp_path):
    """j2's origin 1 mm further along link1: every frame past j2 is translated by the same
    1 mm vector (R_link1 @ (0.001, 0, 0)) in every configuration; frames before j2 stay put;
    only j1's Jacobian column changes, by z x that vector, i.e. by 1e-3 at q1 = 0."""
    text = edit_joint(PLANAR, "j2", 'xyz="2 0 0"', 'xyz="2.001 0 0"')
    result, robot = check_variant(planar_snapshot, tmp_path, text)
    assert not result.ok
    (change,) = robot.joint_changes
    assert change.joint == "j2" and change.kind == "origin"
    assert change.translation == pytest.approx(1e-3, abs=1e-12) and change.rotation == 0
    assert "origin moved 1 mm (xyz 2 0 0 -> 2.001 0 0)" in change.message
    for name in ("link2", "link3", "tool"):
        assert frame(robot, name).displacement == pytest.approx(1e-3, abs=1e-9)
        assert frame(robot, name).rotation == pytest.approx(0, abs=1e-9)
    for name in ("base_link", "link1"):
        assert frame(robot, name).displacement == 0.0
    assert {f.frame for f in robot.moved_frames} == {"link2", "link3", "tool"}
    assert robot.jacobian_change == pytest.approx(1e-3, abs=1e-9)
    text_out = result.describe()
    assert "j2: origin moved 1 mm" in text_out and "FAILED" in text_out
    assert re.search(r"link2\s+1\.0000\s+0\.0000", text_out)


def test_frame_drift_alone_fails(planar_snapshot, tmp_path):
    """A recorded pose that no longer matches, with the joint table and the tool Jacobian
    intact (what a Pinocchio change would look like), fails on the frame alone and names the
    sample."""
    data = json.loads(planar_snapshot.read_text())
    data["robots"]["planar_3r"]["frames"]["link1"][3][0] += 1e-5
    path = tmp_path / "drift.json"
    path.write_text(json.dumps(data))
    (robot,) = regress(path).results
    assert not robot.ok and robot.joint_changes == () and robot.jacobian_change == 0
    (drift,) = robot.moved_frames
    assert (drift.frame, drift.sample) == ("link1", 3)
    assert drift.displacement == pytest.approx(1e-5, rel=1e-6)


def test_origin_rotated(planar_snapshot, tmp_path):
    """j3's origin turned 0.01 rad about z: link3 turns 0.01 rad and the tool, 1 m out,
    moves by the chord 2 l3 sin(0.005) in every configuration."""
    text = edit_joint(PLANAR, "j3", 'rpy="0 0 0"', 'rpy="0 0 0.01"')
    _, robot = check_variant(planar_snapshot, tmp_path, text)
    (change,) = robot.joint_changes
    assert change.kind == "origin" and change.translation == 0
    assert change.rotation == pytest.approx(0.01, abs=1e-12)
    assert f"rotated {math.degrees(0.01):.4g} deg" in change.message
    assert frame(robot, "link3").rotation == pytest.approx(0.01, abs=1e-9)
    assert frame(robot, "link3").displacement == pytest.approx(0, abs=1e-9)
    chord = 2 * L3 * math.sin(0.005)
    assert frame(robot, "tool").displacement == pytest.approx(chord, abs=1e-9)


def test_flipped_axis(planar_snapshot, tmp_path):
    """j2 about -z: link2 stays at j2 but turns by 2|q2| (folded into [0, pi]); the tool
    follows the book's formula with q2 -> -q2 (j3 still turns about +z of link2)."""
    text = edit_joint(PLANAR, "j2", '<axis xyz="0 0 1"/>', '<axis xyz="0 0 -1"/>')
    _, robot = check_variant(planar_snapshot, tmp_path, text)
    (change,) = robot.joint_changes
    assert change.kind == "axis_flipped" and change.joint == "j2"
    assert change.old == [0, 0, 1] and change.new == [0, 0, -1]
    assert "axis flipped (0 0 1 -> 0 0 -1)" in change.message
    q = stored_configurations(planar_snapshot, "planar_3r")
    assert frame(robot, "link2").displacement == pytest.approx(0, abs=1e-9)
    assert frame(robot, "link2").rotation == pytest.approx(wrapped(2 * q[:, 1]).max(), abs=1e-9)
    moved = [np.linalg.norm(planar_tool(a, -b, c) - planar_tool(a, b, c)) for a, b, c in q]
    assert frame(robot, "tool").displacement == pytest.approx(max(moved), abs=1e-9)
    assert frame(robot, "link1").displacement == 0 and frame(robot, "link1").rotation == 0


def test_axis_turned(planar_snapshot, tmp_path):
    text = edit_joint(PLANAR, "j2", '<axis xyz="0 0 1"/>', '<axis xyz="0 0.1 1"/>')
    _, robot = check_variant(planar_snapshot, tmp_path, text)
    (change,) = robot.joint_changes
    assert change.kind == "axis"
    assert change.rotation == pytest.approx(math.atan(0.1), abs=1e-12)
    assert f"axis turned {math.degrees(math.atan(0.1)):.4g} deg" in change.message


def test_changed_limit(planar_snapshot, tmp_path):
    """A limit moves no frame at the recorded configurations, yet is a change."""
    text = edit_joint(PLANAR, "j3", 'upper="3.14159265358979"', 'upper="2.5"')
    result, robot = check_variant(planar_snapshot, tmp_path, text)
    assert not result.ok
    (change,) = robot.joint_changes
    assert change.kind == "limit" and change.joint == "j3"
    assert change.old == {"upper": 3.14159265358979} and change.new == {"upper": 2.5}
    assert "upper limit 3.14159 -> 2.5 rad" in change.message
    assert robot.moved_frames == () and robot.jacobian_change == 0
    assert "j3: upper limit" in result.describe()


def test_renamed_joint(planar_snapshot, tmp_path):
    """Same parent, child, type and origin under a new name: a rename, and the recorded
    configurations follow the joint, so nothing moves."""
    text = PLANAR.replace('name="j2"', 'name="elbow"')
    result, robot = check_variant(planar_snapshot, tmp_path, text)
    assert not result.ok
    (change,) = robot.joint_changes
    assert change.kind == "renamed" and (change.old, change.new) == ("j2", "elbow")
    assert "renamed to 'elbow'" in change.message
    assert robot.moved_frames == () and robot.jacobian_change == 0
    assert any("j2 -> elbow" in n for n in robot.notes)


def test_joint_made_fixed_drops_its_samples(planar_snapshot, tmp_path):
    text = edit_joint(PLANAR, "j3", 'type="revolute"', 'type="fixed"')
    _, robot = check_variant(planar_snapshot, tmp_path, text)
    assert [(c.joint, c.kind) for c in robot.joint_changes] == [("j3", "type")]
    assert "type revolute -> fixed" in robot.joint_changes[0].message
    assert any("3 -> 2" in n and "samples dropped): j3" in n for n in robot.notes)
    q = stored_configurations(planar_snapshot, "planar_3r")
    moved = [np.linalg.norm(planar_tool(a, b, 0) - planar_tool(a, b, c)) for a, b, c in q]
    assert frame(robot, "tool").displacement == pytest.approx(max(moved), abs=1e-9)
    assert robot.singular_value_change is None  # 3 vs 2 singular values


def test_new_joint_held_at_zero(planar_snapshot, tmp_path):
    """Turning the fixed tool joint into a revolute one adds a degree of freedom; carried
    over by name, the old joints keep their samples and the new one sits at 0, so no frame
    moves; the shared Jacobian columns are unchanged, but the new column is all change: a
    revolute joint about z at the tool's own origin, (0, 0, 0, 0, 0, 1), max entry 1."""
    text = edit_joint(
        PLANAR,
        "tool_joint",
        'type="fixed">',
        'type="revolute">\n    <axis xyz="0 0 1"/>\n'
        '    <limit lower="-1" upper="1" effort="1" velocity="1"/>',
    )
    _, robot = check_variant(planar_snapshot, tmp_path, text)
    kinds = {(c.joint, c.kind) for c in robot.joint_changes}
    assert ("tool_joint", "type") in kinds and ("tool_joint", "limit") in kinds
    assert any("new (held at 0): tool_joint" in n for n in robot.notes)
    assert robot.moved_frames == () and robot.jacobian_change == pytest.approx(1.0)
    assert robot.jacobian_changed and not robot.ok


def test_renamed_link_removes_and_adds_frames(planar_snapshot, tmp_path):
    text = PLANAR.replace('link name="tool"', 'link name="tip"').replace(
        '<child link="tool"/>', '<child link="tip"/>'
    )
    _, robot = check_variant(planar_snapshot, tmp_path, text)
    assert robot.frames_removed == ("tool",) and robot.frames_added == ("tip",)
    assert robot.tool_missing and not robot.ok
    assert [(c.joint, c.kind) for c in robot.joint_changes] == [("tool_joint", "child")]
    assert "tool frame 'tool' is gone" in robot.describe()


def test_mimic_multiplier_change(tmp_path):
    snap = tmp_path / "mimic.json"
    write_snapshot(snap, snapshot(MIMIC, samples=3))
    text = Path(MIMIC).read_text()
    text = edit_joint(text, "j3", 'multiplier="0.5"', 'multiplier="0.6"')
    (robot,) = regress(snap, {"mimic_gripper": write(tmp_path, text, "m.urdf")}).results
    (change,) = robot.joint_changes
    assert change.kind == "mimic" and "0.5*j1+0.1 -> 0.6*j1+0.1" in change.message
    assert robot.moved_frames  # j3 follows j1 differently


@pytest.mark.parametrize(("move", "ok"), [(1e-7, True), (9e-7, True), (2e-6, False), (1e-5, False)])
def test_position_tolerance(planar_snapshot, tmp_path, move, ok):
    """The default position tolerance is 1e-6 m, on joint origins and on frames alike."""
    text = edit_joint(PLANAR, "j2", 'xyz="2 0 0"', f'xyz="{2 + move!r} 0 0"')
    result, robot = check_variant(planar_snapshot, tmp_path, text)
    assert result.ok is ok
    assert frame(robot, "tool").displacement == pytest.approx(move, abs=1e-11)


def test_tolerance_override(planar_snapshot, tmp_path):
    text = edit_joint(PLANAR, "j2", 'xyz="2 0 0"', 'xyz="2.001 0 0"')
    loose = Tolerances(position=2e-3, rotation=1e-6, jacobian=2e-3)
    assert regress(planar_snapshot, {"planar_3r": write(tmp_path, text)}, tolerances=loose).ok


def test_diff_robots_without_a_file(tmp_path):
    same = diff_robots("planar_3r", write(tmp_path, PLANAR), samples=4, seed=3)
    assert same.ok and same.configurations == 5
    moved = diff_robots(
        "planar_3r", edit_joint(PLANAR, "j2", 'xyz="2 0 0"', 'xyz="2.001 0 0"'), samples=4
    )
    assert not moved.ok and frame(moved, "tool").displacement == pytest.approx(1e-3, abs=1e-9)
    assert json.loads(json.dumps(moved.to_dict()))["joint_changes"][0]["kind"] == "origin"


# --------------------------------------------------------------------------------------------
# recording


def test_snapshot_content(planar_snapshot):
    snap = read_snapshot(planar_snapshot)
    (rec,) = snap.robots
    assert rec.dof_names == ("j1", "j2", "j3") and rec.tool_frame == "tool"
    assert rec.frames == ("base_link", "link1", "link2", "link3", "tool")  # links only
    assert [j.name for j in rec.joints] == ["j1", "j2", "j3", "tool_joint"]  # fixed included
    assert rec.configurations.shape == (9, 3) and not rec.configurations[0].any()
    robot = robojac.load("planar_3r")
    assert np.all(rec.configurations >= robot.lower) and np.all(rec.configurations <= robot.upper)
    assert rec.poses.shape == (9, 5, 7) and rec.jacobians.shape == (9, 6, 3)
    assert snap.pinocchio_version == __import__("pinocchio").__version__
    assert snap.robojac_version == robojac.__version__
    data = json.loads(planar_snapshot.read_text())
    assert data["format"] == "robojac-snapshot" and data["format_version"] == 1
    assert data["tolerances"] == {"position": 1e-6, "rotation": 1e-6, "jacobian": 1e-6}


def test_snapshot_is_deterministic_and_seeded():
    a = snapshot("puma560", samples=3, seed=7).to_json()
    assert a == snapshot("puma560", samples=3, seed=7).to_json()
    b = snapshot("puma560", samples=3, seed=8)
    assert a != b.to_json() and not b.robots[0].configurations[0].any()


def test_file_sources_are_relative_to_the_snapshot(tmp_path):
    """A repository can be cloned anywhere: the snapshot stores ``../arm.urdf``."""
    repo = tmp_path / "repo"
    arm = write(repo, PLANAR, "arm.urdf")
    write_snapshot(repo / "tests" / "k.json", snapshot(arm, samples=2))
    data = json.loads((repo / "tests" / "k.json").read_text())
    assert data["robots"]["planar_3r"]["source"] == "../arm.urdf"
    shutil.copytree(repo, tmp_path / "clone")
    assert regress(tmp_path / "clone" / "tests" / "k.json").ok
    (tmp_path / "clone" / "arm.urdf").write_text(
        edit_joint(PLANAR, "j3", 'xyz="1 0 0"', 'xyz="1.01 0 0"')
    )
    assert not regress(tmp_path / "clone" / "tests" / "k.json").ok


def test_floating_base_is_recorded_and_reloaded(tmp_path):
    path = tmp_path / "fb.json"
    write_snapshot(path, snapshot("planar_3r", samples=2, floating_base=True))
    rec = read_snapshot(path).robots[0]
    assert rec.floating_base and rec.dof_names[:2] == ("root_joint.x", "root_joint.y")
    assert regress(path).ok


def test_several_robots_in_one_file(tmp_path):
    path = tmp_path / "two.json"
    write_snapshot(path, snapshot(["planar_3r", "rp_planar"], samples=2))
    text = edit_joint(PLANAR, "j2", 'xyz="2 0 0"', 'xyz="2.001 0 0"')
    result = regress(path, {"planar_3r": write(tmp_path, text)})
    assert result.changed == ["planar_3r"] and result.result("rp_planar").ok
    assert "FAILED: 1 of 2 robots changed (planar_3r)" in result.describe()


def test_recording_errors(tmp_path):
    with pytest.raises(InvalidArgument, match="samples"):
        snapshot("planar_3r", samples=-1)
    with pytest.raises(InvalidArgument, match="two robots are named 'planar_3r'"):
        snapshot(["planar_3r", write(tmp_path, PLANAR)])
    path = tmp_path / "s.json"
    write_snapshot(path, snapshot(PLANAR, samples=1))  # a URDF string cannot be reloaded
    with pytest.raises(SnapshotError, match="--robot planar_3r=FILE"):
        regress(path)
    with pytest.raises(SnapshotError, match="no robot 'ur5' to replace"):
        regress(path, {"ur5": "ur5"})


def test_regress_is_callable_however_the_module_was_imported():
    # the submodule robojac.regress is imported (by robojac itself and again here); the
    # package attribute stays the function, not the module
    module = importlib.import_module("robojac.regress")
    assert robojac.regress is module.regress and robojac.regress is not module
    assert callable(robojac.regress)


# --------------------------------------------------------------------------------------------
# the file is never damaged


def test_write_refuses_to_overwrite_a_different_file(tmp_path):
    path = tmp_path / "deep" / "s.json"
    assert write_snapshot(path, snapshot("planar_3r", samples=2)) == "created"
    before = path.read_bytes()
    mtime = path.stat().st_mtime_ns
    assert write_snapshot(path, snapshot("planar_3r", samples=2)) == "unchanged"
    assert path.stat().st_mtime_ns == mtime
    with pytest.raises(SnapshotError, match="differs.*--update") as err:
        write_snapshot(path, snapshot("planar_3r", samples=3))
    assert str(path) in str(err.value)
    assert path.read_bytes() == before
    assert write_snapshot(path, snapshot("planar_3r", samples=3), update=True) == "updated"
    assert read_snapshot(path).robots[0].configurations.shape == (4, 3)
    assert [p.name for p in path.parent.iterdir()] == ["s.json"]  # no temporary left behind


def _truncate(text: str) -> str:
    return text[: len(text) // 2]


def _version(text: str) -> str:
    return text.replace('"format_version": 1', '"format_version": 99')


def _format(text: str) -> str:
    return text.replace('"robojac-snapshot"', '"syrupy"')


def _drop_row(text: str) -> str:
    data = json.loads(text)
    data["robots"]["planar_3r"]["frames"]["link2"].pop()
    return json.dumps(data)


def _missing_key(text: str) -> str:
    data = json.loads(text)
    del data["robots"]["planar_3r"]["tool"]
    return json.dumps(data)


def _bad_number(text: str) -> str:
    data = json.loads(text)
    data["robots"]["planar_3r"]["configurations"][2][1] = "pi"
    return json.dumps(data)


@pytest.mark.parametrize(
    ("corrupt", "message"),
    [
        (_truncate, r"not valid JSON at line \d+ column \d+.*truncated\?"),
        (lambda t: "", "the file is empty"),
        (lambda t: "[1, 2]", "not a robojac snapshot"),
        (_format, "not a robojac snapshot"),
        (_version, "unsupported snapshot format version 99.*newer robojac"),
        (_drop_row, r"shape \(8, 7\), expected 9x7 \(robots.planar_3r.frames.link2\)"),
        (_missing_key, r"missing key 'tool' \(robots.planar_3r\)"),
        (_bad_number, r"not a rectangular array of numbers \(robots.planar_3r.configurations\)"),
    ],
    ids=["truncated", "empty", "list", "format", "version", "shape", "key", "number"],
)
def test_corrupt_snapshot_is_reported_and_left_untouched(
    planar_snapshot, tmp_path, corrupt, message
):
    path = tmp_path / "broken.json"
    path.write_text(corrupt(planar_snapshot.read_text()))
    before = path.read_bytes()
    with pytest.raises(SnapshotError, match=message) as err:
        regress(path)
    assert str(path) in str(err.value)
    with pytest.raises(SnapshotError, match="not overwritten"):
        write_snapshot(path, snapshot("planar_3r", samples=1))
    assert path.read_bytes() == before


def test_binary_and_missing_files(tmp_path):
    path = tmp_path / "bin.json"
    path.write_bytes(b'{"format": "\xff\xfe"}')
    with pytest.raises(SnapshotError, match="not a text file"):
        read_snapshot(path)
    assert path.read_bytes() == b'{"format": "\xff\xfe"}'
    with pytest.raises(SnapshotError, match="no such snapshot file.*robojac snapshot"):
        regress(tmp_path / "nope.json")


# --------------------------------------------------------------------------------------------
# the project's own snapshots


@pytest.mark.parametrize("name", BOOK_ROBOTS + CLOSED_ROBOTS + ERD_ARMS)
def test_project_snapshot(name):
    """tests/snapshots/<name>.json guards the bundled robot files (robots/) and the
    example-robot-data arms we test against: an unintended edit of a URDF, or an upstream
    package changing an arm, moves a frame or changes the joint table and fails here with the
    semantic diff. The files were recorded by the tool itself (that is what a snapshot is),
    so the closed-form tests below anchor some of their values independently. After an
    intended change: ``robojac snapshot NAME -o tests/snapshots/NAME.json --update``."""
    result = regress(SNAPSHOTS / f"{name}.json")
    assert result.ok, result.describe()
    assert result.results[0].configurations == 9


def test_every_bundled_robot_has_a_snapshot():
    bundled = {p.stem for p in ROBOTS.glob("*.urdf")}
    assert bundled == set(BOOK_ROBOTS + CLOSED_ROBOTS)
    assert {p.stem for p in SNAPSHOTS.glob("*.json")} == set(BOOK_ROBOTS + CLOSED_ROBOTS + ERD_ARMS)


def _stored(name: str) -> dict:
    data = json.loads((SNAPSHOTS / f"{name}.json").read_text())
    (robot,) = data["robots"].values()
    return robot


def test_planar_3r_snapshot_matches_the_book():
    """Every stored tool pose of planar_3r is the book's x = l1 c1 + l2 c12 + l3 c123,
    y = l1 s1 + l2 s12 + l3 s123, Phi = t1 + t2 + t3 (a turn about z), and every stored
    Jacobian column i is (z x (p_tool - p_i); z) with p_i the book's joint positions."""
    rec = _stored("planar_3r")
    q = np.array(rec["configurations"])
    tool = np.array(rec["tool"]["jacobian"])
    for s, (t1, t2, t3) in enumerate(q):
        x, y, z, qx, qy, qz, qw = rec["frames"]["tool"][s]
        assert (x, y, z) == pytest.approx((*planar_tool(t1, t2, t3), 0.0), abs=1e-9)
        phi = t1 + t2 + t3
        assert (qx, qy) == pytest.approx((0, 0), abs=1e-9)
        assert abs(qz) == pytest.approx(abs(math.sin(phi / 2)), abs=1e-9)
        assert qw == pytest.approx(abs(math.cos(phi / 2)), abs=1e-9)
        joints = [
            np.zeros(2),
            L1 * np.array([math.cos(t1), math.sin(t1)]),
            L1 * np.array([math.cos(t1), math.sin(t1)])
            + L2 * np.array([math.cos(t1 + t2), math.sin(t1 + t2)]),
        ]
        p = planar_tool(t1, t2, t3)
        expected = np.array([[-(p - pi)[1], (p - pi)[0], 0, 0, 0, 1] for pi in joints]).T
        np.testing.assert_allclose(tool[s], expected, atol=1e-9)


def test_puma560_snapshot_zero_pose():
    """robots/puma560.urdf: the DH zero pose puts the tool at (a2 + a3, -d3, d1 + d4) =
    (0.4521, -0.15005, 1.1036) with the identity rotation."""
    rec = _stored("puma560")
    assert rec["configurations"][0] == [0.0] * 6
    assert rec["frames"]["tool"][0] == pytest.approx(
        [0.4318 + 0.0203, -0.15005, 0.6718 + 0.4318, 0, 0, 0, 1], abs=1e-9
    )


def test_wrist_3r_snapshot_angular_jacobian():
    """robots/README.md: the wrist's angular Jacobian is [[0,-s1,c1 s2],[0,c1,s1 s2],[1,0,c2]]."""
    rec = _stored("wrist_3r")
    for (t1, t2, _), J in zip(rec["configurations"], rec["tool"]["jacobian"]):
        s1, c1, s2, c2 = math.sin(t1), math.cos(t1), math.sin(t2), math.cos(t2)
        expected = [[0, -s1, c1 * s2], [0, c1, s1 * s2], [1, 0, c2]]
        np.testing.assert_allclose(np.array(J)[3:], expected, atol=1e-9)
