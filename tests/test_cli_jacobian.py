"""`robojac jacobian` and `robojac audit` as a user and a CI pipeline see them."""

from __future__ import annotations

import importlib
import json

import numpy as np
import pytest
from conftest import MIMIC

from robojac.cli import main
from robojac.jacobian import all_references


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# the module, not the flat function robojac.audit of the same name
audit_module = importlib.import_module("robojac.audit")

# -- robojac jacobian --------------------------------------------------------------------------


def test_jacobian_table_has_row_and_joint_labels(capsys):
    code, out, _ = run(
        capsys, "jacobian", "planar_3r", "--q", "0,pi/2,0", "--reference", "local_world_aligned"
    )
    assert code == 0
    lines = out.splitlines()
    header = next(line for line in lines if line.split()[:3] == ["j1", "j2", "j3"])
    assert header
    rows = {line.split()[0]: line.split()[1:] for line in lines if line[:2] in ("vx", "vy", "wz")}
    # section 6.2: J(0, pi/2, 0) = [[-2, -2, -1], [2, 0, 0]]; every joint turns about z
    assert [float(x) for x in rows["vx"]] == [-2, -2, -1]
    assert [float(x) for x in rows["vy"]] == [2, 0, 0]
    assert [float(x) for x in rows["wz"]] == [1, 1, 1]


def test_jacobian_json_schema_and_values(capsys):
    code, out, _ = run(
        capsys, "jacobian", "planar_3r", "--q", "j2=pi/2", "--reference", "screw", "--json"
    )
    d = json.loads(out)
    assert code == 0
    assert set(d) == {"robot", "frame", "reference", "q", "rows", "columns", "jacobian"}
    assert d["robot"] == "planar_3r" and d["frame"] == "tool" and d["reference"] == "screw"
    assert d["rows"] == ["wx", "wy", "wz", "sx", "sy", "sz"]
    assert d["columns"] == ["j1", "j2", "j3"]
    np.testing.assert_allclose(d["q"], [0, np.pi / 2, 0])
    # joint screws (z; u x z) with joints at (0,0), (2,0), (2,1): s = (u_y, -u_x, 0)
    J = np.array(d["jacobian"])
    np.testing.assert_allclose(J[2], [1, 1, 1])
    np.testing.assert_allclose(J[3:].T, [[0, 0, 0], [0, -2, 0], [1, -2, 0]], atol=1e-15)


def test_jacobian_of_another_frame_and_reference(capsys):
    code, out, _ = run(
        capsys,
        "jacobian",
        "puma560",
        "--q",
        "0,0,0,0,0,0",
        "--frame",
        "wrist_centre",
        "--reference",
        "WORLD",
        "--json",
    )
    d = json.loads(out)
    assert code == 0 and d["frame"] == "wrist_centre" and d["reference"] == "world"
    J = np.array(d["jacobian"])
    assert not J[:, 3:].any()  # the wrist joints do not move the wrist centre


def test_jacobian_mimic_columns_are_independent_joints(capsys):
    code, out, _ = run(capsys, "jacobian", MIMIC, "--json")
    assert code == 0 and json.loads(out)["columns"] == ["j1", "j2", "finger_left"]


def test_jacobian_unknown_frame_lists_close_matches(capsys):
    code, out, err = run(capsys, "jacobian", "planar_3r", "--frame", "tol")
    assert code == 1 and out == ""
    assert "no frame 'tol'" in err and "Did you mean: tool" in err


def test_jacobian_wrong_q_length(capsys):
    code, _, err = run(capsys, "jacobian", "planar_3r", "--q", "0,pi/2")
    assert code == 1
    assert "3 degrees of freedom (j1, j2, j3), got 2 joint positions" in err


