"""Suite-wide test settings."""

import os
from pathlib import Path

import pytest
from hypothesis import settings

# The first call of a jitted function compiles it, which can take longer than
# hypothesis' default 200 ms deadline on a loaded machine; a deadline there only
# measures numba. Tests that guard against hangs set their own deadline explicitly.
settings.register_profile("ipu", deadline=None)
settings.load_profile("ipu")


@pytest.fixture(scope="session")
def shared_cache(tmp_path_factory) -> Path:
    """One cache of compiled tasks for the whole run, shared by the pytest-xdist workers
    (the cache is safe between processes), so that a task planned by tests in several
    files compiles once. IPU_TEST_CACHE_DIR keeps one across runs (faster reruns while
    working on the tests; it never changes what is tested)."""
    keep = os.environ.get("IPU_TEST_CACHE_DIR")
    if keep:
        return Path(keep)
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent                      # the run's folder, above each worker's
    path = root / "ipu-cache"
    path.mkdir(exist_ok=True)
    return path


@pytest.fixture
def bridge_with():
    """bridge_with(*fault words, **options) -> a started fake robot bridge on 127.0.0.1
    (an ephemeral port, fast heartbeats), stopped after the test."""
    from ipu.hardware.bridge import FakeBridge
    from ipu.hardware.faults import Faults, parse_fault
    started = []

    def start(*words, **options):
        faults = Faults()
        for word in words:
            parse_fault(word, faults)
        bridge = FakeBridge("127.0.0.1", 0, faults, heartbeat=0.1, **options)
        bridge.start()
        started.append(bridge)
        return bridge
    yield start
    for bridge in started:
        bridge.stop()


@pytest.fixture
def task_copy(tmp_path):
    """task_copy(text, name) -> the path of a changed copy of a shipped task, written in
    the test's folder with the shipped tasks/lib/ beside it (shipped tasks import from
    it with paths relative to themselves)."""
    import shutil
    root = Path(__file__).resolve().parents[1]

    def write(text: str, name: str) -> Path:
        if not (tmp_path / "lib").exists():
            shutil.copytree(root / "tasks" / "lib", tmp_path / "lib")
        path = tmp_path / name
        path.write_text(text)
        return path
    return write
