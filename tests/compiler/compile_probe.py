"""Compile one task in a fresh process and report what the cache did, as JSON.

    python compile_probe.py TASK CACHE_DIR [K=V ...]

Used by test_kernel_cache.py: a separate process is the only honest way to see
whether numba loaded a kernel from its cache or compiled it.
"""

import json
import sys
from pathlib import Path

from ipu.compiler import CheckOptions, check_task, compile_task
from ipu.compiler.model import KERNEL_NAMES
from ipu.dsl import load_task_file
from ipu.dsl.source import Span


def main(task_path: str, cache_dir: str, pairs) -> dict:
    span = Span("<probe>", 1, 1, 1, 2)
    overrides = {k: (v, span) for k, v in (p.split("=", 1) for p in pairs)}
    task = check_task(load_task_file(task_path), CheckOptions(overrides=overrides))
    model = compile_task(task, Path(task_path).read_text(), cache_dir=cache_dir)
    stats = {name: getattr(model.kernels, name).stats for name in KERNEL_NAMES}
    return {"cache_hit": model.cache_hit, "task_hash": model.task_hash,
            "source_path": model.source_path,
            "mtime_ns": Path(model.source_path).stat().st_mtime_ns,
            "numba_hits": {n: sum(s.cache_hits.values()) for n, s in stats.items()},
            "numba_misses": {n: sum(s.cache_misses.values()) for n, s in stats.items()}}


if __name__ == "__main__":
    print(json.dumps(main(sys.argv[1], sys.argv[2], sys.argv[3:])))
