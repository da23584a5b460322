"""Workspace sweeps (robojac.sweep): the batched numbers equal a per-configuration loop's,
the Gram route to the singular values is as accurate as stated, exercise 6.1's singular tori
come out of a sweep refined by a root finder, workers and progress, files and errors."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from conftest import CONTINUOUS, MIMIC, cached_robot
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from robojac.exceptions import FrameNotFound, InvalidArgument, InvalidConfiguration
from robojac.jacobian import jacobian
from robojac.sweep import (
    batch_singular_values,
    pinocchio_configurations,
    sweep,
    write_sweep,
)

RTOL = 1e-9  # the stated agreement with LAPACK's SVD, relative to each singular value ...
ATOL = 1e-13  # ... or, for values that are rounding noise at a singularity, to sigma_max


def loop_reference(robot, Q, reference="local_world_aligned"):
    """What users write by hand: jacobian() then np.linalg.svd, one configuration at a time."""
    s = np.array(
        [np.linalg.svd(jacobian(robot, q, reference=reference), compute_uv=False) for q in Q]
    )
    P = np.array([robot.frame_position(q) for q in Q])
    return s, P


def assert_singular_values_close(s, s_ref):
    tol = RTOL * s_ref + ATOL * s_ref[:, :1]
    bad = np.abs(s - s_ref) > tol
    assert not bad.any(), (
        f"{bad.sum()} singular values differ; worst relative "
        f"{np.max(np.abs(s - s_ref) / np.maximum(s_ref, 1e-300)):.2e}"
    )


# -- the batched numbers equal the per-configuration loop's -------------------------------------


@pytest.mark.parametrize("name", ["ur5", "panda", "puma560", "planar_3r", CONTINUOUS, MIMIC])
def test_sweep_equals_per_configuration_loop(name):
    robot = cached_robot(name)
    res = sweep(robot, samples=400, seed=3)
    s_ref, P_ref = loop_reference(robot, res.q)
    assert res.singular_values.shape == s_ref.shape
    assert_singular_values_close(res.singular_values, s_ref)
    np.testing.assert_allclose(res.positions, P_ref, atol=1e-12)
    np.testing.assert_allclose(res.manipulability, np.prod(s_ref, axis=1), rtol=RTOL, atol=1e-300)
    finite = s_ref[:, -1] > 1e-6 * s_ref[:, 0]
    np.testing.assert_allclose(
        res.condition_number[finite], s_ref[finite, 0] / s_ref[finite, -1], rtol=RTOL
    )


def test_sweep_equals_loop_at_and_near_singularities():
    # the zero configuration of the ur5 is singular; tiny steps away are very ill-conditioned,
    # where the plain Gram route would lose digits and the SVD refinement must take over
    robot = cached_robot("ur5")
    rng = np.random.default_rng(5)
    Q = np.vstack([np.zeros(6), 1e-4 * rng.normal(size=(20, 6)), 1e-7 * rng.normal(size=(20, 6))])
    res = sweep(robot, configurations=Q)
    s_ref, _ = loop_reference(robot, Q)
    assert_singular_values_close(res.singular_values, s_ref)
    assert res.refined[0] and res.refined.mean() > 0.5
    assert res.condition_number[0] > 1e12 or math.isinf(res.condition_number[0])


def test_gram_route_alone_is_not_accurate_enough_near_singularities():
    # why the refinement exists (and proof that the comparison above can fail)
    robot = cached_robot("ur5")
    Q = 1e-5 * np.random.default_rng(6).normal(size=(20, 6))
    gram_only = sweep(robot, configurations=Q, accuracy=math.inf)
    s_ref, _ = loop_reference(robot, Q)
    rel = np.abs(gram_only.singular_values - s_ref) / s_ref
    assert rel.max() > RTOL
    assert not gram_only.refined.any()


def test_reference_world_and_screw_have_the_same_singular_values():
    robot = cached_robot("puma560")
    world = sweep(robot, samples=200, seed=1, reference="world")
    screw = sweep(robot, samples=200, seed=1, reference="screw")
    s_ref, _ = loop_reference(robot, world.q, reference="world")
    assert_singular_values_close(world.singular_values, s_ref)
    assert_singular_values_close(screw.singular_values, s_ref)  # rows permuted, same values


def test_reference_is_reported_canonical():
    robot = cached_robot("planar_3r")
    res = sweep(robot, configurations=[[0, 0.3, 0]], reference="Local-World-Aligned")
    assert res.reference == "local_world_aligned"
    assert sweep(robot, configurations=[[0, 0.3, 0]], reference="SCREW").reference == "screw"


def test_task_axes_select_rows():
    robot = cached_robot("planar_3r")
    res = sweep(robot, configurations=[[0, 0, 0], [0, math.pi / 2, 0]], axes="x,y")
    assert res.rows == ("vx", "vy")
    assert res.singular_values.shape == (2, 2)
    # section 6.2: home has rank 1 in (x, y); (0, pi/2, 0) rank 2
    assert res.singular_values[0, 1] < 1e-12
    assert res.singular_values[1, 1] > 0.5
    full = sweep(robot, configurations=[[0.3, 0.2, -0.4]], axes="x,y,rz", keep_jacobians=True)
    np.testing.assert_allclose(
        full.jacobians[0], jacobian(robot, [0.3, 0.2, -0.4])[[0, 1, 5]], atol=1e-15
    )


@settings(max_examples=30, deadline=None)
@given(
    m=st.integers(1, 7),
    n=st.integers(1, 9),
    log_kappa=st.floats(0, 12),
    seed=st.integers(0, 2**32 - 1),
)
def test_batch_singular_values_match_lapack_svd(m, n, log_kappa, seed):
    rng = np.random.default_rng(seed)
    k = min(m, n)
    U, _ = np.linalg.qr(rng.normal(size=(8, m, m)))
    V, _ = np.linalg.qr(rng.normal(size=(8, n, n)))
    sv = np.logspace(0, -log_kappa, k) * rng.uniform(0.1, 10, size=(8, 1))
    S = np.zeros((8, m, n))
    S[:, np.arange(k), np.arange(k)] = sv
    A = U @ S @ V
    s, refined = batch_singular_values(A)
    s_ref = np.linalg.svd(A, compute_uv=False)
    assert_singular_values_close(s, s_ref)
    assert refined.shape == (8,)


def test_batch_singular_values_rejects_non_stacks():
    with pytest.raises(InvalidArgument, match=r"\(N, m, n\)"):
        batch_singular_values(np.eye(3))


# -- exercise 6.1: the singular tori ------------------------------------------------------------


def torus_det(robot, t1, t2):
    return lambda t3: float(np.linalg.det(jacobian(robot, [t1, t2, t3])[:3]))


def refine_singular(robot, q):
    """From a nearly singular configuration, the root of det J (3x3 position Jacobian) along
    theta3 (brentq on the nearest bracket with a sign change)."""
    f = torus_det(robot, q[0], q[1])
    for h in (0.02, 0.05, 0.1, 0.2, 0.4):
        a, b = q[2] - h, q[2] + h
        if f(a) * f(b) < 0:
            t3 = brentq(f, a, b, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)
            return np.array([q[0], q[1], t3])
    raise AssertionError(f"no sign change of det J near {q}")


@pytest.mark.parametrize("name, l1", [("torus_3r", 3.0), ("torus_3r_short", 1.0)])
def test_exercise_6_1_singular_configurations_lie_on_the_tori(name, l1):
    l2, l3 = 1.5, 1.0
    robot = cached_robot(name)
    res = sweep(robot, samples=4000, seed=7, axes="x,y,z", keep_jacobians=True)
    det = np.linalg.det(res.jacobians)
    # a square Jacobian's manipulability is |det J|
    np.testing.assert_allclose(res.manipulability, np.abs(det), rtol=1e-9, atol=1e-15)
    candidates = res.q[np.argsort(np.abs(det))[:16]]  # the sweep's most singular samples
    roots = np.array([refine_singular(robot, q) for q in candidates])
    # the refined configurations are singular by the sweep's own measure
    again = sweep(robot, configurations=roots, axes="x,y,z")
    assert np.all(again.sigma_min < 1e-12 * again.singular_values[:, 0])
    tori, axis = 0, 0
    for q, P in zip(roots, again.positions):
        x, y, z = P
        if math.hypot(x, y) < 1e-9:  # exercise 6.1(v): the j1 axis (only when l1 < l2 + l3)
            assert l1 < l2 + l3
            axis += 1
            continue
        # the radius carries the sign of rho = l1 + l2 c2 + l3 c23 (robots/README.md): it is
        # negative when P is beyond the j1 axis, possible only when l1 < l2 + l3
        rho = x * math.cos(q[0]) + y * math.sin(q[0])
        assert abs(abs(rho) - math.hypot(x, y)) < 1e-12
        residual = min(abs((rho - l1) ** 2 + z**2 - (l2 + sgn * l3) ** 2) for sgn in (1, -1))
        assert residual < 1e-9, (name, q, P, residual)
        tori += 1
    assert tori > 0
    if l1 > l2 + l3:
        # exercise 6.1(iii): all on the hollow tori, both the outer (t3 = 0) and inner (t3 = pi)
        assert axis == 0
        t3 = np.abs(np.angle(np.exp(1j * roots[:, 2])))
        assert np.any(t3 < 1e-9) and np.any(np.abs(t3 - math.pi) < 1e-9)
    else:
        assert axis > 0  # exercise 6.1(v): the sweep also finds the j1-axis singularities


def test_exercise_6_1_unsigned_radius_fails_beyond_the_j1_axis():
    # the README's sign subtlety: with l1 < l2 + l3, a torus singularity whose P lies beyond the
    # j1 axis (rho < 0) is on the torus only with the signed radius
    robot = cached_robot("torus_3r_short")
    l1, l2, l3 = 1.0, 1.5, 1.0
    q = refine_singular(robot, np.array([0.4, 2.6, 0.01]))
    x, y, z = robot.frame_position(q)
    rho = x * math.cos(q[0]) + y * math.sin(q[0])
    assert rho < 0
    assert abs((rho - l1) ** 2 + z**2 - (l2 + l3) ** 2) < 1e-9
    assert abs((math.hypot(x, y) - l1) ** 2 + z**2 - (l2 + l3) ** 2) > 1e-2


# -- sampling, Pinocchio q, workers, progress -----------------------------------------------------


def test_same_seed_same_configurations_within_limits():
    robot = cached_robot("panda")
    a = sweep(robot, samples=300, seed=11)
    b = sweep(robot, samples=300, seed=11)
    c = sweep(robot, samples=300, seed=12)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.singular_values, b.singular_values)
    assert not np.array_equal(a.q, c.q)
    assert np.all(a.q >= robot.lower) and np.all(a.q <= robot.upper)
    assert a.seed == 11 and a.samples == 300
    with pytest.raises(ValueError):
        a.q[0, 0] = 1.0  # results are read-only


@pytest.mark.parametrize("name, floating", [(CONTINUOUS, False), (MIMIC, False), ("ur5", True)])
def test_vectorised_pinocchio_q_matches_to_pinocchio(name, floating):
    robot = cached_robot(name, floating)
    Q = robot.random_configurations(50, 2)
    QP = pinocchio_configurations(robot, Q)
    ref = np.array([robot.to_pinocchio(q) for q in Q])
    if floating:  # a quaternion and its negative are the same rotation
        same = np.all(np.isclose(QP[:, 3:7], ref[:, 3:7], atol=1e-12), axis=1)
        flipped = np.all(np.isclose(QP[:, 3:7], -ref[:, 3:7], atol=1e-12), axis=1)
        assert np.all(same | flipped)
        QP, ref = QP[:, [0, 1, 2, *range(7, robot.nq)]], ref[:, [0, 1, 2, *range(7, robot.nq)]]
    np.testing.assert_allclose(QP, ref, atol=1e-12)


def test_floating_base_sweep_equals_loop():
    robot = cached_robot("ur5", True)
    res = sweep(robot, samples=100, seed=4)
    s_ref, P_ref = loop_reference(robot, res.q)
    assert_singular_values_close(res.singular_values, s_ref)
    np.testing.assert_allclose(res.positions, P_ref, atol=1e-12)


def test_workers_give_the_same_numbers():
    robot = cached_robot("ur5")
    n = 9000  # more than two blocks, so the pool is used
    one = sweep(robot, samples=n, seed=2)
    two = sweep(robot, samples=n, seed=2, workers=2)
    np.testing.assert_array_equal(one.q, two.q)
    np.testing.assert_allclose(two.singular_values, one.singular_values, rtol=1e-14, atol=1e-300)
    np.testing.assert_array_equal(one.positions, two.positions)
    assert (one.workers, two.workers) == (1, 2)
    assert sweep(robot, samples=100, workers=4).workers == 1  # one block: no pool


def test_progress_callback_and_bar(capsys):
    robot = cached_robot("puma560")
    seen = []
    sweep(robot, samples=10_000, seed=0, progress=lambda done, total: seen.append((done, total)))
    assert seen[-1] == (10_000, 10_000)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen) and len(seen) >= 3
    sweep(robot, samples=100, progress=False)
    assert capsys.readouterr().err == ""
    sweep(robot, samples=100, progress=True)
    err = capsys.readouterr().err
    assert "100%" in err and "100/100" in err and err.endswith("\n")  # tqdm's bar
    assert "q/s" in err  # with the rate


# -- summary, files, errors -----------------------------------------------------------------


def test_summary_most_singular_and_near_fraction():
    robot = cached_robot("ur5")
    res = sweep(robot, samples=2000, seed=9, near_singular=0.05)
    summary = res.summary(top=4)
    inv = res.singular_values[:, -1] / res.singular_values[:, 0]
    assert summary.near_singular_fraction == pytest.approx(np.mean(inv < 0.05))
    assert summary.near_singular_count == int(np.sum(inv < 0.05))
    worst = [s.inverse_condition for s in summary.most_singular]
    assert worst == sorted(worst) and worst[0] == pytest.approx(inv.min())
    assert summary.most_singular[0].q.tolist() == res.q[np.argmin(inv)].tolist()
    assert summary.manipulability.min == pytest.approx(res.manipulability.min())
    assert summary.manipulability.median == pytest.approx(np.median(res.manipulability))
    d = json.loads(json.dumps(res.to_dict()))
    assert {"samples", "manipulability", "condition_number", "most_singular"} <= set(d)
    assert d["near_singular_threshold"] == 0.05
    assert len(d["most_singular"]) == 5


@pytest.mark.filterwarnings("error")
def test_exactly_singular_everywhere():
    # the base link does not move: J = 0, all singular values 0, condition number inf
    robot = cached_robot("ur5")
    res = sweep(robot, samples=50, seed=0, frame="base_link")
    assert np.all(res.singular_values == 0) and np.all(res.manipulability == 0)
    assert np.all(np.isinf(res.condition_number)) and np.all(res.inverse_condition == 0)
    summary = res.summary()
    assert summary.near_singular_fraction == 1.0
    assert summary.condition_number.median == math.inf
    assert json.loads(json.dumps(res.to_dict(), allow_nan=True))["samples"] == 50


def test_write_sweep_files(tmp_path):
    robot = cached_robot("planar_3r")
    res = sweep(robot, samples=500, seed=1)
    files = write_sweep(res, tmp_path / "out")
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(
        ["sweep.npz", "sweep.json", "workspace.png", "manipulability.png"]
    )
    with np.load(files["npz"]) as npz:
        np.testing.assert_array_equal(npz["q"], res.q)
        np.testing.assert_array_equal(npz["singular_values"], res.singular_values)
        assert npz["positions"].shape == (500, 3)
    assert json.loads(files["json"].read_text())["samples"] == 500
    for kind in ("workspace", "histogram"):
        assert files[kind].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_errors_name_the_culprit():
    robot = cached_robot("ur5")
    with pytest.raises(InvalidArgument, match="samples"):
        sweep(robot, samples=0)
    with pytest.raises(InvalidArgument, match="workers"):
        sweep(robot, samples=10, workers=0)
    with pytest.raises(FrameNotFound, match="no_such"):
        sweep(robot, samples=10, frame="no_such")
    with pytest.raises(InvalidConfiguration, match=r"\(N, 6\)"):
        sweep(robot, configurations=np.zeros((3, 5)))
    with pytest.raises(InvalidConfiguration, match="not finite"):
        sweep(robot, configurations=[[0, 0, np.nan, 0, 0, 0]])
    with pytest.raises(InvalidArgument, match="axis"):
        sweep(robot, samples=10, axes="x,q")


def test_summary_text_shows_rounding_zeros_as_zero():
    # the Puma at zero is exactly wrist singular: its sigma_min is ~1e-18 (rounding), so the
    # text shows 0 (and an infinite condition number) while the JSON keeps the raw numbers
    from robojac.cli.sweep import format_summary

    robot = cached_robot("puma560")
    Q = np.vstack([np.zeros(6), robot.random_configurations(20, 0)])
    summary = sweep(robot, configurations=Q, progress=False).summary()
    assert 0 <= summary.sigma_min.min < 1e-12 * summary.sigma_max.max
    text = format_summary(summary)
    assert not re.search(r"\de-(1[3-9]|[2-9]\d)\b", text), text
    cond = next(line for line in text.splitlines() if line.startswith("condition number"))
    assert cond.split()[-2] == "inf"  # the max
    assert summary.to_dict()["sigma_min"]["min"] == summary.sigma_min.min
