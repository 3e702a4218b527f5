"""Benchmark: how far Spawn's cross-hatching is from a supersampled render (issue 17, defect 1).

Run:  python benchmarks/spawn_aliasing.py [--factor 4] [--frame 1]

The look of ``graphs/spawn.json`` (its Spawn node alone, no Outline) on ``example_aovs`` frame 1
at 480x270, against the same scene rendered by ``npr-comp render`` at ``factor`` times the size
(1920x1080), shaded there and box-filtered down (``INTER_AREA``): the pattern as a ``factor``²
supersampled renderer would give it.

Moiré is what survives a low-pass filter: the error is taken in display space (gamma 2.2, as
the PNGs are seen), blurred by a Gaussian of sigma 1 px, over the frame (less 2 px around its id
boundaries) and over the hatched pixels only (where the supersampled look with hatching differs
from the one without by more than 0.02). Variants: as shipped (lines under 2 px apart fade to
their tone, and no line is drawn wider than ``hatch_max_width``), without the fade, without the
width cap, without either (the look before issue 17), and without hatching (the cel shading's
own pseudo edges, a floor). The supersampled render keeps spawn.json's ``reference_height``, so its
pixel-sized knobs (edge and line widths) are the same in output pixels, while its ramp
anti-aliasing (``aa_width``, not scaled) is a quarter of an output pixel. Prints a markdown table, writes ``benchmarks/out/spawn_aliasing.md`` and a contact sheet
``benchmarks/out/spawn_aliasing.png`` (480x270 as shipped | without the fade | supersampled).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from npr_comp.evaluate import evaluate  # noqa: E402
from npr_comp.graph import Graph  # noqa: E402
from npr_comp.ops import styles  # noqa: E402

OUT = ROOT / "benchmarks" / "out"
GRAPH = ROOT / "graphs" / "spawn.json"
EXAMPLE = ROOT / "example_aovs" / "shot.####.exr"


def spawn_look(pattern: str, frame: int, reference_height: int, fade: bool = True, **knobs) -> tuple:
    """The Spawn node of spawn.json on a sequence: ``(H, W, 3)`` linear RGB and the ``(H, W)`` ids."""
    doc = json.loads(GRAPH.read_text())
    doc["reference_height"] = reference_height
    doc["nodes"]["read"]["params"]["file"] = pattern
    doc["nodes"]["spawn"]["params"].update(knobs)
    for name in ("outline", "write"):
        del doc["nodes"][name]
    doc["outputs"] = {"main": "spawn"}
    keep = styles.fade_fine_hatching
    if not fade:
        styles.fade_fine_hatching = lambda h, *a, **k: h
    try:
        img = next(iter(evaluate(Graph.from_dict(doc, source=str(GRAPH)), ["main"], frame=frame).values()))
    finally:
        styles.fade_fine_hatching = keep
    return img.role_stack("beauty", 3).astype(np.float32), img.role_plane("id")


def display(rgb: np.ndarray) -> np.ndarray:
    return np.clip(rgb, 0.0, 1.0) ** (1 / 2.2)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--factor", type=int, default=4)
    ap.add_argument("--frame", type=int, default=1)
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench_spawn_") as tmp:
        small_rgb, ids = spawn_look(str(EXAMPLE), a.frame, 270)
        h, w = ids.shape
        big = Path(tmp) / "shot.####.exr"
        subprocess.run([sys.executable, "-m", "npr_comp", "render", str(ROOT / "example_aovs" / "scene.json"),
                        "--output", str(big), "--frames", str(a.frame), "--size", f"{w * a.factor}x{h * a.factor}", "-q"],
                       check=True, cwd=ROOT)

        def down(rgb: np.ndarray) -> np.ndarray:
            return cv2.resize(rgb, (w, h), interpolation=cv2.INTER_AREA)

        ref = {k: down(spawn_look(str(big), a.frame, 270, **kn)[0])
               for k, kn in (("hatched", {}), ("plain", {"hatching": "none"}))}
        looks = {
            "as shipped (fade under 2 px)": (small_rgb, ref["hatched"]),
            "without the fade": (spawn_look(str(EXAMPLE), a.frame, 270, fade=False)[0], ref["hatched"]),
            "without the width cap (hatch_max_width 0)": (spawn_look(str(EXAMPLE), a.frame, 270, hatch_max_width=0)[0],
                                                          ref["hatched"]),
            "neither (before issue 17)": (spawn_look(str(EXAMPLE), a.frame, 270, fade=False, hatch_max_width=0)[0],
                                          ref["hatched"]),
            "no hatching (cel and pseudo edges only)": (spawn_look(str(EXAMPLE), a.frame, 270, hatching="none")[0],
                                                        ref["plain"]),
        }
    edges = (cv2.morphologyEx(ids.astype(np.float32), cv2.MORPH_GRADIENT, np.ones((3, 3), np.uint8)) > 0).astype(np.uint8)
    inner = cv2.dilate(edges, np.ones((5, 5), np.uint8)) == 0  # off the id boundaries (the outlines' place)
    hatched = inner & (np.abs(display(ref["hatched"]) - display(ref["plain"])).max(-1) > 0.02)
    rows = []
    for name, (img, r) in looks.items():
        lo = cv2.GaussianBlur(display(img) - display(r), (0, 0), 1.0)
        e = np.sqrt((lo ** 2).mean(-1))
        raw = np.abs(display(img) - display(r)).mean(-1)
        region = hatched if "hatching" not in name else inner
        rows.append((name, float(np.sqrt((e[inner] ** 2).mean())), float(np.sqrt((e[region] ** 2).mean())),
                     float(np.percentile(e[region], 99)), float(raw[region].mean())))
    lines = [f"Spawn (graphs/spawn.json's node) on example_aovs frame {a.frame}, {w}x{h}, against a {a.factor}x{a.factor} "
             f"supersampled render; display-space error after a 1 px Gaussian (what a moiré leaves); "
             f"{int(inner.sum())} pixels off the id boundaries, {int(hatched.sum())} hatched:", "",
             "| look | low-pass RMS, frame | low-pass RMS, hatched | low-pass 99th pct, hatched | mean abs per pixel, hatched |",
             "|---|---:|---:|---:|---:|"]
    for name, e_in, e_h, p99, raw in rows:
        lines.append(f"| {name} | {e_in:.4f} | {e_h:.4f} | {p99:.4f} | {raw:.4f} |")
    lines.append("")
    lines.append("(no hatching: every column is over the frame, against the supersampled look without hatching)")
    text = "\n".join(lines)
    print(text)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "spawn_aliasing.md").write_text(text + "\n")
    sheet = np.concatenate([display(looks["as shipped (fade under 2 px)"][0]), display(looks["without the fade"][0]),
                            display(ref["hatched"])], 1)
    cv2.imwrite(str(OUT / "spawn_aliasing.png"), (sheet[..., ::-1] * 255 + 0.5).astype(np.uint8))
    print(f"\nwrote {OUT / 'spawn_aliasing.md'} and {OUT / 'spawn_aliasing.png'}")


if __name__ == "__main__":
    main()
