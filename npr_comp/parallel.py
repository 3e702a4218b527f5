"""Helpers for running work in worker processes (frames in parallel)."""

from __future__ import annotations

import multiprocessing.context  # noqa: F401 (annotation)
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

__all__ = ["main_not_reimported", "tune_allocator", "process_context", "start_fork_server", "stop_fork_server"]


@contextmanager
def main_not_reimported() -> Iterator[None]:
    """Start spawned workers without re-running the caller's ``__main__`` module.

    ``multiprocessing``'s spawn start method re-imports the main script in
    every worker, so a plain script calling ``run_graph(..., jobs=2)``
    without an ``if __name__ == "__main__":`` guard would recurse. The
    workers only run functions of npr_comp (the evaluator's and renderer's frame workers), so the main
    module's location is hidden from the preparation data while they start.
    """
    main = sys.modules.get("__main__")
    saved = {k: main.__dict__[k] for k in ("__file__", "__spec__") if main is not None and k in main.__dict__}
    try:
        if main is not None:
            main.__dict__.pop("__file__", None)
            main.__dict__["__spec__"] = None
        yield
    finally:
        if main is not None:
            main.__dict__.pop("__spec__", None)
            main.__dict__.update(saved)


_tuned = False


def tune_allocator() -> bool:
    """Keep freed frame-sized buffers in the process instead of unmapping them (glibc only).

    Every frame allocates and frees dozens of full-resolution planes. By
    default glibc serves each of them with a fresh ``mmap`` and returns it
    with ``munmap``, so every frame pays page faults on all its memory; on
    virtual machines those faults are expensive and, with several worker
    processes, contend with each other (measured: ``-j 2`` at 1080p went
    from 3.4 to 4.2 frames/s). This serves every allocation from the heap
    (no ``mmap``, whatever its size: an 8192² float plane is 256 MiB, far
    above glibc's largest mmap threshold of 32 MiB), in one arena for every
    thread (a thread's own arena maps anything over 64 MiB whatever the
    settings) and never trims it, so the heap is reused from frame to
    frame. Peak memory is unchanged (the same buffers are reused); it is
    just not handed back between frames (measured at 8192², one frame at a
    time: the Read went from 80 to 44 ns/px, the 1080p cost, and its kernel
    time from 1.4-4 s to 0.05 s a frame).

    Returns
    -------
    bool
        Whether the allocator was tuned (False off glibc, or when
        ``NPR_COMP_NO_MALLOPT`` is set).
    """
    global _tuned
    if _tuned:
        return True
    if os.environ.get("NPR_COMP_NO_MALLOPT") or not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes

        libc = ctypes.CDLL("libc.so.6")
        m_trim_threshold, m_top_pad, m_mmap_max, m_arena_max = -1, -2, -4, -8
        ok = libc.mallopt(m_mmap_max, 0) == 1  # glibc still maps memory itself when the heap cannot grow
        # one arena: a thread's own arena grows in 64 MiB heaps and maps (and unmaps) anything larger
        ok &= libc.mallopt(m_arena_max, 1) == 1
        ok &= libc.mallopt(m_trim_threshold, -1) == 1  # -1: never trim
        ok &= libc.mallopt(m_top_pad, 64 * 1024 * 1024) == 1
    except (OSError, AttributeError):
        return False
    _tuned = bool(ok)
    return _tuned


