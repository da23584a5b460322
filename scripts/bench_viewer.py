#!/usr/bin/env python3
"""Measure the viewer's control panel live: update latency and behaviour under load (UR5).

In headless Chromium (the browser tests' set-up, 1280x720: the panel and a 4:3 scene):

1. latency, slider event to new pixels: a slider's ``input`` event is dispatched in the page
   and the time runs until the first frame rendered (``gl.finish()`` after meshcat's render)
   whose scene holds the moved link at the placement Pinocchio computes for the new pose;
   the path is page -> control channel -> worker (pose, overlays, readouts) -> scene channel
   -> page. Baseline, measured in the same run: ``viewer.display(q)`` from Python to the same
   new pixels (meshcat's own path, no control channel), on the same wall clock;
2. a storm: input events at 100/s for 10 s from the page, then the time from the last event
   to the frame that shows the last pose, and how many poses the server computed;
3. 20 pages (websocket clients on both channels) connected at once: the time until all 20
   have the state of a pose one of them set;
4. ``robojac serve ur5``: 20 clients that connect, start receiving the scene and leave
   abruptly while the robot moves, then SIGTERM: the lines on stderr and the time to stop.

The machine is shared: read the ratios against the baseline, not the absolute numbers.

Usage: .venv/bin/python scripts/bench_viewer.py [--trials 30] [--storm 10]
"""

from __future__ import annotations

import argparse
import json
import signal
import socket
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from test_browser import (  # noqa: E402
    CHROMEDRIVER,
    CHROMIUM,
    PANEL_VIEW,
    STORM_JS,
    open_panel,
    set_view,
    start_chromium,
)

import robojac  # noqa: E402
from robojac.viewer import Viewer  # noqa: E402

Q0 = [0.4, -1.2, 1.3, -0.6, 1.2, 0.0]

# In the page, once: after each frame meshcat renders (and gl.finish()), every watcher whose
# node holds its expected 4x4 placement (column-major) gets the epoch time [ms] of that frame.
_HOOK_JS = """
if (!window.__rjWatchers) {
  window.__rjWatchers = [];
  window.__rjSeen = {};
  const gl = viewer.renderer.getContext();
  const original = viewer.render.bind(viewer);
  viewer.render = () => {
    original();
    const hits = window.__rjWatchers.filter((w) => {
      const o = viewer.scene_tree.find(["meshcat", "robojac", ...w.path.split("/")]).object;
      return o.matrix.elements.every((v, i) => Math.abs(v - w.expected[i]) < 1e-6);
    });
    if (!hits.length) return;
    gl.finish(); // the frame's pixels are done
    const now = performance.timeOrigin + performance.now();
    for (const w of hits) window.__rjSeen[w.id] = now;
    window.__rjWatchers = window.__rjWatchers.filter((w) => !hits.includes(w));
  };
}
"""
_WATCH_JS = """
const [id, path, expected] = arguments;
window.__rjWatchers.push({id, path, expected});
"""
_DISPATCH_JS = """
const s = document.querySelector(`input[type=range][data-joint="${arguments[0]}"]`);
const t = performance.timeOrigin + performance.now();
s.value = arguments[1];
s.dispatchEvent(new Event('input', {bubbles: true}));
return t;
"""


def _expected(viewer: Viewer, q: np.ndarray, path: str) -> list[float]:
    T = viewer._visual_transforms(np.asarray(q, dtype=float))[path]
    return T.T.ravel().tolist()  # column-major, as three.js holds it


_ids = iter(range(1, 1 << 30))


