#!/usr/bin/env python3
"""Make the README's viewer screenshots (docs/screenshots/*.png) from the real viewer.

Each scene is served by ``robojac.Viewer`` on a free port of 127.0.0.1, opened in headless
Chromium (the browser tests' set-up, see tests/test_browser.py) and captured once the page has
received the scene and stopped changing: the three scenes alone (800x600, ``?panel=0``), then
the served page with its control panel on the UR5 (1280x720) after the panel's IK solve.

Usage: .venv/bin/python scripts/make_screenshots.py [--out docs/screenshots]
Needs Debian's chromium and chromium-driver (scripts/test installs them).
"""

from __future__ import annotations

import argparse
import io
import math
import sys
import tempfile
import time
from pathlib import Path

try:
    from PIL import Image
except ImportError:
    sys.exit("make_screenshots.py needs pillow and selenium: pip install -e '.[test]'")

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from test_browser import (  # noqa: E402
    CHROMEDRIVER,
    CHROMIUM,
    HEIGHT,
    PANEL_VIEW,
    WIDTH,
    open_panel,
    scene_only,
    set_view,
    settled_screenshot,
    start_chromium,
)

import robojac  # noqa: E402
from robojac._io import atomic_write_bytes  # noqa: E402

# name -> (robot, q, overlays, caption)
SCENES = {
    "ur5_screws": (
        "ur5",
        [0.4, -1.2, 1.3, -0.6, 1.2, 0.0],
        ("screws", "frames"),
        "UR5 (example-robot-data meshes): joint screw axes and the tool frame",
    ),
    "puma560_ellipsoid": (
        "puma560",
        [0.4, -0.6, 0.9, 0.0, 0.7, 0.0],
        ("ellipsoid", "screws"),
        "Puma 560: translational manipulability ellipsoid at the tool, screw axes",
    ),
    "planar_3r_lost": (
        "planar_3r",
        [0.5, 0.0, math.pi / 3],
        ("lost", "ellipsoid"),
        "planar 3R at a singularity (q2 = 0): the lost direction and the flat velocity ellipsoid",
    ),
}


PANEL = (
    "ur5_panel",
    "ur5",
    [0.4, -1.2, 1.3, -0.6, 1.2, 0.0],
    ("ellipsoid", "frames"),
    [0.3, -1.0, 1.1, -0.5, 1.3, 0.2],  # the pose whose tool pose the IK fields ask for
    "UR5 in the served page: joint sliders, live singularity readouts, overlays, an IK target",
)

_SOLVE_JS = """
['x', 'y', 'z', 'roll', 'pitch', 'yaw'].forEach((n, i) => {
  document.querySelector(`[data-ik=${n}]`).value = arguments[0][i]; });
document.querySelector('[data-ik=solve]').click();
"""
_SOLVED_JS = "return document.querySelector('[data-ik=status]').textContent === 'solved';"


def _panel_shot(driver) -> object:
    """The UR5's served page with its panel, after an IK solve from the panel."""
    import numpy as np
    import pinocchio as pin

    _, source, q, overlays, goal, _ = PANEL
    set_view(driver, *PANEL_VIEW)
    try:
        with robojac.Viewer(robojac.load(source), port=0, q=q) as viewer:
            viewer.show(overlays)
            open_panel(driver, viewer)
            M = viewer.robot.transform_frame_to_world(goal)
            rpy = np.asarray(pin.rpy.matrixToRpy(M.rotation)).ravel()
            target = [f"{v:.4f}" for v in (*M.translation, *rpy)]
            driver.execute_script(_SOLVE_JS, target)
            deadline = time.monotonic() + 30
            while not driver.execute_script(_SOLVED_JS):
                if time.monotonic() > deadline:
                    raise RuntimeError("the panel's IK solve did not finish")
                time.sleep(0.05)
            viewer.frame_camera()  # the camera on the pose the solve reached
            return settled_screenshot(driver, viewer._visual_model.ngeoms)
    finally:
        set_view(driver, WIDTH, HEIGHT)


def _save(pixels, target: Path, caption: str) -> None:
    png = io.BytesIO()
    Image.fromarray(pixels).save(png, format="PNG", optimize=True)
    atomic_write_bytes(target, png.getvalue())
    shown = target.relative_to(ROOT) if target.is_relative_to(ROOT) else target
    print(f"wrote {shown}: {caption}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "screenshots")
    args = parser.parse_args(argv)
    args.out = args.out.resolve()
    if not CHROMIUM or not CHROMEDRIVER:
        print("make_screenshots: chromium and chromedriver are needed", file=sys.stderr)
        return 1
    with tempfile.TemporaryDirectory() as profile:
        driver = start_chromium(Path(profile))
        try:
            for name, (source, q, overlays, caption) in SCENES.items():
                with robojac.Viewer(robojac.load(source), port=0, q=q) as viewer:
                    viewer.show(overlays)
                    driver.get(scene_only(viewer.url))
                    pixels = settled_screenshot(driver, viewer._visual_model.ngeoms)
                _save(pixels, args.out / f"{name}.png", caption)
            _save(_panel_shot(driver), args.out / f"{PANEL[0]}.png", PANEL[-1])
        finally:
            driver.quit()
    return 0


if __name__ == "__main__":
    sys.exit(main())
