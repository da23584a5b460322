"""``robojac ik``: inverse kinematics from the command line, with the chapter's trace table."""

from __future__ import annotations

import argparse
import sys

from robojac._io import format_number, format_table, parse_vector
from robojac.cli._common import (
    add_json_arg,
    add_robot_args,
    joint_positions,
    load_robot,
    number,
    print_json,
    seed,
)
from robojac.exceptions import InvalidArgument

DEFAULT_SEED = 0
DEFAULT_RESTARTS = 50
DEFAULT_TOL = 1e-10
DEFAULT_CLOSED_TOL = 1e-12  # robojac.parallel.solve_closed_ik's: each step re-closes the loops


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``ik`` to ``robojac``."""
    p = sub.add_parser(
        "ik",
        help="inverse kinematics: joint positions that place the frame at a target",
        description=(
            "Solve for joint positions that place the frame (default: the tool) at a target. "
            "Numbers may be expressions of pi (pi/3, 2*pi/3, -pi/2). Exit 0 when a solution "
            "was found (checked by a separate forward-kinematics pass), 1 when not."
        ),
    )
    add_robot_args(p)
    p.add_argument("--position", required=True, metavar="X,Y,Z", help="target position [m]")
    rot = p.add_mutually_exclusive_group()
    rot.add_argument("--rpy", metavar="R,P,Y", help="target roll, pitch, yaw [rad] (URDF)")
    rot.add_argument("--quat", metavar="W,X,Y,Z", help="target quaternion (w first)")
    p.add_argument(
        "--axes",
        metavar="AXES",
        help="task axes, a subset of x,y,z,rx,ry,rz (default: all six with a rotation, else x,y,z; "
        "for a planar mechanism and a target in its plane, its planar task)",
    )
    p.add_argument(
        "--method",
        choices=("lm", "dls", "newton"),
        default="lm",
        help="lm: Levenberg-Marquardt (default); dls: damped least squares; newton: the "
        "chapter's Newton-Raphson (square tasks)",
    )
    p.add_argument("--q0", metavar="Q", help="start joint positions (default: zeros)")
    p.add_argument("--trace", action="store_true", help="print every iterate: theta, f, h")
    p.add_argument(
        "--all-solutions", action="store_true", help="multi-start: list the distinct solutions"
    )
    # --seed, --restarts and --tol default to None so that a closed chain's newton can tell a
    # given flag from the default (and refuse it) and a closed chain keeps its own tol
    p.add_argument(
        "--seed", type=seed, default=None, help=f"seed of the random restarts ({DEFAULT_SEED})"
    )
    p.add_argument(
        "--restarts",
        type=int,
        default=None,
        help=f"restarts allowed ({DEFAULT_RESTARTS}): 3 from the seeds nearest the target, then "
        "random (a closed chain: random actuator positions within the limits)",
    )
    p.add_argument(
        "--max-iterations", type=int, default=None, help="iteration budget over all starts"
    )
    p.add_argument("--max-time", type=number, default=None, metavar="S", help="time budget [s]")
    p.add_argument(
        "--tol",
        type=number,
        default=None,
        help="the solver's convergence tolerance: it stops when the residual norm |f| <= TOL "
        f"({DEFAULT_TOL:g}; a closed chain {DEFAULT_CLOSED_TOL:g}); success is judged by "
        "--position-tolerance and --orientation-tolerance",
    )
    p.add_argument(
        "--position-tolerance",
        type=number,
        default=1e-6,
        metavar="M",
        help="success: position error at most M [m] (1e-6)",
    )
    p.add_argument(
        "--orientation-tolerance",
        type=number,
        default=1e-6,
        metavar="RAD",
        help="success: orientation error at most RAD [rad] (1e-6)",
    )
    add_json_arg(p)
    p.set_defaults(handler=cmd_ik)


def cmd_ik(args: argparse.Namespace) -> int:
    from robojac.ik import solve_ik, target_pose

    robot = load_robot(args)
    if robot.loops is not None:  # a parallel robot: robojac.parallel's solver
        from robojac.cli.parallel import cmd_closed_ik

        return cmd_closed_ik(args, robot)
    if args.method == "newton" and not args.all_solutions:  # one start: nothing to restart
        for flag, value in (("--restarts", args.restarts), ("--seed", args.seed)):
            if value is not None:
                raise InvalidArgument(
                    f"{flag} does not apply to --method newton: newton runs one start (the "
                    "chapter's Newton-Raphson from --q0); use --method lm or dls for restarts, "
                    "or --all-solutions for newton from random starts"
                )
    position = parse_vector(args.position, length=3, what="--position")
    rpy = parse_vector(args.rpy, length=3, what="--rpy") if args.rpy else None
    quat = parse_vector(args.quat, length=4, what="--quat") if args.quat else None
    pose = target_pose(position, rpy=rpy, quaternion=quat)
    q0 = joint_positions(robot, args.q0) if args.q0 else None
    result = solve_ik(
        robot,
        pose if (rpy is not None or quat is not None) else position,
        frame=args.frame,
        method=args.method,
        q0=q0,
        axes=args.axes,
        tol=DEFAULT_TOL if args.tol is None else args.tol,
        max_iterations=args.max_iterations,
        max_time=args.max_time,
        restarts=DEFAULT_RESTARTS if args.restarts is None else args.restarts,
        seed=DEFAULT_SEED if args.seed is None else args.seed,
        trace=args.trace,
        all_solutions=args.all_solutions,
        position_tolerance=args.position_tolerance,
        orientation_tolerance=args.orientation_tolerance,
    )
    if args.json:
        print_json(result)
    else:
        _print_result(robot, result, args, position, rpy, quat)
    return _exit_code(result)


def _exit_code(result) -> int:
    """0 when solved; else 1, and stderr says the best effort is shown."""
    if not result.success:
        print(
            f"robojac ik: no solution found ({result.status}); the best effort is shown",
            file=sys.stderr,
        )
        return 1
    return 0


def _vec(values) -> str:
    """Fixed four decimals like the chapter's tables (``-0.0000`` shown as ``0.0000``)."""
    return "  ".join(f"{(float(v) if abs(float(v)) >= 5e-5 else 0.0):8.4f}" for v in values)


