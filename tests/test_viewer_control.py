"""The viewer's control channel (robojac/viewer/control.py) and the server's guards, without a
browser: websocket clients that talk to ``/control`` and ``/`` as a page does.

What is checked against something independent:

* readouts against :func:`robojac.singularity` and the frame's pose from
  :meth:`robojac.Robot.transform_frame_to_world` at the pose shown;
* the scene's transforms (what the server forwards to browsers) against the visual placements
  Pinocchio computes at the pose a client asked for;
* IK from the channel against forward kinematics of the pose it shows;
* validation: unknown joints, followers, non-finite numbers and junk are refused with an error
  reply, out-of-limit positions clipped to the robot's limits, and the server keeps serving;
* newest wins: a storm of poses ends at the last one, with fewer computed than received;
* the token, Host (DNS rebinding) and Origin guards answer 403 with a line naming the refused
  header, to raw clients that set the headers themselves; 20 pages are served at once; pages
  that leave are dropped without a line on stderr, and ``serve`` still stops within a second
  of SIGTERM.
"""

from __future__ import annotations

import http.client
import json
import math
import signal
import socket
import struct
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import umsgpack
import websocket
from conftest import CONTINUOUS, MIMIC, serving

import robojac
from robojac.viewer import Viewer
from robojac.viewer.control import (
    InvalidMessage,
    joint_table,
    parse_pose,
    parse_target,
    q_text,
    slider_ranges,
)
from robojac.viewer.server import allowed_host, allowed_origin, needs_token

ROOT = Path(__file__).resolve().parent.parent
UR5_Q = [0.4, -1.2, 1.3, -0.6, 1.2, 0.0]


# --------------------------------------------------------------------------------------------
# helpers


def ws_url(viewer_url: str, path: str) -> str:
    """The websocket URL ``path`` of a served page URL (its query, the token, kept)."""
    base, _, query = viewer_url.partition("?")
    url = base.replace("http:", "ws:").replace("/static/", path)
    return url + (f"?{query}" if query else "")


class Page:
    """What a page's script does on the control channel (a websocket client)."""

    def __init__(self, url: str, **options) -> None:
        self.ws = websocket.create_connection(ws_url(url, "/control"), timeout=20, **options)
        self.init = self.next("init")
        self.seq = 0
        self.state = self.next("state")

    def send(self, **message) -> None:
        self.seq += 1
        self.ws.send(json.dumps({**message, "seq": self.seq}))

    def next(self, kind: str) -> dict:
        while True:
            message = json.loads(self.ws.recv())
            if message["type"] == kind:
                return message
            if message["type"] == "error" and kind != "error":
                raise AssertionError(f"error from the server: {message['message']}")

    def state_for(self, seq: int | None = None) -> dict:
        """The state answering this page's request ``seq`` (default: the last sent)."""
        seq = self.seq if seq is None else seq
        while True:
            state = self.next("state")
            if state["page"] == self.init["page"] and state["seq"] >= seq:
                self.state = state
                return state

    def until(self, predicate) -> dict:
        """The first state (from now on) for which ``predicate(state)`` holds."""
        while True:
            state = self.next("state")
            if predicate(state):
                return state

    def close(self) -> None:
        self.ws.close()


def http_status(url: str) -> int:
    try:
        with urllib.request.urlopen(url, timeout=10) as response:
            return response.status
    except urllib.error.HTTPError as exc:
        return exc.code


def scene_matrix(viewer: Viewer, path: str) -> np.ndarray:
    """The 4x4 transform the server last forwarded for a node under the viewer's root."""
    node = viewer.server._bridge.tree["meshcat"]["robojac"]
    for part in path.split("/"):
        node = node[part]
    return np.array(umsgpack.unpackb(node.transform)["matrix"]).reshape(4, 4).T


