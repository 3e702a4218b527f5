"""The ``npr-comp`` command line.

Each subcommand is a module of this package exposing ``NAME``, ``HELP``,
``add_arguments(parser)`` and ``main(args) -> int``; modules are discovered,
so a new subcommand is a new file. User errors (:class:`~npr_comp.errors.NprError`)
print one line ``npr-comp: error: ...`` and exit 1; usage errors exit 2;
Ctrl-C exits 130 without a traceback (outputs are written atomically, so
nothing is left half-written).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import pkgutil
import sys
from collections.abc import Sequence

from .. import __version__
from ..errors import NprError

__all__ = ["main", "build_parser"]


class _Formatter(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        level = record.levelname.lower()
        msg = record.getMessage()
        return f"npr-comp: {msg}" if level == "info" else f"npr-comp: {level}: {msg}"


def setup_logging(verbosity: int = 0) -> None:
    """Log npr_comp's messages to stderr as ``npr-comp: warning: ...`` lines."""
    logger = logging.getLogger("npr_comp")
    logger.handlers[:] = []
    h = logging.StreamHandler(sys.stderr)
    h.setFormatter(_Formatter())
    logger.addHandler(h)
    logger.setLevel(logging.DEBUG if verbosity > 1 else logging.INFO if verbosity > 0 else logging.WARNING)
    logger.propagate = False


def _commands() -> list:
    mods = []
    for m in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if not m.name.startswith("_"):
            mods.append(importlib.import_module(f"{__name__}.{m.name}"))
    order = ["run", "render", "script", "validate", "nodes", "info"]
    mods.sort(key=lambda m: (order.index(m.NAME) if m.NAME in order else len(order), m.NAME))
    return mods


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, like argparse but with our prefix
        self.print_usage(sys.stderr)
        self.exit(2, f"npr-comp: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand."""
    p = _Parser(prog="npr-comp", description="Image-space NPR compositor: JSON node graphs over EXR AOV sequences.")
    p.add_argument("--version", action="version", version=f"npr-comp {__version__}")
    p.add_argument("-v", "--verbose", action="count", default=0, help="More messages (-vv: debug).")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for mod in _commands():
        sp = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(sp)
        sp.set_defaults(_main=mod.main)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``npr-comp``; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    setup_logging(args.verbose)
    try:
        return int(args._main(args) or 0)
    except NprError as e:
        print(f"npr-comp: error: {_one_line(str(e))}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("npr-comp: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


def _one_line(msg: str) -> str:
    return " ".join(msg.split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
