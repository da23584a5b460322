"""The compiled kernel of :mod:`robojac.ik`: lm / dls for serial chains, in numba.

Imported by ``robojac.ik`` on first use of the compiled path (numba is a dependency; its import
and the machine code of a batch cost ~0.3 s a process, see :func:`load`). Every function works
in user joint positions theta (dof,) and reproduces, operation for operation (products and sums
may fuse into multiply-adds), ``robojac.ik.damped._descend`` with the residual and Jacobian of
``robojac.ik.problem._Problem.evaluate``, and with the same rules: those of
:mod:`robojac.ik.damped`, compiled from there (:data:`RULES_SHA256`):

* the forward kinematics and the ``local_world_aligned`` Jacobian of one frame are built from
  Pinocchio's own joint placements and axes (:func:`pack_chain`), revolute (and continuous)
  joints as ``R <- R Rp Rot(axis, q)``, prismatic joints as ``p <- p + (R axis) q``, mimic
  followers through ``q = multiplier * theta[leader] + offset`` with the multiplier in the
  leader's Jacobian column; tested against Pinocchio to 1e-12 (``tests/test_ik.py``);
* ``f = (p - p*, log3(R R*^T))`` and the rotation rows ``Jl^-1(f_rot) omega``;
* the damped system ``(J J^T + damping I) y = f`` (m <= 6) by a Cholesky (L D L^T)
  factorisation written out here, the step ``h = J^T y``, the joint-limit freeze and clip, the
  gain ratio, the plateau and stall rules;
* the target check, the start and the independent check's error arithmetic of a single solve
  (:func:`solve_pose`, :func:`pose_check`: the rules of ``robojac.ik.targets`` and
  ``robojac.ik.check``, compiled from there), on views without reference counts
  (:func:`_borrowed`).

Functions are compiled with ``cache=True`` (numba writes the machine code next to this file in
``__pycache__``, or where ``NUMBA_CACHE_DIR`` says), so a machine pays the compilation once;
:func:`load` loads (or compiles) the entry points, all of them (``python -m robojac.ik._numba``:
what ``scripts/run`` and ``scripts/test`` run once after installing) or, as the solvers ask,
each on its first use, saying so on stderr when that takes over a second.

Reason codes returned: 0 converged, 1 stalled, 2 iteration budget spent.
"""

from __future__ import annotations

import math
import sys
import threading
import time
from typing import Any

import numba
import numpy as np
from numba import njit, prange
from numba.core import types
from numba.core.errors import TypingError
from numba.core.runtime import rtsys
from numba.extending import intrinsic, overload

from robojac.ik import check as _check
from robojac.ik import damped as _rules
from robojac.ik import targets as _targets

CONVERGED, STALLED, BUDGET = 0, 1, 2

# no nogil: a single solve reuses its kernel's workspace, so two threads must not run it at once
# (the batches' parallel code releases the GIL while its threads run: see _parallel).
# fastmath "contract" only: a * b + c may become one fused multiply-add (one rounding instead of
# two: ~7 % faster, as accurate or more); no reassociation, NaN and inf keep their meaning.
_JIT = {"cache": True, "error_model": "numpy", "fastmath": {"contract"}}


# --------------------------------------------------------------------------------------------
# Borrowed views: arrays without a reference count
#
# numba counts references on every array it passes, views included: each view of the workspace
# handed to an inlined step costs an atomic increment and decrement, and those were ~45 % of a
# UR5 iteration (perf: 870 -> 460 ns an iteration without them, the same iterates). The kernel
# works on views of its arguments that carry no reference count (``numba.carray`` of the data
# pointer, as for foreign memory). Rule: a function borrows only its own arguments, in a compiled
# function that is called, not inlined (``_descend``, the entry points; ``_unpack`` and ``_carve``
# are inlined into those): the caller holds the arguments for the whole call, so the views never
# outlive their memory. Never borrow an array the same function allocates (numba frees it after
# its last named use).


@intrinsic
def _data_pointer(typingctx, a):
    """The pointer to an array's first element."""
    sig = types.CPointer(a.dtype)(a)

    def codegen(context, builder, signature, args):
        return context.make_array(signature.args[0])(context, builder, args[0]).data

    return sig, codegen


def _borrowed(a):
    """A view of the C-contiguous array ``a`` (of the caller's, alive while the view is used)
    that numba does not reference-count (``a`` itself when it is not C-contiguous); compiled
    code only."""
    raise NotImplementedError("robojac.ik._numba._borrowed runs in compiled code only")


@overload(_borrowed, inline="always", jit_options=_JIT)
def _borrowed_impl(a):
    if not isinstance(a, types.Array):
        raise TypingError(f"_borrowed takes an array, not {a}")
    if a.layout != "C":

        def same(a):
            return a

        return same

    def impl(a):
        return numba.carray(_data_pointer(a), a.shape)

    return impl


# --------------------------------------------------------------------------------------------
# Packing a chain (plain Python, once per robot and frame)


_HEAD = 3  # model header: n, dof, has_clipped
_CHAIN_COLS = 20  # axis (3), placement rotation (9), translation (3), mul, off, kind, column,
# placement rotation is the identity (1.0)


def pack_model(
    steps: list,
    frame_rotation: np.ndarray,
    frame_translation: np.ndarray,
    limits: np.ndarray,
    has_clipped: bool,
) -> np.ndarray:
    """The chain of ``robojac.ik.kernel._ChainKinematics`` and the limits as one float64 array
    (every array argument costs numba an unboxing per call).

    Layout: header (3: n joints, dof, has_clipped), the frame's placement in its joint
    (rotation (9, row-major), translation (3)), limits (4, dof: lower, upper, clip lower, clip
    upper), then one row of 20 per joint: axis (3), joint placement rotation (9, row-major) and
    translation (3), mimic multiplier and offset, kind (0 revolute about any axis, 1 prismatic,
    2, 3, 4 revolute about x, y, z (the unit axis)), user column, 1.0 when the placement
    rotation is exactly the identity.
    """
    n, dof = len(steps), limits.shape[1]
    head = [n, dof, float(has_clipped)]
    chain = np.zeros((n, _CHAIN_COLS))
    for k, (kind, axis, letter, _K, _K2, Rp, tp, col, mul, off) in enumerate(steps):
        chain[k, 0:3] = axis
        chain[k, 3:12] = np.asarray(Rp).reshape(9)
        chain[k, 12:15] = tp
        code = 1.0 if kind == "P" else {"X": 2.0, "Y": 3.0, "Z": 4.0}.get(letter, 0.0)
        chain[k, 15:20] = (mul, off, code, col, float(np.array_equal(Rp, np.eye(3))))
    return np.concatenate(
        [
            np.array(head, dtype=float),
            np.asarray(frame_rotation, dtype=float).reshape(9),
            np.asarray(frame_translation, dtype=float),
            np.asarray(limits, dtype=float).reshape(-1),
            chain.reshape(-1),
        ]
    )


@njit(inline="always", **_JIT)
def _unpack(mf):
    """-> (n, dof, chain (n, 20), frame_f (12,), limits (4, dof)) views into a packed model
    (borrowed: the caller keeps mf alive)."""
    mf = _borrowed(mf)
    n = int(mf[0])
    dof = int(mf[1])
    o = _HEAD
    frame_f = mf[o : o + 12]
    o += 12
    limits = mf[o : o + 4 * dof].reshape((4, dof))
    o += 4 * dof
    chain = mf[o : o + _CHAIN_COLS * n].reshape((n, _CHAIN_COLS))
    return n, dof, chain, frame_f, limits


# --------------------------------------------------------------------------------------------
# Kinematics

# sin and cos on [-pi/4, pi/4] (Cephes, sin.c: relative error below 2.2e-16 there) after a
# reduction by multiples of pi/2 in three parts (exact products for |n| < 2^29)
_SIN = (
    1.58962301576546568060e-10, -2.50507477628578072866e-8, 2.75573136213857245213e-6,
    -1.98412698295895385996e-4, 8.33333333332211858878e-3, -1.66666666666666307295e-1,
)  # fmt: skip
_COS = (
    -1.13585365213876817300e-11, 2.08757008419747316778e-9, -2.75573141792967388112e-7,
    2.48015872888517045348e-5, -1.38888888888730564116e-3, 4.16666666666665929218e-2,
)  # fmt: skip
_PIO2_1, _PIO2_2, _PIO2_3 = (
    2 * 7.85398125648498535156e-1,
    2 * 3.77489470793079817668e-8,
    2 * 2.69515142907905952645e-15,
)


