"""`ipu serve`: the task in a local web app for the person beside the robot: state
preferences without writing logic, plan with them, run a trial and answer the robot's
questions in a dialog (thesis §4.3.1.4, Fig. 4.12)."""

from __future__ import annotations

import socket
import sys
from pathlib import Path

from .commands import add_listen_options, made_folder
from .messages import EXIT_OK, bad_input

LOCAL = "127.0.0.1"
LOOPBACK_NAMES = ("127.0.0.1", "localhost")


def add_serve(sub) -> None:
    p = sub.add_parser("serve", help="a local web app: preferences, plan, run, questions",
                       description="Serve the task as a web app on this machine: a page "
                       "that builds preferences from drop-downs and saves a preference "
                       "file, and a page that plans with it, runs a trial in the model or "
                       "the pymunk world with the tower drawn after every step, and asks "
                       "the robot's questions in a dialog. Runs until Ctrl-C.",
                       epilog="example: ipu serve tasks/box_stacking.yaml -p boxes=4 "
                       "-p yellow_boxes=2 -p questions=5 --out my-prefs")
    p.add_argument("task", metavar="TASK", help="task file (YAML)")
    p.add_argument("-p", dest="params", action="append", metavar="K=V", default=[],
                   help="set a task parameter (repeatable); saved preference files "
                   "record them")
    add_listen_options(p, 8765)
    p.add_argument("--out", default="ipu-out", metavar="DIR",
                   help="the folder preference files, policies and trial logs are "
                   "written to, and the only one (default ipu-out; created)")
    p.set_defaults(run=run_serve)


def run_serve(args) -> int:
    try:
        import uvicorn

        from ipu.web.app import create_app
        from ipu.web.jobs import Session
        from ipu.web.server import config
    except ImportError as exc:
        return bad_input(f"ipu serve needs the web parts ({exc.name} is not installed)",
                         "pip install 'ipu[ui]'")
    out = Path(args.out)
    session = Session(args.task, args.params, out)      # the task checks first
    if problem := made_folder("--out", out):
        return bad_input(*problem)
    try:
        sock = _listen(args.host, args.port)
    except OSError as exc:
        return bad_input(f"ipu serve: cannot listen on {args.host}:{args.port}: "
                         f"{exc.strerror or exc}", "choose another --port (0: any free one), "
                         "or an address of this machine for --host")
    port = sock.getsockname()[1]
    app = create_app(session, served_hosts(args.host, port))
    if args.host not in LOOPBACK_NAMES + ("::1",):
        print(f"ipu serve: listening beyond this machine on {args.host}: anyone who can "
              "reach the port can plan and run trials", file=sys.stderr)
    shown = "127.0.0.1" if args.host in ("0.0.0.0", "::") else args.host
    print(f"ipu serve: http://{_bracketed(shown)}:{port}/ (writing to {out}/; Ctrl-C stops)",
          flush=True)
    uvicorn.Server(config(app)).run(sockets=[sock])
    return EXIT_OK


def served_hosts(host: str, port: int) -> set[str]:
    """The Host headers the app answers: its own address, and the loopback names when it
    listens on loopback."""
    names = {host} | (set(LOOPBACK_NAMES) if host in LOOPBACK_NAMES else set())
    if host in ("0.0.0.0", "::"):
        names |= set(LOOPBACK_NAMES) | {"::1", socket.gethostname()}
    hosts = {f"{_bracketed(n)}:{port}" for n in names}
    if port == 80:                      # browsers leave the default port out of Host
        hosts |= {_bracketed(n) for n in names}
    return hosts


def _bracketed(host: str) -> str:
    return f"[{host}]" if ":" in host else host


def _listen(host: str, port: int) -> socket.socket:
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind((host, port))
    sock.listen(64)
    sock.set_inheritable(True)
    return sock