def _watch(driver, viewer: Viewer, q: np.ndarray, path: str, timeout_ms: float = 10000):
    """Start watching in the page for the frame showing ``q``; returns a function that waits
    for it and returns its epoch time [ms], or None after ``timeout_ms``."""
    driver.execute_script(_HOOK_JS)
    watch = next(_ids)
    driver.execute_script(_WATCH_JS, watch, path, _expected(viewer, q, path))

    def seen() -> float | None:
        deadline = time.monotonic() + timeout_ms / 1000
        while time.monotonic() < deadline:
            value = driver.execute_script("return window.__rjSeen[arguments[0]];", watch)
            if value is not None:
                return value
            time.sleep(0.01)
        driver.execute_script(
            "window.__rjWatchers = window.__rjWatchers.filter((w) => w.id !== arguments[0]);",
            watch,
        )
        return None

    return seen


def _stats(values: list[float]) -> str:
    v = sorted(values)
    p95 = v[min(len(v) - 1, round(0.95 * (len(v) - 1)))]
    return f"median {statistics.median(v):7.1f} ms, p95 {p95:7.1f} ms (n={len(v)})"


def _missed(trials: int, got: list[float]) -> str:
    return f", {trials - len(got)} not shown within 10 s" if len(got) < trials else ""


def latency(driver, viewer: Viewer, trials: int) -> tuple[list[float], list[float]]:
    path = "robot/visuals/" + viewer._visual_model.geometryObjects[-1].name  # the last link
    rng = np.random.default_rng(0)
    panel, direct = [], []
    for k in range(trials):
        # the panel: a slider event in the page
        q = np.array(viewer.q)
        q[0] = rng.uniform(-1.5, 1.5)
        seen = _watch(driver, viewer, q, path)
        t0 = driver.execute_script(_DISPATCH_JS, "shoulder_pan_joint", repr(float(q[0])))
        t1 = seen()
        if t1 is not None:
            panel.append(t1 - t0)
        time.sleep(0.2)
        # the baseline: viewer.display from Python (scene channel only)
        q = np.array(viewer.q)
        q[1] = -1.2 + rng.uniform(-0.4, 0.4)
        seen = _watch(driver, viewer, q, path)
        t0 = time.time() * 1000
        viewer.display(q)
        t1 = seen()
        if t1 is not None:
            direct.append(t1 - t0)
        time.sleep(0.2)
        print(f"  trial {k + 1}/{trials}", end="\r", file=sys.stderr)
    print(file=sys.stderr)
    return panel, direct


def _server_clock(control) -> dict[str, float]:
    """Wrap the channel's filing and computing to note when [epoch ms] the last motion came
    in and when the last computation ended (the server's side of the storm)."""
    marks: dict[str, float] = {}
    file, compute = control._file, control._compute

    def filed(page, message):
        file(page, message)
        marks["received"] = time.time() * 1000

    def computed(pending):
        compute(pending)
        marks["computed"] = time.time() * 1000

    control._file, control._compute = filed, computed
    return marks


def storm(driver, viewer: Viewer, seconds: float) -> None:
    path = "robot/visuals/" + viewer._visual_model.geometryObjects[-1].name
    control = viewer._control
    before = control.computed, control.received_motions
    marks = _server_clock(control)
    n = round(100 * seconds)
    last_value = float(np.sin(n / 7) * 2)  # STORM_JS's last value
    q = np.array(viewer.q)
    q[0] = float(np.clip(last_value, viewer.robot.lower[0], viewer.robot.upper[0]))
    driver.set_script_timeout(seconds + 60)
    driver.execute_script("window.__rjLastEvent = null;")
    seen = _watch(driver, viewer, q, path, timeout_ms=(seconds + 20) * 1000)
    _, took = driver.execute_async_script(
        "const done = arguments[arguments.length - 1];"
        "const args = Array.from(arguments).slice(0, -1);"
        "const js = " + json.dumps(STORM_JS) + ";"
        "new Function(js)(...args, (r) => {"
        "  window.__rjLastEvent = performance.timeOrigin + performance.now(); done(r); });",
        "shoulder_pan_joint",
        100,
        seconds,
    )
    last_event = driver.execute_script("return window.__rjLastEvent;")
    shown = seen()
    computed = control.computed - before[0]
    received = control.received_motions - before[1]
    print(
        f"storm: {received} input events in {took:.2f} s from one page; the server computed "
        f"{computed} poses (the rest dropped as stale)"
    )
    print(
        f"storm: the server had the last event {marks['received'] - last_event:.0f} ms after "
        f"it was sent and its pose computed (scene and state sent) "
        f"{marks['computed'] - marks['received']:.0f} ms later"
    )
    if shown is None:
        print("storm: the last pose was NOT shown")
    else:
        print(f"storm: last pose shown (page's frame) {shown - last_event:.0f} ms after the event")


