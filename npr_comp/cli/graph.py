"""``npr-comp graph GRAPH --dot``: the graph as Graphviz DOT (nodes by name and op, edges by input)."""

from __future__ import annotations

import argparse
import json
import sys

from ..graph import Graph, load_graph
from ..io.atomic import write_text

NAME = "graph"
HELP = "Export a graph document: --dot writes Graphviz DOT (render it with: dot -Tsvg)."


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("graph", help="Graph document (JSON).")
    p.add_argument("--dot", action="store_true", required=True, help="Write Graphviz DOT.")
    p.add_argument("--output", "-o", metavar="FILE", help="Write to this file (atomically) instead of standard output.")


def _q(text: str) -> str:
    """A DOT quoted string (JSON's escaping is DOT's for quotes and backslashes)."""
    return json.dumps(text, ensure_ascii=False)


def to_dot(graph: Graph) -> str:
    """The graph as a DOT digraph: one box per node (``name`` and ``op``; disabled nodes dashed,
    outputs doubled), one edge per connection labelled with the input's name.

    Examples
    --------
    >>> g = Graph.from_dict({"version": 1, "nodes": {"c": {"op": "Constant"},
    ...     "g": {"op": "Grade", "inputs": {"image": "c"}}}, "outputs": {"main": "g"}})
    >>> print(to_dot(g))
    digraph "npr_comp" {
      rankdir=LR;
      node [shape=box, style=rounded, fontname="Helvetica"];
      "c" [label="c\\nConstant"];
      "g" [label="g\\nGrade", peripheries=2];
      "c" -> "g" [label="image"];
    }
    """
    dag = graph.dag()
    outs = set(graph.output_nodes())
    lines = [f"digraph {_q(graph.source.stem if graph.source else 'npr_comp')} {{", "  rankdir=LR;",
             '  node [shape=box, style=rounded, fontname="Helvetica"];']
    for name, spec in graph.nodes.items():
        attrs = [f"label={_q(name + chr(10) + spec.op)}"]
        if spec.disable:
            attrs.append('style="rounded,dashed"')
        if name in outs:
            attrs.append("peripheries=2")
        lines.append(f"  {_q(name)} [{', '.join(attrs)}];")
    for up, down, data in dag.edges(data=True):
        lines.append(f"  {_q(up)} -> {_q(down)} [label={_q(', '.join(data['inputs']))}];")
    lines.append("}")
    return "\n".join(lines)


def main(args: argparse.Namespace) -> int:
    text = to_dot(load_graph(args.graph)) + "\n"
    if args.output:
        write_text(args.output, text)
    else:
        sys.stdout.write(text)
    return 0
