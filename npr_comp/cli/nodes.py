"""``npr-comp nodes``: list node types, their inputs and knobs."""

from __future__ import annotations

import argparse
import json

from ..errors import ParamError
from ..registry import get, registry

NAME = "nodes"
HELP = "List node types (--json: inputs, params with types, defaults, ranges)."


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("ops", nargs="*", metavar="OP", help="Only these ops (with their knobs).")
    p.add_argument("--json", action="store_true", help="Machine-readable description.")


def main(args: argparse.Namespace) -> int:
    reg = registry()
    try:
        types = [get(o) for o in args.ops] if args.ops else list(reg.values())
    except KeyError as e:
        raise ParamError(e.args[0]) from None
    if args.json:
        print(json.dumps({"nodes": [t.describe() for t in types]}, indent=2))
        return 0
    width = max(len(t.name) for t in types)
    for t in types:
        print(f"{t.name:<{width}}  [{t.category}]  {t.doc}")
        if args.ops:
            for i, inp in enumerate(t.inputs):
                req = "" if inp.required else " (optional)"
                print(f"    input {i} {inp.name}{req}: {inp.doc}")
            for p in t.params:
                d = p.describe()
                rng = ""
                if "min" in d or "max" in d:
                    rng = f" [{d.get('min', '-inf')}, {d.get('max', 'inf')}]"
                if "choices" in d:
                    rng = " {" + ", ".join(d["choices"]) + "}"
                unit = f" {p.unit}" if p.unit else ""
                print(f"    {p.name} ({p.type}{rng}{unit}) = {json.dumps(p.default)}: {p.doc}")
    return 0
