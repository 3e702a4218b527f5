"""A snapshot of the public API: node types (inputs, knobs with type, default, range, choices), the
``npr_comp`` namespace, op function signatures and the scripting names.

Renaming a knob or an op breaks users' graphs and scripts, so such a change must be deliberate:
the test fails and lists every difference. To accept them, regenerate the snapshot:

    NPR_UPDATE_SNAPSHOT=1 python -m pytest tests/test_api.py
    # or: python tests/test_api.py
"""

from __future__ import annotations

import inspect
import json
import os
import re
import sys
from pathlib import Path
from typing import Any

import pytest

SNAPSHOT = Path(__file__).resolve().parent / "data" / "api_snapshot.json"
REGENERATE = "NPR_UPDATE_SNAPSHOT=1 python -m pytest tests/test_api.py   (or: python tests/test_api.py)"


def _signature(fn: Any) -> str:
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):  # pragma: no cover - builtins
        return "(...)"
    params = [p.replace(annotation=inspect.Parameter.empty) for p in sig.parameters.values()]
    text = str(sig.replace(parameters=params, return_annotation=inspect.Signature.empty))
    return re.sub(r" at 0x[0-9a-fA-F]+", "", text)  # object defaults: no addresses


def current_api() -> dict[str, Any]:
    """The public API as plain JSON data."""
    import npr_comp
    from npr_comp import api, script
    from npr_comp.registry import registry

    nodes = {}
    for name, t in registry().items():
        if not t.module.startswith("npr_comp."):
            continue  # node types that tests register for themselves
        params = []
        for p in t.params:
            d: dict[str, Any] = {"name": p.name, "type": p.type, "default": p.default}
            if p.min is not None:
                d["min"] = p.min
            if p.max is not None:
                d["max"] = p.max
            if p.choices is not None:
                d["choices"] = list(p.choices)
            params.append(d)
        nodes[name] = {
            "inputs": [{"name": i.name, "required": i.required} for i in t.inputs],
            "params": params,
        }
    # submodules are attributes of the package once imported: not part of the namespace's API
    names = sorted(n for n in dir(npr_comp) if not n.startswith("_") and not inspect.ismodule(getattr(npr_comp, n)))
    functions = {n: _signature(getattr(api, n)) for n in names
                 if inspect.isfunction(getattr(api, n, None))}
    return {
        "regenerate": REGENERATE,
        "nodes": nodes,
        "names": names,
        "functions": functions,
        "script": sorted(script.__all__),
    }


def _dumps(api: dict[str, Any]) -> str:
    """JSON with one line per knob, input list, name and signature (readable diffs)."""
    def one(v: Any) -> str:
        return json.dumps(v, default=str)

    lines = ["{", f' "regenerate": {one(api["regenerate"])},', ' "nodes": {']
    ops = list(api["nodes"].items())
    for i, (op, t) in enumerate(ops):
        lines.append(f"  {one(op)}: {{")
        lines.append(f'   "inputs": {one(t["inputs"])},')
        lines.append('   "params": [')
        lines += [f"    {one(p)}" + ("," if j < len(t["params"]) - 1 else "") for j, p in enumerate(t["params"])]
        lines.append("   ]")
        lines.append("  }" + ("," if i < len(ops) - 1 else ""))
    lines.append(" },")
    lines.append(' "names": [')
    lines += [f"  {one(n)}" + ("," if j < len(api["names"]) - 1 else "") for j, n in enumerate(api["names"])]
    lines.append(" ],")
    lines.append(' "functions": {')
    fns = list(api["functions"].items())
    lines += [f"  {one(k)}: {one(v)}" + ("," if j < len(fns) - 1 else "") for j, (k, v) in enumerate(fns)]
    lines.append(" },")
    lines.append(f' "script": {one(api["script"])}')
    lines.append("}")
    return "\n".join(lines) + "\n"


def write_snapshot() -> None:
    SNAPSHOT.parent.mkdir(parents=True, exist_ok=True)
    SNAPSHOT.write_text(_dumps(current_api()))


