"""The audit (robojac.audit): it passes on every robot we ship or know, it fails loudly on a
broken Jacobian, and its diagnosis names the convention or joint a deliberately wrong matrix
got wrong."""

from __future__ import annotations

import importlib
import json
import math

import numpy as np
import pytest
from conftest import BOOK_ROBOTS, CONTINUOUS, ERD_ARMS, MIMIC, cached_robot

from robojac._io import dumps_json
from robojac.audit import (
    PAIRS,
    AuditResult,
    audit,
    convert_reference,
    diagnose,
    from_screw,
    to_screw,
)
from robojac.exceptions import FrameNotFound, InvalidArgument
from robojac.jacobian import REFERENCES, all_references, twist_to_screw
from robojac.screws import joint_screws, screw_jacobian, transform_frame_to_world

EVERY_ROBOT = (*BOOK_ROBOTS, *ERD_ARMS, "double_pendulum_continuous", CONTINUOUS, MIMIC)


# the module, not the flat function robojac.audit of the same name
audit_module = importlib.import_module("robojac.audit")

# -- the audit passes on every robot ------------------------------------------------------------


@pytest.mark.parametrize("name", EVERY_ROBOT)
def test_audit_passes_on_every_frame(name):
    robot = cached_robot(name)
    result = audit(robot, "all", samples=6, seed=1)
    assert result.ok, result.to_dict()
    assert set(result.frames) == set(robot.frame_names)
    assert result.screw_vs_pinocchio <= 1e-9
    assert result.finite_difference_vs_pinocchio <= 1e-6
    assert result.finite_difference_vs_pinocchio > 0  # differences are measured, not skipped
    assert result.passed == dict.fromkeys(PAIRS, True)


@pytest.mark.parametrize("name", EVERY_ROBOT)
def test_audit_passes_with_a_floating_base(name):
    robot = cached_robot(name, True)
    result = audit(robot, "all", samples=3, seed=2)
    assert result.ok, result.to_dict()
    assert result.dof_names[:6] == tuple(
        f"root_joint.{c}" for c in ("x", "y", "z", "rx", "ry", "rz")
    )


def test_audit_result_json_has_the_issue_keys():
    result = audit(cached_robot("puma560"), samples=4, seed=3)
    d = json.loads(dumps_json(result))
    for key in ("robot", "frames", "samples", "ok", "max_error", "worst", "per_reference"):
        assert key in d
    assert d["robot"] == "puma560" and d["frames"] == ["tool"] and d["samples"] == 4
    assert d["configurations"] == 5  # the zero configuration plus the samples
    assert set(d["max_error"]) == set(PAIRS) and set(d["worst"]) == set(PAIRS)
    assert set(d["per_reference"]) == set(REFERENCES)
    worst = d["worst"]["finite_difference_vs_pinocchio"]
    assert worst["frame"] == "tool" and len(worst["q"]) == 6 and worst["diagnosis"] is None
    assert d["max_error"]["screw_vs_pinocchio"] == max(
        v["screw_vs_pinocchio"] for v in d["per_reference"].values()
    )


def test_audit_is_reproducible_and_checks_the_zero_configuration():
    robot = cached_robot("ur5")
    a, b = audit(robot, samples=3, seed=9), audit(robot, samples=3, seed=9)
    assert dumps_json(a) == dumps_json(b)
    only_zero = audit(robot, samples=0)
    assert only_zero.configurations == 1 and only_zero.ok
    assert not only_zero.worst["screw_vs_pinocchio"].q.any()


def test_audit_arguments_are_validated():
    robot = cached_robot("planar_3r")
    with pytest.raises(FrameNotFound, match="Did you mean: tool"):
        audit(robot, ["tool", "tol"], samples=1)
    with pytest.raises(InvalidArgument, match="samples"):
        audit(robot, samples=-1)
    with pytest.raises(InvalidArgument, match="fd_tol"):
        audit(robot, samples=1, fd_tol=float("nan"))
    result = audit(robot, ["link2", "tool"], samples=1)
    assert result.frames == ("link2", "tool") and isinstance(result, AuditResult)


def test_progress_is_reported_per_frame():
    calls = []
    audit(
        cached_robot("rp_planar"), "all", samples=0, progress=lambda i, n, f: calls.append((i, n))
    )
    n = len(cached_robot("rp_planar").frame_names)
    assert calls == [(i, n) for i in range(n)]


# -- the audit catches a broken Jacobian ---------------------------------------------------------


def test_audit_fails_and_diagnoses_world_passed_off_as_local_world_aligned(monkeypatch):
    def broken(robot, q, frame=None):
        out = all_references(robot, q, frame)
        out["local_world_aligned"] = out["world"]
        return out

    monkeypatch.setattr(audit_module, "all_references", broken)
    result = audit(cached_robot("puma560"), samples=3, seed=0)
    assert not result.ok
    assert result.tolerances == {"screw_vs_pinocchio": 1e-9, "finite_difference_vs_pinocchio": 1e-6}
    assert result.passed == {"screw_vs_pinocchio": False, "finite_difference_vs_pinocchio": False}
    assert result.to_dict()["tolerances"] == result.tolerances
    assert result.per_reference["world"]["screw_vs_pinocchio"] <= 1e-9
    worst = result.worst["screw_vs_pinocchio"]
    assert worst.reference == "local_world_aligned"
    assert "this equals WORLD" in worst.diagnosis.text
    assert "not LOCAL_WORLD_ALIGNED" in worst.diagnosis.text
    # finite differences see the same mismatch, and say the same
    fd = result.worst["finite_difference_vs_pinocchio"]
    assert fd.reference == "local_world_aligned" and fd.diagnosis.convention == "world"


