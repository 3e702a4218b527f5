"""Graph documents: schema, validation collecting every problem with its path, round trips."""

from __future__ import annotations

import json

import pytest

from npr_comp.errors import GraphError, InputError
from npr_comp.graph import Graph, load_graph, structural_problems


def base() -> dict:
    return {
        "version": 1,
        "nodes": {
            "read": {"op": "Read", "params": {"file": "in.####.exr"}},
            "lines": {"op": "Outline", "inputs": {"image": "read"}, "params": {"width": 2.0}},
            "write": {"op": "Write", "inputs": {"image": "lines"}, "params": {"file": "out.####.png"}},
        },
        "outputs": {"main": "write"},
    }


def problems_of(doc: dict) -> list[str]:
    with pytest.raises(GraphError) as ei:
        Graph.from_dict(doc)
    return ei.value.problems


def test_valid_graph_round_trips_exactly():
    d = base()
    g = Graph.from_dict(d)
    assert g.to_dict() == d
    assert Graph.from_dict(json.loads(g.dumps())).to_dict() == d


def test_structure_errors_have_paths():
    d = base()
    d["nodes"]["lines"]["bogus"] = 1
    d["outputs"] = {}
    d["nodes"]["bad name!"] = {"op": "Read"}
    probs = structural_problems(d)
    text = "\n".join(probs)
    assert "nodes.lines: unknown key" in text
    assert "outputs" in text
    assert "bad name!" in text


def test_every_registry_problem_reported_at_once():
    d = base()
    d["nodes"]["lines"]["params"] = {"width": -3, "colour": [0, 0, 0]}
    d["nodes"]["lines"]["inputs"] = {"imag": "read"}
    d["nodes"]["write"]["inputs"] = {"image": "nowhere"}
    d["nodes"]["extra"] = {"op": "Outlien", "inputs": {"image": "read"}}
    d["nodes"]["m"] = {"op": "Merge", "inputs": {"B": "read"}}
    d["outputs"]["second"] = "ghost"
    probs = problems_of(d)
    text = "\n".join(probs)
    assert "nodes.lines.params.width: -3.0 is out of range [0.0, 256.0]" in text
    assert "nodes.lines.params.colour: unknown knob for Outline (did you mean 'color'?)" in text
    assert "nodes.lines.inputs.imag: Outline has no input 'imag' (did you mean 'image'?)" in text
    assert "nodes.lines.inputs.image: missing required input 'image' of Outline" in text
    assert "nodes.write.inputs.image: dangling reference 'nowhere'" in text
    assert "nodes.extra.op: unknown op 'Outlien' (did you mean 'Outline'?)" in text
    assert "nodes.m.inputs.A: missing required input 'A' of Merge" in text
    assert "outputs.second: dangling reference 'ghost'" in text
    assert len(probs) == 8


def test_cycle_detected():
    d = base()
    d["nodes"]["a"] = {"op": "Grade", "inputs": {"image": "b"}}
    d["nodes"]["b"] = {"op": "Grade", "inputs": {"image": "a"}}
    probs = problems_of(d)
    assert any(p.startswith("nodes: cycle ") and "a" in p and "b" in p for p in probs)


def test_choice_and_type_errors():
    d = base()
    d["nodes"]["write"]["params"]["compression"] = "zipp"
    d["nodes"]["write"]["params"]["bits"] = "eight"
    text = "\n".join(problems_of(d))
    assert "compression: \"zipp\" is not one of" in text and "did you mean 'zip'" in text
    assert "bits: expected an integer" in text


def test_load_graph_errors(tmp_path):
    with pytest.raises(InputError, match="no such graph file"):
        load_graph(tmp_path / "nope.json")
    bad = tmp_path / "bad.json"
    bad.write_text('{"version": 1,\n "nodes": }')
    with pytest.raises(InputError, match="not valid JSON: .* line 2 column"):
        load_graph(bad)
    ok = tmp_path / "g.json"
    ok.write_text(json.dumps(base()))
    g = load_graph(ok)
    assert g.base_dir == tmp_path.resolve()


def test_save_is_atomic_and_exact(tmp_path):
    g = Graph.from_dict(base())
    p = tmp_path / "sub" / "g.json"
    g.save(p)
    assert json.loads(p.read_text()) == base()
    assert [x.name for x in p.parent.iterdir()] == ["g.json"]
