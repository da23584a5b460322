"""A reachability map in the viewer (``Viewer.show_reach``, ``serve --reach DIR``): the points
drawn are the map's reachable voxel centres, their colours follow D on the documented scale,
the panel's toggle hides and shows them, and a map of another robot or a broken folder is
refused."""

from __future__ import annotations

import dataclasses
import json
import shutil

import numpy as np
import pytest
import umsgpack
from test_viewer import run_cli, scene_node
from test_viewer_control import Page

import robojac
from robojac.exceptions import InvalidArgument
from robojac.reach import reachability_map
from robojac.reach_io import write_reach
from robojac.viewer import Viewer
from robojac.viewer.reachmap import index_colors, legend


@pytest.fixture(scope="module")
def planar():
    return robojac.load("planar_3r")


@pytest.fixture(scope="module")
def planar_map(planar):
    m = reachability_map(planar, resolution=0.5, orientations=8, progress=False)
    # some voxels reach nothing: they must not be drawn
    index = m.index.copy()
    index[::5] = 0.0
    return dataclasses.replace(m, index=index)


@pytest.fixture(scope="module")
def map_dir(planar_map, tmp_path_factory):
    out = tmp_path_factory.mktemp("reach")
    write_reach(planar_map, out)
    return out


def drawn_cloud(viewer: Viewer) -> tuple[np.ndarray, np.ndarray, dict]:
    """(N, 3) positions and (N, 3) colours of the point cloud the scene holds, and its
    material, unpacked from what the server keeps for new browsers."""
    obj = umsgpack.unpackb(scene_node(viewer, "reach").object)
    attrs = obj["object"]["geometries"][0]["data"]["attributes"]
    arrays = {}
    for name in ("position", "color"):
        ext = attrs[name]["array"]
        arrays[name] = np.frombuffer(ext.data, dtype=np.float32).reshape(-1, 3)
    return arrays["position"], arrays["color"], obj["object"]["materials"][0]


def test_the_documented_colour_scale_is_viridis():
    # viridis's published end and middle colours (matplotlib's _cm_listed.py)
    ends = index_colors(np.array([0.0, 50.0, 100.0]))
    assert np.allclose(ends[0], [0.267004, 0.004874, 0.329415], atol=1e-6)
    assert np.allclose(ends[1], [0.127568, 0.566949, 0.550556], atol=2e-3)
    assert np.allclose(ends[2], [0.993248, 0.906157, 0.143936], atol=1e-6)
    ticks = legend()
    assert [t["index"] for t in ticks] == [0.0, 25.0, 50.0, 75.0, 100.0]
    assert ticks[0]["color"] == "#440154" and ticks[-1]["color"] == "#fde725"


def test_show_reach_draws_the_reachable_centres_coloured_by_d(planar, planar_map, map_dir):
    with Viewer(planar, port=0) as v:
        cloud = v.show_reach(map_dir)
        keep = planar_map.index > 0
        assert 0 < keep.sum() < planar_map.voxels
        assert np.array_equal(cloud.points, planar_map.centers[keep])
        assert np.array_equal(cloud.index, planar_map.index[keep])
        assert cloud.voxels == planar_map.voxels and cloud.source == str(map_dir)
        position, color, material = drawn_cloud(v)
        # the scene's points are the map's centres (float32 on the wire)
        assert np.allclose(position, planar_map.centers[keep], atol=1e-6)
        # colours: equal D gives equal colours, larger D a colour further along viridis
        # (its luminance grows monotonically), and each equals viridis(D / 100)
        from matplotlib import colormaps

        expected = np.asarray(colormaps["viridis"](planar_map.index[keep] / 100))[:, :3]
        assert np.allclose(color, expected, atol=1e-6)
        luminance = color @ np.array([0.2126, 0.7152, 0.0722])
        order = np.argsort(planar_map.index[keep], kind="stable")
        assert np.all(np.diff(luminance[order]) >= -1e-6)
        assert material["type"] == "PointsMaterial"
        assert material["size"] == pytest.approx(0.8 * planar_map.resolution)
        # the camera frames the map too
        assert np.all(v.camera.lower <= planar_map.centers[keep].min(axis=0) + 1e-9)
        assert np.all(v.camera.upper >= planar_map.centers[keep].max(axis=0) - 1e-9)
        # hiding and showing it again
        v.set_visible("reach", False)
        props = [umsgpack.unpackb(p) for p in scene_node(v, "reach").properties]
        assert props[-1]["property"] == "visible" and props[-1]["value"] is False
        # a map given as an object draws the same
        again = v.show_reach(planar_map)
        assert np.array_equal(again.points, cloud.points) and again.source is None


def test_the_panel_has_a_toggle_and_the_legend(planar, planar_map):
    with Viewer(planar, port=0) as v:
        page = Page(v.url)
        try:
            assert page.state["reach"] is None
            page.send(type="overlay", name="reach", visible=True)
            assert "no reachability map" in page.next("error")["message"]
            v.show_reach(planar_map)
            state = page.until(lambda s: s["reach"] is not None)
            assert state["reach"]["visible"] is True
            assert state["reach"]["shown"] == int((planar_map.index > 0).sum())
            assert state["reach"]["legend"] == legend()
            page.send(type="overlay", name="reach", visible=False)
            page.until(lambda s: s["reach"]["visible"] is False)
            props = [umsgpack.unpackb(p) for p in scene_node(v, "reach").properties]
            assert props[-1]["property"] == "visible" and props[-1]["value"] is False
        finally:
            page.close()


def test_a_map_of_another_robot_or_a_broken_folder_is_refused(planar, map_dir, tmp_path):
    other = tmp_path / "other"
    shutil.copytree(map_dir, other)
    meta = json.loads((other / "reach.json").read_text())
    meta["robot"] = "ur5"
    (other / "reach.json").write_text(json.dumps(meta))
    broken = tmp_path / "broken"
    shutil.copytree(map_dir, broken)
    (broken / "reach.npz").write_bytes(b"not a zip file")
    with Viewer(planar, port=0) as v:
        with pytest.raises(InvalidArgument, match="robot 'ur5'.*not of 'planar_3r'"):
            v.show_reach(other)
        with pytest.raises(InvalidArgument, match="cannot read the map"):
            v.show_reach(broken)
        with pytest.raises(InvalidArgument, match="no such folder"):
            v.show_reach(tmp_path / "missing")
        with pytest.raises(InvalidArgument, match="ReachabilityMap or the folder"):
            v.show_reach(42)
        assert v.reach is None and scene_node(v, "reach") is None
    for folder, message in (
        (other, "robot 'ur5'"),
        (broken, "cannot read the map"),
        (tmp_path / "missing", "no such folder"),
        (tmp_path, "no reachability map"),
    ):
        code, out, err = run_cli("serve", "planar_3r", "--port", "0", "--reach", str(folder))
        assert code == 1, err
        assert message in err and "Traceback" not in err and out == ""


def test_serve_reach_no_wait_json(map_dir, planar_map):
    code, out, err = run_cli(
        "serve", "planar_3r", "--port", "0", "--reach", str(map_dir), "--no-wait", "--json"
    )
    assert code == 0, err
    info = json.loads(out)
    assert info["reach"]["shown"] == int((planar_map.index > 0).sum())
    assert info["reach"]["voxels"] == planar_map.voxels
    assert info["reach"]["robot"] == "planar_3r"
