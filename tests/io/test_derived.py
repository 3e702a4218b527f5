"""What the Read derives when a render lacks it (issue 11): the camera from the position pass, normals from
depth, object regions from depth and alpha, depth masked by a real alpha; and where it says so."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from npr_comp.camera import camera_attributes, world_to_pixel
from npr_comp.cli import main
from npr_comp.evaluate import Evaluator, make_plan
from npr_comp.graph import Graph
from npr_comp.io.aovs import describe, read_aovs
from npr_comp.io.derived import ID_CHANNEL, NORMAL_CHANNELS
from npr_comp.io.exr import read_exr, write_exr
from npr_comp.testing import sphere_scene

ROOT = Path(__file__).resolve().parents[2]
BLENDER = ROOT / "tests" / "data" / "blender" / "shot.####.exr"


def _blender_camera(frame: int) -> tuple[np.ndarray, float]:
    """The fixture's true eye (world) and focal length in pixels (tests/data/blender/README.md)."""
    theta = math.radians(-15.0 + 10.0 * (frame - 1))
    rz = np.array([[math.cos(theta), -math.sin(theta), 0], [math.sin(theta), math.cos(theta), 0], [0, 0, 1]])
    return rz @ np.array([0.0, -9.0, 3.0]), 35.0 / 36.0 * 160


@pytest.mark.parametrize("frame", [1, 4])
def test_blender_camera_from_the_position_pass(frame):
    img = read_aovs(BLENDER, frame, roles=["normal"], derive=["camera"])
    cam = img.meta.camera
    eye = np.linalg.inv(cam.world_to_camera)[:3, 3]
    true_eye, focal = _blender_camera(frame)
    assert np.allclose(eye, true_eye, atol=1e-3)
    assert math.isclose(90 / (2 * math.tan(cam.yfov / 2)), focal, rel_tol=1e-3)
    assert "position pass" in img.meta.derived["camera"] and "rms" in img.meta.derived["camera"]
    assert img.meta.normal_space == "world"
    assert img.names == tuple(img.meta.roles["normal"])  # the Position pass was read for the camera only
    # the recovered camera reprojects the positions onto their pixel centres
    p = read_aovs(BLENDER, frame, roles=["position"]).role_stack("position", 3)
    rows, cols = np.mgrid[:90, :160]
    ok = np.abs(p).sum(-1) > 0
    uv = world_to_pixel(p[ok].astype(np.float64), cam, (90, 160))
    assert np.abs(uv[:, 0] - cols[ok]).max() < 0.01 and np.abs(uv[:, 1] - rows[ok]).max() < 0.01  # (x, y) of centres


def test_no_camera_derivation_when_the_header_has_one(tmp_path):
    planes, cam = sphere_scene(40, 60)
    one = np.ones_like(planes["Z"])
    planes.update({"P.X": one, "P.Y": 0 * one, "P.Z": 0 * one})
    write_exr(tmp_path / "a.exr", planes, attributes=camera_attributes(cam), pixel_type="float")
    img = read_aovs(tmp_path / "a.exr", roles=["normal"], derive=["camera"])
    assert "camera" not in img.meta.derived and img.meta.camera is not None


def _depth_only(tmp_path: Path, pixel_type: str, **kw) -> tuple[Path, dict]:
    planes, cam = sphere_scene(120, 160, **kw)
    keep = {k: planes[k] for k in ("R", "G", "B", "A", "Z")}
    path = tmp_path / f"d_{pixel_type}.exr"
    write_exr(path, keep, pixel_type={"Z": pixel_type})
    return path, planes


def _angle_error(a: np.ndarray, b: np.ndarray, mask: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip((a * b).sum(-1), -1, 1)))[mask]


