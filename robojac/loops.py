"""Closed kinematic chains: loop closures on a kinematic tree, assembly, and the closed-chain
Jacobian.

A parallel mechanism is described as a *tree* (the URDF, or an MJCF tree) plus *loop
closures*: pairs of frames that must coincide, either at their origins only (``3d``: a point
contact, i.e. a spherical joint) or as whole frames (``6d``: a rigid weld). The joints of the
tree split into *actuated* joints (the motors, the mechanism's inputs) and *passive* ones,
which the closures determine.

Loops come from a sidecar ``ROBOT.loops.yaml`` beside a URDF (:mod:`robojac.loops_file`, which
also checks them against the robot) or from a MJCF file's ``equality`` (:mod:`robojac.mjcf`).

Maths. With ``theta`` the tree's user joint positions (n,), the closures give a residual
``c(theta)`` (m,) and its Jacobian ``C = dc/dtheta`` (m, n):

* ``3d``: ``c = p_A - p_B`` (world axes), ``C = J_A[:3] - J_B[:3]`` (local-world-aligned).
* ``6d``: ``c = log6(T_A^-1 T_B)`` (the relative pose in A's axes),
  ``C = Jlog6(T_A^-1 T_B) (J_B - Ad(T_B^-1 T_A) J_A)`` with local Jacobians.

Split ``C = [C_a | C_p]`` into actuated and passive columns. On the constraint manifold
``C_a dtheta_a + C_p dtheta_p = 0``, so ``dtheta_p = -C_p^+ C_a dtheta_a`` when ``C_p`` has full
column rank (else the mechanism is at a *parallel* singularity). The (n, n_a) map
``S = [I; -C_p^+ C_a]`` (rows in tree order) takes actuator rates to every joint's rate, and
the closed mechanism's frame Jacobian is ``J_tree S`` (6, n_a). A planar loop closed by a 3-D
constraint has rows that are always zero (z, rx, ry): ``C`` is rank deficient by design, so every
solve here is a rank-revealing least-squares solve (SVD with a relative threshold), never an
inverse. The mechanism's mobility is ``n - rank C`` at the reference assembly.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robojac.exceptions import (
    AssemblyError,
    InvalidConfiguration,
    RobojacError,
    _close_matches,
)

if TYPE_CHECKING:
    from robojac.model import Robot

__all__ = [
    "AssemblyError",
    "ClosedConfiguration",
    "LoopClosure",
    "Loops",
    "assemble",
    "closed_jacobian",
    "closure_residual",
    "configuration",
    "constraint_jacobian",
    "rate_map",
]

CLOSURE_TOL = 1e-9
"""Largest closure residual [m, rad] of an assembled configuration."""

RANK_RTOL = 1e-9
"""Relative singular-value threshold of the rank-revealing solves."""

_STEP = 0.05  # largest actuator step of the assembly continuation [rad or m]
_MAX_JUMP = 0.5  # largest passive change accepted in one step [rad or m]


# --------------------------------------------------------------------------------------------
# The description


@dataclass(frozen=True)
class LoopClosure:
    """One loop closure: frames ``frame_a`` and ``frame_b`` must coincide.

    Attributes:
        frame_a, frame_b: frame names of the tree.
        kind: ``"3d"`` (the origins coincide: 3 equations) or ``"6d"`` (the frames coincide:
            6 equations).
        joints: the tree joints on the loop's cycle (from ``frame_a`` up to the common
            ancestor and down to ``frame_b``), in tree order.
        line: line of the loop in the sidecar file (None when not from a file).
    """

    frame_a: str
    frame_b: str
    kind: str
    joints: tuple[str, ...] = ()
    line: int | None = None

    @property
    def size(self) -> int:
        """Number of closure equations (3 or 6)."""
        return 3 if self.kind == "3d" else 6

    @property
    def name(self) -> str:
        return f"{self.frame_a}~{self.frame_b}"

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "frames": [self.frame_a, self.frame_b],
            "type": self.kind,
            "joints": list(self.joints),
        }


@dataclass(frozen=True)
class Loops:
    """The loop closures of a robot and its actuation.

    Attributes:
        closures: the loop closures, in file order.
        actuated: names of the actuated joints, in the file's order (the order of every
            closed-chain result's columns and of ``--q``).
        reference: (dof,) tree joint positions [rad or m] of the reference assembly (closed to
            :data:`CLOSURE_TOL`).
        mobility: degrees of freedom of the closed mechanism (tree dof - rank of the constraint
            Jacobian at the reference assembly).
        constraint_rank: rank of the constraint Jacobian at the reference assembly.
        source: the sidecar file (or ``"<mjcf>"``, ``"<string>"``).
        actuated_index: (n_a,) positions of the actuated joints in the tree's user
            coordinates; passive_index: (n - n_a,) the others.
    """

    closures: tuple[LoopClosure, ...]
    actuated: tuple[str, ...]
    reference: np.ndarray
    mobility: int
    constraint_rank: int
    source: str
    actuated_index: np.ndarray
    passive_index: np.ndarray

    @property
    def size(self) -> int:
        """Number of closure equations (m)."""
        return sum(c.size for c in self.closures)

    def to_dict(self) -> dict:
        return {
            "source": self.source,
            "loops": [c.to_dict() for c in self.closures],
            "actuated": list(self.actuated),
            "mobility": self.mobility,
            "constraint_rank": self.constraint_rank,
            "reference": self.reference.tolist(),
        }


# --------------------------------------------------------------------------------------------
# Kinematics of the closures (a private pin.Data: the robot's cached kinematics stay valid)


class _Closure:
    """Residual and constraint Jacobian of a robot's closures, in its own ``pin.Data``."""

    def __init__(self, robot: Robot, closures: Sequence[LoopClosure]):
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.closures = tuple(closures)
        self.fids = [(robot.frame_id(c.frame_a), robot.frame_id(c.frame_b)) for c in closures]
        self.M = robot.velocity_map
        self.m = sum(c.size for c in closures)
        # revolute and prismatic joints only: Pinocchio's q is the user's (no cos/sin pairs),
        # so the sweep's many residuals skip robot.to_pinocchio's checks and conversions
        self.identity = robot.nq == robot.dof and all(
            j.type in ("revolute", "prismatic") and j.mimic is None and j.idx_q == j.dof_index
            for j in robot.joints
        )

    def residual(self, theta: np.ndarray, *, jacobian: bool = False):
        """-> c (m,), and C (m, dof) when ``jacobian``."""
        model, data = self.model, self.data
        qp = theta if self.identity else self.robot.to_pinocchio(theta)
        if jacobian:
            pin.computeJointJacobians(model, data, qp)
        else:
            pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacements(model, data)
        c = np.zeros(self.m)
        C = np.zeros((self.m, self.robot.dof)) if jacobian else None
        row = 0
        for closure, (fa, fb) in zip(self.closures, self.fids):
            Ta, Tb = data.oMf[fa], data.oMf[fb]
            if closure.kind == "3d":
                c[row : row + 3] = Ta.translation - Tb.translation
                if jacobian:
                    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
                    Ja = pin.getFrameJacobian(model, data, fa, lwa).reshape(6, model.nv)
                    Jb = pin.getFrameJacobian(model, data, fb, lwa).reshape(6, model.nv)
                    C[row : row + 3] = (Ja[:3] - Jb[:3]) @ self.M
                row += 3
            else:
                Tab = Ta.actInv(Tb)
                c[row : row + 6] = pin.log6(Tab).vector
                if jacobian:
                    loc = pin.ReferenceFrame.LOCAL
                    Ja = pin.getFrameJacobian(model, data, fa, loc).reshape(6, model.nv)
                    Jb = pin.getFrameJacobian(model, data, fb, loc).reshape(6, model.nv)
                    rel = Jb - Tab.inverse().action @ Ja  # B's motion relative to A, in B
                    C[row : row + 6] = pin.Jlog6(Tab) @ rel @ self.M
                row += 6
        return (c, C) if jacobian else c


