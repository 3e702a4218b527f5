"""Frames on a Dask cluster: one task per frame, keyed by the graph's hash and the frame.

``npr-comp run GRAPH --scheduler tcp://HOST:PORT`` (or ``$DASK_SCHEDULER_ADDRESS``) sends the frames
to a running Dask scheduler; ``--scheduler local`` starts a :class:`distributed.LocalCluster` of
``-j`` worker processes for the run; the library takes ``run_graph(..., client=client)``. Dask is
imported only here, when it is used, so a local run's start-up does not grow.

* **Tasks.** Frame *f* of a graph is the task ``npr-frame-<hash>-<f>``, the hash covering the graph
  document, its folder and the outputs: the same frame of the same graph is the same task. Each
  task returns ``(frame, error or None, seconds per op)``; a user error (a damaged frame) is
  returned, not raised, so ``--skip-bad-frames`` works as with ``-j``.
* **Frame dependencies.** A node that shows its input at another frame (``TimeOffset``) makes the
  graph upstream of it run at the shifted frame (:attr:`~npr_comp.evaluate.Plan.steps`). That
  input, at each frame *g* some frame needs it, is a task of its own, ``npr-step-<hash>-<node>-<g>``,
  made once and handed to every frame task that needs it: the frame tasks depend on it (Dask passes
  its result), so nothing is computed twice and a frame waits only for the frames it reads.
* **Workers** keep one :class:`~npr_comp.evaluate.Evaluator` per graph and thread, so a
  frame-independent node (a paper texture, a ramp) computes once per worker, not once per frame;
  pixels are identical to ``-j 1`` (every random op is seeded from the seed and the frame).
* **Failures.** A worker that dies mid-frame loses only that frame's task, which the scheduler
  runs again elsewhere (Dask's own mechanism; a task that kills ``allowed-failures`` workers is
  given up); an exception is retried ``retries`` times. Nothing is half-written: every Write renames
  a finished temporary file into place.
* **Progress** comes from the futures as they complete.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from .errors import NprError, ParamError

__all__ = ["SCHEDULER_ENV", "scheduler_address", "dask_client", "graph_hash", "task_key", "shifted_inputs",
           "run_on_cluster", "StepFailed"]

log = logging.getLogger("npr_comp")

#: Dask's own environment variable for the scheduler's address (``tcp://host:8786``).
SCHEDULER_ENV = "DASK_SCHEDULER_ADDRESS"


def scheduler_address(flag: str | None) -> str | None:
    """The scheduler a run uses: ``--scheduler`` (an address or ``local``), else ``$DASK_SCHEDULER_ADDRESS``, else None.

    Examples
    --------
    >>> scheduler_address("local")
    'local'
    >>> scheduler_address("tcp://10.0.0.5:8786")
    'tcp://10.0.0.5:8786'
    >>> scheduler_address("10.0.0.5")
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: --scheduler '10.0.0.5': expected local or an address such as tcp://HOST:8786
    """
    value = flag if flag else os.environ.get(SCHEDULER_ENV) or None
    if value is None:
        return None
    if value != "local" and "://" not in value:
        where = "--scheduler" if flag else f"${SCHEDULER_ENV}"
        raise ParamError(f"{where} {value!r}: expected local or an address such as tcp://HOST:8786")
    return value


@contextmanager
def dask_client(address: str, jobs: int = 1, *, timeout: float = 20.0) -> Iterator[Any]:
    """A :class:`distributed.Client` for ``address``; ``local`` starts (and at the end stops) a
    :class:`distributed.LocalCluster` of ``jobs`` single-threaded worker processes on 127.0.0.1.

    Raises
    ------
    InputError
        The scheduler cannot be reached within ``timeout`` seconds (one line, with the address).
    """
    from .errors import InputError

    try:
        from distributed import Client, LocalCluster
    except ImportError as e:  # pragma: no cover - a dependency of the package
        raise InputError(f"--scheduler needs Dask distributed (pip install distributed): {e}") from None
    if address == "local":
        if jobs < 1:
            raise ParamError(f"-j {jobs}: expected at least 1")
        cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=":0", silence_logs=logging.ERROR)
        try:
            with Client(cluster) as client:
                yield client
        finally:
            cluster.close()
        return
    try:
        client = Client(address, timeout=timeout)
    except (OSError, TimeoutError) as e:
        raise InputError(f"--scheduler {address}: cannot reach the Dask scheduler ({' '.join(str(e).split())})") \
            from None
    try:
        yield client
    finally:
        client.close()


def graph_hash(doc: dict[str, Any], source: str | None, outputs: Sequence[str] | None) -> str:
    """A short SHA-1 of the graph document, its folder and the outputs: the key of the run's tasks.

    Examples
    --------
    >>> a = graph_hash({"version": 1, "nodes": {}}, "/shots/a.json", None)
    >>> a == graph_hash({"nodes": {}, "version": 1}, "/shots/a.json", None), len(a)
    (True, 12)
    """
    text = json.dumps({"doc": doc, "source": source, "outputs": list(outputs) if outputs else None},
                      sort_keys=True, default=str)
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def task_key(ghash: str, frame: int | None) -> str:
    """The Dask key of a frame's task, ``npr-frame-<hash>-<frame>``.

    Examples
    --------
    >>> task_key("0123456789ab", 7), task_key("0123456789ab", None)
    ('npr-frame-0123456789ab-7', 'npr-frame-0123456789ab-single')
    """
    return f"npr-frame-{ghash}-{'single' if frame is None else frame}"


# --------------------------------------------------------------------------- worker side
_LOCAL = threading.local()


class StepFailed:
    """A shifted input that could not be made (a user error): the frames that need it fail with its message."""

    def __init__(self, message: str) -> None:
        self.message = message


def _evaluator(doc: dict[str, Any], source: str | None, ghash: str) -> tuple[Any, Any]:
    """This thread's evaluator of the graph (made on first use, kept across tasks) and its timer."""
    from .evaluate import batch_evaluator

    held = getattr(_LOCAL, "held", None)
    if held is None or held[0] != ghash:
        held = (ghash, *batch_evaluator(doc, source, _worker_threads()))
        _LOCAL.held = held
    return held[1], held[2]


