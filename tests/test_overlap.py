"""Frames overlapped on threads in one process (issue 13): -j 1 keeps two frames in flight, the
pixels are those of one frame after the other, errors and skipped frames behave as before, and
a node that cannot share a process between threads (the renderer) turns the overlap off."""

from __future__ import annotations

import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from npr_comp import evaluate
from npr_comp.errors import InputError, NodeError
from npr_comp.evaluate import frames_in_flight, make_plan, run_frames
from npr_comp.graph import Graph
from npr_comp.image import Image, ImageMeta
from npr_comp.registry import Context, Param, node

SPANS: list[tuple[int, float, float, int]] = []
_LOCK = threading.Lock()


def _probe(ctx: Context, seconds: float, fail: int) -> Image:
    t0 = time.perf_counter()
    time.sleep(seconds)  # sleeping releases the GIL, as EXR inflate and PNG deflate do
    with _LOCK:
        SPANS.append((ctx.frame, t0, time.perf_counter(), threading.get_ident()))
    if ctx.frame == fail:
        raise InputError(f"frame {ctx.frame} is bad")
    return Image({"R": np.full((3, 4), float(ctx.frame), np.float32)}, ImageMeta(roles={"beauty": ("R",)}))


@node("TSlowFrame", params=[Param.float("seconds", 0.15), Param.int("fail", -1)], uses_frame=True, category="test")
def _t_slow(ctx: Context, *, seconds: float, fail: int) -> Image:
    return _probe(ctx, seconds, fail)


@node("TSlowSerial", params=[Param.float("seconds", 0.15), Param.int("fail", -1)], uses_frame=True, category="test",
      threads=False)
def _t_slow_serial(ctx: Context, *, seconds: float, fail: int) -> Image:
    return _probe(ctx, seconds, fail)


def _graph(op: str = "TSlowFrame", **params) -> Graph:
    return Graph.from_dict({"version": 1, "nodes": {"s": {"op": op, "params": params}}, "outputs": {"main": "s"}})


def _most_at_once() -> int:
    events = sorted([(t0, 1) for _, t0, _, _ in SPANS] + [(t1, -1) for _, _, t1, _ in SPANS], key=lambda e: (e[0], e[1]))
    now = best = 0
    for _, d in events:
        now += d
        best = max(best, now)
    return best


@pytest.fixture(autouse=True)
def _spans(monkeypatch):
    SPANS.clear()
    monkeypatch.setattr(evaluate.os, "cpu_count", lambda: 2)


def test_two_frames_in_flight_on_two_threads():
    report = run_frames(_graph(), [1, 2, 3, 4, 5, 6])
    assert sorted(report.frames) == [1, 2, 3, 4, 5, 6]
    assert _most_at_once() == 2
    assert len({tid for *_, tid in SPANS}) == 2
    assert report.op_seconds["TSlowFrame"] >= 6 * 0.15 * 0.9  # both threads' timings summed


def test_a_node_without_threads_renders_one_frame_at_a_time():
    g = _graph("TSlowSerial", seconds=0.05)
    assert frames_in_flight(g, make_plan(g, None), 4) == 1
    run_frames(g, [1, 2, 3, 4])
    assert _most_at_once() == 1


def test_one_frame_or_one_cpu_is_not_overlapped(monkeypatch):
    g = _graph()
    plan = make_plan(g, None)
    assert frames_in_flight(g, plan, 1) == 1
    assert frames_in_flight(g, plan, 3) == 2
    monkeypatch.setattr(evaluate.os, "cpu_count", lambda: 1)
    assert frames_in_flight(g, plan, 3) == 1


def test_a_failed_frame_stops_new_frames_and_is_the_error():
    with pytest.raises(NodeError, match="frame 3 is bad"):
        run_frames(_graph(seconds=0.05, fail=3), [1, 2, 3, 4, 5, 6, 7, 8])
    started = sorted(f for f, *_ in SPANS)
    assert 3 in started and len(started) <= 5  # what ran, ran whole; frames after the failure's neighbours never started


def test_skip_bad_frames_goes_on_when_overlapped():
    report = run_frames(_graph(seconds=0.02, fail=2), [1, 2, 3, 4], skip_bad_frames=True)
    assert sorted(report.frames) == [1, 3, 4]
    assert [f for f, _ in report.skipped] == [2] and "frame 2 is bad" in report.skipped[0][1]


def test_progress_counts_every_frame():
    seen: list[int] = []
    run_frames(_graph(seconds=0.02), [1, 2, 3, 4, 5], on_frame=lambda f, done, total: seen.append(done))
    assert seen == [1, 2, 3, 4, 5]