def twenty_pages(viewer: Viewer) -> None:
    import websocket

    base = viewer.url.replace("http:", "ws:").replace("/static/", "")
    pages = [websocket.create_connection(base + "/control", timeout=30) for _ in range(20)]
    scenes = [websocket.create_connection(base + "/", timeout=30) for _ in range(20)]
    for s in scenes:
        s.recv()
    for p in pages:
        while json.loads(p.recv())["type"] != "state":
            pass
    q = [0.2, -1.0, 1.1, -0.5, 1.0, 0.3]
    t0 = time.perf_counter()
    pages[0].send(json.dumps({"type": "pose", "q": q, "seq": 1}))
    for p in pages:
        while True:
            m = json.loads(p.recv())
            if m["type"] == "state" and m["q"] == q:
                break
    print(f"20 pages: all had the new pose {1e3 * (time.perf_counter() - t0):.0f} ms after it")
    for w in pages + scenes:
        w.close()


def leave_and_stop() -> None:
    import websocket

    proc = subprocess.Popen(
        [sys.executable, "-m", "robojac", "serve", "ur5", "--port", "0", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    try:
        url = json.loads(proc.stdout.readline())["url"]
        base = url.replace("http:", "ws:").replace("/static/", "")
        driver = websocket.create_connection(base + "/control", timeout=30)
        for k in range(20):
            scene = websocket.create_connection(base + "/", timeout=30)
            page = websocket.create_connection(base + "/control", timeout=30)
            scene.recv()
            driver.send(json.dumps({"type": "pose", "q": [0.05 * k] * 6, "seq": k + 1}))
            for w in (scene, page):
                w.sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
                w.sock.close()
        driver.close()
        time.sleep(0.5)
        t0 = time.perf_counter()
        proc.send_signal(signal.SIGTERM)
        code = proc.wait(timeout=30)
        stopped = time.perf_counter() - t0
        stderr = proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    lines = [line for line in stderr.splitlines() if line.strip()]
    print(
        f"serve ur5: 20 clients left abruptly; stderr {len(lines)} lines "
        f"({sum('Traceback' in line for line in lines)} tracebacks); SIGTERM -> exit {code} "
        f"in {1e3 * stopped:.0f} ms"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=30)
    parser.add_argument("--storm", type=float, default=10.0, help="storm length [s]")
    args = parser.parse_args(argv)
    if not CHROMIUM or not CHROMEDRIVER:
        print("bench_viewer: chromium and chromedriver are needed", file=sys.stderr)
        return 1
    with tempfile.TemporaryDirectory() as profile:
        driver = start_chromium(Path(profile))
        set_view(driver, *PANEL_VIEW)
        try:
            with Viewer(robojac.load("ur5"), port=0, q=Q0) as viewer:
                open_panel(driver, viewer)
                time.sleep(1)
                panel, direct = latency(driver, viewer, args.trials)
                print("UR5, slider event to new pixels (1280x720 page, software WebGL):")
                print(
                    f"  panel (control channel):          {_stats(panel)}"
                    + _missed(args.trials, panel)
                )
                print(
                    f"  baseline viewer.display (Python): {_stats(direct)}"
                    + _missed(args.trials, direct)
                )
                ratio = statistics.median(panel) / statistics.median(direct)
                print(f"  median ratio panel / baseline: {ratio:.2f}")
                storm(driver, viewer, args.storm)
                twenty_pages(viewer)
        finally:
            driver.quit()
    leave_and_stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