@pytest.mark.parametrize("pixel_type", ["float", "half"])
def test_normals_derived_from_depth_only_when_required(tmp_path, pixel_type):
    path, truth = _depth_only(tmp_path, pixel_type)
    img = read_aovs(path, roles=["depth", "normal"], derive=["normal"])
    assert img.meta.roles["normal"] == NORMAL_CHANNELS and img.meta.normal_space == "camera"
    note = img.meta.derived["normal"]
    assert note.startswith("from depth, assuming a 40 deg") and ("smoothed" in note) == (pixel_type == "half")
    n = img.role_stack("normal", 3)
    t = np.dstack([truth[c] for c in ("N.X", "N.Y", "N.Z")])
    inner = np.isfinite(truth["Z"])
    for _ in range(3):
        inner[1:-1, 1:-1] &= inner[:-2, 1:-1] & inner[2:, 1:-1] & inner[1:-1, :-2] & inner[1:-1, 2:]
    err = _angle_error(n, t, inner)
    assert np.median(err) < (1.0 if pixel_type == "float" else 3.0) and np.percentile(err, 90) < 6.0, np.median(err)
    # not required: not derived (an optional need never is)
    assert "normal" not in read_aovs(path, roles=["depth", "normal"]).meta.roles


def test_half_depth_smoothing_restores_the_slope(tmp_path):
    """Half floats keep ~3 digits: unsmoothed, the sphere's normals come out in terraces."""
    from npr_comp.ops.depth import canonical_depth
    from npr_comp.ops.derive import normals_from_depth

    path, truth = _depth_only(tmp_path, "half")
    img = read_aovs(path, roles=["depth", "normal"], derive=["normal"])
    t = np.dstack([truth[c] for c in ("N.X", "N.Y", "N.Z")])
    inner = np.isfinite(truth["Z"]) & (np.hypot(*np.mgrid[-60:60, -80:80]) < 30)
    raw = normals_from_depth(canonical_depth(read_aovs(path, roles=["depth"])["Z"]))
    assert np.median(_angle_error(img.role_stack("normal", 3), t, inner)) < 0.5 * np.median(_angle_error(raw, t, inner))


def test_regions_from_depth_and_alpha(tmp_path):
    spheres = (((-1.2, 0.0, -6.0), 1.0, 1, (0.8, 0.3, 0.2)), ((1.4, 0.0, -8.0), 1.2, 2, (0.2, 0.3, 0.8)))
    planes, _ = sphere_scene(80, 120, spheres=spheres)
    write_exr(tmp_path / "r.exr", {k: planes[k] for k in ("R", "G", "B", "A", "Z")}, pixel_type={"Z": "float"})
    img = read_aovs(tmp_path / "r.exr", roles=["id"], derive=["id"])
    ids = img[ID_CHANNEL]
    assert "regions of depth" in img.meta.derived["id"] and "(2 found)" in img.meta.derived["id"]
    truth = planes["id"]
    for k in (1, 2):  # each sphere is one region (the boundary pixels aside)
        got = np.unique(ids[truth == k])
        assert len(got[got > 0]) == 1
    assert (ids[truth == 0] == 0).all()


def test_depth_beyond_a_real_alpha_is_background(tmp_path):
    h, w = 60, 80
    yy, xx = np.mgrid[:h, :w] + 0.5
    d = np.hypot(yy - 30, xx - 40)
    alpha = np.clip(14.5 - d, 0, 1).astype(np.float32)  # a soft disk of radius ~14
    z = np.where(d < 22, 5.0, 0.0).astype(np.float32)  # depth padded 8 px beyond it, background 0
    write_exr(tmp_path / "c.exr", {"R": alpha, "G": alpha, "B": alpha, "A": alpha, "Z": z}, pixel_type="float")
    img = read_aovs(tmp_path / "c.exr", roles=["depth"], depth_coverage=True)
    assert img.names == ("Z",)  # the alpha was read for the mask, not returned
    assert ((img["Z"] > 0) == (alpha >= 0.5)).all() and (img["Z"][alpha < 0.5] == 0).all()  # the file's 0
    assert img.meta.derived["depth"].startswith("masked by the beauty's alpha")
    kept = read_aovs(tmp_path / "c.exr", roles=["depth"])  # the library reads as stored by default
    assert np.array_equal(kept["Z"], z) and "depth" not in kept.meta.derived
    opaque = tmp_path / "o.exr"
    write_exr(opaque, {"R": alpha, "G": alpha, "B": alpha, "A": np.ones_like(alpha), "Z": z}, pixel_type="float")
    assert np.array_equal(read_aovs(opaque, roles=["depth"], depth_coverage=True)["Z"], z)  # opaque: nothing to mask
    # the Read node masks for looks, not for a passthrough of every channel (Read -> Write all)
    from npr_comp.graph import Graph as G

    def graph(source: str, channels: list[str]) -> G:
        nodes = {"r": {"op": "Read", "params": {"file": str(tmp_path / "c.exr")}},
                 "o": {"op": "DepthEdges", "inputs": {"aovs": "r"}},
                 "w": {"op": "Write", "inputs": {"image": source},
                       "params": {"file": str(tmp_path / "w.exr"), "channels": channels, "pixel_type": "float"}}}
        return G.from_dict({"version": 1, "nodes": nodes, "outputs": {"m": "w"}})

    Evaluator(graph("o", ["edges.depth"])).evaluate()  # DepthEdges interprets the depth: masked first
    e = read_exr(tmp_path / "w.exr")["edges.depth"] > 0.5
    assert e.any() and np.abs(d[e] - 14).max() < 1.5  # the edge is on the visible edge (radius ~14), not at 22
    Evaluator(graph("r", ["all"])).evaluate()  # a passthrough of every channel    assert np.array_equal(read_aovs(tmp_path / "w.exr", roles=["depth"])["Z"], z)  # written as stored