def wait_for(predicate, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError("timed out")
        time.sleep(0.01)


@pytest.fixture(scope="module")
def ur5():
    return robojac.load("ur5")


@pytest.fixture(scope="module")
def served(ur5):
    with Viewer(ur5, port=0, q=UR5_Q) as viewer:
        yield viewer


@pytest.fixture
def page(served):
    p = Page(served.url)
    p.send(type="reset")
    p.state_for()
    yield p
    p.close()


# --------------------------------------------------------------------------------------------
# validation, without a server


def test_parse_pose_refuses_unknown_followers_and_non_finite(ur5):
    current = np.array(UR5_Q)
    with pytest.raises(InvalidMessage, match="no joint 'elbow'"):
        parse_pose(ur5, {"elbow": 0.1}, current)
    for bad in (float("nan"), float("inf"), "0.3", True, None, [0.1]):
        with pytest.raises(InvalidMessage, match="elbow_joint"):
            parse_pose(ur5, {"elbow_joint": bad}, current)
    with pytest.raises(InvalidMessage, match="expected 6"):
        parse_pose(ur5, [0.0] * 5, current)
    with pytest.raises(InvalidMessage, match="object"):
        parse_pose(ur5, "0,0,0,0,0,0", current)
    mimic = robojac.load(MIMIC)
    follower = next(j for j in mimic.joints if j.mimic is not None)
    with pytest.raises(InvalidMessage, match=f"mimic joint following '{follower.mimic.leader}'"):
        parse_pose(mimic, {follower.name: 0.1}, mimic.neutral())


def test_parse_pose_clips_into_the_limits_and_keeps_missing_joints(ur5):
    current = np.array(UR5_Q)
    q, clipped = parse_pose(ur5, {"elbow_joint": 100.0, "wrist_1_joint": -0.25}, current)
    i = ur5.dof_names.index("elbow_joint")
    assert q[i] == ur5.upper[i] and clipped == ["elbow_joint"]
    expected = current.copy()
    expected[i] = ur5.upper[i]
    expected[ur5.dof_names.index("wrist_1_joint")] = -0.25
    np.testing.assert_array_equal(q, expected)


def test_parse_target_needs_six_finite_fields():
    good = {"x": 0.1, "y": 0.2, "z": 0.3, "roll": 0.0, "pitch": 0.5, "yaw": -1}
    np.testing.assert_array_equal(parse_target(good), [0.1, 0.2, 0.3, 0.0, 0.5, -1.0])
    with pytest.raises(InvalidMessage, match="'yaw' missing"):
        parse_target({k: v for k, v in good.items() if k != "yaw"})
    with pytest.raises(InvalidMessage, match="unknown target field 'w'"):
        parse_target({**good, "w": 1})
    with pytest.raises(InvalidMessage, match="finite"):
        parse_target({**good, "z": float("inf")})


def test_slider_ranges_limits_and_continuous_joints():
    robot = robojac.load("puma560")
    lo, hi = slider_ranges(robot)
    np.testing.assert_array_equal(lo, np.where(np.isfinite(robot.lower), robot.lower, -math.pi))
    np.testing.assert_array_equal(hi, np.where(np.isfinite(robot.upper), robot.upper, math.pi))
    continuous = robojac.load(CONTINUOUS)
    kinds = {j.name: j.type for j in continuous.joints}
    lo, hi = slider_ranges(continuous)
    for i, name in enumerate(continuous.dof_names):
        if kinds[name] == "continuous":
            assert (lo[i], hi[i]) == (-math.pi, math.pi)


def test_mimic_followers_get_sliders_that_follow_their_leader():
    robot = robojac.load(MIMIC)
    rows = joint_table(robot)
    followers = [r for r in rows if "leader" in r]
    assert {r["name"] for r in followers} == {j.name for j in robot.joints if j.mimic}
    assert [r["name"] for r in rows if "leader" not in r] == robot.dof_names
    for row in followers:
        joint = robot.joint(row["name"])
        i = robot.dof_names.index(row["leader"])
        ends = sorted(
            joint.mimic.multiplier * np.array([robot.lower[i], robot.upper[i]]) + joint.mimic.offset
        )
        assert (row["min"], row["max"]) == pytest.approx(tuple(ends))


def test_q_text_reads_back_as_the_same_floats(ur5):
    from robojac.cli._common import joint_positions

    q = np.array([0.1, -1 / 3, math.pi, 1e-17, -2.5e5, 0.0])
    np.testing.assert_array_equal(joint_positions(ur5, q_text(q)), q)


def test_needs_token_everywhere_but_the_loopback():
    for host in ("127.0.0.1", "127.0.0.2", "::1", "localhost"):
        assert not needs_token(host), host
    for host in ("0.0.0.0", "::", "", "192.168.1.20", "10.0.0.1", "myhost.example.org"):
        assert needs_token(host), host


# --------------------------------------------------------------------------------------------
# the channel


def test_readouts_are_the_singularity_report_at_the_pose(served, page, ur5):
    page.send(type="pose", q=dict(zip(ur5.dof_names, [0.3, -1.0, 1.1, -0.4, 0.9, 0.2])))
    state = page.state_for()
    q = np.array(state["q"])
    np.testing.assert_array_equal(q, [0.3, -1.0, 1.1, -0.4, 0.9, 0.2])
    report = robojac.singularity(ur5, q)
    values, text = state["values"], state["readouts"]
    assert values["rank"] == report.rank and text["rank"].startswith(f"{report.rank} ")
    assert values["singular"] == report.singular and text["singular"] == "no"
    for name, expected in [
        ("manipulability", report.manipulability),
        ("sigma_min", report.distance_to_singularity),
        ("condition_number", report.condition_number),
    ]:
        assert values[name] == pytest.approx(expected, rel=1e-12)
        assert float(text[name].split()[0]) == pytest.approx(expected, rel=1e-5)
    M = ur5.transform_frame_to_world(q)
    np.testing.assert_allclose(values["position"], M.translation, atol=1e-12)
    np.testing.assert_allclose(pin.rpy.rpyToMatrix(*values["rpy"]), M.rotation, atol=1e-12)
    shown = [float(x) for x in text["position"].removesuffix(" m").split(",")]
    np.testing.assert_allclose(shown, M.translation, rtol=1e-5, atol=1e-6)
    assert text["lost"].startswith("0 ")
    np.testing.assert_array_equal(served.q, q)  # Python sees the pose the page set


def test_lost_directions_at_a_singular_pose_are_the_reports(served, page, ur5):
    q = [0.4, -1.0, 1.1, -0.4, 0.0, 0.2]  # wrist_2 = 0: axes 4 and 6 align
    page.send(type="pose", q=q)
    state = page.state_for()
    report = robojac.singularity(ur5, q)
    assert report.singular and state["values"]["singular"]
    assert state["readouts"]["rank"].startswith(f"{report.rank} of 6")
    assert state["values"]["lost"] == [d.text for d in report.lost_directions]
    assert state["readouts"]["lost"].startswith(f"{len(report.lost_directions)}: ")


def test_the_scene_follows_a_page_and_every_page_follows(served, page, ur5):
    other = Page(served.url)
    try:
        q = [-0.2, -0.8, 0.7, 0.3, 1.4, -0.6]
        page.send(type="pose", q=q)
        state = page.state_for()
        seen = other.until(lambda state: state["q"] == q)
        assert seen["readouts"] == state["readouts"]
        expected = served._visual_transforms(np.array(q))  # Pinocchio's placements at q
        for path, T in expected.items():
            np.testing.assert_allclose(scene_matrix(served, path), T, atol=1e-9)
    finally:
        other.close()


def test_python_display_and_overlays_reach_the_pages(served, page):
    served.display([0.1, -0.5, 0.5, 0.0, 0.5, 0.0])
    page.until(lambda state: state["q"] == [0.1, -0.5, 0.5, 0.0, 0.5, 0.0])
    served.show("screws")
    page.until(lambda state: state["overlays"]["screws"])
    served.hide("screws")
    page.until(lambda state: not state["overlays"]["screws"])


def test_overlay_toggles_draw_and_remove_the_overlay(served, page):
    for name in ("screws", "frames", "ellipsoid"):
        page.send(type="overlay", name=name, visible=True)
        page.until(lambda state, n=name: state["overlays"][n])
        assert name in served._overlays
        page.send(type="overlay", name=name, visible=False)
        page.until(lambda state, n=name: not state["overlays"][n])
        assert name not in served._overlays


def test_callbacks_see_each_pose_a_page_sets(served, page):
    seen = []
    callback = served.on_change(lambda q: seen.append(q.copy()))
    try:
        page.send(type="pose", q=[0.2, -1.0, 1.0, 0.0, 1.0, 0.0])
        page.state_for()
        # (the fixture's reset may still be reported first)
        wait_for(lambda: any(list(q) == [0.2, -1.0, 1.0, 0.0, 1.0, 0.0] for q in seen))
    finally:
        served.remove_callback(callback)


def test_reset_goes_back_to_the_start_pose(served, page):
    page.send(type="pose", q=[0.0] * 6)
    page.state_for()
    page.send(type="reset")
    assert page.state_for()["q"] == UR5_Q


def test_ik_from_the_page_solves_a_reachable_target(served, page, ur5):
    goal = [0.5, -1.1, 1.2, -0.7, 1.0, 0.3]
    M = ur5.transform_frame_to_world(goal)
    rpy = pin.rpy.matrixToRpy(M.rotation)
    target = dict(zip(("x", "y", "z"), M.translation.tolist()))
    target |= dict(zip(("roll", "pitch", "yaw"), np.asarray(rpy).tolist()))
    page.send(type="ik", target=target, mode="solve")
    state = page.state_for()
    assert state["ik_status"] == "solved"
    reached = ur5.transform_frame_to_world(state["q"])  # forward kinematics of the pose shown
    np.testing.assert_allclose(reached.translation, M.translation, atol=1e-6)
    np.testing.assert_allclose(reached.rotation, M.rotation, atol=1e-6)
    np.testing.assert_allclose(state["target"], list(target.values()))


def test_ik_out_of_reach_shows_the_best_effort_and_says_so(served, page, ur5):
    page.send(type="ik", target={"x": 3, "y": 0, "z": 0.5, "roll": 0, "pitch": 0, "yaw": 0})
    state = page.state_for()
    assert state["ik_status"].startswith("not solved (out of reach): best effort shown")
    assert "position error" in state["ik_status"]
    reached = ur5.transform_frame_to_world(state["q"]).translation
    # the best effort stretches towards the target: farther out than the start pose
    start = ur5.transform_frame_to_world(UR5_Q).translation
    assert np.linalg.norm(reached - [3, 0, 0.5]) < np.linalg.norm(start - [3, 0, 0.5])


@pytest.mark.parametrize(
    ("message", "reply"),
    [
        ('{"type": "pose", "q": {"nope": 1}}', "no joint 'nope'"),
        ('{"type": "pose", "q": {"elbow_joint": NaN}}', "NaN is not a number"),
        ('{"type": "pose", "q": {"elbow_joint": Infinity}}', "Infinity is not a number"),
        ('{"type": "pose", "q": {"elbow_joint": 1e999}}', "must be finite"),
        ('{"type": "pose", "q": {"elbow_joint": "1"}}', "must be a number"),
        ('{"type": "ik", "target": {"x": 1}}', "missing"),
        ('{"type": "ik", "mode": "jump", "target": {}}', "'mode'"),
        ('{"type": "overlay", "name": "trace", "visible": true}', "unknown overlay"),
        ('{"type": "overlay", "name": "screws", "visible": 1}', "true or false"),
        ('{"type": "teleport"}', "unknown message type"),
        ('{"type": "pose", "q": [1], "seq": "x"}', "'seq'"),
        ("[1, 2]", "JSON object"),
        ("not json", "not JSON"),
    ],
)
def test_bad_messages_are_refused_and_the_pose_stays(served, page, message, reply):
    page.ws.send(message)
    error = page.next("error")
    assert reply in error["message"]
    page.send(type="pose", q=[0.1] * 6)  # still serving this page
    assert page.state_for()["q"] == [0.1] * 6


def test_out_of_limit_positions_are_clipped(served, page, ur5):
    page.send(type="pose", q={"shoulder_pan_joint": 1e6})
    state = page.state_for()
    i = ur5.dof_names.index("shoulder_pan_joint")
    assert state["q"][i] == ur5.upper[i] and state["clipped"] == ["shoulder_pan_joint"]


def test_binary_and_oversized_messages_do_not_stop_the_server(served, page):
    page.ws.send_binary(b"\x00\x01")
    assert "JSON text" in page.next("error")["message"]
    big = Page(served.url)
    big.ws.send(json.dumps({"type": "pose", "q": {"x" * 100_000: 1}}))
    with pytest.raises((websocket.WebSocketConnectionClosedException, ConnectionError)):
        for _ in range(5):  # the server closes a connection that sends > 64 kB
            big.ws.recv()
    big.close()
    page.send(type="pose", q=[0.2] * 6)
    assert page.state_for()["q"] == [0.2] * 6


def test_newest_pose_wins_a_storm(served, page):
    before = served._control.computed, served._control.received_motions
    rng = np.random.default_rng(1)
    poses = rng.uniform(-1, 1, size=(300, 6))
    for q in poses:
        page.send(type="pose", q=q.tolist())
    last = page.state_for()
    np.testing.assert_array_equal(last["q"], poses[-1])
    np.testing.assert_array_equal(served.q, poses[-1])
    computed = served._control.computed - before[0]
    received = served._control.received_motions - before[1]
    assert received == 300
    assert computed < received  # stale poses were dropped, not queued


def test_twenty_pages_are_served_at_once(served):
    pages = [Page(served.url) for _ in range(20)]
    scenes = [websocket.create_connection(ws_url(served.url, "/"), timeout=20) for _ in range(20)]
    try:
        for scene in scenes:
            assert scene.recv()  # each receives the scene
        q = [0.3, -0.9, 1.0, -0.2, 0.8, 0.1]
        pages[0].send(type="pose", q=q)
        for p in pages:
            p.until(lambda state: state["q"] == q)
        assert served.pages >= 20
    finally:
        for p in pages:
            p.close()
        for scene in scenes:
            scene.close()


# --------------------------------------------------------------------------------------------
# the guards


def test_a_token_is_required_by_the_page_the_scene_and_the_control_channel(ur5):
    with Viewer(ur5, port=0, token="s3cret-token") as viewer:
        assert viewer.url.endswith("/static/?token=s3cret-token")
        base = viewer.url.split("?")[0]
        assert http_status(viewer.url) == 200
        for url in (base, base + "main.min.js", base.replace("/static/", "/robojac/control.js")):
            assert http_status(url) == 403, url
            assert http_status(url + "?token=wrong") == 403, url
            assert http_status(url + "?token=s3cret-token") == 200, url
        for path in ("/", "/control"):
            with pytest.raises(websocket.WebSocketBadStatusException, match="403"):
                websocket.create_connection(ws_url(base, path), timeout=10)
            ws = websocket.create_connection(ws_url(viewer.url, path), timeout=10)
            assert ws.recv()
            ws.close()
        # the page's cookie stands for the token (the browser's script requests carry it)
        request = urllib.request.Request(base + "main.min.js")
        request.add_header("Cookie", "robojac_token=s3cret-token")
        with urllib.request.urlopen(request, timeout=10) as response:
            assert response.status == 200


def test_the_control_channel_checks_the_origin(served):
    port = served.port
    with pytest.raises(websocket.WebSocketBadStatusException, match="403"):
        Page(served.url, origin="http://evil.example")
    with pytest.raises(websocket.WebSocketBadStatusException, match="403"):
        Page(served.url, origin=f"http://127.0.0.1:{port + 1}")
    ok = Page(served.url, origin=f"http://127.0.0.1:{port}")
    ok.close()


def raw_get(port: int, host: str, path: str = "/static/") -> tuple[int, str]:
    """GET ``path`` from 127.0.0.1:port with the ``Host`` header ``host`` (as a browser sends it
    for the name in its address bar) -> (status, body)."""
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        connection.putrequest("GET", path, skip_host=True)
        connection.putheader("Host", host)
        connection.endheaders()
        response = connection.getresponse()
        return response.status, response.read().decode()
    finally:
        connection.close()


def raw_websocket(port: int, path: str, *, host: str | None = None, origin: str | None = None):
    """Open the websocket ``path`` at 127.0.0.1:port with the given ``Host`` / ``Origin``
    headers (None: the address's own Host, no Origin) -> the connection, its first message
    read; or the refusal ``(status, body)``."""
    options: dict = {"timeout": 10}
    if host is not None:
        options["host"] = host
    if origin is None:
        options["suppress_origin"] = True
    else:
        options["origin"] = origin
    try:
        ws = websocket.create_connection(f"ws://127.0.0.1:{port}{path}", **options)
    except websocket.WebSocketBadStatusException as exc:
        return exc.status_code, (exc.resp_body or b"").decode()
    assert ws.recv()
    ws.close()
    return 101, ""


def test_a_foreign_host_is_refused_on_the_loopback(served):
    """DNS rebinding: a page of evil.example whose name resolves to 127.0.0.1 talks to the
    server as evil.example; the page, its files and both websockets refuse that Host."""
    port = served.port
    for good in (f"127.0.0.1:{port}", f"localhost:{port}", f"[::1]:{port}", "localhost:8000"):
        assert raw_get(port, good)[0] == 200, good  # 8000: an ssh -L forwarded port
    for bad in (f"evil.example:{port}", "evil.example", f"127.0.0.1.evil.example:{port}", "a:b"):
        for path in ("/static/", "/static/main.min.js", "/robojac/control.js"):
            status, body = raw_get(port, bad, path)
            assert status == 403, (bad, path)
            assert f"Host {bad!r} refused" in body and "DNS rebinding" in body
        for path in ("/", "/control"):
            status, body = raw_websocket(port, path, host=bad, origin=f"http://{bad}")
            assert status == 403 and f"Host {bad!r} refused" in body, (bad, path)


def test_the_scene_and_the_control_channel_check_the_origin(served):
    port = served.port
    for path in ("/", "/control"):
        for origin in (f"http://127.0.0.1:{port}", f"http://localhost:{port}", None):
            assert raw_websocket(port, path, origin=origin)[0] == 101, (path, origin)
        # a page served through a forwarded port: its Origin is the Host it sends
        forwarded = raw_websocket(port, path, host="localhost:8000", origin="http://localhost:8000")
        assert forwarded[0] == 101
        for origin in (
            "http://evil.example",
            f"http://evil.example:{port}",
            f"http://127.0.0.1:{port + 1}",
            f"http://localhost:{port + 1}",
            "null",
            f"file://127.0.0.1:{port}",
        ):
            status, body = raw_websocket(port, path, origin=origin)
            assert status == 403, (path, origin)
            assert f"Origin {origin!r} refused" in body


def test_the_host_and_origin_rules_off_the_loopback():
    """Bound to every interface (the token guards it), any Host is answered and a websocket's
    Origin must be the page's own address as its Host gives it; on the loopback, names."""
    for bound in ("0.0.0.0", "192.168.1.20", ""):
        assert allowed_host("robot-pc.lan:7000", bound) and allowed_host("10.0.0.5:7000", bound)
        assert allowed_origin("http://robot-pc.lan:7000", "robot-pc.lan:7000", bound, 7000)
        assert not allowed_origin("http://evil.example:7000", "robot-pc.lan:7000", bound, 7000)
        assert not allowed_origin("http://robot-pc.lan:7001", "robot-pc.lan:7000", bound, 7000)
    assert allowed_origin("http://192.168.1.20:7000", "192.168.1.20:7000", "192.168.1.20", 7000)
    for bound in ("127.0.0.1", "localhost", "::1"):
        assert allowed_host("LOCALHOST:7000", bound) and allowed_host("127.0.0.1", bound)
        assert not allowed_host("evil.example:7000", bound) and not allowed_host(None, bound)
        assert allowed_origin("http://localhost:7000", "127.0.0.1:7000", bound, 7000)
        assert allowed_origin("http://[::1]:7000", "127.0.0.1:7000", bound, 7000)
        assert not allowed_origin("http://evil.example:7000", "evil.example:7000", bound, 7000)
        assert not allowed_origin("http://localhost:7000/page", "localhost:7000", bound, 7000)


# --------------------------------------------------------------------------------------------
# the command under traffic


def _leave_abruptly(sock: websocket.WebSocket) -> None:
    """A tab closed mid-stream: the TCP connection reset, no closing handshake."""
    raw = sock.sock
    raw.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    raw.close()


def test_pages_that_leave_are_dropped_quietly_and_sigterm_still_stops_serve():
    with serving("ur5", "--port", "0") as (proc, info):
        url = info["url"]
        driver = Page(url)
        for round_ in range(20):
            scene = websocket.create_connection(ws_url(url, "/"), timeout=20)
            control = Page(url)
            scene.recv()  # the scene starts arriving
            # the robot moves while the pages leave: writes race the closing connections
            driver.send(type="pose", q=[0.05 * round_] * 6)
            _leave_abruptly(scene)
            _leave_abruptly(control.ws)
        driver.send(type="pose", q=[0.3] * 6)
        assert driver.state_for()["q"] == [0.3] * 6
        driver.close()
        time.sleep(0.5)  # asyncio reports unretrieved task exceptions when it collects them
        start = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=10) == 0
        stopped = time.monotonic() - start
        stderr = proc.stderr.read()
    assert "Traceback" not in stderr and "Task exception" not in stderr, stderr[:2000]
    assert stderr == "", stderr[:2000]
    # a hang guard, not the speed figure: serve stops within a second after such traffic
    # (0.28 s measured by scripts/bench_viewer.py); a loaded CI machine must not fail on it
    assert stopped < 5.0, f"serve took {stopped:.2f} s to stop after SIGTERM"