def _diff(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    out: list[str] = []

    def sets(what: str, a: list[str], b: list[str]) -> None:
        for x in sorted(set(a) - set(b)):
            out.append(f"{what}: '{x}' removed")
        for x in sorted(set(b) - set(a)):
            out.append(f"{what}: '{x}' added")

    on, nn = old.get("nodes", {}), new["nodes"]
    sets("node type", list(on), list(nn))
    for op in sorted(set(on) & set(nn)):
        a, b = on[op], nn[op]
        if a["inputs"] != b["inputs"]:
            out.append(f"{op} inputs: {a['inputs']} -> {b['inputs']}")
        pa = {p["name"]: p for p in a["params"]}
        pb = {p["name"]: p for p in b["params"]}
        sets(f"{op} knob", list(pa), list(pb))
        for k in sorted(set(pa) & set(pb)):
            for f in sorted(set(pa[k]) | set(pb[k])):
                if pa[k].get(f) != pb[k].get(f):
                    out.append(f"{op}.{k} {f}: {json.dumps(pa[k].get(f))} -> {json.dumps(pb[k].get(f))}")
    sets("npr_comp name", old.get("names", []), new["names"])
    fo, fn = old.get("functions", {}), new["functions"]
    for k in sorted(set(fo) & set(fn)):
        if fo[k] != fn[k]:
            out.append(f"npr_comp.{k}{fo[k]} -> {k}{fn[k]}")
    sets("npr_comp.script name", old.get("script", []), new["script"])
    return out


def test_public_api_matches_the_snapshot():
    if os.environ.get("NPR_UPDATE_SNAPSHOT"):
        write_snapshot()
        pytest.skip(f"snapshot regenerated: {SNAPSHOT}")
    assert SNAPSHOT.exists(), f"no API snapshot; create it with: {REGENERATE}"
    old = json.loads(SNAPSHOT.read_text())
    new = json.loads(json.dumps(current_api(), default=str))
    if old != new:
        diffs = _diff(old, new) or ["(ordering or formatting only)"]
        pytest.fail(
            f"the public API changed ({len(diffs)} difference(s)):\n  " + "\n  ".join(diffs[:60])
            + ("\n  ..." if len(diffs) > 60 else "")
            + f"\nUsers' graphs and scripts depend on these names. If the change is deliberate, regenerate "
            f"the snapshot and commit it:\n  {REGENERATE}",
            pytrace=False,
        )


def test_top_level_api_has_the_documented_entry_points():
    import npr_comp
    from npr_comp import api

    for name in ("read_aovs", "write_image", "load_graph", "run_graph", "Graph", "Image", "NprError"):
        assert hasattr(npr_comp, name), name
    import importlib
    import pkgutil

    import npr_comp.ops as ops

    for m in pkgutil.iter_modules(ops.__path__):
        if m.name.startswith("_"):
            continue
        mod = importlib.import_module(f"npr_comp.ops.{m.name}")
        assert hasattr(mod, "__all__"), f"npr_comp.ops.{m.name} has no __all__"
        for n in mod.__all__:
            assert getattr(npr_comp, n) is getattr(mod, n) is api.OPS[n], f"npr_comp.{n}"


def test_diff_names_what_changed():
    new = current_api()
    old = json.loads(json.dumps(new, default=str))
    op = next(iter(old["nodes"]))
    if old["nodes"][op]["params"]:
        old["nodes"][op]["params"][0]["default"] = "something else"
        old["nodes"][op]["params"].append({"name": "gone", "type": "int", "default": 0})
    old["names"].append("old_function")
    diffs = _diff(old, json.loads(json.dumps(new, default=str)))
    assert "npr_comp name: 'old_function' removed" in diffs
    if new["nodes"][op]["params"]:
        assert f"{op} knob: 'gone' removed" in diffs
        assert any(d.startswith(f"{op}.{new['nodes'][op]['params'][0]['name']} default:") for d in diffs)


if __name__ == "__main__":
    write_snapshot()
    print(f"wrote {SNAPSHOT}", file=sys.stderr)