def process_context(preload: Sequence[str] = ()) -> "multiprocessing.context.BaseContext":
    """The multiprocessing context for frame workers: a preloaded fork server where there is one.

    Plain ``fork`` would start workers fastest (they would inherit the imported
    modules and the parsed graph), but by the time frames run the process
    already has native threads (OpenCV's and OpenEXR's pools, OCIO's, Mesa's
    after an OpenGL context), and a child forked from a threaded process can
    deadlock on a lock one of those threads held. ``spawn`` is safe but every
    worker imports NumPy, OpenCV, OpenEXR and the node modules again (about
    0.9 s each when two start at once on two cores). The default on POSIX is
    therefore ``forkserver`` with ``preload``: one clean server process imports
    the modules once, and each worker is forked from it, whose only native
    threads are OpenBLAS's (fork-safe: OpenBLAS stops its pool around a fork).
    The server lives as long as this process, so later runs in it start
    workers at once. ``spawn`` elsewhere. ``NPR_COMP_START_METHOD``
    (``fork``/``spawn``/``forkserver``) overrides the choice, at the caller's
    risk for ``fork``.

    Parameters
    ----------
    preload : sequence of str
        Modules the fork server imports before it forks workers (ignored by the
        other start methods). Only the first call that starts the server counts.

    Returns
    -------
    multiprocessing.context.BaseContext
        The context to build the worker pool with.

    Examples
    --------
    >>> import os
    >>> ctx = process_context()
    >>> "NPR_COMP_START_METHOD" in os.environ or ctx.get_start_method() in ("forkserver", "spawn")
    True
    """
    import multiprocessing

    forced = os.environ.get("NPR_COMP_START_METHOD")
    if forced:
        method = forced
    elif "forkserver" in multiprocessing.get_all_start_methods():
        method = "forkserver"
    else:
        method = "spawn"
    ctx = multiprocessing.get_context(method)
    if method == "forkserver" and preload:
        ctx.set_forkserver_preload(list(preload))
    return ctx


# --------------------------------------------------------------------------------------------
# Worker processes that die with their parent and leave nothing behind
# --------------------------------------------------------------------------------------------
#
# ``concurrent.futures.ProcessPoolExecutor`` was not enough here: its workers share
# queues (each one holds the write end of the others' task pipe), so when the parent is
# killed (``kill -9``, the OOM killer) they never see end-of-file and live on as orphans;
# Ctrl-C reaches every process of the terminal's group, so workers printed their own
# ``KeyboardInterrupt`` tracebacks and died, which broke the pool and made its manager
# thread raise ``InvalidStateError`` on futures the parent had just cancelled; and its
# shutdown waits for running frames instead of stopping them. :class:`WorkerPool` is a
# small pool with one pipe per worker and no helper threads in the parent:
#
# * workers ignore SIGINT from their first instruction (SIGINT is blocked while they are
#   started, so they inherit it blocked, then they ignore it): the parent alone handles
#   Ctrl-C, and stops them;
# * each worker asks the kernel for SIGKILL when its parent dies (Linux
#   ``prctl(PR_SET_PDEATHSIG)``), then checks ``os.getppid()`` against the parent's pid to
#   close the race with a parent that died before that; a watchdog thread polls the parent
#   too (the only guard on other systems);
# * stopping workers is SIGTERM (a worker unwinds, so an ``atomic_write`` in progress
#   removes its temporary file), then SIGKILL after a grace period, then ``waitpid``: no
#   zombies, and the teardown itself cannot be cut short by a second Ctrl-C.

try:  # a worker's death is reported the way ProcessPoolExecutor reported it
    from concurrent.futures.process import BrokenProcessPool as _BrokenPool
except ImportError:  # pragma: no cover
    _BrokenPool = RuntimeError  # type: ignore[misc,assignment]

__all__ += ["WorkerPool", "WorkerDied", "guard_worker", "interrupts_deferred", "stop_resource_tracker", "available_memory"]

_PR_SET_PDEATHSIG = 1
_STOP = None  # the message that asks a worker to exit


class WorkerDied(_BrokenPool):
    """A worker process exited or was killed while it had work (a crash, the OOM killer)."""


class _RemoteTraceback(Exception):
    def __init__(self, tb: str) -> None:
        super().__init__(tb)
        self.tb = tb

    def __str__(self) -> str:
        return self.tb


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


class _Held:
    """What :func:`interrupts_deferred` yields: ``interrupted`` is set when a Ctrl-C came."""

    interrupted = False


@contextmanager
def interrupts_deferred(*, reraise: bool = True) -> Iterator[_Held]:
    """Run the body without ``KeyboardInterrupt``; a Ctrl-C during it takes effect when it ends.

    For code that must not be cut in the middle: starting a process (a child forked but
    not yet recorded would be lost), stopping and reaping workers. A SIGINT that arrives
    meanwhile is recorded, and the previous handler is called with it once the body is done
    (for Python's default handler: ``KeyboardInterrupt`` is raised there), unless
    ``reraise`` is false (the caller reads ``held.interrupted``). Outside the main thread
    (where Python does not deliver signals) this does nothing.
    """
    held = _Held()
    if not _in_main_thread() or signal.getsignal(signal.SIGINT) is None:  # None: a handler set from C
        yield held
        return

    def _record(signum: int, frame: object) -> None:
        held.interrupted = True

    previous = signal.signal(signal.SIGINT, _record)
    try:
        yield held
    finally:
        signal.signal(signal.SIGINT, previous)
        if held.interrupted and reraise:
            if callable(previous):
                previous(signal.SIGINT, None)
            elif previous == signal.SIG_DFL:
                signal.raise_signal(signal.SIGINT)


