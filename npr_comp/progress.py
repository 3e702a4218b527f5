"""Progress reporting for frame loops: a tqdm bar on a terminal, plain lines in logs."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """Frames done/total with ETA.

    On a terminal (``stream.isatty()``) a tqdm bar; otherwise one plain line
    per frame: ``npr-comp: frame 12 done (3/10), 0.41 s/frame, ETA 2.9 s``.

    Parameters
    ----------
    total : int
        Number of frames.
    label : str
        What is being done (``render``, ``run``).
    stream : file, optional
        Where to write (stderr by default).
    quiet : bool
        Print nothing.
    """

    def __init__(self, total: int, label: str = "frames", stream: TextIO | None = None, quiet: bool = False) -> None:
        self.total = total
        self.stream = stream or sys.stderr
        self.quiet = quiet
        self.t0 = time.perf_counter()
        self.bar = None
        if not quiet and self.stream.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=label, unit="frame", file=self.stream, dynamic_ncols=True)

    def __call__(self, frame: int | None, done: int, total: int) -> None:
        if self.quiet:
            return
        if self.bar is not None:
            self.bar.update(1)
            return
        el = time.perf_counter() - self.t0
        per = el / max(done, 1)
        eta = per * (total - done)
        name = f"frame {frame}" if frame is not None else "image"
        print(f"npr-comp: {name} done ({done}/{total}), {per:.2f} s/frame, ETA {eta:.1f} s",
              file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
