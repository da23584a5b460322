"""The viewer without a browser: the server's lifecycle (host, ports, shutdown, signals, no stray
processes), the scene it builds (geometry, missing meshes, camera), the overlays' numbers, the
animation, the static export and the ``serve`` command. Rendering is tested in
``test_browser.py``."""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
import umsgpack
from conftest import meshcat_server_processes, serving

import robojac
from robojac.cli import main
from robojac.exceptions import InvalidArgument, RobojacError
from robojac.viewer import MeshcatServer, Viewer, visual_urdf

ROOT = Path(__file__).resolve().parent.parent
PYTHON = sys.executable


# --------------------------------------------------------------------------------------------
# helpers (meshcat_server_processes and serving are in conftest.py, shared with test_browser.py)


def child_processes(pid: int) -> set[int]:
    """Live (non-zombie) children of ``pid``."""
    out = set()
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            out |= {int(c) for c in (task / "children").read_text().split()}
        except OSError:
            continue
    live = set()
    for child in out:
        try:
            state = Path(f"/proc/{child}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            live.add(child)
    return live


def http_get(url: str, timeout: float = 5.0) -> tuple[int, bytes]:
    with urllib.request.urlopen(url, timeout=timeout) as response:
        return response.status, response.read()


def port_is_free(host: str, port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True


def scene_node(viewer: Viewer, path: str):
    """The server's record of a scene node, path relative to the viewer's root."""
    node = viewer.server._bridge.tree["meshcat"]["robojac"]
    for part in path.split("/"):
        if part not in node:
            return None
        node = node[part]
    return node


def node_matrix(node) -> np.ndarray:
    """The 4x4 transform last sent to a node."""
    data = umsgpack.unpackb(node.transform)
    return np.array(data["matrix"]).reshape(4, 4).T


@pytest.fixture(scope="module", autouse=True)
def no_stray_processes():
    """Every server this module starts is stopped: no meshcat server process and no child
    process of the test runner is left behind."""
    before_servers = meshcat_server_processes()
    before_children = child_processes(os.getpid())
    yield
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:
        stray = (meshcat_server_processes() - before_servers) | (
            child_processes(os.getpid()) - before_children
        )
        if not stray:
            break
        time.sleep(0.1)
    assert not stray, f"processes left running: {sorted(stray)}"


@pytest.fixture(scope="module")
def planar():
    return robojac.load("planar_3r")


@pytest.fixture(scope="module")
def puma():
    return robojac.load("puma560")


@pytest.fixture
def viewer(planar):
    v = Viewer(planar, port=0, q=[0.3, 0.6, -0.4])
    yield v
    v.close()


# --------------------------------------------------------------------------------------------
# import cost


def test_import_robojac_does_not_import_meshcat():
    code = (
        "import sys, robojac, robojac.cli; robojac.cli.build_parser(); robojac.load('planar_3r');"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('meshcat', 'tornado', 'zmq',"
        " 'IPython', 'selenium')))"
    )
    out = subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


# --------------------------------------------------------------------------------------------
# the server


def test_server_binds_the_host_only_and_close_frees_everything():
    server = MeshcatServer("127.0.0.1", 0)
    try:
        assert server.running and server.port > 0 and server.requested_port == 0
        assert server.url == f"http://127.0.0.1:{server.port}/static/"
        addresses = {s.getsockname()[0] for s in server._bridge.sockets}
        assert addresses == {"127.0.0.1"}  # meshcat's own server listens on every interface
        assert server.zmq_url.startswith("tcp://127.0.0.1:")
        status, body = http_get(server.url)
        assert status == 200 and b"MeshCat.Viewer" in body
    finally:
        server.close()
    assert not server.running and not server._thread.is_alive()
    with pytest.raises(urllib.error.URLError):
        http_get(server.url, timeout=2)
    assert port_is_free("127.0.0.1", server.port)
    server.close()  # twice is fine


def test_a_viewer_starts_no_process_and_stops_its_thread(planar):
    children = child_processes(os.getpid())
    with Viewer(planar, port=0) as v:
        assert child_processes(os.getpid()) == children
        thread = v.server._thread
        assert thread.is_alive() and thread.daemon
        port = v.port
    assert not thread.is_alive()
    assert port_is_free("127.0.0.1", port)
    with pytest.raises(RobojacError, match="closed"):
        v.display([0, 0, 0])


def _listening_socket() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.bind(("127.0.0.1", 0))
    s.listen()
    return s


def test_busy_port_moves_to_the_next_free_one_or_fails_clearly():
    busy = _listening_socket()
    port = busy.getsockname()[1]
    try:
        server = MeshcatServer("127.0.0.1", port)
        try:
            assert server.requested_port == port and server.port != port
            assert port < server.port <= port + 50
        finally:
            server.close()
        with pytest.raises(RobojacError, match=rf"port {port} on 127\.0\.0\.1 .*in use"):
            MeshcatServer("127.0.0.1", port, strict_port=True)
    finally:
        busy.close()


def test_bad_port_and_host_are_errors():
    with pytest.raises(InvalidArgument, match="port"):
        MeshcatServer("127.0.0.1", 70000)
    with pytest.raises(RobojacError):
        MeshcatServer("203.0.113.7", 0)  # not an address of this machine


# --------------------------------------------------------------------------------------------
# geometry


STL = """solid tri
facet normal 0 0 1
 outer loop
  vertex 0 0 0
  vertex 0.1 0 0
  vertex 0 0.1 0
 endloop
endfacet
endsolid tri
"""

MESH_URDF = """<?xml version="1.0"?>
<robot name="meshy">
  <link name="base">
    <visual><geometry><mesh filename="package://meshy_pkg/meshes/base.stl"/></geometry></visual>
    <inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
    </inertial>
  </link>
  <link name="arm">
    <visual><geometry><mesh filename="package://meshy_pkg/meshes/gone.stl"/></geometry>
    </visual>
    <inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/><origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
"""


@pytest.fixture(scope="module")
def meshy(tmp_path_factory):
    root = tmp_path_factory.mktemp("meshy")
    (root / "meshy_pkg" / "meshes").mkdir(parents=True)
    (root / "meshy_pkg" / "meshes" / "base.stl").write_text(STL)
    (root / "meshy_pkg" / "urdf").mkdir()
    path = root / "meshy_pkg" / "urdf" / "meshy.urdf"
    path.write_text(MESH_URDF)
    return robojac.load(path)


def test_visual_urdf_resolves_meshes_and_boxes_missing_ones(meshy):
    text, messages = visual_urdf(meshy)
    assert str(Path(meshy.path).parents[1] / "meshes" / "base.stl") in text
    assert "gone.stl" not in text and '<box size="0.05 0.05 0.05"' in text
    assert len(messages) == 1
    assert "'arm'" in messages[0] and "gone.stl" in messages[0] and "box" in messages[0]


def test_missing_mesh_is_a_warning_and_a_box_in_the_scene(meshy):
    with pytest.warns(UserWarning, match="gone.stl"):
        v = Viewer(meshy, port=0)
    with v:
        assert any("gone.stl" in w for w in v.warnings)
        names = [o.name for o in v._visual_model.geometryObjects]
        assert len(names) == 2
        box = umsgpack.unpackb(scene_node(v, f"robot/visuals/{names[1]}").object)
        assert box["object"]["geometries"][0]["type"] == "BoxGeometry"
        stl = umsgpack.unpackb(scene_node(v, f"robot/visuals/{names[0]}").object)
        assert stl["object"]["geometries"][0]["format"] == "stl"


@pytest.fixture(scope="module")
def garbled(tmp_path_factory):
    """meshy with its base mesh readable and the arm's mesh a file that is not a mesh."""
    root = tmp_path_factory.mktemp("garbled")
    (root / "meshy_pkg" / "meshes").mkdir(parents=True)
    (root / "meshy_pkg" / "meshes" / "base.stl").write_text(STL)
    (root / "meshy_pkg" / "meshes" / "garbage.stl").write_text("garbage\n")
    (root / "meshy_pkg" / "urdf").mkdir()
    path = root / "meshy_pkg" / "urdf" / "meshy.urdf"
    path.write_text(MESH_URDF.replace("gone.stl", "garbage.stl"))
    return robojac.load(path)


def test_an_unreadable_mesh_becomes_a_box_and_the_others_stay_meshes(garbled, capfd):
    with pytest.warns(UserWarning) as caught:
        v = Viewer(garbled, port=0)
    with v:
        objects = v._visual_model.geometryObjects
        assert [type(o.geometry).__name__ for o in objects][1] == "Box"
        stl = umsgpack.unpackb(scene_node(v, f"robot/visuals/{objects[0].name}").object)
        assert stl["object"]["geometries"][0]["format"] == "stl"  # not a box: it reads fine
        assert len(v.warnings) == 1
        (message,) = v.warnings
    assert [str(w.message) for w in caught] == [message]
    assert message.startswith("link 'arm': visual mesh ") and "garbage.stl" in message
    assert "cannot be read (Failed to determine STL storage representation" in message
    assert "\n" not in message and "From file" not in message and "Hint" not in message
    assert "assimp" not in capfd.readouterr().err  # the C++ trace stays off the terminal


def test_visual_transforms_follow_the_configuration(viewer, planar):
    q = np.array([0.3, 0.6, -0.4])
    names = [o.name for o in viewer._visual_model.geometryObjects]
    tool_visual = next(n for n in names if n.startswith("tool"))
    T = node_matrix(scene_node(viewer, f"robot/visuals/{tool_visual}"))
    expected = planar.frame_position(q)  # the tool sphere sits at the tool frame
    np.testing.assert_allclose(T[:3, 3], expected, atol=1e-9)
    viewer.display([0.0, 0.0, 0.0])
    T = node_matrix(scene_node(viewer, f"robot/visuals/{tool_visual}"))
    np.testing.assert_allclose(T[:3, 3], [4.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_array_equal(viewer.q, [0.0, 0.0, 0.0])


def view_coordinates(view, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, y, depth) of world points (N, 3) seen by the camera: x and y in [-1, 1] are in a
    4:3 view of meshcat's 75 degree field of view, depth > 0 is in front of the camera."""
    back = (view.position - view.centre) / np.linalg.norm(view.position - view.centre)
    right = np.cross(-back, [0, 0, 1])
    right /= np.linalg.norm(right)
    up = np.cross(right, -back)
    rel = points - view.position
    depth = -(rel @ back)
    x = (rel @ right) / depth / math.tan(math.radians(75) / 2) / (4 / 3)
    y = (rel @ up) / depth / math.tan(math.radians(75) / 2)
    return x, y, depth


def test_camera_frames_the_robot(viewer):
    view = viewer.camera
    x, y, depth = view_coordinates(view, viewer._robot_points(viewer.q))
    assert np.all(depth > 0)
    assert np.abs(x).max() <= 0.86 and np.abs(y).max() <= 0.86  # inside, with a margin
    assert max(np.abs(x).max(), np.abs(y).max()) >= 0.84  # and filling the view
    assert abs(x.max() + x.min()) < 0.02 and abs(y.max() + y.min()) < 0.02  # centred
    # meshcat orbits the origin: the scene is shifted by -centre, the camera sent accordingly
    np.testing.assert_allclose(
        node_matrix(viewer.server._bridge.tree["meshcat"]["robojac"])[:3, 3], -view.centre
    )
    cam = viewer.server._bridge.tree["Cameras"]["default"]["rotated"]["<object>"]
    sent = {p["property"]: p["value"] for p in map(umsgpack.unpackb, cam.properties)}
    offset = view.position - view.centre
    np.testing.assert_allclose(sent["position"], [offset[0], offset[2], -offset[1]])


def test_camera_frames_the_overlays_shown_too(puma):
    # at this pose the ellipsoid reaches far above the robot (the README's screenshot)
    with Viewer(puma, port=0, q=[0.4, -0.6, 0.9, 0.0, 0.7, 0.0]) as v:
        robot_only = v.camera
        screws = v.show_screws()
        e = v.show_ellipsoid()
        # the drawn ellipsoid's surface, densely sampled, and the screw lines' ends
        lat, lon = np.meshgrid(np.linspace(0, math.pi, 90), np.linspace(0, 2 * math.pi, 180))
        sphere = np.stack([np.sin(lat) * np.cos(lon), np.sin(lat) * np.sin(lon), np.cos(lat)], -1)
        drawn = np.maximum(e.radii * e.scale, 0.02 * e.radii.max() * e.scale)
        surface = e.centre + (sphere.reshape(-1, 3) * drawn) @ e.axes.T
        half = 0.6 * v._size() / 2
        ends = [a.anchor + sign * half * a.axis for a in screws for sign in (-1, 1)]
        shown = np.vstack([v._robot_points(v.q), surface, ends])
        x, y, depth = view_coordinates(v.camera, shown)
        assert np.all(depth > 0)
        assert np.abs(x).max() <= 0.87 and np.abs(y).max() <= 0.87  # all in view
        assert max(np.abs(x).max(), np.abs(y).max()) >= 0.83  # and filling it
        # overlays keep their size (the robot's), and hiding them frames the robot alone again
        assert v.show_ellipsoid().scale == e.scale
        v.hide("ellipsoid")
        v.hide("screws")
        np.testing.assert_allclose(v.camera.position, robot_only.position, atol=1e-12)
        np.testing.assert_allclose(v.camera.centre, robot_only.centre, atol=1e-12)


# --------------------------------------------------------------------------------------------
# overlays


def test_screw_axes_pass_through_the_joints_along_their_axes(puma):
    q = np.array([0.2, -0.5, 0.7, 0.4, 0.9, -0.3])
    with Viewer(puma, port=0, q=q) as v:
        axes = v.show_screws()
        assert [a.joint for a in axes] == puma.joint_names
        puma.update(q)
        for axis, joint in zip(axes, puma.joints):
            M = puma.data.oMi[joint.pin_id]
            np.testing.assert_allclose(axis.axis, M.rotation @ joint.axis, atol=1e-9)
            # u is on the axis and is the point closest to the origin: u . v = 0
            assert abs(axis.point @ axis.axis) < 1e-9
            d = M.translation - axis.point
            np.testing.assert_allclose(np.cross(d, axis.axis), 0, atol=1e-9)
            np.testing.assert_allclose(axis.anchor, M.translation, atol=1e-9)
        assert scene_node(v, "screws") is not None
        assert len([k for k in scene_node(v, "screws") if k != "<object>"]) == 6


def test_mimic_robot_screw_axes_are_each_joints_own_axis():
    # j3 mimics j1 (q3 = 0.5 q1 + 0.1): j1's user Jacobian column mixes both joints' twists
    robot = robojac.load(ROOT / "tests" / "data" / "mimic_gripper.urdf")
    q = np.array([0.4, 0.3, 0.02])
    with Viewer(robot, port=0, q=q) as v:
        axes = v.show_screws()
        assert [a.joint for a in axes] == ["j1", "j2", "j3", "finger_left", "finger_right"]
        assert {a.joint: a.leader for a in axes} == {
            "j1": None, "j2": None, "j3": "j1", "finger_left": None, "finger_right": "finger_left"
        }  # fmt: skip
        assert axes[2].label == "j3 (mimics j1)"
        robot.update(q)
        for axis in axes:
            joint = robot.joint(axis.joint)
            M = robot.data.oMi[joint.pin_id]
            np.testing.assert_allclose(axis.axis, M.rotation @ joint.axis, atol=1e-9)
            d = M.translation - axis.point  # the joint origin is on the drawn line
            np.testing.assert_allclose(np.cross(d, axis.axis), 0, atol=1e-9)
            np.testing.assert_allclose(axis.anchor, M.translation, atol=1e-9)
        drawn = {k for k in scene_node(v, "screws") if k != "<object>"}
        assert drawn == {
            "0_j1", "1_j2", "2_j3_mimics_j1", "3_finger_left", "4_finger_right_mimics_finger_left"
        }  # fmt: skip


def test_ellipsoid_radii_are_the_singular_values_of_the_linear_jacobian(planar):
    q = np.array([0.3, 0.6, -0.4])
    with Viewer(planar, port=0, q=q) as v:
        e = v.show_ellipsoid()
        Jv = robojac.jacobian(planar, q, reference="local_world_aligned")[:3]
        np.testing.assert_allclose(e.radii[:3], np.linalg.svd(Jv, compute_uv=False), atol=1e-12)
        assert e.radii[2] < 1e-12  # a planar arm cannot move off its plane
        np.testing.assert_allclose(e.axes @ e.axes.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(e.axes) > 0
        np.testing.assert_allclose(abs(e.axes[:, 2] @ [0, 0, 1]), 1, atol=1e-12)
        np.testing.assert_allclose(e.centre, planar.frame_position(q))
        drawn = node_matrix(scene_node(v, "ellipsoid"))
        np.testing.assert_allclose(drawn[:3, :3], e.axes)
        # redrawn at the new pose by display(), with the same scale
        v.display([0.3, 1.2, -0.4])
        e2 = v.ellipsoid()
        assert e2.scale == e.scale
        np.testing.assert_allclose(node_matrix(scene_node(v, "ellipsoid"))[:3, 3], e2.centre)


def test_lost_directions_planar_3r_closed_form(planar):
    # joints on the x axis (q1 = q2 = 0): the tool cannot move along w = (1, 0, 0, 0, 0, y)
    # (row vector of the twist (v; omega)), y the tool's height off the x axis
    q = np.array([0.0, 0.0, 0.5])
    with Viewer(planar, port=0, q=q) as v:
        lost = v.show_lost_directions()
        assert (lost.rank, lost.generic_rank) == (2, 3) and lost.singular
        y = math.sin(0.5)
        expected = np.array([1, 0, 0, 0, 0, y]) / math.hypot(1, y)
        np.testing.assert_allclose(lost.directions, [expected], atol=1e-6)
        assert scene_node(v, "lost/0/linear") is not None
        assert scene_node(v, "lost/0/angular") is not None
        v.display([0.3, 0.6, -0.4])  # not singular: the arrows go
        assert not v.lost_directions().singular
        assert scene_node(v, "lost/0") is None


def test_lost_directions_puma_wrist_singularity(puma):
    with Viewer(puma, port=0) as v:
        lost = v.lost_directions([0.2, -0.5, 0.7, 0.4, 0.0, -0.3])  # q5 = 0: axes 4, 6 align
        assert (lost.rank, lost.generic_rank) == (5, 6)
        J = robojac.jacobian(puma, [0.2, -0.5, 0.7, 0.4, 0.0, -0.3])
        np.testing.assert_allclose(lost.directions @ J, 0, atol=1e-9)  # orthogonal to range
        assert not v.lost_directions([0.2, -0.5, 0.7, 0.4, 0.6, -0.3]).singular


def test_frames_overlay_draws_the_tool_axes(viewer, planar):
    viewer.show_frames()
    x_head = node_matrix(scene_node(viewer, "frames/tool/x/head"))
    T = planar.transform_frame_to_world(viewer.q)
    direction = x_head[:3, 3] - T.translation
    np.testing.assert_allclose(direction / np.linalg.norm(direction), T.rotation[:, 0], atol=1e-9)


def test_overlay_names_are_checked(viewer):
    with pytest.raises(InvalidArgument, match="screws"):
        viewer.show(["screw"])
    with pytest.raises(InvalidArgument, match="robot"):
        viewer.set_visible("robots", False)
    drawn = viewer.show(["screws", "frames"])
    assert list(drawn) == ["screws", "frames"] and drawn["frames"] is None
    assert [a.joint for a in drawn["screws"]] == [a.joint for a in viewer.screw_axes()]
    viewer.hide("screws")
    assert scene_node(viewer, "screws") is None


def test_show_takes_one_name_and_sends_the_trace_to_animate(viewer, planar):
    from robojac.ik import solve_ik

    viewer.show("screws")  # one name, not the letters of one
    assert scene_node(viewer, "screws") is not None
    with pytest.raises(InvalidArgument, match=r"animate\(configurations\)"):
        viewer.show(["trace"])
    with pytest.raises(InvalidArgument, match="unknown overlay 'screw'"):
        viewer.show("screw")
    untraced = solve_ik(planar, planar.transform_frame_to_world([0.3, 0.6, -0.4]), q0=[0.1] * 3)
    assert untraced.trace == ()
    with pytest.raises(InvalidArgument, match="solve with trace=True"):
        viewer.animate(untraced)


class _Iterate:
    def __init__(self, q):
        self.q = q


class _Result:
    def __init__(self, qs):
        self.trace = [_Iterate(q) for q in qs]


def test_animate_plays_configurations_and_draws_the_tool_path(viewer, planar):
    qs = [[0.0, 0.0, 0.0], [0.3, 0.5, 0.2], [0.6, 1.0, 0.4]]
    for trace in (qs, [_Iterate(q) for q in qs], _Result(qs), np.array(qs)):
        played = viewer.animate(trace)
        np.testing.assert_array_equal(np.array(played), qs)
    np.testing.assert_array_equal(viewer.q, qs[-1])
    anim = umsgpack.unpackb(viewer.server._bridge.tree.animation)
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    names = [o.name for o in viewer._visual_model.geometryObjects]
    assert set(clips) == {f"/meshcat/robojac/robot/visuals/{n}" for n in names}
    tool_clip = clips[
        f"/meshcat/robojac/robot/visuals/{next(n for n in names if n.startswith('tool'))}"
    ]
    position = next(t for t in tool_clip["tracks"] if t["name"] == ".position")
    assert [k["time"] for k in position["keys"]] == [0, 1, 2]  # a keyframe per configuration
    assert tool_clip["fps"] == 4  # configurations per second
    values = np.array([k["value"] for k in position["keys"]])
    np.testing.assert_allclose(values, [planar.frame_position(q) for q in qs], atol=1e-9)
    for i, q in enumerate(qs):
        T = node_matrix(scene_node(viewer, f"trace/points/{i}"))
        np.testing.assert_allclose(T[:3, 3], planar.frame_position(q), atol=1e-12)
    with pytest.raises(InvalidArgument):
        viewer.animate([])
    unsolved = _Result([])
    unsolved.trace = None  # an IK result solved without trace=True
    with pytest.raises(InvalidArgument, match="trace=True"):
        viewer.animate(unsolved)


def test_static_html_is_self_contained(viewer, tmp_path):
    viewer.show_screws()
    path = viewer.export(tmp_path / "scene.html")
    html = path.read_text()
    assert "new MeshCat.Viewer" in html and "viewer.connect" not in html
    assert "handle_command_bytearray" in html and html.count("data:application/octet-binary") > 10
    tags = html.replace(" ", "").lower()
    assert "<scriptsrc=" not in tags and "<link" not in tags  # nothing to fetch
    assert [p.name for p in tmp_path.iterdir()] == ["scene.html"]  # no temporary left over


# --------------------------------------------------------------------------------------------
# the command


def run_cli(*args: str) -> tuple[int, str, str]:
    proc = subprocess.run(
        [PYTHON, "-m", "robojac", *args], capture_output=True, text=True, timeout=60, cwd=ROOT
    )
    return proc.returncode, proc.stdout, proc.stderr


def test_serve_no_wait_exports_and_reports(tmp_path):
    out = tmp_path / "scene.html"
    code, stdout, stderr = run_cli(
        "serve", "puma560", "--q", "0,-pi/4,pi/4,0,pi/3,0", "--port", "0",
        "--show", "screws,ellipsoid,frames,lost", "--export", str(out), "--no-wait", "--json",
    )  # fmt: skip
    assert code == 0, stderr
    info = json.loads(stdout)
    assert info["url"].startswith("http://127.0.0.1:") and info["export"] == str(out)
    np.testing.assert_allclose(info["q"], [0, -math.pi / 4, math.pi / 4, 0, math.pi / 3, 0])
    assert "not singular" in stderr  # --show lost at a regular configuration says so
    html = out.read_text()
    assert "new MeshCat.Viewer" in html and len(html) > 100_000


def test_serve_defaults_equal_the_viewer_constants():
    """robojac.cli.viewer repeats them so that building the parser does not import the viewer."""
    import robojac.cli.viewer as cli_viewer
    import robojac.viewer as viewer_module
    from robojac.cli import build_parser

    assert cli_viewer._SHOWABLE == viewer_module.OVERLAYS
    args = build_parser().parse_args(["serve", "planar_3r"])
    assert (args.host, args.port) == (viewer_module.DEFAULT_HOST, viewer_module.DEFAULT_PORT)


def test_serve_usage_errors(tmp_path):
    code, _, stderr = run_cli("serve", "planar_3r", "--show", "screws,bogus", "--no-wait")
    assert code == 2 and "bogus" in stderr
    code, _, stderr = run_cli("serve", "planar_3r", "--show", "trace", "--no-wait", "--port", "0")
    assert code == 1 and "--trace" in stderr
    bad = tmp_path / "trace.json"
    bad.write_text('{"trace": []}')
    code, _, stderr = run_cli("serve", "planar_3r", "--trace", str(bad), "--no-wait", "--port", "0")
    assert code == 1 and "non-empty list" in stderr
    code, _, stderr = run_cli("serve", "planar_3r", "--port", "99999")
    assert code == 2 and "65535" in stderr


def test_serve_warns_once_per_missing_mesh_and_not_about_dynamics():
    # the file has a missing mesh (preflight names it at load, the viewer draws a box) and two
    # links without <inertial>; ur5 has massless frames
    code, _, stderr = run_cli(
        "serve", "tests/data/bad/missing_mesh.urdf", "--port", "0", "--no-wait"
    )  # fmt: skip
    assert code == 0, stderr
    lines = stderr.splitlines()
    assert len([line for line in lines if "tip.stl" in line]) == 1
    (line,) = [line for line in lines if "tip.stl" in line]
    assert "drawn as a 5 cm box" in line and "example-robot-data" in line  # every folder tried
    assert "mass" not in stderr and "inertial" not in stderr
    code, _, stderr = run_cli("serve", "ur5", "--port", "0", "--no-wait")
    assert code == 0 and stderr == "robojac serve: stopped\n"


def test_serve_export_needs_a_file_name_in_an_existing_folder(tmp_path, capsys):
    args = ["serve", "planar_3r", "--port", "0", "--no-wait", "--export"]
    assert main([*args, str(tmp_path)]) == 1
    assert f"{tmp_path} is a folder" in capsys.readouterr().err
    missing = tmp_path / "no_such_folder" / "deeper"
    assert main([*args, str(missing / "scene.html")]) == 1
    assert f"folder {missing} does not exist" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []  # no folder made on the way
    assert main([*args, str(tmp_path / "scene.html")]) == 0
    assert [p.name for p in tmp_path.iterdir()] == ["scene.html"]


def test_serve_trace_file_formats(tmp_path, capsys):
    qs = [[0, 0, 0], [0.2, 0.4, 0.1], [0.4, 0.8, 0.2]]
    for data in (qs, {"trace": qs}, {"trace": [{"q": q, "error": 1.0} for q in qs]}):
        path = tmp_path / "trace.json"
        path.write_text(json.dumps(data))
        code = main(
            ["serve", "planar_3r", "--trace", str(path), "--port", "0", "--no-wait", "--json"]
        )
        assert code == 0
        info = json.loads(capsys.readouterr().out)
        np.testing.assert_allclose(info["q"], qs[-1])


def test_serve_busy_port_message_and_strict_error(capsys):
    busy = _listening_socket()
    port = busy.getsockname()[1]
    try:
        assert main(["serve", "planar_3r", "--port", str(port), "--no-wait"]) == 0
        captured = capsys.readouterr()
        assert f"port {port} on 127.0.0.1 is busy; serving on port" in captured.err
        assert main(["serve", "planar_3r", "--port", str(port), "--strict-port", "--no-wait"]) == 1
        assert "choose another --port" in capsys.readouterr().err
    finally:
        busy.close()


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_serve_runs_until_signalled_then_stops_cleanly(sig):
    with serving("planar_3r", "--port", "0") as (proc, info):
        status, body = http_get(info["url"])
        assert status == 200 and b"robojac-panel" in body and b"/static/main.min.js" in body
        assert b"MeshCat" in http_get(info["url"] + "main.min.js")[1]
        assert child_processes(proc.pid) == set()  # the server is a thread, not a process
        time.sleep(0.3)
        assert proc.poll() is None  # still serving
        proc.send_signal(sig)
        assert proc.wait(timeout=15) == 0
    with pytest.raises(urllib.error.URLError):
        http_get(info["url"], timeout=2)


def _browser_visit(url: str) -> int:
    """What a browser tab does: fetch /favicon.ico (404) and open the scene's websocket until
    the first scene message arrives. Returns that message's size [bytes]."""
    import asyncio

    import tornado.websocket

    with pytest.raises(urllib.error.HTTPError, match="404"):
        http_get(url.replace("/static/", "/favicon.ico"))

    async def visit() -> int:
        ws = await tornado.websocket.websocket_connect(
            url.replace("http:", "ws:")[: -len("static/")]
        )
        message = await ws.read_message()
        ws.close()
        return len(message)

    return asyncio.run(visit())


def test_serve_prints_nothing_when_browsers_connect():
    # meshcat prints "opened: <WebSocketHandler ...>" per tab, tornado logs each 404
    with serving("planar_3r", "--port", "0") as (proc, info):
        assert _browser_visit(info["url"]) > 0 and _browser_visit(info["url"]) > 0
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=15) == 0
        stderr = proc.stderr.read()
    assert stderr == ""


def test_a_robot_without_joints_is_shown_with_empty_overlays():
    # Pinocchio crashes the process when asked for the Jacobian of a model without joints
    with pytest.warns(UserWarning, match="tip.stl"):
        v = Viewer(robojac.load(ROOT / "tests" / "data" / "bad" / "missing_mesh.urdf"), port=0)
    with v:
        v.show(["screws", "ellipsoid", "frames", "lost"])
        assert v.screw_axes() == []
        np.testing.assert_array_equal(v.ellipsoid().radii, 0)
        assert not v.lost_directions().singular


def test_a_urdf_string_is_shown(planar):
    with Viewer(robojac.load(planar.urdf), port=0, q=[0.1, 0.2, 0.3]) as v:
        assert v.warnings == []
        assert len(v._visual_model.geometryObjects) == 8


def test_animate_plays_an_ik_trace(viewer, planar, tmp_path, capsys):
    from robojac.ik import solve_ik

    target = planar.transform_frame_to_world([0.3, 0.6, -0.4])
    result = solve_ik(planar, target, q0=[0.1, 0.1, 0.1], trace=True)
    played = viewer.animate(result)
    assert len(played) == len(result.trace) > 2
    np.testing.assert_allclose(played[-1], result.trace[-1].q)
    # the command reads what `robojac ik --trace --json` prints
    assert (
        main(["ik", "planar_3r", "--position", "2.5,1.5,0", "--axes", "x,y", "--trace", "--json"])
        == 0
    )
    path = tmp_path / "ik.json"
    path.write_text(capsys.readouterr().out)
    solved = json.loads(path.read_text())
    assert (
        main(["serve", "planar_3r", "--trace", str(path), "--port", "0", "--no-wait", "--json"])
        == 0
    )
    info = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(info["q"], solved["trace"][-1]["q"])
