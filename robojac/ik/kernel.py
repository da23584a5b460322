"""The compiled kernel's side in Python: which chains it models, its packed model and workspace,
and when ``kinematics="auto"`` loads it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robojac.ik.damped import _ATTEMPT_CAP, _PLATEAU_WINDOW
from robojac.ik.restarts import _SEED_RESTARTS
from robojac.screws import skew

if TYPE_CHECKING:
    from robojac.ik.options import IKOptions
    from robojac.ik.problem import _Problem, _Static


_NUMBA: Any = None  # _Entries of robojac.ik._numba once imported (numba is a dependency)
# kinematics="auto" loads the kernel once the process has asked for this many targets: loading
# numba and the cached machine code a batch needs takes ~0.3 s (numba's import ~0.2 s, its code
# generator and runtime ~0.04 s, solve_many's machine code ~0.07 s; a first compilation on a
# machine 1 to 5 minutes, paid once: see _numba.load), the price of ~600 solves in the Pinocchio
# loop, too much for one `robojac ik` command. Both loops run the same method (the same iterates,
# tested), so the switch changes the time only.
_AUTO_AFTER = 100


_auto_targets = 0


def _auto_kernel(st: _Static, targets: int) -> _Kernel | None:
    """The kernel ``kinematics="auto"`` uses for ``targets`` more targets, or None."""
    global _auto_targets
    if _NUMBA is None:
        _auto_targets += targets
        if _auto_targets < _AUTO_AFTER:
            return None
    return st.kernel()


def _numba_module() -> Any:
    """robojac.ik._numba as :class:`_Entries` (imported on first use)."""
    global _NUMBA
    if _NUMBA is None:
        from robojac.ik import _numba

        _NUMBA = _Entries(_numba)
    return _NUMBA


class _Entries:
    """The attributes of robojac.ik._numba, each entry point's machine code loaded (or compiled)
    on its first look-up (``_numba.load``), so that a process loads only what it calls: a batch
    ``solve_many``'s (and ``descend_many``'s when it polishes), a single solve ``solve_one``'s.
    A looked-up attribute is kept on this object: later look-ups cost what a module's do."""

    def __init__(self, mod: Any):
        self._mod = mod

    def __getattr__(self, name: str) -> Any:
        value = getattr(self._mod, name)
        if name in self._mod.ENTRY_POINTS:
            self._mod.load((name,))
        setattr(self, name, value)
        return value


