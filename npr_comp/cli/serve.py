"""``npr-comp serve GRAPH``: the graph in a browser, with its knobs and a live preview (docs/serve.md)."""

from __future__ import annotations

import argparse
import logging
import socket

from ..errors import InputError, ParamError

NAME = "serve"
HELP = "Edit a graph in a browser: the DAG, typed knobs, a frame slider and a live preview."
log = logging.getLogger("npr_comp")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("graph", help="Graph document (JSON); Save writes it, Export writes the Nuke-style script beside it.")
    p.add_argument("--input", "-i", metavar="PATTERN", help="Preview on this sequence instead of the graph's Read file.")
    p.add_argument("--frames", "-F", metavar="RANGE", help="Frames of the slider (default: the graph's, else the Read's on disk).")
    p.add_argument("--host", default="127.0.0.1", help="Address to bind (default 127.0.0.1: this machine only).")
    p.add_argument("--port", type=int, default=8765, help="Port (default 8765; 0: any free port).")


def main(args: argparse.Namespace) -> int:
    import uvicorn

    from ..serve import Session, make_app

    if not 0 <= args.port <= 65535:
        raise ParamError(f"--port {args.port}: expected 0..65535")
    session = Session(args.graph, input=args.input, frames=args.frames)
    try:  # port 0: the system picks a free one, and this socket holds it
        sock = socket.socket(socket.AF_INET6 if ":" in args.host else socket.AF_INET)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind((args.host, args.port))
        sock.listen(128)  # connections wait from now on, before the URL is printed
    except OSError as e:
        raise InputError(f"--host {args.host} --port {args.port}: cannot listen there ({e.strerror})") from None
    port = int(sock.getsockname()[1])
    app = make_app(session, host=args.host, port=port)
    url = f"http://{'[' + args.host + ']' if ':' in args.host else args.host}:{port}/"
    print(f"npr-comp: serving {session.path} at {url}  (Ctrl-C to stop)", flush=True)
    config = uvicorn.Config(app, log_level="warning", access_log=False)
    server = uvicorn.Server(config)
    server.run(sockets=[sock])
    return 0