@njit(inline="always", **_JIT)
def _sincos(x):
    """(sin x, cos x), both from one range reduction and two short polynomials with no branch
    on the quadrant: ~3x faster than math.sin and math.cos in the kinematics (a joint's two
    library calls were ~45 % of a UR5 evaluation); within 3e-16 of them for |x| < 1e12
    (tested), beyond 1e15 they themselves answer (the reduction's n would overflow an int64
    near 1e19). NaN and inf give NaN."""
    if not abs(x) < 1e15:
        if not math.isfinite(x):
            return math.nan, math.nan
        return math.sin(x), math.cos(x)
    n = math.floor(x * (2.0 / math.pi) + 0.5)
    z = ((x - n * _PIO2_1) - n * _PIO2_2) - n * _PIO2_3  # |z| <= pi/4
    zz = z * z
    ps = ((((_SIN[0] * zz + _SIN[1]) * zz + _SIN[2]) * zz + _SIN[3]) * zz + _SIN[4]) * zz
    sp = z + z * zz * (ps + _SIN[5])
    pc = ((((_COS[0] * zz + _COS[1]) * zz + _COS[2]) * zz + _COS[3]) * zz + _COS[4]) * zz
    cp = 1.0 - 0.5 * zz + zz * zz * (pc + _COS[5])
    q = int(n) & 3
    a = cp if q & 1 else sp
    b = sp if q & 1 else cp
    return (-a if q & 2 else a), (-b if (q + 1) & 2 else b)


@njit(**_JIT)
def sincos(x):
    """(sin x, cos x) of :func:`_sincos` (for tests)."""
    return _sincos(x)


@njit(inline="always", **_JIT)
def _kinematics(theta, chain_f, frame_f, p_f, R_f, J6, pj, wj, sc):
    """Frame position p_f (3,), rotation R_f (3, 3) and Jacobian J6 (6, dof) rows (v; omega),
    ``local_world_aligned``, at user joint positions theta. pj, wj (n, 3), sc (n, 2): scratch
    (joint origins and axes; sines and cosines); the running pose lives in scalars, which stay
    in registers."""
    n = chain_f.shape[0]
    for k in range(n):  # first, apart from the chain's serial products: they overlap
        q = chain_f[k, 15] * theta[int(chain_f[k, 18])] + chain_f[k, 16]
        sc[k, 0], sc[k, 1] = _sincos(q)
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    px, py, pz = 0.0, 0.0, 0.0
    for k in range(n):
        # p <- p + R tp ; T <- R Rp
        tx, ty, tz = chain_f[k, 12], chain_f[k, 13], chain_f[k, 14]
        px += r00 * tx + r01 * ty + r02 * tz
        py += r10 * tx + r11 * ty + r12 * tz
        pz += r20 * tx + r21 * ty + r22 * tz
        if chain_f[k, 19] != 0.0:  # the placement does not rotate (T = R)
            t00, t01, t02 = r00, r01, r02
            t10, t11, t12 = r10, r11, r12
            t20, t21, t22 = r20, r21, r22
        else:
            b00, b01, b02 = chain_f[k, 3], chain_f[k, 4], chain_f[k, 5]
            b10, b11, b12 = chain_f[k, 6], chain_f[k, 7], chain_f[k, 8]
            b20, b21, b22 = chain_f[k, 9], chain_f[k, 10], chain_f[k, 11]
            t00 = r00 * b00 + r01 * b10 + r02 * b20
            t01 = r00 * b01 + r01 * b11 + r02 * b21
            t02 = r00 * b02 + r01 * b12 + r02 * b22
            t10 = r10 * b00 + r11 * b10 + r12 * b20
            t11 = r10 * b01 + r11 * b11 + r12 * b21
            t12 = r10 * b02 + r11 * b12 + r12 * b22
            t20 = r20 * b00 + r21 * b10 + r22 * b20
            t21 = r20 * b01 + r21 * b11 + r22 * b21
            t22 = r20 * b02 + r21 * b12 + r22 * b22
        kind = chain_f[k, 17]
        s, c = sc[k, 0], sc[k, 1]  # (unused by a prismatic joint)
        # w = T axis, the same before and after the joint's own rotation (for an axis x, y or z
        # a column of T); then R <- T Rot(axis, q), or for a prismatic joint p <- p + w q
        if kind == 4.0:  # about z: columns 0 and 1 of T turn
            wx, wy, wz = t02, t12, t22
            r00, r01, r02 = c * t00 + s * t01, c * t01 - s * t00, t02
            r10, r11, r12 = c * t10 + s * t11, c * t11 - s * t10, t12
            r20, r21, r22 = c * t20 + s * t21, c * t21 - s * t20, t22
        elif kind == 2.0:  # about x: columns 1 and 2
            wx, wy, wz = t00, t10, t20
            r00, r01, r02 = t00, c * t01 + s * t02, c * t02 - s * t01
            r10, r11, r12 = t10, c * t11 + s * t12, c * t12 - s * t11
            r20, r21, r22 = t20, c * t21 + s * t22, c * t22 - s * t21
        elif kind == 3.0:  # about y: columns 2 and 0
            wx, wy, wz = t01, t11, t21
            r00, r01, r02 = c * t00 - s * t02, t01, c * t02 + s * t00
            r10, r11, r12 = c * t10 - s * t12, t11, c * t12 + s * t10
            r20, r21, r22 = c * t20 - s * t22, t21, c * t22 + s * t20
        else:
            ax, ay, az = chain_f[k, 0], chain_f[k, 1], chain_f[k, 2]
            wx = t00 * ax + t01 * ay + t02 * az
            wy = t10 * ax + t11 * ay + t12 * az
            wz = t20 * ax + t21 * ay + t22 * az
            if kind == 0.0:  # about any axis: Rot = c I + s [a] + (1 - c) a a^T
                t = 1.0 - c
                m00, m01, m02 = c + t * ax * ax, t * ax * ay - s * az, t * ax * az + s * ay
                m10, m11, m12 = t * ay * ax + s * az, c + t * ay * ay, t * ay * az - s * ax
                m20, m21, m22 = t * az * ax - s * ay, t * az * ay + s * ax, c + t * az * az
                r00 = t00 * m00 + t01 * m10 + t02 * m20
                r01 = t00 * m01 + t01 * m11 + t02 * m21
                r02 = t00 * m02 + t01 * m12 + t02 * m22
                r10 = t10 * m00 + t11 * m10 + t12 * m20
                r11 = t10 * m01 + t11 * m11 + t12 * m21
                r12 = t10 * m02 + t11 * m12 + t12 * m22
                r20 = t20 * m00 + t21 * m10 + t22 * m20
                r21 = t20 * m01 + t21 * m11 + t22 * m21
                r22 = t20 * m02 + t21 * m12 + t22 * m22
            else:  # prismatic
                r00, r01, r02 = t00, t01, t02
                r10, r11, r12 = t10, t11, t12
                r20, r21, r22 = t20, t21, t22
                q = chain_f[k, 15] * theta[int(chain_f[k, 18])] + chain_f[k, 16]
                px += wx * q
                py += wy * q
                pz += wz * q
        wj[k, 0], wj[k, 1], wj[k, 2] = wx, wy, wz
        pj[k, 0], pj[k, 1], pj[k, 2] = px, py, pz
    fx, fy, fz = frame_f[9], frame_f[10], frame_f[11]
    p_f[0] = px + r00 * fx + r01 * fy + r02 * fz
    p_f[1] = py + r10 * fx + r11 * fy + r12 * fz
    p_f[2] = pz + r20 * fx + r21 * fy + r22 * fz
    for j in range(3):
        a, b, c = frame_f[j], frame_f[3 + j], frame_f[6 + j]
        R_f[0, j] = r00 * a + r01 * b + r02 * c
        R_f[1, j] = r10 * a + r11 * b + r12 * c
        R_f[2, j] = r20 * a + r21 * b + r22 * c
    J6[:, :] = 0.0
    qx, qy, qz = p_f[0], p_f[1], p_f[2]
    for k in range(n):
        col = int(chain_f[k, 18])
        mul = chain_f[k, 15]
        wx, wy, wz = wj[k, 0], wj[k, 1], wj[k, 2]
        if chain_f[k, 17] != 1.0:
            dx, dy, dz = qx - pj[k, 0], qy - pj[k, 1], qz - pj[k, 2]
            J6[0, col] += mul * (wy * dz - wz * dy)
            J6[1, col] += mul * (wz * dx - wx * dz)
            J6[2, col] += mul * (wx * dy - wy * dx)
            J6[3, col] += mul * wx
            J6[4, col] += mul * wy
            J6[5, col] += mul * wz
        else:
            J6[0, col] += mul * wx
            J6[1, col] += mul * wy
            J6[2, col] += mul * wz