def test_one_pair_over_its_tolerance_fails_the_audit():
    result = audit(cached_robot("puma560"), samples=1, seed=0, fd_tol=0.0)
    assert result.tolerances == {"screw_vs_pinocchio": 1e-9, "finite_difference_vs_pinocchio": 0.0}
    assert result.passed == {"screw_vs_pinocchio": True, "finite_difference_vs_pinocchio": False}
    assert not result.ok and result.to_dict()["ok"] is False


def test_audit_fails_on_a_flipped_axis(monkeypatch):
    def broken(robot, q, frame=None):
        out = all_references(robot, q, frame)
        for J in out.values():
            J[:, 1] *= -1  # j2's axis points the other way in "Pinocchio"
        return out

    monkeypatch.setattr(audit_module, "all_references", broken)
    result = audit(cached_robot("puma560"), samples=2, seed=0)
    assert not result.ok
    for pair in PAIRS:
        w = result.worst[pair]
        assert w.joint == "j2"
        assert "axis of joint j2 flipped" in w.diagnosis.text


# -- reference conversions -----------------------------------------------------------------------


@pytest.mark.parametrize("name", ["puma560", "ur5", MIMIC])
def test_every_pinocchio_reference_converts_to_the_screw_construction(name):
    robot = cached_robot(name)
    q = robot.random_configuration(6)
    T = transform_frame_to_world(robot, q)
    S = screw_jacobian(robot, q)
    pins = all_references(robot, q)
    for ref in REFERENCES:
        np.testing.assert_allclose(to_screw(pins[ref], ref, T), S, atol=1e-12)
        np.testing.assert_allclose(from_screw(S, ref, T), pins[ref], atol=1e-12)
        for target in REFERENCES:
            np.testing.assert_allclose(
                convert_reference(pins[ref], ref, target, robot.transform_frame_to_world(q)),
                pins[target],
                atol=1e-12,
            )


def test_local_world_aligned_to_screw_by_hand():
    # planar_3r at (0, pi/2, 0): tool at p = (2, 2, 0); LWA (vx, vy) = [[-2, -2, -1], [2, 0, 0]],
    # wz = 1 for every joint. s = v - omega x p = v - (-p_y, p_x, 0) = v + (2, -2, 0)
    robot = cached_robot("planar_3r")
    q = [0, math.pi / 2, 0]
    lwa = np.zeros((6, 3))
    lwa[0], lwa[1], lwa[5] = [-2, -2, -1], [2, 0, 0], 1
    S = to_screw(lwa, "local_world_aligned", transform_frame_to_world(robot, q))
    expected = np.zeros((6, 3))
    expected[2] = 1
    expected[3], expected[4] = (
        [0, 0, 1],
        [0, -2, -2],
    )  # s_i = u_i x z: joints at (0,0), (2,0), (2,1)
    np.testing.assert_allclose(S, expected, atol=1e-15)


# -- diagnose: deliberately wrong matrices --------------------------------------------------------


@pytest.fixture(scope="module")
def puma():
    robot = cached_robot("puma560")
    q = robot.random_configuration(31)
    T = transform_frame_to_world(robot, q)
    S = screw_jacobian(robot, q)
    return robot, q, {ref: from_screw(S, ref, T) for ref in REFERENCES}


def test_diagnose_world_labelled_local_world_aligned(puma):
    robot, q, E = puma
    d = diagnose(E["local_world_aligned"], E["world"], robot, q, reference="local_world_aligned")
    assert not d.ok and d.convention == "world"
    assert "this equals WORLD, not LOCAL_WORLD_ALIGNED" in str(d)


@pytest.mark.parametrize(
    "claimed,actual",
    [("local", "local_world_aligned"), ("world", "local"), ("local_world_aligned", "local")],
)
def test_diagnose_names_the_reference_actually_given(puma, claimed, actual):
    robot, q, E = puma
    d = diagnose(E[claimed], E[actual], robot, q, reference=claimed)
    labels = {"world": "WORLD", "local": "LOCAL", "local_world_aligned": "LOCAL_WORLD_ALIGNED"}
    assert d.convention == actual
    assert f"this equals {labels[actual]}, not {labels[claimed]}" in d.text


def test_diagnose_row_ordering(puma):
    robot, q, E = puma
    d = diagnose(E["world"], twist_to_screw(E["world"]), robot, q, reference="world")
    assert d.convention == "ordering" and "(v; omega) vs (omega; s) ordering" in d.text
    d = diagnose(E["screw"], E["world"], robot, q, reference="screw")
    assert d.convention == "ordering" and "(v; omega) vs (omega; s)" in d.text
    d = diagnose(
        E["local_world_aligned"],
        twist_to_screw(E["local_world_aligned"]),
        robot,
        q,
        reference="local_world_aligned",
    )
    assert d.convention == "ordering"