@pytest.mark.parametrize(
    "q,message",
    [("0,pi/x,0", "not a number"), ("j9=1", "no joint 'j9'"), ("0,,0", "empty entry")],
)
def test_jacobian_bad_q_text(capsys, q, message):
    code, _, err = run(capsys, "jacobian", "planar_3r", "--q", q)
    assert code == 1 and message in err and err.count("\n") == 1


def test_jacobian_unknown_reference(capsys):
    # a bad option value is a usage error (exit 2), as for every command taking --reference
    with pytest.raises(SystemExit) as info:
        run(capsys, "jacobian", "planar_3r", "--reference", "global")
    err = capsys.readouterr().err
    assert info.value.code == 2 and "world, local, local_world_aligned, screw" in err
    code, _, _ = run(capsys, "jacobian", "planar_3r", "--reference", "SCREW")
    assert code == 0  # case-insensitive


# -- robojac audit -----------------------------------------------------------------------------


def test_audit_table_and_exit_code(capsys):
    code, out, err = run(capsys, "audit", "puma560", "--samples", "3")
    assert code == 0
    assert "audit puma560: frame tool, 4 configurations" in out
    for ref in ("world", "local", "local_world_aligned", "screw"):
        assert any(line.split()[:1] == [ref] for line in out.splitlines())
    assert "screw vs pinocchio" in out and "finite differences vs pinocchio" in out
    assert out.rstrip().endswith("OK")
    assert err == ""  # no progress for a single frame


def test_audit_json_schema(capsys):
    code, out, _ = run(capsys, "audit", "ur5", "--samples", "2", "--seed", "4", "--json")
    d = json.loads(out)
    assert code == 0 and d["ok"] is True
    assert {"robot", "frames", "samples", "ok", "max_error", "worst"} <= set(d)
    assert d["robot"] == "ur5" and d["frames"] == ["tool0"] and d["samples"] == 2 and d["seed"] == 4
    assert d["max_error"]["screw_vs_pinocchio"] <= 1e-9
    assert d["max_error"]["finite_difference_vs_pinocchio"] <= 1e-6


def test_audit_all_frames_reports_progress_on_stderr(capsys):
    code, out, err = run(capsys, "audit", "rp_planar", "--all-frames", "--samples", "1", "--json")
    d = json.loads(out)  # stdout stays pure JSON
    assert code == 0 and len(d["frames"]) > 1
    assert err.count("audit rp_planar: frame ") == len(d["frames"])


def test_audit_floating_base(capsys):
    code, out, _ = run(capsys, "audit", "planar_3r", "--floating-base", "--samples", "2", "--json")
    assert code == 0 and len(json.loads(out)["dof_names"]) == 9


def test_audit_exit_1_when_a_tolerance_is_impossible(capsys):
    # finite differences cannot reach 1e-15: the audit must fail, not round the verdict
    code, out, _ = run(capsys, "audit", "planar_3r", "--samples", "1", "--fd-tol", "1e-15")
    assert code == 1 and "FAIL" in out


def test_audit_prints_the_diagnosis_of_a_broken_jacobian(capsys, monkeypatch):
    def broken(robot, q, frame=None):
        out = all_references(robot, q, frame)
        out["local_world_aligned"] = out["world"]
        return out

    monkeypatch.setattr(audit_module, "all_references", broken)
    code, out, _ = run(capsys, "audit", "puma560", "--samples", "2")
    assert code == 1
    assert "diagnosis: this equals WORLD, not LOCAL_WORLD_ALIGNED" in out


def test_audit_bad_arguments(capsys):
    code, _, err = run(capsys, "audit", "planar_3r", "--frame", "tool", "--all-frames")
    assert code == 1 and "not both" in err
    code, _, err = run(capsys, "audit", "planar_3r", "--frame", "lnk2")
    assert code == 1 and "Did you mean: link2" in err
    code, _, err = run(capsys, "audit", "planar_3r", "--samples", "-2")
    assert code == 1 and "samples" in err
    code, _, err = run(capsys, "audit", "no_such_robot")
    assert code == 1 and "no_such_robot" in err
