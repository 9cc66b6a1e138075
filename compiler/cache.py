"""The kernel cache: one folder per task hash, safe to share between processes.

    $IPU_CACHE_DIR, else $XDG_CACHE_HOME/ipu, else ~/.cache/ipu
      <hash[:24]>/
        kernels.py        the generated module (numba caches beside it, `cache=True`)
        __pycache__/      numba's index and object files, keyed by kernels.py's content
        meta.json         hash, codegen version and digest, sha256 of kernels.py, faults

Every file is written to a temporary name in the same folder and moved into place with
``os.replace``, and the check-then-build of an entry runs under an exclusive lock, so
two processes compiling the same task never see half a file. An entry whose meta does
not match (another codegen, a truncated or edited kernels.py) is rebuilt, never
imported. Deleting the whole folder is always safe.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import json
import os
import shutil
import sys
import tempfile
from dataclasses import fields, is_dataclass
from pathlib import Path

from .codegen import CODEGEN_VERSION

KERNELS, META = "kernels.py", "meta.json"
# The modules whose text decides what the generated code does; an entry built by
# another version of any of them is stale even if nobody bumped CODEGEN_VERSION.
_GENERATORS = ("codegen.py", "codegen_emit.py", "codegen_text.py", "codegen_facts.py",
               "codegen_expressions.py", "codegen_statements.py", "codegen_channels.py",
               "codegen_kernels.py", "codegen_prelude.py", "kernel_prelude.py",
               "interpret.py", "layout.py", "observations.py", "bounds.py")


def cache_root() -> Path:
    """Where compiled tasks live (see the module docstring)."""
    if os.environ.get("IPU_CACHE_DIR"):
        return Path(os.environ["IPU_CACHE_DIR"])
    if os.environ.get("XDG_CACHE_HOME"):
        return Path(os.environ["XDG_CACHE_HOME"]) / "ipu"
    return Path.home() / ".cache" / "ipu"


def task_hash(spec_text: str, params: dict, prefs_text: str | None = None,
              extra=None) -> str:
    """sha256 of the task text, the canonical parameters and preferences, and the
    codegen version. ``extra`` is any further IR that decides the code (constraints)."""
    doc = {"codegen": CODEGEN_VERSION, "task": spec_text, "prefs": prefs_text,
           "params": {str(k): canonical(v) for k, v in sorted(params.items())},
           "extra": canonical(extra)}
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return hashlib.sha256(text.encode()).hexdigest()


def canonical(x):
    """Plain JSON data for a value or IR tree, without source positions."""
    if is_dataclass(x) and not isinstance(x, type):
        return [type(x).__name__] + [[f.name, canonical(getattr(x, f.name))]
                                     for f in fields(x) if f.name != "span"]
    if isinstance(x, dict):
        return [[canonical(k), canonical(v)] for k, v in x.items()]
    if isinstance(x, (list, tuple)):
        return [canonical(i) for i in x]
    if isinstance(x, (set, frozenset)):
        return sorted((canonical(i) for i in x), key=repr)
    if isinstance(x, float):
        return repr(x)                     # exact, and NaN/inf stay JSON
    if x is None or isinstance(x, (bool, int, str)):
        return x
    return repr(x)


def codegen_digest() -> str:
    here = Path(__file__).parent
    h = hashlib.sha256(CODEGEN_VERSION.encode())
    for name in _GENERATORS:
        h.update((here / name).read_bytes())
    return h.hexdigest()


def sha256_file(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


class Entry:
    """The cache folder of one task hash."""

    def __init__(self, digest: str, root: Path | None = None):
        self.hash = digest
        self.folder = (root or cache_root()) / digest[:24]
        self.kernels = self.folder / KERNELS
        self.meta_path = self.folder / META

    @contextlib.contextmanager
    def locked(self):
        """Exclusive use of the entry (check, build, first compile) across processes."""
        self.folder.mkdir(parents=True, exist_ok=True)
        try:
            handle = open(self.folder / ".lock", "a+")
        except OSError:
            if self.valid_meta() is None:
                raise
            yield self                   # a complete entry in a read-only cache: it
            return                       # cannot change, so it needs no lock
        with handle:
            try:
                import fcntl
            except ImportError:                  # not POSIX: atomic writes still hold
                yield self
                return
            fcntl.flock(handle, fcntl.LOCK_EX)
            try:
                yield self
            finally:
                fcntl.flock(handle, fcntl.LOCK_UN)

    def valid_meta(self) -> dict | None:
        """The meta of a complete entry built by this codegen, else None."""
        try:
            meta = json.loads(self.meta_path.read_text(encoding="utf-8"))
            ok = (meta.get("hash") == self.hash and meta.get("codegen") == CODEGEN_VERSION
                  and meta.get("codegen_digest") == codegen_digest()
                  and meta.get("kernels_sha256") == sha256_file(self.kernels))
        except (OSError, ValueError, AttributeError):
            return None
        return meta if ok else None

    def write(self, source: str, meta: dict) -> dict:
        """Replace the entry: kernels first, meta last (a reader checks the meta)."""
        stale = self.folder / "__pycache__"
        if stale.exists():                       # numba objects of an older kernels.py
            shutil.rmtree(stale, ignore_errors=True)
        data = source.encode("utf-8")
        meta = {**meta, "hash": self.hash, "codegen": CODEGEN_VERSION,
                "codegen_digest": codegen_digest(),
                "kernels_sha256": hashlib.sha256(data).hexdigest()}
        _atomic_write(self.kernels, data)
        _atomic_write(self.meta_path, json.dumps(meta, indent=1).encode("utf-8"))
        return meta

    def load(self, fresh: bool = False):
        """Import kernels.py. The module name is fixed by the hash and the file's content:
        numba's cache re-imports the module by name when it loads a compiled kernel in
        another process, and the same file imported twice here is the same module."""
        name = f"ipu_kernels_{self.hash[:24]}_{sha256_file(self.kernels)[:12]}"
        if name in sys.modules and not fresh:
            return sys.modules[name]
        spec = importlib.util.spec_from_file_location(name, self.kernels)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        try:
            spec.loader.exec_module(module)
        except BaseException:
            sys.modules.pop(name, None)
            raise
        return module

    def drop_numba_cache(self):
        shutil.rmtree(self.folder / "__pycache__", ignore_errors=True)


def _atomic_write(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def scratch_root() -> Path:
    """A private cache for this process, removed at exit: where kernels are compiled when
    the cache folder cannot be used (a file, read-only, full)."""
    import atexit
    root = Path(tempfile.mkdtemp(prefix="ipu-cache-"))
    atexit.register(shutil.rmtree, root, ignore_errors=True)
    return root


__all__ = ["Entry", "cache_root", "scratch_root", "task_hash", "canonical", "codegen_digest"]
