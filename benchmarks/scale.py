"""Benchmark: how ``graphs/outline.json`` scales with the frame size and with the number of frames.

Run:  python benchmarks/scale.py [--sizes 480x270,1920x1080,3840x2160,8192x8192] [--long 100]

1. **Size.** For each size, a noisy two-sphere scene (``npr_comp.testing.sphere_scene`` with
   Cycles-like multiplicative noise on the beauty, so it compresses like a render) is written as a
   float ZIP EXR holding exactly the channels the outline look reads (R, G, B, A, Z, N.X/Y/Z, id),
   then ``npr-comp run graphs/outline.json`` renders it to PNGs in a fresh process (``-j 1``), one
   frame and N frames (hard links of the one; N = 8 at 4K and 8K, more for smaller frames so that
   every run holds about 5e7 pixels, at most 128 frames), timed from outside; peak RSS comes from
   ``wait4`` of the child. Reported: the seconds per frame of frames 2-N (the N-frame run's wall
   minus the one-frame run's, over N - 1: start-up and first calls cancel out), nanoseconds per
   pixel, and peak RSS.
2. **Length.** ``--long N`` frames at 1080p (the real footage of ``benchmarks/real_footage.py``
   when present, its 8 frames cycled through symlinks; else the synthetic 1080p frame), rendered
   in this process by ``run_frames`` at ``-j 1``: the time between successive completed frames and
   the process's resident memory after each, first and last tenth against each other (no growth,
   no leak).

Prints markdown tables and writes ``benchmarks/out/scale.md`` and ``benchmarks/out/scale.png``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

OUT = ROOT / "benchmarks" / "out"
GRAPH = ROOT / "graphs" / "outline.json"
FOOTAGE = OUT / "footage" / "shot.####.exr"
NPR = [str(ROOT / ".venv" / "bin" / "npr-comp")] if (ROOT / ".venv" / "bin" / "npr-comp").exists() else \
    [sys.executable, "-m", "npr_comp"]

MAKE = r"""
import sys, numpy as np, cv2
from npr_comp.testing import sphere_scene
from npr_comp.io.exr import write_exr
h, w, path = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
# the scene at up to 4K, resized to the size (bilinear; nearest for ids, alpha and depth; normals made
# unit again), so every size holds the same kind of data: sphere_scene's float64 temporaries would
# not fit at 8K
k = min(1.0, 2160 / h)
sh, sw = max(1, round(h * k)), max(1, round(w * k))
planes, cam = sphere_scene(sh, sw, ground=True, spheres=[((-0.5, 0.0, -6.0), 1.4, 1, (0.9, 0.35, 0.2)),
                                                         ((1.8, -0.6, -8.0), 0.9, 2, (0.2, 0.5, 0.9))])
if (sh, sw) != (h, w):  # the camera's NDC matrices hold for any size of the same aspect
    small = planes
    planes = {}
    for name in list(small):
        a = np.ascontiguousarray(small.pop(name), np.float32)
        # ids, alpha (the scene's is 0/1, matching the depth) and planes with an inf background: nearest
        nearest = name in ("id", "A") or not np.isfinite(a).all()
        planes[name] = cv2.resize(a, (w, h), interpolation=cv2.INTER_NEAREST if nearest else cv2.INTER_LINEAR)
    # unit normals again, as a renderer writes them (interpolation shortens them)
    n = [planes[c] for c in ("N.X", "N.Y", "N.Z")]
    length = np.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
    np.maximum(length, np.float32(1e-12), out=length)
    for c in n:
        c /= length
    del n, length
rng = np.random.default_rng(0)
for c in "RGB":
    noise = rng.standard_normal((h, w), dtype=np.float32)
    noise *= 0.12
    noise += 1.0
    np.maximum(noise, 0, out=noise)
    noise *= planes[c]
    planes[c] = noise
