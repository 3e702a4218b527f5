"""``npr-comp validate GRAPH``: check a graph document, reporting every problem."""

from __future__ import annotations

import argparse
import sys

from ..errors import GraphError
from ..graph import load_graph

NAME = "validate"
HELP = "Check graph documents against the schema and the node registry; list every problem."


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("graphs", nargs="+", metavar="GRAPH", help="Graph document(s).")


def main(args: argparse.Namespace) -> int:
    bad = 0
    for path in args.graphs:
        try:
            g = load_graph(path)
        except GraphError as e:
            bad += 1
            print(f"npr-comp: error: {path}: {len(e.problems)} problem(s)", file=sys.stderr)
            for p in e.problems:
                print(f"  {p}", file=sys.stderr)
            continue
        print(f"{path}: valid ({len(g.nodes)} nodes; outputs: {', '.join(g.outputs)})")
    return 1 if bad else 0
