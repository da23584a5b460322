"""Inverse kinematics: the chapter's Newton-Raphson (section 6.3), Levenberg-Marquardt and damped
least squares with joint limits and seeded restarts, many targets at once, and every posture of a
target.

The residual (one definition for every method)::

    f(theta) = ( p(theta) - p*,  log3(R(theta) R*^T) )            (6,)  [m, rad]

``p`` is the frame origin and ``R`` its orientation, both in world axes; ``p*``, ``R*`` the
target. The rotational part is the rotation vector, in world axes, of the rotation that carries
the target orientation onto the current one (its norm is the angle between them, wrapped to
[0, pi]). ``axes`` picks rows of ``f`` (a subset of ``x y z rx ry rz``, kept in that order); the
chapter's planar example uses ``x, y, rz``, and then ``f = (x - x*, y - y*, Phi - Phi*)`` with
``Phi - Phi*`` wrapped to (-pi, pi].

Its Jacobian ``df/dtheta`` (m, dof) is exact: the rows ``(vx, vy, vz)`` of the
``local_world_aligned`` frame Jacobian, and for the rotation rows ``Jl^-1(f_rot) omega`` where
``Jl^-1`` is the inverse left Jacobian of SO(3) (the identity at the root and whenever ``f_rot``
is parallel to every joint's angular velocity, as for a planar arm). So for ``planar_3r`` with
``x, y, rz`` it is the chapter's J, rows ``(vx, vy, wz)``.

Methods:

* ``newton`` — the chapter's Newton-Raphson for square tasks (as many axes as degrees of freedom):
  solve ``J h = f`` by Gauss elimination (``numpy.linalg.solve``), ``theta <- theta - h``. No
  limits, no damping, no restarts; a singular J stops with status ``"singular"``.
* ``lm`` — Levenberg-Marquardt: ``(J^T J + lambda I) d = -J^T f`` solved in task space, with the
  damping ``lambda`` adapted by the gain ratio (Nielsen's rule, the damping cut at most tenfold
  a step), so it never breaks down at a singular configuration and becomes Gauss-Newton near a
  regular root.
* ``dls`` — damped least squares with the damping following the error (Sugihara's
  ``lambda = |f|^2 + lambda_bar``); every step is taken.

For ``lm`` and ``dls`` every iterate is projected onto the joint limits (a joint pushed against a
limit is frozen for that step and the step re-solved without it); continuous joints are unbounded,
and a revolute joint whose range spans a full turn is not stopped at its limits: its angle is
brought back into them by a multiple of 2 pi (the same pose) in the answer (the trace shows the
iterates as the solver had them). A start that stalls (the damping blows up, ``|f|^2`` does not
halve in 4 iterations, or 200 iterations pass, unless the error still heads for zero: a steady, slow
fall, as near a singular root, runs on to the budget) is restarted: the first three restarts from
the configurations of a fixed table of 512 (per robot and frame) whose frame poses are nearest the
target (when the task has a position axis or all three rotation axes to measure by; otherwise every
restart is random), the later ones from seeded random configurations within the limits, both for the
joints that move the frame (its chain, a mimic follower standing for its leader; the others, another
leg or the fingers, keep their start); when every start has stalled, the best one is polished into
its (non-zero) minimum and returned as the best effort, with status ``"unreachable"`` only when it
is a local minimum of the error (see :class:`IKResult`). A start that is below 1e-2 x the tolerances
and no longer converging quadratically (a singular root) counts as converged.

``solve_ik_batch`` runs the same lm/dls for many targets at once (see its docstring).

Where to compute (``kinematics=``): lm and dls run either as a Python loop over Pinocchio's
``computeFrameJacobian`` (~20 us an iteration) or compiled whole by numba (a dependency;
:mod:`robojac.ik._numba`, ~0.5 us a UR5 iteration): the same method, step for step, on a
forward kinematics of the frame's chain built from Pinocchio's joint placements and axes (tested
against Pinocchio to 1e-12). ``"auto"`` picks the compiled loop once a process has asked for
100 targets, or has it loaded already, so a single ``robojac ik`` command does not pay the
~0.3 s of loading numba and the machine code; the first compilation on a machine takes 1 to 5
minutes on 2 cores, is cached on disk (``cache=True``) and says so on stderr (``scripts/run``
and ``scripts/test`` pay it after installing). A trace always comes from the Python loop.

Success is never the solver's word: the returned ``q`` is evaluated again by a separate
Pinocchio forward kinematics pass (``forwardKinematics`` and ``updateFramePlacement`` in a
``pin.Data`` no solver uses; the errors of that pose by :func:`~robojac.ik.check.pose_errors`,
the rotation vector of R R*^T as ``pin.log3`` gives it (tested against it; ``pin.log3`` itself
near a half turn on a task with fewer rotation axes), compiled when the kernel is loaded
(``_numba.pose_check``, and ``pose_check_many`` for a batch), otherwise in Python floats)
and ``success`` is true only when the position error <=
``position_tolerance``, the orientation error <= ``orientation_tolerance`` (both on the task
axes) and ``q`` is within the joint limits.

Threads: the solves of one (robot, frame) take turns (``_Static.lock``: they share its
``pin.Data``, the check's and the kernel's buffers), and so do the batches' parallel launches
(``_numba._parallel``).

Modules: :mod:`~robojac.ik.targets` (poses and task axes), :mod:`~robojac.ik.problem` (the
residual and its Jacobian on Pinocchio), :mod:`~robojac.ik.damped` (lm and dls: one start, each
rule a named function), :mod:`~robojac.ik.newton` (the chapter's), :mod:`~robojac.ik.restarts`
(seeds, random starts, the restart driver and the polish), :mod:`~robojac.ik.check` (the
independent check and the statuses), :mod:`~robojac.ik.options` (the validated options),
:mod:`~robojac.ik.results`, :mod:`~robojac.ik.solve` (:func:`solve_ik`),
:mod:`~robojac.ik.batch` (:func:`solve_ik_batch`), :mod:`~robojac.ik.kernel` (the compiled
kernel's Python side) and :mod:`robojac.ik._numba` (the kernel, compiled from damped's rules).
"""

from robojac.ik.batch import solve_ik_batch
from robojac.ik.options import METHODS, Method
from robojac.ik.results import STATUSES, IKBatchResult, IKResult, TraceStep
from robojac.ik.solve import solve_ik
from robojac.ik.targets import AXES, parse_axes, target_pose

__all__ = [
    "AXES",
    "METHODS",
    "STATUSES",
    "IKBatchResult",
    "IKResult",
    "Method",
    "TraceStep",
    "parse_axes",
    "solve_ik",
    "solve_ik_batch",
    "target_pose",
]