def test_overlapped_pixels_equal_one_after_the_other(tmp_path, monkeypatch):
    """The outline look on four frames: byte-identical PNGs with and without the overlap."""
    from npr_comp.io.images import read_image
    from npr_comp.testing import write_sphere_sequence

    seq = write_sphere_sequence(tmp_path / "seq", [1, 2, 3, 4])

    def graph(out: str) -> Graph:
        return Graph.from_dict({"version": 1, "nodes": {
            "read": {"op": "Read", "params": {"file": seq}},
            "cel": {"op": "CelShade", "inputs": {"image": "read"}},
            "outline": {"op": "Outline", "inputs": {"image": "cel"}},
            "write": {"op": "Write", "inputs": {"image": "outline"}, "params": {"file": str(tmp_path / out)}}},
            "outputs": {"main": "write"}})

    run_frames(graph("a/o.####.png"), [1, 2, 3, 4])
    monkeypatch.setattr(evaluate, "frames_in_flight", lambda *a: 1)
    run_frames(graph("b/o.####.png"), [1, 2, 3, 4])
    for f in range(1, 5):
        a, b = tmp_path / f"a/o.{f:04d}.png", tmp_path / f"b/o.{f:04d}.png"
        assert a.read_bytes() == b.read_bytes(), f
        assert read_image(a).shape[2] == 4


# -- preflight ----------------------------------------------------------------------------------
def test_a_required_aov_the_file_lacks_fails_before_any_frame_or_worker(tmp_path):
    """Checked from the first frame's header in this process: no frame renders, no worker starts."""
    from npr_comp.errors import ChannelError
    from npr_comp.io.exr import write_exr

    (tmp_path / "seq").mkdir()
    for f in (1, 2, 3):  # beauty and depth only: no shadow matte, no albedo to derive one from
        write_exr(tmp_path / "seq" / f"s.{f:04d}.exr", {c: np.full((8, 8), 0.5, np.float32) for c in "RGBAZ"})
    seq = str(tmp_path / "seq" / "s.####.exr")
    g = Graph.from_dict({"version": 1, "nodes": {
        "read": {"op": "Read", "params": {"file": seq}},
        "sh": {"op": "StylizedShadow", "inputs": {"image": "read"}},
        "write": {"op": "Write", "inputs": {"image": "sh"}, "params": {"file": str(tmp_path / "o.####.png")}}},
        "outputs": {"main": "write"}})
    for jobs in (1, 2):
        t0 = time.perf_counter()
        with pytest.raises(NodeError, match=r"node 'read' \(Read\) at frame 1: .*no 'shadow' AOV") as e:
            run_frames(g, [1, 2, 3], jobs=jobs)
        assert isinstance(e.value.__cause__, ChannelError)
        assert time.perf_counter() - t0 < 1.0
    assert not list(tmp_path.glob("o.*.png"))


def test_preflight_leaves_a_missing_first_frame_to_the_frame_loop(tmp_path):
    from npr_comp.testing import write_sphere_sequence

    seq = write_sphere_sequence(tmp_path / "seq", [2, 3])
    g = Graph.from_dict({"version": 1, "nodes": {
        "read": {"op": "Read", "params": {"file": seq}},
        "write": {"op": "Write", "inputs": {"image": "read"}, "params": {"file": str(tmp_path / "o.####.png")}}},
        "outputs": {"main": "write"}})
    report = run_frames(g, [1, 2, 3], skip_bad_frames=True)
    assert sorted(report.frames) == [2, 3] and [f for f, _ in report.skipped] == [1]


_ALLOC = r"""
import sys, numpy as np
sys.path.insert(0, sys.argv[1])
from npr_comp.parallel import tune_allocator
tuned = tune_allocator() if sys.argv[2] == "tuned" else False
def rss():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20
a = np.ones((8192, 4096), np.float32)  # 128 MiB: far above glibc's largest mmap threshold
before = rss()
del a
after = rss()
print(tuned, round(before - after))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_the_allocator_keeps_frame_sized_buffers_between_frames():
    # issue 13: an 8192² frame's planes are 256 MiB each; glibc unmapped every one when freed and the
    # next frame faulted it all back (the Read at 8192² cost 80 ns/px instead of 1080p's 44)
    import subprocess

    root = str(Path(__file__).resolve().parents[1])
    out = {mode: subprocess.run([sys.executable, "-c", _ALLOC, root, mode], capture_output=True, text=True,
                                check=True).stdout.split() for mode in ("plain", "tuned")}
    assert out["plain"] == ["False", "128"]  # handed back to the kernel at once
    assert out["tuned"][0] == "True" and int(out["tuned"][1]) == 0  # kept for the next frame
