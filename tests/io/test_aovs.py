"""Tests of npr_comp.io.aovs: read_aovs (patterns, roles, metadata policies) and describe."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from npr_comp.camera import camera_attributes, look_at, perspective_to_ndc, pixel_rays
from npr_comp.errors import ChannelError, InputError, ParamError, SequenceError
from npr_comp.image import Camera, Image
from npr_comp.io import aovs as aovs_mod
from npr_comp.io.aovs import describe, read_aovs, resolve_path
from npr_comp.io.exr import write_exr
from npr_comp.io.images import write_image

BLENDER = Path(__file__).resolve().parents[1] / "data" / "blender"


def _basic(path, h=4, w=5, **attrs):
    z = np.arange(h * w, dtype=np.float32).reshape(h, w) + 1
    chans = {
        "R": np.full((h, w), 0.1), "G": np.full((h, w), 0.2), "B": np.full((h, w), 0.3), "A": np.ones((h, w)),
        "Z": z, "N.X": np.zeros((h, w)), "N.Y": np.zeros((h, w)), "N.Z": np.ones((h, w)),
        "id": np.full((h, w), 3.0), "extra": np.full((h, w), 9.0),
    }
    write_exr(path, chans, pixel_type={"Z": "float", "id": "uint"}, attributes=attrs or None)
    return chans


# ---------------------------------------------------------------------------
# paths and frames
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("pattern", ["shot.####.exr", "shot.%04d.exr", "shot.@@@@.exr", "shot.$F4.exr"])
def test_frame_patterns(tmp_path, pattern):
    _basic(tmp_path / "shot.0007.exr")
    img = read_aovs(tmp_path / pattern, 7)
    assert isinstance(img, Image)
    assert img.meta.frame == 7 and img.meta.source == str(tmp_path / "shot.0007.exr")
    with pytest.raises(InputError, match="shot.0008.exr: no such file"):
        read_aovs(tmp_path / pattern, 8)


def test_pattern_without_frame_and_plain_paths(tmp_path):
    with pytest.raises(SequenceError, match="frame pattern"):
        read_aovs(tmp_path / "shot.####.exr")
    p = tmp_path / "still.exr"
    _basic(p)
    assert read_aovs(p, 12).meta.frame == 12  # a still: the frame is only recorded
    assert resolve_path(p, 3) == str(p)


# ---------------------------------------------------------------------------
# channel selection
# ---------------------------------------------------------------------------
def test_reads_everything_by_default_with_roles(tmp_path):
    p = tmp_path / "a.exr"
    chans = _basic(p)
    img = read_aovs(p)
    assert set(img.names) == set(chans)
    assert dict(img.meta.roles) == {
        "beauty": ("R", "G", "B", "A"), "depth": ("Z",), "normal": ("N.X", "N.Y", "N.Z"), "id": ("id",)}
    np.testing.assert_array_equal(img["Z"], chans["Z"])
    assert img.role_plane("id")[0, 0] == 3.0


def test_reads_only_requested_roles_and_channels(tmp_path, monkeypatch):
    p = tmp_path / "a.exr"
    _basic(p)
    seen = []
    real = aovs_mod.read_exr
    monkeypatch.setattr(aovs_mod, "read_exr", lambda *a, **k: seen.append(list(k["channels"])) or real(*a, **k))
    img = read_aovs(p, roles=["depth", "normal", "position"], channels=["extra"])
    assert seen == [["Z", "N.X", "N.Y", "N.Z", "extra"]]
    assert img.names == ("Z", "N.X", "N.Y", "N.Z", "extra")
    seen.clear()  # with depth_coverage (the Read node's) the beauty's alpha is read beside depth, not returned
    img = read_aovs(p, roles=["depth", "normal", "position"], channels=["extra"], depth_coverage=True)
    assert seen == [["Z", "N.X", "N.Y", "N.Z", "extra", "A"]]
    assert img.names == ("Z", "N.X", "N.Y", "N.Z", "extra")
    assert dict(img.meta.roles) == {"depth": ("Z",), "normal": ("N.X", "N.Y", "N.Z")}
    img = read_aovs(p, channels=["N.X"])
    assert img.names == ("N.X",) and dict(img.meta.roles) == {}  # a partial role is not a role
    img = read_aovs(p, require=["id"], roles=[])
    assert img.names == ("id",)


def test_require_and_bad_roles(tmp_path):
    p = tmp_path / "a.exr"
    _basic(p)
    with pytest.raises(ChannelError, match=r"no 'shadow' AOV: render the shadow pass \(Blender: .*Arnold: the "
                                           r"shadow_matte AOV; Nuke: .*; channels present: A, B, G, N.X"):
        read_aovs(p, require=["depth", "shadow"])
    with pytest.raises(ParamError, match="unknown AOV role 'zdepth'"):
        read_aovs(p, roles=["zdepth"])
    with pytest.raises(ParamError, match="unknown AOV role"):
        read_aovs(p, require=["colour"])
    with pytest.raises(ChannelError, match="no channel 'nope'"):
        read_aovs(p, channels=["nope"])


def test_aov_overrides(tmp_path):
    p = tmp_path / "a.exr"
    _basic(p)
    img = read_aovs(p, roles=["depth"], aovs={"depth": "extra"})
    assert img.names == ("extra",) and img.meta.roles["depth"] == ("extra",)
    with pytest.raises(ChannelError, match="AOV override"):
        read_aovs(p, aovs={"depth": "missing"})


# ---------------------------------------------------------------------------
# metadata
# ---------------------------------------------------------------------------
@pytest.mark.parametrize(("value", "stored"), [("auto", "auto"), ("zero", "zero"), ("INF", "inf"), ("far", "far"), ("1e5", "1e5")])
def test_depth_background_recorded(tmp_path, value, stored):
    p = tmp_path / "a.exr"
    _basic(p)
    assert read_aovs(p, roles=["depth"], depth_background=value).meta.depth_background == stored


@pytest.mark.parametrize("value", ["sky", "-1", "nan", ""])
def test_depth_background_invalid(tmp_path, value):
    p = tmp_path / "a.exr"
    _basic(p)
    with pytest.raises(ParamError, match="depth background"):
        read_aovs(p, depth_background=value)


def test_metadata_fields(tmp_path):
    p = tmp_path / "a.exr"
    _basic(p, owner="me", pixelAspectRatio=2.0)
    img = read_aovs(p, roles=["depth"], fill=-1.0)
    m = img.meta
    assert m.camera is None and m.display_origin == (0, 0) and m.pixel_aspect == 2.0
    assert m.attributes["owner"] == "me" and m.view is None
    with pytest.raises(ParamError, match="normal_space"):
        read_aovs(p, normal_space="tangent")


def _sphere_file(path, world_normals: bool, declare: str | None = None, h=48, w=64):
    """A unit sphere at the origin seen by a camera on +x; normals in camera or world space."""
    yfov = math.radians(40)
    c = look_at((6.0, 1.0, 0.5), (0.0, 0.0, 0.0))
    cam = Camera(world_to_camera=c, world_to_ndc=perspective_to_ndc(yfov, w / h) @ c, yfov=yfov)
    d = pixel_rays((h, w), cam).astype(np.float64)
    centre = (c @ [0, 0, 0, 1])[:3]
    b = d @ centre
    disc = b * b - (centre @ centre - 1.0)
    hit = disc > 0
    t = np.where(hit, b - np.sqrt(np.where(hit, disc, 0)), np.inf)
    n_cam = np.where(hit[..., None], d * t[..., None] - centre, 0.0)
    n = n_cam @ c[:3, :3] if world_normals else n_cam  # R^T n for world space
    attrs = camera_attributes(cam)
    if declare:
        attrs["npr:normalSpace"] = declare
    write_exr(path, {"N.X": n[..., 0], "N.Y": n[..., 1], "N.Z": n[..., 2], "Z": np.where(hit, t * -d[..., 2], 0)},
              pixel_type="float", attributes=attrs)
    assert hit.mean() > 0.1


def test_normal_space_auto_by_facing_vote(tmp_path):
    _sphere_file(tmp_path / "cam.exr", world_normals=False)
    _sphere_file(tmp_path / "world.exr", world_normals=True)
    assert read_aovs(tmp_path / "cam.exr").meta.normal_space == "camera"
    assert read_aovs(tmp_path / "world.exr").meta.normal_space == "world"
    img = read_aovs(tmp_path / "world.exr", roles=["depth"])  # normals not read: no vote
    assert img.meta.normal_space == "camera"
    assert read_aovs(tmp_path / "world.exr", normal_space="unknown").meta.normal_space == "unknown"


def test_normal_space_header_wins(tmp_path):
    _sphere_file(tmp_path / "a.exr", world_normals=True, declare="camera")
    assert read_aovs(tmp_path / "a.exr").meta.normal_space == "camera"


def test_normal_space_without_camera_is_camera(tmp_path):
    p = tmp_path / "a.exr"
    _basic(p)
    assert read_aovs(p).meta.normal_space == "camera"


def test_camera_read_from_header(tmp_path):
    _sphere_file(tmp_path / "a.exr", world_normals=False)
    cam = read_aovs(tmp_path / "a.exr", roles=["depth"]).meta.camera
    assert cam is not None and cam.projection == "perspective"
    assert cam.yfov == pytest.approx(math.radians(40), rel=1e-5)
    np.testing.assert_allclose(cam.world_to_camera, look_at((6.0, 1.0, 0.5), (0, 0, 0)), atol=1e-5)


# ---------------------------------------------------------------------------
# other sources
# ---------------------------------------------------------------------------
def test_png_is_beauty(tmp_path):
    p = tmp_path / "plate.png"
    write_image(p, np.full((3, 4, 4), 0.5))
    img = read_aovs(p)
    assert img.names == ("R", "G", "B", "A") and img.meta.roles["beauty"] == ("R", "G", "B", "A")
    assert img["A"][0, 0] == pytest.approx(0.5, abs=1e-2)
    with pytest.raises(ChannelError, match="no 'depth' AOV"):
        read_aovs(p, require=["depth"])
    grey = tmp_path / "grey.tif"
    write_image(grey, np.full((3, 4), 0.25))
    img = read_aovs(grey, roles=["beauty"])
    assert img.names == ("R", "G", "B") and img["R"][0, 0] == pytest.approx(0.25, abs=1e-3)


def test_exr_without_extension_and_unsupported_files(tmp_path):
    p = tmp_path / "render.exr"
    _basic(p)
    q = tmp_path / "render_no_ext"
    shutil.copy(p, q)
    assert "Z" in read_aovs(q, roles=["depth"])
    txt = tmp_path / "notes.txt"
    txt.write_text("hello")
    with pytest.raises(InputError, match="unsupported file type"):
        read_aovs(txt)


def test_damaged_exr_is_input_error(shared_data):
    with pytest.raises(InputError, match="cannot read EXR"):
        read_aovs(shared_data / "Damaged" / "memory_DOS_1")


def test_blender_fixture():
    p = BLENDER / "shot.####.exr"
    if not (BLENDER / "shot.0001.exr").exists():
        pytest.skip("Blender fixture absent")
    img = read_aovs(p, 1)
    roles = dict(img.meta.roles)
    assert roles["depth"] == ("ViewLayer.Depth.Z",)
    assert roles["normal"] == ("ViewLayer.Normal.X", "ViewLayer.Normal.Y", "ViewLayer.Normal.Z")
    assert set(roles) >= {"beauty", "position", "id", "albedo"}
    assert img.meta.normal_space == "world"  # Blender's Normal pass is world space
    assert img.shape == (90, 160)
    z = img.role_plane("depth")
    assert z.max() >= 1e9  # Blender's sky depth (1e10 in half is inf or 1e10)
    ids = img.role_plane("id")
    assert set(np.unique(ids)) <= {0.0, 1.0, 2.0, 3.0, 4.0}


def test_beachball_views(shared_data):
    mp = shared_data / "Beachball" / "multipart.####.exr"
    right = read_aovs(mp, 1, roles=["beauty", "depth"])
    left = read_aovs(mp, 1, roles=["beauty", "depth"], view="left")
    assert right.meta.view == "right" and left.meta.view == "left"
    assert right.shape == left.shape == (1556, 2048)
    assert right.meta.roles["beauty"] == ("R", "G", "B", "A") and right.meta.roles["depth"] == ("Z",)
    assert left.meta.attributes["pixelAspectRatio"] == 1.0 and "view" not in left.meta.attributes
    assert not np.array_equal(right["R"], left["R"])
    sp = read_aovs(shared_data / "Beachball" / "singlepart.0001.exr", roles=["depth"], view="left")
    np.testing.assert_array_equal(sp["Z"], left["Z"])
    assert "multiView" not in sp.meta.attributes
    with pytest.raises(InputError, match="views: right"):
        read_aovs(mp, 1, view="centre")


# ---------------------------------------------------------------------------
# describe
# ---------------------------------------------------------------------------
def test_describe_exr(tmp_path):
    _sphere_file(tmp_path / "a.exr", world_normals=False)
    text = describe(tmp_path / "a.exr")
    assert "parts: 1" in text
    assert "channels (4): N.X float, N.Y float, N.Z float, Z float" in text
    assert "roles: depth=Z; normal=N.X,N.Y,N.Z" in text
    assert "camera: perspective, yfov 40.000 deg" in text
    assert "eye (world): (6, 1, 0.5)" in text


def test_describe_beachball(shared_data):
    text = describe(shared_data / "Beachball" / "multipart.0001.exr")
    assert "parts: 10" in text
    assert "part 5: 'depth_right' view right scanline, zips, data (654,245)-(1530,1120) 877x876, display (0,0)-(2047,1555) 2048x1556" in text
    assert "views: right (hero), left" in text
    assert "roles [right]: beauty=R,G,B,A; depth=Z" in text
    assert "roles [left]: beauty=R,G,B,A; depth=Z" in text
    assert "camera: none" in text


def test_describe_png_and_missing(tmp_path):
    p = tmp_path / "a.png"
    write_image(p, np.zeros((2, 3, 3)))
    assert "size: 3x2, 3 channels" in describe(p)
    with pytest.raises(InputError, match="no such file"):
        describe(tmp_path / "nope.exr")
