"""``npr-comp render SCENE --output PATTERN``: render AOV EXRs from a 3D scene."""

from __future__ import annotations

import argparse
import logging
import time

from ..errors import ParamError
from ..io.sequence import format_frames, parse_frames
from ..progress import Progress

NAME = "render"
HELP = "Render AOVs (beauty, depth, normals, ids, positions, shadows...) from a scene JSON to EXR files."
log = logging.getLogger("npr_comp")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", help="Scene document (JSON; see docs/renderer.md).")
    p.add_argument("--output", "-o", required=True, metavar="PATTERN",
                   help="Output EXR file or frame pattern, e.g. 'aovs/shot.####.exr' (also %%04d, @@@@, $F4).")
    p.add_argument("--frames", "-F", metavar="RANGE", help="Frames, e.g. 1-4, 1-10x2, '1,3,5-9' (default: the scene's frames, else 1).")
    p.add_argument("--passes", metavar="LIST",
                   help="Comma-separated passes: beauty, depth, normal, position, id, albedo, backdepth, shadow, "
                        "selfshadow, all, or channels such as shadow.sun (default all).")
    p.add_argument("--size", metavar="WxH", help="Image size in pixels, e.g. 1920x1080 (default: the scene's, else 480x270).")
    p.add_argument("-j", "--jobs", type=int, default=1, metavar="N",
                   help="Render frames in N processes, each with its own OpenGL context.")
    p.add_argument("--compression", metavar="NAME",
                   help="EXR compression: zip (lossless), pxr24 (float rounded to 24 bits), piz, ... (default: the scene's output.compression, else zip).")
    p.add_argument("--pixel-type", choices=["auto", "half", "float"],
                   help="auto: float for Z/N/P/backZ, half for colour and mattes, uint ids; or one type for all but id "
                        "(default: the scene's output.pixel_type, else auto).")
    p.add_argument("--shadow-map-size", type=int, metavar="TEXELS", help="Shadow-map resolution (default: the scene's, else 2048).")
    p.add_argument("--shadow-bias", type=float, metavar="TEXELS", help="Shadow depth bias in texels (default: the scene's, else 1.5).")
    p.add_argument("-q", "--quiet", action="store_true", help="No progress output.")
    p.add_argument("--profile", action="store_true", help="Print seconds per pass at the end.")


def main(args: argparse.Namespace) -> int:
    from ..render.renderer import render_sequence
    from ..render.scene import load_scene

    scene = load_scene(args.scene)
    if args.jobs < 1:
        raise ParamError(f"-j {args.jobs}: expected at least 1")
    frames = parse_frames(args.frames) if args.frames else (parse_frames(scene.frames) if scene.frames else [1])
    prog = Progress(len(frames), "render", quiet=args.quiet)
    t0 = time.perf_counter()
    try:
        timings = render_sequence(
            scene, args.output, frames, passes=args.passes, size=args.size, jobs=args.jobs,
            compression=args.compression, pixel_type=args.pixel_type,
            shadow_map_size=args.shadow_map_size, shadow_bias=args.shadow_bias, on_frame=prog,
        )
    finally:
        prog.close()
    secs = time.perf_counter() - t0
    if args.profile:
        for stage, s in sorted(timings.items(), key=lambda x: -x[1]):
            if stage != "total":
                print(f"npr-comp: profile: {stage:<12} {s:8.3f} s")
    if not args.quiet:
        what = f"{len(frames)} frame(s) ({format_frames(sorted(frames))})"
        msg = f"wrote {what} to {args.output} in {secs:.1f} s"
        log.info(msg)
        if not log.isEnabledFor(logging.INFO):
            print(f"npr-comp: {msg}")
    return 0