def _lstsq(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Minimum-norm least-squares solution of ``A x = b`` by SVD, singular values below
    ``RANK_RTOL * sigma_max`` treated as zero (the rank-revealing solve)."""
    if A.size == 0:
        return np.zeros((A.shape[1], *b.shape[1:]))
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    keep = s > RANK_RTOL * (s[0] if s.size else 0.0)
    if not keep.any():
        return np.zeros((A.shape[1], *b.shape[1:]))
    Ub = U[:, keep].T @ b
    return Vt[keep].T @ (Ub / s[keep].reshape((-1,) + (1,) * (Ub.ndim - 1)))


def _rank(A: np.ndarray) -> int:
    if A.size == 0:
        return 0
    s = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(s > RANK_RTOL * s[0])) if s[0] > 0 else 0


def _newton(
    closure: _Closure,
    theta: np.ndarray,
    free: np.ndarray,
    *,
    tol: float = 1e-14,
    max_iter: int = 30,
) -> tuple[np.ndarray, float]:
    """Gauss-Newton on the coordinates ``free`` (others fixed) with rank-revealing steps and
    a backtracking line search. -> (theta, final residual norm)."""
    theta = theta.copy()
    c, C = closure.residual(theta, jacobian=True)
    norm = float(np.linalg.norm(c))
    for _ in range(max_iter):
        if norm <= tol:
            break
        step = -_lstsq(C[:, free], c)
        t = 1.0
        while t > 1e-4:
            trial = theta.copy()
            trial[free] += t * step
            c_trial = closure.residual(trial)
            n_trial = float(np.linalg.norm(c_trial))
            if n_trial < norm:
                break
            t *= 0.5
        else:
            break
        theta = trial
        c, C = closure.residual(theta, jacobian=True)
        norm = float(np.linalg.norm(c))
    return theta, norm


# --------------------------------------------------------------------------------------------
# Assembly


@dataclass(frozen=True)
class ClosedConfiguration:
    """An assembled configuration of a closed-chain robot.

    Attributes:
        actuated: (n_a,) actuated joint positions [rad or m], in ``loops.actuated`` order.
        joints: (dof,) every tree joint's position [rad or m], in ``robot.dof_names`` order.
        residual: largest closure error [m or rad] (below :data:`CLOSURE_TOL`).
        names: (dof,) the tree's joint names.
    """

    actuated: np.ndarray
    joints: np.ndarray
    residual: float
    names: tuple[str, ...]

    @property
    def by_name(self) -> dict[str, float]:
        """``{joint name: position}`` of every joint (what ``--q name=value,...`` accepts)."""
        return {n: float(v) for n, v in zip(self.names, self.joints)}

    def to_dict(self) -> dict:
        return {
            "actuated": self.actuated.tolist(),
            "joints": self.by_name,
            "residual": float(self.residual),
        }


def _loops_of(robot: Robot) -> Loops:
    loops = getattr(robot, "loops", None)
    if loops is None:
        raise RobojacError(f"robot {robot.name!r} has no loop closures (it is an open chain)")
    return loops


def require_open_chain(robot: Robot, what: str) -> None:
    """Raise :class:`RobojacError` when ``robot`` has loop closures and ``what`` (an analysis)
    treats every joint as independent: its results would describe the tree, not the
    mechanism."""
    loops = getattr(robot, "loops", None)
    if loops is not None:
        raise RobojacError(
            f"{what} does not handle closed chains yet: robot {robot.name!r} has "
            f"{len(loops.closures)} loop closures ({loops.source}); README.md lists what "
            "robojac analyses on closed chains"
        )


def _closure(robot: Robot) -> _Closure:
    cache = robot.__dict__.get("_loop_closure")
    loops = _loops_of(robot)
    if cache is None or cache.robot is not robot or cache.closures is not loops.closures:
        cache = _Closure(robot, loops.closures)
        robot.__dict__["_loop_closure"] = cache
    return cache


def closure_residual(robot: Robot, theta: Sequence[float] | np.ndarray) -> np.ndarray:
    """(m,) closure residual at tree joint positions ``theta`` (dof,): 3 rows [m] per ``3d``
    loop, 6 rows ``(v; omega)`` [m, rad] per ``6d`` loop (see the module docstring)."""
    return _closure(robot).residual(robot.as_array(theta))


def constraint_jacobian(robot: Robot, theta: Sequence[float] | np.ndarray) -> np.ndarray:
    """(m, dof) Jacobian of :func:`closure_residual` in the tree's user joint rates."""
    return _closure(robot).residual(robot.as_array(theta), jacobian=True)[1]


def _actuated_values(robot: Robot, q: Sequence[float] | np.ndarray) -> np.ndarray:
    loops = _loops_of(robot)
    try:
        arr = np.asarray(q, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidConfiguration(
            f"actuated joint positions of robot {robot.name!r} must be numbers, got {q!r}"
        ) from None
    if arr.size != len(loops.actuated):
        raise InvalidConfiguration(
            f"robot {robot.name!r} is a closed chain with {len(loops.actuated)} actuated joints "
            f"({', '.join(loops.actuated)}); got {arr.size} joint positions (give the actuated "
            f"joints in this order, or every joint by name: {', '.join(robot.dof_names)})"
        )
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise InvalidConfiguration(
            f"joint position {loops.actuated[bad[0]]!r} of robot {robot.name!r} is "
            f"{arr[bad[0]]}: joint positions must be finite"
        )
    return arr


def assemble(
    robot: Robot,
    actuated: Sequence[float] | np.ndarray,
    *,
    start: Sequence[float] | np.ndarray | None = None,
) -> ClosedConfiguration:
    """Close the loops for the given actuator positions.

    The passive joints are solved by Gauss-Newton with rank-revealing steps, continuing from
    ``start`` (tree joint positions of an assembled configuration; default: the reference
    assembly) while the actuators move there in steps, so the result is the assembly nearest
    the start (the same branch, e.g. the same elbow posture).

    Args:
        robot: a closed-chain robot.
        actuated: (n_a,) actuated joint positions [rad or m], ``robot.loops.actuated`` order.
        start: (dof,) tree joint positions to continue from.

    Raises:
        InvalidConfiguration: wrong number of values, not finite.
        AssemblyError: the loops cannot be closed there (out of reach, or across a
            singularity from the start), naming the actuator positions and the residual.
    """
    loops = _loops_of(robot)
    target = _actuated_values(robot, actuated)
    closure = _closure(robot)
    theta = loops.reference.copy() if start is None else robot.as_array(start).copy()
    a_idx, p_idx = loops.actuated_index, loops.passive_index
    a0 = theta[a_idx].copy()
    distance = float(np.max(np.abs(target - a0))) if target.size else 0.0
    # continuation: actuator steps of at most _STEP, halved while Newton fails to close the
    # loops or the passive joints jump (a jump would land on another assembly branch)
    h = h_max = min(1.0, _STEP / distance) if distance > 0 else 1.0
    done = 0.0
    while done < 1.0:
        s = min(1.0, done + h)
        trial = theta.copy()
        trial[a_idx] = a0 + (target - a0) * s
        trial, norm = _newton(closure, trial, p_idx)
        jump = float(np.max(np.abs(trial[p_idx] - theta[p_idx]))) if p_idx.size else 0.0
        if norm <= CLOSURE_TOL and (jump <= _MAX_JUMP or h * distance <= _STEP * 1e-3):
            theta, done = trial, s
            h = min(2 * h, h_max)
            continue
        h /= 2
        if h * max(distance, 1.0) < 1e-6:
            break
    c = closure.residual(theta)
    residual = float(np.max(np.abs(c))) if c.size else 0.0
    if residual > CLOSURE_TOL or not np.allclose(theta[a_idx], target, atol=1e-12, rtol=0):
        values = ", ".join(f"{n}={v:.6g}" for n, v in zip(loops.actuated, target))
        raise AssemblyError(
            f"robot {robot.name!r} cannot be assembled at {values}: the loops stay open by "
            f"{residual:.3g} (m or rad) continuing from the "
            f"{'reference assembly' if start is None else 'given start'} (out of reach, or a "
            "singularity lies between)"
        )
    return ClosedConfiguration(target.copy(), theta, residual, tuple(robot.dof_names))


def check_closed(robot: Robot, theta: Sequence[float] | np.ndarray) -> ClosedConfiguration:
    """Check that tree joint positions ``theta`` (dof,) close every loop.

    Raises:
        AssemblyError: a closure is open by more than :data:`CLOSURE_TOL`, naming the loop.
    """
    loops = _loops_of(robot)
    theta = robot.as_array(theta)
    c = _closure(robot).residual(theta)
    row = 0
    for cl in loops.closures:
        err = float(np.max(np.abs(c[row : row + cl.size])))
        if err > CLOSURE_TOL:
            raise AssemblyError(
                f"robot {robot.name!r}: the given joint positions leave loop {cl.name} "
                f"({cl.kind}) open by {err:.3g} (m or rad); give only the actuated joints "
                f"({', '.join(loops.actuated)}) to have robojac close the loops"
            )
        row += cl.size
    residual = float(np.max(np.abs(c))) if c.size else 0.0
    return ClosedConfiguration(
        theta[loops.actuated_index].copy(), theta.copy(), residual, tuple(robot.dof_names)
    )


def configuration(robot: Robot, q: Any, *, start: Any = None) -> ClosedConfiguration:
    """Joint positions of a closed-chain robot as users give them -> an assembled
    configuration.

    ``q`` is one of: the actuated joint positions (a sequence in ``loops.actuated`` order, or a
    dict of exactly the actuated joints), which are assembled (:func:`assemble`); every tree
    joint by name (a dict with all of ``robot.dof_names``), which is checked
    (:func:`check_closed`); or a :class:`ClosedConfiguration`.

    Raises:
        InvalidConfiguration: unknown names, a partial set of joints, wrong length.
        AssemblyError: the loops cannot be closed / are not closed.
    """
    loops = _loops_of(robot)
    if isinstance(q, ClosedConfiguration):
        return q
    if isinstance(q, Mapping):
        keys = set(q)
        if keys == set(loops.actuated):
            return assemble(robot, [q[n] for n in loops.actuated], start=start)
        if keys == set(robot.dof_names):
            return check_closed(robot, dict(q))
        unknown = sorted(k for k in keys if k not in robot.dof_names)
        if unknown:
            _, hint = _close_matches(str(unknown[0]), list(robot.dof_names))
            raise InvalidConfiguration(
                f"robot {robot.name!r} has no joint {unknown[0]!r}.{hint} "
                f"Valid: {', '.join(robot.dof_names)}"
            )
        missing_a = [n for n in loops.actuated if n not in keys]
        missing = [n for n in robot.dof_names if n not in keys]
        raise InvalidConfiguration(
            f"robot {robot.name!r} is a closed chain: give every actuated joint "
            f"({', '.join(loops.actuated)}; missing {', '.join(missing_a) or 'none'}) and no "
            f"other, or every joint (missing {', '.join(missing)})"
        )
    return assemble(robot, q, start=start)


# --------------------------------------------------------------------------------------------
# The closed-chain Jacobian


def rate_map(robot: Robot, config: ClosedConfiguration) -> np.ndarray:
    """(dof, n_a) matrix S with ``dtheta = S dtheta_a``: every tree joint's rate from the
    actuator rates on the constraint manifold (``S[a] = I``, ``S[p] = -C_p^+ C_a``).

    Raises:
        AssemblyError: the passive joints are not determined by the actuators there (a parallel
            singularity: ``C_p`` loses column rank); :func:`robojac.singularity` says more.
    """
    loops = _loops_of(robot)
    C = constraint_jacobian(robot, config.joints)
    p_idx = loops.passive_index
    if _rank(C[:, p_idx]) < p_idx.size:
        raise AssemblyError(
            f"robot {robot.name!r} is at a parallel singularity at "
            + ", ".join(f"{n}={v:.6g}" for n, v in zip(loops.actuated, config.actuated))
            + ": the passive joints can move with the actuators locked, so the actuator rates "
            "do not determine the motion (see `robojac singularity`)"
        )
    return least_squares_rate_map(robot, C)


def least_squares_rate_map(robot: Robot, C: np.ndarray) -> np.ndarray:
    """(dof, n_a) ``S = [I; -C_p^+ C_a]`` from the (m, dof) constraint Jacobian ``C``, the
    passive rates by the rank-revealing least-squares solve and without :func:`rate_map`'s
    rank check: at a parallel singularity, the minimum-norm passive rates."""
    loops = _loops_of(robot)
    a_idx, p_idx = loops.actuated_index, loops.passive_index
    S = np.zeros((robot.dof, a_idx.size))
    S[a_idx] = np.eye(a_idx.size)
    S[p_idx] = -_lstsq(C[:, p_idx], C[:, a_idx])
    return S


def closed_jacobian(
    robot: Robot,
    q: Any,
    frame: str | None = None,
    reference: str = "local_world_aligned",
) -> np.ndarray:
    """Frame Jacobian of a closed mechanism: (6, n_a), one column per actuated joint.

    ``J_tree(theta) @ S`` with ``S`` from :func:`rate_map`, at the assembly of ``q`` (see
    :func:`configuration`). Rows as in :func:`robojac.jacobian` for ``reference``.
    """
    from robojac.jacobian import tree_jacobian

    config = configuration(robot, q)
    S = rate_map(robot, config)
    return tree_jacobian(robot, config.joints, frame, reference) @ S


def numerical_closed_jacobian(
    robot: Robot,
    q: Any,
    frame: str | None = None,
    reference: str = "local_world_aligned",
    *,
    eps: float = 1e-6,
) -> np.ndarray:
    """Central differences on the constraint manifold: move one actuator by ``+-eps``, close
    the loops again from the assembly of ``q``, and difference the frame pose (as
    :func:`robojac.numerical_jacobian` does for a tree). Shares no code with
    :func:`closed_jacobian` beyond the assembly and the forward kinematics.

    Returns:
        (6, n_a) array in the layout of :func:`closed_jacobian`.
    """
    from robojac.jacobian import check_reference

    ref = check_reference(reference)
    return numerical_closed_all_references(robot, q, frame, eps=eps)[ref]


def numerical_closed_all_references(
    robot: Robot, q: Any, frame: str | None = None, *, eps: float = 1e-6
) -> dict[str, np.ndarray]:
    """All four references of :func:`numerical_closed_jacobian` from one set of re-assembled
    poses: ``{reference: (6, n_a)}``."""
    from robojac.jacobian import _PIN_REFERENCE, _fd_columns, twist_to_screw

    config = configuration(robot, q)
    fid = robot.frame_id(frame)
    model = robot.model
    data = model.createData()

    def pose(theta: np.ndarray) -> pin.SE3:
        pin.framesForwardKinematics(model, data, robot.to_pinocchio(theta))
        return pin.SE3(data.oMf[fid])

    n_a = config.actuated.size
    plus, minus = [], []
    for k in range(n_a):
        step = eps * np.eye(n_a)[k]
        plus.append(pose(assemble(robot, config.actuated + step, start=config.joints).joints))
        minus.append(pose(assemble(robot, config.actuated - step, start=config.joints).joints))
    T0 = pose(config.joints)
    out = {ref: _fd_columns(T0, plus, minus, ref, eps) for ref in _PIN_REFERENCE}
    out["screw"] = twist_to_screw(out["world"])
    return out


def closed_all_references(robot: Robot, q: Any, frame: str | None = None) -> dict[str, np.ndarray]:
    """:func:`closed_jacobian` in all four references at once: ``{reference: (6, n_a)}``."""
    from robojac.jacobian import all_references

    config = configuration(robot, q)
    S = rate_map(robot, config)
    return {ref: J @ S for ref, J in all_references(robot, config.joints, frame).items()}


def sample_assemblies(
    robot: Robot, samples: int, seed: int | None = 0, *, spread: float = 0.1
) -> np.ndarray:
    """(samples + 1, dof) assembled tree configurations: the reference assembly, then seeded
    random ones with each actuator within ``spread`` [rad or m] (clipped to its limits) of the
    reference, each continued from the reference (draws that cannot be assembled, or that sit
    at a parallel singularity, are drawn again, up to 20 times per sample)."""
    loops = _loops_of(robot)
    rng = np.random.default_rng(seed)
    a_idx = loops.actuated_index
    base = loops.reference[a_idx]
    lo, hi = robot.lower[a_idx], robot.upper[a_idx]
    out = [loops.reference.copy()]
    for _ in range(int(samples)):
        for _attempt in range(20):
            qa = np.clip(base + rng.uniform(-spread, spread, base.size), lo, hi)
            try:
                config = assemble(robot, qa)
                rate_map(robot, config)
            except AssemblyError:
                continue
            out.append(config.joints)
            break
        else:
            raise AssemblyError(
                f"robot {robot.name!r}: no assembly found within {spread:g} of the reference "
                "actuator positions in 20 draws"
            )
    return np.array(out)