@contextmanager
def _sigint_blocked() -> Iterator[None]:
    """Block SIGINT in this thread, so that processes started meanwhile inherit it blocked."""
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover (Windows)
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        if signal.SIGINT not in old:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def start_fork_server(preload: Sequence[str]) -> bool:
    """Start the workers' fork server now, importing ``preload``, while this process goes on.

    A pool started later forks its workers from it at once, so the server's imports overlap
    with this process's own (the CLI calls this before it imports the subcommands when a run
    asks for several processes). SIGINT is blocked while the server starts, so it and the
    workers forked from it inherit it blocked (Ctrl-C is this process's to handle).

    Parameters
    ----------
    preload : sequence of str
        Modules for the server to import before it forks any worker.

    Returns
    -------
    bool
        Whether a fork server is (now) running: false where :func:`process_context` would
        not use one (``spawn`` platforms, ``NPR_COMP_START_METHOD``).
    """
    ctx = process_context(preload)
    if ctx.get_start_method() != "forkserver":
        return False
    from multiprocessing import forkserver, resource_tracker

    resource_tracker.ensure_running()  # first: starting it unblocks SIGINT (see WorkerPool.start)
    with _sigint_blocked():
        forkserver.ensure_running()
    return True


# ---- inside a worker -------------------------------------------------------------------------

class _Terminated(BaseException):
    """Raised in a worker by the parent's SIGTERM, so the frame in progress unwinds."""


_term_raises = [True]


def _quiet() -> None:
    """Send this process's stderr to /dev/null: a worker being stopped has nothing left to say.

    What it would say is noise from the work it was cut off in: libpng's "No IDATs written
    into file" for a PNG closed unwritten, an extension's import failing with a traceback.
    """
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 2)
        os.close(devnull)
    except OSError:  # pragma: no cover
        pass


def _on_sigterm(signum: int, frame: object) -> None:
    _quiet()
    if _term_raises[0]:
        _term_raises[0] = False  # once: the unwinding itself must not be cut short
        raise _Terminated
    os._exit(128 + signum)


def _set_parent_death_signal() -> bool:
    """Ask Linux to SIGKILL this process when its parent dies; False where unavailable."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
    except (OSError, AttributeError):  # pragma: no cover
        return False


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover
        return True
    try:  # a killed parent that nobody reaped yet is a zombie: dead all the same
        with open(f"/proc/{pid}/stat", "rb") as f:
            return f.read().rsplit(b")", 1)[1].split()[0] != b"Z"
    except (OSError, IndexError):
        return True


def _watch_parent(owner: int, direct: bool, period: float) -> None:
    while True:
        time.sleep(period)
        if (os.getppid() != owner) if direct else not _pid_alive(owner):
            os._exit(1)


def guard_worker(owner: int, *, direct: bool = True, period: float = 0.5) -> None:
    """Make this (worker) process die with ``owner``, ignore Ctrl-C and unwind on SIGTERM.

    Parameters
    ----------
    owner : int
        The pid of the process that started this one (the pool's process).
    direct : bool
        Whether ``owner`` is this process's parent (``spawn``/``fork``); with
        ``forkserver`` the parent is the fork server, so only the watchdog guards.
    period : float
        Seconds between the watchdog's looks at the parent.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # discards a Ctrl-C held while it started
    signal.signal(signal.SIGTERM, _on_sigterm)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
    if direct:
        _set_parent_death_signal()
        if os.getppid() != owner:  # the parent died before the kernel could be told
            os._exit(1)
    elif not _pid_alive(owner):
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(owner, direct, period), name="npr-comp-parent-watch",
                     daemon=True).start()


