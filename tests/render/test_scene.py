"""Scene documents: validation errors that name the key, keyframes, transforms, meshes, morphs."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import trimesh

from npr_comp.errors import InputError, NprError, ParamError
from npr_comp.render.scene import Scene, SceneError, animate, load_scene, transform_matrix

BASE = {"version": 1, "camera": {"position": [0, 0, 5], "look_at": [0, 0, 0]},
        "objects": [{"id": 1, "primitive": {"type": "sphere"}}]}


def problems(doc, **kw) -> list[str]:
    with pytest.raises(SceneError) as e:
        Scene.from_dict(doc, **kw)
    assert isinstance(e.value, ParamError) and isinstance(e.value, NprError)
    return e.value.problems


def with_(**changes):
    d = json.loads(json.dumps(BASE))
    d.update(changes)
    return d


@pytest.mark.parametrize("doc, key", [
    (with_(objects=[{"id": 0, "primitive": {"type": "sphere"}}]), "objects[0].id"),
    (with_(objects=[{"id": 1, "primitive": {"type": "sphere", "radius": -1}}]), "objects[0].primitive.radius"),
    (with_(objects=[{"id": 1, "primitive": {"type": "spher"}}]), "objects[0].primitive.type"),
    (with_(objects=[{"id": 1}]), "objects[0]: give exactly one of 'mesh' or 'primitive'"),
    (with_(objects=[{"id": 1, "mesh": "a.obj", "primitive": {"type": "box"}}]), "objects[0]: give exactly one"),
    (with_(objects=[{"id": 1, "primitive": {"type": "box"}, "colour": [1, 0, 0]}]), "did you mean 'albedo'?"),
    (with_(camera={"positon": [0, 0, 1]}), "camera: unknown key 'positon' (did you mean 'position'?)"),
    (with_(lights=[{"type": "directional"}]), "lights[0]: 'direction' is required"),
    (with_(lights=[{"type": "spot", "position": [0, 1, 0]}]), "lights[0]: 'direction' is required"),
    (with_(lights=[{"name": "key light", "type": "point", "position": [0, 1, 0]}]), "lights[0].name"),
    (with_(version=2), "version"),
    (with_(size=[0, 10]), "size[0]"),
])
def test_schema_errors_name_the_key(doc, key):
    assert any(key in p for p in problems(doc)), problems(doc)


@pytest.mark.parametrize("doc, key", [
    (with_(objects=[{"id": 3, "primitive": {"type": "sphere"}}, {"id": 3, "primitive": {"type": "box"}}]),
     "objects[1].id: 3 is already used by objects[0]"),
    (with_(lights=[{"type": "directional", "direction": [0, -1, 0]}, {"name": "sun", "type": "point", "position": [0, 1, 0]}]),
     "lights[1].name: 'sun' is already used"),
    (with_(objects=[{"id": 1, "primitive": {"type": "torus", "radius": 2}}]), "objects[0].primitive.radius: not a parameter of a torus"),
    (with_(objects=[{"id": 1, "primitive": {"type": "capsule", "radius": 1, "height": 1}}]), "objects[0].primitive.height"),
    (with_(camera={"type": "orthographic", "yfov": 30, "position": [0, 0, 1]}), "camera.yfov"),
    (with_(camera={"yfov": 200, "position": [0, 0, 1]}), "camera.yfov: 200"),
    (with_(camera={"position": [0, 0, 1], "znear": 10, "zfar": 1}), "camera.znear"),
    (with_(camera={"look_at": [0, 0, 0]}), "camera.look_at: needs camera.position"),
    (with_(objects=[{"id": 1, "primitive": {"type": "box"}, "albedo": {"keys": [[1, [1, 0, 0]], [1, [0, 1, 0]]]}}]),
     "objects[0].albedo.keys[1]: frame 1"),
    (with_(objects=[{"id": 1, "primitive": {"type": "box"}, "transform": {"translate": {"keys": [[1, 5]]}}}]),
     "objects[0].transform.translate.keys[0]: value 5 must be a list of 3 numbers"),
    (with_(lights=[{"type": "directional", "direction": [0, 0, 0]}]), "lights[0].direction"),
    (with_(frames="1-x"), "frames: "),
])
def test_meaning_errors_name_the_key(doc, key):
    assert any(key in p for p in problems(doc)), problems(doc)


def test_every_problem_is_reported_at_once():
    doc = with_(objects=[{"id": 0, "primitive": {"type": "sphere", "radius": 0}}], camera={"yfov": "wide"})
    ps = problems(doc)
    assert len(ps) >= 3
    with pytest.raises(SceneError, match=r"invalid scene \(\d+ problems\)"):
        Scene.from_dict(doc)


def test_file_errors(tmp_path):
    with pytest.raises(InputError, match="no such scene file"):
        load_scene(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text('{"version": 1,\n "camera": }')
    with pytest.raises(InputError, match="not valid JSON: .* line 2"):
        load_scene(bad)
    p = tmp_path / "s.json"
    p.write_text(json.dumps(with_(objects=[{"id": 1, "mesh": "meshes/nothere.obj"}])))
    with pytest.raises(InputError, match=r"objects\[0\]\.mesh: mesh file .*nothere\.obj' does not exist"):
        load_scene(p)
    (tmp_path / "junk.obj").write_text("this is not a mesh\n")
    p.write_text(json.dumps(with_(objects=[{"id": 1, "mesh": "junk.obj"}])))
    with pytest.raises(InputError, match=r"objects\[0\]\.mesh"):
        load_scene(p)


def test_keyframes_interpolate_linearly_and_hold():
    k = {"keys": [[1, 0.0], [5, 8.0], [7, 8.0]]}
    assert [animate(k, f) for f in (-3, 1, 2, 5, 6, 100)] == [0.0, 0.0, 2.0, 8.0, 8.0, 8.0]
    assert animate({"keys": [[2, [0, 0, 0]], [4, [2, 4, 6]]]}, 3) == [1.0, 2.0, 3.0]
    assert animate([1, 2, 3], 9) == [1, 2, 3]


def test_transform_order_translate_rotate_scale():
    m = transform_matrix({"translate": [1, 2, 3], "rotate": [0, 90, 0], "scale": 2}, None)
    p = m @ [1, 0, 0, 1]  # scale -> (2,0,0), rotate 90 about Y -> (0,0,-2), translate
    assert np.allclose(p[:3], [1, 2, 1])
    assert np.allclose(transform_matrix({"matrix": np.eye(4).tolist()}, 1), np.eye(4))


def test_animated_objects_camera_and_lights():
    doc = with_(
        camera={"orbit": {"target": [0, 0, 0], "distance": 5, "azimuth": {"keys": [[1, 0], [3, 90]]}, "elevation": 0}},
        lights=[{"type": "directional", "direction": {"keys": [[1, [0, -1, 0]], [3, [1, 0, 0]]]}}],
        objects=[{"id": 1, "primitive": {"type": "box"}, "transform": {"translate": {"keys": [[1, [0, 0, 0]], [3, [4, 0, 0]]]}}}],
    )
    sc = Scene.from_dict(doc)
    s1, s2, s3 = sc.at(1), sc.at(2), sc.at(3)
    assert np.allclose(s1.camera.pose[:3, 3], [0, 0, 5]) and np.allclose(s3.camera.pose[:3, 3], [5, 0, 0])
    assert np.allclose(s2.camera.pose[:3, 3], [5 * math.sin(math.pi / 4), 0, 5 * math.cos(math.pi / 4)])
    assert np.allclose(s2.objects[0].model[:3, 3], [2, 0, 0])
    assert np.allclose(s2.lights[0].direction, np.array([0.5, -0.5, 0]) / math.sqrt(0.5))
    assert sc.light_names == ["sun"]


def test_primitives_are_y_up_and_closed():
    for prim, top in [({"type": "cylinder", "radius": 0.5, "height": 2}, 1.0), ({"type": "cone", "height": 1.4}, 0.7),
                      ({"type": "capsule", "radius": 0.5, "height": 3}, 1.5), ({"type": "box", "size": [1, 2, 3]}, 1.0),
                      ({"type": "torus", "major_radius": 1, "minor_radius": 0.25}, 0.25), ({"type": "plane", "size": 4}, 0.0),
                      ({"type": "sphere", "radius": 2, "subdivisions": 3}, 2.0)]:
        sc = Scene.from_dict(with_(objects=[{"id": 1, "primitive": prim}]))
        g = sc.geometry(0, 1)
        assert g.bounds[1, 1] == pytest.approx(top, abs=1e-6), prim
        assert np.allclose(np.linalg.norm(g.normals, axis=1), 1, atol=1e-5)
        # counter-clockwise outward faces: the face normal agrees with the shading normals
        v = g.positions[g.faces]
        fn = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        assert np.all(np.einsum("ij,ij->i", fn, g.normals[g.faces].mean(1)) > 0), prim


def test_mesh_files_relative_paths_and_fingerprint(tmp_path):
    (tmp_path / "meshes").mkdir()
    box = trimesh.creation.box()
    for ext in ("obj", "ply", "stl", "glb"):
        box.export(tmp_path / "meshes" / f"box.{ext}")
    objs = [{"id": i + 1, "mesh": f"meshes/box.{ext}"} for i, ext in enumerate(("obj", "ply", "stl", "glb"))]
    p = tmp_path / "scene.json"
    p.write_text(json.dumps(with_(objects=objs)))
    sc = load_scene(p)
    for i in range(4):
        g = sc.geometry(i, 1)
        assert np.allclose(g.bounds, [[-0.5] * 3, [0.5] * 3])
    fp = sc.fingerprint()
    assert [f[0] for f in fp] == [str(p)] + [str(tmp_path / "meshes" / f"box.{e}") for e in ("obj", "ply", "stl", "glb")]
    (tmp_path / "meshes" / "box.stl").write_bytes((tmp_path / "meshes" / "box.stl").read_bytes() + b"\0")
    assert sc.fingerprint() != fp


def test_morph_interpolates_vertices_of_equal_topology(tmp_path):
    a = trimesh.creation.box(extents=[1, 1, 1])
    b = trimesh.Trimesh(a.vertices * [3, 1, 1], a.faces, process=False)
    a.export(tmp_path / "a.obj")
    b.export(tmp_path / "b.obj")
    doc = with_(objects=[{"id": 1, "mesh": "a.obj", "morph": {"mesh": "b.obj", "weight": {"keys": [[1, 0], [3, 1]]}}}])
    sc = Scene.from_dict(doc, base_dir=tmp_path)
    widths = [float(np.ptp(sc.at(f).objects[0].geometry.positions[:, 0])) for f in (1, 2, 3)]
    assert widths == pytest.approx([1.0, 2.0, 3.0])
    c = trimesh.creation.icosphere(1)
    c.export(tmp_path / "c.obj")
    doc["objects"][0]["morph"]["mesh"] = "c.obj"
    with pytest.raises(SceneError, match=r"objects\[0\]\.morph\.mesh: .*equal topology"):
        Scene.from_dict(doc, base_dir=tmp_path)
