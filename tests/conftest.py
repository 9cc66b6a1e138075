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


class LinkProxy:
    """A man in the middle of the robot link, on 127.0.0.1: lines from the client go to
    the bridge as they are; each line the bridge answers is handed to
    ``rewrite(message: dict) -> bytes | dict | None`` (None: as it came; a dict is
    encoded; bytes are sent raw, a newline added), so a test can play a hostile or
    broken bridge on top of a real simulated one."""

    def __init__(self, upstream_port: int, rewrite):
        import socket
        import threading
        self.upstream, self.rewrite = upstream_port, rewrite
        self.seen: list[dict] = []            # every message the bridge answered
        self.sent: list[dict] = []            # every message the client sent
        self._listener = socket.create_server(("127.0.0.1", 0))
        self.port = self._listener.getsockname()[1]
        self._sockets: list = []
        self._stopping = threading.Event()
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        import socket
        import threading
        while not self._stopping.is_set():
            try:
                client, _ = self._listener.accept()
                bridge = socket.create_connection(("127.0.0.1", self.upstream), 2)
            except OSError:
                return
            self._sockets += [client, bridge]
            threading.Thread(target=self._pump, args=(client, bridge, self._to_bridge),
                             daemon=True).start()
            threading.Thread(target=self._pump, args=(bridge, client, self._to_client),
                             daemon=True).start()

    def _to_bridge(self, line: bytes) -> bytes:
        import json
        try:
            self.sent.append(json.loads(line))
        except ValueError:
            pass
        return line

    def _to_client(self, line: bytes) -> bytes:
        import json
        message = json.loads(line)
        self.seen.append(message)
        out = self.rewrite(message)
        if out is None:
            return line
        if isinstance(out, dict):
            return json.dumps(out).encode()
        return out

    def _pump(self, source, sink, change) -> None:
        buffer = b""
        try:
            while True:
                data = source.recv(65536)
                if not data:
                    break
                buffer += data
                while b"\n" in buffer:
                    line, buffer = buffer.split(b"\n", 1)
                    sink.sendall(change(line) + b"\n")
        except OSError:
            pass
        finally:
            for s in (source, sink):
                try:
                    s.close()
                except OSError:
                    pass

    def stop(self) -> None:
        self._stopping.set()
        self._listener.close()
        for s in self._sockets:
            try:
                s.close()
            except OSError:
                pass


@pytest.fixture
def link_proxy():
    """link_proxy(bridge, rewrite) -> a started LinkProxy in front of a fake bridge,
    stopped after the test (see LinkProxy)."""
    started = []

    def start(bridge, rewrite):
        proxy = LinkProxy(bridge.port, rewrite)
        started.append(proxy)
        return proxy
    yield start
    for proxy in started:
        proxy.stop()


@pytest.fixture(scope="session")
def box_stacking_policy(tmp_path_factory, shared_cache) -> Path:
    """A policy file of three-box stacking planned as `ipu plan` plans it by default,
    once per worker, for the tests that run trials of it over the robot link."""
    from ipu.cli.main import main
    path = tmp_path_factory.mktemp("box-stacking-policy") / "p.json"
    os.environ["IPU_CACHE_DIR"] = str(shared_cache)
    try:
        assert main(["plan", "tasks/box_stacking.yaml", "-p", "boxes=3", "-o", str(path),
                     "--quiet"]) == 0
    finally:
        del os.environ["IPU_CACHE_DIR"]
    return path