def _resolve(ref: str):  # "package.module:qualname" -> the object
    import importlib

    mod, _, qual = ref.partition(":")
    obj = importlib.import_module(mod)
    for part in qual.split("."):
        obj = getattr(obj, part)
    return obj


def _ref(fn) -> str:
    mod, qual = getattr(fn, "__module__", None), getattr(fn, "__qualname__", "")
    if not mod or "<" in qual or mod == "__main__":
        raise ValueError(f"{fn!r}: worker functions must be importable module-level functions")
    return f"{mod}:{qual}"


def _error_message(e: BaseException) -> tuple[BaseException, str]:
    import pickle
    import traceback

    tb = "".join(traceback.format_exception(type(e), e, e.__traceback__))
    try:
        pickle.loads(pickle.dumps(e))
    except Exception:
        e = RuntimeError(f"{type(e).__name__}: {e}")
    return e, tb


def _worker_main(conn, owner: int, direct: bool, init_ref: str | None, initargs: tuple, func_ref: str) -> None:
    """A worker's life: guard, run the initializer once, then ``func(item)`` per item received."""
    try:
        guard_worker(owner, direct=direct)
        try:  # imported only now, once guarded: an import of NumPy and co. takes a while
            if init_ref is not None:
                _resolve(init_ref)(*initargs)
            func = _resolve(func_ref)
        except Exception as e:
            conn.send(("error", *_error_message(e)))
            return
        while True:
            try:
                item = conn.recv()
            except (EOFError, OSError):
                return
            if item is _STOP:
                return
            try:
                result = func(item)
            except Exception as e:
                conn.send(("error", *_error_message(e)))
                return
            conn.send(("ok", result))
    except (_Terminated, BrokenPipeError, EOFError):
        pass
    finally:
        _term_raises[0] = False  # from now on SIGTERM just ends the process


# ---- in the parent ---------------------------------------------------------------------------

class _Worker:
    def __init__(self, proc, conn) -> None:
        self.proc = proc
        self.conn = conn
        self.item: object = None
        self.busy = False


