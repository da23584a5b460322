"""`robojac singularity` and `robojac errors` as a user and a script see them."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys

import pytest
from conftest import ROOT

from robojac.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# --------------------------------------------------------------------------------------------
# singularity


def test_singularity_puma_zero_table(capsys):
    code, out, _ = run(capsys, "singularity", "puma560", "--q", "0,0,0,0,0,0")
    assert code == 0
    assert "rank 5 of 6: SINGULAR" in out
    assert "no rotation about" in out  # theta5 = 0: axes 4 and 6 coaxial
    assert "classification (spherical wrist): wrist" in out
    assert "dependent joints j4, j6" in out
    assert "manipulability" in out and "det J" in out


def test_singularity_json_schema(capsys):
    code, out, _ = run(capsys, "singularity", "puma560", "--q", "0,0,0,0,0,0", "--json")
    data = json.loads(out)
    assert code == 0
    assert {
        "rank",
        "singular",
        "singular_values",
        "manipulability",
        "manipulability_translation",
        "manipulability_rotation",
        "condition_number",
        "lost_directions",
        "null_space",
        "classification",
    } <= set(data)
    assert data["rank"] == 5 and data["singular"] is True
    assert data["classification"]["kinds"] == ["wrist"]
    assert data["null_space"][0]["dominant"] == ["j4", "j6"]


def test_singularity_planar_axes(capsys):
    code, out, _ = run(
        capsys, "singularity", "planar_3r", "--q", "0,0,0", "--axes", "x,y", "--json"
    )
    data = json.loads(out)
    assert code == 0 and data["rank"] == 1 and data["axes"] == ["vx", "vy"]
    assert data["lost_directions"][0]["text"] == "no translation along +x"
    # J = [[0, 0, 0], [4, 2, 1]]
    assert data["singular_values"][0] == pytest.approx(math.sqrt(21), rel=1e-12)
    code, out, _ = run(
        capsys, "singularity", "planar_3r", "--q", "0,pi/2,0", "--axes", "x,y,rz", "--json"
    )
    data = json.loads(out)
    assert data["rank"] == 3 and not data["singular"] and data["classification"] is None


def test_singularity_ur5_elbow_by_name(capsys):
    code, out, _ = run(
        capsys, "singularity", "ur5", "--q", "shoulder_lift_joint=-1,wrist_2_joint=0.5"
    )
    assert code == 0 and "classification (parallel axes 2-3-4): elbow" in out


def test_singularity_reference_and_rtol(capsys):
    q = "0.3,0.2,0.4,0.5,1e-6,0.7"
    _, out, _ = run(capsys, "singularity", "puma560", "--q", q, "--json")
    assert json.loads(out)["singular"] is False
    _, out, _ = run(
        capsys,
        "singularity",
        "puma560",
        "--q",
        q,
        "--rtol",
        "1e-4",
        "--reference",
        "screw",
        "--json",
    )
    data = json.loads(out)
    assert data["singular"] is True and data["reference"] == "screw"
    assert data["classification"]["kinds"] == ["wrist"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["planar_3r", "--axes", "x,q"], "unknown task axis 'q'"),
        (["planar_3r", "--q", "0,0"], "3 degrees of freedom"),
        (["planar_3r", "--frame", "tol"], "no frame 'tol'"),
        (["planar_3r", "--rtol", "-1"], "rtol"),
    ],
)
def test_singularity_errors_exit_1(capsys, argv, message):
    code, out, err = run(capsys, "singularity", *argv)
    assert code == 1 and out == "" and message in err
    assert err.startswith("robojac singularity: error:")


# --------------------------------------------------------------------------------------------
# errors


def test_errors_chapter_example_json(capsys):
    code, out, _ = run(
        capsys, "errors", "planar_3r", "--q", "0,pi/2,0", "--joint-error", "0,0.1,0", "--json"
    )
    data = json.loads(out)
    assert code == 0
    assert {
        "position_error",
        "orientation_error",
        "worst_case",
        "covariance",
        "ellipsoid",
        "sensitivity",
        "monte_carlo",
    } <= set(data)
    # the chapter: -0.1 (l2 + l3) in x, nothing in y
    assert data["worst_case"]["dx"] == pytest.approx(0.2, abs=1e-14)
    assert data["worst_case"]["dy"] == pytest.approx(0.0, abs=1e-14)
    assert data["covariance"] is None and data["ellipsoid"] is None
    assert data["sensitivity"]["most_influential"]["position"] == "j2"
    assert data["monte_carlo"]["samples"] == 1000


def test_errors_table(capsys):
    code, out, _ = run(capsys, "errors", "planar_3r", "--joint-error", "0,0.1,0")
    assert code == 0
    assert "worst case over the box: |dp| <= 0.200000 m" in out
    assert "most influential: j2 (position)" in out
    assert "Monte Carlo through the true forward kinematics (1000 samples, seed 0)" in out


def test_errors_sigma_single_value_for_all_joints(capsys):
    code, out, _ = run(
        capsys,
        "errors",
        "ur5",
        "--q",
        "0,-1,1,0,0.5,0",
        "--joint-sigma",
        "1e-3",
        "--monte-carlo",
        "200",
        "--seed",
        "4",
        "--json",
    )
    data = json.loads(out)
    assert code == 0 and data["kind"] == "sigma"
    assert set(data["joint_errors"].values()) == {1e-3}
    assert len(data["covariance"]) == 6
    assert len(data["ellipsoid"]["position"]["semi_axes"]) == 3
    assert data["monte_carlo"]["samples"] == 200 and data["monte_carlo"]["seed"] == 4
    code, out, _ = run(capsys, "errors", "ur5", "--joint-sigma", "deg(0.1)", "--monte-carlo", "0")
    assert code == 0 and "1-sigma error ellipsoids" in out and "Monte Carlo" not in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--joint-error", "0.1,0.1"], "3 degrees of freedom (j1, j2, j3), got 2 joint errors"),
        (["--joint-error", "0.1,-0.1,0"], "joint error of 'j2' is -0.1"),
        (["--joint-sigma", "-1"], "joint sigma of 'j1' is -1"),
        (["--joint-error", "0.1,x,0"], "not a number"),
        (["--joint-error", "0.1", "--monte-carlo", "-1"], "monte_carlo"),
    ],
)
def test_errors_bad_values_exit_1(capsys, argv, message):
    code, out, err = run(capsys, "errors", "planar_3r", *argv)
    assert code == 1 and out == "" and message in err


def test_errors_needs_exactly_one_of_error_or_sigma(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["errors", "planar_3r"])
    assert exc.value.code == 2
    with pytest.raises(SystemExit) as exc:
        main(["errors", "planar_3r", "--joint-error", "0.1", "--joint-sigma", "0.1"])
    assert exc.value.code == 2
    capsys.readouterr()


def test_singularity_as_a_process():
    out = subprocess.run(
        [sys.executable, "-m", "robojac", "singularity", "puma560", "--q", "0,0,0,0,0,0", "--json"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        check=True,
    ).stdout
    assert json.loads(out)["classification"]["kinds"] == ["wrist"]


# --------------------------------------------------------------------------------------------
# numbers that are zero to rounding (issue 12, item 9)

TINY = re.compile(r"\de-(1[3-9]|[2-9]\d)\b")  # 1e-13 and below in scientific notation


def test_singularity_shows_rounding_zeros_as_zero_and_json_keeps_them(capsys):
    code, out, _ = run(capsys, "singularity", "puma560", "--q", "0,0,0,0,0,0")
    assert code == 0 and not TINY.search(out), out
    table = dict(
        line.rsplit(None, 1) for line in out.splitlines() if line.startswith("distance to")
    )
    assert table["distance to singularity (sigma_min)"] == "0.000000"
    assert "condition number                          inf" in out
    assert "(sigma = 0.000)" in out
    _, out_json, _ = run(capsys, "singularity", "puma560", "--q", "0,0,0,0,0,0", "--json")
    d = json.loads(out_json)
    from conftest import cached_robot

    from robojac.singularity import singularity

    raw = singularity(cached_robot("puma560"), [0] * 6)
    assert d["singular_values"] == raw.singular_values.tolist()  # raw, unrounded
    assert d["distance_to_singularity"] == raw.distance_to_singularity
    assert raw.singular_values[-1] < 1e-12 * raw.singular_values[0]


def test_errors_and_jacobian_show_rounding_zeros_as_zero(capsys):
    code, out, _ = run(capsys, "errors", "planar_3r", "--joint-sigma", "0.01")
    assert code == 0 and not TINY.search(out), out
    code, out, _ = run(capsys, "jacobian", "planar_3r", "--q", "pi/2,0,0")
    assert code == 0 and not TINY.search(out), out
    _, out_json, _ = run(capsys, "jacobian", "planar_3r", "--q", "pi/2,0,0", "--json")
    J = json.loads(out_json)["jacobian"]
    assert any(0 < abs(v) < 1e-13 for row in J for v in row)  # the JSON keeps the rounding


def test_sweep_shows_rounding_zeros_as_zero(capsys):
    # planar_3r's z coordinate is 0 up to rounding in every sample, and its full six-row
    # Jacobian has a zero singular value at every configuration
    code, out, _ = run(capsys, "sweep", "planar_3r", "--samples", "200", "--axes", "x,y,z,rx,ry,rz")
    assert code == 0 and not TINY.search(out), out
