"""Fixtures: every task configuration compiled once per run, into the run's shared cache
(tests/conftest.py), so a configuration other files compile too is compiled once.

Numba compiles one function at a time per process, so in a run on one process the
configurations are compiled in background processes (two at a time) as soon as the
first test asks for one; a test then waits only for its own configuration and loads it
from the cache. Under pytest-xdist every core runs a worker already: there each
configuration is compiled when a test first asks for it, in the worker itself (a
background process would cost its own start and compile what this worker may never
use).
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
        if is_cached(cid, self.cache_dir):    # another process of the run compiled it
            self.running[cid] = None
            return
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
        self.done.add(cid)
        if proc is None:
            self._fill()
            return
        _, err = proc.communicate()
        self._fill()
        if proc.returncode != 0:
            raise RuntimeError(f"compiling {cid} failed:\n{err.decode()[-3000:]}")

    def stop(self):
        for proc in self.running.values():
            if proc is not None:
                proc.kill()
                proc.wait()


@pytest.fixture(scope="session")
def kernel_cache(shared_cache) -> Path:
    """The run's cache of compiled tasks (fresh per run; IPU_TEST_CACHE_DIR keeps one
    across runs, see tests/conftest.py)."""
    return shared_cache


@pytest.fixture(scope="session")
def pairs(kernel_cache):
    """pairs(config_id) -> Pair (compiled model + interpreter), each made once."""
    background = None if os.environ.get("PYTEST_XDIST_WORKER") else \
        Background(kernel_cache, CONFIG_IDS)
    made = {}

    def get(cid: str) -> Pair:
        if cid not in made:
            assert cid in BY_ID, cid
            if background is not None:
                background.wait(cid)
            made[cid] = Pair.of(cid, kernel_cache)      # compiles it if need be
        return made[cid]

    yield get
    if background is not None:
        background.stop()


def pytest_collection_modifyitems(session, config, items):
    """The differential walks first: they keep this process busy while the background
    compiles the configurations the later ones need (the others only wait)."""
    def heavy(item):
        return 0 if item.originalname == "test_kernels_agree_with_the_interpreter" else 1
    items.sort(key=heavy)                    # stable: the order within each group stays
