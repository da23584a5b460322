"""The options of a solve: method names, tolerances and budgets, validated once."""

from __future__ import annotations

import math
from typing import Literal

from robojac.exceptions import InvalidArgument

Method = Literal["newton", "lm", "dls"]


METHODS: tuple[str, ...] = ("newton", "lm", "dls")


def _check_method(method: str) -> str:
    m = str(method).lower()
    if m not in METHODS:
        raise InvalidArgument(f"unknown IK method {method!r}; use one of: {', '.join(METHODS)}")
    return m


def _check_budgets(
    tol: float,
    max_iterations: int | None,
    max_time: float | None,
    restarts: int,
    position_tolerance: float,
    orientation_tolerance: float,
) -> None:
    if not (tol > 0 and math.isfinite(tol)):
        raise InvalidArgument(f"tol must be a positive number, got {tol!r}")
    if max_iterations is not None and max_iterations < 1:
        raise InvalidArgument(f"max_iterations must be at least 1, got {max_iterations!r}")
    if max_time is not None and not max_time > 0:
        raise InvalidArgument(f"max_time must be positive [s], got {max_time!r}")
    if restarts < 0:
        raise InvalidArgument(f"restarts must be >= 0, got {restarts!r}")
    if not position_tolerance > 0:
        raise InvalidArgument(
            f"position_tolerance must be positive [m], got {position_tolerance!r}"
        )
    if not orientation_tolerance > 0:
        raise InvalidArgument(
            f"orientation_tolerance must be positive [rad], got {orientation_tolerance!r}"
        )
