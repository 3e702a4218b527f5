"""Build a small primitive scene and render it with Cycles as multilayer EXR.

Run headless with Blender (tested with Debian's Blender 3.4.1):

    blender -b -noaudio --factory-startup -P tests/data/blender/make_fixture.py -- \
        --out tests/data/blender --size 160x90 --frames 4 --samples 16

Writes DIR/shot.0001.exr .. DIR/shot.NNNN.exr (OpenEXR MultiLayer, colour depth
"Half", ZIP; Blender still stores the data passes Depth/Normal/Position/IndexOB
as 32-bit float) with the passes Combined, Depth (Z), Normal, Position, IndexOB, DiffCol and
Shadow.

Scene: ground plane, UV sphere (smooth), cube, cylinder; object pass_index
1, 2, 3, 4 in that order; a sun light with sharp shadows; a perspective camera
on a short turntable (parented to an empty at the origin) looking slightly down
so the upper part of the frame shows the world background (sky depth 1e10).
"""

import argparse
import math
import os
import sys

import bpy


def parse_args():
    argv = sys.argv
    argv = argv[argv.index("--") + 1:] if "--" in argv else []
    p = argparse.ArgumentParser(prog="make_fixture.py")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--size", default="160x90", help="WxH in pixels")
    p.add_argument("--frames", type=int, default=4)
    p.add_argument("--samples", type=int, default=16)
    p.add_argument("--codec", default="ZIP", help="EXR codec (ZIP, DWAA, PIZ, ...)")
    a = p.parse_args(argv)
    w, h = (int(v) for v in a.size.lower().split("x"))
    a.width, a.height = w, h
    return a


def clear_scene():
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj, do_unlink=True)
    for coll in (bpy.data.meshes, bpy.data.materials, bpy.data.lights,
                 bpy.data.cameras, bpy.data.worlds):
        for block in list(coll):
            coll.remove(block)


def make_material(name, rgb, roughness=0.6):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    bsdf = mat.node_tree.nodes.get("Principled BSDF")
    bsdf.inputs["Base Color"].default_value = (*rgb, 1.0)
    bsdf.inputs["Roughness"].default_value = roughness
    bsdf.inputs["Specular"].default_value = 0.3
    return mat


def add_object(kind, name, location, pass_index, rgb, smooth=False, **kw):
    op = {
        "plane": bpy.ops.mesh.primitive_plane_add,
        "sphere": bpy.ops.mesh.primitive_uv_sphere_add,
        "cube": bpy.ops.mesh.primitive_cube_add,
        "cylinder": bpy.ops.mesh.primitive_cylinder_add,
    }[kind]
    op(location=location, **kw)
    obj = bpy.context.active_object
    obj.name = name
    obj.pass_index = pass_index
    obj.data.materials.append(make_material(name + "_mat", rgb))
    if smooth:
        for poly in obj.data.polygons:
            poly.use_smooth = True
    return obj


def build_scene(args):
    scene = bpy.context.scene

    add_object("plane", "Ground", (0, 0, 0), 1, (0.55, 0.55, 0.50), size=30)
    add_object("sphere", "Sphere", (-2.4, 0.6, 1.0), 2, (0.80, 0.10, 0.08),
               smooth=True, radius=1.0, segments=48, ring_count=24)
    cube = add_object("cube", "Cube", (2.4, 1.2, 0.75), 3, (0.10, 0.35, 0.85),
                      size=1.5)
    cube.rotation_euler = (0, 0, math.radians(25))
    add_object("cylinder", "Cylinder", (0.0, -0.6, 0.9), 4, (0.15, 0.70, 0.20),
               radius=0.6, depth=1.8, vertices=48)

    # Sun: low-ish elevation so shadows are long and clearly visible.
    sun_data = bpy.data.lights.new("Sun", type="SUN")
    sun_data.energy = 3.0
    sun_data.angle = math.radians(0.5)
    sun = bpy.data.objects.new("Sun", sun_data)
    # Sun 30 degrees above the horizon, from the front-left of the camera, so
    # the visible sides of the objects are lit and long shadows fall to the
    # right and away from the camera, onto visible ground.
    sun.rotation_euler = (math.radians(60), 0, math.radians(-55))
    scene.collection.objects.link(sun)

    # World: plain sky colour (depth there is Blender's background value).
    world = bpy.data.worlds.new("World")
    world.use_nodes = True
    bg = world.node_tree.nodes.get("Background")
    bg.inputs["Color"].default_value = (0.35, 0.50, 0.80, 1.0)
    bg.inputs["Strength"].default_value = 0.4
    scene.world = world

    # Camera on a turntable: parent to an empty at the origin that rotates.
    pivot = bpy.data.objects.new("CameraPivot", None)
    scene.collection.objects.link(pivot)
    cam_data = bpy.data.cameras.new("Camera")
    cam_data.type = "PERSP"
    cam_data.lens = 35.0
    cam_data.clip_start = 0.1
    cam_data.clip_end = 1000.0
    cam = bpy.data.objects.new("Camera", cam_data)
    scene.collection.objects.link(cam)
    cam.parent = pivot
    cam.location = (0.0, -9.0, 3.0)
    # Look toward the scene centre, tilted down a little so the horizon (and sky)
    # sits in the upper part of the frame.
    cam.rotation_euler = (math.radians(85), 0.0, 0.0)
    scene.camera = cam

    n = max(args.frames, 1)
    scene.frame_start = 1
    scene.frame_end = n
    sweep = math.radians(30.0)  # total turn over the sequence
    for i in range(n):
        frame = 1 + i
        t = i / (n - 1) if n > 1 else 0.0
        pivot.rotation_euler = (0.0, 0.0, -sweep / 2 + sweep * t)
        pivot.keyframe_insert("rotation_euler", frame=frame)
    if pivot.animation_data and pivot.animation_data.action:
        for fc in pivot.animation_data.action.fcurves:
            for kp in fc.keyframe_points:
                kp.interpolation = "LINEAR"


def setup_render(args):
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    cyc = scene.cycles
    cyc.device = "CPU"
    cyc.samples = args.samples
    cyc.use_denoising = False
    if hasattr(cyc, "use_adaptive_sampling"):
        cyc.use_adaptive_sampling = False
    cyc.seed = 0

    r = scene.render
    r.resolution_x = args.width
    r.resolution_y = args.height
    r.resolution_percentage = 100
    r.use_file_extension = True
    r.film_transparent = False
    r.use_stamp = False
    r.use_motion_blur = False

    s = r.image_settings
    s.file_format = "OPEN_EXR_MULTILAYER"
    s.color_depth = "16"
    s.exr_codec = args.codec

    vl = scene.view_layers[0]
    vl.use_pass_combined = True
    vl.use_pass_z = True
    vl.use_pass_normal = True
    vl.use_pass_object_index = True
    vl.use_pass_position = True
    vl.use_pass_diffuse_color = True
    # Shadow pass: in Debian's Blender 3.4.1 Cycles still fills it (light
    # visibility, 1 = lit, 0 = shadowed or facing away; sky 0). Guarded so the
    # script still runs on a build without the property.
    if hasattr(vl, "use_pass_shadow"):
        vl.use_pass_shadow = True

    r.filepath = os.path.join(os.path.abspath(args.out), "shot.####")


def main():
    args = parse_args()
    os.makedirs(args.out, exist_ok=True)
    clear_scene()
    build_scene(args)
    setup_render(args)
    print("make_fixture: Blender", bpy.app.version_string,
          "->", bpy.context.scene.render.filepath)
    bpy.ops.render.render(animation=True)


if __name__ == "__main__":
    main()