keep = {k: planes[k] for k in ("R", "G", "B", "A", "Z", "N.X", "N.Y", "N.Z", "id") if k in planes}
from npr_comp.camera import camera_attributes
attrs = dict(camera_attributes(cam))
attrs["npr:normalSpace"] = "camera"
write_exr(path, keep, pixel_type="float", attributes=attrs)
"""


def make_frame(h: int, w: int, path: Path) -> None:
    subprocess.run([sys.executable, "-c", MAKE, str(h), str(w), str(path)], check=True, cwd=ROOT)


def frames_for(pixels: int) -> int:
    """Frames of the long run of a size: about 5e7 pixels in all, 8 to 128 frames.

    At least 8: the first two frames in flight both allocate their memory fresh (the later ones
    reuse it), which the one-frame run cancels for one of them only.
    """
    return int(min(128, max(8, round(5e7 / pixels))))


def timed_run(args: list[str]) -> tuple[float, float]:
    """Wall seconds and peak RSS (MiB) of one ``npr-comp`` process (waited for alone)."""
    t0 = time.perf_counter()
    p = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(p.pid, 0)  # this child's own rusage (peak RSS), not all children's
    p.returncode = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - t0
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"scale: {' '.join(args)} failed with {os.waitstatus_to_exitcode(status)}")
    return wall, usage.ru_maxrss / 1024


def sizes_table(sizes: list[tuple[int, int]], tmp: Path) -> list[dict]:
    rows = []
    for w, h in sizes:
        d = tmp / f"{w}x{h}"
        d.mkdir()
        make_frame(h, w, d / "s.0001.exr")
        n = frames_for(w * h)
        for f in range(2, n + 1):
            os.link(d / "s.0001.exr", d / f"s.{f:04d}.exr")
        base = [*NPR, "run", str(GRAPH), "--input", str(d / "s.####.exr"), "-q", "-j", "1"]
        best1 = best4 = float("inf")
        rss = rss4 = 0.0
        for _ in range(2):
            w1, r1 = timed_run([*base, "--frames", "1", "--output", str(d / "o1.####.png")])
            w4, r4 = timed_run([*base, "--frames", f"1-{n}", "--output", str(d / "o4.####.png")])
            best1, best4, rss, rss4 = min(best1, w1), min(best4, w4), max(rss, r1), max(rss4, r4)
        # frames 2-N of a run: start-up and first-call costs cancel out
        per_frame = max(best4 - best1, 1e-9) / (n - 1)
        mb = (d / "s.0001.exr").stat().st_size / 1e6
        rows.append({"size": f"{w}x{h}", "pixels": w * h, "frames": n, "exr_mb": mb, "wall_1": best1, "wall_4": best4,
                     "frame_s": per_frame, "ns_per_px": per_frame / (w * h) * 1e9, "rss_mib": rss, "rss4_mib": rss4})
        print(f"scale: {w}x{h}: one frame {best1:.2f} s, {n} frames {best4:.2f} s, peak RSS {rss:.0f} / {rss4:.0f} MiB",
              flush=True)
        shutil.rmtree(d)
    return rows


def long_run(n: int, tmp: Path) -> dict:
    from npr_comp.evaluate import run_frames
    from npr_comp.graph import Graph

    src = tmp / "long"
    src.mkdir()
    if Path(str(FOOTAGE).replace("####", "0001")).exists():
        have = sorted(FOOTAGE.parent.glob("shot.*.exr"))
        what = f"{len(have)} frames of real footage cycled"
    else:
        make_frame(1080, 1920, tmp / "one.exr")
        have = [tmp / "one.exr"]
        what = "one synthetic 1080p frame repeated"
    for f in range(1, n + 1):
        os.symlink(have[(f - 1) % len(have)], src / f"s.{f:04d}.exr")
    doc = json.loads(GRAPH.read_text())
    g = Graph.from_dict(doc, source=str(GRAPH))
    for name, spec in g.nodes.items():
        if spec.op == "Read":
            spec.params["file"] = str(src / "s.####.exr")
        if spec.op == "Write":
            spec.params["file"] = str(tmp / "long_out" / "o.####.png")
    stamps: list[float] = []
    rss: list[float] = []
    page = os.sysconf("SC_PAGE_SIZE")

    def on_frame(f: int | None, done: int, total: int) -> None:
        stamps.append(time.perf_counter())
        with open("/proc/self/statm") as fh:
            rss.append(int(fh.read().split()[1]) * page / 2**20)

    t0 = time.perf_counter()
    run_frames(g, list(range(1, n + 1)), on_frame=on_frame)
    gaps = np.diff([t0, *stamps])
    tenth = max(2, n // 10)
    # frames complete in pairs (two in flight): the mean time per frame over a window, not a median gap;
    # the first window starts after frame 1 (first calls, imports)
    first = (stamps[tenth] - stamps[0]) / tenth
    last = (stamps[-1] - stamps[-1 - tenth]) / tenth
    return {"frames": n, "what": what, "gaps": gaps.tolist(), "rss": rss,
            "first_s": float(first), "last_s": float(last),
            "rss_first": float(np.median(rss[:tenth])), "rss_last": float(np.median(rss[-tenth:])),
            "rss_peak": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="480x270,1920x1080,3840x2160,8192x8192")
    ap.add_argument("--long", type=int, default=100)
    a = ap.parse_args(argv)
    sizes = [tuple(int(v) for v in s.lower().split("x")) for s in a.sizes.split(",") if s]
    tmp = Path(tempfile.mkdtemp(prefix="bench_scale_"))
    try:
        rows = sizes_table(sizes, tmp) if sizes else []
        long = long_run(a.long, tmp) if a.long else None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    load = os.getloadavg()[0]
    lines = [f"`graphs/outline.json` by frame size: noisy synthetic float ZIP EXRs with the 9 channels it reads, "
             f"-j 1, whole process (two frames in flight); {os.cpu_count()} CPUs, load "
             f"{load:.2f}; best of 2:", "",
             "| size | EXR MB | one frame, wall s | N | N frames, wall s | s / frame (frames 2-N) | ns / pixel | "
             "peak RSS MiB, one frame | peak RSS MiB, N frames (two in flight) |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['size']} | {r['exr_mb']:.0f} | {r['wall_1']:.2f} | {r['frames']} | {r['wall_4']:.2f} | {r['frame_s']:.3f} | "
                     f"{r['ns_per_px']:.0f} | {r['rss_mib']:.0f} | {r['rss4_mib']:.0f} |")
    if long:
        lines += ["", f"{long['frames']} frames at 1080p in one `run_frames` (-j 1, {long['what']}): seconds per "
                  f"frame over the first tenth (after frame 1) and the last tenth: {long['first_s']:.3f} s and {long['last_s']:.3f} s "
                  f"({long['last_s'] / long['first_s']:.2f}x); resident memory {long['rss_first']:.0f} MiB and "
                  f"{long['rss_last']:.0f} MiB; peak {long['rss_peak']:.0f} MiB."]
    text = "\n".join(lines)
    print(text)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "scale.md").write_text(text + "\n")
    (OUT / "scale.json").write_text(json.dumps({"sizes": rows, "long": long}, indent=1))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2 if long else 1, figsize=(10, 3.6), squeeze=False)
    ax = axes[0][0]
    if rows:
        ax.plot([r["pixels"] / 1e6 for r in rows], [r["ns_per_px"] for r in rows], "o-")
        ax.set_xscale("log")
        ax.set_xlabel("megapixels")
        ax.set_ylabel("ns per pixel")
        ax.set_ylim(bottom=0)
        ax.set_title("cost per pixel by size", fontsize=9)
    if long:
        ax2 = axes[0][1]
        ax2.plot(range(1, long["frames"] + 1), long["gaps"], ".", label="s between frames")
        ax2.set_xlabel("frame")
        ax2.set_ylabel("s")
        ax3 = ax2.twinx()
        ax3.plot(range(1, long["frames"] + 1), long["rss"], "r-", label="RSS MiB")
        ax3.set_ylabel("RSS MiB", color="r")
        ax2.set_title(f"{long['frames']} frames at 1080p", fontsize=9)
    fig.tight_layout()
    fig.savefig(OUT / "scale.png", dpi=110)
    print(f"\nwrote {OUT / 'scale.md'} and {OUT / 'scale.png'}")


if __name__ == "__main__":
    main()