@njit(**_JIT)
def chain_kinematics(theta, mf):
    """-> (p (3,), R (3, 3), J (6, dof)) at theta (dof,) for the packed model mf, for tests and
    callers outside the solver."""
    n, dof, chain_f, frame_f, _limits = _unpack(mf)
    p = np.empty(3)
    R = np.empty((3, 3))
    J6 = np.empty((6, dof))
    pj, wj, sc = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 2))
    _kinematics(theta, chain_f, frame_f, p, R, J6, pj, wj, sc)
    return p, R, J6


@njit(inline="always", **_JIT)
def _log3(R, out):
    """Rotation vector of R (3, 3) into out (3,), robust near 0 and pi (as ``pin.log3``).
    Returns (angle, its sine, its cosine) as estimated from R (for :func:`_jlinv_rows`)."""
    cos = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    cos = min(max(cos, -1.0), 1.0)
    vx, vy, vz = R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]
    sin = 0.5 * math.sqrt(vx * vx + vy * vy + vz * vz)
    th = math.atan2(sin, cos)
    if th > math.pi - 1e-3:
        # near pi the skew part vanishes: the axis from the symmetric part (1 - cos) a a^T
        best = 0
        for i in range(1, 3):
            if R[i, i] > R[best, best]:
                best = i
        b = R[best, best] - cos
        s = math.sqrt(max(b, 1e-300))
        ax = 0.5 * (R[0, best] + R[best, 0]) / s
        ay = 0.5 * (R[1, best] + R[best, 1]) / s
        az = 0.5 * (R[2, best] + R[best, 2]) / s
        if best == 0:
            ax = b / s
        elif best == 1:
            ay = b / s
        else:
            az = b / s
        nrm = math.sqrt(ax * ax + ay * ay + az * az)
        ax, ay, az = ax / nrm, ay / nrm, az / nrm
        if ax * vx + ay * vy + az * vz < 0.0:
            ax, ay, az = -ax, -ay, -az
        out[0], out[1], out[2] = th * ax, th * ay, th * az
        return th, sin, cos
    # th / (2 sin th), with the sine estimated from R: (sin, cos) lie on the unit circle but
    # for rounding, so atan2 gives sin th = sin to a relative 1e-16 (no library sine needed)
    k = 0.5 + th * th / 12.0 if th < 1e-4 else th / (2.0 * sin)
    out[0], out[1], out[2] = k * vx, k * vy, k * vz
    return th, sin, cos


@njit(**_JIT)
def log3(R):
    """Rotation vector (3,) [rad] of R (3, 3) (for tests)."""
    out = np.empty(3)
    _log3(R, out)
    return out


@njit(inline="always", **_JIT)
def _jlinv_rows(phi, J6, th, sin, cos):
    """J6[3:6] <- Jl^-1(phi) J6[3:6]: the inverse left Jacobian of SO(3),
    ``I - [phi]/2 + beta [phi]^2``, ``beta = 1/th^2 - 1/(2 th tan(th/2))``; th, sin, cos: the
    angle and its sine and cosine from :func:`_log3` (1 / tan(th/2) is (1 + cos) / sin, or
    sin / (1 - cos) beyond pi/2, where that is the better conditioned)."""
    x, y, z = phi[0], phi[1], phi[2]
    th2 = x * x + y * y + z * z
    if th < 1e-4:
        beta = 1.0 / 12.0 + th2 / 720.0
    else:
        cot = (1.0 + cos) / sin if th <= 0.5 * math.pi else sin / (1.0 - cos)
        beta = 1.0 / th2 - cot / (2.0 * th)
    for c in range(J6.shape[1]):
        wx, wy, wz = J6[3, c], J6[4, c], J6[5, c]
        dot = x * wx + y * wy + z * wz
        J6[3, c] = wx - 0.5 * (y * wz - z * wy) + beta * (x * dot - th2 * wx)
        J6[4, c] = wy - 0.5 * (z * wx - x * wz) + beta * (y * dot - th2 * wy)
        J6[5, c] = wz - 0.5 * (x * wy - y * wx) + beta * (z * dot - th2 * wz)


@njit(inline="always", **_JIT)
def _task(theta, target, rows, has_rot, chain_f, frame_f, f, J, s, full=False):
    """f (m,) and df/dtheta J (m, dof) at theta; returns |f|^2. ``target`` (12,): position (3),
    transposed rotation (9, row-major); ``rows`` (m,): task rows (as floats) of
    ``(x y z rx ry rz)``; ``s``: the scratch tuple of :func:`_carve`. ``full``: the rows are
    all six in order, so the kinematics write straight into f and J (no copy)."""
    p_f, R_f, J6, pj, wj, sc, e6, Re, phi = s
    if full:
        J6 = J
        e6 = f
    _kinematics(theta, chain_f, frame_f, p_f, R_f, J6, pj, wj, sc)
    for i in range(3):
        e6[i] = p_f[i] - target[i]
    if has_rot:
        for i in range(3):
            for j in range(3):
                Re[i, j] = (
                    R_f[i, 0] * target[3 + j]
                    + R_f[i, 1] * target[6 + j]
                    + R_f[i, 2] * target[9 + j]
                )
        th, sin, cos = _log3(Re, phi)
        e6[3], e6[4], e6[5] = phi[0], phi[1], phi[2]
        _jlinv_rows(phi, J6, th, sin, cos)
    E = 0.0
    if full:
        for i in range(6):
            E += f[i] * f[i]
        return E
    dof = theta.shape[0]
    for i in range(rows.shape[0]):
        r = int(rows[i])
        f[i] = e6[r]
        E += e6[r] * e6[r]
        for c in range(dof):
            J[i, c] = J6[r, c]
    return E


@njit(inline="always", **_JIT)
def _is_full(rows, has_rot):
    """The task rows are all six in order (x y z rx ry rz): :func:`_task`'s ``full``."""
    full = has_rot and rows.shape[0] == 6
    for i in range(rows.shape[0]):
        full = full and rows[i] == i
    return full


@njit(**_JIT)
def workspace_shape(n, dof, m, window):
    """Shape of the float64 workspace :func:`_carve` slices for a chain of n joints, dof user
    joints, m task rows and a plateau window: (rows, columns)."""
    return 25 + 3 * n + 4 * m, max(dof, 6, 2 * window + 1)


@njit(inline="always", **_JIT)
def _carve(ws, n, dof, m, window):
    """Views into the 2-D workspace ws, by slicing only (a reshape costs a call per array):
    the scratch of :func:`_task`, then the arrays of :func:`_descend` (borrowed: the caller
    keeps ws alive)."""
    ws = _borrowed(ws)
    p_f = ws[0, :3]
    R_f = ws[1:4, :3]
    J6 = ws[4:10, :dof]
    e6 = ws[10, :6]
    Re = ws[11:14, :3]
    phi = ws[14, :3]
    theta = ws[15, :dof]
    new = ws[16, :dof]
    h = ws[17, :dof]
    best_theta = ws[18, :dof]
    f = ws[19, :m]
    f_new = ws[20, :m]
    r = ws[21, :m]
    y = ws[22, :m]
    history = ws[23, : 2 * window + 1]
    frozen = ws[24, :dof]  # 1.0 for a joint frozen at its limit
    o = 25
    pj = ws[o : o + n, :3]
    wj = ws[o + n : o + 2 * n, :3]
    sc = ws[o + 2 * n : o + 3 * n, :2]
    o += 3 * n
    J = ws[o : o + m, :dof]
    J_new = ws[o + m : o + 2 * m, :dof]
    A = ws[o + 2 * m : o + 3 * m, :m]
    L = ws[o + 3 * m : o + 4 * m, :m]
    s = (p_f, R_f, J6, pj, wj, sc, e6, Re, phi)
    return s, theta, new, h, best_theta, f, f_new, r, y, J, J_new, A, L, history, frozen


