"""Shared fixtures: the two tiers of robots (the book's, with closed forms; real arms from
example-robot-data) and paths to test data; the viewer tests' process helpers."""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
from collections.abc import Iterator
from functools import cache
from pathlib import Path
from typing import Any

import pytest

import robojac

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
ROBOTS = ROOT / "robots"

BOOK_ROBOTS = (
    "planar_3r",
    "wrist_3r",
    "puma560",
    "torus_3r",
    "torus_3r_short",
    "rp_planar",
    "t3_wrist",
)
CLOSED_ROBOTS = ("planar_3rpr", "five_bar", "delta")  # closed chains: URDF + ROBOT.loops.yaml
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


# --------------------------------------------------------------------------------------------
# the viewer's processes (test_viewer.py, test_browser.py)


def meshcat_server_processes() -> set[int]:
    """PIDs of every meshcat server process on the machine (``meshcat-server`` or
    ``python -m meshcat.servers.zmqserver``)."""
    out = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes()
        except OSError:
            continue
        if b"meshcat.servers.zmqserver" in cmdline or b"meshcat-server" in cmdline:
            out.add(int(entry.name))
    return out


@contextlib.contextmanager
def serving(*argv: str) -> Iterator[tuple[subprocess.Popen, dict[str, Any]]]:
    """``robojac serve *argv --json`` in a child process: yields it and the JSON it printed
    (url, port, ...). On exit a server still running is killed, and its pipes are closed."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "robojac", "serve", *argv, "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    try:
        yield proc, json.loads(proc.stdout.readline())
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()
        proc.stderr.close()


@pytest.fixture(scope="module")
def five():
    """The bundled five-bar (robots/five_bar.urdf + five_bar.loops.yaml)."""
    return robojac.load("five_bar")


@pytest.fixture(scope="module")
def rpr():
    """The bundled planar 3-RPR (robots/planar_3rpr.urdf + planar_3rpr.loops.yaml)."""
    return robojac.load("planar_3rpr")


def delta_leg_gaps(p, hips) -> list[float]:
    """Per leg of the bundled delta, |W_i - E_i| - l_b [m] at platform position p (3,) and hip
    angles ``hips`` (3,) [rad]: zero when the leg's closed-form equation
    |Rz(-gamma_i) p + (r, 0, 0) - E_i(t_i)| = l_b holds (robots/README.md: hips at radius 0.2 m,
    upper arms 0.2 m, forearms l_b = 0.45 m, platform radius r = 0.05 m)."""
    import math

    import numpy as np

    gaps = []
    for i, t in enumerate(hips):
        g = 2 * math.pi * i / 3
        c, sn = math.cos(g), math.sin(g)
        W = np.array([c * p[0] + sn * p[1] + 0.05, -sn * p[0] + c * p[1], p[2]])
        E = np.array([0.2 + 0.2 * math.cos(t), 0, -0.2 * math.sin(t)])
        gaps.append(float(np.linalg.norm(W - E) - 0.45))
    return gaps
