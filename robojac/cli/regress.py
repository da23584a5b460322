"""``robojac snapshot``, ``robojac regress``, ``robojac diff``: kinematic regression tests."""

from __future__ import annotations

import argparse
from pathlib import Path

from robojac._io import parse_number
from robojac.cli._common import add_json_arg, name_value_pairs, print_json, seed
from robojac.regress import (
    DEFAULT_SAMPLES,
    DEFAULT_SEED,
    Tolerances,
    diff_robots,
    regress,
    snapshot,
    write_snapshot,
)


def register(sub: argparse._SubParsersAction) -> None:
    """Add this module's sub-commands to ``robojac``."""
    p = sub.add_parser(
        "snapshot",
        help="record robots' kinematics to a JSON file for `robojac regress`",
        description="Record, for each robot, the joint table and, at the zero configuration "
        "and N seeded samples, every link frame's pose and the tool Jacobian. An existing file "
        "that differs is not overwritten without --update.",
    )
    p.add_argument("robots", nargs="+", metavar="ROBOT", help="robot sources (files or names)")
    p.add_argument("-o", "--output", required=True, metavar="FILE", help="snapshot file to write")
    _add_sampling_args(p)
    p.add_argument("--update", action="store_true", help="replace an existing, different file")
    _add_load_args(p)
    _add_tolerance_args(p)
    add_json_arg(p)
    p.set_defaults(handler=cmd_snapshot)

    p = sub.add_parser(
        "regress",
        help="recompute a snapshot and explain what changed; exit 1 on change",
        description="Reload every robot of a snapshot file, evaluate it at the recorded "
        "configurations and compare within the file's tolerances.",
    )
    p.add_argument("file", metavar="FILE.json", help="snapshot written by `robojac snapshot`")
    p.add_argument(
        "--robot",
        action="append",
        default=[],
        metavar="NAME=SOURCE",
        help="compare robot NAME of the file against SOURCE instead of its recorded source "
        "(repeatable)",
    )
    add_json_arg(p)
    p.set_defaults(handler=cmd_regress)

    p = sub.add_parser(
        "diff",
        help="semantic kinematic diff between two robot versions; exit 1 if they differ",
        description="Compare two versions of a robot at the same seeded configurations "
        "(drawn within OLD's limits, carried over to NEW by joint name).",
    )
    p.add_argument("old", metavar="OLD", help="the reference robot (file or name)")
    p.add_argument("new", metavar="NEW", help="the version to compare (file or name)")
    _add_sampling_args(p)
    p.add_argument("--floating-base", action="store_true", help="add a free-flyer root joint")
    _add_tolerance_args(p)
    add_json_arg(p)
    p.set_defaults(handler=cmd_diff)


def _add_sampling_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--samples",
        type=int,
        default=DEFAULT_SAMPLES,
        metavar="N",
        help=f"seeded random configurations besides zero (default {DEFAULT_SAMPLES})",
    )
    p.add_argument(
        "--seed", type=seed, default=DEFAULT_SEED, help=f"random seed (default {DEFAULT_SEED})"
    )


def _add_load_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--floating-base", action="store_true", help="add a free-flyer root joint")
    p.add_argument(
        "--xacro-arg",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="argument for .xacro files (repeatable; recorded in the file)",
    )


def _add_tolerance_args(p: argparse.ArgumentParser) -> None:
    # the defaults are Tolerances()'s, as text: the values given are parsed by _tolerances
    defaults = Tolerances()
    for name, metavar, what in (
        ("position", "M", "[m]"),
        ("rotation", "RAD", "[rad]"),
        ("jacobian", "X", "Jacobian entries"),
    ):
        default = repr(getattr(defaults, name))
        p.add_argument(
            f"--{name}-tol", default=default, metavar=metavar, help=f"{what} (default {default})"
        )


def _tolerances(args: argparse.Namespace) -> Tolerances:
    return Tolerances(
        position=parse_number(args.position_tol),
        rotation=parse_number(args.rotation_tol),
        jacobian=parse_number(args.jacobian_tol),
    )


def cmd_snapshot(args: argparse.Namespace) -> int:
    snap = snapshot(
        args.robots,
        samples=args.samples,
        seed=args.seed,
        tolerances=_tolerances(args),
        floating_base=args.floating_base,
        xacro_args=name_value_pairs(args.xacro_arg, "--xacro-arg") or None,
    )
    status = write_snapshot(args.output, snap, update=args.update)
    size = Path(args.output).stat().st_size
    if args.json:
        print_json({"path": args.output, "status": status, "bytes": size, "robots": snap.names})
        return 0
    n = args.samples + 1
    what = {"created": "wrote", "updated": "updated", "unchanged": "unchanged:"}[status]
    print(
        f"{what} {args.output} ({len(snap.robots)} robot{'s' if len(snap.robots) != 1 else ''}: "
        f"{', '.join(snap.names)}; {n} configurations each; {size / 1024:.1f} KiB)"
    )
    return 0


def cmd_regress(args: argparse.Namespace) -> int:
    result = regress(args.file, name_value_pairs(args.robot, "--robot") or None)
    if args.json:
        print_json(result.to_dict())
    else:
        print(result.describe())
    return 0 if result.ok else 1


def cmd_diff(args: argparse.Namespace) -> int:
    result = diff_robots(
        args.old,
        args.new,
        samples=args.samples,
        seed=args.seed,
        tolerances=_tolerances(args),
        floating_base=args.floating_base,
    )
    if args.json:
        print_json(result.to_dict())
    else:
        print(result.describe())
    return 0 if result.ok else 1
