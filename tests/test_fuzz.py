"""Property-based fuzzing (hypothesis) of graph documents and ``--set`` values (issue #14).

Whatever the document or value (random nesting, types, unicode, huge integers, NaN, duplicate keys, deep
nesting), loading and validating it ends in a graph or a clean :class:`~npr_comp.errors.NprError`, and the CLI
ends with exit status 0, 1 or 2 and a one-line ``npr-comp: error: ...`` message: never a traceback, never
another exception. Derandomized (the same examples every run) and bounded to a few seconds.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import os
from pathlib import Path
from typing import Any

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, assume, event, example, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from npr_comp.cli import main  # noqa: E402
from npr_comp.errors import NprError  # noqa: E402
from npr_comp.graph import Graph, load_graph  # noqa: E402
from npr_comp.registry import registry  # noqa: E402
from npr_comp.testing import write_sphere_sequence  # noqa: E402

FUZZ = settings(max_examples=150, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

OPS = sorted(registry())
KNOBS = sorted({p.name for nt in registry().values() for p in nt.params})
NAMES = st.sampled_from(["read", "n", "write", "a", "_x", "outline"]) | st.text(max_size=6)

# -- JSON values ------------------------------------------------------------------------------------------
NUMBER_TEXT = st.sampled_from(["NaN", "nan", "Infinity", "-Infinity", "inf", "1e400", "-1e400", str(10**400),
                               "9" * 5000, "0x10", "1_000", "-0", "1e-400", "٣", "１"])
SCALARS = (st.none() | st.booleans() | st.integers() | st.integers(min_value=-10**420, max_value=10**420)
           | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=12) | NUMBER_TEXT)


class Deep(list):
    """A list nested ``depth`` levels deep, shown short in hypothesis's reports (its printer recurses)."""

    depth = 0

    def _repr_pretty_(self, p: Any, cycle: bool) -> None:
        p.text(f"<list nested {self.depth} deep>")

    def __repr__(self) -> str:
        return f"<list nested {self.depth} deep>"


def _nest(depth: int, leaf: Any = 0) -> Any:
    inner = leaf
    for _ in range(depth - 1):
        inner = [inner]
    out = Deep([inner])
    out.depth, out.leaf = depth, leaf
    return out


def _dumps(v: Any) -> str:
    """:func:`json.dumps` (NaN and Infinity as Python writes them) that also writes :class:`Deep` lists."""
    if isinstance(v, Deep):
        return "[" * v.depth + _dumps(v.leaf) + "]" * v.depth
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)}: {_dumps(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(_dumps(x) for x in v) + "]"
    return json.dumps(v)


DEEP = st.integers(min_value=90, max_value=3000).map(_nest)
JSON = st.recursive(SCALARS, lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=6), kids,
                                                                                       max_size=4),
                    max_leaves=12) | DEEP


def _node(draw: Any) -> dict[str, Any]:
    op = draw(st.sampled_from(OPS) | st.text(max_size=8))
    nt = registry().get(op)
    knob = st.sampled_from([p.name for p in nt.params]) if nt is not None and nt.params else st.sampled_from(KNOBS)
    n: dict[str, Any] = {"op": op}
    if draw(st.booleans()):
        n["params"] = draw(st.dictionaries(knob | st.text(max_size=6), JSON, max_size=4))
    if draw(st.booleans()):
        inputs = [i.name for i in nt.inputs] if nt is not None and nt.inputs else ["image"]
        n["inputs"] = draw(st.dictionaries(st.sampled_from(inputs) | st.text(max_size=4), NAMES | JSON, max_size=3))
    for key in ("disable", "label", "meta", "absolute_pixels", "bogus"):
        if draw(st.integers(0, 5)) == 0:
            n[key] = draw(JSON)
    return n


@st.composite
def documents(draw: Any) -> Any:
    """Graph-shaped documents with random parts, or any JSON value at all."""
    if draw(st.integers(0, 6)) == 0:
        return draw(JSON)
    nodes = {draw(NAMES): _node(draw) for _ in range(draw(st.integers(0, 3)))}
    doc: dict[str, Any] = {"version": draw(st.just(1) | JSON), "nodes": nodes,
                           "outputs": draw(st.dictionaries(NAMES, NAMES | JSON, max_size=2))}
    for key in ("frames", "reference_height", "meta", "description", "extra"):
        if draw(st.integers(0, 4)) == 0:
            doc[key] = draw(JSON)
    return doc


