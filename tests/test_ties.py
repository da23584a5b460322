"""Tie-breaks and sign conventions do not depend on the last bits of the numbers (issue 12,
item 8: on another machine the Puma's wrist null motion came out with the opposite sign)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robojac._ties import (
    canonical_sign,
    first_max_index,
    first_min_index,
    order_ascending,
    order_descending,
)
from robojac.propagation import _box_maximum, _ellipsoid
from robojac.singularity import analyse_jacobian, direction_words

S = 1 / math.sqrt(2)


def last_bits(x, rng, ulps: int = 4) -> np.ndarray:
    """``x`` with every entry moved by up to ``ulps`` units in the last place."""
    x = np.asarray(x, dtype=float)
    steps = rng.integers(-ulps, ulps + 1, size=x.shape)
    return x + steps * np.spacing(np.abs(x))


@pytest.mark.parametrize("seed", range(20))
def test_canonical_sign_is_stable_under_last_bit_changes(seed):
    rng = np.random.default_rng(seed)
    v = last_bits([0, 0, 0, S, 0, -S], rng)
    assert canonical_sign(v) == pytest.approx([0, 0, 0, S, 0, -S], abs=1e-15)
    assert canonical_sign(-v) == pytest.approx([0, 0, 0, S, 0, -S], abs=1e-15)


def test_canonical_sign_makes_a_clear_largest_entry_positive():
    assert canonical_sign([0.1, -0.9, 0.4]).tolist() == [-0.1, 0.9, -0.4]
    assert str(canonical_sign([-0.0, 1.0])[0]) == "0.0"  # no -0.0


def test_first_max_and_min_ignore_nan_and_handle_infinities():
    assert first_max_index([np.nan, 1.0, 3.0]) == 2
    assert first_min_index([np.nan, 1.0, 3.0]) == 1
    assert first_max_index([np.nan, np.nan]) == 0
    assert first_max_index([1.0, np.inf, 2.0, np.inf]) == 1
    assert first_min_index([1.0, -np.inf, 2.0]) == 1
    assert first_max_index([1e300, 2.0]) == 0


def test_first_max_and_min_take_the_first_of_near_ties():
    assert first_max_index([1.0, 2.0, 2.0 + 4e-16, 1.5]) == 1
    assert first_max_index([1.0, 2.0, 2.1]) == 2
    assert first_min_index([3.0, 1e-17, 0.0, 2.0], atol=1e-12) == 1
    assert first_min_index([3.0, 1e-3, 0.0, 2.0], atol=1e-12) == 2


@pytest.mark.parametrize("seed", range(10))
def test_orders_are_stable_under_last_bit_changes(seed):
    rng = np.random.default_rng(seed)
    v = last_bits([0.5, S, 0.1, S, 0.5, 0.9], rng)
    assert order_descending(v).tolist() == [5, 1, 3, 0, 4, 2]
    assert order_ascending(v).tolist() == [2, 0, 4, 1, 3, 5]


def test_order_puts_nan_last_and_keeps_clear_orders():
    assert order_ascending([np.nan, 0.3, 0.1]).tolist() == [2, 1, 0]
    assert order_descending([0.1, 0.3, 0.2]).tolist() == [1, 2, 0]


@pytest.mark.parametrize("seed", range(20))
def test_puma_like_wrist_null_motion_keeps_its_sign(seed):
    # The Puma 560 at zero (wrist singular): axes 4 and 6 coaxial, so the null motion is
    # (j4, j6) = (1, -1) / sqrt(2); the two entries are equal in exact arithmetic.
    from conftest import cached_robot

    from robojac.jacobian import jacobian

    J = jacobian(cached_robot("puma560"), [0] * 6, None, "local_world_aligned")
    rng = np.random.default_rng(seed)
    Jp = last_bits(J, rng)
    r = analyse_jacobian(Jp, joint_names=[f"j{i}" for i in range(1, 7)])
    (m,) = r.null_space
    assert m.vector == pytest.approx([0, 0, 0, S, 0, -S], abs=1e-9)
    assert m.text.startswith("j4 +0.707, j6 -0.707")


@pytest.mark.parametrize("seed", range(10))
def test_direction_words_keep_their_order_and_signs(seed):
    rng = np.random.default_rng(seed)
    labels = ("vx", "vy", "vz", "wx", "wy", "wz")
    v = last_bits([S, 0, 0, 0, 0, -S], rng)
    assert direction_words(canonical_sign(v), labels) == "no motion along (0.71 vx - 0.71 wz)"
    assert direction_words(canonical_sign(-v), labels) == "no motion along (0.71 vx - 0.71 wz)"


@pytest.mark.parametrize("seed", range(10))
def test_error_ellipsoid_axes_keep_their_signs(seed):
    # an isotropic-in-plane covariance rotated by 45 degrees: principal axes with tied
    # components
    rng = np.random.default_rng(seed)
    R = np.array([[S, -S, 0], [S, S, 0], [0, 0, 1]])
    C = R @ np.diag([4.0, 1.0, 0.0]) @ R.T
    e = _ellipsoid(last_bits(C, rng))
    assert e.semi_axes == pytest.approx([2, 1, 0], abs=1e-7)
    assert e.axes[:, 0] == pytest.approx([S, S, 0], abs=1e-9)
    assert e.axes[:, 1] == pytest.approx([S, -S, 0], abs=1e-9)


@pytest.mark.parametrize("seed", range(10))
def test_worst_box_vertex_is_the_first_of_tied_vertices(seed):
    # |A x| over the box |x_j| <= 1 with A = [1, 1]: vertices (1, 1) and (1, -1) give 2 and 0,
    # and with A = [[1, 0], [0, 1]] every vertex ties at sqrt(2): the first one is reported
    rng = np.random.default_rng(seed)
    value, vertex, exact = _box_maximum(last_bits(np.eye(2), rng), np.ones(2))
    assert exact and value == pytest.approx(math.sqrt(2))
    assert vertex.tolist() == [1.0, 1.0]


def test_regress_names_the_first_of_samples_that_moved_equally():
    # a 1 mm typo in the elbow origin of planar_3r moves link2 by exactly 1 mm at every
    # configuration (the offset turns with link1); the computed displacements differ only by
    # rounding, so the first sample (the zero configuration) is named
    from robojac.model import ROBOTS_DIR
    from robojac.regress import diff_robots

    edited = (ROBOTS_DIR / "planar_3r.urdf").read_text().replace('xyz="2 0 0"', 'xyz="2.001 0 0"')
    diff = diff_robots("planar_3r", edited)
    moved = {f.frame: f for f in diff.frames}
    assert moved["link2"].displacement == pytest.approx(1e-3, abs=1e-9)
    assert moved["link2"].sample == 0
