"""``robojac list``, ``robojac inspect``, ``robojac check``."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from robojac._io import format_number, format_table
from robojac.cli._common import add_json_arg, add_robot_args, load_robot, print_json, warn


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("list", help="the robot names `load` accepts")
    add_json_arg(p)
    p.set_defaults(handler=cmd_list)

    p = sub.add_parser("inspect", help="joints, frames, sizes and tool frame of a robot")
    add_robot_args(p, frame=False)
    p.add_argument("--tool", default=None, help="override the default tool frame")
    p.add_argument("--all-frames", action="store_true", help="list every frame, not only links")
    add_json_arg(p)
    p.set_defaults(handler=cmd_inspect)

    p = sub.add_parser(
        "check",
        help="preflight URDF files (with their loops sidecar) and MJCF files; exit 1 if any is "
        "unusable",
    )
    p.add_argument("files", nargs="+", metavar="FILE")
    p.add_argument("--package-dir", action="append", default=[], metavar="DIR")
    add_json_arg(p)
    p.set_defaults(handler=cmd_check)


def cmd_list(args: argparse.Namespace) -> int:
    from robojac.model import available_robots, refused_robots

    robots = [(r, None) for r in available_robots()] + refused_robots()
    if args.json:
        print_json([{**r.to_dict(), "refused": reason} for r, reason in robots])
        return 0
    rows = [(r.name, r.origin, r.description) for r, reason in robots if reason is None]
    print(format_table(rows, ["name", "origin", "description"]))
    for r, reason in robots:
        if reason is not None:
            print(f"not loaded: {r.name}: {reason}")
    return 0


def _count(n: int, noun: str) -> str:
    """``1 error``, ``2 errors``, ``0 warnings``."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def _limits(j) -> str:
    if j.type in ("revolute", "prismatic"):
        return f"[{format_number(j.lower[0], 3)}, {format_number(j.upper[0], 3)}]"
    return "-"


def cmd_inspect(args: argparse.Namespace) -> int:
    robot = load_robot(args, tool=args.tool)
    if args.json:
        print_json(robot.summary())
        return 0
    print(f"robot {robot.name}  ({robot.source})")
    dof = f"{robot.dof}"  # a closed chain: its mobility, as inspect --json's dof
    if robot.loops is not None:
        dof = f"{robot.loops.mobility} (tree dof {robot.dof})"
    print(
        f"nq = {robot.nq}, nv = {robot.nv}, dof = {dof}, "
        f"floating base: {'yes' if robot.floating_base else 'no'}, tool frame: {robot.tool_frame}"
    )
    print()
    rows = []
    for j in robot.joints:
        axis = (
            " ".join(format_number(a, 3) for a in j.axis)
            if j.type not in ("floating", "planar")
            else "-"
        )
        mimic = f"{j.mimic.multiplier:g}*{j.mimic.leader}{j.mimic.offset:+g}" if j.mimic else ""
        rows.append(
            (
                "-" if j.dof_index is None else str(j.dof_index),
                j.name,
                j.type,
                f"{j.parent} -> {j.child}",
                axis,
                _limits(j),
                f"{j.idx_q}:{j.idx_q + j.nq}",
                f"{j.idx_v}:{j.idx_v + j.nv}",
                mimic,
            )
        )
    print(
        format_table(
            rows, ["#", "joint", "type", "parent -> child", "axis", "limits", "q", "v", "mimic"]
        )
    )
    if robot.loops is not None:
        loops = robot.loops
        print()
        print(
            f"closed chain ({loops.source}): mobility {loops.mobility} (tree dof {robot.dof}, "
            f"constraint rank {loops.constraint_rank}); actuated joints, the order of --q: "
            + ", ".join(loops.actuated)
        )
        for c in loops.closures:
            print(f"  loop {c.frame_a} = {c.frame_b} ({c.kind}): joints {', '.join(c.joints)}")
    print()
    frames = [f for f in robot.frames if args.all_frames or f.type == "body"]
    kind = "frames" if args.all_frames else "link frames (--all-frames for all)"
    print(f"{kind}: " + ", ".join(f.name for f in frames))
    for w in robot.warnings:
        warn(w)
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    from robojac.exceptions import RobojacError, URDFError
    from robojac.model import _load_checked
    from robojac.preflight import CheckResult, Problem

    def failed(f: str, message: str) -> CheckResult:
        return CheckResult(file=f, errors=(Problem(message, None, None),), warnings=())

    results = []
    for f in args.files:
        path = Path(f)
        if path.exists() and not path.is_file():
            what = "a folder" if path.is_dir() else "a device or pipe"
            results.append(failed(f, f"{f}: {what}, not a URDF file"))
            continue
        if not path.is_file():
            results.append(failed(f, f"{f}: no such file"))
            continue
        if _is_mjcf_file(path):  # MJCF: robojac.mjcf's preflight, by loading
            results.append(_check_by_loading(f, path))
            continue
        # the very load() runs (preflight, Pinocchio, the loops file beside it): `check` says
        # ok exactly when `load` succeeds
        try:
            _, result = _load_checked(path, package_dirs=args.package_dir)
        except URDFError as exc:  # unreadable text, a failed xacro expansion, a bad loops file
            errors = tuple(exc.problems) or (Problem(str(exc), None, None),)
            results.append(CheckResult(file=exc.file or f, errors=errors, warnings=()))
            continue
        except RobojacError as exc:
            results.append(failed(f, str(exc)))
            continue
        results.append(dataclasses.replace(result, file=f))
    if args.json:
        print_json([r.to_dict() for r in results])
    else:
        for r in results:
            status = "ok" if r.ok else "FAILED"
            counts = f"{_count(len(r.errors), 'error')}, {_count(len(r.warnings), 'warning')}"
            print(f"{r.file}: {status} ({counts})")
            for kind, problems in (("error", r.errors), ("warning", r.warnings)):
                for pr in problems:
                    print(f"  {pr.where(r.file)}: {kind}: {pr.message}")
    return 0 if all(r.ok for r in results) else 1


def _is_mjcf_file(path: Path) -> bool:
    from robojac.mjcf import is_mjcf

    try:
        return is_mjcf(path.read_text(encoding="utf-8", errors="replace")[:4096])
    except OSError:
        return False


def _check_by_loading(label: str, path: Path, *, own_warnings: bool = True):
    """Preflight a MJCF file or a loops sidecar by loading the robot: its errors (file and
    line) become a CheckResult."""
    from robojac.exceptions import RobojacError, URDFError
    from robojac.model import load
    from robojac.preflight import CheckResult, Problem

    try:
        robot = load(path)
    except URDFError as exc:
        errors = tuple(exc.problems) or (Problem(str(exc), None, None),)
        return CheckResult(file=exc.file or label, errors=errors, warnings=())
    except RobojacError as exc:
        return CheckResult(file=label, errors=(Problem(str(exc), None, None),), warnings=())
    # a sidecar's result leaves the URDF's warnings to the URDF's own result
    warnings = tuple(Problem(w, None, None) for w in robot.warnings) if own_warnings else ()
    return CheckResult(file=label, errors=(), warnings=warnings)
