"""The pytest plugin, exercised the way a robot-model repository uses it: inner pytest
sessions (pytester) check a URDF, the URDF is edited, and the next session must fail with the
semantic diff."""

from __future__ import annotations

import json

import pytest
from conftest import ROBOTS

from robojac.regress import snapshot

pytest_plugins = ["pytester"]

PLANAR = (ROBOTS / "planar_3r.urdf").read_text()
TEST_FILE = """
def test_kinematics(robot_snapshot):
    robot_snapshot.check("arm.urdf")
"""


@pytest.fixture(scope="module", autouse=True)
def _imports_outlive_inner_sessions():
    """Inner sessions run in this process and pytester drops the modules they imported when
    they end: numpy cannot be imported twice in a process, and re-importing everything
    load() pulls in would cost a second per session. Import it all once, out here."""
    snapshot("planar_3r", samples=0)


@pytest.fixture
def repo(pytester: pytest.Pytester) -> pytest.Pytester:
    """A robot-model repository: one URDF and one kinematics test."""
    (pytester.path / "arm.urdf").write_text(PLANAR)
    pytester.makepyfile(test_arm=TEST_FILE)
    return pytester


# the suite's other plugins would be re-imported by every inner session (hypothesis: 300
# modules); a robot-model repository needs none of them
ISOLATED = ("-p", "no:hypothesispytest", "-p", "no:anyio", "-p", "no:cacheprovider")


def run(pytester: pytest.Pytester, *args: str) -> pytest.RunResult:
    return pytester.runpytest(*ISOLATED, *args)


def snapshot_file(repo: pytest.Pytester):
    return repo.path / "__snapshots__" / "test_kinematics.json"


def edit(repo: pytest.Pytester, old: str, new: str) -> None:
    urdf = repo.path / "arm.urdf"
    text = urdf.read_text()
    assert text.count(old) == 1
    urdf.write_text(text.replace(old, new))


def test_options_are_registered(pytester):
    result = run(pytester, "--help")
    result.stdout.fnmatch_lines(["*robojac*", "*--robojac-update*", "*--robojac-ci*"])
    result.stdout.fnmatch_lines(["*robojac_snapshot_dir*"])


def test_first_run_records_and_warns_then_passes_silently(repo):
    result = run(repo)
    result.assert_outcomes(passed=1, warnings=1)
    result.stdout.fnmatch_lines(["*RobojacSnapshotWarning*recorded a new snapshot*commit it*"])
    data = json.loads(snapshot_file(repo).read_text())
    assert list(data["robots"]) == ["planar_3r"]
    assert data["robots"]["planar_3r"]["source"] == "../arm.urdf"
    before = snapshot_file(repo).read_bytes()
    result = run(repo)
    result.assert_outcomes(passed=1, warnings=0)
    assert snapshot_file(repo).read_bytes() == before


def test_origin_moved_1mm_fails_with_the_diff(repo):
    run(repo).assert_outcomes(passed=1, warnings=1)
    before = snapshot_file(repo).read_bytes()
    edit(repo, '<origin xyz="2 0 0" rpy="0 0 0"/>', '<origin xyz="2.001 0 0" rpy="0 0 0"/>')
    result = run(repo)
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(
        [
            "*robot 'planar_3r' no longer matches*test_kinematics.json",
            "robot planar_3r: CHANGED",
            "*j2: origin moved 1 mm (xyz 2 0 0 -> 2.001 0 0)",
            "*link2*1.0000*",
            "*re-record with pytest --robojac-update*",
        ]
    )
    assert "Traceback" not in result.stdout.str()  # the diff is the message
    assert snapshot_file(repo).read_bytes() == before  # a failing run never rewrites
    run(repo, "--robojac-update").assert_outcomes(passed=1, warnings=0)
    assert snapshot_file(repo).read_bytes() != before
    run(repo).assert_outcomes(passed=1)


def test_flipped_axis_fails(repo):
    run(repo)
    edit(
        repo,
        '<axis xyz="0 0 1"/>\n    <limit lower="-3.14159265358979" upper="3.14159265358979" '
        'effort="50" velocity="2"/>\n  </joint>\n  <link name="link3">',
        '<axis xyz="0 0 -1"/>\n    <limit lower="-3.14159265358979" upper="3.14159265358979" '
        'effort="50" velocity="2"/>\n  </joint>\n  <link name="link3">',
    )
    result = run(repo)
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*j2: axis flipped (0 0 1 -> 0 0 -1)*"])


def test_ci_mode_fails_on_a_missing_snapshot(repo):
    result = run(repo, "--robojac-ci")
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*no snapshot of robot 'planar_3r'*--robojac-ci*"])
    assert not snapshot_file(repo).exists()
    run(repo, "--robojac-update").assert_outcomes(passed=1)
    run(repo, "--robojac-ci").assert_outcomes(passed=1)


def test_corrupt_snapshot_fails_and_is_left_untouched(repo):
    run(repo)
    path = snapshot_file(repo)
    path.write_text(path.read_text()[:500])
    before = path.read_bytes()
    result = run(repo)
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*not valid JSON*truncated*", "*--robojac-update*"])
    assert path.read_bytes() == before


def test_snapshot_dir_option_and_parametrized_names(pytester):
    (pytester.path / "arm.urdf").write_text(PLANAR)
    pytester.makeini("[pytest]\nrobojac_snapshot_dir = kinematics\n")
    pytester.makepyfile(
        test_many="""
import pytest

@pytest.mark.parametrize("source", ["arm.urdf", "rp_planar"])
def test_robot(robot_snapshot, source):
    robot_snapshot.check(source, samples=2)

def test_two_in_one(robot_snapshot):
    robot_snapshot.check("arm.urdf", samples=1)
    robot_snapshot.check("wrist_3r", samples=1)
"""
    )
    run(pytester).assert_outcomes(passed=3, warnings=4)
    folder = pytester.path / "kinematics"
    names = sorted(p.name for p in folder.iterdir())
    assert names == [
        "test_robot_arm.urdf.json",
        "test_robot_rp_planar.json",
        "test_two_in_one.json",
    ]
    two = json.loads((folder / "test_two_in_one.json").read_text())
    assert list(two["robots"]) == ["planar_3r", "wrist_3r"]
    run(pytester).assert_outcomes(passed=3, warnings=0)
