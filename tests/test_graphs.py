"""Every shipped graph validates and runs on the bundled example_aovs, so examples never rot."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from npr_comp.evaluate import Evaluator
from npr_comp.graph import load_graph
from npr_comp.io.images import read_image

ROOT = Path(__file__).resolve().parents[1]
GRAPHS = sorted((ROOT / "graphs").glob("*.json"))
EXAMPLE = ROOT / "example_aovs" / "shot.0001.exr"


@pytest.mark.parametrize("path", GRAPHS, ids=[p.stem for p in GRAPHS])
def test_graph_validates_and_runs_on_example_aovs(path, tmp_path):
    if not EXAMPLE.exists():
        pytest.skip("example_aovs/ not rendered")
    g = load_graph(path)
    writes = g.nodes_of_op("Write")
    assert writes, f"{path.name} has no Write node"
    for w in writes:
        ext = Path(g.nodes[w].params["file"]).suffix
        g.nodes[w].params["file"] = str(tmp_path / f"{w}.####{ext}")
    Evaluator(g, release=True).evaluate(frame=1)
    for w in writes:
        f = tmp_path / f"{w}.0001{Path(g.nodes[w].params['file']).suffix}"
        assert f.exists(), f"{path.name}: {w} wrote nothing"
        if f.suffix == ".png":
            img = read_image(str(f))
            assert np.isfinite(img).all()
            assert img.std() > 0.01, f"{path.name}: {w} output is flat"