def test_the_plan_tells_required_from_optional_needs():
    doc = {"version": 1, "nodes": {
        "read": {"op": "Read", "params": {"file": "x.exr"}},
        "o": {"op": "Outline", "inputs": {"image": "read"}},  # normals and ids optional
        "c": {"op": "Spawn", "inputs": {"image": "o"}},  # normals required, through Outline's passthrough
        "w": {"op": "Write", "inputs": {"image": "c"}, "params": {"file": "o.png"}}}, "outputs": {"m": "w"}}
    need = make_plan(Graph.from_dict(doc)).source_needs["read"]
    assert "normal" in need["required"] and "id" not in need["required"] and "id" in need["roles"]
    doc["nodes"]["c"]["disable"] = True
    assert make_plan(Graph.from_dict(doc)).source_needs["read"]["required"] == set()


def test_info_and_the_run_log_name_what_was_derived(tmp_path, capsys):
    text = describe(str(BLENDER).replace("####", "0001"))
    assert "camera: none in the header; recovered from the position pass (DLT" in text and "rms" in text
    path, _ = _depth_only(tmp_path, "float")
    assert "derived when a node requires it: normal from depth; id from depth and alpha" in describe(path)
    rc = main(["run", str(ROOT / "graphs" / "spawn.json"), "--input", str(path), "--output",
               str(tmp_path / "s.png"), "-q"])
    err = capsys.readouterr().err
    assert rc == 0 and "derived what the file lacks: normal from depth" in err, err
    assert err.count("derived what the file lacks") == 1


def test_shadow_matte_from_the_shading_matches_cycles_shadow_pass(tmp_path):
    """The Blender fixture has Cycles' own Shadow pass: hide it, derive the matte from beauty / albedo under the
    fitted sun, and compare (the README gives the sun: towards (-0.709, -0.497, 0.5), world space)."""
    src = str(BLENDER).replace("####", "0001")
    full = read_aovs(src)
    keep = {c: full[c] for c in full.names if ".Shadow." not in c}
    write_exr(tmp_path / "s.0001.exr", keep, pixel_type="float")
    img = read_aovs(tmp_path / "s.0001.exr", roles=["shadow", "normal"], derive=["shadow", "camera"])
    assert img.meta.roles["shadow"] == ("shadow.derived",) and "fitted to the shading" in img.meta.derived["shadow"]
    import json

    light = json.loads(img.meta.attributes["npr:lights"])[0]
    sun = np.array([-0.709, -0.497, 0.5]) / np.linalg.norm([-0.709, -0.497, 0.5])
    assert light["name"] == "derived" and np.degrees(np.arccos(np.dot(light["direction_world"], sun))) < 5
    truth = full["ViewLayer.Shadow.R"]
    n = full.role_stack("normal", 3)
    lit_side = (n @ sun > 0.15) & (full["ViewLayer.IndexOB.X"] > 0)
    agree = ((img["shadow.derived"] > 0.5) == (truth > 0.5))[lit_side].mean()
    assert agree > 0.95, agree
    # a render with its own shadow pass keeps it (never derived over it)
    own = read_aovs(src, roles=["shadow"], derive=["shadow"])
    assert own.meta.roles["shadow"] == ("ViewLayer.Shadow.R",) and "shadow" not in own.meta.derived
