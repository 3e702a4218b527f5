"""``npr-comp run GRAPH``: render a graph over a frame range.

Exit status: 0 every frame written; 1 an error (nothing more is written
after the failing frame); 2 a usage error; 3 (:data:`EXIT_PARTIAL`) with
``--skip-bad-frames``, some frames were skipped and the others written; 130
interrupted (Ctrl-C). A farm manager can retry exactly the frames the log
lists as skipped, or rerun the range with ``--skip-existing``. The frames go
to this machine's processes (``-j``) or to a Dask cluster (``--scheduler``,
:mod:`npr_comp.cluster`); ``--dry-run`` prints the plan instead.
"""

from __future__ import annotations

import argparse
import logging
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..errors import GraphError, InputError, NprError, ParamError
from ..evaluate import Plan, explain_run, frames_for, make_plan, run_frames, run_views
from ..graph import Graph, load_graph
from ..io import sequence
from ..nodes.io import file_key, frame_path, overwrite_message
from ..registry import get
from ..progress import Progress

NAME = "run"
HELP = "Render a JSON graph over an EXR sequence."
log = logging.getLogger("npr_comp")

#: Exit status of ``run --skip-bad-frames`` when some frames were skipped (0: all written, 1: error, 2: usage).
EXIT_PARTIAL = 3
EPILOG = ("exit status: 0 every frame written; 1 error; 2 usage error; "
          "3 some frames skipped (--skip-bad-frames), the others written.")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("graph", help="Graph document (JSON).")
    p.epilog = EPILOG
    add_graph_overrides(p)
    p.add_argument("--frames", "-F", metavar="RANGE", help="Frames, e.g. 1-10, 1-10x2, '1,3,5-9' (default: the graph's, else every frame of the input on disk).")
    p.add_argument("-j", "--jobs", type=int, default=1, metavar="N", help="Render frames in N processes (identical pixels to -j 1); -j 1 still renders two frames at once on threads, so reading, computing and writing overlap.")
    p.add_argument("--skip-bad-frames", action="store_true", help="Go on when a frame fails (missing or damaged) and list the skipped frames at the end; "
                   f"exit {EXIT_PARTIAL} if any was skipped.")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="Render the frames as tasks on a Dask cluster: tcp://HOST:PORT of a running scheduler, or "
                   "local to start one on this machine with -j worker processes for the run (default: "
                   "$DASK_SCHEDULER_ADDRESS when set, else this machine's -j processes). See docs/farm.md.")
    p.add_argument("--skip-existing", action="store_true",
                   help="Render only the frames whose output files are missing (resume an interrupted run).")
    p.add_argument("--dry-run", action="store_true",
                   help="Print the plan (frames, files, channels and parts read, nodes evaluated, what the cache "
                   "reuses) and do nothing else.")
    p.add_argument("-q", "--quiet", action="store_true", help="No progress output.")
    p.add_argument("--profile", action="store_true", help="Print seconds per op at the end.")


def add_graph_overrides(p: argparse.ArgumentParser) -> None:
    """The options that edit a graph before it runs (shared with other commands)."""
    p.add_argument("--input", "-i", metavar="PATTERN", help="Replace the file of the graph's Read node.")
    p.add_argument("--output", "-o", metavar="PATTERN", help="Replace the file of the graph's Write node.")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="NODE.KNOB=VALUE", help="Set a knob (JSON or text value); repeatable.")
    p.add_argument("--aov", dest="aovs", action="append", default=[], metavar="ROLE=CHANNEL", help="Name the channel(s) of an AOV role for every Read node; repeatable.")
    p.add_argument("--view", metavar="NAME", help="View (stereo eye) to render: every Read reads it and a Write writes it "
                   "alone; default every view for a Write with %%V or a multi-view EXR, else the hero view.")
    p.add_argument("--ocio", metavar="CONFIG", help="OpenColorIO config for the colour knobs and OCIO nodes "
                   "(a config.ocio file or an ocio:// URI); default $OCIO, else OCIO's built-in default config.")
    p.add_argument("--max-read", metavar="SIZE", help="Most memory one EXR read may allocate (e.g. 8G, 512M); default "
                   "$NPR_COMP_MAX_READ, else half the memory available.")


