"""Benchmark graphs/outline.json at 1920x1080: per-frame read / compute / write, peak memory, -j 1 vs -j 2.

Input: an analytic AOV sequence (npr_comp.testing: R,G,B,A, Z, N.*, id, shadow.sun as half
floats, zip) written once under benchmarks/out/. Each configuration runs in a fresh process
(`npr-comp run --profile`), so peak memory (ru_maxrss of that process and its children) is its
own. "peak MB" is the largest single process's peak RSS (ru_maxrss); "all procs MB" the peak of
the summed RSS of the process and its frame workers (sampled every 50 ms). Targets (issue 2): compute <= 25 % of read + write; -j 2 >= 1.7x the throughput of -j 1.

Usage: python benchmarks/outline.py [--frames N] [--repeat R]   (defaults: 48 frames, best of 3)
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "out"

CHILD = r"""
import os, resource, sys, threading, time, json
from npr_comp.cli import main

PAGE = os.sysconf("SC_PAGE_SIZE")


def tree_rss():
    # resident memory of this process and its direct children (the frame workers), in bytes
    me, total = os.getpid(), 0
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat") as f:
                ppid = int(f.read().rsplit(")", 1)[1].split()[1])
            if int(d) == me or ppid == me:
                with open(f"/proc/{d}/statm") as f:
                    total += int(f.read().split()[1]) * PAGE
        except (OSError, ValueError, IndexError):
            pass
    return total


peak_total, stop = [0], threading.Event()


def poll():
    while not stop.is_set():
        peak_total[0] = max(peak_total[0], tree_rss())
        stop.wait(0.05)


watcher = threading.Thread(target=poll, daemon=True)
watcher.start()
t0 = time.perf_counter()
rc = main(sys.argv[1:])
wall = time.perf_counter() - t0
stop.set()
watcher.join()
peak = max(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
print("BENCH " + json.dumps({"rc": rc, "wall": wall, "peak_mb": peak / 1024, "total_mb": peak_total[0] / 2**20}),
      flush=True)
"""


def make_input(n: int) -> str:
    from npr_comp.testing import write_sphere_sequence

    folder = OUT / "aovs1080"
    pattern = str(folder / "shot.####.exr")
    if all((folder / f"shot.{f:04d}.exr").exists() for f in range(1, n + 1)):
        return pattern
    write_sphere_sequence(folder, list(range(1, n + 1)), 1080, 1920, pixel_type="half")
    return pattern


def run(pattern: str, frames: int, jobs: int) -> dict:
    outdir = OUT / f"outline_j{jobs}"
    args = [sys.executable, "-c", CHILD, "run", str(ROOT / "graphs" / "outline.json"), "--input", pattern,
            "--output", str(outdir / "o.####.png"), "--frames", f"1-{frames}", "-j", str(jobs), "--profile", "-q"]
    p = subprocess.run(args, capture_output=True, text=True, check=True)
    text = p.stdout + p.stderr
    res = json.loads(re.search(r"BENCH (.*)", text).group(1))
    ops = {m.group(1): float(m.group(2)) for m in re.finditer(r"profile: (\w+)\s+([\d.]+) s", text)}
    res["read"] = ops.pop("Read", 0.0) / frames
    res["write"] = ops.pop("Write", 0.0) / frames
    res["compute"] = sum(ops.values()) / frames
    res["fps"] = frames / res["wall"]
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--frames", type=int, default=48)
    ap.add_argument("--repeat", type=int, default=3, help="Runs per configuration, interleaved (best kept).")
    a = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    pattern = make_input(a.frames)
    rows: dict[int, dict] = {}
    for _ in range(a.repeat):  # interleaved, so slow phases of the shared machine hit both
        for jobs in (1, 2):
            r = run(pattern, a.frames, jobs)
            if jobs not in rows or r["wall"] < rows[jobs]["wall"]:
                rows[jobs] = r
    print(f"outline.json, 1920x1080, {a.frames} frames (half-float EXR in, 8-bit PNG out); seconds per frame, "
          f"best of {a.repeat} interleaved runs; wall includes process start-up")
    print(f"{'jobs':>4} {'read':>7} {'compute':>8} {'write':>7} {'wall/frame':>10} {'frames/s':>9} {'peak MB':>8} {'all procs MB':>12}")
    for jobs, r in rows.items():
        print(f"{jobs:>4} {r['read']:7.3f} {r['compute']:8.3f} {r['write']:7.3f} {r['wall'] / a.frames:10.3f} "
              f"{r['fps']:9.2f} {r['peak_mb']:8.0f} {r['total_mb']:12.0f}")
    r1 = rows[1]
    ratio = r1["compute"] / (r1["read"] + r1["write"])
    speedup = rows[2]["fps"] / rows[1]["fps"]
    print(f"compute / (read + write) at -j 1: {ratio:.0%} (target <= 25%)")
    print(f"-j 2 throughput / -j 1: {speedup:.2f}x (target >= 1.7x)")
    (OUT / "outline.json").write_text(json.dumps({"rows": rows, "ratio": ratio, "speedup": speedup}, indent=2))
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 3.2))
        labels = [f"-j {j}" for j in rows]
        bottom = [0.0] * len(rows)
        for part, color in (("read", "#4c78a8"), ("compute", "#f58518"), ("write", "#54a24b")):
            vals = [r[part] * 1000 for r in rows.values()]
            ax.bar(labels, vals, bottom=bottom, label=part, color=color)
            bottom = [b + v for b, v in zip(bottom, vals)]
        ax.set_ylabel("ms per frame (summed over workers)")
        ax.set_title("outline.json at 1920x1080")
        ax.legend()
        fig.tight_layout()
        fig.savefig(OUT / "outline.png", dpi=120)
    except ImportError:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
