"""The ``robojac`` command line. Each sub-command lives in a module of this package with a
``register(subparsers)`` function; a handler parses, calls the public API, and prints a table
for people or JSON for machines (``--json``). Errors print one line and exit 1 (2 for usage).
"""

from __future__ import annotations

import argparse
import importlib
import re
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
    "robojac.cli.reach",  # reach, place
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


# `--q -pi/2,0,0`: argparse takes a value that starts with "-" for an option and refuses it;
# a value that reads as a number expression is glued to its option (`--q=-pi/2,0,0`).
_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d|pi\b|tau\b|sqrt\(|deg\(|\()")


def _glue_negative_values(argv: Sequence[str]) -> list[str]:
    out: list[str] = []
    for token in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and _NEGATIVE_VALUE.match(token):
            out[-1] = f"{out[-1]}={token}"
        else:
            out.append(token)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    argv = _glue_negative_values(sys.argv[1:] if argv is None else list(argv))
    args = parser.parse_args(argv)
    try:
        code = args.handler(args)
    except RobojacError as exc:
        print(f"robojac {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # e.g. `robojac inspect ur5 | head`
        return 0
    except OSError as exc:  # an output path that is a file, a read-only folder, a full disk
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"robojac {args.command}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    except MemoryError:
        print(
            f"robojac {args.command}: error: out of memory (ask for fewer samples or a smaller "
            "robot)",
            file=sys.stderr,
        )
        return 1
    except KeyboardInterrupt:
        print(f"robojac {args.command}: interrupted", file=sys.stderr)
        return 130
    return int(code or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