@njit(**_JIT)
def task(theta, target, rows, has_rot, mf):
    """-> (f (m,), J (m, dof)) at theta for a target (12,) and task rows (m,) (for tests)."""
    n, dof = int(mf[0]), int(mf[1])
    m = rows.shape[0]
    f = np.empty(m)
    J = np.empty((m, dof))
    _task_into(theta, target, rows, has_rot, mf, np.empty(workspace_shape(n, dof, 0, 0)), f, J)
    return f, J


@njit(**_JIT)
def _task_into(theta, target, rows, has_rot, mf, ws, f, J):
    """:func:`_task` into f, J with the scratch in ws (a call, not inlined: the caller's ws
    outlives the borrowed views of it)."""
    n, dof, chain_f, frame_f, _limits = _unpack(mf)
    s = _carve(ws, n, dof, 0, 0)[0]
    _task(theta, target, rows, has_rot, chain_f, frame_f, f, J, s, _is_full(rows, has_rot))


# --------------------------------------------------------------------------------------------
# The damped step


@njit(inline="always", **_JIT)
def _damped_solve(J, frozen, use_frozen, damping, f, A, L, y):
    """y <- (Jf Jf^T + damping I)^-1 f with Jf = J without the ``frozen`` columns (when
    ``use_frozen``), by Cholesky (L D L^T). Returns False when the matrix is not positive
    definite."""
    m, dof = J.shape
    for i in range(m):
        for j in range(i + 1):
            acc = 0.0
            if use_frozen:
                for c in range(dof):
                    if frozen[c] == 0.0:
                        acc += J[i, c] * J[j, c]
            else:
                for c in range(dof):
                    acc += J[i, c] * J[j, c]
            A[i, j] = acc
        A[i, i] += damping
    # L D L^T = A (lower triangle of A), no square roots: L unit lower triangular below the
    # diagonal, 1 / D on it, and U = L D above it (U[i, j] at L[j, i]). L L^T's square roots
    # on the diagonal are each in the critical path: without them a UR5 iteration (m = 6)
    # takes ~6 % less (443 -> 415 ns, the same iterations)
    for j in range(m):
        d = A[j, j]
        for k in range(j):
            d -= L[j, k] * L[k, j]
        if not d > 0.0:
            return False
        inv = 1.0 / d
        L[j, j] = inv
        for i in range(j + 1, m):
            u = A[i, j]
            for k in range(j):
                u -= L[i, k] * L[k, j]
            L[j, i] = u
            L[i, j] = u * inv
    for i in range(m):  # L z = f
        acc = f[i]
        for k in range(i):
            acc -= L[i, k] * y[k]
        y[i] = acc
    for i in range(m - 1, -1, -1):  # D L^T y = z, as (z_i - sum_k U[k, i] y_k) / D_i: one
        acc = y[i]  # product a term, so that a multiply-add fuses the same way unrolled
        for k in range(i + 1, m):
            acc -= L[i, k] * y[k]
        y[i] = acc * L[i, i]
    return True


# -- begin generated by scripts/gen_ik_solve6.py (do not edit) --


@njit(inline="always", **_JIT)
def _damped_solve6(J, frozen, use_frozen, damping, f, y):
    """:func:`_damped_solve` for m = 6 rows, unrolled: the same operations in the same
    order with the matrices in local variables (1 / D in ``e*``, U = L D in ``u*``).
    Returns False when the matrix is not positive definite."""
    dof = J.shape[1]
    a00 = 0.0
    a10 = 0.0
    a11 = 0.0
    a20 = 0.0
    a21 = 0.0
    a22 = 0.0
    a30 = 0.0
    a31 = 0.0
    a32 = 0.0
    a33 = 0.0
    a40 = 0.0
    a41 = 0.0
    a42 = 0.0
    a43 = 0.0
    a44 = 0.0
    a50 = 0.0
    a51 = 0.0
    a52 = 0.0
    a53 = 0.0
    a54 = 0.0
    a55 = 0.0
    for c in range(dof):
        if use_frozen and frozen[c] != 0.0:
            continue
        j0 = J[0, c]
        j1 = J[1, c]
        j2 = J[2, c]
        j3 = J[3, c]
        j4 = J[4, c]
        j5 = J[5, c]
        a00 += j0 * j0
        a10 += j1 * j0
        a11 += j1 * j1
        a20 += j2 * j0
        a21 += j2 * j1
        a22 += j2 * j2
        a30 += j3 * j0
        a31 += j3 * j1
        a32 += j3 * j2
        a33 += j3 * j3
        a40 += j4 * j0
        a41 += j4 * j1
        a42 += j4 * j2
        a43 += j4 * j3
        a44 += j4 * j4
        a50 += j5 * j0
        a51 += j5 * j1
        a52 += j5 * j2
        a53 += j5 * j3
        a54 += j5 * j4
        a55 += j5 * j5
    a00 += damping
    a11 += damping
    a22 += damping
    a33 += damping
    a44 += damping
    a55 += damping
    d = a00
    if not d > 0.0:
        return False
    e0 = 1.0 / d
    u10 = a10
    l10 = u10 * e0
    u20 = a20
    l20 = u20 * e0
    u30 = a30
    l30 = u30 * e0
    u40 = a40
    l40 = u40 * e0
    u50 = a50
    l50 = u50 * e0
    d = a11 - l10 * u10
    if not d > 0.0:
        return False
    e1 = 1.0 / d
    u21 = a21 - l20 * u10
    l21 = u21 * e1
    u31 = a31 - l30 * u10
    l31 = u31 * e1
    u41 = a41 - l40 * u10
    l41 = u41 * e1
    u51 = a51 - l50 * u10
    l51 = u51 * e1
    d = a22 - l20 * u20 - l21 * u21
    if not d > 0.0:
        return False
    e2 = 1.0 / d
    u32 = a32 - l30 * u20 - l31 * u21
    l32 = u32 * e2
    u42 = a42 - l40 * u20 - l41 * u21
    l42 = u42 * e2
    u52 = a52 - l50 * u20 - l51 * u21
    l52 = u52 * e2
    d = a33 - l30 * u30 - l31 * u31 - l32 * u32
    if not d > 0.0:
        return False
    e3 = 1.0 / d
    u43 = a43 - l40 * u30 - l41 * u31 - l42 * u32
    l43 = u43 * e3
    u53 = a53 - l50 * u30 - l51 * u31 - l52 * u32
    l53 = u53 * e3
    d = a44 - l40 * u40 - l41 * u41 - l42 * u42 - l43 * u43
    if not d > 0.0:
        return False
    e4 = 1.0 / d
    u54 = a54 - l50 * u40 - l51 * u41 - l52 * u42 - l53 * u43
    l54 = u54 * e4
    d = a55 - l50 * u50 - l51 * u51 - l52 * u52 - l53 * u53 - l54 * u54
    if not d > 0.0:
        return False
    e5 = 1.0 / d
    z0 = f[0]
    z1 = f[1] - l10 * z0
    z2 = f[2] - l20 * z0 - l21 * z1
    z3 = f[3] - l30 * z0 - l31 * z1 - l32 * z2
    z4 = f[4] - l40 * z0 - l41 * z1 - l42 * z2 - l43 * z3
    z5 = f[5] - l50 * z0 - l51 * z1 - l52 * z2 - l53 * z3 - l54 * z4
    w5 = z5 * e5
    w4 = (z4 - u54 * w5) * e4
    w3 = (z3 - u43 * w4 - u53 * w5) * e3
    w2 = (z2 - u32 * w3 - u42 * w4 - u52 * w5) * e2
    w1 = (z1 - u21 * w2 - u31 * w3 - u41 * w4 - u51 * w5) * e1
    w0 = (z0 - u10 * w1 - u20 * w2 - u30 * w3 - u40 * w4 - u50 * w5) * e0
    y[0] = w0
    y[1] = w1
    y[2] = w2
    y[3] = w3
    y[4] = w4
    y[5] = w5
    return True


