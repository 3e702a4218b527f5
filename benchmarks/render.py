"""Benchmark the renderer: seconds per pass at 480x270 and 1920x1080, and accuracy on an analytic sphere.

Scene: example_aovs/scene.json (six primitives on a ground plane, one sun), frame 1.
For each size, each pass is rendered alone (``render_frame(..., passes=[p])``),
then all passes together, in one process (one OpenGL context), warm (programs
compiled, meshes uploaded), best of ``--repeat`` runs. The time is the wall
time of :func:`npr_comp.render.render_frame`: drawing, read-back and the
conversion into float32 planes, not the EXR write (see ``write`` for that).
Target (issue 3): depth only <= 40 % of all passes.

Accuracy (analytic unit sphere 3 units in front of the camera, 160x120):
depth at the centre, normals, position reconstructed from Z and the header.

Usage: python benchmarks/render.py [--repeat R] [--sizes 480x270,1920x1080]
Writes benchmarks/out/render.json and benchmarks/out/render.png.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "out"
sys.path.insert(0, str(ROOT))

from npr_comp.render.passes import PASSES  # noqa: E402
from npr_comp.render.renderer import render_frame, write_frame  # noqa: E402
from npr_comp.render.scene import load_scene  # noqa: E402


def best(fn, repeat: int) -> tuple[float, object]:
    fn()  # warm up: shaders, meshes, framebuffers of this size
    times, res = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = fn()
        times.append(time.perf_counter() - t0)
    return min(times), res


def accuracy() -> dict[str, float]:
    from npr_comp.camera import camera_from_attributes, camera_positions, pixel_rays

    W, H, d = 160, 120, 4.0
    doc = {"version": 1, "camera": {"yfov": 40, "position": [0, 0, d], "look_at": [0, 0, 0]},
           "objects": [{"id": 1, "primitive": {"type": "sphere", "radius": 1}}]}
    res = render_frame(doc, 1, size=(W, H), passes="depth,normal,position,id")
    cam = camera_from_attributes(res.attributes)
    rays = pixel_rays((H, W), cam).astype(np.float64)
    c = np.array([0.0, 0.0, -d])
    b = rays @ c
    disc = b * b - (c @ c - 1)
    hit = disc > 0
    t = b - np.sqrt(np.maximum(disc, 0))
    p = rays * t[..., None]
    zt, nt = -p[..., 2], p - c
    z = res["Z"].astype(np.float64)
    n = np.stack([res["N.X"], res["N.Y"], res["N.Z"]], -1).astype(np.float64)
    on = res["id"] > 0
    centre = (slice(H // 2 - 1, H // 2 + 1), slice(W // 2 - 1, W // 2 + 1))
    away = on & hit & (nt[..., 2] > 0.2)
    ln = np.linalg.norm(n, axis=-1)
    ang = np.degrees(np.arccos(np.clip((n * nt).sum(-1)[away] / ln[away], -1, 1)))
    pc = camera_positions(res["Z"], cam).astype(np.float64)
    c2w = np.linalg.inv(cam.world_to_camera)
    pw = pc @ c2w[:3, :3].T + c2w[:3, 3]
    P = np.stack([res["P.X"], res["P.Y"], res["P.Z"]], -1)
    return {
        "z_centre_rel": float(np.abs(z[centre] / zt[centre] - 1).max()),
        "z_max_rel": float(np.abs(z[on & hit] / zt[on & hit] - 1).max()),
        "normal_len_err": float(np.abs(ln[on] - 1).max()),
        "normal_angle_deg": float(ang.max()),
        "id_mismatch_px": int(np.count_nonzero(on != hit)),
        "p_recon_rel": float((np.linalg.norm(pw - P, axis=-1)[on] / np.linalg.norm(pc, axis=-1)[on]).max()),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--sizes", default="480x270,1920x1080")
    args = ap.parse_args()
    scene = load_scene(ROOT / "example_aovs" / "scene.json")
    sizes = [tuple(int(v) for v in s.split("x")) for s in args.sizes.split(",")]
    rows = []
    for size in sizes:
        for p in [*PASSES, "all"]:
            passes = None if p == "all" else [p]
            t, res = best(lambda: render_frame(scene, 1, passes=passes, size=size), args.repeat)
            mb = sum(a.nbytes for a in res.values()) / 2**20
            rows.append({"pass": p, "size": f"{size[0]}x{size[1]}", "seconds": t, "channels": len(res), "mb": mb})
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "f.exr")
            full = render_frame(scene, 1, size=size)
            t, _ = best(lambda: write_frame(path, full, compression="zip"), args.repeat)
            rows.append({"pass": "write (zip)", "size": f"{size[0]}x{size[1]}", "seconds": t, "channels": len(full),
                         "mb": os.path.getsize(path) / 2**20})
            t, _ = best(lambda: write_frame(path, full, compression="pxr24"), args.repeat)
            rows.append({"pass": "write (pxr24)", "size": f"{size[0]}x{size[1]}", "seconds": t, "channels": len(full),
                         "mb": os.path.getsize(path) / 2**20})
    acc = accuracy()

    import OpenGL.GL as gl  # noqa: N813  (the context exists by now)

    from npr_comp.render.renderer import default_renderer

    default_renderer().ctx.make_current()
    gpu = gl.glGetString(gl.GL_RENDERER).decode()
    print(f"renderer: {gpu}; {os.cpu_count()} CPUs; {platform.platform()}")
    print(f"scene: example_aovs/scene.json frame 1; best of {args.repeat}, warm\n")
    print(f"{'pass':<14} {'size':>10} {'ms':>9} {'% of all':>9} {'channels':>8} {'MB out':>8}")
    ratios = {}
    for r in rows:
        all_t = next(x["seconds"] for x in rows if x["size"] == r["size"] and x["pass"] == "all")
        r["pct_of_all"] = 100 * r["seconds"] / all_t
        if r["pass"] == "depth":
            ratios[r["size"]] = r["pct_of_all"]
        print(f"{r['pass']:<14} {r['size']:>10} {1000 * r['seconds']:>9.1f} {r['pct_of_all']:>8.1f}% {r['channels']:>8} {r['mb']:>8.2f}")
    print()
    for size, pct in ratios.items():
        ok = "ok" if pct <= 40 else "FAILS the 40 % target"
        print(f"depth only at {size}: {pct:.1f} % of all passes ({ok})")
    print("\naccuracy (analytic sphere, 160x120): " + ", ".join(f"{k} {v:.3g}" for k, v in acc.items()))
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "render.json").write_text(json.dumps({"renderer": gpu, "rows": rows, "accuracy": acc}, indent=1))
    plot(rows, OUT / "render.png", gpu)
    print(f"\nwrote {OUT / 'render.json'} and {OUT / 'render.png'}")
    return 0 if all(p <= 40 for p in ratios.values()) else 1


def plot(rows: list[dict], path: Path, gpu: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sizes = sorted({r["size"] for r in rows}, key=lambda s: int(s.split("x")[0]))
    names = [r["pass"] for r in rows if r["size"] == sizes[0]]
    fig, ax = plt.subplots(figsize=(10, 4.5))
    width = 0.8 / len(sizes)
    x = np.arange(len(names))
    for i, s in enumerate(sizes):
        vals = [1000 * next(r["seconds"] for r in rows if r["size"] == s and r["pass"] == n) for n in names]
        ax.bar(x + (i - (len(sizes) - 1) / 2) * width, vals, width, label=s)
    ax.set_xticks(x, names, rotation=30, ha="right")
    ax.set_yscale("log")
    ax.set_ylabel("ms per frame (log)")
    ax.set_title(f"npr-comp render: cost per pass ({gpu})", fontsize=9)
    ax.legend()
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
