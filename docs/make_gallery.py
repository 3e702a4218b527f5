"""Render the README gallery: every graph in graphs/ on example_aovs frame 1 -> docs/gallery/<graph>.png.

Run from the repository root: ``python docs/make_gallery.py [GRAPH ...]``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from npr_comp.evaluate import Evaluator
from npr_comp.graph import load_graph

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "gallery"


def main(argv: list[str]) -> int:
    graphs = [Path(a) for a in argv] or sorted((ROOT / "graphs").glob("*.json"))
    OUT.mkdir(parents=True, exist_ok=True)
    for path in graphs:
        g = load_graph(path)
        writes = g.nodes_of_op("Write")
        for w in writes:
            suffix = "" if len(writes) == 1 else f"_{w}"
            g.nodes[w].params["file"] = str(OUT / f"{path.stem}{suffix}.png")
            g.nodes[w].params.pop("bits", None)
        frame = int(g.frames.split("-")[0].split(",")[0]) if g.frames else 1
        t0 = time.perf_counter()
        Evaluator(g, release=True).evaluate(frame=frame)
        print(f"{path.stem}: {time.perf_counter() - t0:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
