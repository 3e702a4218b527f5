"""The README's examples stay true: its Nuke-style script saves exactly the JSON shown beside it,
and its library snippet runs."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", README, flags=re.S)


def test_readme_script_saves_the_json_beside_it(tmp_path, monkeypatch):
    from npr_comp import script

    code = next(b for b in _blocks("python") if "createNode" in b)
    shown = next(json.loads(b) for b in _blocks("json") if '"CelShade"' in b)
    monkeypatch.chdir(ROOT / "graphs")  # the script's relative paths are written for graphs/
    code = code.replace("nuke.execute(w, 1, 4)\n", "").replace('nuke.save("comp.json")', f'nuke.save({str(tmp_path / "c.json")!r})')
    with script.session():  # a fresh script, as `npr-comp script` gives
        exec(code, {})
    assert json.loads((tmp_path / "c.json").read_text()) == shown


def test_readme_library_snippet_runs(tmp_path, monkeypatch):
    code = next(b for b in _blocks("python") if "import npr_comp\n" in b)
    monkeypatch.chdir(ROOT)
    code = code.replace('"edges.png"', repr(str(tmp_path / "edges.png")))
    code = code.replace('npr_comp.run_graph("graphs/toon.json", "1-4")', "None")
    ns: dict = {}
    exec(code, ns)
    assert (tmp_path / "edges.png").exists()
    assert ns["edges"].dtype == np.float32 and ns["edges"].any()
    assert 0 <= float(ns["shadow"].min()) and float(ns["shadow"].max()) <= 1