# -- end generated --


@njit(**_JIT)
def damped_solve(J, frozen, use_frozen, damping, f, unrolled):
    """-> y (m,) of :func:`_damped_solve6` (``unrolled``, m = 6) or :func:`_damped_solve`, NaN
    when the matrix is not positive definite (for tests)."""
    m = J.shape[0]
    y = np.empty(m)
    if unrolled:
        ok = _damped_solve6(J, frozen, use_frozen, damping, f, y)
    else:
        ok = _damped_solve(J, frozen, use_frozen, damping, f, np.empty((m, m)), np.empty((m, m)), y)
    if not ok:
        y[:] = np.nan
    return y


@njit(inline="always", **_JIT)
def _solve(J, frozen, use_frozen, damping, f, A, L, y, six):
    """:func:`_damped_solve6` when ``six`` (m = 6), else :func:`_damped_solve`."""
    if six:
        return _damped_solve6(J, frozen, use_frozen, damping, f, y)
    return _damped_solve(J, frozen, use_frozen, damping, f, A, L, y)


# the rules of the method, from robojac.ik.damped (written once there), inlined
_rule = njit(inline="always", **_JIT)
_initial_damping = _rule(_rules.initial_damping)
_damping = _rule(_rules.damping)
_freeze = _rule(_rules.freeze)
_lm_update = _rule(_rules.lm_update)
_at_floor = _rule(_rules.at_floor)
_heading_to_zero = _rule(_rules.heading_to_zero)
_on_plateau = _rule(_rules.on_plateau)
_lm_stalled = _rule(_rules.lm_stalled)
_dls_progress = _rule(_rules.dls_progress)
_out_of_turn = _rule(_rules.out_of_turn)
_final_reason = _rule(_rules.final_reason)
# numba keys its cache to this file only; the rules above are compiled from damped.py, so this
# file names their source and damped's constants (:func:`robojac.ik.damped.rules_digest`;
# tests/test_ik.py fails until it is updated after an edit of a rule, and the edit here makes
# numba compile afresh)
RULES_SHA256 = "8e7a17a286b806cd267e74af22329e9ac8fd6af95a3bdf71b4bb6cdeed967384"
_LAM_UP = _rules._LAM_UP
_HISTORY = _rules._HISTORY
_WINDOW = _rules._PLATEAU_WINDOW
_pose_errors = _rule(_check.pose_errors)  # the independent check's arithmetic, also in the digest


@njit(**_JIT)
def pose_check(H, target, rows, q, mf):
    """The arithmetic of a single solve's independent check, on Pinocchio's frame pose H (4, 4)
    at joint positions q (dof,), against target (12,), on the task rows ``rows`` (int, x y z rx
    ry rz order): ``robojac.ik.check.pose_errors`` compiled, and the joint limits (~1.5 us a
    call, dispatch included, against ~6 us for both in Python floats). -> (position error,
    orientation error (NaN for a task without such rows), take the orientation error from
    pin.log3, within the limits)."""
    limits = _unpack(mf)[4]
    H = _borrowed(H)
    target = _borrowed(target)
    npos = _position_rows(rows)
    pe, oe, near_pi = _pose_errors(H, target, rows[:npos], rows[npos:])
    return pe, oe, near_pi, _within(limits, q)


@njit(**_JIT)
def pose_check_many(H, targets, rows, Q, mf):
    """:func:`pose_check` for the N answers of a batch: H (N, 4, 4) Pinocchio's frame poses at
    Q (N, dof), targets (N, 12) (~0.05 us an answer; numpy's log3 of all of them at once and
    the limits took ~0.7 us). -> (N,) each: position errors, orientation errors, take it from
    pin.log3, within the limits."""
    N = H.shape[0]
    pe, oe = np.empty(N), np.empty(N)
    near_pi, inside = np.empty(N, dtype=np.bool_), np.empty(N, dtype=np.bool_)
    limits = _unpack(mf)[4]
    H, targets, Q = _borrowed(H), _borrowed(targets), _borrowed(Q)
    npos = _position_rows(rows)
    for k in range(N):
        pe[k], oe[k], near_pi[k] = _pose_errors(H[k], targets[k], rows[:npos], rows[npos:])
        inside[k] = _within(limits, Q[k])
    return pe, oe, near_pi, inside


@njit(inline="always", **_JIT)
def _position_rows(rows):
    """The number of position rows (0 1 2, first) among the task rows."""
    npos = 0
    for i in range(rows.shape[0]):
        npos += rows[i] < 3
    return npos


@njit(inline="always", **_JIT)
def _within(limits, q):
    """Whether q (dof,) is within the limits' lower (row 0) and upper (row 1) bounds."""
    inside = True
    for j in range(q.shape[0]):
        inside = inside and limits[0, j] <= q[j] <= limits[1, j]
    return inside


@njit(inline="always", **_JIT)
def _limit_step(theta, J, f, y, r, damping, limits, frozen, A, L, h, new, six):
    """As ``robojac.ik.damped._limit_step``: new <- theta - h, h the damped step
    ``J^T (J J^T + damping I)^-1 f`` (y: its task-space solution) projected on the joint limits
    by the rule of ``freeze`` (joints pushed through a limit they are at are frozen and the
    step re-solved without them (r: scratch), then every joint clipped into its range).
    Returns whether h is the undistorted damped step."""
    m, dof = J.shape
    if not _solve(J, frozen, False, damping, f, A, L, y, six):
        y[:] = np.nan
    for c in range(dof):
        acc = 0.0
        for i in range(m):
            acc += J[i, c] * y[i]
        h[c] = acc
        new[c] = theta[c] - acc
    if limits.shape[0] == 0:  # no clipped joint
        return True
    lower, upper, clip_lo, clip_hi = limits[0], limits[1], limits[2], limits[3]
    n_blocked = 0
    n_frozen = 0
    for c in range(dof):
        rule = _freeze(theta[c], new[c], lower[c], upper[c], clip_lo[c], clip_hi[c])
        frozen[c] = 1.0 if rule == 2 else 0.0
        n_blocked += rule != 0
        n_frozen += rule == 2
    if n_blocked == 0:
        return True
    if n_frozen:
        if not _solve(J, frozen, True, damping, f, A, L, r, six):
            r[:] = np.nan
        for c in range(dof):
            acc = 0.0
            if frozen[c] == 0.0:
                for i in range(m):
                    acc += J[i, c] * r[i]
            new[c] = theta[c] - acc
    for c in range(dof):
        new[c] = min(max(new[c], clip_lo[c]), clip_hi[c])
        h[c] = theta[c] - new[c]
    return False


