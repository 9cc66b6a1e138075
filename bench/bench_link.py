"""Round trip of one command over the robot link on loopback, against the same call on
a local simulated arm.

    .venv/bin/python bench/bench_link.py [--commands 2000] [--boxes 6]

Starts `ipu bridge --port 0` as its own process (as a robot bridge would be), lays out
a world of a foundation and BOXES boxes with a scene command, and times COMMANDS
``poses`` commands (every pose read back: the largest regular answer) and COMMANDS
``home`` commands (no motion) through TcpArm, then the same calls on a SimArm in this
process. The overhead of the link is the difference of the medians. The machine may be
shared: quote medians.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import subprocess
import sys
import time

from ipu.hardware import BodySpec, BoxWorld, Placement, SimArm, WorldSettings
from ipu.hardware.tcp_arm import LinkSettings, TcpArm


def scene(boxes: int):
    specs = [BodySpec("base", 0.1, 0.05, 0.01, 0.0, 0.05, 0.025, fixed=True)]
    specs += [BodySpec(f"box_{i}", 0.1, 0.05, 0.01, 0.01, 0.025, 0.025)
              for i in range(1, boxes + 1)]
    return specs, [Placement("base", 0, 0.0)], WorldSettings(reach=(-1.0, 1.0),
                                                             storage_x=-1.2)


def timed(call, n: int) -> list[float]:
    out = []
    for _ in range(n):
        began = time.perf_counter()
        call()
        out.append(time.perf_counter() - began)
    return out


def start_bridge() -> tuple[subprocess.Popen, int]:
    proc = subprocess.Popen([sys.executable, "-m", "ipu.cli.main", "bridge", "--port", "0"],
                            stdout=subprocess.PIPE, text=True)
    line = proc.stdout.readline()               # "ipu bridge: listening on HOST:PORT"
    return proc, int(line.rsplit(":", 1)[1])


def machine() -> str:
    import os
    try:
        with open("/proc/cpuinfo") as f:
            name = next(line.split(":", 1)[1].strip() for line in f
                        if line.startswith("model name"))
    except (OSError, StopIteration):
        name = platform.machine()
    return f"{name}, {os.cpu_count()} cores"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--commands", type=int, default=2000)
    ap.add_argument("--boxes", type=int, default=6)
    args = ap.parse_args()
    specs, places, settings = scene(args.boxes)
    proc, port = start_bridge()
    try:
        arm = TcpArm("127.0.0.1", port, LinkSettings())
        arm.scene(specs, places, settings)
        timed(arm.poses, 100)                    # warm up both ends
        remote = {"poses": timed(arm.poses, args.commands),
                  "home": timed(arm.home, args.commands)}
        arm.close()
    finally:
        proc.terminate()
        proc.wait(10)
    local_arm = SimArm(BoxWorld(specs, places, settings))
    timed(local_arm.poses, 100)
    local = {"poses": timed(local_arm.poses, args.commands),
             "home": timed(local_arm.home, args.commands)}
    print(f"{machine()}, Python {platform.python_version()}, "
          f"{args.commands} commands each, {args.boxes + 1} bodies\n")
    print("| command | over the link: median ms | p90 ms | local SimArm: median ms "
          "| link overhead: median ms |")
    print("|---|---:|---:|---:|---:|")
    for name in remote:
        r, lo = remote[name], local[name]
        p90 = statistics.quantiles(r, n=10)[-1]
        print(f"| {name} | {statistics.median(r) * 1e3:.3f} | {p90 * 1e3:.3f} | "
              f"{statistics.median(lo) * 1e3:.3f} | "
              f"{(statistics.median(r) - statistics.median(lo)) * 1e3:.3f} |")


if __name__ == "__main__":
    main()
