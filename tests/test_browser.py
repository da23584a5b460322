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
* ``scripts/make_screenshots.py`` writes the README's four screenshots (to a temporary folder
  here) and prints nothing on stderr.

The control panel (the served page without ``?panel=0``, at 1280x720): a slider's input event
changes the scene's pixels and the readouts, which equal ``robojac.singularity`` at the sliders'
pose; the IK fields and solve put the tool on the target (forward kinematics of the sliders);
dragging the handle solves for the new target; a second page follows the first within a
second; a storm of 100 input events a second for 10 s ends at the last pose; a page without
its token is refused; an overlay toggle draws and removes its overlay; copy q gives text that
``--q`` reads back to the sliders' pose, reset goes back to the start; continuous joints'
sliders span -pi..pi and a mimic follower's slider moves with its leader.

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


def set_view(driver, width: int, height: int) -> None:
    driver.execute_cdp_cmd(
        "Emulation.setDeviceMetricsOverride",
        {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
    )


def start_chromium(profile: Path):
    """A headless Chromium with an 800x600 view, driven by selenium."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in (*CHROMIUM_FLAGS, f"--user-data-dir={profile}"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    set_view(driver, WIDTH, HEIGHT)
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
    names = ["planar_3r_lost.png", "puma560_ellipsoid.png", "ur5_panel.png", "ur5_screws.png"]
    assert sorted(p.name for p in out.iterdir()) == names
    order = ["ur5_screws.png", "puma560_ellipsoid.png", "planar_3r_lost.png", "ur5_panel.png"]
    assert [line.split(":")[0] for line in proc.stdout.splitlines()] == [
        f"wrote {out / name}" for name in order
    ]
    for name in names:
        image = np.asarray(Image.open(out / name).convert("RGB"))
        size = PANEL_VIEW[::-1] if name == "ur5_panel.png" else (HEIGHT, WIDTH)
        assert image.shape == (*size, 3) and image.std() > 5


# --------------------------------------------------------------------------------------------
# the control panel (robojac/viewer/control.py, static/control.js)

UR5_Q = [0.4, -1.2, 1.3, -0.6, 1.2, 0.0]
PANEL_WIDTH = 320  # control.css: the scene pane starts here
PANEL_VIEW = (1280, 720)  # the panel and a 960x720 (4:3, as the camera framing assumes) scene

_PANEL_READY_JS = """
const rj = window.robojac;
return !!(rj && rj.init && rj.state && rj.seq <= rj.acked
          && document.querySelectorAll('[data-joint]').length === arguments[0]);
"""
_SLIDERS_JS = """
return Array.from(document.querySelectorAll('input[type=range][data-joint]'))
    .map(e => [e.dataset.joint, Number(e.value)]);
"""
_READOUTS_JS = """
const out = {};
document.querySelectorAll('[data-readout]').forEach(
    e => { out[e.dataset.readout] = e.textContent; });
return out;
"""
_MOVE_SLIDER_JS = """
const s = document.querySelector(`input[type=range][data-joint="${arguments[0]}"]`);
s.value = arguments[1];
s.dispatchEvent(new Event('input', {bubbles: true}));
"""
_NODE_MATRIX_JS = """
const o = viewer.scene_tree.find(["meshcat", "robojac", ...arguments[0].split("/")]).object;
o.updateMatrix();
return Array.from(o.matrix.elements);
"""


def wait_until(driver, script: str, *args, timeout: float = 20.0):
    """The first truthy value of ``script`` (polled every 20 ms)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = driver.execute_script(script, *args)
        if value:
            return value
        time.sleep(0.02)
    raise AssertionError(f"timed out waiting for: {script.strip()[:120]}")


def open_panel(driver, viewer: Viewer) -> None:
    driver.get(viewer.url)
    wait_until(driver, _PANEL_READY_JS, len(viewer.robot.dof_names) + _followers(viewer.robot))


def slider_q(driver, robot) -> np.ndarray:
    """(dof,) the pose the page's sliders show, in the robot's order."""
    values = dict(driver.execute_script(_SLIDERS_JS))
    return np.array([values[name] for name in robot.dof_names])


def _followers(robot) -> int:
    return sum(1 for j in robot.joints if j.mimic is not None)


def scene_pixels(driver, viewer: Viewer) -> np.ndarray:
    """The settled screenshot's scene pane (right of the panel)."""
    return settled_screenshot(driver, viewer._visual_model.ngeoms)[:, PANEL_WIDTH:]


def shown_pose(driver, viewer: Viewer, q) -> bool:
    """Whether the page's scene holds every visual at its placement for ``q``."""
    for path, T in viewer._visual_transforms(np.asarray(q, dtype=float)).items():
        M = np.array(driver.execute_script(_NODE_MATRIX_JS, path)).reshape(4, 4).T
        if not np.allclose(M, T, atol=1e-6):
            return False
    return True


@pytest.fixture(scope="module")
def ur5_panel(browser):
    set_view(browser, *PANEL_VIEW)
    try:
        with Viewer(robojac.load("ur5"), port=0, q=UR5_Q) as viewer:
            yield viewer
    finally:
        set_view(browser, WIDTH, HEIGHT)


@pytest.fixture
def panel(browser, ur5_panel):
    ur5_panel.display(UR5_Q)
    open_panel(browser, ur5_panel)
    return ur5_panel


def test_panel_has_a_slider_per_joint_with_its_limits_and_the_readouts(browser, panel):
    robot = panel.robot
    ranges = browser.execute_script(
        "return Array.from(document.querySelectorAll('input[type=range][data-joint]'))"
        ".map(e => [e.dataset.joint, Number(e.min), Number(e.max)])"
    )
    assert [r[0] for r in ranges] == robot.dof_names
    np.testing.assert_allclose([r[1] for r in ranges], robot.lower)
    np.testing.assert_allclose([r[2] for r in ranges], robot.upper)
    names = ["rank", "singular", "manipulability", "sigma_min", "condition_number", "lost"]
    assert sorted(wait_until(browser, _READOUTS_JS)) == sorted([*names, "position", "rpy"])
    np.testing.assert_allclose(slider_q(browser, robot), UR5_Q)


def test_moving_a_slider_changes_the_pixels_and_the_readouts(browser, panel):
    before = scene_pixels(browser, panel)
    browser.execute_script(_MOVE_SLIDER_JS, "elbow_joint", 0.45)
    wait_until(browser, _PANEL_READY_JS, 6)
    q = slider_q(browser, panel.robot)
    deadline = time.monotonic() + 20
    while not shown_pose(browser, panel, q):
        assert time.monotonic() < deadline, "the scene did not follow the slider"
        time.sleep(0.05)
    after = scene_pixels(browser, panel)
    assert changed(after, before).mean() > 0.02
    np.testing.assert_array_equal(q, [0.4, -1.2, 0.45, -0.6, 1.2, 0.0])
    np.testing.assert_array_equal(panel.q, q)  # Python sees the browser's pose
    report = robojac.singularity(panel.robot, q)
    text = browser.execute_script(_READOUTS_JS)
    assert text["rank"].startswith(f"{report.rank} of 6")
    assert text["singular"] == ("yes" if report.singular else "no")
    for name, value in [
        ("manipulability", report.manipulability),
        ("sigma_min", report.distance_to_singularity),
        ("condition_number", report.condition_number),
    ]:
        assert float(text[name].split()[0]) == pytest.approx(value, rel=1e-5), name
    M = panel.robot.transform_frame_to_world(q)
    position = [float(v) for v in text["position"].removesuffix(" m").split(",")]
    np.testing.assert_allclose(position, M.translation, rtol=1e-5, atol=1e-6)
    rpy = [float(v) for v in text["rpy"].removesuffix(" rad").split(",")]
    import pinocchio as pin

    np.testing.assert_allclose(pin.rpy.rpyToMatrix(*rpy), M.rotation, atol=1e-5)


def test_the_ik_fields_and_solve_move_the_robot_to_the_target(browser, panel):
    import pinocchio as pin

    goal = [0.1, -1.0, 1.0, -0.3, 1.5, 0.4]
    M = panel.robot.transform_frame_to_world(goal)
    target = [*M.translation, *np.asarray(pin.rpy.matrixToRpy(M.rotation)).ravel()]
    browser.execute_script(
        "const v = arguments[0];"
        "['x', 'y', 'z', 'roll', 'pitch', 'yaw'].forEach((n, i) => {"
        "  document.querySelector(`[data-ik=${n}]`).value = v[i]; });",
        [repr(float(v)) for v in target],
    )
    browser.find_element("css selector", '[data-ik="solve"]').click()
    status = wait_until(
        browser,
        "const t = document.querySelector('[data-ik=status]').textContent;"
        "return (t === 'solved' || t.startsWith('not solved')) ? t : null;",
    )
    assert status == "solved"
    wait_until(browser, "return window.robojac.seq <= window.robojac.acked")
    q = slider_q(browser, panel.robot)
    reached = panel.robot.transform_frame_to_world(q)  # forward kinematics of the sliders
    np.testing.assert_allclose(reached.translation, M.translation, atol=1e-6)
    np.testing.assert_allclose(reached.rotation, M.rotation, atol=1e-6)


def test_an_unreachable_target_says_so(browser, panel):
    browser.execute_script(
        "['x', 'y', 'z', 'roll', 'pitch', 'yaw'].forEach((n, i) => {"
        "  document.querySelector(`[data-ik=${n}]`).value = [2.5, 0, 0.3, 0, 0, 0][i]; });"
    )
    browser.find_element("css selector", '[data-ik="solve"]').click()
    status = wait_until(
        browser,
        "const t = document.querySelector('[data-ik=status]').textContent;"
        "return t.startsWith('not solved') ? t : null;",
    )
    assert "out of reach" in status and "best effort" in status


def test_dragging_the_handle_solves_ik_for_the_new_target(browser, panel):
    from selenium.webdriver.common.action_chains import ActionChains

    canvas = browser.find_element("css selector", "#meshcat-pane canvas")
    scene_pixels(browser, panel)  # rendered
    x, y = browser.execute_script(
        "const h = window.robojac.handle; const p = new MeshCat.THREE.Vector3();"
        "h.getWorldPosition(p); p.project(viewer.camera);"
        "const r = viewer.renderer.domElement.getBoundingClientRect();"
        "return [(p.x + 1) / 2 * r.width, (1 - p.y) / 2 * r.height];"
    )
    start = panel.robot.frame_position(panel.q)
    size = canvas.size
    chain = ActionChains(browser)
    chain.move_to_element_with_offset(canvas, x - size["width"] / 2, y - size["height"] / 2)
    chain.click_and_hold()
    for _ in range(5):
        chain.move_by_offset(-6, -4)
    chain.release().perform()
    wait_until(
        browser,
        "const t = document.querySelector('[data-ik=status]').textContent;"
        "return window.robojac.seq <= window.robojac.acked && t === 'solved';",
    )
    state = browser.execute_script("return window.robojac.state")
    reached = panel.robot.frame_position(state["q"])
    np.testing.assert_allclose(reached, state["target"][:3], atol=1e-6)
    assert np.linalg.norm(reached - start) > 0.01  # the handle moved the tool


def test_a_second_page_follows_the_first(browser, panel):
    first = browser.current_window_handle
    browser.switch_to.new_window("tab")
    try:
        open_panel(browser, panel)
        second = browser.current_window_handle
        browser.switch_to.window(first)
        moved = browser.execute_script(
            _MOVE_SLIDER_JS + "return performance.timeOrigin + performance.now();",
            "wrist_1_joint",
            -1.1,
        )
        browser.switch_to.window(second)
        wait_until(
            browser,
            "return Math.abs(Number(document.querySelector("
            "'input[data-joint=wrist_1_joint]').value) + 1.1) < 1e-12",
            timeout=5,
        )
        # the epoch times of the two pages' clocks: the input event, the state shown
        followed = (browser.execute_script("return window.robojac.appliedAt") - moved) / 1000
        # a bound with margin, not the speed figure (under a second, measured by
        # scripts/bench_viewer.py): a full-suite run on a loaded 2-core machine took 1.02 s
        assert followed < 5.0, f"the second page followed after {followed:.2f} s"
        assert browser.execute_script(_READOUTS_JS)["position"] == (
            f"{', '.join(f'{v:.6g}' for v in panel.robot.frame_position(panel.q))} m"
        )
    finally:
        browser.close()
        browser.switch_to.window(first)


STORM_JS = """
// arguments: joint, rate [1/s], duration [s]. Input events on the joint's slider at the rate,
// on schedule: a tick that comes late (a busy page) sends the events that were due.
const [joint, rate, duration, done] = arguments;
const s = document.querySelector(`input[type=range][data-joint="${joint}"]`);
const total = Math.round(rate * duration);
const t0 = performance.now();
let n = 0;
const timer = setInterval(() => {
  const due = Math.min(total, Math.floor((performance.now() - t0) * rate / 1000) + 1);
  while (n < due) {
    n += 1;
    s.value = Math.sin(n / 7) * 2;
    s.dispatchEvent(new Event('input', {bubbles: true}));
  }
  if (n >= total) {
    clearInterval(timer);
    done([Number(s.value), (performance.now() - t0) / 1000]);
  }
}, 1000 / rate);
"""


def test_a_slider_storm_ends_at_the_last_pose(browser, panel):
    # 100 input events a second for 10 s from one page: the server drops stale poses
    before = panel._control.computed, panel._control.received_motions
    browser.set_script_timeout(30)
    last, took = browser.execute_async_script(STORM_JS, "shoulder_pan_joint", 100, 10.0)
    ended = time.monotonic()
    q = np.array(UR5_Q)
    q[0] = last
    while not shown_pose(browser, panel, q):
        assert time.monotonic() - ended < 10, "the last pose never showed"
        time.sleep(0.02)
    delay = time.monotonic() - ended
    computed = panel._control.computed - before[0]
    received = panel._control.received_motions - before[1]
    print(f"storm: {received} poses in {took:.2f} s, {computed} computed, last shown {delay:.3f} s")
    assert received == 1000
    np.testing.assert_array_equal(panel.q, q)


def test_the_page_is_refused_without_its_token(browser):
    with Viewer(robojac.load("planar_3r"), port=0, token="tok-123") as viewer:
        browser.get(viewer.url.split("?")[0])
        assert "403" in browser.page_source
        assert browser.execute_script("return typeof window.robojac") == "undefined"
        browser.delete_all_cookies()
        open_panel(browser, viewer)  # with the token the panel comes up
        browser.get(viewer.url.split("?")[0] + "?token=wrong")
        # the cookie the good visit left does not help a wrong token in the URL
        assert "403" in browser.page_source


def test_overlay_toggles_redraw_the_scene(browser, panel):
    base = scene_pixels(browser, panel)
    browser.find_element("css selector", '[data-overlay="ellipsoid"]').click()
    wait_until(browser, "return window.robojac.state.overlays.ellipsoid")
    shown = scene_pixels(browser, panel)
    assert "ellipsoid" in panel._overlays
    browser.find_element("css selector", '[data-overlay="ellipsoid"]').click()
    wait_until(browser, "return !window.robojac.state.overlays.ellipsoid")
    hidden = scene_pixels(browser, panel)
    assert changed(shown, base).mean() > 0.0015
    assert changed(hidden, base).mean() < 0.0001


def test_copy_q_gives_robojac_q_text_and_reset_goes_back(browser, panel):
    from robojac.cli._common import joint_positions

    browser.execute_script(_MOVE_SLIDER_JS, "wrist_2_joint", 0.7)
    wait_until(browser, _PANEL_READY_JS, 6)
    browser.find_element("css selector", '[data-action="copy"]').click()
    text = browser.find_element("css selector", "[data-q-text]").get_attribute("value")
    np.testing.assert_array_equal(
        joint_positions(panel.robot, text), slider_q(browser, panel.robot)
    )
    assert joint_positions(panel.robot, text)[4] == 0.7
    browser.find_element("css selector", '[data-action="reset"]').click()
    wait_until(
        browser, "return window.robojac.state.q.every((v, i) => v === arguments[0][i])", UR5_Q
    )
    np.testing.assert_array_equal(slider_q(browser, panel.robot), UR5_Q)


def test_continuous_and_mimic_joints_in_the_panel(browser):
    from conftest import CONTINUOUS, MIMIC

    robot = robojac.load(CONTINUOUS)
    with Viewer(robot, port=0) as viewer:
        open_panel(browser, viewer)
        ranges = dict(
            browser.execute_script(
                "return Array.from(document.querySelectorAll('input[type=range][data-joint]'))"
                ".map(e => [e.dataset.joint, [Number(e.min), Number(e.max)]])"
            )
        )
        for joint in robot.joints:
            if joint.type == "continuous":
                assert ranges[joint.name] == pytest.approx([-np.pi, np.pi])
    robot = robojac.load(MIMIC)
    follower = next(j for j in robot.joints if j.mimic is not None)
    with Viewer(robot, port=0) as viewer:
        open_panel(browser, viewer)
        leader = follower.mimic.leader
        lo, hi = (
            robot.lower[robot.dof_names.index(leader)],
            robot.upper[robot.dof_names.index(leader)],
        )
        value = lo + 0.3 * (hi - lo)
        browser.execute_script(_MOVE_SLIDER_JS, leader, value)
        shown = browser.execute_script(
            "const e = document.querySelector(`input[data-joint='${arguments[0]}']`);"
            "return [e.disabled, Number(e.value)];",
            follower.name,
        )
        assert shown[0] is True
        assert shown[1] == pytest.approx(follower.mimic.multiplier * value + follower.mimic.offset)


def test_a_reachability_map_has_a_toggle_legend_and_its_points_in_the_scene(browser, tmp_path):
    from robojac.reach import reachability_map

    robot = robojac.load("planar_3r")
    m = reachability_map(robot, resolution=0.5, orientations=8, progress=False)
    with Viewer(robot, port=0) as viewer:
        viewer.show_reach(m)
        open_panel(browser, viewer)
        box = wait_until(browser, "return document.querySelector('[data-overlay=\"reach\"]')")
        assert box.is_selected()
        legend = browser.find_element("css selector", "[data-reach-legend]").text
        assert "reachability index D" in legend and f"{m.voxels} voxels" in legend
        read_cloud = (
            "const n = window.viewer.scene_tree.find(['meshcat', 'robojac', 'reach']);"
            "const o = n.object && n.object.children.length ? n.object.children[0] : n.object;"
            "if (!o || !o.geometry) return null;"
            "return [Array.from(o.geometry.attributes.position.array), n.object.visible];"
        )
        positions, visible = wait_until(browser, read_cloud)
        keep = m.index > 0
        np.testing.assert_allclose(np.array(positions).reshape(-1, 3), m.centers[keep], atol=1e-6)
        assert visible is True
        box.click()
        wait_until(browser, "return window.robojac.state.reach.visible === false")
        hidden = (
            "const n = window.viewer.scene_tree.find(['meshcat', 'robojac', 'reach']);"
            "return n.object.visible === false;"
        )
        wait_until(browser, hidden)


def test_a_closed_chain_has_a_slider_per_actuator_and_the_passive_joints_follow(browser):
    robot = robojac.load("planar_3rpr")
    loops = robot.loops
    with Viewer(robot, port=0, q=[0.95, 0.9, 0.7]) as viewer:
        open_panel(browser, viewer)
        enabled = browser.execute_script(
            "return Array.from(document.querySelectorAll('input[type=range][data-joint]'))"
            ".filter(e => !e.disabled).map(e => e.dataset.joint)"
        )
        assert enabled == list(loops.actuated)
        before = slider_q(browser, robot)
        browser.execute_script(_MOVE_SLIDER_JS, "rho2", 0.8)
        wait_until(browser, _PANEL_READY_JS, robot.dof)
        wait_until(browser, "return Math.abs(window.robojac.state.q[4] - 0.8) < 1e-12")
        after = slider_q(browser, robot)
        np.testing.assert_allclose(after, viewer.q, atol=1e-5)  # the sliders show the pose
        assert np.max(np.abs(after - before)[loops.passive_index]) > 1e-3
        deadline = time.monotonic() + 20
        while not shown_pose(browser, viewer, viewer.q):  # the scene's commands arrive
            assert time.monotonic() < deadline, "the page's scene never showed the pose"
            time.sleep(0.05)
        # a value that cannot be assembled: the sliders go back, the panel says why
        browser.execute_script(_MOVE_SLIDER_JS, "rho1", 0.2)
        message = wait_until(browser, "return document.querySelector('[data-error]').textContent")
        assert "cannot be assembled" in message
        wait_until(browser, _PANEL_READY_JS, robot.dof)
        np.testing.assert_allclose(slider_q(browser, robot), viewer.q, atol=1e-5)