class WorkerPool:
    """``jobs`` worker processes that run ``func(item)`` for the items of :meth:`imap_unordered`.

    Each worker runs ``initializer(*initargs)`` once. Functions are named by module and
    qualified name, and imported in the worker after it is guarded (see
    :func:`guard_worker`): a worker dies with its parent, ignores Ctrl-C (the parent handles
    it), and leaving the ``with`` block stops every worker and reaps it, with SIGTERM then
    SIGKILL if leaving on an exception (a failed frame, ``KeyboardInterrupt``), else by
    asking them to exit.

    Parameters
    ----------
    jobs : int
        Worker processes.
    func : callable
        A module-level function of one argument; its results must pickle.
    initializer : callable, optional
        A module-level function run once per worker.
    initargs : tuple
        Its arguments (they must pickle).
    context : multiprocessing context, optional
        Default :func:`process_context`.
    grace : float
        Seconds a worker has to exit after SIGTERM before SIGKILL.

    Examples
    --------
    >>> with WorkerPool(2, abs) as pool:
    ...     sorted(pool.imap_unordered([-3, 1, -2]))
    [1, 2, 3]
    """

    def __init__(self, jobs: int, func, *, initializer=None, initargs: tuple = (), context=None,
                 grace: float = 2.0) -> None:
        self.jobs = max(1, int(jobs))
        self._func_ref = _ref(func)
        self._init_ref = _ref(initializer) if initializer is not None else None
        self._initargs = tuple(initargs)
        self._ctx = context if context is not None else process_context()
        self.grace = grace
        self.workers: list[_Worker] = []
        self._started = False

    # -- life cycle
    def __enter__(self) -> "WorkerPool":
        try:
            self.start()
        except BaseException:
            self.terminate()
            raise
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.terminate()

    def start(self) -> None:
        """Start the workers (SIGINT held meanwhile, and inherited blocked by them)."""
        if self._started:
            return
        self._started = True
        method = self._ctx.get_start_method()
        direct = method != "forkserver"
        owner = os.getpid()
        if method != "fork" and os.name == "posix":
            # Started by the first spawn otherwise, and starting it unblocks SIGINT
            # (multiprocessing.resource_tracker.ensure_running), so later workers would start
            # with Ctrl-C live and print a KeyboardInterrupt traceback from their imports.
            from multiprocessing import resource_tracker

            resource_tracker.ensure_running()
        with interrupts_deferred(), _sigint_blocked(), main_not_reimported():
            for i in range(self.jobs):
                ours, theirs = self._ctx.Pipe(duplex=True)
                proc = self._ctx.Process(
                    target=_worker_main, name=f"npr-comp-worker-{i + 1}", daemon=True,
                    args=(theirs, owner, direct, self._init_ref, self._initargs, self._func_ref))
                w = _Worker(proc, ours)
                self.workers.append(w)
                try:
                    proc.start()
                finally:
                    theirs.close()

    def close(self) -> None:
        """Ask every worker to exit and reap it (SIGTERM/SIGKILL one that does not within 10 s)."""
        self._stop(graceful=True)

    def terminate(self) -> None:
        """Stop every worker now: SIGTERM, SIGKILL after :attr:`grace` seconds, then reap."""
        self._stop(graceful=False)

    def _stop(self, graceful: bool) -> None:
        interrupted = False
        while True:  # a Ctrl-C just before the handler is swapped: start over, the steps are idempotent
            try:
                with interrupts_deferred(reraise=False) as held:
                    self._stop_workers(graceful, held)
                interrupted = interrupted or held.interrupted
                break
            except KeyboardInterrupt:
                interrupted, graceful = True, False
        if interrupted:
            raise KeyboardInterrupt

    def _stop_workers(self, graceful: bool, held: _Held) -> None:
        from multiprocessing.connection import wait

        def alive() -> list[_Worker]:
            return [w for w in self.workers if w.proc.pid is not None and w.proc.exitcode is None]

        def wait_exit(seconds: float) -> None:
            end = time.monotonic() + seconds
            while (left := alive()) and time.monotonic() < end and not (graceful and held.interrupted):
                wait([w.proc.sentinel for w in left], timeout=min(0.05, max(0.0, end - time.monotonic())))

        if graceful:
            for w in alive():
                try:
                    w.conn.send(_STOP)
                except (OSError, ValueError):
                    pass
            wait_exit(10.0)
            graceful = False
        for w in alive():
            try:
                w.proc.terminate()
            except (OSError, ValueError):
                pass
        wait_exit(self.grace)
        for w in alive():
            try:
                w.proc.kill()
            except (OSError, ValueError):
                pass
        for w in self.workers:
            if w.proc.pid is not None:
                w.proc.join()  # waitpid: no zombie is left behind
            w.conn.close()

    # -- work
    def imap_unordered(self, items) -> Iterator:
        """Yield ``func(item)`` for every item, in the order they finish.

        Raises
        ------
        Exception
            What ``func`` (or the initializer) raised in a worker, with the worker's
            traceback as its cause.
        WorkerDied
            A worker exited without answering.
        """
        from multiprocessing.connection import wait

        self.start()
        todo = list(items)
        todo.reverse()
        busy: dict[object, _Worker] = {}

        def give(w: _Worker) -> None:
            if todo:
                w.item, w.busy = todo.pop(), True
                busy[w.conn] = w
                try:
                    w.conn.send(w.item)
                except OSError:
                    raise self._died(w) from None
            else:
                w.busy = False
                busy.pop(w.conn, None)

        for w in self.workers:
            give(w)
        while busy:
            ready = wait([*busy, *(w.proc.sentinel for w in busy.values())])
            for r in ready:
                w = busy.get(r)
                if w is None:  # a sentinel: the process ended; its last message may still be unread
                    w = next((x for x in busy.values() if x.proc.sentinel == r), None)
                    if w is None or w.conn.poll():
                        continue
                    raise self._died(w)
                try:
                    tag, *payload = w.conn.recv()
                except (EOFError, OSError):
                    raise self._died(w) from None
                if tag == "error":
                    err, tb = payload
                    err.__cause__ = _RemoteTraceback(tb)
                    raise err
                result = payload[0]
                give(w)
                yield result

    def _died(self, w: _Worker) -> WorkerDied:
        w.proc.join(1.0)
        code = w.proc.exitcode
        how = (f"was killed by {signal.Signals(-code).name}" if code is not None and code < 0
               and -code in signal.valid_signals() else f"exited (status {code})")
        return WorkerDied(f"worker process {w.proc.pid} {how} while working on {w.item!r}"
                          + (" (out of memory?)" if code == -signal.SIGKILL else ""))


