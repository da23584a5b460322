"""`robojac snapshot`, `robojac regress`, `robojac diff` as a CI pipeline sees them: exit
codes, the refusal to overwrite, the printed diff and the JSON."""

from __future__ import annotations

import json

import pytest
from conftest import ROBOTS

import robojac.cli.regress as cli_regress
from robojac.cli import build_parser, main
from robojac.regress import Tolerances

PLANAR = (ROBOTS / "planar_3r.urdf").read_text()


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def snap(tmp_path, capsys):
    path = tmp_path / "k.json"
    code, out, _ = run(capsys, "snapshot", "planar_3r", "rp_planar", "-o", path, "--samples", 4)
    assert code == 0 and out.startswith(f"wrote {path} (2 robots: planar_3r, rp_planar; 5 ")
    return path


MOVED = PLANAR.replace('xyz="2 0 0"', 'xyz="2.001 0 0"')  # j2's origin, 1 mm along link1


def moved(tmp_path, text=MOVED):
    assert text != PLANAR
    path = tmp_path / "edited.urdf"
    path.write_text(text)
    return path


def test_snapshot_identical_is_a_no_op(snap, capsys):
    before, mtime = snap.read_bytes(), snap.stat().st_mtime_ns
    code, out, _ = run(capsys, "snapshot", "planar_3r", "rp_planar", "-o", snap, "--samples", 4)
    assert code == 0 and out.startswith("unchanged:")
    assert snap.read_bytes() == before and snap.stat().st_mtime_ns == mtime


def test_snapshot_refuses_to_overwrite_without_update(snap, capsys):
    before = snap.read_bytes()
    code, out, err = run(capsys, "snapshot", "planar_3r", "-o", snap)
    assert code == 1 and out == ""
    assert err.startswith("robojac snapshot: error:") and "--update" in err and str(snap) in err
    assert snap.read_bytes() == before
    code, out, _ = run(capsys, "snapshot", "planar_3r", "-o", snap, "--update", "--json")
    assert code == 0 and json.loads(out)["status"] == "updated"
    assert json.loads(snap.read_text())["robots"].keys() == {"planar_3r"}


def test_regress_passes_and_fails(snap, tmp_path, capsys):
    code, out, _ = run(capsys, "regress", snap)
    assert code == 0 and "OK: 2 robots match the snapshot" in out
    code, out, _ = run(capsys, "regress", snap, "--robot", f"planar_3r={moved(tmp_path)}")
    assert code == 1
    assert "j2: origin moved 1 mm (xyz 2 0 0 -> 2.001 0 0)" in out
    assert "FAILED: 1 of 2 robots changed (planar_3r)" in out and "--update" in out


def test_regress_json(snap, tmp_path, capsys):
    code, out, _ = run(capsys, "regress", snap, "--robot", f"planar_3r={moved(tmp_path)}", "--json")
    data = json.loads(out)
    assert code == 1 and data["ok"] is False and data["path"] == str(snap)
    planar, rp = data["robots"]
    assert (planar["name"], planar["ok"], rp["ok"]) == ("planar_3r", False, True)
    change = planar["joint_changes"][0]
    assert (change["joint"], change["kind"]) == ("j2", "origin")
    assert change["translation"] == pytest.approx(1e-3)
    tool = next(f for f in planar["frames"] if f["frame"] == "tool")
    assert tool["displacement"] == pytest.approx(1e-3, abs=1e-9)


def test_regress_corrupt_file_is_one_line_error(snap, capsys):
    snap.write_text(snap.read_text()[:1000])
    before = snap.read_bytes()
    code, out, err = run(capsys, "regress", snap)
    assert code == 1 and out == "" and len(err.strip().splitlines()) == 1
    assert err.startswith(f"robojac regress: error: {snap}: not valid JSON") and "truncated" in err
    assert snap.read_bytes() == before


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--robot", "planar_3r"], "--robot expects NAME=VALUE"),
        (["--robot", "ur5=ur5"], "no robot 'ur5' to replace"),
    ],
)
def test_regress_bad_robot_option(snap, capsys, args, message):
    code, _, err = run(capsys, "regress", snap, *args)
    assert code == 1 and message in err


def test_diff_exit_codes(tmp_path, capsys):
    same = tmp_path / "same.urdf"
    same.write_text(PLANAR)
    code, out, _ = run(capsys, "diff", "planar_3r", same)
    assert code == 0 and "robot planar_3r: ok" in out
    code, out, _ = run(capsys, "diff", "planar_3r", moved(tmp_path), "--samples", 2, "--json")
    data = json.loads(out)
    assert code == 1 and data["configurations"] == 3 and data["joint_changes"][0]["joint"] == "j2"


def test_diff_tolerance_options(tmp_path, capsys):
    code, _, _ = run(
        capsys,
        "diff",
        "planar_3r",
        moved(tmp_path),
        "--position-tol",
        "2e-3",
        "--jacobian-tol",
        "2e-3",
    )
    assert code == 0
    code, _, err = run(capsys, "diff", "planar_3r", "planar_3r", "--position-tol", "-1")
    assert code == 1 and "tolerance 'position'" in err


def test_snapshot_records_the_tolerances(tmp_path, capsys):
    path = tmp_path / "t.json"
    code, _, _ = run(
        capsys, "snapshot", "planar_3r", "-o", path, "--position-tol", "1e-3", "--samples", "1"
    )
    assert code == 0
    assert json.loads(path.read_text())["tolerances"]["position"] == 1e-3


def test_default_tolerance_options_are_the_api_defaults():
    """The options' defaults are text (parsed like a value given); they read back exactly."""
    args = build_parser().parse_args(["diff", "a", "b"])
    assert cli_regress._tolerances(args) == Tolerances()


def test_negative_samples_exit_1(tmp_path, capsys):
    path = tmp_path / "n.json"
    code, _, err = run(capsys, "snapshot", "planar_3r", "-o", path, "--samples", "-1")
    assert code == 1 and "samples must be an integer >= 0, got -1" in err
    assert not path.exists()