def _frame_task(doc: dict[str, Any], source: str | None, outputs: list[str] | None, views: tuple[str, ...],
                ghash: str, frame: int | None,
                provided: dict[str, Any] | None = None) -> tuple[int | None, str | None, dict[str, float]]:
    """Render one frame on a worker (one evaluator per graph and thread, reused across frames), with the
    shifted inputs other tasks made (``provided``, by step)."""
    failed = [p for p in (provided or {}).values() if isinstance(p, StepFailed)]
    if failed:
        return frame, failed[0].message, {}
    from .evaluate import render_one

    ev, timer = _evaluator(doc, source, ghash)
    return render_one(ev, timer, outputs, frame, views, provided)


def _step_task(doc: dict[str, Any], source: str | None, outputs: list[str] | None, ghash: str, step: str,
               frame: int | None) -> Any:
    """Make one shifted input: ``step`` of the plan (e.g. ``read@-1``) for base frame ``frame``."""
    ev, _ = _evaluator(doc, source, ghash)
    try:
        return ev.evaluate(outputs, frame, steps=[step])[step]
    except NprError as e:
        return StepFailed(str(e))


def _worker_threads() -> int:
    """Library threads for one task: the machine's cores over the worker's task threads."""
    cpus = os.cpu_count() or 1
    try:
        from distributed import get_worker

        nthreads = max(1, int(get_worker().state.nthreads))
    except (ImportError, ValueError, AttributeError):  # pragma: no cover - not on a worker
        nthreads = 1
    return max(1, cpus // nthreads)


# --------------------------------------------------------------------------- client side
def shifted_inputs(graph: Any, outputs: Sequence[str] | None = None, *, plan: Any = None) -> list[tuple[str, str, int]]:
    """The plan's steps that a step at another frame offset reads: ``(step, node, offset)``, each a
    task of its own per frame on a cluster (e.g. ``("read@-1", "read", -1)`` under a TimeOffset of -1).

    Examples
    --------
    >>> from npr_comp.graph import Graph
    >>> g = Graph.from_dict({"version": 1, "nodes": {"c": {"op": "Constant"},
    ...     "t": {"op": "TimeOffset", "inputs": {"image": "c"}, "params": {"offset": -2}}}, "outputs": {"main": "t"}})
    >>> shifted_inputs(g)
    [('c@-2', 'c', -2)]
    """
    from .evaluate import make_plan

    plan = plan or make_plan(graph, outputs)
    offset = {sid: x for sid, _, x in plan.steps}
    readers: dict[str, list[str]] = {}  # step -> the steps that read it
    for r, ups in plan.step_upstream.items():
        for _, u in ups:
            readers.setdefault(u, []).append(r)
    out = []
    for sid, node, x in plan.steps:
        if any(offset[r] != x for r in readers.get(sid, ())):
            out.append((sid, node, x))
    return out


def run_on_cluster(client: Any, graph: Any, frames: Sequence[int | None], *, outputs: Sequence[str] | None,
                   views: tuple[str, ...], report: Any, skip_bad_frames: bool = False,
                   on_frame: Callable[[int | None, int, int], None] | None = None, retries: int = 2,
                   plan: Any = None) -> None:
    """Render ``frames`` as tasks on ``client``'s cluster, filling ``report`` (a :class:`~npr_comp.evaluate.RunReport`).

    Raises
    ------
    NprError
        The first failing frame's error (unless ``skip_bad_frames``); the run's other tasks are cancelled.
    """
    from distributed import as_completed

    doc = graph.to_dict()
    source = str(graph.source) if graph.source else None
    outs = list(outputs) if outputs is not None else None
    ghash = graph_hash(doc, source, outs)
    boundary = shifted_inputs(graph, outs, plan=plan) if not views else []
    made: dict[tuple[str, int], Any] = {}  # (node, frame) -> the future of that shifted input
    futures = []
    for f in frames:
        provided = {}
        for sid, node, offset in boundary:
            if f is None:
                break
            g = f + offset
            if (node, g) not in made:
                made[(node, g)] = client.submit(_step_task, doc, source, outs, ghash, sid, f,
                                                key=f"npr-step-{ghash}-{node}-{g}", retries=retries, pure=False)
            provided[sid] = made[(node, g)]
        futures.append(client.submit(_frame_task, doc, source, outs, views, ghash, f, provided or None,
                                     key=task_key(ghash, f), retries=retries, pure=False))
    total, done = len(futures), 0
    t0 = time.perf_counter()
    try:
        for fut in as_completed(futures):
            f, err, secs = fut.result()
            done += 1
            report.record(f, err, secs, skip_bad_frames=skip_bad_frames)
            if on_frame:
                on_frame(f, done, total)
    finally:
        left = [fu for fu in [*futures, *made.values()] if not fu.done()]
        if left:
            client.cancel(left)
        log.debug("cluster: %d of %d frame task(s) in %.1f s", done, total, time.perf_counter() - t0)