def use_read_limit(size: str | None) -> None:
    """Make ``size`` the EXR read limit of this run and its workers (``$NPR_COMP_MAX_READ``).

    Raises
    ------
    InputError
        A size that does not parse.
    """
    if not size:
        return
    from ..errors import ParamError
    from ..io.exr import READ_LIMIT_ENV, parse_size

    try:
        os.environ[READ_LIMIT_ENV] = str(parse_size(size))
    except ParamError as e:
        raise InputError(f"--max-read: {e}") from None


def use_ocio_config(config: str | None) -> None:
    """Make ``config`` the OpenColorIO config of this run (and of its worker processes): ``$OCIO``, as Nuke reads it.

    Raises
    ------
    InputError
        A config file that does not exist.
    """
    if not config:
        return
    if not config.startswith("ocio://"):
        path = Path.cwd() / os.path.expanduser(config)
        if not path.is_file():
            raise InputError(f"--ocio {config}: no such file (expected a config.ocio file or an ocio:// URI)")
        config = str(path)
    os.environ["OCIO"] = config


def _only(graph: Graph, files: str, flag: str) -> str:
    """The one node that ``reads`` / ``writes`` files (a Read, a Write, a plugin's reader or writer)."""
    names = graph.file_nodes(files)
    kind = "reader (Read)" if files == "reads" else "writer (Write)"
    if len(names) != 1:
        what = f"{len(names)} ({', '.join(names)})" if names else "none"
        raise GraphError(f"{flag} needs exactly one {kind} node, the graph has {what}; use --set NODE.file=... instead")
    return names[0]


def apply_overrides(graph: Graph, args: argparse.Namespace) -> Graph:
    """Apply --input/--output/--set/--aov/--view/--ocio/--max-read to a copy of the graph."""
    use_ocio_config(getattr(args, "ocio", None))
    use_read_limit(getattr(args, "max_read", None))
    g = graph.copy()
    cwd = Path.cwd()
    if args.input:
        g.nodes[_only(g, "reads", "--input")].params["file"] = str(cwd / os.path.expanduser(args.input))
    if args.output:
        g.nodes[_only(g, "writes", "--output")].params["file"] = str(cwd / os.path.expanduser(args.output))
    for s in args.sets:
        target, eq, value = s.partition("=")
        node, dot, knob = target.partition(".")
        if not eq or not dot:
            raise ParamError(f"--set {s!r}: expected NODE.KNOB=VALUE")
        if node not in g.nodes:
            raise ParamError(f"--set {s!r}: no node '{node}'; nodes: {', '.join(g.nodes)}")
        nt = get(g.nodes[node].op)
        try:
            param = nt.param(knob)
        except KeyError:
            raise ParamError(nt.unknown_param_message(knob, f"--set {node}.")) from None
        v = param.parse(value, f"--set {node}.{knob}")
        if param.type == "path" and v:
            v = str(cwd / os.path.expanduser(v))
        g.nodes[node].params[knob] = v
    if args.aovs or args.view:
        reads = g.file_nodes("reads")
        if not reads:
            raise GraphError("--aov/--view need a reader (Read) node; the graph has none")
        for a in args.aovs:
            role, eq, chans = a.partition("=")
            if not eq or not role or not chans:
                raise ParamError(f"--aov {a!r}: expected ROLE=CHANNEL[,CHANNEL...]")
            for r in reads:
                aovs = dict(g.nodes[r].params.get("aovs") or {})
                aovs[role] = chans
                g.nodes[r].params["aovs"] = aovs
        if args.view:
            for r in reads:
                g.nodes[r].params["view"] = args.view
    g.validate()
    return g


def check_sources_untouched(graph: Graph, frames: Sequence[int | None], plan: Plan | None = None) -> None:
    """Refuse a Write that would write over a file some Read of the graph reads.

    Every Write the outputs need is compared, for every frame rendered, with
    every Read's file for every frame rendered or on disk, by device and inode (so symlinks, hard links
    and ``--output`` spellings of the same file are caught) or, for files not
    on disk, by real path. A Write with ``overwrite_input`` set is allowed.

    Raises
    ------
    InputError
        One line naming the file, the Write and the Read.
    """
    base = graph.base_dir
    sources: dict[tuple[Any, ...], tuple[str, str]] = {}
    readers, writers = set(graph.file_nodes("reads")), set(graph.file_nodes("writes"))
    for name, spec in graph.nodes.items():
        file = spec.params.get("file") if name in readers else None
        if not file or not isinstance(file, str):
            continue
        pattern = frame_path(file, None, base)
        if pattern is not None:  # a single file
            sources.setdefault(file_key(pattern), (name, pattern))
            continue
        on_disk: list[int] = []
        try:
            on_disk = sequence.existing_frames(str(graph.base_dir / os.path.expanduser(file)))
        except (NprError, OSError):
            pass
        for f in sorted(set(on_disk) | {f for f in frames if f is not None}):
            src = frame_path(file, f, base)
            if src is not None:
                sources.setdefault(file_key(src), (name, src))
    if not sources:
        return
    plan = plan or make_plan(graph)
    for name in plan.order:
        spec = graph.nodes[name]
        params = plan.params[name]
        if name not in writers or spec.disable or params.get("overwrite_input") or not params.get("file"):
            continue
        for f in frames:
            out = frame_path(params["file"], f, base)
            hit = sources.get(file_key(out)) if out is not None else None
            if hit is not None:
                raise InputError(overwrite_message(out, hit[1], name, hit[0]))


