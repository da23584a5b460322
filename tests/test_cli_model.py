"""`robojac list`, `robojac inspect`, `robojac check` as a user and a CI pipeline see them."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from conftest import DATA, ROBOTS

from robojac.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_list_names_bundled_and_example_robots(capsys):
    code, out, _ = run(capsys, "list", "--json")
    names = {r["name"]: r["origin"] for r in json.loads(out)}
    assert code == 0 and names["puma560"] == "bundled" and names["ur5"] == "example-robot-data"


def test_inspect_table(capsys):
    code, out, _ = run(capsys, "inspect", "puma560")
    assert code == 0
    assert "nq = 6, nv = 6, dof = 6" in out and "tool frame: tool" in out
    assert "j1" in out and "base_link -> link1" in out and "wrist_centre" in out


def test_inspect_json_schema(capsys):
    code, out, _ = run(capsys, "inspect", str(DATA / "mimic_gripper.urdf"), "--json")
    data = json.loads(out)
    assert code == 0
    assert {"name", "nq", "nv", "dof", "tool_frame", "joints", "frames", "warnings"} <= set(data)
    joint = data["joints"][0]
    assert {
        "name",
        "type",
        "parent",
        "child",
        "axis",
        "lower",
        "upper",
        "idx_q",
        "idx_v",
        "mimic",
    } <= set(joint)
    followers = {j["name"]: j["mimic"] for j in data["joints"] if j["mimic"]}
    assert followers["j3"] == {"leader": "j1", "multiplier": 0.5, "offset": 0.1}
    assert data["dof"] == 3


def test_inspect_table_and_json_agree_on_a_closed_chains_dof(capsys):
    """The five-bar has 4 tree joints and mobility 2 (4 - rank 2): both outputs say dof 2."""
    _, out, _ = run(capsys, "inspect", "five_bar", "--json")
    data = json.loads(out)
    assert (data["dof"], data["tree_dof"]) == (2, 4)
    code, out, _ = run(capsys, "inspect", "five_bar")
    assert code == 0 and "nq = 4, nv = 4, dof = 2 (tree dof 4)," in out


def test_inspect_unknown_robot_exits_1(capsys):
    code, _, err = run(capsys, "inspect", "pumma560")
    assert code == 1 and "Did you mean: puma560" in err


def test_check_good_and_bad_files(capsys):
    code, out, _ = run(capsys, "check", str(ROBOTS / "puma560.urdf"), "--json")
    assert code == 0 and json.loads(out)[0]["ok"] is True
    bad = DATA / "bad" / "missing_child_link.urdf"
    code, out, _ = run(capsys, "check", str(ROBOTS / "puma560.urdf"), str(bad), "--json")
    results = json.loads(out)
    assert code == 1 and [r["ok"] for r in results] == [True, False]
    error = results[1]["errors"][0]
    assert {"message", "line", "element"} <= set(error)
    # the line of the <child> naming the missing link, read from the file itself
    lines = bad.read_text().splitlines()
    assert '<child link="link9"/>' in lines[error["line"] - 1]
    code, out, _ = run(capsys, "check", str(bad))
    assert code == 1 and f"{bad}:{error['line']}: error:" in out


def test_check_missing_file(capsys):
    code, out, _ = run(capsys, "check", "nope.urdf")
    assert code == 1 and "no such file" in out


def test_console_script_runs():
    # the installed entry point, as a user types it
    proc = subprocess.run(
        [sys.executable, "-m", "robojac", "inspect", "planar_3r", "--json"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["dof"] == 3


def test_negative_values_need_no_equals_sign(capsys):
    code, out, _ = run(capsys, "jacobian", "planar_3r", "--q", "-pi/2,0,0", "--json")
    assert code == 0
    # the arm points along -y: the tool moves along +x when j1 turns
    assert json.loads(out)["jacobian"][0] == pytest.approx([4, 2, 1])


def test_negative_seed_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as info:
        main(["sweep", "planar_3r", "--seed", "-1"])
    assert info.value.code == 2 and "--seed must be a non-negative" in capsys.readouterr().err


@pytest.mark.parametrize("value", ["10**400", "9**9**9", "sqrt(-1)", "True"])
def test_unevaluable_numbers_exit_1(capsys, value):
    code, _, err = run(capsys, "jacobian", "planar_3r", "--q", f"{value},0,0")
    assert code == 1 and value in err and "Traceback" not in err


def test_output_path_errors_name_the_path(capsys, tmp_path):
    blocker = tmp_path / "afile"
    blocker.write_text("")
    code, _, err = run(capsys, "snapshot", "planar_3r", "-o", str(blocker / "x.json"))
    assert code == 1 and str(blocker) in err


def test_check_refuses_folders_and_devices(capsys, tmp_path):
    code, out, _ = run(capsys, "check", str(tmp_path), "/dev/null")
    assert code == 1 and "a folder" in out and "a device or pipe" in out


def test_check_and_inspect_agree_on_undeclared_prefixes(capsys):
    """`check` and `inspect` (that is, `load`) run one parse: a file with undeclared namespace
    prefixes is ok for both, with the same warnings, and never a traceback."""
    path = DATA / "undeclared_prefixes.urdf"
    code, out, _ = run(capsys, "check", str(path), "--json")
    (result,) = json.loads(out)
    assert code == 0 and result["ok"]
    prefixes = [w for w in result["warnings"] if "namespace prefix" in w["message"]]
    assert {w["line"] for w in prefixes} == {13, 46}
    code, out, err = run(capsys, "inspect", str(path))
    assert code == 0 and "Traceback" not in err and "head_tilt_joint" in out
    for w in prefixes:
        assert f"{path}:{w['line']}: {w['message']}" in err


def test_check_reports_what_pinocchio_refuses(capsys, tmp_path):
    """A file preflight passes but Pinocchio refuses fails `check` as it fails `load`."""
    from robojac.exceptions import URDFError

    urdf = tmp_path / "r.urdf"
    # a mimic whose leader is fixed: Pinocchio builds it, robojac's joint table refuses it
    urdf.write_text(
        '<robot name="r"><link name="a"/><link name="b"/><link name="c"/>'
        '<joint name="lead" type="fixed"><parent link="a"/><child link="b"/></joint>'
        '<joint name="f" type="revolute"><parent link="b"/><child link="c"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="lead"/></joint>'
        "</robot>"
    )
    with pytest.raises(URDFError) as info:
        robojac_load(urdf)
    code, out, _ = run(capsys, "check", str(urdf))
    assert code == 1 and "FAILED" in out and str(info.value).split(": ", 1)[1] in out


def robojac_load(path):
    import robojac

    return robojac.load(path)


def test_check_counts_are_singular_for_one(capsys, tmp_path):
    urdf = tmp_path / "one.urdf"
    # one error (a zero axis) and one warning (a link without <inertial>)
    urdf.write_text(
        '<robot name="r"><link name="a"/><link name="b"><inertial><mass value="1"/>'
        '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>'
        '<joint name="j" type="continuous"><parent link="a"/><child link="b"/>'
        '<axis xyz="0 0 0"/></joint></robot>'
    )
    code, out, _ = run(capsys, "check", str(urdf))
    assert code == 1 and f"{urdf}: FAILED (1 error, 1 warning)" in out
    code, out, _ = run(capsys, "check", str(ROBOTS / "planar_3r.urdf"))
    assert code == 0 and "ok (0 errors, 0 warnings)" in out


def test_did_you_mean_does_not_repeat_the_valid_names(capsys):
    """`Did you mean: j3, j2, j1? Valid: j1, j2, j3` said the same twice."""
    code, _, err = run(capsys, "jacobian", "planar_3r", "--q", "j4=1")
    assert code == 1 and "Valid: j1, j2, j3" in err and "Did you mean" not in err
    import robojac

    with pytest.raises(robojac.JointNotFound) as info:
        cached_load("planar_3r").joint("j4")
    assert "Did you mean" not in str(info.value) and "Valid: j1, j2, j3" in str(info.value)
    with pytest.raises(robojac.JointNotFound) as info:  # a hint that narrows the list stays
        cached_load("ur5").joint("elbow")
    assert "Did you mean: elbow_joint?" in str(info.value)


@pytest.mark.parametrize(
    "argv",
    [
        ["jacobian", "ur5"],
        ["singularity", "ur5"],
        ["errors", "ur5", "--joint-error", "1e-3"],
        ["ik", "ur5", "--position", "0.3,0.2,0.4"],
        ["sweep", "ur5", "--samples", "20", "--no-progress"],
    ],
)
def test_inertial_warnings_only_in_check_and_inspect(capsys, argv):
    """Kinematic commands do not print the UR5's mass and inertia warnings; `inspect` and
    `check` do."""
    code, _, err = run(capsys, *argv)
    assert code == 0, err
    assert "mass" not in err and "inertia" not in err.lower()
    _, _, err = run(capsys, "inspect", "ur5")
    assert "mass is zero" in err


def cached_load(name):
    from conftest import cached_robot

    return cached_robot(name)
