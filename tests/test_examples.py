"""Every shipped graph has a Nuke-style script in examples/ that builds it: same document, same pixels.

A missing example is a failure; start one with
``npr-comp script --from-graph graphs/NAME.json > examples/NAME.py`` and edit it into the
idiom a compositor would write (createNode with knob strings, nodes.Op(...)).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from npr_comp.cli import main as cli
from npr_comp.graph import load_graph
from npr_comp.io.exr import read_exr
from npr_comp.script import run_script
from npr_comp.testing import write_sphere_sequence

ROOT = Path(__file__).resolve().parents[1]
GRAPHS = sorted((ROOT / "graphs").glob("*.json"))
EXAMPLES = ROOT / "examples"
EXAMPLE_AOVS = ROOT / "example_aovs" / "shot.0001.exr"


def _example(graph: Path) -> Path:
    ex = EXAMPLES / f"{graph.stem}.py"
    if not ex.exists():
        pytest.skip(f"examples/{ex.name} missing (reported by test_every_graph_has_an_example)")
    return ex


@pytest.fixture(scope="module")
def seq(tmp_path_factory) -> str:
    return write_sphere_sequence(tmp_path_factory.mktemp("aovs"), [1])


def test_every_graph_has_an_example():
    assert GRAPHS, "no graphs/*.json found"
    missing = [g.stem for g in GRAPHS if not (EXAMPLES / f"{g.stem}.py").exists()]
    assert not missing, (
        f"graphs without a Nuke-style example: {', '.join(missing)}; write examples/<name>.py for each "
        "(start from: npr-comp script --from-graph graphs/<name>.json > examples/<name>.py)"
    )


@pytest.mark.parametrize("path", GRAPHS, ids=[p.stem for p in GRAPHS])
def test_example_builds_the_same_document(path):
    built = run_script(_example(path)).graph().to_dict()
    want = load_graph(path).to_dict()
    assert list(built["nodes"]) == list(want["nodes"]), "nodes (in order)"
    for name, node in want["nodes"].items():
        assert built["nodes"][name] == node, f"node '{name}'"
    assert built == want


def _render(cmd: list[str], sets: list[str], capsys) -> tuple[int, str]:
    args = [*cmd, "-q"]
    for s in sets:
        args += ["--set", s]
    rc = cli(args)
    return rc, capsys.readouterr().err


@pytest.mark.parametrize("path", GRAPHS, ids=[p.stem for p in GRAPHS])
def test_example_renders_the_same_pixels(path, seq, tmp_path, capsys):
    ex = _example(path)
    g = load_graph(path)
    reads, writes = g.nodes_of_op("Read"), g.nodes_of_op("Write")

    def sets(side: str, input_: str | None) -> list[str]:
        out = [f"{w}.file={tmp_path / side / w}.####.exr" for w in writes]
        return out + ([f"{r}.file={input_}" for r in reads] if input_ else [])

    # the small synthetic sequence first; the bundled example AOVs if the graph needs AOVs it lacks
    input_: str | None = seq
    rc, err = _render(["run", str(path), "-F", "1"], sets("json", input_), capsys)
    if rc and EXAMPLE_AOVS.exists():
        input_ = None
        rc, err = _render(["run", str(path), "-F", "1"], sets("json", input_), capsys)
    assert rc == 0, f"npr-comp run {path.name}: {err}"
    rc, err = _render(["script", str(ex), "-x", "-F", "1"], sets("script", input_), capsys)
    assert rc == 0, f"npr-comp script {ex.name} -x: {err}"
    a = sorted(p.name for p in (tmp_path / "json").iterdir())
    b = sorted(p.name for p in (tmp_path / "script").iterdir())
    assert a == b and a, f"written files differ: {a} vs {b}"
    for name in a:
        x, y = read_exr(tmp_path / "json" / name), read_exr(tmp_path / "script" / name)
        assert list(x) == list(y), name
        for c in x:
            np.testing.assert_array_equal(x[c], y[c], err_msg=f"{name}: channel {c}")
