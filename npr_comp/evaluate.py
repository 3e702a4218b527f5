"""Evaluation: prune -> channel needs -> keys -> compute cache misses -> release.

:class:`Evaluator` evaluates a :class:`~npr_comp.graph.Graph` for one frame at
a time:

1. **Prune**: only the ancestors of the requested outputs are planned.
2. **Needs**: walking down-to-up, each connection gets the set of roles and
   channels the consumer needs (its declared needs, plus, through a
   passthrough input, whatever its own consumers need minus what it
   produces). A source (``Read``) receives the union, and loads only that.
3. **Keys** (as Gaffer's ``hash()``): a SHA-1 of op, op version, resolved
   params, the *keys* of the upstream results (never pixels), the frame for
   nodes that depend on it, a source's fingerprint (file path, size, mtime)
   and channel request. A frame-independent node (a paper texture, a ramp)
   gets the same key on every frame, so it computes once per sequence; a
   param edit changes the keys of that node and its downstream only.
4. **Compute** the nodes whose key is not cached; errors name node, op and
   frame.
5. **Release** (batch mode): a frame-dependent intermediate is dropped once
   its last consumer in the plan has run; frame-independent results stay.

:func:`run_frames` loops over frames, optionally in several processes
(``jobs``); results are identical to ``jobs=1`` because every random op is
seeded from (seed, frame).
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np

from . import registry as reg
from .errors import GraphError, NodeError, NprError
from .graph import Graph, ref_node
from .image import ROLES, Image
from .parallel import WorkerPool, available_memory, interrupts_deferred, process_context, tune_allocator

__all__ = ["Plan", "NodeEvent", "Evaluator", "RunReport", "run_frames", "run_views", "evaluate", "OpTimer",
           "set_library_threads", "FrameError", "explain_run"]

log = logging.getLogger("npr_comp")


def _needs_union(a: set[str], b: Iterable[str]) -> set[str]:
    a |= set(b)
    return a


def _minus_produced(needs: set[str], produces: Iterable[str]) -> set[str]:
    if reg.ALL in needs:
        return {reg.ALL}
    return needs - set(produces)


@dataclass
class Plan:
    """What one evaluation will do (independent of the frame).

    Attributes
    ----------
    order : list of str
        Node names in topological order (only those the outputs need).
    outputs : list of str
        The requested output nodes.
    params : dict
        Node -> resolved params (defaults overlaid with the document's).
    upstream : dict
        Node -> list of (input name, upstream node) actually connected.
    consumers : dict
        Node -> number of planned consumer connections.
    source_needs : dict
        Source node -> ``{"roles": set, "channels": set, "all": bool, "required": set}``
        (``required``: the roles some node cannot do without).
    frame_dependent : dict
        Node -> whether its result depends on the frame.
    keep : dict
        Node -> the roles and channels its consumers need of its result (its other channels are
        dropped once it is computed, so a plane no one downstream reads is freed early), or None
        to keep everything (an output, a sink, a consumer of every channel).
    steps : list of (str, str, int)
        What one frame evaluates, in order: ``(step, node, offset)``, the node at the frame plus
        ``offset`` (a node upstream of a time shift, :attr:`~npr_comp.registry.NodeType.time_offset`,
        runs at the shifted frame, and at several when several shifts reach it). The step of
        offset 0 is named as its node; others ``node@-1``. Without time shifts: the order.
    step_upstream : dict
        Step -> list of (input name, upstream step).
    step_consumers : dict
        Step -> number of consumer connections.
    step_node : dict
        Step -> its node.
    """

    order: list[str]
    outputs: list[str]
    params: dict[str, dict[str, Any]]
    upstream: dict[str, list[tuple[str, str]]]
    consumers: dict[str, int]
    source_needs: dict[str, dict[str, Any]]
    frame_dependent: dict[str, bool]
    keep: dict[str, frozenset[str] | None] = field(default_factory=dict)
    steps: list[tuple[str, str, int]] = field(default_factory=list)
    step_upstream: dict[str, list[tuple[str, str]]] = field(default_factory=dict)
    step_consumers: dict[str, int] = field(default_factory=dict)
    step_node: dict[str, str] = field(default_factory=dict)


def step_name(node: str, offset: int) -> str:
    """The step of ``node`` at frame offset ``offset``: the node's name for 0, else ``node@-1``, ``node@+2``.

    Examples
    --------
    >>> step_name("read", 0), step_name("read", -1), step_name("read", 2)
    ('read', 'read@-1', 'read@+2')
    """
    return node if offset == 0 else f"{node}@{offset:+d}"


def _steps(graph: Graph, order: list[str], upstream: dict[str, list[tuple[str, str]]], out_nodes: list[str],
           params: dict[str, dict[str, Any]]) -> tuple[list[tuple[str, str, int]], dict[str, list[tuple[str, str]]],
                                                       dict[str, int], dict[str, str]]:
    """The plan's steps: every node at each frame offset the outputs need it (see :class:`Plan`)."""
    types = reg.registry()
    shift = {}
    for n in order:
        nt = types[graph.nodes[n].op]
        shift[n] = int(nt.time_offset(params[n])) if (nt.time_offset and not graph.nodes[n].disable) else 0
    offs: dict[str, set[int]] = {n: set() for n in order}
    for o in out_nodes:
        offs[o].add(0)
    for n in reversed(order):
        for _, u in upstream[n]:
            offs[u] |= {x + shift[n] for x in offs[n]}
    steps = [(step_name(n, x), n, x) for n in order for x in sorted(offs[n])]
    step_up = {sid: [(i, step_name(u, x + shift[n])) for i, u in upstream[n]] for sid, n, x in steps}
    consumers = {sid: 0 for sid, _, _ in steps}
    for sid, _, _ in steps:
        for _, u in step_up[sid]:
            consumers[u] += 1
    return steps, step_up, consumers, {sid: n for sid, n, _ in steps}


def make_plan(graph: Graph, outputs: Sequence[str] | None = None) -> Plan:
    """Prune the graph to the outputs and work out channel needs.

    Raises
    ------
    GraphError
        If the graph is invalid.
    """
    graph.validate()
    out_nodes = graph.output_nodes(list(outputs) if outputs is not None else None)
    dag = graph.dag()
    needed: set[str] = set(out_nodes)
    for o in out_nodes:
        needed |= nx.ancestors(dag, o)
    # Disabled nodes only pull their input 0.
    sub = dag.subgraph(needed)
    order = [n for n in nx.lexicographical_topological_sort(sub)]
    types = reg.registry()
    params: dict[str, dict[str, Any]] = {}
    plan_params: dict[str, dict[str, Any]] = {}
    upstream: dict[str, list[tuple[str, str]]] = {}
    for n in order:
        spec = graph.nodes[n]
        nt = types[spec.op]
        plan_params[n] = nt.resolve_params(spec.params, f"nodes.{n}.params.")
        # what the plan reads of the knobs (needs, produces, views) is taken at frame 1 for animated ones;
        # the evaluator resolves and checks them at each frame
        params[n] = nt.params_at(plan_params[n], None, checked=False)
        ups = []
        for i, inp in enumerate(nt.inputs):
            if inp.name in spec.inputs and (not spec.disable or i == 0):
                ups.append((inp.name, ref_node(spec.inputs[inp.name])[0]))
        upstream[n] = ups
    # Re-prune: a disabled node's other inputs are not needed.
    live: set[str] = set(out_nodes)
    for n in reversed(order):
        if n in live:
            live |= {u for _, u in upstream[n]}
    order = [n for n in order if n in live]
    consumers = {n: 0 for n in order}
    for n in order:
        for _, u in upstream[n]:
            consumers[u] += 1
    # Needs, walking from the outputs up.
    out_needs: dict[str, set[str]] = {n: set() for n in order}
    # The part of the needs that some node requires (not only uses when present): a source may derive
    # a missing required AOV (normals from depth, say), never an optional one.
    out_required: dict[str, set[str]] = {n: set() for n in order}
    for o in out_nodes:
        if not types[graph.nodes[o].op].sink:
            out_needs[o].add(reg.ALL)  # a Python caller gets the whole image
    for n in reversed(order):
        spec = graph.nodes[n]
        nt = types[spec.op]
        for inp_name, u in upstream[n]:
            if spec.disable:
                _needs_union(out_needs[u], out_needs[n])
                _needs_union(out_required[u], out_required[n])
                continue
            inp = nt.inputs[nt.input_index(inp_name)]
            req, opt = inp.needs_for(params[n])
            need = req | opt
            if inp.passthrough:
                produced = nt.produces_for(params[n])
                need |= _minus_produced(out_needs[n], produced)
                req = req | (out_required[n] - set(produced))
            _needs_union(out_needs[u], need)
            _needs_union(out_required[u], req)
    source_needs = {}
    for n in order:
        nt = types[graph.nodes[n].op]
        if nt.is_source:
            needs = out_needs[n]
            source_needs[n] = {
                "all": reg.ALL in needs,
                "roles": {x for x in needs if x in ROLES},
                "channels": {x for x in needs if x not in ROLES and x not in (reg.ALL, reg.CAMERA)},
                "required": {x for x in out_required[n] if x in ROLES},
                "camera": reg.CAMERA in needs,
            }
    fd: dict[str, bool] = {}
    for n in order:
        nt = types[graph.nodes[n].op]
        own = (nt.frame_dependent(params[n]) or nt.animated(plan_params[n])) and not graph.nodes[n].disable
        fd[n] = own or any(fd[u] for _, u in upstream[n])
    keep: dict[str, frozenset[str] | None] = {}
    for n in order:
        needs = out_needs[n]
        keep[n] = None if (n in out_nodes or types[graph.nodes[n].op].sink or reg.ALL in needs) else frozenset(needs)
    steps, step_up, step_cons, step_node = _steps(graph, order, upstream, out_nodes, params)
    return Plan(order, out_nodes, {n: plan_params[n] for n in order}, upstream, consumers, source_needs, fd, keep,
                steps, step_up, step_cons, step_node)


def _plane_root(a: np.ndarray) -> int:
    """Identity of the buffer a plane views (its outermost ndarray base)."""
    while isinstance(a.base, np.ndarray):
        a = a.base
    return id(a)


def _owns_planes(image: Image, others: Iterable[Image]) -> bool:
    """Whether no image of ``others`` is ``image`` itself or holds (a view of) one of its planes."""
    mine = {_plane_root(a) for a in image.channels.values()}
    for o in others:
        if o is image or any(_plane_root(a) in mine for a in o.channels.values()):
            return False
    return True


def _pruned(image: Image, keep: frozenset[str] | None) -> Image:
    """``image`` with only the channels of the roles and channel names in ``keep`` (None: all)."""
    if keep is None:
        return image
    names: set[str] = set()
    for k in keep:
        if image.has_role(k):
            names.update(image.role(k))
        elif k in image.names:
            names.add(k)
    drop = [n for n in image.names if n not in names]
    return image.with_channels({}, drop=drop) if drop else image


@dataclass(frozen=True)
class NodeEvent:
    """One node's evaluation, reported to callbacks (for progress and profiling)."""

    node: str
    op: str
    frame: int | None
    seconds: float
    cached: bool
    category: str
    channels: tuple[str, ...] = ()


def _canon(v: Any) -> Any:
    if isinstance(v, float) and v != v:
        return "nan"
    return v


def _digest(obj: Any) -> str:
    text = json.dumps(obj, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha1(text.encode()).hexdigest()


@dataclass
class _Entry:
    image: Image
    frame_dependent: bool


class Evaluator:
    """Evaluates a graph frame by frame, with a cache across frames and edits.

    Parameters
    ----------
    graph : Graph
        The graph (may be edited between calls: keys follow the edits).
    release : bool
        Drop frame-dependent intermediates as soon as their last consumer
        ran (batch rendering). Keep them (default) for interactive use, so a
        downstream edit re-evaluated on the same frame reuses everything
        upstream.
    callbacks : sequence of callable
        Called with a :class:`NodeEvent` after every node.
    fixed : bool
        The graph will not be edited while this evaluator lives (a batch run): it is planned
        (validated, pruned, needs worked out) once per set of outputs, not at every frame.

    Attributes
    ----------
    computed : dict of str to int
        How many times each node computed (cache misses).
    hits : dict of str to int
        How many times each node was served from the cache.
    """

    def __init__(
        self,
        graph: Graph,
        *,
        release: bool = False,
        callbacks: Sequence[Callable[[NodeEvent], None]] = (),
        fixed: bool = False,
    ) -> None:
        self.graph = graph
        self.release = release
        self.callbacks = list(callbacks)
        self._cache: dict[str, _Entry] = {}
        self._frame: object = object()
        self.computed: dict[str, int] = {}
        self.hits: dict[str, int] = {}
        self._warned: set[str] = set()
        self.fixed = fixed
        self._plans: dict[tuple[str, ...] | None, Plan] = {}

    def clear(self) -> None:
        """Forget every cached result."""
        self._cache.clear()

    def evaluate(self, outputs: Sequence[str] | None = None, frame: int | None = None, *,
                 views: Sequence[str] = (), provided: Mapping[str, Image] | None = None,
                 steps: Sequence[str] | None = None) -> dict[str, Image]:
        """Evaluate outputs (graph output names or node names) for a frame.

        Parameters
        ----------
        outputs : sequence of str, optional
            Output or node names; default the graph's outputs.
        frame : int, optional
            The frame.
        views : sequence of str
            The views of a stereo run, hero first (see :func:`run_views`): the
            graph is evaluated once per view (``Context.view``; sources key
            and read by it), each sink taking the views as it declares
            (:meth:`~npr_comp.registry.NodeType.view_mode`). Empty: mono.
        provided : mapping, optional
            Results already made elsewhere (a cluster's other tasks), by step
            (:attr:`Plan.steps`, e.g. ``read@-1``): used as they are, and what only they
            needed is not evaluated.
        steps : sequence of str, optional
            Evaluate up to these steps of the plan of ``outputs`` and return them (by step)
            instead of the outputs (a cluster task making a shifted frame's input).

        Returns
        -------
        dict of str to Image
            Output node name -> its result.

        Raises
        ------
        GraphError
            The graph is invalid.
        NodeError
            A node failed with a user error; names node, op and frame.
        """
        key = tuple(outputs) if outputs is not None else None
        plan = self._plans.get(key) if self.fixed else None
        if plan is None:
            plan = make_plan(self.graph, outputs)
            if self.fixed:
                self._plans[key] = plan
        if frame != self._frame:
            # Results of other frames are no use any more; frame-independent ones are.
            self._cache = {k: e for k, e in self._cache.items() if not e.frame_dependent}
            self._frame = frame
        views = tuple(views)
        extra = (dict(provided or {}), list(steps) if steps is not None else None)
        if not views:
            return self._evaluate(plan, frame, None, (), {}, *extra)
        gathered: dict[str, dict[str, dict[str, Image | None]]] = {}
        out: dict[str, Image] = {}
        for v in views:
            res = self._evaluate(plan, frame, v, views, gathered, *extra)
            out.update({k: img for k, img in res.items() if v == views[0] or k not in out})
        return out

    def _evaluate(self, plan: Plan, frame: int | None, view: str | None, views: tuple[str, ...],
                  gathered: dict[str, dict[str, dict[str, Image | None]]], provided: Mapping[str, Image] | None = None,
                  targets: Sequence[str] | None = None) -> dict[str, Image]:
        """One view's evaluation (``view`` None: mono); ``gathered`` keeps gathering sinks' inputs across views;
        ``provided`` and ``targets`` as :meth:`evaluate`'s ``provided`` and ``steps``."""
        types = reg.registry()
        keys: dict[str, str] = {}
        live: dict[str, Image] = {}
        base_dir = self.graph.base_dir
        wanted = set(plan.outputs) if targets is None else set(targets)
        provided = provided or {}
        if provided or targets is not None:  # only what the targets need that is not given
            need: set[str] = set()
            todo = list(wanted)
            while todo:
                sid = todo.pop()
                if sid in need:
                    continue
                need.add(sid)
                if sid not in provided:
                    todo += [u for _, u in plan.step_upstream[sid]]
            steps = [st for st in plan.steps if st[0] in need]
            remaining = {sid: 0 for sid, _, _ in steps}
            for sid, _, _ in steps:
                if sid not in provided:
                    for _, u in plan.step_upstream[sid]:
                        remaining[u] += 1
        else:
            steps = plan.steps
            remaining = dict(plan.step_consumers)
        for sid, n, offset in steps:
            if sid in provided:
                live[sid] = provided[sid]
                at = frame + offset if (frame is not None and offset) else frame
                keys[sid] = _digest({"provided": sid, "frame": at, "view": view})
                continue
            spec = self.graph.nodes[n]
            nt = types[spec.op]
            params = plan.params[n]
            at = frame + offset if (frame is not None and offset) else frame  # the frame this step runs at
            if offset and frame is None:
                raise NodeError(n, spec.op, frame, GraphError(
                    f"a time shift ({offset:+d} frames) upstream of it needs a frame (give --frames)"))
            if not spec.disable and nt.animated(params):  # animated knobs: their values at this frame
                try:
                    params = nt.params_at(params, at, f"nodes.{n}.params.")
                except NprError as e:
                    raise NodeError(n, spec.op, at, e) from e
            ups = plan.step_upstream[sid]
            t0 = time.perf_counter()
            if spec.disable:
                keys[sid] = keys[ups[0][1]]
                live[sid] = live[ups[0][1]]
                cached = True
            else:
                ctx = reg.Context(
                    node=n,
                    op=spec.op,
                    frame=at,
                    base_dir=base_dir,
                    channels=plan.source_needs.get(n, {}),
                    view=view,
                    views=views,
                    _warned=self._warned,
                )
                keys[sid] = self._key(nt, n, params, ups, keys, at, plan, ctx)
                entry = None if nt.sink else self._cache.get(keys[sid])
                args = {name: None for name in (i.name for i in nt.inputs)}
                for inp_name, u in ups:
                    args[inp_name] = live[u]
                mode = nt.view_mode(params) if (nt.sink and views) else "each"
                if mode == "gather":
                    gathered.setdefault(sid, {})[str(view)] = dict(args)
                    if view == views[-1]:  # every view is in: the sink runs once, as the hero
                        first = next(iter(nt.inputs)).name if nt.inputs else None
                        ctx.view_inputs = {v: gathered[sid][v][first] for v in views} if first else {}
                        ctx.view = views[0]
                        args = gathered.pop(sid)[views[0]]
                    else:
                        entry = _Entry(next((a for a in args.values() if a is not None), Image({})), False)
                elif mode == "hero" and view != views[0]:
                    entry = _Entry(next((a for a in args.values() if a is not None), Image({})), False)
                if entry is not None:
                    live[sid] = entry.image
                    cached = True
                    self.hits[n] = self.hits.get(n, 0) + 1
                else:
                    ctx.pixel_scale = self._pixel_scale(args)
                    ctx.keep = plan.keep.get(n)
                    if self.release:
                        ctx.donated = self._donated(ups, remaining, wanted, plan, keys, live, gathered)
                    if nt.pixel_params:
                        params = nt.scale_params(params, ctx.pixel_scale, spec.absolute_pixels, _clamp_note(ctx))
                    result = _pruned(self._call(nt, ctx, args, params), plan.keep.get(n))
                    self.computed[n] = self.computed.get(n, 0) + 1
                    live[sid] = result
                    if not nt.sink:
                        self._cache[keys[sid]] = _Entry(result, plan.frame_dependent[n])
                    cached = False
            dt = time.perf_counter() - t0
            for cb in self.callbacks:
                cb(NodeEvent(n, spec.op, at, dt, cached, nt.category, live[sid].names))
            for _, u in ups:
                remaining[u] -= 1
                if remaining[u] == 0 and u not in wanted:
                    live.pop(u, None)
                    if self.release and plan.frame_dependent[plan.step_node[u]]:
                        self._cache.pop(keys[u], None)
        return {o: live[o] for o in (plan.outputs if targets is None else targets)}

    def _donated(self, ups: list[tuple[str, str]], remaining: Mapping[str, int], wanted: set[str], plan: Plan,
                 keys: Mapping[str, str], live: Mapping[str, Image],
                 gathered: Mapping[str, Mapping[str, Mapping[str, Image | None]]]) -> frozenset[str]:
        """The inputs whose images the node about to run may overwrite (see :attr:`Context.donated`).

        An input is donated when this node is the last to read it in this evaluation (one
        connection left, not an output), it is not kept across frames (frame-dependent: its
        cache entry goes now) and none of its planes is held by another live image, a cache
        entry or a gathered view. Its cache entry is dropped before the node runs.
        """
        counts: dict[str, int] = {}
        for _, u in ups:
            counts[u] = counts.get(u, 0) + 1
        out = []
        for name, u in ups:
            if counts[u] != 1 or remaining[u] != 1 or u in wanted or \
                    not plan.frame_dependent.get(plan.step_node.get(u, u), False):
                continue
            img = live[u]
            others = [im for k, im in live.items() if k != u]
            others += [e.image for k, e in self._cache.items() if k != keys[u]]
            others += [im for views in gathered.values() for args in views.values() for im in args.values()
                       if im is not None]
            if _owns_planes(img, others):
                self._cache.pop(keys[u], None)
                out.append(name)
        return frozenset(out)

    def _key(self, nt: reg.NodeType, n: str, params: Mapping[str, Any], ups: list[tuple[str, str]],
             keys: Mapping[str, str], frame: int | None, plan: Plan, ctx: reg.Context) -> str:
        parts: dict[str, Any] = {
            "op": nt.name,
            "version": nt.version,
            "params": {k: _canon(v) for k, v in params.items()},
            "inputs": [(i, keys[u]) for i, u in ups],
        }
        if nt.pixel_params:  # the scale itself follows from the inputs (their keys fix their size)
            parts["pixels"] = [self.graph.pixel_reference, sorted(self.graph.nodes[n].absolute_pixels)]
        if nt.frame_dependent(params):
            parts["frame"] = frame
        if nt.is_source and ctx.view is not None:
            parts["view"] = ctx.view
        if nt.is_source:
            sn = plan.source_needs.get(n, {})
            parts["needs"] = [sn.get("all"), sorted(sn.get("roles", ())), sorted(sn.get("channels", ())),
                              sorted(sn.get("required", ())), sn.get("camera", False)]
        keep = plan.keep.get(n)
        if keep is not None:  # the result holds only these: another plan may need more of it
            parts["keep"] = sorted(keep)
        if nt.fingerprint is not None:
            parts["fingerprint"] = nt.fingerprint(params, ctx)
        return _digest(parts)

    def _pixel_scale(self, args: Mapping[str, Image | None]) -> float:
        """Frame height of the node's first connected input over the graph's reference height (1 without inputs)."""
        for img in args.values():
            if img is not None and img.shape[0] > 0:
                return img.shape[0] / self.graph.pixel_reference
        return 1.0

    def _call(self, nt: reg.NodeType, ctx: reg.Context, args: Mapping[str, Image | None],
              params: Mapping[str, Any]) -> Image:
        try:
            result = nt.call(ctx, *args.values(), **params)
        except NodeError:
            raise
        except NprError as e:
            raise NodeError(ctx.node, ctx.op, ctx.frame, e) from e
        except Exception as e:  # a bug: keep the traceback, add where it happened
            e.add_note(f"in node '{ctx.node}' ({ctx.op}) at frame {ctx.frame}")
            raise
        if not isinstance(result, Image):
            raise TypeError(f"node type {nt.name} returned {type(result).__name__}, not Image")
        return result


def run_views(graph: Graph, frame: int | None = None, outputs: Sequence[str] | None = None, *,
              plan: Plan | None = None) -> tuple[str, ...]:
    """The views a run evaluates: ``()`` (mono) unless a sink it needs takes several (a ``%V`` pattern,
    a multi-view EXR); then every view its sources offer for ``frame``, hero first, in the order found.

    Examples
    --------
    >>> from npr_comp.graph import Graph
    >>> run_views(Graph.from_dict({"version": 1, "nodes": {"c": {"op": "Constant"}}, "outputs": {"main": "c"}}))
    ()
    """
    plan = plan if plan is not None else make_plan(graph, outputs)
    types = reg.registry()
    wants = any(types[graph.nodes[n].op].sink and not graph.nodes[n].disable
                and types[graph.nodes[n].op].view_mode(plan.params[n]) != "hero" for n in plan.order)
    if not wants:
        return ()
    found: list[str] = []
    for n in plan.order:
        nt = types[graph.nodes[n].op]
        if nt.source_views is None or graph.nodes[n].disable:
            continue
        ctx = reg.Context(node=n, op=nt.name, frame=frame, base_dir=graph.base_dir)
        for v in nt.source_views(plan.params[n], ctx):
            if v not in found:
                found.append(v)
    return tuple(found)


def _clamp_note(ctx: reg.Context) -> Callable[[str, float, float], None]:
    def note(name: str, wanted: float, used: float) -> None:
        ctx.warn_once(f"clamp:{name}", f"{name} scaled to this frame ({ctx.pixel_scale:.3g} x the reference height) "
                      f"would be {wanted:.4g}, outside its range: using {used:.4g}")
    return note


def evaluate(graph: Graph, outputs: Sequence[str] | None = None, frame: int | None = None) -> dict[str, Image]:
    """Evaluate a graph once (a fresh evaluator); see :meth:`Evaluator.evaluate`."""
    return Evaluator(graph).evaluate(outputs, frame)


# ---------------------------------------------------------------------------
# Frame loop
# ---------------------------------------------------------------------------


@dataclass
class RunReport:
    """What a run did.

    Attributes
    ----------
    frames : list
        Frames rendered, in frame order (they may complete in another: ``jobs`` > 1, or two
        frames in flight on threads).
    skipped : list of (frame, message)
        Frames skipped with ``skip_bad_frames``.
    seconds : float
        Wall time.
    op_seconds : dict
        Op -> total seconds, summed over frames (and workers).
    """

    frames: list[int | None] = field(default_factory=list)
    skipped: list[tuple[int | None, str]] = field(default_factory=list)
    seconds: float = 0.0
    op_seconds: dict[str, float] = field(default_factory=dict)

    def record(self, frame: int | None, error: str | None, op_seconds: Mapping[str, float], *,
               skip_bad_frames: bool = False) -> None:
        """Add a worker's (or a task's) result for ``frame``: its timings, and the frame as written or
        skipped; an error without ``skip_bad_frames`` raises :class:`FrameError`."""
        for k, v in op_seconds.items():
            self.op_seconds[k] = self.op_seconds.get(k, 0.0) + v
        if error is None:
            self.frames.append(frame)
        elif skip_bad_frames:
            self.skipped.append((frame, error))
        else:
            raise FrameError(error)

    def log_summary(self, *, quiet: bool = False) -> None:
        """Say what was written (unless ``quiet``) and list the skipped frames (always)."""
        from .io.sequence import format_frames

        done = [f for f in self.frames if f is not None]
        if not quiet:
            what = f"{len(self.frames)} frame(s)" + (f" ({format_frames(sorted(done))})" if done else "")
            if log.isEnabledFor(logging.INFO):
                log.info("wrote %s in %.1f s", what, self.seconds)
            else:
                print(f"npr-comp: wrote {what} in {self.seconds:.1f} s")
        if self.skipped:
            frames_s = format_frames(sorted(f for f, _ in self.skipped if f is not None))
            log.warning("skipped %d bad frame(s): %s", len(self.skipped), frames_s)
            for f, msg in self.skipped:
                log.warning("  frame %s: %s", f, " ".join(msg.split()))


class OpTimer:
    """A node callback summing seconds per op (``op_seconds``), for ``--profile``."""

    def __init__(self) -> None:
        self.op_seconds: dict[str, float] = {}

    def __call__(self, ev: NodeEvent) -> None:
        self.op_seconds[ev.op] = self.op_seconds.get(ev.op, 0.0) + ev.seconds


_worker_state: dict[str, Any] = {}


def set_library_threads(threads: int | None) -> None:
    """Threads of OpenCV, OpenImageIO and OpenEXR in this process (None: leave them)."""
    if threads is None:
        return
    try:
        import cv2

        cv2.setNumThreads(threads)
    except ImportError:  # pragma: no cover
        pass
    try:
        import OpenImageIO as oiio

        oiio.attribute("threads", threads)
        oiio.attribute("exr_threads", threads)
    except ImportError:  # pragma: no cover
        pass
    try:
        import OpenEXR

        OpenEXR.set_global_thread_count(threads)
    except (ImportError, AttributeError):  # pragma: no cover
        pass


def batch_evaluator(doc: dict[str, Any], source: str | None, threads: int | None) -> tuple[Evaluator, OpTimer]:
    """A batch evaluator of a graph document for a frame worker (a process or a cluster task's thread),
    and the timer of its ops; the allocator is tuned and the libraries' threads set first."""
    tune_allocator()
    set_library_threads(threads)
    g = Graph.from_dict(doc, source=source)
    if source is not None:
        g.source = Path(source)
    timer = OpTimer()
    return Evaluator(g, release=True, callbacks=[timer], fixed=True), timer


def render_one(ev: Evaluator, timer: OpTimer, outputs: list[str] | None, frame: int | None,
               views: tuple[str, ...] = (), provided: Mapping[str, Image] | None = None
               ) -> tuple[int | None, str | None, dict[str, float]]:
    """One frame on a worker: ``(frame, error message or None, seconds per op)``."""
    timer.op_seconds = {}
    try:
        ev.evaluate(outputs, frame, views=views, provided=provided)
    except NprError as e:
        return frame, str(e), dict(timer.op_seconds)
    return frame, None, dict(timer.op_seconds)


def _worker_init(doc: dict[str, Any], source: str | None, outputs: list[str] | None,
                 threads: int | None, log_level: int, views: tuple[str, ...] = ()) -> None:
    logging.getLogger("npr_comp").setLevel(log_level)
    _worker_state["ev"], _worker_state["timer"] = batch_evaluator(doc, source, threads)
    _worker_state["outputs"] = outputs
    _worker_state["views"] = views


def _worker_frame(frame: int | None) -> tuple[int | None, str | None, dict[str, float]]:
    return render_one(_worker_state["ev"], _worker_state["timer"], _worker_state["outputs"], frame,
                      _worker_state["views"])


def run_frames(
    graph: Graph,
    frames: Sequence[int | None],
    *,
    outputs: Sequence[str] | None = None,
    jobs: int = 1,
    skip_bad_frames: bool = False,
    on_frame: Callable[[int | None, int, int], None] | None = None,
    callbacks: Sequence[Callable[[NodeEvent], None]] = (),
    client: Any = None,
) -> RunReport:
    """Evaluate outputs for every frame, in ``jobs`` processes or on a Dask cluster (``client``).

    Parameters
    ----------
    graph : Graph
        A valid graph.
    frames : sequence of int or None
        Frames to render (``[None]`` for a graph without sequences).
    outputs : sequence of str, optional
        Outputs to evaluate (all the graph's outputs by default).
    jobs : int
        Worker processes; 1 renders in this process. Each of ``jobs``
        processes gets ``max(1, cpu_count // jobs)`` library threads.
    skip_bad_frames : bool
        Go on after a frame fails with a user error; the failures are in
        :attr:`RunReport.skipped`.
    on_frame : callable, optional
        ``on_frame(frame, done, total)`` after each frame (progress).
    callbacks : sequence of callable
        Per-node callbacks (``jobs == 1`` only).
    client : distributed.Client, optional
        Render the frames as tasks on this Dask cluster (:mod:`npr_comp.cluster`) instead of
        here; ``jobs`` is then unused.

    Raises
    ------
    NprError
        The first failing frame's error (unless ``skip_bad_frames``).
    """
    plan = make_plan(graph, outputs)  # validate once, up front, in this process
    if len(frames) > 1:
        types = reg.registry()
        for n in plan.order:
            nt = types[graph.nodes[n].op]
            if nt.sink and not graph.nodes[n].disable and plan.frame_dependent[n] \
                    and not nt.frame_dependent(plan.params[n]):
                raise GraphError(
                    f"nodes.{n}: {nt.name} '{n}' would write the same file for each of the {len(frames)} frames; "
                    "give its file a frame token (shot.####.exr) or render one frame"
                )
    report = RunReport()
    t0 = time.perf_counter()
    total = len(frames)
    outs = list(outputs) if outputs is not None else None
    views = run_views(graph, frames[0] if frames else None, outs, plan=plan)
    if views:
        log.info("views %s (hero first)", ", ".join(views))
    if frames:
        preflight(graph, plan, frames[0], views)
    cpus = os.cpu_count() or 1
    tune_allocator()
    if client is not None:
        from .cluster import run_on_cluster

        run_on_cluster(client, graph, frames, outputs=outs, views=views, report=report,
                       skip_bad_frames=skip_bad_frames, on_frame=on_frame, plan=plan)
    elif jobs <= 1 or total <= 1:
        set_library_threads(cpus)  # OpenEXR's binding decodes on one thread unless told
        flight = frames_in_flight(graph, plan, total) if not callbacks else 1
        if flight > 1:
            _run_overlapped(graph, frames, outs, views, flight, skip_bad_frames, on_frame, report)
        else:
            timer = OpTimer()
            ev = Evaluator(graph, release=True, callbacks=[timer, *callbacks], fixed=True)
            for i, f in enumerate(frames):
                try:
                    ev.evaluate(outs, f, views=views)
                    report.frames.append(f)
                except NprError as e:
                    if not skip_bad_frames:
                        raise
                    report.skipped.append((f, str(e)))
                if on_frame:
                    on_frame(f, i + 1, total)
            report.op_seconds = timer.op_seconds
    else:
        threads = max(1, cpus // jobs)
        src = str(graph.source) if graph.source else None
        init = (graph.to_dict(), src, outs, threads, logging.getLogger("npr_comp").level, views)
        done = 0
        # Workers die with this process (kill -9 included), ignore Ctrl-C (this process handles
        # it), and are stopped (SIGTERM, then SIGKILL) and reaped when the block is left on an
        # error or an interrupt: see parallel.WorkerPool.
        with WorkerPool(min(jobs, total), _worker_frame, initializer=_worker_init, initargs=init,
                        context=process_context(("npr_comp.preload",))) as pool:
            for f, err, secs in pool.imap_unordered(frames):
                done += 1
                report.record(f, err, secs, skip_bad_frames=skip_bad_frames)
                if on_frame:
                    on_frame(f, done, total)
    report.frames.sort(key=lambda f: (f is None, f if f is not None else 0))
    report.skipped.sort(key=lambda x: (x[0] is None, x[0] if x[0] is not None else 0))
    report.seconds = time.perf_counter() - t0
    return report


def explain_run(graph: Graph, frames: Sequence[int | None], outputs: Sequence[str] | None = None, *,
                plan: Plan | None = None) -> list[str]:
    """What a run of ``frames`` would do, in lines, from the plan, the headers and the file system
    alone (``npr-comp run --dry-run``): nothing is computed or written.

    The frames; the nodes evaluated, in order, and those computed once for the whole sequence
    (their result does not depend on the frame, so the cache serves every other frame); the views;
    and each node's own account (:attr:`~npr_comp.registry.NodeType.explain`: a reader's files,
    channels and parts, a writer's files and how many exist).
    """
    from .io.sequence import format_frames

    plan = plan or make_plan(graph, outputs)
    types = reg.registry()
    nums = [f for f in frames if f is not None]
    lines = [f"frames: {format_frames(nums) if nums else 'a single image'} ({len(frames)})"]
    views = run_views(graph, frames[0] if frames else None, outputs, plan=plan)
    if views:
        lines.append(f"views: {', '.join(views)} (hero first)")
    live = [n for n in plan.order if not graph.nodes[n].disable]
    lines.append(f"nodes evaluated ({len(live)}), in order: " + ", ".join(f"{n} ({graph.nodes[n].op})" for n in live))
    once = [n for n in live if not plan.frame_dependent[n]]
    if len(frames) > 1:
        lines.append("computed once for the sequence (the cache serves the other frames): "
                     + (", ".join(once) if once else "none (every node depends on the frame)"))
    shifted = [(n, x) for _, n, x in plan.steps if x]
    if shifted:
        lines.append("evaluated at other frames too (time shifts): "
                     + ", ".join(f"{n} at frame {x:+d}" for n, x in shifted))
    off = [n for n in plan.order if graph.nodes[n].disable]
    if off:
        lines.append(f"disabled (passed through): {', '.join(off)}")
    for n in live:
        nt = types[graph.nodes[n].op]
        if nt.explain is None:
            continue
        ctx = reg.Context(node=n, op=nt.name, frame=frames[0] if frames else None, base_dir=graph.base_dir,
                          channels=plan.source_needs.get(n, {}), views=tuple(views), view=views[0] if views else None)
        for line in nt.explain(plan.params[n], ctx, list(frames)):
            lines.append(f"{n} ({nt.name}): {line}")
    return lines


def preflight(graph: Graph, plan: Plan, frame: int | None, views: Sequence[str] = ()) -> None:
    """Run the sources' header checks (``NodeType.preflight``) for ``frame``, before any frame renders.

    A graph whose inputs cannot serve it (a required AOV the files lack) fails here, in this
    process, in milliseconds, rather than in every worker after its start-up.

    Raises
    ------
    NodeError
        The first source's problem, as the frame would have raised it.
    """
    types = reg.registry()
    for n in plan.order:
        spec = graph.nodes[n]
        nt = types[spec.op]
        if nt.preflight is None or spec.disable:
            continue
        for view in (views or (None,)):
            ctx = reg.Context(node=n, op=spec.op, frame=frame, base_dir=graph.base_dir,
                              channels=plan.source_needs.get(n, {}), view=view, views=tuple(views))
            try:
                nt.preflight(plan.params[n], ctx)
            except NodeError:
                raise
            except NprError as e:
                raise NodeError(n, spec.op, frame, e) from e


def frames_in_flight(graph: Graph, plan: Plan, total: int) -> int:
    """How many frames one process renders at once, on threads: ``min(2, cpus, total)``, or 1 when a
    node of the plan cannot run on two threads at once (:attr:`NodeType.threads`: the renderer).

    Two frames in flight let the reading of one, the compute of the other and the writing of a
    third overlap: EXR inflate, PNG deflate, OpenCV and most NumPy release the GIL.
    """
    types = reg.registry()
    if total <= 1 or not all(types[graph.nodes[n].op].threads for n in plan.order):
        return 1
    return max(1, min(2, os.cpu_count() or 1, total))


def _peak_rss() -> int:
    """This process's peak resident memory so far, in bytes (0 where unknown)."""
    try:
        import resource

        return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024
    except (ImportError, OSError):  # pragma: no cover
        return 0


def _fits(flight: int, frame_bytes: int) -> int:
    """How many frames of ``frame_bytes`` peak memory each may be in flight, at most ``flight``:
    those whose extra copies fit in 80 % of the memory available now."""
    avail = available_memory()
    if avail is None or frame_bytes <= 0:
        return flight
    fit = 1 + int(0.8 * avail // frame_bytes)
    if fit < flight:
        log.info("one frame at a time: a frame takes %d MiB at its peak and %d MiB are available",
                 frame_bytes >> 20, avail >> 20)
    return max(1, min(flight, fit))


def _run_overlapped(graph: Graph, frames: Sequence[int | None], outs: list[str] | None, views: tuple[str, ...],
                    flight: int, skip_bad_frames: bool, on_frame: Callable[[int | None, int, int], None] | None,
                    report: RunReport) -> None:
    """Render ``frames`` in this process, ``flight`` at a time on threads, each with its own Evaluator.

    Frames start in order; a failure stops new frames from starting (unless ``skip_bad_frames``) and
    the frames already running finish (their files are complete), then the earliest failed frame's
    error is raised. Ctrl-C does the same: the running frames end, then ``KeyboardInterrupt``.
    """
    from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait

    local = threading.local()
    timers: list[OpTimer] = []
    lock = threading.Lock()
    warned: set[str] = set()  # one warning per run, not per thread

    def work(f: int | None) -> None:
        ev = getattr(local, "ev", None)
        if ev is None:
            timer = OpTimer()
            with lock:
                timers.append(timer)
            ev = local.ev = Evaluator(graph, release=True, callbacks=[timer], fixed=True)
            ev._warned = warned
        ev.evaluate(outs, f, views=views)

    total = len(frames)
    todo = iter(enumerate(frames))
    running: dict[Future[None], tuple[int, int | None]] = {}
    failed: list[tuple[int, int | None, NprError]] = []
    done = 0
    ex = ThreadPoolExecutor(max_workers=flight, thread_name_prefix="npr-frame")

    def start_next() -> bool:
        for i, f in todo:
            running[ex.submit(work, f)] = (i, f)
            return True
        return False

    def finish(fut: Future[None]) -> None:
        nonlocal done
        i, f = running.pop(fut)
        err = fut.exception()
        if err is None:
            report.frames.append(f)
        elif isinstance(err, NprError):
            if skip_bad_frames:
                report.skipped.append((f, str(err)))
            else:
                failed.append((i, f, err))
        else:
            raise err
        done += 1
        if on_frame:
            on_frame(f, done, total)

    try:
        # the first frame alone: what it took of memory says whether two fit at once (an 8K frame of
        # the outline look peaks at ~5 GB: two in flight would need twice that)
        before = _peak_rss()
        start_next()
        while running:
            finished, _ = wait(list(running), return_when=FIRST_COMPLETED)
            for fut in finished:
                finish(fut)
                if done == 1 and flight > 1:
                    flight = _fits(flight, _peak_rss() - before)
                while not failed and len(running) < flight and start_next():
                    pass
    except BaseException:
        # Ctrl-C or an unexpected error: start nothing more; the frames running end whole (a second
        # Ctrl-C meanwhile is held), then the exception goes on
        with interrupts_deferred(reraise=False):
            wait(list(running))
            ex.shutdown(wait=True, cancel_futures=True)
        raise
    ex.shutdown(wait=True)
    for t in timers:
        for k, v in t.op_seconds.items():
            report.op_seconds[k] = report.op_seconds.get(k, 0.0) + v
    if failed:
        raise min(failed, key=lambda x: x[0])[2]


class FrameError(NprError):
    """A frame failed in a worker process or a cluster task (the message is the worker's error)."""


def frames_for(graph: Graph, spec: str | None) -> list[int | None]:
    """The frames to render: ``spec``, else the graph's ``frames``, else the range the sources' sequences
    cover on disk (``NodeType.frames_on_disk``: the Read's file pattern).

    The range runs from the first to the last frame found, so a frame missing in between is an
    error naming it (or a skipped frame with ``skip_bad_frames``), not a silent gap.

    Raises
    ------
    GraphError, SequenceError
        When nothing says which frames to render.
    """
    from .io import sequence

    if spec:
        return list(sequence.parse_frames(spec))
    if graph.frames:
        return list(sequence.parse_frames(graph.frames))
    lo: int | None = None
    hi: int | None = None
    types = reg.registry()
    for n, s in graph.nodes.items():
        nt = types.get(s.op)
        if nt is None or nt.frames_on_disk is None:
            continue
        params = {**nt.resolved_defaults(), **s.params}
        frames = nt.frames_on_disk(params, reg.Context(node=n, op=s.op, base_dir=graph.base_dir))
        if frames:
            lo = frames[0] if lo is None else max(lo, frames[0])
            hi = frames[-1] if hi is None else min(hi, frames[-1])
    if lo is None or hi is None:
        return [None]
    if hi < lo:
        raise GraphError("the input sequences share no frames on disk; give --frames")
    # The whole range: a frame missing inside it is reported (or skipped), never silently dropped.
    return list(range(lo, hi + 1))
