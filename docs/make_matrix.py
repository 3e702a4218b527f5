"""Print the README's table: every graph in graphs/ on every input kind, with --input alone.

    python docs/make_matrix.py            # needs ../shared for its Blender render and Beachball

Each cell says whether the look rendered, what the Read derived for it (camera from the position pass,
normals from depth, object regions, depth masked by the alpha), or the missing pass it stopped on.
The input kinds are those of tests/test_real_renders.py (tests/renders.py makes the Arnold- and
Nuke-named files from example_aovs).
"""

from __future__ import annotations

import contextlib
import io
import re
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from renders import BEACHBALL, BLENDER, EXAMPLE, write_renamed  # noqa: E402

from npr_comp.cli import main  # noqa: E402

KINDS = {"example_aovs": str(EXAMPLE), "Blender (tests/data/blender)": str(BLENDER)}
SHORT = {"camera": "camera from P", "normal": "N from Z", "id": "ids from Z+A", "shadow": "shadow from shading",
         "depth": "Z masked by A"}


def cell(graph: Path, pattern: str, out: Path) -> str:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = main(["run", str(graph), "--input", pattern, "--frames", "1", "--output", str(out / "o.####.png")])
    text = err.getvalue()
    if rc:
        m = re.search(r"no '(\w+)' AOV", text)
        return f"stops: no {m.group(1)} pass" if m else "fails: " + text.strip().splitlines()[-1][:60]
    m = re.search(r"derived what the file lacks: (.*)", text)
    if not m:
        return "runs"
    got = [k for k in SHORT if re.search(rf"(^|; ){k} ", m.group(1))]
    return "runs (" + ", ".join(SHORT[k] for k in got) + ")"


def main_() -> None:
    tmp = Path(tempfile.mkdtemp())
    kinds = dict(KINDS)
    kinds["Arnold names"] = write_renamed("arnold", tmp / "arnold")
    kinds["Nuke names"] = write_renamed("nuke", tmp / "nuke")
    shared_blender = ROOT.parent / "shared" / "data" / "blender" / "shot.####.exr"
    if Path(str(shared_blender).replace("####", "0001")).exists():
        kinds["Blender, no Shadow pass (../shared)"] = str(shared_blender)
    if Path(str(BEACHBALL).replace("####", "0001")).exists():
        kinds["OpenEXR Beachball"] = str(BEACHBALL)
    print("| graph | " + " | ".join(kinds) + " |")
    print("|---|" + "---|" * len(kinds))
    for g in sorted((ROOT / "graphs").glob("*.json")):
        print(f"| `{g.stem}` | " + " | ".join(cell(g, p, tmp) for p in kinds.values()) + " |")


if __name__ == "__main__":
    main_()
