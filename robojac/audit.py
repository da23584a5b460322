"""The audit: Pinocchio's frame Jacobians against the chapter's joint screws and finite
differences, and a diagnosis of any mismatch in terms of the usual convention mix-ups.

Three independent computations of the same Jacobian meet here:

* **Pinocchio** (:func:`robojac.jacobian`) in its three references ``world``, ``local`` and
  ``local_world_aligned`` and robojac's ``screw`` reordering;
* **the screw construction** (:func:`robojac.screw_jacobian`, numpy from the URDF);
* **finite differences on the manifold** (:func:`robojac.numerical_jacobian`).

Pinocchio's matrices are converted to the book's screw form ``(omega; s)`` with the frame pose
from the *numpy* forward kinematics (``local``: the adjoint of exercise 6.6;
``local_world_aligned``: ``s = v - omega x p``, the velocity of the body point at the world
origin instead of the frame origin ``p``) and compared with the screw construction; finite
differences are compared with each reference directly.

When two matrices disagree, :func:`diagnose` tries the explanations Pinocchio users meet most:
another reference (``this equals WORLD, not LOCAL_WORLD_ALIGNED``), the ``(v; omega)`` vs
``(omega; s)`` row order, a negated linear part, the velocity of another point, and per column a
flipped joint axis, a missing joint, a mimic follower left out or a wrong multiplier, or two
joints' columns swapped.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from robojac._ties import first_max_index
from robojac.exceptions import InvalidArgument
from robojac.jacobian import (
    REFERENCES,
    all_references,
    check_reference,
    numerical_all_references,
    twist_to_screw,
)
from robojac.model import JointPositions, Robot, load
from robojac.screws import (
    _assemble,
    _chain,
    _frame_link,
    _state,
    adjoint_screw,
    joint_screws,
    skew,
    transform_frame_to_world,
)

__all__ = [
    "PAIRS",
    "AuditResult",
    "Diagnosis",
    "Worst",
    "audit",
    "convert_reference",
    "diagnose",
    "from_screw",
    "to_screw",
]

PAIRS: tuple[str, ...] = ("screw_vs_pinocchio", "finite_difference_vs_pinocchio")
CLOSED_PAIR = "closed_chain_vs_manifold"
"""The extra pair of a closed-chain robot: its closed-chain Jacobian (one column per actuator)
against central differences on the constraint manifold (move an actuator, re-close the loops,
difference the frame pose), tolerance ``fd_tol``."""
MUJOCO_PAIR = "mujoco_vs_pinocchio"
"""The extra pair of a robot loaded from MJCF when ``mujoco`` is installed: MuJoCo's ``mj_jac``
(from the original file, no code shared with Pinocchio) against Pinocchio's tree Jacobian in
``local_world_aligned``, for every audited frame that is a MuJoCo body or site; tolerance
``screw_tol``."""
"""The compared pairs, as named in :class:`AuditResult` and the JSON output."""

_ROUNDING = 1e-12  # [-] relative size of differences that are rounding, not convention

LABELS = {
    "world": "WORLD",
    "local": "LOCAL",
    "local_world_aligned": "LOCAL_WORLD_ALIGNED",
    "screw": "SCREW (omega; s)",
}
"""How a reference is named in messages (Pinocchio's enum names)."""


# --------------------------------------------------------------------------------------------
# Conversions between references


def _pose(T) -> np.ndarray:
    """(4, 4) array from a (4, 4) array or a ``pin.SE3``."""
    if hasattr(T, "homogeneous"):
        return np.asarray(T.homogeneous, dtype=float)
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise InvalidArgument(f"a frame pose must be a (4, 4) transform, got shape {T.shape}")
    return T


def to_screw(J: np.ndarray, reference: str, T_frame_to_world) -> np.ndarray:
    """Convert a Jacobian in ``reference`` to the book's screw form ``(omega; s)``.

    Args:
        J: (6, n) Jacobian in ``reference`` (rows ``(v; omega)``, or ``(omega; s)`` for
            ``"screw"``).
        reference: its reference.
        T_frame_to_world: the frame's pose, (4, 4) or ``pin.SE3``.

    Returns:
        (6, n) rows ``(omega; s)``: ``s`` is the velocity of the body point at the world origin.
    """
    ref = check_reference(reference)
    J = np.asarray(J, dtype=float)
    T = _pose(T_frame_to_world)
    if ref == "screw":
        return J.copy()
    S = twist_to_screw(J)  # (omega; v) in the reference's axes and point
    if ref == "world":
        return S
    if ref == "local":  # body twist -> spatial twist (exercise 6.6's adjoint)
        return adjoint_screw(T) @ S
    out = S.copy()  # local_world_aligned: v is the frame origin's velocity, world axes
    out[3:] = S[3:] + skew(T[:3, 3]) @ S[:3]  # s = v - omega x p = v + p x omega
    return out


def from_screw(S: np.ndarray, reference: str, T_frame_to_world) -> np.ndarray:
    """Inverse of :func:`to_screw`: a screw-form ``(omega; s)`` Jacobian in ``reference``."""
    ref = check_reference(reference)
    S = np.asarray(S, dtype=float)
    T = _pose(T_frame_to_world)
    if ref == "screw":
        return S.copy()
    if ref == "world":
        return twist_to_screw(S)
    if ref == "local":
        return twist_to_screw(np.linalg.solve(adjoint_screw(T), S))
    out = S.copy()
    out[3:] = S[3:] - skew(T[:3, 3]) @ S[:3]  # v = s + omega x p
    return twist_to_screw(out)


def convert_reference(J: np.ndarray, source: str, target: str, T_frame_to_world) -> np.ndarray:
    """Re-express a frame Jacobian given in ``source`` in ``target`` (any two of
    ``world``, ``local``, ``local_world_aligned``, ``screw``) for the frame pose given."""
    return from_screw(to_screw(J, source, T_frame_to_world), target, T_frame_to_world)


# --------------------------------------------------------------------------------------------
# Diagnosis


@dataclass(frozen=True)
class Diagnosis:
    """Why two Jacobians of the same frame differ.

    Attributes:
        reference: the reference ``actual`` was claimed to be in.
        max_error: largest absolute entry of ``actual - expected``.
        joint: the user DoF whose column differs most (None when they agree).
        convention: the whole-matrix explanation found, e.g. ``"world"`` (it is that reference),
            ``"ordering"`` (rows ``(v; omega)`` vs ``(omega; s)``), ``"linear_sign"``,
            ``"negated"``, ``"point"``, ``"transposed"``; None if none or if they agree.
        columns: the user DoFs whose columns differ by more than the tolerance.
        findings: the explanations, one sentence each; the first is the headline.
    """

    reference: str
    max_error: float
    joint: str | None
    convention: str | None
    columns: tuple[str, ...]
    findings: tuple[str, ...]

    @property
    def ok(self) -> bool:
        """The matrices agree within the tolerance."""
        return not self.columns and self.convention is None

    @property
    def text(self) -> str:
        """The findings as one paragraph."""
        return " ".join(self.findings)

    def __str__(self) -> str:
        return self.text

    def to_dict(self) -> dict:
        return {
            "reference": self.reference,
            "max_error": self.max_error,
            "joint": self.joint,
            "convention": self.convention,
            "columns": list(self.columns),
            "findings": list(self.findings),
            "text": self.text,
        }


def _fmt(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in np.asarray(v).reshape(-1)) + ")"


def diagnose(
    expected: np.ndarray,
    actual: np.ndarray,
    robot: Robot,
    q: JointPositions,
    frame: str | None = None,
    *,
    reference: str = "screw",
    tol: float = 1e-6,
) -> Diagnosis:
    """Explain how ``actual`` differs from the trusted ``expected`` Jacobian of ``frame``.

    Both are claimed to be in ``reference``. The hypotheses tried, in order: ``actual`` is the
    Jacobian in another reference; in another row order (``(v; omega)`` vs ``(omega; s)``);
    with its linear rows negated (``v x u`` for ``u x v``) or wholly negated; the velocity of
    another point (angular rows agree, the linear rows fit ``omega x c`` for one point ``c``).
    Failing those, column by column: a flipped axis (column negated), a missing joint (zero
    column), a mimic follower's motion left out of its leader's column or added without its
    multiplier, a scaled column, another joint's column (joint order).

    Args:
        expected: (6, dof) the trusted matrix (e.g. the screw construction in ``reference``).
        actual: (6, dof) the matrix to explain.
        robot: the robot; q: the user joint positions both were computed at.
        frame: the frame (default: the tool).
        reference: what ``actual`` claims to be: ``world``, ``local``, ``local_world_aligned``
            or ``screw``.
        tol: absolute tolerance for "equal".

    Returns:
        A :class:`Diagnosis`; ``str()`` of it is a readable paragraph.
    """
    ref = check_reference(reference)
    expected = np.asarray(expected, dtype=float)
    actual = np.asarray(actual, dtype=float)
    names = robot.dof_names
    if actual.shape != expected.shape:
        if actual.T.shape == expected.shape and np.allclose(actual.T, expected, atol=tol):
            return Diagnosis(
                ref,
                float(np.abs(actual.T - expected).max()),
                None,
                "transposed",
                (),
                (f"the matrix is transposed: shape {actual.shape}, expected {expected.shape}.",),
            )
        raise InvalidArgument(
            f"diagnose: shapes differ: actual {actual.shape}, expected {expected.shape}"
        )
    diff = np.abs(actual - expected)
    err = float(diff.max()) if diff.size else 0.0
    col_err = diff.max(axis=0) if diff.size else np.zeros(0)
    worst = names[first_max_index(col_err)] if col_err.size and err > 0 else None
    bad = tuple(names[k] for k in np.flatnonzero(col_err > tol))
    if not bad:
        return Diagnosis(
            ref,
            err,
            None,
            None,
            (),
            (f"agrees with the expected {LABELS[ref]} matrix within {tol:g} (largest {err:.2g}).",),
        )

    scale = max(1.0, float(np.abs(expected).max()))
    if err <= _ROUNDING * scale:
        return Diagnosis(
            ref,
            err,
            worst,
            None,
            bad,
            (
                f"the differences (up to {err:.2g}) are at floating-point rounding level: the "
                f"tolerance {tol:g} is tighter than double precision allows.",
            ),
        )

    def close(a: np.ndarray, b: np.ndarray) -> bool:
        return bool(np.abs(a - b).max() <= tol) if a.size else True

    T = transform_frame_to_world(robot, q, frame)
    screw = to_screw(expected, ref, T)
    cand = {r: from_screw(screw, r, T) for r in REFERENCES}
    out: list[str] = []
    label = LABELS[ref]

    def found(key: str, message: str) -> Diagnosis:
        return Diagnosis(ref, err, worst, key, bad, (message,))

    # another reference (WORLD and SCREW differ only by the row order: said below)
    for r in REFERENCES:
        if r != ref and {r, ref} != {"world", "screw"} and close(actual, cand[r]):
            also = [
                LABELS[o]
                for o in REFERENCES
                if o not in (r, ref) and {o, ref} != {"world", "screw"} and close(actual, cand[o])
            ]
            more = f" (and {', '.join(also)} at this configuration)" if also else ""
            return found(r, f"this equals {LABELS[r]}{more}, not {label}.")
    # the row order
    rows_of = "(omega; s)" if ref == "screw" else "(v; omega)"
    other_rows = "(v; omega)" if ref == "screw" else "(omega; v)"
    for r in (ref, *[o for o in REFERENCES if o != ref]):
        if close(actual, twist_to_screw(cand[r])):
            if r == ref or {r, ref} == {"world", "screw"}:
                msg = (
                    f"(v; omega) vs (omega; s) ordering: the rows are {other_rows}, "
                    f"{label} has them {rows_of}."
                )
            else:
                msg = (
                    f"this equals {LABELS[r]} with its rows in the other order "
                    f"((v; omega) vs (omega; s) ordering), not {label}."
                )
            return found("ordering", msg)
    lin = slice(3, 6) if ref == "screw" else slice(0, 3)
    ang = slice(0, 3) if ref == "screw" else slice(3, 6)
    flipped = cand[ref].copy()
    flipped[lin] *= -1
    if close(actual, flipped):
        what = "s = v x u instead of u x v" if ref in ("screw", "world") else "v negated"
        return found(
            "linear_sign",
            f"the linear rows have the opposite sign ({what}); the angular rows agree.",
        )
    if expected.shape[0] == expected.shape[1] and close(actual, expected.T):
        return found("transposed", "the matrix is transposed (rows are joints).")
    if close(actual, -cand[ref]):
        return found("negated", "every entry is negated (all joint axes flipped?).")
    if ref != "local" and close(actual[ang], cand[ref][ang]):
        # linear rows of the point c instead: v_c - v_ref = omega x (c - c_ref)
        W = cand[ref][ang]
        A = np.vstack([skew(W[:, k]) for k in range(W.shape[1])])
        d = (actual[lin] - cand[ref][lin]).T.reshape(-1)
        sol, *_ = np.linalg.lstsq(A, d, rcond=None)
        if np.abs(A @ sol - d).max() <= tol and np.linalg.norm(sol) > tol:
            base = T[:3, 3] if ref == "local_world_aligned" else np.zeros(3)
            point = "the frame origin" if ref == "local_world_aligned" else "the world origin"
            return found(
                "point",
                f"the angular rows agree; the linear rows are the velocity of the point "
                f"{_fmt(base + sol)} [m, world axes], not of {point} ({label}).",
            )

    # column by column
    _, link = _frame_link(robot, frame)
    chain = set(_chain(robot, link))
    followers: dict[int, list] = {}
    for s in joint_screws(robot, q):
        if s.leader is not None and s.name in chain:
            followers.setdefault(s.dof_index, []).append(s)
    for name in bad:
        k = names.index(name)
        a, e = actual[:, k], expected[:, k]
        e_norm = float(np.linalg.norm(e))
        if close(a, -e):
            out.append(f"axis of joint {name} flipped (its column is negated).")
            continue
        if float(np.abs(a).max()) <= tol:
            out.append(
                f"the column of joint {name} is zero: the joint is missing from the chain "
                f"of this frame (its expected column is {_fmt(e)})."
            )
            continue
        if e_norm <= tol:
            out.append(
                f"joint {name} does not move this frame, yet its column is {_fmt(a)} "
                "(a joint outside the chain?)."
            )
            continue
        explained = False
        for s in followers.get(k, []):
            c = from_screw(s.multiplier * s.screws, ref, T)[:, 0]
            if close(a, e - c):
                out.append(
                    f"the motion of mimic joint {s.name} (multiplier {s.multiplier:g}) is "
                    f"missing from the column of its leader {name}."
                )
                explained = True
            elif abs(s.multiplier) > 0 and close(a, e - c + c / s.multiplier):
                out.append(
                    f"the mimic multiplier {s.multiplier:g} of joint {s.name} is not applied "
                    f"in the column of its leader {name}."
                )
                explained = True
        if explained:
            continue
        scale = float(a @ e) / e_norm**2
        if close(a, scale * e):
            out.append(
                f"the column of joint {name} is scaled by {scale:.4g} "
                "(a wrong mimic multiplier, gear ratio or unit?)."
            )
            continue
        others = [m for m in range(expected.shape[1]) if m != k and close(a, expected[:, m])]
        if others:
            out.append(
                f"the column of joint {name} is the column of joint {names[others[0]]} "
                "(joint order?)."
            )
            continue
        as_ref = [r for r in REFERENCES if r != ref and close(a, cand[r][:, k])]
        if as_ref:
            out.append(f"the column of joint {name} is its {LABELS[as_ref[0]]} column.")
            continue
        out.append(
            f"the column of joint {name} differs by up to {float(np.abs(a - e).max()):.3g} "
            "(no known convention explains it)."
        )
    return Diagnosis(ref, err, worst, None, bad, tuple(out))


# --------------------------------------------------------------------------------------------
# The audit


@dataclass(frozen=True)
class Worst:
    """The largest discrepancy of one compared pair.

    Attributes:
        pair: ``"screw_vs_pinocchio"`` or ``"finite_difference_vs_pinocchio"``.
        error: largest absolute entry difference [m/s or rad/s per unit joint rate].
        frame: the frame it occurred at.
        reference: the Pinocchio reference it occurred in.
        configuration: index of the configuration (0 is the zero configuration).
        q: (dof,) the user joint positions [rad or m].
        joint: the user DoF whose column differs most.
        diagnosis: the explanation when ``error`` exceeds the tolerance, else None.
    """

    pair: str
    error: float
    frame: str
    reference: str
    configuration: int
    q: np.ndarray
    joint: str | None
    diagnosis: Diagnosis | None = None

    def to_dict(self) -> dict:
        return {
            "pair": self.pair,
            "error": self.error,
            "frame": self.frame,
            "reference": self.reference,
            "configuration": self.configuration,
            "q": self.q.tolist(),
            "joint": self.joint,
            "diagnosis": None if self.diagnosis is None else self.diagnosis.to_dict(),
        }


@dataclass(frozen=True)
class AuditResult:
    """The outcome of :func:`audit`.

    Attributes:
        robot: robot name.
        frames: the audited frames.
        samples: number of random configurations (the zero configuration comes on top).
        seed: the random seed.
        configurations: number of configurations checked (``samples + 1``).
        screw_tol: tolerance of screw construction vs Pinocchio [-, absolute].
        fd_tol: tolerance of finite differences vs Pinocchio [-, absolute].
        screw_vs_pinocchio: largest difference between the screw construction and Pinocchio's
            matrices converted to the screw form, over frames, configurations and references.
        finite_difference_vs_pinocchio: largest difference between finite differences and
            Pinocchio, over frames, configurations and references.
        per_reference: ``{reference: {pair: largest difference}}``.
        per_frame: ``{frame: {pair: largest difference}}``.
        worst: ``{pair: Worst}``, with a diagnosis where the tolerance is exceeded.
        dof_names: the column labels (user DoFs).
        closed_chain_vs_manifold: for a closed-chain robot, the largest difference between
            the closed-chain Jacobian and differences on the constraint manifold (then every
            configuration is an assembly: the reference and ``samples`` assemblies near it,
            and the two tree pairs check each serial path there); None for an open tree.
        mujoco_vs_pinocchio: for a MJCF robot with ``mujoco`` installed, the largest difference
            between MuJoCo's ``mj_jac`` and Pinocchio's tree Jacobian (``local_world_aligned``)
            over the frames MuJoCo knows (bodies, sites); None otherwise.
    """

    robot: str
    frames: tuple[str, ...]
    samples: int
    seed: int | None
    configurations: int
    screw_tol: float
    fd_tol: float
    screw_vs_pinocchio: float
    finite_difference_vs_pinocchio: float
    per_reference: dict[str, dict[str, float]] = field(default_factory=dict)
    per_frame: dict[str, dict[str, float]] = field(default_factory=dict)
    worst: dict[str, Worst] = field(default_factory=dict)
    dof_names: tuple[str, ...] = ()
    closed_chain_vs_manifold: float | None = None
    mujoco_vs_pinocchio: float | None = None

    @property
    def tolerances(self) -> dict[str, float]:
        """``{pair: tolerance}``."""
        out = _tolerances(self.screw_tol, self.fd_tol)
        if self.closed_chain_vs_manifold is not None:
            out[CLOSED_PAIR] = self.fd_tol
        if self.mujoco_vs_pinocchio is not None:
            out[MUJOCO_PAIR] = self.screw_tol
        return out

    @property
    def passed(self) -> dict[str, bool]:
        """``{pair: largest difference within its tolerance}``."""
        tols = self.tolerances
        return {p: bool(e <= tols[p]) for p, e in self.max_error.items()}

    @property
    def ok(self) -> bool:
        """Both pairs within their tolerances."""
        return all(self.passed.values())

    @property
    def max_error(self) -> dict[str, float]:
        """``{pair: largest difference}``."""
        out = {
            "screw_vs_pinocchio": self.screw_vs_pinocchio,
            "finite_difference_vs_pinocchio": self.finite_difference_vs_pinocchio,
        }
        if self.closed_chain_vs_manifold is not None:
            out[CLOSED_PAIR] = self.closed_chain_vs_manifold
        if self.mujoco_vs_pinocchio is not None:
            out[MUJOCO_PAIR] = self.mujoco_vs_pinocchio
        return out

    def to_dict(self) -> dict:
        return {
            "robot": self.robot,
            "frames": list(self.frames),
            "samples": self.samples,
            "seed": self.seed,
            "configurations": self.configurations,
            "ok": self.ok,
            "tolerances": self.tolerances,
            "max_error": self.max_error,
            "per_reference": {r: dict(v) for r, v in self.per_reference.items()},
            "per_frame": {f: dict(v) for f, v in self.per_frame.items()},
            "worst": {p: w.to_dict() for p, w in self.worst.items()},
            "dof_names": list(self.dof_names),
        }


def _tolerances(screw_tol: float, fd_tol: float) -> dict[str, float]:
    return {"screw_vs_pinocchio": screw_tol, "finite_difference_vs_pinocchio": fd_tol}


def _frames(robot: Robot, frames: str | Sequence[str] | None) -> list[str]:
    if frames is None:
        return [robot.tool_frame]
    if isinstance(frames, str):
        if frames == "all":
            return robot.frame_names
        frames = [frames]
    if not isinstance(frames, Sequence) or not all(isinstance(f, str) for f in frames):
        raise InvalidArgument(
            f"audit: frames must be a frame name or a list of names, got {frames!r}"
        )
    out = list(dict.fromkeys(frames))
    for f in out:
        robot.frame_id(f)  # FrameNotFound with close matches
    if not out:
        raise InvalidArgument("audit: no frames given")
    return out


def audit(
    robot: Robot | str,
    frames: str | Sequence[str] | None = None,
    *,
    samples: int = 20,
    seed: int | None = 0,
    screw_tol: float = 1e-9,
    fd_tol: float = 1e-6,
    progress: Callable[[int, int, str], None] | None = None,
) -> AuditResult:
    """Compare Pinocchio's frame Jacobians with the screw construction and finite differences.

    At the zero configuration and ``samples`` seeded random configurations within the limits,
    for each frame: Pinocchio's ``world``, ``local``, ``local_world_aligned`` and ``screw``
    matrices are converted to the screw form (with the numpy forward kinematics' frame pose)
    and compared with :func:`robojac.screw_jacobian`, and each is compared with
    :func:`robojac.numerical_jacobian` in the same reference (all four from one set of
    perturbed poses, :func:`robojac.jacobian.numerical_all_references`).

    Args:
        robot: a :class:`~robojac.model.Robot` or anything :func:`robojac.load` accepts.
        frames: None (the tool frame), a frame name, a list of names, or ``"all"``.
        samples: number of random configurations (>= 0).
        seed: seed of the random configurations.
        screw_tol: pass threshold for screw construction vs Pinocchio.
        fd_tol: pass threshold for finite differences vs Pinocchio.
        progress: called as ``progress(i, n, frame)`` before frame ``i`` of ``n`` (0-based).

    Returns:
        An :class:`AuditResult`; ``result.ok`` tells whether both tolerances hold.

    Raises:
        FrameNotFound: an unknown frame name.
        InvalidArgument: negative ``samples`` or tolerances.
    """
    if not isinstance(robot, Robot):
        robot = load(robot)
    try:
        whole = not isinstance(samples, bool) and int(samples) == samples
    except (TypeError, ValueError, OverflowError):
        whole = False
    if not whole or samples < 0:
        raise InvalidArgument(f"audit: samples must be a whole number >= 0, got {samples!r}")
    for name, tol in (("screw_tol", screw_tol), ("fd_tol", fd_tol)):
        if not np.isfinite(tol) or tol < 0:
            raise InvalidArgument(f"audit: {name} must be a number >= 0, got {tol!r}")
    names = _frames(robot, frames)
    closed = robot.loops is not None
    pairs = (*PAIRS, CLOSED_PAIR) if closed else PAIRS
    from robojac.mjcf import mujoco_jacobian

    mujoco_seen = False
    if robot.mjcf is not None:
        pairs = (*pairs, MUJOCO_PAIR)
    if closed:  # assemblies: the tree pairs check each serial path of the mechanism there
        from robojac.loops import (
            closed_all_references,
            numerical_closed_all_references,
            sample_assemblies,
        )

        configs = sample_assemblies(robot, int(samples), seed)
    else:
        configs = np.vstack(
            [robot.neutral()[None, :], robot.random_configurations(int(samples), seed)]
        )
    states = [_state(robot, q) for q in configs]
    per_ref = {r: dict.fromkeys(pairs, 0.0) for r in REFERENCES}
    per_frame = {f: dict.fromkeys(pairs, 0.0) for f in names}
    best: dict[str, tuple] = {}  # pair -> (error, frame, ref, c, expected, actual)

    def record(pair: str, e: float, frame: str, ref: str, c: int, expected, actual) -> None:
        per_ref[ref][pair] = max(per_ref[ref][pair], e)
        per_frame[frame][pair] = max(per_frame[frame][pair], e)
        if pair not in best or e > best[pair][0]:
            exp = expected() if callable(expected) else expected
            best[pair] = (e, frame, ref, c, exp, actual)

    for i, frame in enumerate(names):
        if progress is not None:
            progress(i, len(names), frame)
        _, link = _frame_link(robot, frame)
        chain = _chain(robot, link)
        for c, q in enumerate(configs):
            state = states[c]
            S = _assemble(robot, state, chain)  # (6, dof) (omega; s)
            T = np.eye(4) if link is None else state.T_world_link[link]
            pin_J = all_references(robot, q, frame)
            fd_J = numerical_all_references(robot, q, frame)
            for ref in REFERENCES:
                P = pin_J[ref]
                e = _max_abs(S - to_screw(P, ref, T))
                expected = lambda S=S, ref=ref, T=T: from_screw(S, ref, T)  # noqa: E731
                record("screw_vs_pinocchio", e, frame, ref, c, expected, P)
                N = fd_J[ref]
                record("finite_difference_vs_pinocchio", _max_abs(N - P), frame, ref, c, N, P)
            Jm = mujoco_jacobian(robot, q, frame) if robot.mjcf is not None else None
            if Jm is not None:  # a third implementation (MuJoCo), LWA only
                mujoco_seen = True
                P = pin_J["local_world_aligned"]
                record(MUJOCO_PAIR, _max_abs(Jm - P), frame, "local_world_aligned", c, Jm, P)
            if closed:
                named = dict(zip(robot.dof_names, q))
                Jc = closed_all_references(robot, named, frame)
                Nc = numerical_closed_all_references(robot, named, frame)
                for ref in REFERENCES:
                    e = _max_abs(Nc[ref] - Jc[ref])
                    record(CLOSED_PAIR, e, frame, ref, c, Nc[ref], Jc[ref])

    worst: dict[str, Worst] = {}
    tols = _tolerances(screw_tol, fd_tol)
    dof_names = robot.dof_names
    if closed:
        tols[CLOSED_PAIR] = fd_tol
    tols[MUJOCO_PAIR] = screw_tol
    for pair, (e, frame, ref, c, exp, act) in best.items():
        col = np.abs(act - exp).max(axis=0) if exp.size else np.zeros(0)
        columns = robot.loops.actuated if pair == CLOSED_PAIR else dof_names
        joint = columns[first_max_index(col)] if col.size and e > 0 else None
        diag = None
        if e > tols[pair] and pair in PAIRS:  # the diagnosis knows Pinocchio vs screws only
            diag = diagnose(exp, act, robot, configs[c], frame, reference=ref, tol=tols[pair])
        worst[pair] = Worst(pair, e, frame, ref, c, configs[c].copy(), joint, diag)
    return AuditResult(
        robot=robot.name,
        frames=tuple(names),
        samples=int(samples),
        seed=seed,
        configurations=len(configs),
        screw_tol=float(screw_tol),
        fd_tol=float(fd_tol),
        screw_vs_pinocchio=max(v["screw_vs_pinocchio"] for v in per_ref.values()),
        finite_difference_vs_pinocchio=max(
            v["finite_difference_vs_pinocchio"] for v in per_ref.values()
        ),
        per_reference=per_ref,
        per_frame=per_frame,
        worst=worst,
        dof_names=tuple(dof_names),
        closed_chain_vs_manifold=(
            max(v[CLOSED_PAIR] for v in per_ref.values()) if closed else None
        ),
        mujoco_vs_pinocchio=(
            max(v[MUJOCO_PAIR] for v in per_ref.values()) if mujoco_seen else None
        ),
    )


def _max_abs(A: np.ndarray) -> float:
    return float(np.abs(A).max()) if A.size else 0.0