def stop_fork_server(timeout: float = 0.0) -> bool:
    """Stop and reap the workers' fork server, if this process started it.

    The server exits by itself when this process's end of its pipe closes, but nobody
    waits for it; a program (not a library) calls this on its way out, after its workers
    are reaped, so that nothing it started outlives it. A server not gone after
    ``timeout`` seconds (by default at once: it may still be importing its preload,
    in a run that failed or was interrupted early) is killed; with the workers
    reaped it holds nothing worth waiting for.

    Returns
    -------
    bool
        Whether a server was running and has been reaped.
    """
    try:
        from multiprocessing import forkserver
    except ImportError:  # pragma: no cover (Windows)
        return False
    fs = getattr(forkserver, "_forkserver", None)
    lock = getattr(fs, "_lock", None)
    if fs is None or lock is None or getattr(fs, "_forkserver_pid", None) is None:
        return False
    with lock:
        fd, pid = fs._forkserver_alive_fd, fs._forkserver_pid
        if pid is None:
            return False
        fs._forkserver_alive_fd = fs._forkserver_pid = None
        address, fs._forkserver_address = fs._forkserver_address, None
        if fd is not None:
            try:
                os.close(fd)  # end-of-file: the server leaves its loop
            except OSError:
                pass
        end = time.monotonic() + timeout
        try:
            while True:
                done, _ = os.waitpid(pid, os.WNOHANG)
                if done:
                    break
                if time.monotonic() >= end:
                    os.kill(pid, signal.SIGKILL)
                    os.waitpid(pid, 0)
                    break
                time.sleep(0.01)
        except (ChildProcessError, ProcessLookupError):
            pass
        from multiprocessing import util

        if address is not None and not util.is_abstract_socket_namespace(address):
            try:
                os.unlink(address)
            except OSError:
                pass
    return True


def stop_resource_tracker(timeout: float = 2.0) -> bool:
    """Stop and reap multiprocessing's resource tracker, if this process started it.

    The ``spawn`` start method starts a tracker process, which exits once every process
    holding its pipe has exited; nobody waits for it, so a program that exits right after
    its workers leaves it to ``init`` (and as a zombie where ``init`` does not reap). A
    program (not a library) calls this on its way out, after its workers are reaped.

    Returns
    -------
    bool
        Whether a tracker was running and has been reaped.
    """
    try:
        from multiprocessing import resource_tracker
    except ImportError:  # pragma: no cover
        return False
    rt = getattr(resource_tracker, "_resource_tracker", None)
    lock = getattr(rt, "_lock", None)
    if rt is None or lock is None or getattr(rt, "_fd", None) is None or getattr(rt, "_pid", None) is None:
        return False
    with lock:
        fd, pid = rt._fd, rt._pid
        if fd is None or pid is None:
            return False
        rt._fd = rt._pid = None
        try:
            os.close(fd)  # end-of-file: the tracker exits once no worker holds the pipe either
        except OSError:
            pass
        end = time.monotonic() + timeout
        while True:
            try:
                done, _ = os.waitpid(pid, os.WNOHANG)
            except ChildProcessError:
                return True
            if done:
                return True
            if time.monotonic() >= end:
                return False  # it exits by itself once the last holder of its pipe does
            time.sleep(0.01)


def available_memory() -> int | None:
    """Bytes a new allocation can take now: the least of Linux's MemAvailable, the cgroup's memory limit
    left (a container's), and the address-space limit (``ulimit -v``); None when none is known."""
    found: list[int] = []
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    found.append(int(line.split()[1]) * 1024)
                    break
    except (OSError, ValueError, IndexError):
        try:
            found.append(int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE")))
        except (ValueError, OSError, AttributeError):
            pass
    try:
        with open("/sys/fs/cgroup/memory.max") as f:
            cap = f.read().strip()
        if cap.isdigit():
            with open("/sys/fs/cgroup/memory.current") as f:
                found.append(max(0, int(cap) - int(f.read().strip())))
    except (OSError, ValueError):
        pass
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
        if soft != resource.RLIM_INFINITY:
            found.append(int(soft))
    except (ImportError, OSError, ValueError):
        pass
    return min(found) if found else None
