"""Exceptions raised by robojac. Every one derives from :class:`RobojacError`.

Each error names the culprit (file, line, joint, frame) and, where it helps, the valid
alternatives, so that a message printed on the command line is enough to fix the input.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Sequence


def _close_matches(
    name: str, valid: list[str], *, listed: bool = False
) -> tuple[tuple[str, ...], str]:
    """Up to five names close to ``name`` and the " Did you mean: ...?" hint (or "").

    With ``listed`` (the message lists every valid name anyway) the hint is left out when it
    would name every valid name again ("Did you mean: j3, j2, j1? Valid: j1, j2, j3").
    """
    close = tuple(difflib.get_close_matches(name, valid, n=5, cutoff=0.5))
    if not close or (listed and set(close) >= set(valid)):
        return close, ""
    return close, f" Did you mean: {', '.join(close)}?"


class RobojacError(Exception):
    """Root of all robojac errors."""


class URDFError(RobojacError):
    """A robot description cannot be used. ``problems`` holds every error found.

    Attributes:
        problems: the preflight problems (``robojac.preflight.Problem``) that made the file
            unusable, first one first.
        file: the file (or ``"<string>"``) the problems are in.
    """

    def __init__(self, message: str, *, problems: Sequence = (), file: str | None = None):
        super().__init__(message)
        self.problems = tuple(problems)
        self.file = file


class RobotNotFound(RobojacError):
    """A robot source is neither a file, a URDF string, nor a known robot name."""


class FrameNotFound(RobojacError):
    """A frame name does not exist in the robot; the message lists close matches."""

    def __init__(self, name: str, robot: str, valid: Iterable[str]):
        valid = list(valid)
        self.name = name
        self.close_matches, hint = _close_matches(name, valid)
        super().__init__(
            f"robot {robot!r} has no frame {name!r}.{hint} "
            f"({len(valid)} frames; `robojac inspect` lists them)"
        )


class JointNotFound(RobojacError):
    """A joint name does not exist (or has no degree of freedom); lists close matches."""

    def __init__(self, name: str, robot: str, valid: Iterable[str]):
        valid = list(valid)
        self.name = name
        self.close_matches, hint = _close_matches(name, valid, listed=True)
        super().__init__(
            f"robot {robot!r} has no joint {name!r} with a degree of freedom.{hint} "
            f"Valid: {', '.join(valid)}"
        )


class InvalidConfiguration(RobojacError):
    """Joint positions of the wrong length, with unknown names, or not finite."""


class InvalidArgument(RobojacError):
    """An argument (a reference frame name, an axis list, a number) is not valid."""


class SnapshotError(RobojacError):
    """A kinematics snapshot file is missing, corrupt or of an unknown version."""


class AssemblyError(RobojacError):
    """A closed chain's loops cannot be closed for the given actuator positions, a full
    configuration given by the user leaves a loop open, or the mechanism sits at a parallel
    singularity where its actuators do not determine its motion."""
