"""The ``robojac`` command line. Each sub-command lives in a module of this package with a
``register(subparsers)`` function; a handler parses, calls the public API, and prints a table
for people or JSON for machines (``--json``). Errors print one line and exit 1 (2 for usage).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from robojac import __version__
from robojac.exceptions import RobojacError

# one module per group of commands, in the order `robojac --help` lists them
_COMMAND_MODULES = (
    "robojac.cli.model",  # list, inspect, check
    "robojac.cli.jacobian",  # jacobian, audit
    "robojac.cli.ik",  # ik
    "robojac.cli.analysis",  # singularity, errors
    "robojac.cli.sweep",  # sweep, report
    "robojac.cli.viewer",  # serve
    "robojac.cli.regress",  # snapshot, regress, diff
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="robojac",
        description="Jacobians, singularities, IK and regression tests for URDF robots.",
    )
    parser.add_argument("--version", action="version", version=f"robojac {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in _COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code = args.handler(args)
    except RobojacError as exc:
        print(f"robojac {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"robojac {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `robojac inspect ur5 | head`
        return 0
    return int(code or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
