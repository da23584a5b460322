"""The HTML + JSON report (robojac.report) and the ``sweep`` / ``report`` commands."""

from __future__ import annotations

import base64
import json
import re

import numpy as np
import pytest
from conftest import cached_robot

from robojac.cli import main
from robojac.report import DEFAULT_JOINT_ERROR, write_report

EXPECTED_KEYS = {
    "robojac_version",
    "generated",
    "robot",
    "frame",
    "configurations",
    "audit",
    "singularity",
    "errors",
    "sweep",
    "plots",
}


def assert_self_contained(page: str) -> None:
    # nothing the browser would fetch: no http(s) src/href, no external style sheets/scripts
    refs = re.findall(r"""(?:src|href)\s*=\s*["']([^"']*)["']""", page, flags=re.IGNORECASE)
    assert refs, "expected embedded images and in-page links"
    for ref in refs:
        assert not re.match(r"(?i)\s*(https?:)?//", ref), ref
        assert ref.startswith(("data:image/png;base64,", "#")), ref
    assert not re.search(r"(?i)<link\b|<script\b|@import|url\(", page)


def embedded_pngs(page: str) -> list[bytes]:
    return [
        base64.b64decode(m)
        for m in re.findall(r'<img src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    ]


@pytest.fixture(scope="module")
def planar_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "nested" / "dir"  # created, with parents
    return write_report(cached_robot("planar_3r"), out, sweep_samples=800, audit_samples=2)


def test_report_writes_self_contained_html_and_json(planar_report):
    files = sorted(p.name for p in planar_report.out_dir.iterdir())
    assert files == ["index.html", "report.json"]  # no temporary files left behind
    page = planar_report.index_html.read_text()
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    assert_self_contained(page)
    pngs = embedded_pngs(page)
    assert len(pngs) == 3  # sensitivity, workspace, histograms
    assert all(p[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)
    content = json.loads(planar_report.report_json.read_text())
    assert set(content) >= EXPECTED_KEYS
    assert content == json.loads(json.dumps(planar_report.to_dict()))


def test_report_content_matches_the_apis(planar_report):
    from robojac.singularity import singularity

    robot = cached_robot("planar_3r")
    content = planar_report.content
    assert content["robot"]["name"] == "planar_3r" and content["robot"]["dof"] == 3
    # default configurations: zero and three seeded random ones
    labels = [c["label"] for c in content["configurations"]]
    assert labels[0] == "zero" and len(labels) == 4
    q_random = robot.random_configurations(3, np.random.default_rng(0))
    np.testing.assert_allclose([c["q"] for c in content["configurations"][1:]], q_random)
    # the singularity section is robojac.singularity's JSON at those configurations
    home = content["singularity"][0]
    assert home["singular_values"] == pytest.approx(
        singularity(robot, [0, 0, 0]).singular_values.tolist()
    )
    assert home["rank"] < len(home["singular_values"])  # the home position is singular
    errors = content["errors"]
    assert errors["joint_error"] == DEFAULT_JOINT_ERROR and errors["kind"] == "bound"
    assert "rad" in errors["note"]
    assert len(errors["reports"]) == 4
    # planar_3r at home, every joint off by 1e-3: first order, no x error and
    # dy = 1e-3 (l1 + l2 + l3) + 1e-3 (l2 + l3) + 1e-3 l3 = 7e-3
    worst = errors["reports"][0]["worst_case"]
    assert abs(worst["dx"]) < 1e-15 and worst["dy"] == pytest.approx(7e-3)
    assert content["audit"]["ok"] is True
    assert content["sweep"]["samples"] == 800 and content["sweep"]["robot"] == "planar_3r"
    page = planar_report.index_html.read_text()
    for text in ("Jacobian audit", "Workspace sweep", "SINGULAR", "random 1 (seed 0)"):
        assert text in page


def test_report_at_given_configurations(tmp_path):
    robot = cached_robot("puma560")
    result = write_report(
        robot,
        tmp_path,
        [[0, 0, 0, 0, 0.5, 0], {"j2": 0.3, "j5": 0.4}],
        joint_error=2e-3,
        sweep_samples=300,
        audit_samples=1,
        monte_carlo=50,
    )
    content = result.content
    assert [c["label"] for c in content["configurations"]] == ["q1", "q2"]
    assert content["configurations"][1]["q"] == [0, 0.3, 0, 0, 0.4, 0]
    assert content["errors"]["joint_error"] == 2e-3
    assert content["singularity"][0]["classification"]["architecture"] == "spherical wrist"


def test_report_escapes_text(tmp_path):
    urdf = cached_robot("planar_3r").urdf.replace(
        '<robot name="planar_3r"', '<robot name="a&lt;b&gt;"'
    )
    from robojac.model import load

    robot = load(urdf)
    result = write_report(robot, tmp_path, sweep_samples=100, audit_samples=0)
    page = result.index_html.read_text()
    assert robot.name == "a<b>"
    assert "<h1>robojac report: a&lt;b&gt;</h1>" in page and "a<b>" not in page


def test_report_replaces_a_previous_report_atomically(tmp_path):
    (tmp_path / "index.html").write_text("old")
    write_report(cached_robot("planar_3r"), tmp_path, sweep_samples=100, audit_samples=0)
    assert (tmp_path / "index.html").read_text().startswith("<!DOCTYPE html>")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["index.html", "report.json"]


def test_report_rejects_bad_settings(tmp_path):
    from robojac.exceptions import InvalidArgument, InvalidConfiguration

    robot = cached_robot("planar_3r")
    with pytest.raises(InvalidArgument, match="joint error"):
        write_report(robot, tmp_path, joint_error=0)
    for n in (0, -1, 2.5):
        with pytest.raises(InvalidArgument, match=f"sweep samples must be a positive .* {n}"):
            write_report(robot, tmp_path, sweep_samples=n)
    for n in (-1, 1.5):
        with pytest.raises(InvalidArgument, match=f"random configurations .* >= 0, got {n}"):
            write_report(robot, tmp_path, random_configurations=n)
    with pytest.raises(InvalidConfiguration):
        write_report(robot, tmp_path, [[0, 0]])
    assert not (tmp_path / "index.html").exists()  # nothing written on failure


# -- the commands ---------------------------------------------------------------------------


def test_cli_report(tmp_path, capsys):
    out = tmp_path / "report"
    code = main(["report", "planar_3r", "-o", str(out), "--samples", "300", "--audit-samples", "1"])
    assert code == 0
    printed = capsys.readouterr().out
    assert str(out / "index.html") in printed and str(out / "report.json") in printed
    assert_self_contained((out / "index.html").read_text())


def test_cli_report_json_and_q(tmp_path, capsys):
    out = tmp_path / "r"
    code = main(
        [
            "report",
            "planar_3r",
            "--q",
            "0,pi/2,0",
            "--q",
            "j1=0.3",
            "-o",
            str(out),
            "--samples",
            "200",
            "--audit-samples",
            "0",
            "--joint-error",
            "0.1",
            "--json",
        ]
    )
    assert code == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads((out / "report.json").read_text())
    assert set(printed) >= EXPECTED_KEYS
    qs = [c["q"] for c in printed["configurations"]]
    assert qs == [pytest.approx([0, np.pi / 2, 0]), [0.3, 0, 0]]
    # section 6.2: at (0, pi/2, 0) an error of 0.1 in every joint, first order: the y error
    # is 0.1 l1 = 0.2 (only theta1 moves y), the x error 0.1 (2 (l2 + l3) + l3) = 0.5
    worst = printed["errors"]["reports"][0]["worst_case"]
    assert worst["dy"] == pytest.approx(0.2) and worst["dx"] == pytest.approx(0.5)


def test_cli_report_errors(tmp_path, capsys):
    assert main(["report", "planar_3r", "-o", str(tmp_path), "--q", "0,0"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("robojac report: error:") and "3 degrees of freedom" in err
    assert main(["report", "no_such_robot", "-o", str(tmp_path)]) == 1
    assert "no_such_robot" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["report", "planar_3r"])  # -o is required
    assert exc.value.code == 2


def test_cli_sweep_summary(capsys):
    assert main(["sweep", "ur5", "--samples", "2000", "--seed", "3", "--top", "3"]) == 0
    out = capsys.readouterr().out
    assert "sweep of ur5: frame tool0, 2000 configurations (seed 3)" in out
    for text in ("manipulability", "condition number", "near singular", "most singular"):
        assert text in out
    table = out.split("most singular configurations")[1].strip().splitlines()
    assert len(table) == 1 + 2 + 3  # title line, header, rule, three rows


def test_cli_sweep_json_matches_the_api(capsys):
    from robojac.sweep import sweep

    assert main(["sweep", "torus_3r", "--samples", "500", "--axes", "x,y,z", "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    summary = sweep(cached_robot("torus_3r"), samples=500, seed=0, axes="x,y,z").summary()
    assert printed["rows"] == ["vx", "vy", "vz"]
    assert printed["manipulability"] == pytest.approx(summary.manipulability.to_dict())
    assert printed["near_singular_fraction"] == summary.near_singular_fraction
    assert [s["index"] for s in printed["most_singular"]] == [
        s.index for s in summary.most_singular
    ]


def test_cli_sweep_out_writes_files(tmp_path, capsys):
    out = tmp_path / "sw"
    assert main(["sweep", "planar_3r", "--samples", "400", "--out", str(out), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert set(printed["files"]) == {"npz", "json", "workspace", "histogram"}
    assert sorted(p.name for p in out.iterdir()) == [
        "manipulability.png",
        "sweep.json",
        "sweep.npz",
        "workspace.png",
    ]
    with np.load(out / "sweep.npz") as npz:
        assert npz["q"].shape == (400, 3)


def test_cli_sweep_errors(capsys):
    assert main(["sweep", "ur5", "--samples", "10", "--frame", "nope"]) == 1
    assert "nope" in capsys.readouterr().err
    assert main(["sweep", "ur5", "--samples", "10", "--axes", "x,w"]) == 1
    assert "axis" in capsys.readouterr().err
    for bad in (["--samples", "0"], ["--workers", "-1"], ["--samples", "ten"]):
        with pytest.raises(SystemExit) as exc:
            main(["sweep", "ur5", *bad])
        assert exc.value.code == 2
