"""The kernel cache: hits skip code generation and numba, bad entries are rebuilt.

Whether numba compiled or loaded a kernel shows only in a fresh process, so those
tests run compile_probe.py in subprocesses and read the dispatchers' cache statistics.
"""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from ipu.compiler.cache import Entry, cache_root, task_hash
from ipu.compiler.codegen import CODEGEN_VERSION
from ipu.compiler.model import KERNEL_NAMES, compile_task

from kernel_diff import ROOT, check_config

PROBE = Path(__file__).with_name("compile_probe.py")
TIGER = ROOT / "tasks/tiger.yaml"


def probe(cache_dir, *params, task=TIGER):
    return subprocess.Popen([sys.executable, str(PROBE), str(task), str(cache_dir), *params],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)


def result(proc) -> dict:
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err.decode()[-3000:]
    return json.loads(out)


@pytest.fixture(scope="module")
def compiled_tiger(tmp_path_factory):
    """Tiger compiled once for the module, the way _compile_in compiles it, in a cache of
    its own (an entry of the run's shared cache may have been written by a compile that
    named the task file otherwise, and the generated file names it)."""
    return _compile_in(tmp_path_factory.mktemp("tiger-cache"))


@pytest.fixture
def tiger_copy(compiled_tiger, tmp_path):
    """A private copy of the module's compiled tiger entry: (cache root, entry)."""
    model = compiled_tiger
    folder = Path(model.source_path).parent
    root = tmp_path / "cache"
    shutil.copytree(folder, root / folder.name)
    return root, Entry(model.task_hash, root)


def test_concurrent_compiles_then_a_full_hit(tmp_path):
    """Two processes compiling one task at once both succeed (one waits for the other),
    and a third finds everything cached: no code generation, no numba compilation."""
    first, second = probe(tmp_path), probe(tmp_path)
    a, b = result(first), result(second)
    assert a["task_hash"] == b["task_hash"] and a["source_path"] == b["source_path"]
    assert sorted([a["cache_hit"], b["cache_hit"]]) == [False, True]
    waited = b if b["cache_hit"] else a
    assert sum(waited["numba_misses"].values()) == 0
    third = result(probe(tmp_path))
    assert third["cache_hit"]
    assert third["mtime_ns"] == waited["mtime_ns"], "a hit must not rewrite kernels.py"
    assert set(third["numba_hits"]) == set(KERNEL_NAMES)
    assert all(n >= 1 for n in third["numba_hits"].values()), third["numba_hits"]
    assert sum(third["numba_misses"].values()) == 0, third["numba_misses"]


def test_a_broken_numba_cache_is_recompiled(tiger_copy):
    root, entry = tiger_copy
    for f in (entry.folder / "__pycache__").glob("*.nb*"):
        f.write_bytes(f.read_bytes()[:20])                 # truncated index and objects
    after = result(probe(root))
    assert after["cache_hit"]                              # our entry was fine
    again = result(probe(root))
    assert sum(again["numba_misses"].values()) == 0        # and numba's is whole again


def _compile_in(root):
    task = check_config("tiger")
    return compile_task(task, TIGER.read_text(), cache_dir=root)


@pytest.mark.parametrize("damage", ["truncate", "hostile", "delete"])
def test_a_damaged_kernels_file_is_rebuilt_not_imported(tiger_copy, damage):
    root, entry = tiger_copy
    good = entry.kernels.read_bytes()
    if damage == "truncate":
        entry.kernels.write_bytes(good[: len(good) // 2])
    elif damage == "hostile":
        entry.kernels.write_text("raise SystemExit('imported a file that fails its checksum')\n")
    else:
        entry.kernels.unlink()
    model = _compile_in(root)
    assert not model.cache_hit
    assert entry.kernels.read_bytes() == good and entry.valid_meta() is not None
    out = model.sample_initial(2, seed=0)
    assert out.shape == (2, model.state_size)


@pytest.mark.parametrize("damage", ["truncate", "garbage", "codegen", "digest", "hash"])
def test_a_bad_or_stale_meta_is_rebuilt(tiger_copy, damage):
    root, entry = tiger_copy
    meta = json.loads(entry.meta_path.read_text())
    if damage == "truncate":
        entry.meta_path.write_text(entry.meta_path.read_text()[:30])
    elif damage == "garbage":
        entry.meta_path.write_bytes(b"\xff\x00 not json")
    else:
        key = {"codegen": "codegen", "digest": "codegen_digest", "hash": "hash"}[damage]
        meta[key] = "0" if key == "codegen" else "f" * 64
        entry.meta_path.write_text(json.dumps(meta))
    model = _compile_in(root)
    assert not model.cache_hit
    fresh = entry.valid_meta()
    assert fresh is not None and fresh["codegen"] == CODEGEN_VERSION
    assert _compile_in(root).cache_hit


def test_no_temporary_files_are_left(tiger_copy):
    root, entry = tiger_copy
    entry.meta_path.unlink()
    _compile_in(root)
    leftovers = [p.name for p in entry.folder.iterdir() if p.name.startswith(".") and
                 p.name != ".lock"]
    assert leftovers == []


def test_the_hash_covers_text_parameters_preferences_and_version():
    base = task_hash("text", {"a": 1, "b": 2.5})
    assert task_hash("text", {"b": 2.5, "a": 1}) == base            # order is not meaning
    assert len({base, task_hash("text ", {"a": 1, "b": 2.5}),
                task_hash("text", {"a": 2, "b": 2.5}), task_hash("text", {"a": True, "b": 2.5}),
                task_hash("text", {"a": 1, "b": 2.5}, "prefs"),
                task_hash("text", {"a": 1, "b": 2.5}, extra=[1])}) == 6


def test_the_generator_digest_reads_every_code_generation_module():
    from ipu.compiler import cache
    compiler = ROOT / "compiler"
    generators = {p.name for p in compiler.glob("codegen*.py")} | {"kernel_prelude.py"}
    assert generators <= set(cache._GENERATORS)
    assert all((compiler / name).is_file() for name in cache._GENERATORS)


def test_preferences_change_the_hash_even_without_their_text(pairs):
    from ipu.compiler import CheckOptions, check_task
    from ipu.compiler.model import hash_of
    from ipu.dsl import load_prefs_file, load_task_file
    spec = load_task_file(ROOT / "tasks/box_stacking.yaml")
    prefs = load_prefs_file(ROOT / "tasks/prefs/no_yellow_on_level_1.yaml")
    text = (ROOT / "tasks/box_stacking.yaml").read_text()
    plain = check_task(spec)
    with_prefs = check_task(spec, CheckOptions(prefs=prefs))
    assert hash_of(plain, text) != hash_of(with_prefs, text)


def test_cache_root_precedence(monkeypatch, tmp_path):
    monkeypatch.setenv("IPU_CACHE_DIR", str(tmp_path / "a"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "b"))
    assert cache_root() == tmp_path / "a"
    monkeypatch.delenv("IPU_CACHE_DIR")
    assert cache_root() == tmp_path / "b" / "ipu"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_root() == tmp_path / "home" / ".cache" / "ipu"