def _text_of(doc: Any, mutation: int) -> str:
    """The document as JSON text (NaN and Infinity as Python writes them), sometimes damaged."""
    text = _dumps(doc)
    if mutation == 1 and text.startswith("{") and len(text) > 2:  # a duplicate key at the top
        return '{"version": 1, "version": 1, ' + text[1:]
    if mutation == 2:
        return "[" * 1200 + text + "]" * 1200
    if mutation == 3:
        return text[: len(text) // 2]
    return text


def _cli(argv: list[str]) -> tuple[int, str]:
    """Run the CLI in-process: (exit status, stderr)."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = main(argv)
        except SystemExit as e:  # argparse usage errors
            rc = e.code if isinstance(e.code, int) else 2
    logging.getLogger("npr_comp").handlers[:] = []
    return rc, err.getvalue()


def _assert_clean(rc: int, err: str, allowed: tuple[int, ...]) -> None:
    assert rc in allowed, (rc, err)
    assert "Traceback" not in err, err
    errors = [ln for ln in err.splitlines() if ln.startswith("npr-comp: error:")]
    if rc in (1, 2):
        assert len(errors) == 1, err  # one error line (validate adds the problems, indented, below it)
    for ln in err.splitlines():
        assert ln.startswith(("npr-comp: ", "  ", "usage:")) or not ln.strip() or ln.startswith(" "), err


# -- documents ----------------------------------------------------------------------------------------------
@FUZZ
@given(doc=documents())
def test_from_dict_raises_only_npr_errors(doc):
    try:
        Graph.from_dict(doc)
    except NprError as e:
        assert str(e) and "\n" not in str(e).strip()


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


@FUZZ
@given(doc=documents(), mutation=st.integers(0, 5))
@example(doc={"version": 1, "nodes": {"n": {"op": "Constant", "params": {"width": 10**400}}},
              "outputs": {"main": "n"}}, mutation=0)
@example(doc={"version": 1, "nodes": {"n": {"op": "Constant"}}, "outputs": {"main": "n"}}, mutation=2)
def test_load_graph_and_cli_validate_end_cleanly(workdir, doc, mutation):
    p = workdir / "g.json"
    p.write_text(_text_of(doc, mutation), encoding="utf-8")
    try:
        load_graph(p)
    except NprError:
        pass
    rc, err = _cli(["validate", str(p)])
    _assert_clean(rc, err, (0, 1))
    event(f"exit {rc}")


@FUZZ
@given(text=st.text(max_size=40) | st.binary(max_size=40).map(lambda b: b.decode("latin-1")))
def test_any_file_text_is_a_graph_or_a_one_line_error(workdir, text):
    p = workdir / "t.json"
    p.write_text(text, encoding="utf-8", errors="surrogatepass")
    rc, err = _cli(["validate", str(p)])
    _assert_clean(rc, err, (0, 1))


# -- --set values through run ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def run_graph(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("fuzzrun")
    seq = write_sphere_sequence(d / "seq", [1], h=12, w=16)
    g = d / "g.json"
    g.write_text(json.dumps({
        "version": 1,
        "reference_height": 12,
        "nodes": {
            "read": {"op": "Read", "params": {"file": seq}},
            "outline": {"op": "Outline", "inputs": {"image": "read"}},
            "spawn": {"op": "Spawn", "inputs": {"image": "outline"}},
            "write": {"op": "Write", "inputs": {"image": "spawn"}, "params": {"file": "out/o.####.exr"}},
        },
        "outputs": {"main": "write"},
    }))
    return g


_GRAPH_NODES = {"read": "Read", "outline": "Outline", "spawn": "Spawn", "write": "Write"}


@st.composite
def set_strings(draw: Any) -> str:
    node = draw(st.sampled_from(sorted(_GRAPH_NODES)) | st.text(max_size=5))
    op = _GRAPH_NODES.get(node)
    knobs = [p.name for p in registry()[op].params] if op else KNOBS
    knob = draw(st.sampled_from(knobs) | st.text(max_size=5))
    assume(knob != "file")  # random file names would read and write outside the test's folder
    if op and knob in knobs and draw(st.booleans()):  # a value of the knob's own kind: the run renders
        p = registry()[op].param(knob)
        good = [json.dumps(p.default)] + [str(b) for b in (p.min, p.max) if b is not None] + list(p.choices or ())
        return f"{node}.{knob}={draw(st.sampled_from(good))}"
    value = draw(st.text(max_size=20) | NUMBER_TEXT | JSON.map(_dumps)
                 | st.sampled_from(['{"a": 1, "a": 2}', "[" * 1000, "[" * 1000 + "]" * 1000, "1 2 3", "on"])
                 | st.sampled_from(["0", "1", "0.5", "2", "-1", "true", "[]", "null", "0.1 0.2 0.3", "planar"])
                 | st.floats(-10, 300).map(str))  # values some knobs take: the run goes on to render
    sep = draw(st.sampled_from(["=", "=", "=", "", "==", "."]))
    return f"{node}.{knob}{sep}{value}" if sep != "." else f"{node}{knob}={value}"


@FUZZ
@given(sets=st.lists(set_strings(), min_size=1, max_size=2))
@example(sets=["outline.inner_color=" + "[" * 1000 + "]" * 1000])  # issue #14's RecursionError
@example(sets=[f"outline.width={10**400}", f"spawn.edge_color=[1, {10**400}, 0]"])  # its OverflowError
@example(sets=["spawn.edge_width=0.2"])  # refused by validate, not by the render
def test_random_set_values_end_cleanly(run_graph, sets):
    cwd = os.getcwd()
    os.chdir(run_graph.parent)  # any path a value names resolves inside the test's folder
    try:
        rc, err = _cli(["run", str(run_graph), "--frames", "1", "-q", *(f"--set={s}" for s in sets)])
    finally:
        os.chdir(cwd)
    _assert_clean(rc, err, (0, 1, 2))
    event(f"exit {rc}")
