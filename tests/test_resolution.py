"""Resolution independence (issue 11): pixel-sized knobs are given at the graph's reference height.

The example scene rendered at 1920x1080 must keep the look of the bundled 480x270 frames under the
same graphs: the share of line pixels, the cel bands, and the pencil tone and hatching density per
object. Also: the scaling itself (evaluator, absolute_pixels, reference_height).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from npr_comp.evaluate import Evaluator
from npr_comp.graph import DEFAULT_REFERENCE_HEIGHT, Graph, load_graph

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = str(ROOT / "example_aovs" / "shot.####.exr")


@pytest.fixture(scope="module")
def hd(tmp_path_factory) -> str:
    """Frame 1 of the example scene at 1920x1080, rendered with the same renderer as example_aovs."""
    pytest.importorskip("pyrender")
    from npr_comp.errors import NprError
    from npr_comp.render import load_gl

    try:
        load_gl()
    except NprError as e:
        pytest.skip(f"no OpenGL: {e}")
    from npr_comp.cli import main as cli

    out = tmp_path_factory.mktemp("hd") / "shot.####.exr"
    rc = cli(["render", str(ROOT / "example_aovs" / "scene.json"), "--output", str(out), "--frames", "1",
              "--size", "1920x1080", "-q"])
    assert rc == 0
    return str(out)


def _run(graph: str, pattern: str, node: str, frame: int = 1):
    g = load_graph(ROOT / "graphs" / graph)
    g.nodes["read"].params["file"] = pattern
    return Evaluator(g).evaluate([node], frame)[node]


def _lum(img) -> np.ndarray:
    return 0.2126 * img["R"] + 0.7152 * img["G"] + 0.0722 * img["B"]


def _ids(img) -> np.ndarray:
    return np.nan_to_num(img["id"]).round().astype(int)


def test_line_share_keeps_at_1080(hd):
    lo = _run("outline.json", EXAMPLE, "outline")["lines"].mean()
    hi = _run("outline.json", hd, "outline")["lines"].mean()
    assert abs(hi / lo - 1) < 0.25, (lo, hi)
    lo = _run("toon.json", EXAMPLE, "outline")["lines"].mean()
    hi = _run("toon.json", hd, "outline")["lines"].mean()
    assert abs(hi / lo - 1) < 0.25, (lo, hi)


def _band_shares(img) -> np.ndarray:
    """Share of each object's pixels in each cel band: the cel luminance over the albedo's, clustered."""
    alb = 0.2126 * img["albedo.R"] + 0.7152 * img["albedo.G"] + 0.0722 * img["albedo.B"]
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = _lum(img) / alb
    ok = (_ids(img) > 0) & np.isfinite(ratio) & (alb > 0.05)
    hist, _ = np.histogram(ratio[ok], bins=40, range=(0, 2))
    return hist / hist.sum()


def test_cel_bands_keep_at_1080(hd):
    lo, hi = _band_shares(_run("toon.json", EXAMPLE, "cel")), _band_shares(_run("toon.json", hd, "cel"))
    assert np.count_nonzero(lo > 0.02) == np.count_nonzero(hi > 0.02)  # the same bands
    assert np.abs(lo - hi).max() < 0.05, np.abs(lo - hi).max()


def _hatching(img) -> dict[int, tuple[float, float]]:
    """Per object: mean tone (1 - luminance) and the hatching's mean wavelength as a fraction of the frame
    height (the power-weighted mean frequency of the strokes inside the object, its outline eroded away)."""
    lum = np.clip(_lum(img), 0, 1).astype(np.float64)
    ids = _ids(img)
    h, w = lum.shape
    detail = lum - cv2.GaussianBlur(lum, (0, 0), h / 90)  # the strokes, without the object's shading gradient
    f = np.hypot(*np.meshgrid(np.fft.fftfreq(h), np.fft.fftfreq(w), indexing="ij"))
    keep = f > 8.0 / h  # above the scale of the objects themselves
    out = {}
    for i in np.unique(ids):
        k = max(3, h // 45) | 1  # 7 px at 270 lines
        inside = cv2.erode((ids == i).astype(np.uint8), np.ones((k, k), np.uint8))
        if i == 0 or inside.sum() < h * h / 200:
            continue
        soft = cv2.GaussianBlur(inside.astype(np.float64), (0, 0), k / 3)  # a soft edge: little leakage
        power = np.abs(np.fft.fft2(detail * soft)) ** 2
        mean_f = (power[keep] * f[keep]).sum() / power[keep].sum()  # cycles per pixel
        out[int(i)] = (float(1 - lum[ids == i].mean()), float(1 / (mean_f * h)))
    return out


def test_pencil_hatching_keeps_at_1080(hd):
    lo, hi = _hatching(_run("pencil.json", EXAMPLE, "pencil")), _hatching(_run("pencil.json", hd, "pencil"))
    assert set(lo) == set(hi) and len(lo) >= 4
    for i in lo:
        (tl, wl), (th, wh) = lo[i], hi[i]
        assert abs(th / tl - 1) < 0.25, (i, tl, th)  # tone
        assert abs(wh / wl - 1) < 0.25, (i, wl, wh)  # hatching density (wavelength over the frame height)


# -- the mechanism -----------------------------------------------------------------------------------
def _doc(reference_height=None, absolute=None, width=2.0) -> Graph:
    nodes = {
        "c": {"op": "Constant", "params": {"width": 8, "height": 540, "color": [1, 1, 1, 1]}},
        "o": {"op": "ContactSheet", "inputs": {"image0": "c"}, "params": {"gap": 8}},
    }
    if absolute:
        nodes["o"]["absolute_pixels"] = absolute
    doc = {"version": 1, "nodes": nodes, "outputs": {"main": "o"}}
    if reference_height:
        doc["reference_height"] = reference_height
    return Graph.from_dict(doc)


def test_pixel_knobs_scale_with_the_frame_height():
    # ContactSheet's gap (8 px at the reference) around one 8x540 panel: the sheet grows by 2 gaps
    assert DEFAULT_REFERENCE_HEIGHT == 1080
    widths = {}
    for ref, absolute in ((None, None), (540, None), (270, None), (270, ["gap"])):
        out = Evaluator(_doc(ref, absolute)).evaluate(["o"])["o"]
        widths[(ref, bool(absolute))] = out.shape[1] - 8
    assert widths == {(None, False): 8, (540, False): 16, (270, False): 32, (270, True): 16}


def test_absolute_pixels_are_validated():
    from npr_comp.errors import GraphError

    with pytest.raises(GraphError, match=r"nodes\.o\.absolute_pixels\.0: 'label_size' is not a pixel-sized knob "
                                         r"of ContactSheet; pixel-sized knobs: gap"):
        _doc(270, ["label_size"])
    with pytest.raises(GraphError, match="reference_height"):
        Graph.from_dict({"version": 1, "reference_height": 0, "nodes": {"c": {"op": "Constant"}},
                         "outputs": {"m": "c"}})


def test_documents_round_trip_the_new_keys():
    g = _doc(270, ["gap"])
    d = g.to_dict()
    assert d["reference_height"] == 270 and d["nodes"]["o"]["absolute_pixels"] == ["gap"]
    assert Graph.from_dict(d).to_dict() == d


def test_world_unit_knobs_do_not_scale():
    from npr_comp.registry import get

    nt = get("StylizedShadow")
    given = nt.resolve_params({"inflation": 4.0, "softness": 2.0, "abstraction": 1.0, "softness_gain": 0.5})
    assert {k: v for k, v in nt.scale_params(given, 2.0).items() if k in nt.pixel_params} == {
        "inflation": 8.0, "softness": 4.0, "abstraction": 2.0, "softness_gain": 1.0}
    world = dict(given, world_units=True)  # then they are world lengths: the frame's size does not change them
    assert nt.scale_params(world, 2.0) == world
    assert nt.param("inflation").describe()["pixel_sized"] == "depends on params"
