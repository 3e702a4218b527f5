"""The npr-comp CLI end to end: run, validate, nodes, info; errors as one line, atomic outputs."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from npr_comp.cli import main
from npr_comp.io.images import read_image
from npr_comp.testing import write_sphere_sequence

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def seq(tmp_path_factory) -> str:
    return write_sphere_sequence(tmp_path_factory.mktemp("seq"), [1, 2, 3, 4])


def graph_file(tmp_path: Path, nodes: dict, outputs: dict | None = None) -> Path:
    p = tmp_path / "g.json"
    p.write_text(json.dumps({"version": 1, "nodes": nodes, "outputs": outputs or {"main": "write"}}))
    return p


def outline_graph(tmp_path: Path, seq: str, out: str = "out/o.####.png") -> Path:
    return graph_file(tmp_path, {
        "read": {"op": "Read", "params": {"file": seq}},
        "outline": {"op": "Outline", "inputs": {"image": "read"}},
        "write": {"op": "Write", "inputs": {"image": "outline"}, "params": {"file": out}},
    })


def test_run_writes_every_frame_relative_to_graph(tmp_path, seq, capsys):
    g = outline_graph(tmp_path, seq)
    assert main(["run", str(g), "--frames", "1-4", "-q"]) == 0
    files = sorted((tmp_path / "out").iterdir())
    assert [f.name for f in files] == [f"o.{i:04d}.png" for i in range(1, 5)]
    img = read_image(str(files[0]))
    assert img.shape == (90, 160, 4)
    # lines are black somewhere, background stays clean far from objects
    assert img[..., :3].min() < 0.05


def test_frames_default_to_files_on_disk(tmp_path, seq):
    g = outline_graph(tmp_path, seq)
    assert main(["run", str(g), "-q"]) == 0
    assert len(list((tmp_path / "out").iterdir())) == 4


def test_input_output_set_overrides(tmp_path, seq, monkeypatch):
    g = outline_graph(tmp_path, "does/not/matter.####.exr")
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(g), "--input", seq, "--output", "o2/x.%04d.exr", "--frames", "2",
                 "--set", "outline.width=4", "--set", "write.channels=all", "-q"]) == 0
    from npr_comp.io.exr import probe_exr

    info = probe_exr(tmp_path / "o2" / "x.0002.exr")
    names = {c.name for c in info.parts[0].channels}
    assert {"R", "G", "B", "A", "Z", "lines"} <= names


def test_missing_frame_is_an_error_naming_frame_and_path(tmp_path, seq, capsys):
    g = outline_graph(tmp_path, seq)
    assert main(["run", str(g), "--frames", "3-5", "-q"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("npr-comp: error: ")
    assert "frame 5" in err[0] and "shot.0005.exr" in err[0] and "no such file" in err[0]


def test_skip_bad_frames_goes_on_and_lists_them(tmp_path, seq, capsys):
    g = outline_graph(tmp_path, seq)
    assert main(["run", str(g), "--frames", "3-6", "--skip-bad-frames", "-q"]) == 3  # partial success
    err = capsys.readouterr().err
    assert "skipped 2 bad frame(s): 5-6" in err
    assert len(list((tmp_path / "out").iterdir())) == 2


def _assert_same_frames(a_dir: Path, b_dir: Path) -> None:
    from npr_comp.io.exr import read_exr

    for f in range(1, 5):
        a = read_exr(a_dir / f"o.{f:04d}.exr")
        b = read_exr(b_dir / f"o.{f:04d}.exr")
        assert a.keys() == b.keys()
        for k in a:
            assert np.array_equal(a[k], b[k], equal_nan=True)


def test_parallel_frames_identical_pixels_spawn(tmp_path, seq, monkeypatch):
    # The default start method; fork is never used by default (see process_context).
    monkeypatch.delenv("NPR_COMP_START_METHOD", raising=False)
    g1 = outline_graph(tmp_path, seq, "j1/o.####.exr")
    assert main(["run", str(g1), "--frames", "1-4", "-q"]) == 0
    assert main(["run", str(g1), "--frames", "1-4", "-j", "2", "-q", "--output", str(tmp_path / "j2/o.####.exr")]) == 0
    _assert_same_frames(tmp_path / "j1", tmp_path / "j2")


def test_user_errors_are_one_line_no_traceback(tmp_path, seq, capsys):
    cases = [
        ["run", str(tmp_path / "nope.json")],
        ["run", str(outline_graph(tmp_path, seq)), "--set", "outline.widht=3"],
        ["run", str(outline_graph(tmp_path, seq)), "--set", "outline.width=-3"],
        ["run", str(outline_graph(tmp_path, seq)), "--frames", "1-x"],
        ["run", str(outline_graph(tmp_path, seq)), "--aov", "depth=NoSuch", "--frames", "1"],
        ["info", str(tmp_path / "missing.exr")],
    ]
    for argv in cases:
        rc = main(argv)
        err = capsys.readouterr().err.strip().splitlines()
        assert rc == 1, argv
        assert len(err) == 1 and err[0].startswith("npr-comp: error: "), (argv, err)
    # the messages say what and where
    main(cases[1])
    assert "unknown knob for Outline (did you mean 'width'?)" in capsys.readouterr().err
    main(cases[4])
    assert "NoSuch" in capsys.readouterr().err


def test_missing_role_lists_channels_present(tmp_path, seq, capsys):
    g = graph_file(tmp_path, {
        "read": {"op": "Read", "params": {"file": seq}},
        "e": {"op": "NormalEdges", "inputs": {"aovs": "read"}},
        "write": {"op": "Write", "inputs": {"image": "e"}, "params": {"file": "o.####.exr", "channels": "edges.normal"}},
    })
    assert main(["run", str(g), "--frames", "1", "-q", "--aov", "normal=Z"]) == 1
    err = capsys.readouterr().err
    assert "normal" in err


def test_validate_lists_every_problem(tmp_path, capsys):
    g = graph_file(tmp_path, {
        "read": {"op": "Read", "params": {"file": "x.exr", "fill": "zero"}},
        "o": {"op": "Outlin", "inputs": {"image": "read"}},
        "write": {"op": "Write", "inputs": {"image": "gone"}},
    })
    assert main(["validate", str(g)]) == 1
    err = capsys.readouterr().err
    assert "3 problem(s)" in err
    assert "nodes.read.params.fill" in err and "nodes.o.op" in err and "nodes.write.inputs.image" in err
    assert main(["validate", str(ROOT / "graphs" / "outline.json")]) == 0


def test_nodes_lists_and_json(capsys):
    assert main(["nodes"]) == 0
    out = capsys.readouterr().out
    for op in ("Read", "Write", "Shuffle", "Constant", "Grade", "Merge", "DepthEdges", "NormalEdges", "IdEdges", "Outline"):
        assert op in out
    assert main(["nodes", "--json", "Merge"]) == 0
    d = json.loads(capsys.readouterr().out)
    merge = d["nodes"][0]
    op = next(p for p in merge["params"] if p["name"] == "operation")
    assert set(op["choices"]) >= {"over", "multiply", "screen", "plus", "min", "max", "mix"}
    assert [i["name"] for i in merge["inputs"]][:2] == ["B", "A"]


def test_info_prints_roles(seq, capsys):
    assert main(["info", seq]) == 0
    out = capsys.readouterr().out
    assert "4 frame(s) 1-4" in out and "depth" in out and "normal" in out


def test_console_script_exit_codes(tmp_path):
    exe = Path(sys.executable).with_name("npr-comp")
    if not exe.exists():
        pytest.skip("npr-comp console script not installed in this environment")
    r = subprocess.run([str(exe), "run", str(tmp_path / "missing.json")], capture_output=True, text=True)
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert r.stderr.startswith("npr-comp: error: ")
    r = subprocess.run([str(exe), "frobnicate"], capture_output=True, text=True)
    assert r.returncode == 2


def test_output_errors_are_one_line(tmp_path, seq, capsys):
    g = outline_graph(tmp_path, seq)
    (tmp_path / "adir").mkdir()
    (tmp_path / "afile").write_text("x")
    cases = [
        ["run", str(g), "--frames", "1", "-q", "--output", str(tmp_path / "adir")],  # a folder, no extension
        ["run", str(g), "--frames", "1", "-q", "--output", str(tmp_path / "afile" / "x.png")],  # parent is a file
    ]
    (tmp_path / "isdir.png").mkdir()
    cases.append(["run", str(g), "--frames", "1", "-q", "--output", str(tmp_path / "isdir.png")])
    for argv in cases:
        assert main(argv) == 1, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("npr-comp: error: "), err
    bad = tmp_path / "bin.json"
    bad.write_bytes(b"\xff\xfe\x00{")
    assert main(["run", str(bad)]) == 1
    assert "not UTF-8" in capsys.readouterr().err


def test_still_output_for_several_frames_is_refused(tmp_path, seq, capsys):
    g = outline_graph(tmp_path, seq, out="still.png")
    assert main(["run", str(g), "--frames", "1-3", "-q"]) == 1
    assert "would write the same file for each of the 3 frames" in capsys.readouterr().err
    assert main(["run", str(g), "--frames", "2", "-q"]) == 0


def test_gap_inside_the_sequence_is_reported(tmp_path, capsys):
    pattern = write_sphere_sequence(tmp_path / "gap", [1, 2, 4])
    g = outline_graph(tmp_path, pattern)
    assert main(["run", str(g), "-q"]) == 1
    assert "shot.0003.exr: no such file" in capsys.readouterr().err
    assert main(["run", str(g), "-q", "--skip-bad-frames"]) == 3
    assert "skipped 1 bad frame(s): 3" in capsys.readouterr().err
    # every frame bad: nothing written is a failure even when skipping
    assert main(["run", str(g), "-q", "--skip-bad-frames", "--frames", "7-8"]) == 1
    assert "no frame was written" in capsys.readouterr().err


def test_set_values_parse_like_knob_strings(tmp_path, seq):
    g = outline_graph(tmp_path, seq, out="o.####.exr")
    assert main(["run", str(g), "--frames", "1", "-q", "--set", "outline.use_depth=0", "--set", "outline.color=1 0 0",
                 "--set", 'write.channels=["rgba", "depth"]']) == 0
    from npr_comp.io.exr import probe_exr

    names = {c.name: c.pixel_type for c in probe_exr(tmp_path / "o.0001.exr").parts[0].channels}
    assert names == {"R": "half", "G": "half", "B": "half", "A": "half", "Z": "float"}  # pixel_type auto


def test_validate_checks_string_and_json_knobs(tmp_path, capsys):
    g = graph_file(tmp_path, {
        "read": {"op": "Read", "params": {"file": "x.####.exr", "depth_background": "bogus", "aovs": {"bogusrole": "Z"},
                                          "world_to_camera": [1, 0, 0]}},
        "write": {"op": "Write", "inputs": {"image": "read"}, "params": {"file": "y.bmp", "bits": 12}},
    })
    assert main(["validate", str(g)]) == 1
    err = capsys.readouterr().err
    assert "5 problem(s)" in err
    for bit in ("depth_background", "unknown role 'bogusrole'", "16 numbers", "unsupported extension", "bits: 12"):
        assert bit in err, bit


def test_read_camera_knobs_override_the_header(tmp_path, seq):
    from npr_comp.evaluate import Evaluator
    from npr_comp.graph import load_graph

    g = load_graph(outline_graph(tmp_path, seq))
    # a camera 10 units up the z axis, as OpenEXR stores it (row vectors, camera looking along +z)
    w2c = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -1, 0, 0, 0, 10, 1]
    g.nodes["read"].params.update({"world_to_camera": w2c, "yfov": 30.0, "far": 50.0})
    out = Evaluator(g).evaluate(["read"], frame=1)["read"]
    cam = out.meta.camera
    np.testing.assert_allclose(cam.world_to_camera @ [0, 0, 0, 1], [0, 0, -10, 1], atol=1e-9)
    assert cam.far == 50.0 and abs(cam.yfov - np.radians(30)) < 1e-9


def test_parallel_run_from_an_unguarded_script(tmp_path, seq):
    """A plain script (no ``if __name__ == "__main__"``) can run frames in parallel."""
    script = tmp_path / "plain.py"
    g = outline_graph(tmp_path, seq, out=str(tmp_path / "p" / "o.####.exr"))
    script.write_text(f"import npr_comp\nrep = npr_comp.run_graph({str(g)!r}, '1-4', jobs=2)\nprint('frames', len(rep.frames))\n")
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "frames 4" in r.stdout
    assert len(list((tmp_path / "p").iterdir())) == 4


def test_skip_existing_checks_every_view_of_a_stereo_write(shared_data, tmp_path, capsys):
    # a %V write with --skip-existing: every view's file must exist for a frame to be kept (this
    # raised NameError before); frame 1 loses its right view and is rendered again
    bb = str(shared_data / "Beachball" / "multipart.####.exr")
    out = tmp_path / "o.%V.####.png"
    args = ["run", str(Path(__file__).resolve().parents[1] / "graphs" / "outline.json"), "--input", bb,
            "--output", str(out), "-q"]
    assert main(args + ["--frames", "1-2"]) == 0
    (tmp_path / "o.right.0001.png").unlink()
    assert main(args + ["--frames", "1-2", "--skip-existing"]) == 0
    assert "1 of 2 frame(s) already written (2)" in capsys.readouterr().err
    assert (tmp_path / "o.right.0001.png").stat().st_size > 0
