"""The viewer in a real browser: headless Debian Chromium (software WebGL) driven by selenium.

What is measured, on 800x600 screenshots taken once the page has stopped receiving scene
commands and two consecutive screenshots are identical:

* the robot renders: against the same page with the robot hidden (the empty scene: same
  camera, background and floor), more than 5 % of the pixels change; the box around them is
  centred (its centre within 8 % of the image size of the image centre), lies inside the image,
  and spans at least half its width or height (the camera framing fills the view);
* two configurations give images that differ in more than 2 % of the pixels, and going back
  to the first gives the first image again (less than 0.01 % different: software rendering is
  deterministic, so the difference is the configuration's);
* each overlay (screws, ellipsoid, frames; lost directions at a singular configuration, the
  trace) changes more than 0.15 % of the pixels (720; the tool frame's axes, the smallest, are
  about 0.24 %), and hiding it restores the image (less than 0.01 % different);
* the static export, opened from a file:// URL after the server is closed, makes no network
  request and renders the same image as the served page (less than 1 % different);
* ``robojac serve`` run as a command serves the same image, then stops on SIGTERM.
* ``scripts/make_screenshots.py`` writes the README's three screenshots (to a temporary folder
  here) and prints nothing on stderr.

Skipped, with the reason, only when Chromium or chromedriver is not installed (``scripts/test``
installs Debian's ``chromium`` and ``chromium-driver``).
"""

from __future__ import annotations

import io
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import meshcat_server_processes, serving
from PIL import Image

import robojac
from robojac.viewer import Viewer

ROOT = Path(__file__).resolve().parent.parent
WIDTH, HEIGHT = 800, 600
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver") or (
    "/usr/bin/chromedriver" if Path("/usr/bin/chromedriver").exists() else None
)
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)

Q1 = [0.4, -0.6, 0.9, 0.0, 0.7, 0.0]
Q2 = [-0.5, -0.2, 0.3, 0.8, 1.2, 0.5]
Q_WRIST = [0.4, -0.6, 0.9, 0.3, 0.0, 0.0]  # q5 = 0: axes 4 and 6 align

pytestmark = pytest.mark.browser


# --------------------------------------------------------------------------------------------
# helpers (scripts/make_screenshots.py uses them too)


def scene_only(url: str) -> str:
    """The served page without its control panel (``?panel=0``): the scene, full-size."""
    return url + ("&" if "?" in url else "?") + "panel=0"


def start_chromium(profile: Path):
    """A headless Chromium with an 800x600 view, driven by selenium."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in (*CHROMIUM_FLAGS, f"--user-data-dir={profile}"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    driver.execute_cdp_cmd(
        "Emulation.setDeviceMetricsOverride",
        {"width": WIDTH, "height": HEIGHT, "deviceScaleFactor": 1, "mobile": False},
    )
    return driver


_MESHES_JS = """
if (typeof viewer === 'undefined' || !viewer.scene) return -1;
let n = 0;
viewer.scene.traverse(o => { if (o.isMesh) n++; });
return n;
"""
_RECEIVED_JS = "return (typeof viewer === 'undefined') ? -1 : (viewer.num_messages_received || 0);"


def settled_screenshot(driver, min_meshes: int = 1, timeout: float = 40.0) -> np.ndarray:
    """(H, W, 3) screenshot once the scene holds ``min_meshes`` meshes, no scene command
    arrived for two polls and two consecutive screenshots are identical (software WebGL
    renders asynchronously, and a page may receive its scene later than it loads)."""
    deadline = time.monotonic() + timeout
    last = None
    stable = 0
    while time.monotonic() < deadline:
        state = (driver.execute_script(_MESHES_JS), driver.execute_script(_RECEIVED_JS))
        png = driver.get_screenshot_as_png()
        if state[0] >= min_meshes and last is not None and (state, png) == last:
            stable += 1
            if stable >= 2:
                return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
        else:
            stable = 0
        last = (state, png)
        time.sleep(0.25)
    raise AssertionError(f"the page did not settle within {timeout} s (meshes, messages: {state})")


def changed(a: np.ndarray, b: np.ndarray, threshold: int = 24) -> np.ndarray:
    """(H, W) mask of the pixels whose colour differs by more than ``threshold`` (0-255)."""
    return np.abs(a.astype(int) - b.astype(int)).max(axis=2) > threshold


def box(mask: np.ndarray) -> tuple[float, float, float, float]:
    """(left, top, right, bottom) of the mask's pixels, as fractions of the image size."""
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    h, w = mask.shape
    return cols[0] / w, rows[0] / h, (cols[-1] + 1) / w, (rows[-1] + 1) / h


# --------------------------------------------------------------------------------------------
# fixtures


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    if not CHROMIUM or not CHROMEDRIVER:
        missing = " and ".join(
            n for n, p in (("chromium", CHROMIUM), ("chromedriver", CHROMEDRIVER)) if not p
        )
        pytest.skip(
            f"{missing} not installed: the browser tests need Debian's chromium and "
            "chromium-driver (scripts/test installs them with apt-get)"
        )
    before = meshcat_server_processes()
    driver = start_chromium(tmp_path_factory.mktemp("chromium-profile"))
    yield driver
    driver.quit()
    assert meshcat_server_processes() - before == set(), "a meshcat server was left running"


