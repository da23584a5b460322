"""``robojac ik`` on a closed-chain robot (called by :mod:`robojac.cli.ik`): the actuated
joints in ``q``, every joint in ``joints``, and the inverse Jacobian."""

from __future__ import annotations

import argparse

from robojac._io import format_number, format_table, parse_vector
from robojac.cli._common import joint_positions, print_json
from robojac.cli.ik import _exit_code, _planar_note, _print_target
from robojac.exceptions import InvalidArgument


def _refuse_flags(args: argparse.Namespace, robot) -> None:
    """The flags a closed chain's solver cannot honour: an error naming each, never ignored."""
    for flag, given in (
        ("--trace", args.trace),
        ("--all-solutions", args.all_solutions),
    ):
        if given:
            raise InvalidArgument(
                f"{flag} is not available for the closed-chain robot {robot.name!r} (its "
                "solver re-closes the loops every step; it keeps no trace and runs no "
                "multi-start search for every posture)"
            )
    if args.method == "newton":
        for flag, value in (("--restarts", args.restarts), ("--seed", args.seed)):
            if value is not None:
                raise InvalidArgument(
                    f"{flag} does not apply to --method newton on the closed-chain robot "
                    f"{robot.name!r}: newton runs one start (the chapter's Newton-Raphson from "
                    "--q0); use --method lm or dls for restarts"
                )


def cmd_closed_ik(args: argparse.Namespace, robot) -> int:
    """Solve, print (table or ``--json``), exit 0 when solved and 1 when not."""
    from robojac.cli.ik import DEFAULT_CLOSED_TOL, DEFAULT_RESTARTS, DEFAULT_SEED
    from robojac.ik import target_pose
    from robojac.parallel import solve_closed_ik

    _refuse_flags(args, robot)
    position = parse_vector(args.position, length=3, what="--position")
    rpy = parse_vector(args.rpy, length=3, what="--rpy") if args.rpy else None
    quat = parse_vector(args.quat, length=4, what="--quat") if args.quat else None
    target = position
    if rpy is not None or quat is not None:
        target = target_pose(position, rpy=rpy, quaternion=quat)
    q0 = joint_positions(robot, args.q0) if args.q0 else None
    result = solve_closed_ik(
        robot,
        target,
        frame=args.frame,
        axes=args.axes,
        method=args.method,
        q0=q0,
        max_iterations=args.max_iterations,
        max_time=args.max_time,
        restarts=0 if args.method == "newton" else _given(args.restarts, DEFAULT_RESTARTS),
        seed=_given(args.seed, DEFAULT_SEED),
        tol=_given(args.tol, DEFAULT_CLOSED_TOL),
        position_tolerance=args.position_tolerance,
        orientation_tolerance=args.orientation_tolerance,
    )
    if args.json:
        print_json(result)
    else:
        print(
            f"robot {robot.name} (closed chain), frame {result.frame}, method {result.method}, "
            f"axes {' '.join(result.axes)}"
        )
        _planar_note(robot, args, result, has_rotation=target is not position)
        _print_target(position, rpy, quat)  # as serial `robojac ik` prints it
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
        print(", ".join(errors))
        print()
        actuated = set(robot.loops.actuated)
        rows = [
            (name, value, "actuated" if name in actuated else "passive")
            for name, value in result.joints.items()
        ]
        print(format_table(rows, ["joint", "q [rad or m]", ""]))
        print()
        labels = [f"d{a}" for a in result.axes]
        print("inverse Jacobian (actuator rates per task rate):")
        print(
            format_table(
                [[n, *row] for n, row in zip(robot.loops.actuated, result.inverse_jacobian)],
                ["", *labels],
            )
        )
    return _exit_code(result)


def _given(value, default):
    """A flag's value, or its default when it was not given (argparse default None)."""
    return default if value is None else value
