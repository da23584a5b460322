"""``robojac jacobian`` (a frame Jacobian as a labelled matrix) and ``robojac audit``
(Pinocchio vs the joint screws vs finite differences, with a diagnosis on mismatch)."""

from __future__ import annotations

import argparse
import sys

from robojac._io import format_number, format_table, format_vector, largest_magnitude
from robojac.cli._common import (
    add_json_arg,
    add_q_arg,
    add_reference_arg,
    add_robot_args,
    joint_positions,
    load_robot,
    number,
    print_json,
    seed,
)
from robojac.exceptions import InvalidArgument


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``jacobian`` and ``audit`` to ``robojac``."""
    p = sub.add_parser(
        "jacobian",
        help="a frame Jacobian with row and joint labels",
        description="Print the frame Jacobian at joint positions Q. Rows are (vx vy vz wx wy wz) "
        "for Pinocchio's references and (wx wy wz sx sy sz) for the book's screw form; columns "
        "are the joints in `inspect` order.",
    )
    add_robot_args(p)
    add_q_arg(p)
    add_reference_arg(p)
    add_json_arg(p)
    p.set_defaults(handler=cmd_jacobian)

    p = sub.add_parser(
        "audit",
        help="check Pinocchio's Jacobians against the joint screws and finite differences",
        description="At the zero configuration and N seeded random configurations, compare "
        "Pinocchio's frame Jacobians (world, local, local_world_aligned, screw) with the "
        "chapter's joint-screw construction and with finite differences on the manifold. "
        "Exit 0 when both stay within their tolerances, 1 otherwise (with a diagnosis).",
    )
    add_robot_args(p)
    p.add_argument("--all-frames", action="store_true", help="audit every frame of the robot")
    p.add_argument(
        "--samples", type=int, default=20, metavar="N", help="random configurations (20)"
    )
    p.add_argument("--seed", type=seed, default=0, metavar="S", help="random seed (0)")
    p.add_argument(
        "--screw-tol",
        type=number,
        default=1e-9,
        metavar="TOL",
        help="tolerance of screw construction vs Pinocchio (1e-9)",
    )
    p.add_argument(
        "--fd-tol",
        type=number,
        default=1e-6,
        metavar="TOL",
        help="tolerance of finite differences vs Pinocchio (1e-6)",
    )
    add_json_arg(p)
    p.set_defaults(handler=cmd_audit)


# --------------------------------------------------------------------------------------------
# robojac jacobian


def cmd_jacobian(args: argparse.Namespace) -> int:
    from robojac.jacobian import ROW_LABELS, jacobian

    reference = args.reference  # canonical: add_reference_arg's type is check_reference
    robot = load_robot(args)
    q = joint_positions(robot, args.q)
    frame = robot.tool_frame if args.frame is None else args.frame
    J = jacobian(robot, q, frame, reference)
    rows = list(ROW_LABELS[reference])
    columns = robot.dof_names
    closed = {}
    if robot.loops is not None:  # q is the assembly: columns are the actuated joints
        columns = list(robot.loops.actuated)
        closed = {"joints": q.by_name, "closure_residual": q.residual}
        q = q.actuated
    if args.json:
        print_json(
            {
                "robot": robot.name,
                "frame": frame,
                "reference": reference,
                "q": q,
                "rows": rows,
                "columns": columns,
                "jacobian": J,
                **closed,
            }
        )
        return 0
    qtext = ", ".join(f"{n}={format_number(v)}" for n, v in zip(columns, q))
    print(f"robot {robot.name}, frame {frame}, reference {reference}")
    print(f"q: {qtext}" if qtext else "q: (no degrees of freedom)")
    print()
    # entries that are zero to rounding next to the largest entry print as 0 (JSON: raw)
    scale = largest_magnitude(J.ravel())
    print(format_table([[r, *J[i]] for i, r in enumerate(rows)], ["", *columns], scales=scale))
    return 0


# --------------------------------------------------------------------------------------------
# robojac audit


_PAIR_HEADERS = {
    "screw_vs_pinocchio": "screw vs pinocchio",
    "finite_difference_vs_pinocchio": "finite differences vs pinocchio",
    "closed_chain_vs_manifold": "closed chain vs manifold differences",
    "mujoco_vs_pinocchio": "mujoco mj_jac vs pinocchio",
}


def _sci(x: float) -> str:
    return f"{x:.2e}"


def cmd_audit(args: argparse.Namespace) -> int:
    from robojac.audit import audit

    if args.all_frames and args.frame is not None:
        raise InvalidArgument("give --frame F or --all-frames, not both")
    robot = load_robot(args)
    frames = "all" if args.all_frames else args.frame
    show_progress = args.all_frames  # one line per frame on stderr; stdout stays clean

    def progress(i: int, n: int, frame: str) -> None:
        print(f"audit {robot.name}: frame {i + 1}/{n} {frame}", file=sys.stderr, flush=True)

    result = audit(
        robot,
        frames,
        samples=args.samples,
        seed=args.seed,
        screw_tol=args.screw_tol,
        fd_tol=args.fd_tol,
        progress=progress if show_progress else None,
    )
    if args.json:
        print_json(result)
        return 0 if result.ok else 1

    frame_text = (
        f"{len(result.frames)} frames" if len(result.frames) > 1 else f"frame {result.frames[0]}"
    )
    print(
        f"audit {result.robot}: {frame_text}, {result.configurations} configurations "
        + (
            f"(the reference assembly + {result.samples} assemblies near it, seed {result.seed})"
            if result.closed_chain_vs_manifold is not None
            else f"(zero + {result.samples} random, seed {result.seed})"
        )
    )
    print()
    tols = result.tolerances
    PAIRS = tuple(result.max_error)  # a closed chain adds its manifold pair

    def cell(ref: str, p: str, v: dict) -> str:  # MuJoCo is compared in one reference
        skip = p == "mujoco_vs_pinocchio" and ref != "local_world_aligned"
        return "-" if skip else _sci(v[p])

    rows = [[ref, *(cell(ref, p, v) for p in PAIRS)] for ref, v in result.per_reference.items()]
    rows.append(["largest", *(_sci(result.max_error[p]) for p in PAIRS)])
    rows.append(["tolerance", *(f"{tols[p]:g}" for p in PAIRS)])
    rows.append(["verdict", *("ok" if result.passed[p] else "FAIL" for p in PAIRS)])
    print(format_table(rows, ["reference", *(_PAIR_HEADERS[p] for p in PAIRS)]))
    if len(result.frames) > 1:
        bad_frames = [f for f, v in result.per_frame.items() if any(v[p] > tols[p] for p in PAIRS)]
        if bad_frames:
            print()
            print(
                format_table(
                    [[f, *(_sci(result.per_frame[f][p]) for p in PAIRS)] for f in bad_frames],
                    ["failing frame", *(_PAIR_HEADERS[p] for p in PAIRS)],
                )
            )
    print()
    for p in PAIRS:
        w = result.worst.get(p)
        if w is None:
            continue
        where = f"frame {w.frame}, {w.reference}, configuration {w.configuration}"
        col = f", column {w.joint}" if w.joint else ""
        print(f"worst {_PAIR_HEADERS[p]}: {_sci(w.error)} at {where}{col}")
        if w.diagnosis is not None:
            print(f"  q = {format_vector(w.q)}")
            for finding in w.diagnosis.findings:
                print(f"  diagnosis: {finding}")
    print()
    print("OK" if result.ok else "FAIL")
    return 0 if result.ok else 1