def _planar_note(robot, args, result, *, has_rotation: bool) -> None:
    """The line saying a planar mechanism's task was chosen by default (serial and
    closed-chain ik)."""
    from robojac.planar import default_ik_axes, detect_plane, planar_note

    planar = default_ik_axes(robot, args.frame, has_rotation=has_rotation)
    if args.axes is None and planar and set(planar.split(",")) == set(result.axes):
        note = planar_note(detect_plane(robot, args.frame), result.axes)
        print(note.replace("--axes all for all six rows", "--axes overrides"))


def _print_target(position, rpy, quat) -> None:
    """The target's line: its position and its rotation as given (--rpy or --quat)."""
    rot = ""
    if rpy is not None:
        rot = f", rpy ({', '.join(format_number(v) for v in rpy)}) rad"
    elif quat is not None:
        rot = f", quaternion wxyz ({', '.join(format_number(v) for v in quat)})"
    print(f"target position ({', '.join(format_number(v) for v in position)}) m{rot}")


def _print_result(robot, result, args, position, rpy, quat) -> None:
    print(
        f"robot {robot.name}, frame {result.frame}, method {result.method}, "
        f"axes {' '.join(result.axes)}"
    )
    _planar_note(robot, args, result, has_rotation=rpy is not None or quat is not None)
    _print_target(position, rpy, quat)
    if result.trace:
        print()
        # iterates as the solver had them (no 2 pi shifts), a start column once there are
        # restarts: theta(i+1) = theta(i) - h(i) holds within a start
        starts = any(step.start or step.polish for step in result.trace)
        rows = [
            (
                *((f"{step.start} polish" if step.polish else str(step.start),) if starts else ()),
                str(step.iteration),
                _vec(step.q),
                _vec(step.residual),
                "-" if step.step is None else _vec(step.step),
            )
            for step in result.trace
        ]
        head = ["i", "theta(i)", "f(theta(i))", "h(i)"]
        print(format_table(rows, ["start", *head] if starts else head))
        if starts:
            print(
                "theta(i+1) = theta(i) - h(i) within a start; start 0 is q0, start k the k-th "
                "restart (1-3 from the seeds nearest the target, unless the axes give no "
                "distance, then random), 'polish' the "
                "last descent of the best start"
            )
        else:
            print("theta(i+1) = theta(i) - h(i)")
    print()
    verdict = "solved" if result.success else "NOT solved"
    print(
        f"{verdict}: status {result.status}, {result.iterations} iterations, "
        f"{result.restarts} restarts"
    )
    errors = []
    if result.position_error is not None:
        errors.append(f"position error {format_number(result.position_error)} m")
    if result.orientation_error is not None:
        errors.append(f"orientation error {format_number(result.orientation_error)} rad")
    if errors:
        print(", ".join(errors) + ("" if result.within_limits else ", OUTSIDE the joint limits"))
    print()
    print(format_table(zip(robot.dof_names, result.q), ["joint", "q [rad or m]"]))
    if args.all_solutions:
        print()
        print(f"{len(result.solutions)} distinct solutions:")
        rows = [(str(k + 1), _vec(s)) for k, s in enumerate(result.solutions)]
        print(format_table(rows, ["#", "  ".join(f"{n:>8}" for n in robot.dof_names)]))
