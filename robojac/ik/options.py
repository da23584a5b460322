"""The options of a solve: the method, its tolerances and budgets, validated once."""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field
from typing import Literal

from robojac.exceptions import InvalidArgument
from robojac.ik.damped import _ITERATIONS_PER_START
from robojac.ik.newton import _NEWTON_ITERATIONS

Method = Literal["newton", "lm", "dls"]
METHODS: tuple[str, ...] = ("newton", "lm", "dls")
# lm/dls: a stalled start whose |f| is below this fraction of the smaller success tolerance
# counts as converged (the numerical floor of a singular root lies between tol and that)
_ACCEPT_FRACTION = 1e-2


@dataclass(frozen=True)
class IKOptions:
    """What :func:`solve_ik` and :func:`solve_ik_batch` were asked for, validated once (see
    their arguments of the same names).

    Attributes:
        method: ``"newton"``, ``"lm"`` or ``"dls"`` (given in any case).
        tol: the solver stops at ``|f| <= tol`` [mixed m, rad].
        max_iterations: iteration budget over all starts (None: the default).
        max_time: wall-clock budget [s] or None.
        restarts: restarts allowed (lm, dls).
        seed: seed of the random restarts (None: fresh entropy).
        position_tolerance: success threshold on the position error [m].
        orientation_tolerance: success threshold on the orientation error [rad].
        budget: the iteration budget in force: ``max_iterations``, or 100 for newton, else 50
            per start allowed (derived).
        accept: lm/dls: an error norm below which a stall counts as converged, 1e-2 x the
            smaller success tolerance (derived).
    """

    method: str = "lm"
    tol: float = 1e-10
    max_iterations: int | None = None
    max_time: float | None = None
    restarts: int = 50
    seed: int | None = 0
    position_tolerance: float = 1e-6
    orientation_tolerance: float = 1e-6
    budget: int = field(init=False)
    accept: float = field(init=False)

    def __post_init__(self) -> None:
        method = str(self.method).lower()
        if method not in METHODS:
            raise InvalidArgument(
                f"unknown IK method {self.method!r}; use one of: {', '.join(METHODS)}"
            )
        self._check()
        if self.max_iterations is not None:
            budget = self.max_iterations
        elif method == "newton":
            budget = _NEWTON_ITERATIONS
        else:
            budget = _ITERATIONS_PER_START * (self.restarts + 1)
        accept = min(self.position_tolerance, self.orientation_tolerance) * _ACCEPT_FRACTION
        object.__setattr__(self, "method", method)
        object.__setattr__(self, "budget", budget)
        object.__setattr__(self, "accept", accept)

    def _check(self) -> None:
        tol, pt, ot = self.tol, self.position_tolerance, self.orientation_tolerance
        if not (tol > 0 and math.isfinite(tol)):
            raise InvalidArgument(f"tol must be a positive number, got {tol!r}")
        if self.max_iterations is not None and self.max_iterations < 1:
            raise InvalidArgument(f"max_iterations must be at least 1, got {self.max_iterations!r}")
        if self.max_time is not None and not self.max_time > 0:
            raise InvalidArgument(f"max_time must be positive [s], got {self.max_time!r}")
        if self.restarts < 0:
            raise InvalidArgument(f"restarts must be >= 0, got {self.restarts!r}")
        if not pt > 0:
            raise InvalidArgument(f"position_tolerance must be positive [m], got {pt!r}")
        if not ot > 0:
            raise InvalidArgument(f"orientation_tolerance must be positive [rad], got {ot!r}")

    @property
    def lm(self) -> bool:
        """The method is Levenberg-Marquardt."""
        return self.method == "lm"

    def deadline(self) -> float | None:
        """``time.perf_counter()`` by which the solver must stop, from now (None: no limit)."""
        return None if self.max_time is None else time.perf_counter() + self.max_time


@functools.lru_cache(maxsize=64)
def _cached(**kwargs: object) -> IKOptions:
    return IKOptions(**kwargs)  # type: ignore[arg-type]


def options(**kwargs: object) -> IKOptions:
    """``IKOptions(**kwargs)``, the same object again for the same arguments (it is frozen:
    a loop of solves validates its options once)."""
    try:
        return _cached(**kwargs)
    except TypeError:  # an unhashable argument: validated (and refused) without the cache
        return IKOptions(**kwargs)  # type: ignore[arg-type]
