"""``robojac sweep`` (batched workspace sweep) and ``robojac report`` (one HTML + JSON report).

Both parse, call :func:`robojac.sweep.sweep` / :func:`robojac.report.write_report`, and print
a summary for people or JSON for machines (``--json``).
"""

from __future__ import annotations

import argparse
import shlex
import sys

from robojac._io import (
    format_number,
    format_table,
    format_vector,
    infinite_to_rounding,
    parse_joint_values,
    zero_to_rounding,
)
from robojac.cli._common import (
    add_json_arg,
    add_reference_arg,
    add_robot_args,
    joint_positions,
    load_robot,
    number,
    print_json,
    seed,
)
from robojac.cli.analysis import AXES_HELP
from robojac.exceptions import InvalidArgument
from robojac.planar import planar_note


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``sweep`` and ``report`` to ``robojac``."""
    from robojac.report import (
        DEFAULT_AUDIT_SAMPLES,
        DEFAULT_JOINT_ERROR,
        DEFAULT_RANDOM_CONFIGURATIONS,
        DEFAULT_SWEEP_SAMPLES,
    )
    from robojac.sweep import DEFAULT_NEAR_SINGULAR, DEFAULT_SAMPLES

    p = sub.add_parser(
        "sweep",
        help="workspace sweep: manipulability, condition numbers, most singular samples",
        description="Sample configurations uniformly within the joint limits and compute, "
        "batched, the Jacobian, singular values, manipulability and condition number of each; "
        "print their distributions, the most singular configurations found and the fraction "
        "near singular. --out writes the arrays (sweep.npz), the summary (sweep.json) and "
        "PNG plots.",
    )
    add_robot_args(p)
    p.add_argument(
        "--samples",
        type=_positive,
        default=DEFAULT_SAMPLES,
        metavar="N",
        help=f"configurations (default: {DEFAULT_SAMPLES})",
    )
    p.add_argument("--seed", type=seed, default=0, help="sampling seed (default: 0)")
    add_reference_arg(p)
    p.add_argument("--axes", default=None, metavar="AXES", help=AXES_HELP)
    p.add_argument(
        "--threshold",
        type=number,
        default=DEFAULT_NEAR_SINGULAR,
        metavar="T",
        help=f"near singular when sigma_min / sigma_max < T (default: {DEFAULT_NEAR_SINGULAR:g})",
    )
    p.add_argument(
        "--top", type=int, default=5, metavar="K", help="most singular configurations to list"
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=_positive,
        default=1,
        metavar="N",
        help="worker processes of a local Dask cluster (default: 1, this process)",
    )
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on an existing Dask cluster (tcp://HOST:PORT of `dask scheduler`)",
    )
    p.add_argument("--out", default=None, metavar="DIR", help="write npz, JSON and PNG plots")
    bar = p.add_mutually_exclusive_group()
    bar.add_argument(
        "--progress",
        dest="progress",
        action="store_true",
        default=None,
        help="progress bar on stderr (default: on a terminal, for long sweeps)",
    )
    bar.add_argument("--no-progress", dest="progress", action="store_false")
    add_json_arg(p)
    p.set_defaults(handler=cmd_sweep)

    p = sub.add_parser(
        "report",
        help="one self-contained HTML report (+ report.json): audit, singularities, errors, sweep",
        description="Write DIR/index.html (self-contained: plots embedded, no network needed) "
        "and DIR/report.json: the robot summary, the Jacobian audit, the singularity and "
        "error reports at the given configurations (default: zero and a few seeded random "
        f"ones; joint errors of {DEFAULT_JOINT_ERROR:g} per joint) and a workspace sweep.",
    )
    add_robot_args(p)
    p.add_argument(
        "--q",
        action="append",
        default=None,
        metavar="Q",
        help="a configuration, e.g. 0,pi/2,0 or j2=pi/2 (repeatable; default: zero and "
        f"{DEFAULT_RANDOM_CONFIGURATIONS} seeded random ones)",
    )
    p.add_argument("-o", "--out", required=True, metavar="DIR", help="output folder")
    p.add_argument(
        "--reach",
        default=None,
        metavar="DIR",
        help="add a reachability map written by robojac reach (its numbers and plots)",
    )
    p.add_argument(
        "--joint-error",
        type=number,
        default=DEFAULT_JOINT_ERROR,
        metavar="E",
        help=f"joint error bound per joint [rad or m] (default: {DEFAULT_JOINT_ERROR:g})",
    )
    p.add_argument(
        "--samples",
        type=_positive,
        default=DEFAULT_SWEEP_SAMPLES,
        metavar="N",
        help=f"sweep configurations (default: {DEFAULT_SWEEP_SAMPLES})",
    )
    p.add_argument(
        "--audit-samples",
        type=int,
        default=DEFAULT_AUDIT_SAMPLES,
        metavar="N",
        help=f"random configurations of the audit (default: {DEFAULT_AUDIT_SAMPLES})",
    )
    p.add_argument("--seed", type=seed, default=0, help="seed of everything random (default: 0)")
    p.add_argument("--axes", default=None, metavar="AXES", help=AXES_HELP)
    add_json_arg(p)
    p.set_defaults(handler=cmd_report)


def _positive(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return n


# --------------------------------------------------------------------------------------------
# sweep


def format_summary(summary) -> str:
    """The text ``robojac sweep`` prints for a :class:`robojac.sweep.SweepSummary`."""
    lines = [
        f"sweep of {summary.robot}: frame {summary.frame}, {summary.samples} configurations "
        f"(seed {summary.seed}), reference {summary.reference}, rows {' '.join(summary.rows)}",
        f"{summary.seconds:.3f} s"
        + (f" on {summary.workers} processes" if summary.workers > 1 else "")
        + f"; {100 * summary.refined_fraction:.1f}% of the singular "
        "values refined by SVD (ill-conditioned Jacobians)",
        "",
    ]
    if summary.plane is not None:
        lines.insert(1, planar_note(summary.plane))
    if summary.closed is not None:
        lines[1:1] = closed_lines(summary.closed)
    header = ["", "min", "p5", "p25", "median", "p75", "p95", "max", "mean"]
    rows = []
    scales = summary.display_scales
    for name, key, d in (
        ("manipulability", "manipulability", summary.manipulability),
        ("condition number", None, summary.condition_number),
        ("sigma_min", "sigma_min", summary.sigma_min),
        ("sigma_max", "sigma_max", summary.sigma_max),
    ):
        values = (d.min, d.p5, d.p25, d.median, d.p75, d.p95, d.max, d.mean)
        if key is None:  # a condition number beyond 1e12 has a sigma_min that is 0 to rounding
            rows.append((name, *(infinite_to_rounding(v) for v in values)))
        else:
            rows.append((name, *(zero_to_rounding(v, scales[key]) for v in values)))
    lines.append(format_table(rows, header))
    lines.append("")
    lines.append(
        f"near singular (sigma_min / sigma_max < {summary.near_singular_threshold:g}): "
        f"{summary.near_singular_count} of {summary.samples} "
        f"({100 * summary.near_singular_fraction:.2f}%)"
    )
    if summary.closed is not None:
        c = summary.closed
        lines.append(
            f"near parallel-singular (sigma_min / sigma_max of C_p < "
            f"{c.near_parallel_threshold:g}): {c.near_parallel_count} of {c.assembled} "
            f"({100 * c.near_parallel_fraction:.2f}%); sigma_min(C_p) median "
            f"{format_number(c.passive_sigma_min.median, 4)}, min "
            f"{format_number(c.passive_sigma_min.min, 4)}"
        )
    lo, hi = summary.position_min, summary.position_max
    lines.append(
        "workspace box [m]: "
        + ", ".join(
            f"{a} [{format_number(lo[i], 3, scale=scales['position'])}, "
            f"{format_number(hi[i], 3, scale=scales['position'])}]"
            for i, a in enumerate("xyz")
        )
    )
    if summary.most_singular:
        lines.append("")
        lines.append(f"most singular configurations (q: {', '.join(summary.dof_names)}):")
        lines.append(
            format_table(
                [
                    (
                        str(s.index),
                        s.inverse_condition,
                        s.sigma_min,
                        s.manipulability,
                        format_vector(s.q),
                    )
                    for s in summary.most_singular
                ],
                ["sample", "sigma_min/sigma_max", "sigma_min", "manipulability", "q"],
                digits=4,
                scales=[
                    None,
                    scales["inverse_condition"],
                    scales["sigma_min"],
                    scales["manipulability"],
                ],
            )
        )
    return "\n".join(lines)


def closed_lines(closed) -> list[str]:
    """What a closed-chain sweep adds (a :class:`robojac.closed_sweep.ClosedSweepSummary`):
    the samples drawn, assembled and dropped."""
    out = (
        f", {closed.dropped_outside_limits} of them closing only with a passive joint outside "
        "its limits"
        if closed.dropped_outside_limits
        else ""
    )
    return [
        f"closed chain (mobility {closed.mobility}; actuated joints {', '.join(closed.actuated)} "
        f"sampled within their limits): {closed.drawn} drawn, {closed.assembled} assembled, "
        f"{closed.dropped} dropped (could not be assembled by continuation from the reference "
        f"assembly{out})"
    ]


def cmd_sweep(args: argparse.Namespace) -> int:
    from robojac.sweep import sweep, write_sweep

    if args.top < 0:
        raise InvalidArgument(f"--top must be >= 0, got {args.top}")
    robot = load_robot(args)
    result = sweep(
        robot,
        samples=args.samples,
        seed=args.seed,
        frame=args.frame,
        reference=args.reference,
        workers=args.workers,
        progress=args.progress,
        scheduler=args.scheduler,
        axes=args.axes,
        near_singular=args.threshold,
    )
    summary = result.summary(top=args.top)
    files = write_sweep(result, args.out) if args.out else {}
    if args.json:
        out = summary.to_dict()
        if files:
            out["files"] = {k: str(v) for k, v in files.items()}
        print_json(out)
        return 0
    print(format_summary(summary))
    if files:
        print()
        print(f"wrote {', '.join(str(p) for p in files.values())}")
    return 0


# --------------------------------------------------------------------------------------------
# report


def cmd_report(args: argparse.Namespace) -> int:
    from robojac.report import write_report

    robot = load_robot(args)
    q = None
    if args.q:
        if robot.loops is not None:  # actuated joints, or every joint by name: assembled
            q = [joint_positions(robot, text) for text in args.q]
        else:
            q = [robot.as_array(parse_joint_values(text)) for text in args.q]
    result = write_report(
        robot,
        args.out,
        q,
        frame=args.frame,
        seed=args.seed,
        joint_error=args.joint_error,
        sweep_samples=args.samples,
        audit_samples=args.audit_samples,
        axes=args.axes,
        reach=args.reach,
        command="robojac " + " ".join(shlex.quote(a) for a in sys.argv[1:])
        if sys.argv and sys.argv[0].endswith("robojac")
        else None,
    )
    if args.json:
        print_json(result.content)
        return 0
    print(f"report written to {result.index_html}")
    print(f"              and {result.report_json}")
    return 0
