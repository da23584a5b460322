"""pytest plugin: the ``robot_snapshot`` fixture (kinematic regression tests for robot models).

Registered under the ``pytest11`` entry point; imports nothing heavy until the fixture is used.
"""

from __future__ import annotations

import pytest


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("robojac", "robojac kinematic snapshots")
    group.addoption(
        "--robojac-update",
        action="store_true",
        default=False,
        help="robojac: rewrite robot_snapshot files instead of comparing against them",
    )
