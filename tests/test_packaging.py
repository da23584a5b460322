"""The installed package: a wheel built from this tree carries the bundled robots."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_wheel_carries_the_bundled_robots(tmp_path):
    """pip builds a wheel (in an isolated build environment, as any user's pip does); unpacked
    away from the source tree, robojac lists and loads every robot of robots/ from inside
    itself (robojac/robots/), not from the checkout."""
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    # every folder of the package is declared: setuptools' ~40-line "Package ... is absent from
    # the `packages` configuration" warning printed through `pip -q` on a fresh scripts/run
    assert "absent from the `packages` configuration" not in proc.stderr, proc.stderr
    (wheel,) = tmp_path.glob("robojac-*.whl")
    site = tmp_path / "site"
    with zipfile.ZipFile(wheel) as zf:
        zf.extractall(site)
    expected = sorted(p.name for p in (ROOT / "robots").glob("*.urdf"))
    assert sorted(p.name for p in (site / "robojac" / "robots").glob("*.urdf")) == expected
    sidecars = sorted(p.name for p in (ROOT / "robots").glob("*.loops.yaml"))
    assert (
        sidecars
        and sorted(p.name for p in (site / "robojac" / "robots").glob("*.loops.yaml")) == sidecars
    )
    # the viewer's control page: its script and style (package data of robojac.viewer)
    static = sorted(p.name for p in (site / "robojac" / "viewer" / "static").iterdir())
    assert static == ["control.css", "control.js"]
    code = (
        "import robojac, robojac.model as m; "
        "print(m.ROBOTS_DIR); print(robojac.__file__); "
        "print(' '.join(r.name for r in m.bundled_robots())); "
        "print(robojac.load('puma560').dof); print(robojac.load('delta').loops.mobility)"
    )
    env = {**os.environ, "PYTHONPATH": str(site)}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env,
        timeout=120,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    robots_dir, init, names, dof, mobility = out.stdout.split("\n")[:5]
    assert Path(init).is_relative_to(site) and Path(robots_dir) == site / "robojac" / "robots"
    assert names.split() == [Path(n).stem for n in expected]
    assert dof == "6" and mobility == "3"