def existing_frames(graph: Graph, frames: Sequence[int | None], plan: Plan | None = None) -> list[int | None]:
    """The frames every output file of which is already on disk (non-empty), for ``--skip-existing``.

    Every writer the run needs is checked, for every view of the run (``%V`` patterns).
    """
    plan = plan or make_plan(graph)
    writers = [n for n in graph.file_nodes("writes") if n in plan.params and not graph.nodes[n].disable]
    if not writers:
        return []
    views = run_views(graph, frames[0] if frames else None, plan=plan) or (None,)
    done = []
    for f in frames:
        paths = [frame_path(plan.params[w]["file"], f, graph.base_dir,
                            v if sequence.has_view_token(plan.params[w]["file"]) else None)
                 for w in writers if plan.params[w].get("file") for v in views]
        if paths and all(p is not None and os.path.isfile(p) and os.path.getsize(p) > 0 for p in paths):
            done.append(f)
    return done


def _engine(address: str | None, jobs: int) -> str:
    if address == "local":
        return f"a local Dask cluster of {jobs} worker process(es)"
    if address:
        return f"the Dask scheduler at {address}"
    return f"{jobs} process(es) on this machine" if jobs > 1 else "this process"


def main(args: argparse.Namespace) -> int:
    from ..cluster import scheduler_address

    graph = apply_overrides(load_graph(args.graph), args)
    frames = frames_for(graph, args.frames)
    if args.jobs < 1:
        raise ParamError(f"-j {args.jobs}: expected at least 1")
    address = scheduler_address(args.scheduler)
    plan = make_plan(graph)
    check_sources_untouched(graph, frames, plan)
    kept = existing_frames(graph, frames, plan) if args.skip_existing else []
    done = set(kept)
    todo = [f for f in frames if f not in done]
    if args.dry_run:
        print(f"npr-comp: dry run of {args.graph}: nothing is computed or written")
        print(f"  engine: {_engine(address, args.jobs)}")
        if args.skip_existing:
            print(f"  --skip-existing: {len(kept)} of {len(frames)} frame(s) already written"
                  + (f" ({sequence.format_frames([f for f in kept if f is not None])})" if kept else "")
                  + f"; {len(todo)} to render")
        for line in explain_run(graph, todo, plan=plan):
            print(f"  {line}")
        return 0
    if kept:
        log.warning("--skip-existing: %d of %d frame(s) already written (%s): not rendered again", len(kept),
                    len(frames), sequence.format_frames([f for f in kept if f is not None]) or "the file")
    if not todo:
        if not args.quiet:
            print("npr-comp: every frame is already written (--skip-existing): nothing to do")
        return 0
    prog = Progress(len(todo), "run", quiet=args.quiet)
    try:
        if address:
            from ..cluster import dask_client

            with dask_client(address, args.jobs) as client:
                report = run_frames(graph, todo, skip_bad_frames=args.skip_bad_frames, on_frame=prog, client=client)
        else:
            report = run_frames(graph, todo, jobs=args.jobs, skip_bad_frames=args.skip_bad_frames, on_frame=prog)
    finally:
        prog.close()
    if args.profile:
        for op, s in sorted(report.op_seconds.items(), key=lambda x: -x[1]):
            print(f"npr-comp: profile: {op:<16} {s:8.3f} s")
    report.log_summary(quiet=args.quiet)
    if report.skipped and not report.frames:
        raise InputError(f"no frame was written: all {len(report.skipped)} frame(s) failed")
    return EXIT_PARTIAL if report.skipped else 0
