"""Shared fixtures: the two tiers of robots (the book's, with closed forms; real arms from
example-robot-data) and paths to test data."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import pytest

import robojac

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
ROBOTS = ROOT / "robots"

BOOK_ROBOTS = ("planar_3r", "wrist_3r", "puma560", "torus_3r", "torus_3r_short", "rp_planar")
ERD_ARMS = ("ur5", "panda", "kinova", "xarm7", "z1", "so100", "talos_arm")
CONTINUOUS = str(DATA / "continuous_2r.urdf")
MIMIC = str(DATA / "mimic_gripper.urdf")


@cache
def cached_robot(source: str, floating_base: bool = False) -> robojac.Robot:
    """Load once per test session (robots are read-only for the tests that share them)."""
    return robojac.load(source, floating_base=floating_base)


@pytest.fixture
def data_dir() -> Path:
    return DATA
