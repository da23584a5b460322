"""``robojac ik`` on a closed-chain robot (called by :mod:`robojac.cli.ik`): the actuated
joints in ``q``, every joint in ``joints``, and the inverse Jacobian."""

from __future__ import annotations

import argparse

from robojac._io import format_number, format_table, parse_vector
from robojac.cli._common import joint_positions, print_json
from robojac.cli.ik import _exit_code, _planar_note, _print_target
from robojac.exceptions import InvalidArgument


def cmd_closed_ik(args: argparse.Namespace, robot) -> int:
    """Solve, print (table or ``--json``), exit 0 when solved and 1 when not."""
    from robojac.ik import target_pose
    from robojac.parallel import solve_closed_ik

    for flag, given in (
        ("--trace", args.trace),
        ("--all-solutions", args.all_solutions),
        ("--method newton", args.method == "newton"),
        ("--max-time", args.max_time is not None),  # its budget is --max-iterations
    ):
        if given:
            raise InvalidArgument(
                f"{flag} is not available for the closed-chain robot {robot.name!r} (its "
                "solver is damped least squares in the actuators, re-closing the loops "
                "every step)"
            )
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
        q0=q0,
        max_iterations=args.max_iterations or 200,
        tol=min(args.tol, 1e-12) if args.tol else 1e-12,
        position_tolerance=args.position_tolerance,
        orientation_tolerance=args.orientation_tolerance,
    )
    if args.json:
        print_json(result)
    else:
        print(
            f"robot {robot.name} (closed chain), frame {result.frame}, axes {' '.join(result.axes)}"
        )
        _planar_note(robot, args, result, has_rotation=target is not position)
        _print_target(position, rpy, quat)  # as serial `robojac ik` prints it
        print()
        verdict = "solved" if result.success else "NOT solved"
        print(f"{verdict}: status {result.status}, {result.iterations} iterations")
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
