"""Shared pieces of the sub-commands: robot arguments, joint positions, output."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from robojac._io import dumps_json, parse_joint_values
from robojac.exceptions import InvalidArgument


def add_robot_args(p: argparse.ArgumentParser, *, frame: bool = True) -> None:
    """ROBOT positional plus --floating-base, --package-dir, --xacro-arg (and --frame)."""
    p.add_argument(
        "robot",
        metavar="ROBOT",
        help="a .urdf/.xacro file, a bundled or an "
        "example-robot-data robot name (see `robojac list`)",
    )
    p.add_argument("--floating-base", action="store_true", help="add a free-flyer root joint")
    p.add_argument(
        "--package-dir",
        action="append",
        default=[],
        metavar="DIR",
        help="extra folder for package:// URIs (repeatable)",
    )
    p.add_argument(
        "--xacro-arg",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="argument for a .xacro file (repeatable)",
    )
    if frame:
        p.add_argument("--frame", default=None, help="frame to analyse (default: the tool)")


def add_json_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


def load_robot(args: argparse.Namespace, **kwargs: Any):
    """Load the robot named by ``args.robot`` with the common options."""
    from robojac.model import load

    xargs = name_value_pairs(args.xacro_arg, "--xacro-arg")  # options of add_robot_args
    return load(
        args.robot,
        floating_base=args.floating_base,
        package_dirs=args.package_dir,
        xacro_args=xargs or None,
        **kwargs,
    )


def joint_positions(robot, text: str | None):
    """``--q`` text -> user joint positions (dof,). ``None`` means the zero configuration.
    Accepts ``0,pi/2,0`` and ``j1=0.1,j2=pi/3`` (others 0).

    For a closed-chain robot: a :class:`robojac.loops.ClosedConfiguration` from the actuated
    joints (positional or by name) or every joint by name; ``None`` means the reference
    assembly."""
    if robot.loops is not None:
        from robojac.loops import configuration

        if text is None:
            return configuration(robot, robot.loops.reference[robot.loops.actuated_index])
        return configuration(robot, parse_joint_values(text))
    if text is None:
        return robot.neutral()
    return robot.as_array(parse_joint_values(text))


def print_json(value: Any) -> None:
    sys.stdout.write(dumps_json(value) + "\n")


def warn(msg: str) -> None:
    print(f"warning: {msg}", file=sys.stderr)


def number(text: str) -> float:
    """argparse type: a number or an expression of pi (``pi/100``, ``1e-3``)."""
    from robojac._io import parse_number

    try:
        return parse_number(text)
    except InvalidArgument as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def seed(text: str) -> int:
    """argparse type of ``--seed``: a non-negative integer (numpy's generators refuse others)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"--seed must be a non-negative integer, got {text}")
    return value


def _reference(text: str) -> str:
    from robojac.jacobian import check_reference

    try:
        return check_reference(text)
    except InvalidArgument as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_reference_arg(p: argparse.ArgumentParser) -> None:
    """--reference: world, local, local_world_aligned (default) or screw (case-insensitive)."""
    p.add_argument(
        "--reference",
        type=_reference,
        default="local_world_aligned",
        metavar="R",
        help="Jacobian reference: world, local, local_world_aligned (default) or screw",
    )


def add_q_arg(p: argparse.ArgumentParser) -> None:
    """--q: joint positions in `inspect` order or name=value pairs (default: zeros)."""
    p.add_argument(
        "--q",
        default=None,
        metavar="Q",
        help="joint positions in `inspect` order, e.g. 0,pi/2,0 or j2=pi/2 (default: all zero); "
        "for a closed chain the actuated joints, or every joint as name=value (default: the "
        "reference assembly)",
    )


def name_value_pairs(items: list[str], option: str) -> dict[str, str]:
    """``["a=1", "b="]`` -> ``{"a": "1", "b": ""}`` (an empty xacro argument is legal; an
    empty robot source fails when loaded); a missing ``=`` or name is an InvalidArgument."""
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise InvalidArgument(f"{option} expects NAME=VALUE, got {item!r}")
        out[name] = value
    return out
