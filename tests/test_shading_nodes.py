"""Shading, style and effect nodes (seed §3.2, §4.2.1, §4.3): passthrough, roles, lights, shadows, graphs."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from npr_comp.camera import camera_attributes, pixel_rays
from npr_comp.errors import ChannelError, NprError
from npr_comp.evaluate import Evaluator
from npr_comp.graph import load_graph
from npr_comp.image import Image
from npr_comp.io.aovs import read_aovs
from npr_comp.io.exr import write_exr
from npr_comp.io.images import read_image
from npr_comp.registry import Context, get
from npr_comp.testing import sphere_scene

ROOT = Path(__file__).resolve().parents[1]
MY_GRAPHS = ["toon", "spawn", "hellboy", "sin_city", "liquid", "smoke"]
NODES = ["CelShade", "Decaudin", "SpecularRamp", "Spawn", "Hellboy", "SinCity", "Liquid", "Smoke"]
LIGHT = (0.4, 0.6, 0.7)
SPHERES = [((-0.6, 0.0, -6.0), 1.4, 1, (0.9, 0.35, 0.2)), ((1.8, -0.6, -8.0), 0.9, 2, (0.2, 0.5, 0.9))]


def scene_planes(h: int, w: int, shift: float = 0.0):
    spheres = [((c[0] + shift, c[1], c[2]), r, i, a) for c, r, i, a in SPHERES]
    p, cam = sphere_scene(h, w, spheres=spheres, light=LIGHT, ground=True)
    alb = {1: spheres[0][3], 2: spheres[1][3], 100: (0.7, 0.7, 0.65)}
    for k, ch in enumerate("RGB"):
        a = np.zeros((h, w), np.float32)
        for i, col in alb.items():
            a[p["id"] == i] = col[k]
        p[f"albedo.{ch}"] = a
    d = pixel_rays((h, w), cam).astype(np.float64)
    back = np.array(p["Z"], np.float64)
    for c, r, oid, _ in spheres:  # farthest back face of each sphere
        c = np.asarray(c, float)
        b = d @ c
        t2 = b + np.sqrt(np.maximum(b * b - (c @ c - r * r), 0))
        back[p["id"] == oid] = (t2 * -d[..., 2])[p["id"] == oid]
    p["backZ"] = back.astype(np.float32)
    return p, cam


def header(cam, *, lights: bool = True):
    attrs = dict(camera_attributes(cam))
    attrs["npr:normalSpace"] = "camera"
    if lights:
        lv = np.asarray(LIGHT) / np.linalg.norm(LIGHT)
        attrs["npr:lights"] = json.dumps([{"name": "sun", "type": "directional", "direction_camera": lv.tolist()}])
        attrs["npr:foregroundIds"] = json.dumps([1, 2])
    return attrs


def write_shot(folder: Path, frames=(1,), h=54, w=96, drop=(), lights=True) -> str:
    folder.mkdir(parents=True, exist_ok=True)
    for f in frames:
        p, cam = scene_planes(h, w, shift=0.1 * f)
        for k in drop:
            for n in [n for n in p if n == k or n.startswith(k + ".")]:
                del p[n]
        write_exr(folder / f"shot.{f:04d}.exr", p, pixel_type="float", attributes=header(cam, lights=lights))
    return str(folder / "shot.####.exr")


@pytest.fixture(scope="module")
def shot(tmp_path_factory) -> Image:
    folder = tmp_path_factory.mktemp("shading")
    write_shot(folder)
    return read_aovs(str(folder / "shot.0001.exr"))


def run(op: str, img: Image | None, **params):
    nt = get(op)
    return nt.fn(Context(node=op.lower(), op=op, frame=1), img, **nt.resolve_params(params))


def rgb(img: Image) -> np.ndarray:
    return img.stack(["R", "G", "B"])


@pytest.mark.parametrize("op", NODES)
def test_nodes_write_rgba_and_pass_the_aovs_through(shot, op):
    out = run(op, shot)
    assert out.meta.roles["beauty"] == ("R", "G", "B", "A")
    for role in ("depth", "normal", "id", "shadow"):
        assert out.meta.roles[role] == shot.meta.roles[role]  # Outline downstream still finds them
    assert np.array_equal(out["Z"], shot["Z"])
    rgba = out.stack(["R", "G", "B", "A"])
    assert np.isfinite(rgba).all() and rgba.std() > 0.01
    assert get(op).produces[0] == "beauty"


def test_cel_shade_bands_follow_the_header_light_and_the_knob(shot):
    a = run("CelShade", shot, filter="nearest")
    b = run("CelShade", shot, filter="nearest", light_direction=list(LIGHT))
    assert np.array_equal(rgb(a), rgb(b))
    c = run("CelShade", shot, filter="nearest", light_direction=[-0.4, 0.6, 0.7])
    assert not np.array_equal(rgb(a), rgb(c))
    # the camera is the identity: world-space knob equals camera-space knob
    d = run("CelShade", shot, filter="nearest", light_direction=list(LIGHT), light_space="world")
    assert np.array_equal(rgb(a), rgb(d))


def test_cel_shade_band_values_match_eq4_times_albedo(shot):
    out = run("CelShade", shot, filter="nearest", thresholds=[0.5], shadows=False, ambient_global=0.1,
              ambient=0.2, diffuse=0.7)
    n = shot.stack(["N.X", "N.Y", "N.Z"])
    u = n @ (np.asarray(LIGHT) / np.linalg.norm(LIGHT))
    surf = np.isfinite(shot["Z"])
    alb = shot.stack(["albedo.R", "albedo.G", "albedo.B"])
    expect = np.where((u >= 0.5)[..., None], 1.0, 0.3) * alb
    ok = surf & (np.abs(u - 0.5) > 1e-4)
    assert np.allclose(rgb(out)[ok], expect[ok], atol=1e-5)
    assert np.array_equal(out["A"][~surf], shot["A"][~surf]) and (out["A"][surf] == 1).all()
    assert np.allclose(rgb(out)[~surf], rgb(shot)[~surf])  # background: the input beauty shows


def test_shadow_consumers_read_the_shadow_role(shot):
    """A StylizedShadow upstream rewrites shadow.<light>; the shading must follow that channel."""
    base = run("CelShade", shot, filter="nearest")
    dark = shot.with_channels({"shadow.sun": np.zeros(shot.shape, np.float32)})
    out = run("CelShade", dark, filter="nearest")
    surf = np.isfinite(shot["Z"])
    assert rgb(out)[surf].mean() < rgb(base)[surf].mean()
    two = shot.with_channels({"shadow.key": np.zeros(shot.shape, np.float32)},
                             roles={"shadow": ("shadow.sun", "shadow.key")})
    assert np.array_equal(rgb(run("CelShade", two, filter="nearest")), rgb(base))  # header's first light: sun
    with pytest.raises(ChannelError, match="no light 'key'"):  # 'key' is not in the header's lights
        run("CelShade", two, filter="nearest", light="key")
    keyed = run("CelShade", two, filter="nearest", light="key", light_direction=list(LIGHT))
    assert np.allclose(rgb(keyed), rgb(out))  # the knob direction, the shadow.key matte
    off = run("CelShade", dark, filter="nearest", shadows=False)
    assert np.array_equal(rgb(off), rgb(run("CelShade", shot, filter="nearest", shadows=False)))


def test_luminance_bands_without_normals(shot):
    beauty_only = shot.select(["R", "G", "B", "A"])
    out = run("CelShade", beauty_only, thresholds=[0.2, 0.4], filter="nearest")
    y_out = rgb(out) @ np.array([0.2126, 0.7152, 0.0722])
    surf = shot["A"] > 0
    assert np.unique(np.round(y_out[surf], 4)).tolist() == [0.1, 0.3, 0.7]  # the three bands' middles
    with pytest.raises(ChannelError, match="no 'normal' AOV"):
        run("CelShade", beauty_only, source="normal")


def test_nan_and_zero_normals_give_defined_output(shot):
    n = shot["N.X"].copy()
    n[10:14, 20:30] = np.nan
    z = shot["N.Z"].copy()
    z[20:24, 40:50] = 0
    bad = shot.with_channels({"N.X": n, "N.Z": z, "N.Y": np.where(z == 0, 0, shot["N.Y"]).astype(np.float32)})
    for op in ("CelShade", "Decaudin", "SpecularRamp", "Spawn", "Hellboy", "SinCity", "Liquid"):
        out = run(op, bad)
        assert np.isfinite(out.stack(["R", "G", "B", "A"])).all(), op


@pytest.mark.parametrize("op, drop, role", [
    ("CelShade", ["N", "R", "G", "B", "A"], "normal"),
    ("Decaudin", ["N"], "normal"),
    ("SpecularRamp", ["N"], "normal"),
    ("Hellboy", ["N"], "normal"),
    ("SinCity", ["id"], "id"),
    ("Liquid", ["backZ"], "backdepth"),
])
def test_a_missing_role_is_named(tmp_path, op, drop, role):
    write_shot(tmp_path, drop=drop)
    img = read_aovs(str(tmp_path / "shot.0001.exr"))
    params = {"source": "normal"} if op == "CelShade" else {}
    with pytest.raises(ChannelError, match=f"no '{role}' AOV.*channels present"):
        run(op, img, **params)


def test_no_header_light_falls_back_with_a_warning(tmp_path, caplog):
    write_shot(tmp_path, lights=False)
    img = read_aovs(str(tmp_path / "shot.0001.exr"))
    out = run("CelShade", img)
    assert np.isfinite(rgb(out)).all()
    assert "no light_direction knob" in caplog.text


def test_decaudin_flat_colours_and_two_lights(shot):
    one = run("Decaudin", shot, shadow_tint=[0.5, 0.5, 0.5])
    ids = shot["id"]
    lit = (ids == 1) & (shot["shadow.sun"] > 0.5)
    n = shot.stack(["N.X", "N.Y", "N.Z"]) @ (np.asarray(LIGHT) / np.linalg.norm(LIGHT))
    front = lit & (n > 0)
    assert np.allclose(rgb(one)[front], (0.9, 0.35, 0.2), atol=1e-6)  # the flat albedo, no L·N gradient
    assert np.allclose(rgb(one)[(ids == 1) & (n < 0)], (0.45, 0.175, 0.1), atol=1e-6)  # backface shadowing
    by_id = run("Decaudin", shot, color_source="ids", id_colors={"1": [1, 0, 0]})
    assert np.allclose(rgb(by_id)[front], (1, 0, 0))
    two_l = [{"name": "sun", "direction_camera": list(np.asarray(LIGHT) / np.linalg.norm(LIGHT))},
             {"name": "fill", "direction_camera": [-0.7, 0.2, 0.68]}]
    img2 = shot.with_meta(attributes={**shot.meta.attributes, "npr:lights": json.dumps(two_l)})
    tones = rgb(run("Decaudin", img2, shadow_tint=[0.5, 0.5, 0.5]))[ids == 1][:, 0]
    assert len(np.unique(np.round(tones, 4))) == 3  # two lights merged: three tones


def test_specular_views(shot):
    exact = run("SpecularRamp", shot, filter="nearest")
    const = run("SpecularRamp", shot, filter="nearest", view="constant_corrected")
    surf = np.isfinite(shot["Z"])
    assert (exact["A"][surf] == 1).all() and (const["A"][surf] == 1).all()  # no holes when corrected
    assert np.mean(np.abs(rgb(exact) - rgb(const))[surf]) < 0.05


def test_specular_ramp_from_an_image(shot, tmp_path):
    from npr_comp.io.images import write_image

    tex = np.zeros((8, 8, 3), np.float32)
    tex[:, 4:] = 1.0  # specular >= 0.5: white
    tex[:, :4, 0] = 0.25
    write_image(str(tmp_path / "map.exr"), tex)
    out = run("SpecularRamp", shot, ramp_file=str(tmp_path / "map.exr"), material="none", filter="nearest")
    vals = np.unique(np.round(rgb(out)[np.isfinite(shot["Z"])][:, 0], 3))
    assert set(vals.tolist()) <= {0.25, 1.0}


def test_sin_city_foreground_from_header_or_knob(shot):
    a = run("SinCity", shot, mode="silhouette", stylistic_shadows=False)
    fg = np.isin(shot["id"], [1, 2])
    assert (rgb(a)[fg] == 0).all() and (rgb(a)[~fg] == 1).all()
    b = run("SinCity", shot, mode="silhouette", stylistic_shadows=False, foreground_ids=[2])
    assert (rgb(b)[shot["id"] == 1] == 1).all() and (rgb(b)[shot["id"] == 2] == 0).all()
    c = run("SinCity", shot, mode="silhouette")
    shadowed_ground = (shot["id"] == 100) & (shot["shadow.sun"] < 0.5)
    assert (rgb(c)[shadowed_ground] == 0).all()  # background shadow: white inverted to black


def test_liquid_colours(shot):
    out = run("Liquid", shot, outline_width=0, thin_threshold=0)
    v = -pixel_rays(shot.shape, shot.meta.camera)
    nv = np.sum(shot.stack(["N.X", "N.Y", "N.Z"]) * v, -1)
    liq = np.isin(shot["id"], [1, 2])
    body = liq & (nv >= 0.5 + 1e-4)
    near = liq & (nv < 0.5 - 1e-4)
    assert np.allclose(rgb(out)[body], (0.2, 0.45, 0.85)) and np.allclose(rgb(out)[near], (0.07, 0.2, 0.55))
    assert np.allclose(rgb(out)[shot["id"] == 100], rgb(shot)[shot["id"] == 100])  # not liquid: passthrough


def test_smoke_is_seeded_per_frame_and_occluded(shot):
    a = run("Smoke", shot, count=12, seed=3)
    b = run("Smoke", shot, count=12, seed=3)
    assert np.array_equal(rgb(a), rgb(b)) and a["smoke"].max() > 0.5
    nt = get("Smoke")
    c = nt.fn(Context(node="s", op="Smoke", frame=6), shot, **nt.resolve_params({"count": 12, "seed": 3}))
    assert not np.array_equal(rgb(a), rgb(c))
    wall = shot.with_channels({"Z": np.full(shot.shape, 0.5, np.float32)})
    assert run("Smoke", shot, count=12, seed=3, distance=5.0)["smoke"].max() > 0.5
    assert run("Smoke", wall, count=12, seed=3, distance=5.0)["smoke"].max() == 0  # all behind the scene
    alone = run("Smoke", None, count=12, seed=3, width=64, height=36)
    assert alone.shape == (36, 64) and alone["A"].max() > 0


def test_smoke_reads_packed_atlases(shot, tmp_path):
    from npr_comp.io.images import write_image
    from npr_comp.ops.effects import puff_textures

    nd, ca = puff_textures(32, 2, seed=1)
    write_image(str(tmp_path / "nd.exr"), np.concatenate(list(nd), axis=1))
    write_image(str(tmp_path / "ca.exr"), np.concatenate(list(ca), axis=1))
    out = run("Smoke", shot, count=8, variations=2, normal_texture=str(tmp_path / "nd.exr"),
              color_texture=str(tmp_path / "ca.exr"))
    assert out["smoke"].max() > 0.5
    with pytest.raises(NprError, match="both normal_texture and color_texture"):
        run("Smoke", shot, normal_texture=str(tmp_path / "nd.exr"))


@pytest.mark.parametrize("name", MY_GRAPHS)
def test_graph_runs_on_any_sequence_with_the_roles(tmp_path, name):
    pattern = write_shot(tmp_path / "aovs", frames=(1, 2))
    g = load_graph(ROOT / "graphs" / f"{name}.json")
    g.nodes["read"].params["file"] = pattern
    for w in g.nodes_of_op("Write"):
        g.nodes[w].params["file"] = str(tmp_path / "out" / f"{name}.####.png")
    ev = Evaluator(g)
    for f in (1, 2):
        ev.evaluate(frame=f)
    img = read_image(str(tmp_path / "out" / f"{name}.0002.png"))
    assert np.isfinite(img).all() and img.std() > 0.02


def test_sin_city_graph_uses_double_contours_and_mode_is_a_param():
    g = load_graph(ROOT / "graphs" / "sin_city.json")
    assert [g.nodes[n].op for n in g.nodes] == ["Read", "SinCity", "DoubleContour", "Write"]
    assert g.nodes["sincity"].params["mode"] in ("silhouette", "inverse_silhouette", "foreground_shaded", "shaded")


def test_toon_graph_is_the_main_job():
    g = load_graph(ROOT / "graphs" / "toon.json")
    assert [g.nodes[n].op for n in g.nodes] == ["Read", "CelShade", "Outline", "Write"]
    assert g.nodes["read"].params["file"] == "../example_aovs/shot.####.exr"
    assert g.nodes["write"].params["file"] == "../out/toon.####.png"
    assert math.isclose(len(g.nodes["cel"].params["thresholds"]) + 1, 3)
