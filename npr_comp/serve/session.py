"""The graph a ``npr-comp serve`` edits: its document, its evaluator, previews, save and export.

One :class:`Session` per server. Edits replace the document after validation; the evaluator is
kept across edits (its cache is keyed by content, so an edit recomputes only the nodes downstream
of it, and a frame computed once is served again). Previews never run a sink: a Write is shown by
its input, so the server writes nothing but the graph file it was started with and the Nuke-style
script beside it.
"""

from __future__ import annotations

import copy
import threading
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np

from ..errors import GraphError, ParamError, one_line
from ..evaluate import Evaluator, frames_for
from ..graph import Graph, load_graph, ref_node
from ..image import Image
from ..io.atomic import write_text
from ..io.images import png_bytes, srgb_encode
from ..registry import registry

__all__ = ["Session", "error_line", "check_frame"]


def error_line(e: BaseException) -> str:
    """The words the CLI prints for an error: ``npr-comp: error: <one line>``."""
    return f"npr-comp: error: {one_line(str(e))}"


class Session:
    """The graph being edited.

    Parameters
    ----------
    path : path
        The graph file (``Save`` writes it; the script export goes beside it as ``.py``).
    input : str, optional
        A frame pattern replacing the file of the graph's Read (as ``npr-comp run --input``), for
        the previews only; saved documents keep their own.
    frames : str, optional
        The frame range of the slider (default: the graph's, else the Read's frames on disk).
    """

    def __init__(self, path: str | Path, *, input: str | None = None, frames: str | None = None) -> None:
        self.path = Path(path).resolve()
        self.graph = load_graph(self.path)
        self.input = str(Path.cwd() / input) if input else None
        self.lock = threading.Lock()
        preview = self._preview_graph(self.graph)
        self.evaluator = Evaluator(preview)
        self.frames = frames_for(preview, frames) or [None]

    # -- the document ------------------------------------------------------------------------------
    def document(self) -> dict[str, Any]:
        """The graph document as it would be saved."""
        return self.graph.to_dict()

    def replace(self, doc: Any) -> None:
        """Replace the document after validation (the evaluator's cache is kept).

        Raises
        ------
        GraphError
            With every problem and its JSON path.
        """
        if not isinstance(doc, dict):
            raise GraphError(["(root): expected a JSON object (the graph document)"])
        g = Graph.from_dict(copy.deepcopy(doc), source=self.path)
        with self.lock:
            self.graph = g
            self.evaluator.graph = self._preview_graph(g)

    def _preview_graph(self, g: Graph) -> Graph:
        pg = g.copy()
        pg.source = self.path
        if self.input:
            reads = pg.file_nodes("reads")
            if len(reads) == 1:
                pg.nodes[reads[0]].params["file"] = self.input
        return pg

    def layout(self) -> dict[str, Any]:
        """The DAG for the page: nodes with a column (topological generation) and a row, and edges."""
        dag = self.graph.dag()
        outputs = set(self.graph.output_nodes())
        nodes = []
        for col, gen in enumerate(nx.topological_generations(dag)):
            for row, n in enumerate(sorted(gen)):
                spec = self.graph.nodes[n]
                nodes.append({"name": n, "op": spec.op, "col": col, "row": row, "disable": spec.disable,
                              "output": n in outputs})
        edges = [{"from": u, "to": v, "inputs": d["inputs"]} for u, v, d in dag.edges(data=True)]
        return {"nodes": nodes, "edges": edges}

    # -- previews ----------------------------------------------------------------------------------
    def _shown(self, node: str) -> str:
        """The node whose result a preview of ``node`` shows: a sink (Write) is shown by its input."""
        if node not in self.graph.nodes:
            raise ParamError(f"no node '{node}'; nodes: {', '.join(self.graph.nodes)}")
        while registry()[self.graph.nodes[node].op].sink:  # a validated graph is a DAG: this ends
            ups = list(self.graph.nodes[node].inputs.values())
            if not ups:
                raise ParamError(f"{node}: a sink without an input has nothing to show")
            node = ref_node(ups[0])[0]
        return node

    def result(self, node: str, frame: int | None) -> Image:
        """The node's result at ``frame`` (from the cache when nothing upstream changed)."""
        shown = self._shown(node)
        with self.lock:
            return self.evaluator.evaluate([shown], frame)[shown]

    def channels(self, node: str, frame: int | None) -> dict[str, Any]:
        """What a preview of the node can show: its channels and roles at ``frame``."""
        img = self.result(node, frame)
        return {"channels": list(img.names), "roles": {r: list(c) for r, c in img.meta.roles.items()},
                "shape": list(img.shape)}

    def preview(self, node: str, frame: int | None, channel: str = "") -> bytes:
        """An 8-bit sRGB PNG of the node's beauty (or of one channel or role, as grey) at ``frame``."""
        img = self.result(node, frame)
        h, w = img.shape
        if channel:
            if channel in img.names:
                planes = [img[channel]]
            elif img.has_role(channel):
                planes = [img[c] for c in img.role(channel)[:3]]
            else:
                raise ParamError(f"{node}: no channel or role '{channel}'; channels: {', '.join(img.names)}")
            data = np.dstack([np.nan_to_num(p, nan=0.0, posinf=1.0, neginf=0.0) for p in planes]).astype(np.float32)
            if data.shape[2] == 1:
                lo, hi = float(np.min(data)), float(np.max(data))
                data = (data - lo) / (hi - lo) if hi > lo and (lo < 0 or hi > 1) else data  # fit depth, ids
                data = np.repeat(data, 3, axis=2)
            elif data.shape[2] == 2:
                data = np.dstack([data, np.zeros((h, w, 1), np.float32)])
            rgb = np.clip(data, 0, 1)
        elif img.has_role("beauty"):
            from ..nodes._common import get_rgba

            rgba = get_rgba(img)
            a = np.clip(rgba[..., 3:4], 0, 1)
            rgb = np.clip(rgba[..., :3] + (1 - a) * 0.18, 0, 1)  # over mid grey, so alpha shows
            rgb = srgb_encode(rgb)
        else:
            raise ParamError(f"{node}: no beauty to show; pick a channel: {', '.join(img.names) or '(none)'}")
        return png_bytes(np.ascontiguousarray(np.rint(rgb * 255).astype(np.uint8)), level=1)

    # -- files -------------------------------------------------------------------------------------
    def save(self) -> str:
        """Write the document to the graph file, atomically; returns the path."""
        write_text(self.path, self.graph.dumps())
        return str(self.path)

    def export_script(self) -> str:
        """Write the Nuke-style Python script of the document beside the graph file; returns its path."""
        from ..script import to_python

        out = self.path.with_suffix(".py")
        write_text(out, to_python(self.graph))
        return str(out)

    def info(self) -> dict[str, Any]:
        return {"path": str(self.path), "frames": self.frames, "input": self.input}


def check_frame(value: str | None, frames: list[int | None]) -> int | None:
    """A preview's frame from the query string (default the first)."""
    if value in (None, ""):
        return frames[0]
    try:
        return int(value)
    except ValueError:
        raise ParamError(f"frame: expected an integer, got {value!r}") from None

