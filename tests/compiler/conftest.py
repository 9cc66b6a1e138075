"""Fixtures: every task configuration compiled once per session into a temporary cache.

Numba compiles one function at a time per process, so the configurations are compiled
in background processes (two at a time) as soon as the first test asks for one; a test
then waits only for its own configuration and loads it from the cache.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))          # the helper modules beside the tests

from kernel_diff import BY_ID, CONFIG_IDS, Pair, is_cached  # noqa: E402
WORKERS = max(1, min(2, os.cpu_count() or 1))


class Background:
    """Compiles configurations in subprocesses; `wait(id)` blocks until one is ready."""

    def __init__(self, cache_dir: Path, ids):
        self.cache_dir, self.running = cache_dir, {}
        self.done = {cid for cid in ids if is_cached(cid, cache_dir)}
        self.pending = [cid for cid in ids if cid not in self.done]
        self._fill()

    def _start(self, cid):
        cmd = [sys.executable, str(HERE / "kernel_diff.py"), cid, str(self.cache_dir)]
        self.running[cid] = subprocess.Popen(cmd, stdout=subprocess.DEVNULL,
                                             stderr=subprocess.PIPE, cwd=HERE.parents[1])

    def _fill(self):
        while self.pending and len(self.running) < WORKERS:
            self._start(self.pending.pop(0))

    def wait(self, cid):
        if cid in self.done:
            return
        if cid in self.pending:
            self.pending.remove(cid)
            self._start(cid)
        proc = self.running.pop(cid)
        _, err = proc.communicate()
        self.done.add(cid)
        self._fill()
        if proc.returncode != 0:
            raise RuntimeError(f"compiling {cid} failed:\n{err.decode()[-3000:]}")

    def stop(self):
        for proc in self.running.values():
            proc.kill()
            proc.wait()


@pytest.fixture(scope="session")
def kernel_cache(tmp_path_factory) -> Path:
    """A fresh cache per session; IPU_TEST_CACHE_DIR keeps one across sessions (faster
    reruns while working on the tests; it never changes what is tested)."""
    keep = os.environ.get("IPU_TEST_CACHE_DIR")
    return Path(keep) if keep else tmp_path_factory.mktemp("ipu-kernels")


@pytest.fixture(scope="session")
def pairs(kernel_cache):
    """pairs(config_id) -> Pair (compiled model + interpreter), each made once."""
    background = Background(kernel_cache, CONFIG_IDS)
    made = {}

    def get(cid: str) -> Pair:
        if cid not in made:
            assert cid in BY_ID, cid
            background.wait(cid)
            made[cid] = Pair.of(cid, kernel_cache)
        return made[cid]

    yield get
    background.stop()


def pytest_collection_modifyitems(session, config, items):
    """The differential walks first: they keep this process busy while the background
    compiles the configurations the later ones need (the others only wait)."""
    def heavy(item):
        return 0 if item.originalname == "test_kernels_agree_with_the_interpreter" else 1
    items.sort(key=heavy)                    # stable: the order within each group stays