class Scene:
    """The puma560 in a served viewer, open in the browser, at Q1, overlays off."""

    def __init__(self, driver, viewer: Viewer) -> None:
        self.driver = driver
        self.viewer = viewer
        self.meshes = viewer._visual_model.ngeoms
        self.url = scene_only(viewer.url)
        self.driver.get(self.url)
        self.base = self.shot()
        viewer.set_visible("robot", False)
        self.empty = self.shot()
        viewer.set_visible("robot", True)
        assert changed(self.shot(), self.base).mean() < 0.0001

    def shot(self) -> np.ndarray:
        if self.driver.current_url != self.url:
            self.driver.get(self.url)
        return settled_screenshot(self.driver, self.meshes)


@pytest.fixture(scope="module")
def scene(browser):
    with Viewer(robojac.load("puma560"), port=0, q=Q1) as viewer:
        yield Scene(browser, viewer)


# --------------------------------------------------------------------------------------------
# the served page


def test_served_page_renders_the_robot_centred_and_filling_the_view(scene):
    robot = changed(scene.base, scene.empty)
    assert robot.mean() > 0.05, f"only {robot.mean():.2%} of the pixels show the robot"
    left, top, right, bottom = box(robot)
    centre = ((left + right) / 2, (top + bottom) / 2)
    assert abs(centre[0] - 0.5) < 0.08 and abs(centre[1] - 0.5) < 0.08, centre
    assert left > 0.005 and top > 0.005 and right < 0.995 and bottom < 0.995  # all in view
    assert max(right - left, bottom - top) > 0.5, (left, top, right, bottom)
    # the empty scene is not blank either: background gradient and floor grid
    assert scene.empty.std() > 5


def test_two_configurations_give_different_images(scene):
    scene.viewer.display(Q2)
    other = scene.shot()
    scene.viewer.display(Q1)
    again = scene.shot()
    assert changed(other, scene.base).mean() > 0.02
    assert changed(again, scene.base).mean() < 0.0001  # the difference is the configuration


@pytest.mark.parametrize("overlay", ["screws", "ellipsoid", "frames"])
def test_overlays_change_the_image(scene, overlay):
    scene.viewer.show([overlay])
    shown = scene.shot()
    scene.viewer.hide(overlay)
    hidden = scene.shot()
    assert changed(shown, scene.base).mean() > 0.0015
    assert changed(hidden, scene.base).mean() < 0.0001


def test_lost_directions_show_at_a_singular_configuration(scene):
    scene.viewer.display(Q_WRIST)
    singular = scene.shot()
    lost = scene.viewer.show_lost_directions()
    assert lost.singular
    shown = scene.shot()
    scene.viewer.hide("lost")
    scene.viewer.display(Q1)
    assert changed(shown, singular).mean() > 0.0015


def test_trace_path_is_drawn(scene):
    qs = [np.array(Q1) + t * (np.array(Q2) - np.array(Q1)) for t in np.linspace(0, 1, 5)]
    scene.viewer.animate(qs, fps=50, frame_camera=False)  # 0.1 s: over before the shots
    traced = scene.shot()
    scene.viewer.hide("trace")
    scene.viewer.display(Q2)
    at_end = scene.shot()
    scene.viewer.display(Q1)
    assert changed(traced, at_end).mean() > 0.0015  # the path, beyond the final pose


# --------------------------------------------------------------------------------------------
# the static export and the command


def test_static_export_renders_offline(browser, tmp_path):
    with Viewer(robojac.load("puma560"), port=0, q=Q1) as viewer:
        browser.get(scene_only(viewer.url))
        served = settled_screenshot(browser, viewer._visual_model.ngeoms)
        path = viewer.export(tmp_path / "scene.html")
        meshes = viewer._visual_model.ngeoms
    browser.get(path.as_uri())  # the server is closed now
    offline = settled_screenshot(browser, meshes)
    fetched = browser.execute_script(
        "return performance.getEntriesByType('resource').map(e => e.name)"
    )
    assert [u for u in fetched if u.startswith(("http:", "https:", "ws:"))] == []
    assert changed(offline, served).mean() < 0.01


def test_serve_command_serves_the_same_scene_until_sigterm(browser, scene):
    q = ",".join(str(x) for x in Q1)
    with serving("puma560", "--q", q, "--port", "0") as (proc, info):
        browser.get(scene_only(info["url"]))
        served = settled_screenshot(browser, scene.meshes)
        assert changed(served, scene.base).mean() < 0.01
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=15) == 0


def test_make_screenshots_writes_every_scene_quietly(browser, tmp_path):
    out = tmp_path / "shots"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "make_screenshots.py"), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=180,
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""  # no meshcat "opened:", no tornado 404 lines
    names = ["planar_3r_lost.png", "puma560_ellipsoid.png", "ur5_screws.png"]
    assert sorted(p.name for p in out.iterdir()) == names
    assert [line.split(":")[0] for line in proc.stdout.splitlines()] == [
        f"wrote {out / name}"
        for name in ["ur5_screws.png", "puma560_ellipsoid.png", "planar_3r_lost.png"]
    ]
    for name in names:
        image = np.asarray(Image.open(out / name).convert("RGB"))
        assert image.shape == (HEIGHT, WIDTH, 3) and image.std() > 5