def test_serve_off_the_loopback_prints_a_url_with_a_fresh_token(monkeypatch, capsys):
    # binding another interface in a test is not allowed: the loopback stands in for it
    import robojac.viewer.viewer as viewer_module
    from robojac.cli import main

    monkeypatch.setattr(viewer_module, "needs_token", lambda host: True)
    tokens = []
    for _ in range(2):
        assert main(["serve", "planar_3r", "--port", "0", "--no-wait", "--json"]) == 0
        info = json.loads(capsys.readouterr().out)
        assert len(info["token"]) >= 22 and info["url"].endswith(f"?token={info['token']}")
        tokens.append(info["token"])
    assert tokens[0] != tokens[1]
    assert main(["serve", "planar_3r", "--port", "0", "--no-wait"]) == 0
    assert "/static/?token=" in capsys.readouterr().out


def test_the_viewer_imports_only_pinocchios_meshcat_visualizer():
    # pinocchio.visualize's __init__ imports viser's visualiser, trimesh and scipy: seconds to
    # import and ~0.5 s to tear down at exit, which SIGTERM of serve would wait for
    import subprocess
    import sys

    code = (
        "import sys, robojac\n"
        "from robojac.viewer import Viewer\n"
        "Viewer(robojac.load('planar_3r'), port=0).close()\n"
        "print('trimesh' in sys.modules, 'pinocchio.visualize' in sys.modules)\n"
        "import pinocchio.visualize as pv\n"
        "m = sys.modules['pinocchio.visualize.meshcat_visualizer']\n"
        "print(pv.MeshcatVisualizer is m.MeshcatVisualizer, hasattr(pv, 'GepettoVisualizer'))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False", "True", "True"], out.stderr


