"""pytest plugin: the ``robot_snapshot`` fixture, kinematic regression tests for robot models.

Registered under the ``pytest11`` entry point, so installing robojac is enough::

    def test_kinematics(robot_snapshot):
        robot_snapshot.check("../urdf/my_robot.urdf")  # relative to the test file

Each test keeps its snapshot in ``<test folder>/__snapshots__/<test name>.json`` (the folder is
the ``robojac_snapshot_dir`` ini option). Behaviour:

* **first run** (no snapshot for the robot yet): the snapshot is recorded and the test passes
  with a :class:`RobojacSnapshotWarning` naming the file, like Jest. Recording is convenient
  locally, and the warning tells you to commit the file. Under ``--robojac-ci`` a missing
  snapshot fails instead, so a snapshot nobody committed cannot pass in CI.
* **later runs**: the robot is evaluated at the recorded configurations; any change beyond the
  recorded tolerances fails the test with the semantic diff of :mod:`robojac.regress`.
* ``--robojac-update``: re-record every snapshot the selected tests check (a test's file then
  holds exactly the robots it checked in this run).

This module imports nothing heavy at collection time: Pinocchio is imported when a test first
uses the fixture.
"""

from __future__ import annotations

import os
import re
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

if TYPE_CHECKING:  # the plugin loads in every pytest session: keep Pinocchio out of it
    from robojac.model import Robot
    from robojac.regress import DiffResult, RobotSnapshot, Tolerances

_DIR_INI = "robojac_snapshot_dir"
_DEFAULT_DIR = "__snapshots__"


class RobojacSnapshotWarning(UserWarning):
    """A robot snapshot was created (first run) and should be committed."""


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("robojac", "robojac kinematic snapshots (robot_snapshot fixture)")
    group.addoption(
        "--robojac-update",
        action="store_true",
        default=False,
        help="robojac: re-record the robot_snapshot files of the selected tests",
    )
    group.addoption(
        "--robojac-ci",
        action="store_true",
        default=False,
        help="robojac: a missing robot snapshot fails instead of being created",
    )
    parser.addini(
        _DIR_INI,
        default=_DEFAULT_DIR,
        help="robojac: folder of robot_snapshot files, relative to each test file "
        f"(default {_DEFAULT_DIR})",
    )


class RobotSnapshotFixture:
    """What the ``robot_snapshot`` fixture gives a test.

    Attributes:
        path: the test's snapshot file.
        update: ``--robojac-update`` was given.
        ci: ``--robojac-ci`` was given.
    """

    def __init__(self, path: Path, test_dir: Path, *, update: bool, ci: bool):
        self.path = path
        self.update = update
        self.ci = ci
        self._test_dir = test_dir
        self._recorded: list[RobotSnapshot] = []  # what this test re-recorded (--robojac-update)

    def check(
        self,
        robot: Robot | str | os.PathLike,
        *,
        samples: int | None = None,
        seed: int | None = None,
        tolerances: Tolerances | None = None,
        floating_base: bool = False,
        tool: str | None = None,
    ) -> DiffResult | None:
        """Compare ``robot`` with its snapshot; record it when there is none yet.

        Args:
            robot: a :class:`robojac.Robot`, a URDF/xacro path (relative paths are resolved
                from the test file's folder first), or a robot name ``robojac.load`` knows.
            samples: seeded configurations besides zero when recording (default 8).
            seed: their seed (default 0).
            tolerances: a :class:`robojac.regress.Tolerances`; default: the file's when
                comparing, the defaults (1e-6 m, 1e-6 rad, 1e-6) when recording.
            floating_base: add a free-flyer when loading a source.
            tool: tool frame whose Jacobian is recorded (default: the robot's).

        Returns:
            The :class:`robojac.regress.DiffResult` when a snapshot was compared, None when one
            was recorded.

        Fails the test (``pytest.fail``) with the semantic diff when the robot changed, or when
        the snapshot file is corrupt.
        """
        from robojac.exceptions import SnapshotError
        from robojac.model import Robot, load
        from robojac.regress import (
            DEFAULT_SAMPLES,
            DEFAULT_SEED,
            Snapshot,
            compare,
            read_snapshot,
            snapshot,
            write_snapshot,
        )

        if not isinstance(robot, Robot):
            robot = load(self._resolve(robot), floating_base=floating_base, tool=tool)
        elif tool is not None:
            robot = robot.with_tool(tool)

        existing = None
        if self.path.exists() and not self.update:
            try:
                existing = read_snapshot(self.path)
            except SnapshotError as exc:
                pytest.fail(
                    f"robojac: {exc}\n(run pytest --robojac-update to re-record it)",
                    pytrace=False,
                )
        if existing is not None and robot.name in existing.names:
            result = compare(existing.robot(robot.name), robot, tolerances=tolerances)
            if not result.ok:
                pytest.fail(
                    f"robojac: robot {robot.name!r} no longer matches {self.path}\n"
                    f"{result.describe()}\n"
                    "If the change is intended, re-record with pytest --robojac-update.",
                    pytrace=False,
                )
            return result

        if self.ci and not self.update:
            pytest.fail(
                f"robojac: no snapshot of robot {robot.name!r} in {self.path} (--robojac-ci); "
                "record it with pytest --robojac-update and commit the file",
                pytrace=False,
            )
        new = snapshot(
            robot,
            samples=DEFAULT_SAMPLES if samples is None else samples,
            seed=DEFAULT_SEED if seed is None else seed,
            tolerances=tolerances,
        )
        record = new.robots[0]
        if self.update:
            self._recorded = [r for r in self._recorded if r.name != record.name] + [record]
            kept: tuple[RobotSnapshot, ...] = tuple(self._recorded)
        else:
            kept = (existing.robots if existing is not None else ()) + (record,)
        # the tolerances given (new's), else the file's, else the defaults (new's)
        tol = existing.tolerances if existing is not None and tolerances is None else new.tolerances
        merged = Snapshot(
            robots=kept,
            tolerances=tol,
            robojac_version=new.robojac_version,
            pinocchio_version=new.pinocchio_version,
        )
        status = write_snapshot(self.path, merged, update=True)
        if not self.update:
            warnings.warn(
                RobojacSnapshotWarning(
                    f"robojac: recorded a new snapshot of robot {robot.name!r} in {self.path} "
                    f"({status}); commit it"
                ),
                stacklevel=2,
            )
        return None

    def _resolve(self, source: str | os.PathLike) -> str | os.PathLike:
        if isinstance(source, str) and source.lstrip().startswith("<"):
            return source  # URDF text
        candidate = self._test_dir / Path(source)
        return candidate if candidate.exists() else source


def _file_name(nodeid: str) -> str:
    """``tests/test_x.py::TestArm::test_k[ur5]`` -> ``TestArm_test_k_ur5.json``."""
    name = nodeid.split("::", 1)[-1]
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") + ".json"


@pytest.fixture
def robot_snapshot(request: pytest.FixtureRequest) -> RobotSnapshotFixture:
    """Kinematic snapshot of robots, stored next to the test (see :mod:`robojac.pytest_plugin`).

    ``robot_snapshot.check("my_robot.urdf")`` records the robot on the first run and fails with
    a semantic diff when a later URDF edit moves a frame, changes a joint or a limit.
    """
    test_dir = Path(str(request.node.path)).parent
    folder = request.config.getini(_DIR_INI) or _DEFAULT_DIR
    path = test_dir / folder / _file_name(request.node.nodeid)
    return RobotSnapshotFixture(
        path,
        test_dir,
        update=request.config.getoption("--robojac-update"),
        ci=request.config.getoption("--robojac-ci"),
    )