@njit(**_JIT)
def _descend(theta_io, target, cfg, mf, ws, budget, cap, plateau):
    """One start of lm or dls, ``robojac.ik.damped._descend`` without trace or clock: the same
    rules (compiled from that module), on the chain's kinematics.

    ``theta_io`` (dof,): the start (within the limits), overwritten with the end point.
    ``target`` (12,): position, transposed rotation (row-major). ``cfg``: tol, accept, lm (1.0)
    or dls (0.0), has rotation rows (1.0), m, then the m task rows. ``mf``: the packed model of
    :func:`pack_model`. ``ws``: a float64 workspace of :func:`workspace_shape`. ``cap``:
    iterations after which the start ends (reason budget) unless it still heads for zero.

    Returns:
        (|f| at the end point, iterations, reason code).
    """
    n, dof, chain_f, frame_f, limits = _unpack(mf)
    if mf[2] == 0.0:  # no clipped joint: the limit step only solves
        limits = limits[:0]
    cfg = _borrowed(cfg)
    target = _borrowed(target)
    tol, accept, lm, has_rot = cfg[0], cfg[1], cfg[2] != 0.0, cfg[3] != 0.0
    m = int(cfg[4])
    six = m == 6
    rows = cfg[5 : 5 + m]
    full = _is_full(rows, has_rot)
    s, theta, new, h, best_theta, f, f_new, r, y, J, J_new, A, L, history, frozen = _carve(
        ws, n, dof, m, _WINDOW
    )  # history: a ring of E after each iteration j at j % _HISTORY
    theta[:] = theta_io
    best_theta[:] = theta_io
    frozen[:] = 0.0
    E = _task(theta, target, rows, has_rot, chain_f, frame_f, f, J, s, full)
    tol2 = tol * tol
    accept2 = accept * accept
    diag = 0.0
    for i in range(m):
        acc = 0.0
        for c in range(dof):
            acc += J[i, c] * J[i, c]
        diag = max(diag, acc)
    lam, lam_scale = _initial_damping(diag)
    nu = _LAM_UP
    slow = 0
    rejected = 0
    since_best = 0
    best_E = E
    history[0] = E
    it = 0
    reason = BUDGET
    while it < budget:
        if tol2 >= E:
            reason = CONVERGED
            break
        damping = _damping(lm, lam, E, lam_scale)
        exact = _limit_step(theta, J, f, y, r, damping, limits, frozen, A, L, h, new, six)
        it += 1
        E_new = _task(new, target, rows, has_rot, chain_f, frame_f, f_new, J_new, s, full)
        accepted = True
        if lm:
            # the linear model's residual f - J h; for the undistorted step it is damping * y
            if exact:
                yy = 0.0
                for i in range(m):
                    yy += y[i] * y[i]
                predicted = E - damping * damping * yy
            else:
                rr = 0.0
                for i in range(m):
                    acc = f[i]
                    for c in range(dof):
                        acc -= J[i, c] * h[c]
                    rr += acc * acc
                predicted = E - rr
            lam, nu, slow, rejected, accepted = _lm_update(
                lam, nu, slow, rejected, E, E_new, predicted
            )
        if accepted:
            floor = _at_floor(E_new, E, accept2)
            # the new point's buffers become the current ones (swapped names: borrowed views
            # carry no reference counts, so this is cheaper than copying: ~5 % an iteration)
            theta, new = new, theta
            f, f_new = f_new, f
            J, J_new = J_new, J
            E = E_new
            if floor:
                reason = CONVERGED
                break
        history[it % _HISTORY] = E
        heading = _heading_to_zero(history, it)
        if plateau and _on_plateau(history, it, heading):
            reason = STALLED
            break
        if lm:
            if _lm_stalled(lam, lam_scale, slow, rejected):
                reason = STALLED
                break
        else:
            better, since_best, stalled = _dls_progress(best_E, E, since_best)
            if better:
                best_E = E
                best_theta[:] = theta
            if stalled:
                reason = STALLED
                break
        if _out_of_turn(it, cap, heading):
            break  # reason BUDGET: this start has had its share
    if not lm and best_E < E:
        theta[:] = best_theta
        E = best_E
    reason = _final_reason(reason, E, tol2, accept2)
    theta_io[:] = theta
    return math.sqrt(E), it, reason


@njit(**_JIT)
def descend(theta_io, kvec, mf, ws, budget, cap, plateau):
    """One start for one target: ``kvec`` is the target (12,) followed by the cfg of
    :func:`_descend`. -> (|f|, iterations, reason code); theta_io holds the end point."""
    return _descend(theta_io, kvec[:12], kvec[12:], mf, ws, budget, cap, plateau)


# numba's parallel code releases the GIL while its threads run, and its fallback threading
# layer, workqueue (where neither TBB nor OpenMP is found), aborts the process when two Python
# threads launch parallel code at once (tested): the batches' launches take turns (each uses
# every core already)
_parallel = threading.Lock()


def descend_many(thetas, targets, budgets, cfg, mf, plateau):
    """:func:`_descend_many` with its chunks of targets handed to the threads one at a time
    (numba's default splits the range evenly in advance, so a thread the OS has put aside,
    on a busy machine, holds up the whole batch); one launch at a time."""
    with _parallel, numba.parallel_chunksize(1):
        return _descend_many(thetas, targets, budgets, cfg, mf, plateau)