def test_diagnose_flipped_axis_names_the_joint(puma):
    robot, q, E = puma
    bad = E["local_world_aligned"].copy()
    bad[:, 2] *= -1
    d = diagnose(E["local_world_aligned"], bad, robot, q, reference="local_world_aligned")
    assert d.columns == ("j3",) and d.joint == "j3"
    assert "axis of joint j3 flipped" in d.text


def test_diagnose_missing_and_swapped_and_scaled_columns(puma):
    robot, q, E = puma
    bad = E["world"].copy()
    bad[:, 4] = 0
    d = diagnose(E["world"], bad, robot, q, reference="world")
    assert d.columns == ("j5",) and "joint j5 is zero" in d.text
    bad = E["world"][:, [0, 2, 1, 3, 4, 5]]
    d = diagnose(E["world"], bad, robot, q, reference="world")
    assert set(d.columns) == {"j2", "j3"} and "joint order" in d.text
    bad = E["world"].copy()
    bad[:, 5] *= 2.5
    d = diagnose(E["world"], bad, robot, q, reference="world")
    assert "joint j6 is scaled by 2.5" in d.text


def test_diagnose_negated_moment(puma):
    robot, q, E = puma
    bad = E["screw"].copy()
    bad[3:] *= -1  # s = v x u instead of u x v
    d = diagnose(E["screw"], bad, robot, q, reference="screw")
    assert d.convention == "linear_sign" and "v x u instead of u x v" in d.text


def test_diagnose_agreement_and_rounding(puma):
    robot, q, E = puma
    d = diagnose(E["local"], E["local"] + 1e-12, robot, q, reference="local", tol=1e-9)
    assert d.ok and d.columns == () and "agrees" in d.text
    d = diagnose(E["local"], E["local"] + 1e-15, robot, q, reference="local", tol=0.0)
    assert not d.ok and "rounding" in d.text


def test_diagnose_transposed(puma):
    robot, q, E = puma
    d = diagnose(E["world"], E["world"].T, robot, q, reference="world")  # (6, 6): same shape
    assert d.convention == "transposed"
    planar = cached_robot("planar_3r")
    J = all_references(planar, [0.1, 0.2, 0.3])["world"]
    d = diagnose(J, J.T, planar, [0.1, 0.2, 0.3], reference="world")
    assert d.convention == "transposed" and "(3, 6)" in d.text
    with pytest.raises(InvalidArgument, match="shapes differ"):
        diagnose(E["world"], E["world"][:3], robot, q, reference="world")


def test_diagnose_velocity_of_another_point():
    # the Jacobian of link3 (its origin is joint j3) passed off as the tool's
    robot = cached_robot("planar_3r")
    q = [0.3, -0.7, 1.1]
    tool = all_references(robot, q, "tool")["local_world_aligned"]
    link3 = all_references(robot, q, "link3")["local_world_aligned"]
    d = diagnose(tool, link3, robot, q, "tool", reference="local_world_aligned")
    assert d.convention == "point"
    j3 = (2 * math.cos(0.3) + math.cos(-0.4), 2 * math.sin(0.3) + math.sin(-0.4), 0.0)
    assert f"({j3[0]:.4g}, {j3[1]:.4g}, 0)" in d.text


def test_diagnose_mimic_follower_missing_or_unscaled():
    robot = cached_robot(MIMIC)
    q = [0.4, -0.3, 0.02]
    T = transform_frame_to_world(robot, q)
    S = screw_jacobian(robot, q)
    follower = {s.name: s for s in joint_screws(robot, q)}["j3"].screw  # multiplier 0.5
    without = S.copy()
    without[:, 0] -= 0.5 * follower
    d = diagnose(
        from_screw(S, "world", T), from_screw(without, "world", T), robot, q, reference="world"
    )
    assert "mimic joint j3 (multiplier 0.5) is missing from the column of its leader j1" in d.text
    unscaled = S.copy()
    unscaled[:, 0] += 0.5 * follower  # counted with multiplier 1
    d = diagnose(S, unscaled, robot, q, reference="screw")
    assert "mimic multiplier 0.5 of joint j3 is not applied" in d.text


def test_audit_passes_on_a_planar_joint_with_axis_x(tmp_path):
    # issue 12, item 6: the joint moves in its frame's y-z plane (URDF); the screw construction
    # follows the specification and the Pinocchio model is built to match, so the audit passes
    # (before, both used the xy plane and the audit could not see the difference)
    from test_screws import planar_joint_urdf

    from robojac.cli import main

    path = tmp_path / "planar_x.urdf"
    path.write_text(planar_joint_urdf("1 0 0"))
    result = audit(str(path), "all", samples=3)
    assert result.ok, result.max_error
    assert main(["audit", str(path), "--all-frames", "--samples", "2"]) == 0
