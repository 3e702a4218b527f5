"""``npr-comp info FILE``: parts, views, channels, windows and detected AOV roles."""

from __future__ import annotations

import argparse

from ..io import sequence
from ..io.aovs import describe

NAME = "info"
HELP = "Describe an EXR file (or the first frame of a sequence): parts, views, channels, windows, AOV roles."


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("files", nargs="+", metavar="FILE", help="EXR file(s) or a frame pattern.")


def main(args: argparse.Namespace) -> int:
    for i, f in enumerate(args.files):
        pat = sequence.parse_pattern(f)
        if pat.is_sequence:
            frames = sequence.resolve_frames(f, None)
            print(f"sequence {f}: {len(frames)} frame(s) {sequence.format_frames(frames)}")
            f = pat.path(frames[0])
        if i:
            print()
        print(describe(f))
    return 0