@njit(parallel=True, **_JIT)
def _descend_many(thetas, targets, budgets, cfg, mf, plateau):
    """One start for each of N targets, in parallel threads: thetas (N, dof) (overwritten with
    the end points), targets (N, 12), budgets (N,) -> (|f| (N,), iterations (N,), reason
    codes (N,))."""
    N, dof = thetas.shape
    err = np.empty(N)
    its = np.empty(N, dtype=np.int64)
    reasons = np.empty(N, dtype=np.int64)
    shape = workspace_shape(int(mf[0]), dof, int(cfg[4]), _WINDOW)
    # borrowed, as in _solve_many (the outputs, allocated here, are not)
    thetas, targets, budgets = _borrowed(thetas), _borrowed(targets), _borrowed(budgets)
    cfg, mf = _borrowed(cfg), _borrowed(mf)
    chunk = 16  # targets per workspace
    for c in prange((N + chunk - 1) // chunk):
        ws = np.empty(shape)
        for k in range(c * chunk, min(N, (c + 1) * chunk)):
            b = budgets[k]
            e, i, r = _descend(thetas[k], targets[k], cfg, mf, ws, b, b, plateau)
            err[k] = e
            its[k] = i
            reasons[k] = r
    return err, its, reasons


@njit(inline="always", **_JIT)
def _nearest_seeds(poses_T, w, target, near, d):
    """near (K,) <- the columns of poses_T (12, S) (seed poses, one a column) nearest target
    (12,), nearest first, by the weighted squared distance sum_j w_j (poses_T[j, s] -
    target[j])^2 (ties: the lower column), as ``robojac.ik.problem._Static.nearest_seeds``. d (S,):
    scratch. One pass for the distances (~0.7 us for 512 seeds), one that keeps the K best."""
    S = poses_T.shape[1]
    K = near.shape[0]
    for s in range(S):  # seeds outer: ~2x faster than rows outer (d stays in registers)
        acc = 0.0
        for j in range(12):
            diff = poses_T[j, s] - target[j]
            acc += w[j] * (diff * diff)
        d[s] = acc
    best = np.full(K, np.inf)
    for i in range(K):  # rows 0..K-1 stand when no distance is finite (an absurd target)
        near[i] = i
    for s in range(S):
        v = d[s]
        if v < best[K - 1]:  # insert, keeping the earlier of equal distances first
            i = K - 1
            while i > 0 and v < best[i - 1]:
                best[i] = best[i - 1]
                near[i] = near[i - 1]
                i -= 1
            best[i] = v
            near[i] = s


@njit(**_JIT)
def nearest_seeds(poses_T, w, target, K):
    """-> (K,) :func:`_nearest_seeds` for one target (for single solves and tests)."""
    near = np.empty(K, dtype=np.int64)
    _nearest_seeds(poses_T, w, target, near, np.empty(poses_T.shape[1]))
    return near


@njit(inline="always", **_JIT)
def _restart_loop(
    k, th, pool, target, its, n_restarts, best_theta, best_err, best_code,
    budget, cap, restarts, cfg, mf, ws, seeds, poses_T, w, support, near, d,
):  # fmt: skip
    """``robojac.ik.restarts._with_restarts`` (without the polish) for target k, the one rule of
    restarting that :func:`_solve_many` (many targets, threads) and :func:`solve_one` (one
    target) share.

    Runs from ``th`` (dof,) (overwritten); while its starts stall, restart r (0-based, counted
    in ``n_restarts[k]``) runs from the seed (of ``seeds`` (S, dof), their frame poses
    ``poses_T`` (12, S)) r-th nearest the target while r < K = len(near) (an empty ``near``: no
    seeds), then from ``pool[0]``, ``pool[1]``, ...; a seed start takes the joints of
    ``support`` (dof,) (1.0: moves the frame) from the seed. ``w`` (12,): the distance's
    weights; ``d`` (S,) scratch. In/out: ``its[k]``, ``n_restarts[k]`` spent so far, the best
    end point ``best_theta[k]`` (dof,), its ``best_err[k]`` |f| and ``best_code[k]`` (reason
    code).

    Returns:
        0 converged, 1 restarts spent (unreachable), 2 budget spent, 4 the pool ran out (the
        caller draws more starts and calls again from the next one, ``n_restarts[k]`` + 1).
    """
    dof = th.shape[0]
    P = pool.shape[0]
    K = near.shape[0]
    used = 0
    found = False
    while True:
        e, i, r = _descend(th, target, cfg, mf, ws, budget - its[k], cap, True)
        its[k] += i
        if e < best_err[k]:
            best_err[k] = e
            best_theta[k, :] = th
            best_code[k] = r
        if r == CONVERGED:
            return 0
        if its[k] >= budget:
            return 2
        if n_restarts[k] >= restarts:
            return 1
        r = n_restarts[k]
        if r < K:  # the seeds nearest the target first
            if not found:
                _nearest_seeds(poses_T, w, target, near, d)
                found = True
            for j in range(dof):
                if support[j] != 0.0:
                    th[j] = seeds[near[r], j]
        else:
            if used == P:
                return 4
            th[:] = pool[used]
            used += 1
        n_restarts[k] += 1


@njit(parallel=True, **_JIT)
def _solve_many(
    starts, pool, targets, its, n_restarts, best_theta, best_err, best_code, status,
    budget, cap, restarts, cfg, mf, seeds, poses_T, w, K, support,
):  # fmt: skip
    """:func:`_restart_loop` for N targets in parallel threads: target k from ``starts[k]``,
    its random restarts from ``pool[k]``; ``status`` (N,) out: the loop's return value."""
    N, dof = starts.shape
    shape = workspace_shape(int(mf[0]), dof, int(cfg[4]), _WINDOW)
    # borrowed: each view of a shared argument (a target, the model) would otherwise count
    # references on one cache line from every thread
    starts, pool, targets = _borrowed(starts), _borrowed(pool), _borrowed(targets)
    its, n_restarts, best_theta = _borrowed(its), _borrowed(n_restarts), _borrowed(best_theta)
    best_err, best_code, status = _borrowed(best_err), _borrowed(best_code), _borrowed(status)
    cfg, mf, seeds, poses_T = _borrowed(cfg), _borrowed(mf), _borrowed(seeds), _borrowed(poses_T)
    w, support = _borrowed(w), _borrowed(support)
    chunk = 8  # targets per workspace
    for c in prange((N + chunk - 1) // chunk):
        ws = np.empty(shape)
        th = np.empty(dof)
        near = np.empty(K, dtype=np.int64)
        d = np.empty(poses_T.shape[1])
        for k in range(c * chunk, min(N, (c + 1) * chunk)):
            th[:] = starts[k]
            status[k] = _restart_loop(
                k, th, pool[k], targets[k], its, n_restarts, best_theta, best_err, best_code,
                budget, cap, restarts, cfg, mf, ws, seeds, poses_T, w, support, near, d,
            )  # fmt: skip


def pack_single(
    cfg: np.ndarray, mf: np.ndarray, seeds: np.ndarray, poses_T: np.ndarray, w: np.ndarray,
    support: np.ndarray, K: int, budget: int, cap: int, restarts: int,
) -> np.ndarray:  # fmt: skip
    """The arguments of a single solve that stay the same from target to target, packed into
    one float64 array for :func:`solve_one` (numba unboxes each argument of every call: 17
    arguments cost ~1.2 us a call, 8 ~0.6 us). Layout: budget, cap, restarts, K, len(cfg), S
    seeds, dof, len(mf); cfg, w (12), support (dof), mf, seeds (S, dof), poses_T (12, S)."""
    S, dof = seeds.shape
    head = [budget, cap, restarts, K, len(cfg), S, dof, len(mf)]
    parts = [
        np.array(head, dtype=float),
        cfg,
        w,
        support,
        mf,
        seeds.reshape(-1),
        poses_T.reshape(-1),
    ]
    return np.concatenate([np.asarray(a, dtype=float).reshape(-1) for a in parts])


@njit(inline="always", **_JIT)
def _solve_single(th, pool, target, single, ws, best_theta, its, n_restarts):
    """The body of :func:`solve_one` (``single`` borrowed)."""
    budget, cap, restarts, K = int(single[0]), int(single[1]), int(single[2]), int(single[3])
    n_cfg, S, dof, n_mf = int(single[4]), int(single[5]), int(single[6]), int(single[7])
    o = 8
    cfg = single[o : o + n_cfg]
    o += n_cfg
    w = single[o : o + 12]
    o += 12
    support = single[o : o + dof]
    o += dof
    mf = single[o : o + n_mf]
    o += n_mf
    seeds = single[o : o + S * dof].reshape((S, dof))
    o += S * dof
    poses_T = single[o : o + 12 * S].reshape((12, S))
    limits = _unpack(mf)[4]
    for j in range(dof):
        th[j] = min(max(th[j], limits[0, j]), limits[1, j])
    it = np.full(1, its)
    nr = np.full(1, n_restarts)
    code = np.full(1, -1)
    err = np.full(1, np.inf)
    best = best_theta.reshape(1, dof)
    best[0, :] = th
    status = _restart_loop(
        0, th, pool, target, it, nr, best, err, code, budget, cap, restarts, cfg, mf, ws,
        seeds, poses_T, w, support, np.empty(K, dtype=np.int64), np.empty(S),
    )  # fmt: skip
    return status, it[0], nr[0], code[0], err[0]


@njit(**_JIT)
def solve_one(th, pool, target, single, ws, best_theta, its, n_restarts):
    """:func:`_restart_loop` for one target (12,) in this thread: a single solve's starts in one
    call, with the settings, model and seeds of ``single`` (:func:`pack_single`). ``th`` is first
    clipped into the limits; ``its``, ``n_restarts``: spent so far; ``best_theta`` (dof,) out:
    the best end point.

    Returns:
        (the loop's status, iterations, restarts, the best start's reason code, its |f|).
    """
    return _solve_single(th, pool, target, _borrowed(single), ws, best_theta, its, n_restarts)


BAD_TARGET, BAD_START = -1, -2  # solve_pose's refusals (the caller's general path says why)
_is_rotation = _rule(_targets._is_rotation)  # the target check's rule, also in the digest


@njit(**_JIT)
def solve_pose(H, q0, th, pool, target, single, ws, best_theta):
    """A single solve's first :func:`solve_one` call straight from the target pose H (4, 4) and
    the start q0 (dof,): H checked as ``robojac.ik.targets._check_se3`` checks it (its rule
    compiled), its target vector written into ``target`` (12,), q0 (finite) copied into ``th``,
    instead of Python steps (~8 us of a UR5 solve in the benchmark: 41-46 -> 34-39 us).

    Returns:
        :func:`solve_one`'s tuple, or status BAD_TARGET when H does not hold a finite position
        and a rotation, BAD_START when q0 is not finite or not (dof,) (nothing else done: the
        caller's general path then says what is wrong).
    """
    single = _borrowed(single)
    H = _borrowed(H)
    if not (_is_rotation(H[0], H[1], H[2]) and math.isfinite(H[0, 3] + H[1, 3] + H[2, 3])):
        return BAD_TARGET, 0, 0, -1, np.inf
    dof = th.shape[0]
    acc = 0.0
    for j in range(q0.shape[0]):
        acc += q0[j] * q0[j]  # as solve_ik's check of q0: NaN and inf propagate
    if q0.shape[0] != dof or not math.isfinite(acc):
        return BAD_START, 0, 0, -1, np.inf
    for i in range(3):
        target[i] = H[i, 3]
        for j in range(3):
            target[3 + 3 * i + j] = H[j, i]  # R^T row-major
    th[:] = q0
    return _solve_single(th, pool, target, single, ws, best_theta, 0, 0)


def solve_many(
    starts, pool, targets, its, n_restarts, best_theta, best_err, best_code, status,
    budget, cap, restarts, cfg, mf, seeds, poses_T, w, K, support,
):  # fmt: skip
    """:func:`_solve_many` with its chunks of targets handed to the threads one at a time; one
    launch at a time."""
    with _parallel, numba.parallel_chunksize(1):
        _solve_many(
            starts, pool, targets, its, n_restarts, best_theta, best_err, best_code, status,
            budget, cap, restarts, cfg, mf, seeds, poses_T, w, K, support,
        )  # fmt: skip


# --------------------------------------------------------------------------------------------
# Loading: once per process, compiled once per machine


_SLOW = 1.0  # [s] loading that takes longer says so on stderr, in one line
_loaded: set[str] = set()  # the entry points loaded into this process
_lock = threading.Lock()


def _probe_chain() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(packed model, cfg, workspace, target) of a one-joint chain, for :data:`_EXERCISES`."""
    steps = [("R", np.array([0.0, 0.0, 1.0]), "Z", None, None, np.eye(3), np.zeros(3), 0, 1.0, 0.0)]
    limits = np.array([[-1.0], [1.0], [-1.0], [1.0]])
    mf = pack_model(steps, np.eye(3), np.array([1.0, 0.0, 0.0]), limits, True)
    cfg = np.array([1e-10, 1e-8, 1.0, 0.0, 1.0, 0.0])  # lm, x only
    ws = np.empty(workspace_shape(1, 1, 6, _WINDOW))
    return mf, cfg, ws, np.zeros(12)


def _exercise_workspace_shape() -> None:
    workspace_shape(1, 1, 6, _WINDOW)


def _exercise_descend() -> None:
    mf, cfg, ws, target = _probe_chain()
    descend(np.zeros(1), np.concatenate([target, cfg]), mf, ws, 3, 3, True)


def _exercise_nearest_seeds() -> None:
    nearest_seeds(np.zeros((12, 4)), np.ones(12), np.zeros(12), 3)


def _exercise_descend_many() -> None:
    mf, cfg, _ws, _target = _probe_chain()
    descend_many(np.zeros((2, 1)), np.zeros((2, 12)), np.full(2, 3, dtype=np.int64), cfg, mf, False)


def _exercise_solve_many() -> None:
    mf, cfg, _ws, _target = _probe_chain()
    i64 = np.zeros(2, dtype=np.int64)
    solve_many(
        np.zeros((2, 1)), np.zeros((2, 1, 1)), np.zeros((2, 12)), i64.copy(), i64.copy(),
        np.zeros((2, 1)), np.full(2, np.inf), i64.copy(), i64.copy(), 3, 3, 1, cfg, mf,
        np.zeros((4, 1)), np.zeros((12, 4)), np.ones(12), 3, np.ones(1),
    )  # fmt: skip


def _probe_single(cfg: np.ndarray, mf: np.ndarray) -> np.ndarray:
    """:func:`pack_single` of the probe chain, with four seeds."""
    seeds, poses_T = np.zeros((4, 1)), np.zeros((12, 4))
    return pack_single(cfg, mf, seeds, poses_T, np.ones(12), np.ones(1), 3, 3, 3, 1)


def _exercise_solve_one() -> None:
    mf, cfg, ws, target = _probe_chain()
    single = _probe_single(cfg, mf)
    solve_one(np.zeros(1), np.zeros((1, 1)), target, single, ws, np.zeros(1), 0, 0)


def _exercise_solve_pose() -> None:
    mf, cfg, ws, _target = _probe_chain()
    single = _probe_single(cfg, mf)
    th, pool = np.zeros(1), np.zeros((0, 1))
    solve_pose(np.eye(4), np.zeros(1), th, pool, np.empty(12), single, ws, np.zeros(1))


def _exercise_pose_check() -> None:
    mf, _cfg, _ws, target = _probe_chain()
    pose_check(np.eye(4), target, np.arange(6, dtype=np.int64), np.zeros(1), mf)


def _exercise_pose_check_many() -> None:
    mf, _cfg, _ws, target = _probe_chain()
    rows = np.arange(6, dtype=np.int64)
    pose_check_many(np.eye(4)[None], target[None], rows, np.zeros((1, 1)), mf)


# every entry point ``robojac.ik`` calls, and a call of it on a one-joint chain with the argument
# types of its real calls (``tests/test_ik.py`` checks that solves add no other signature): numba
# loads a function's cached machine code on its first call, or compiles it
_EXERCISES = {
    "workspace_shape": _exercise_workspace_shape,
    "descend": _exercise_descend,
    "nearest_seeds": _exercise_nearest_seeds,
    "descend_many": _exercise_descend_many,
    "solve_many": _exercise_solve_many,
    "solve_one": _exercise_solve_one,
    "pose_check": _exercise_pose_check,
    "pose_check_many": _exercise_pose_check_many,
    "solve_pose": _exercise_solve_pose,
}
ENTRY_POINTS = frozenset(_EXERCISES)


def _load_without_refresh(dispatcher: Any) -> None:
    """Have numba load an entry point's cached machine code without first refreshing its
    target context, the typing and lowering registries of all of numba (importing ~40 modules,
    scipy.linalg among them: ~0.25 s of the ~0.6 s a process's first batch took), which
    only a compilation needs: rebuilding cached code takes the code generator and numba's
    runtime (initialised here as numba's refresh would). On a cache miss numba compiles as it
    always does (its compiler refreshes the registries first); should the shorter load fail
    in any way, numba's own load runs instead. Other numba code of the process is untouched:
    its first compilation refreshes the registries. Nothing is changed when this numba's cache
    lacks the methods used here."""
    cache = getattr(dispatcher, "_cache", None)
    full = getattr(cache, "load_overload", None)
    needs = ("_load_overload", "_guard_against_spurious_io_errors")
    if full is None or not all(hasattr(cache, name) for name in needs):
        return

    def load_overload(sig: Any, target_context: Any) -> Any:
        try:
            rtsys.initialize(target_context)
            with cache._guard_against_spurious_io_errors():
                return cache._load_overload(sig, target_context)
        except Exception:
            return full(sig, target_context)

    cache.load_overload = load_overload


for _entry in (
    workspace_shape,
    descend,
    nearest_seeds,
    _descend_many,
    _solve_many,
    solve_one,
    solve_pose,
    pose_check,
    pose_check_many,
):
    _load_without_refresh(_entry)


def load(names: tuple[str, ...] | None = None) -> float:
    """Load entry points' machine code into this process (numba's cache on disk), all of them
    (the default) or ``names`` (of :data:`ENTRY_POINTS`): ``robojac.ik.kernel`` loads each on
    its first use, so a batch loads ``solve_many``'s alone (~0.1 s less than all six). On a
    machine's first use, or after this file changed, numba compiles first (1 to 5 minutes on 2
    cores) and caches: an entry point that takes longer than a second to load is taken for a
    compilation and the others are compiled with it, so that a machine compiles once. Prints
    one line on stderr when a call takes longer than a second. Returns the time it took [s] (0
    when everything asked for was loaded already)."""
    todo = [n for n in (_EXERCISES if names is None else names) if n not in _loaded]
    if not todo:
        return 0.0
    with _lock:
        t0 = time.perf_counter()
        timer = threading.Timer(_SLOW, _say_slow)
        timer.daemon = True
        timer.start()
        try:
            while todo:
                name = todo.pop(0)
                if name in _loaded:
                    continue
                t = time.perf_counter()
                _EXERCISES[name]()
                _loaded.add(name)
                if time.perf_counter() - t > _SLOW:  # compiled: compile the others now too
                    todo += [n for n in _EXERCISES if n not in _loaded and n not in todo]
        finally:
            timer.cancel()
        return time.perf_counter() - t0


def _say_slow() -> None:
    print(
        "robojac: loading the compiled IK solver (numba; on a machine's first use, or after an "
        "upgrade, it compiles first: minutes, 75-330 s seen on 2 busy cores, once) ...",
        file=sys.stderr,
        flush=True,
    )


if __name__ == "__main__":  # python -m robojac.ik._numba: scripts/run and scripts/test warm-up
    took = load()
    print(f"robojac: the compiled IK solver is ready ({took:.1f} s)", file=sys.stderr)
