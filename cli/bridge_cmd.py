"""`ipu bridge`: a simulated robot bridge on the link protocol, with faults on request."""

from __future__ import annotations

import os
import secrets
import signal
import sys

from .commands import add_listen_options, seconds
from .messages import EXIT_OK, bad_input

LOCAL = "127.0.0.1"
LOOPBACK = (LOCAL, "localhost", "::1")


def add_bridge(sub) -> None:
    p = sub.add_parser("bridge", help="run a simulated robot bridge (pymunk) on a TCP port",
                       description="Serve the robot link protocol (docs/hardware.md) with "
                       "the pymunk world and a simulated arm behind it, so that ipu run "
                       "--world tcp://HOST:PORT can be tried, and its handling of a bad "
                       "link tested, without a robot. The client lays out the world with "
                       "a scene command. Runs until Ctrl-C or SIGTERM.",
                       epilog="example: ipu bridge --port 7700 --fault drop:2 --fault "
                       "delay:3:40   (then: ipu run p.json --world tcp://127.0.0.1:7700)")
    add_listen_options(p, 7700)
    p.add_argument("--fault", action="append", default=[], metavar="F",
                   help="misbehave on purpose, repeatable: refuse:N, drop:K, delay:K:S, "
                   "malformed:K, contradict:K[:DX], die:K[:S] (K: the K-th arm command, "
                   "or all; docs/hardware.md says what each does)")
    p.add_argument("--token", default=os.environ.get("IPU_BRIDGE_TOKEN"), metavar="T",
                   help="require this shared token in the client's hello (default: "
                   "$IPU_BRIDGE_TOKEN; listening beyond this machine without one, the "
                   "bridge makes up a token and prints it)")
    p.add_argument("--heartbeat", type=seconds(0.01, 60), default=0.5, metavar="S",
                   help="seconds between heartbeats (default 0.5)")
    p.set_defaults(run=run_bridge)


def run_bridge(args) -> int:
    from ipu.hardware.bridge import FakeBridge
    from ipu.hardware.faults import Faults, parse_fault
    faults = Faults()
    try:
        for word in args.fault:
            parse_fault(word, faults)
    except ValueError as exc:
        return bad_input(f"--fault: {exc}", "e.g. --fault drop:2 --fault delay:3:40")
    token = args.token or (None if args.host in LOOPBACK else secrets.token_urlsafe(12))
    bridge = FakeBridge(args.host, args.port, faults, token=token,
                        heartbeat=args.heartbeat)
    try:
        port = bridge.start()
    except OSError as exc:
        return bad_input(f"ipu bridge: cannot listen on {args.host}:{args.port}: "
                         f"{exc.strerror or exc}", "choose another --port (0: any free one)")
    if args.host not in LOOPBACK:
        made_up = "" if args.token else (f"; clients must give this token: --token {token} "
                                         "(or $IPU_BRIDGE_TOKEN)")
        print(f"ipu bridge: listening beyond this machine on {args.host}: anyone who can "
              "reach the port and knows the token can move the arm" + made_up,
              file=sys.stderr)
    print(f"ipu bridge: listening on {args.host}:{port}", flush=True)
    signal.signal(signal.SIGTERM, lambda *_: bridge.stop())
    try:
        bridge.serve()
    except KeyboardInterrupt:
        bridge.stop()
        print(f"ipu bridge: interrupted after {bridge.received} commands", file=sys.stderr)
        return 130
    print(f"ipu bridge: stopped after {bridge.received} commands", file=sys.stderr)
    return EXIT_OK