def test_a_mimic_robot_page_moves_followers_with_their_leader():
    robot = robojac.load(MIMIC)
    with Viewer(robot, port=0) as viewer:
        page = Page(viewer.url)
        try:
            leader = robot.dof_names[-1]
            lo, hi = slider_ranges(robot)
            value = 0.5 * (lo[-1] + hi[-1]) + 0.25 * (hi[-1] - lo[-1])
            page.send(type="pose", q={leader: value})
            state = page.state_for()
            for joint in robot.joints:
                if joint.mimic is not None and joint.mimic.leader == leader:
                    expected = joint.mimic.multiplier * value + joint.mimic.offset
                    assert state["followers"][joint.name] == pytest.approx(expected)
            report = robojac.singularity(robot, state["q"])
            assert state["values"]["rank"] == report.rank
        finally:
            page.close()


def test_a_robot_without_joints_gets_a_page_too(capfd):
    with pytest.warns(UserWarning, match="tip.stl"):
        viewer = Viewer(robojac.load(ROOT / "tests" / "data" / "bad" / "missing_mesh.urdf"), port=0)
    with viewer:
        page = Page(viewer.url)
        assert page.init["joints"] == []
        assert page.state["readouts"]["rank"] == "- (no joints)"
        page.close()
    assert "Traceback" not in capfd.readouterr().err