class _Kernel:
    """The compiled lm/dls of :mod:`robojac.ik._numba` for one (robot, frame): the chain and the
    limits packed into one array, and a workspace."""

    name = "numba"

    def __init__(self, st: _Static, mod: Any, chain: _ChainKinematics):
        self.mod = mod
        self.lock = st.lock  # its (robot, frame)'s: one solve at a time
        self.n = len(chain.steps)
        limits = np.vstack([st.lower, st.upper, st.clip_lower, st.clip_upper])
        self.mf = mod.pack_model(chain.steps, chain.R_frame, chain.t_frame, limits, st.has_clipped)
        self.ws = np.empty(mod.workspace_shape(self.n, st.dof, 6, _PLATEAU_WINDOW))
        self._cfgs: dict[tuple, np.ndarray] = {}
        self._seeding: dict[tuple[str, ...], tuple] = {}
        self._singles: dict[tuple, np.ndarray] = {}
        self.no_pool = np.empty((0, st.dof))  # solve_one's pool before any random start
        self.best_theta = np.zeros(st.dof)  # solve_one's best end point (one solve at a time: lock)
        self.th = np.zeros(st.dof)  # solve_pose's start, then its iterates (one at a time: lock)

    def seeding(self, st: _Static, task: dict) -> tuple:
        """The seeds' arguments of ``solve_one`` / ``solve_many`` for a task, cached per axes:
        (seeds (S, dof), their poses (12, S), the distance weights (12,), the joints a seed sets
        (dof,) 1.0 / 0.0, the number K of seeded restarts: 0 when the task has no row the distance
        measures)."""
        hit = self._seeding.get(task["axes"])
        if hit is None:
            w = st.seed_weights(task)
            if w is None:  # every restart random
                seeds, poses_T, w, K = np.zeros((1, st.dof)), np.zeros((12, 1)), np.zeros(12), 0
            else:
                seeds, poses_T, K = st.seed_table()[0], st.seed_poses_T(), _SEED_RESTARTS
            support = st.support.astype(float)
            hit = self._seeding[task["axes"]] = (seeds, poses_T, w, support, K)
        return hit

    def single(self, st: _Static, task: dict, opts: IKOptions) -> np.ndarray:
        """``solve_one``'s packed settings, model and seeds for a task and options
        (``_numba.pack_single``), cached."""
        key = (task["axes"], opts.lm, opts.tol, opts.accept, opts.budget, opts.restarts)
        single = self._singles.get(key)
        if single is None:
            cfg = self.cfg(task, opts.lm, opts.tol, opts.accept)
            seeds, poses_T, w, support, K = self.seeding(st, task)
            single = self._singles[key] = self.mod.pack_single(
                cfg, self.mf, seeds, poses_T, w, support, K, int(opts.budget), _ATTEMPT_CAP,
                int(opts.restarts),
            )  # fmt: skip
        return single

    def cfg(self, task: dict, lm: bool, tol: float, accept: float) -> np.ndarray:
        """The kernel's settings: tol, accept, lm, has rotation rows, m, the task rows."""
        key = (task["axes"], lm, tol, accept)
        cfg = self._cfgs.get(key)
        if cfg is None:
            head = [tol, accept, float(lm), float(task["has_rot"]), task["m"]]
            cfg = self._cfgs[key] = np.array(head + task["rows"].tolist(), dtype=float)
        return cfg

    def kvec(self, prob: _Problem, lm: bool, tol: float, accept: float) -> np.ndarray:
        """Target and settings of one problem for :func:`robojac.ik._numba.descend` (kept on
        the problem: every start of a solve shares them)."""
        key = (lm, tol, accept)
        if prob.kvec_key != key:
            cfg = self.cfg(prob.task_info, lm, tol, accept)
            kv = np.empty(12 + len(cfg))
            kv[:12] = prob.target_vec
            kv[12:] = cfg
            prob.kvec, prob.kvec_key = kv, key
        return prob.kvec

    def descend_many(
        self,
        task: dict,
        thetas: np.ndarray,
        targets: np.ndarray,
        budgets: np.ndarray,
        *,
        lm: bool,
        tol: float,
        accept: float,
        plateau: bool,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One start for each target (in parallel threads): thetas (n, dof), targets (n, 12),
        budgets (n,) -> (theta (n, dof), |f| (n,), iterations (n,), reason codes (n,))."""
        out = np.array(thetas, dtype=float, order="C")
        err, its, codes = self.mod.descend_many(
            out, np.ascontiguousarray(targets), np.ascontiguousarray(budgets, dtype=np.int64),
            self.cfg(task, lm, tol, accept), self.mf, plateau,
        )  # fmt: skip
        return out, err, its, codes


_AXIS_OF = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


def _joint_motion(jm: Any) -> tuple[str, np.ndarray, str] | None:
    """Pinocchio joint model -> (kind "R" or "P", unit axis (3,), aligned axis letter or "")."""
    name = jm.shortname()
    for prefix, kind in (("JointModelRUB", "R"), ("JointModelR", "R"), ("JointModelP", "P")):
        rest = name[len(prefix) :] if name.startswith(prefix) else None
        if rest in _AXIS_OF:
            return kind, np.array(_AXIS_OF[rest]), rest
    if name in ("JointModelRevoluteUnaligned", "JointModelRevoluteUnboundedUnaligned"):
        return "R", np.array(jm.extract().axis, dtype=float), ""
    if name == "JointModelPrismaticUnaligned":
        return "P", np.array(jm.extract().axis, dtype=float), ""
    return None


class _ChainKinematics:
    """The frame's chain as the compiled kernel models it: Pinocchio's own joint placements and
    axes, joint by joint from the root (packed by ``_numba.pack_model``; the kernel's
    kinematics are tested against Pinocchio).

    ``None`` from :meth:`build` when the chain has a joint the kernel does not model.
    """

    def __init__(self, st: _Static, steps: list, frame: pin.SE3):
        self.st = st
        self.steps = steps  # (kind, axis, letter, K, K2, Rp, tp, col, mul, off)
        self.R_frame = np.array(frame.rotation)
        self.t_frame = np.array(frame.translation)

    @classmethod
    def build(cls, st: _Static) -> _ChainKinematics | None:
        model = st.model
        frame = model.frames[st.fid]
        by_pin = {j.pin_id: j for j in st.robot.joints}
        by_name = {j.name: j for j in st.robot.joints}
        steps = []
        for jid in list(model.supports[frame.parentJoint])[1:]:
            motion = _joint_motion(model.joints[jid])
            if motion is None or jid not in by_pin:
                return None
            kind, axis, letter = motion
            joint = by_pin[jid]
            if joint.mimic is None:
                col, mul, off = joint.dof_index, 1.0, 0.0
            else:
                col = by_name[joint.mimic.leader].dof_index
                mul, off = joint.mimic.multiplier, joint.mimic.offset
            K = skew(axis)
            placement = model.jointPlacements[jid]
            steps.append(
                (
                    kind,
                    axis,
                    letter,
                    K,
                    K @ K,
                    np.array(placement.rotation),
                    np.array(placement.translation),
                    col,
                    mul,
                    off,
                )
            )
        return cls(st, steps, frame.placement)
