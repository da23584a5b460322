"""``robojac singularity`` and ``robojac errors``: chapter 6.2 at one configuration.

Both parse, call :func:`robojac.singularity` / :func:`robojac.propagate_errors`, and print a
table for people or the result's ``to_dict()`` for machines (``--json``).
"""

from __future__ import annotations

import argparse

from robojac._io import (
    format_number,
    format_table,
    format_vector,
    largest_magnitude,
    parse_joint_values,
    zero_to_rounding,
)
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

AXES_HELP = (
    "task rows: a subset of x,y,z,rx,ry,rz, or all (default: for a planar mechanism its "
    "planar task, x,y,rz in its plane (x,y with fewer than 3 degrees of freedom); else all six)"
)


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``singularity`` and ``errors`` to ``robojac``."""
    p = sub.add_parser(
        "singularity",
        help="singular values, rank, manipulability, lost directions, 6R classification",
        description="How singular a configuration is and what it loses: singular values, "
        "rank, Yoshikawa manipulability, condition number, the lost task directions in words, "
        "the joint motions that do not move the tool and, for 6R arms, a wrist / elbow / "
        "shoulder classification from the joint axes.",
    )
    add_robot_args(p)
    add_q_arg(p)
    add_reference_arg(p)
    p.add_argument(
        "--axes",
        default=None,
        metavar="AXES",
        help=AXES_HELP,
    )
    p.add_argument(
        "--rtol",
        type=number,
        default=1e-9,
        help="relative rank tolerance: sigma < rtol * sigma_max counts as 0 (default: 1e-9)",
    )
    add_json_arg(p)
    p.set_defaults(handler=cmd_singularity)

    p = sub.add_parser(
        "errors",
        help="tool errors from joint errors: first order, covariance, Monte Carlo",
        description="Propagate joint errors to the tool: the first-order worst case "
        "(--joint-error bounds) or covariance and error ellipsoids (--joint-sigma standard "
        "deviations), a per-joint sensitivity table, and a Monte Carlo check through the true "
        "forward kinematics. One value applies to every joint.",
    )
    add_robot_args(p)
    add_q_arg(p)
    group = p.add_mutually_exclusive_group(required=True)
    group.add_argument(
        "--joint-error",
        metavar="E,...",
        help="error bounds per joint [rad or m] (one value for all, or one per joint, or "
        "name=value pairs)",
    )
    group.add_argument(
        "--joint-sigma",
        metavar="S,...",
        help="standard deviations per joint [rad or m] (one value for all, or one per joint)",
    )
    p.add_argument(
        "--monte-carlo",
        type=int,
        default=1000,
        metavar="N",
        help="samples through the true forward kinematics (0: none; default: 1000)",
    )
    p.add_argument("--seed", type=seed, default=0, help="Monte Carlo seed (default: 0)")
    p.add_argument("--axes", default=None, metavar="AXES", help=AXES_HELP)
    add_json_arg(p)
    p.set_defaults(handler=cmd_errors)


# --------------------------------------------------------------------------------------------
# singularity


def cmd_singularity(args: argparse.Namespace) -> int:
    from robojac.planar import planar_note
    from robojac.singularity import for_display, singularity

    robot = load_robot(args)
    q = joint_positions(robot, args.q)
    report = singularity(
        robot, q, frame=args.frame, reference=args.reference, axes=args.axes, rtol=args.rtol
    )
    if args.json:
        print_json(report.to_dict())
        return 0
    k = report.singular_values.size
    print(
        f"singularity of {report.robot} at q = {format_vector(report.q)}, frame {report.frame}, "
        f"reference {report.reference}, task rows {' '.join(report.labels)}"
    )
    if report.plane is not None:
        print(planar_note(report.plane))
    state = "SINGULAR" if report.singular else "regular"
    print(f"rank {report.rank} of {k}: {state} (rtol {report.rtol:g})")
    print()
    shown = for_display(report)  # zero to rounding shown as 0; --json keeps raw numbers
    rows = [(str(i + 1), float(v)) for i, v in enumerate(shown["singular_values"])]
    print(format_table(rows, ["#", "singular value"], digits=6))
    print()
    metrics = [
        ("manipulability", "manipulability"),
        ("manipulability (translation)", "manipulability_translation"),
        ("manipulability (rotation)", "manipulability_rotation"),
        ("condition number", "condition_number"),
        ("inverse condition", "inverse_condition"),
        ("distance to singularity (sigma_min)", "distance_to_singularity"),
    ]
    if report.determinant is not None:
        metrics.append(("det J", "determinant"))
    rows = [(n, "-" if shown[k] is None else shown[k]) for n, k in metrics]
    print(format_table(rows, digits=6))
    print()
    if report.lost_directions:
        print("lost directions:")
        for d in report.lost_directions:
            sigma = format_number(d.singular_value, 3, scale=shown["sigma_max"])
            print(f"  - {d.text}  (sigma = {sigma})")
    else:
        print("lost directions: none")
    if report.null_space:
        print("joint motions that do not move the tool:")
        for m in report.null_space:
            print(f"  - {m.text}")
    c = report.classification
    if c is not None:
        print()
        if c.architecture is None:
            print(f"classification: none ({c.note})")
        else:
            verdict = ", ".join(c.kinds) if c.kinds else f"regular (nearest: {c.nearest})"
            print(f"classification ({c.architecture}): {verdict}")
            for d in c.details:
                if d.singular:
                    print(f"  {d.description}; dependent joints {', '.join(d.joints)}")
            rows = [
                (
                    d.kind,
                    shown["classification"][d.kind],
                    d.unit,
                    zero_to_rounding(d.normalised, 1.0),
                    "yes" if d.singular else "no",
                )
                for d in c.details
            ]
            print(format_table(rows, ["kind", "measure", "unit", "normalised", "singular"]))
    return 0


# --------------------------------------------------------------------------------------------
# errors


def cmd_errors(args: argparse.Namespace) -> int:
    from robojac.planar import planar_note
    from robojac.propagation import propagate_errors

    robot = load_robot(args)
    q = joint_positions(robot, args.q)
    kind = "bound" if args.joint_error is not None else "sigma"
    text = args.joint_error if kind == "bound" else args.joint_sigma
    values = parse_joint_values(text)
    report = propagate_errors(
        robot,
        q,
        values,
        frame=args.frame,
        kind=kind,
        monte_carlo=args.monte_carlo,
        seed=args.seed,
        axes=args.axes,
    )
    if args.json:
        print_json(report.to_dict())
        return 0
    what = "error bounds" if kind == "bound" else "standard deviations"
    # the error totals are compared with the stack-up of the joints' own effects
    stack_p = sum(s.position for s in report.sensitivity)
    stack_r = sum(s.orientation for s in report.sensitivity)
    print(
        f"errors of {report.robot} at q = {format_vector(report.q)}, frame {report.frame}, "
        f"task rows {' '.join(report.labels)}"
    )
    if report.plane is not None:
        print(planar_note(report.plane))
    print(
        f"joint {what} [rad or m]: "
        + ", ".join(
            f"{n} {format_number(e, 4)}" for n, e in zip(report.joint_names, report.joint_errors)
        )
    )
    print()
    if kind == "bound":
        how = "" if report.exact else " (stack-up bound)"
        print(
            f"first order, worst case over the box{how}: |dp| <= "
            f"{format_number(report.position_error, 6, scale=stack_p)} m, |dr| <= "
            f"{format_number(report.orientation_error, 6, scale=stack_r)} rad"
        )
    else:
        print(
            f"first order, RMS: |dp| = {format_number(report.position_error, 6, scale=stack_p)} m, "
            f"|dr| = {format_number(report.orientation_error, 6, scale=stack_r)} rad"
        )
    print()
    print("per-axis worst case sum_j |J_ij| e_j (m, rad):")
    wc = report.worst_case
    linear = [lab[1] != "r" for lab in report.labels]  # dx, du ... against drx, drn ...
    top = {k: largest_magnitude(v for v, lin in zip(wc, linear) if lin == k) for k in (1, 0)}
    block = [top[lin] for lin in linear]
    print(format_table([[float(v) for v in wc]], list(report.labels), digits=6, scales=block))
    ell_p, ell_r = report.ellipsoid_position, report.ellipsoid_orientation
    if ell_p is not None and ell_r is not None:
        print()
        factors = sorted({(e.semi_axes.size, e.scale_95) for e in (ell_p, ell_r)}, reverse=True)
        scale = ", ".join(f"{f:.5g} in {k}-D" for k, f in factors)
        print(f"1-sigma error ellipsoids (x {scale} for 95 %):")
        rows = []
        for name, ell, unit in (
            ("position", report.ellipsoid_position, "m"),
            ("orientation", report.ellipsoid_orientation, "rad"),
        ):
            top = largest_magnitude(ell.semi_axes)
            for i in range(ell.semi_axes.size):
                axis = format_vector(ell.axes[:, i], 3, scale=1.0)
                semi = zero_to_rounding(ell.semi_axes[i], top)
                rows.append((name if i == 0 else "", semi, unit, axis))
        print(format_table(rows, ["block", "semi-axis", "unit", "direction"], digits=6))
    print()
    share = "variance share" if kind == "sigma" else "share"
    rows = [
        (s.joint, s.error, s.position, s.position_share, s.orientation, s.orientation_share)
        for s in report.sensitivity
    ]
    scales = [None] + [largest_magnitude(r[i] for r in rows) for i in range(1, 6)]
    print(
        format_table(
            rows,
            ["joint", "error", "position [m]", share, "orientation [rad]", share],
            digits=6,
            scales=scales,
        )
    )
    print(
        f"most influential: {report.most_influential_position} (position), "
        f"{report.most_influential_orientation} (orientation)"
    )
    mc = report.monte_carlo
    if mc is not None:
        stat = "max" if kind == "bound" else "RMS"
        print()
        print(
            "Monte Carlo through the true forward kinematics "
            f"({mc.samples} samples, seed {mc.seed}):"
        )
        rows = [
            (
                "position [m]",
                mc.position_error,
                mc.first_order_position_error,
                mc.max_position_deviation,
            ),
            (
                "orientation [rad]",
                mc.orientation_error,
                mc.first_order_orientation_error,
                mc.max_orientation_deviation,
            ),
        ]
        # each row is compared with its own error (not the other row's units)
        rows = [
            (r[0], *(zero_to_rounding(v, largest_magnitude(r[1:])) for v in r[1:])) for r in rows
        ]
        print(
            format_table(
                rows,
                ["", f"true {stat}", f"first order {stat}", "max |true - first order|"],
                digits=6,
            )
        )
        print(
            f"first order holds to {100 * mc.relative_deviation:.3g} % of the deviation "
            "(largest |true - first order| / largest |first order|)"
        )
        if mc.covariance_relative_error is not None:
            print(
                f"sample covariance vs J Sigma J^T: {100 * mc.covariance_relative_error:.3g} % "
                "(Frobenius, includes sampling error)"
            )
    return 0
