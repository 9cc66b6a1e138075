"""Outputs go to a new path or a regular file, nothing else: a device node, a pipe or a
socket given as `-o`, `--log` or `--knowledge` is refused (exit 2, one message and a
hint) before any work, and the writers themselves refuse it too, so that no front end
can rename a file over a device node. Every output gets the mode a new file gets
(0666 less the umask).

The device nodes are made by the tests in their own folder (a character device with
/dev/null's numbers, when the test runs as root; skipped otherwise) and FIFOs; the
real /dev/full and /dev/null are never touched."""

import os
import stat
from pathlib import Path

import pytest

from ipu.cli.main import main
from ipu.runtime.documents import (JsonLinesLog, OutputFileError, atomic_write_bytes,
                                   not_a_regular_file)

ROOT = Path(__file__).resolve().parents[2]
TIGER = "tasks/tiger.yaml"

pytestmark = pytest.mark.usefixtures("isolated_cache")


@pytest.fixture(autouse=True)
def _at_repo_root(monkeypatch):
    monkeypatch.chdir(ROOT)


def char_device(folder: Path) -> Path:
    """A character device node with /dev/null's numbers, made in ``folder``."""
    path = folder / "device"
    try:
        os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    except (PermissionError, OSError) as exc:
        pytest.skip(f"cannot make a device node here ({exc})")
    return path


def fifo(folder: Path) -> Path:
    path = folder / "pipe"
    os.mkfifo(path)
    return path


@pytest.fixture(params=["device", "fifo"])
def special(request, tmp_path) -> Path:
    return char_device(tmp_path) if request.param == "device" else fifo(tmp_path)


def untouched(path: Path, kind: str) -> bool:
    mode = os.lstat(path).st_mode
    return stat.S_ISCHR(mode) if kind == "device" else stat.S_ISFIFO(mode)


def kind_of(path: Path) -> str:
    return "device" if stat.S_ISCHR(os.lstat(path).st_mode) else "fifo"


def refused(capsys, *argv) -> str:
    capsys.readouterr()
    status = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert status == 2, err
    assert "internal error" not in err and "Traceback" not in err
    assert "not a regular file" in err and "hint:" in err, err
    return err


# ---------------------------------------------------------------- the command line


@pytest.mark.parametrize("command", [["doc", TIGER], ["export", TIGER],
                                     ["plan", TIGER, "--quiet"]])
def test_o_onto_a_device_or_pipe_is_refused_and_the_node_kept(command, special, capsys):
    kind = kind_of(special)
    err = refused(capsys, *command, "-o", special)
    assert f"-o {special}" in err
    assert untouched(special, kind)


@pytest.fixture(scope="module")
def planned(tmp_path_factory, cache_dir) -> str:
    """The text of a small Tiger policy, planned once for the module."""
    out = tmp_path_factory.mktemp("planned") / "p.json"
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("IPU_CACHE_DIR", str(cache_dir))
        mp.chdir(ROOT)
        assert main(["plan", TIGER, "--solver", "pgi", "--length", "3", "--width", "3",
                     "--particles", "100", "--iterations", "2", "--quiet",
                     "-o", str(out)]) == 0
    return out.read_text()


@pytest.fixture
def policy(planned, tmp_path) -> Path:
    path = tmp_path / "p.json"
    path.write_text(planned)
    return path


@pytest.mark.parametrize("option", ["--log", "--knowledge"])
def test_run_refuses_a_log_or_knowledge_file_that_is_not_a_regular_file(
        option, policy, special, capsys):
    kind = kind_of(special)
    err = refused(capsys, "run", policy, option, special)
    assert option in err
    assert untouched(special, kind)


def test_graph_refuses_a_device(policy, tmp_path, capsys):
    node = char_device(tmp_path)
    refused(capsys, "graph", policy, "-o", node)
    assert untouched(node, "device")


# ---------------------------------------------------------------- the writers themselves


def test_the_atomic_writer_refuses_what_is_not_a_regular_file(special):
    kind = kind_of(special)
    with pytest.raises(OutputFileError, match="not a regular file"):
        atomic_write_bytes(special, b"x")
    assert untouched(special, kind)
    assert os.listdir(special.parent) == [special.name]     # no temporary file left


def test_the_policy_knowledge_and_pomdp_writers_refuse_a_device(tmp_path):
    from ipu.app.exports import write_pomdp
    from ipu.runtime.policy_file import write_policy
    node = char_device(tmp_path)
    with pytest.raises(OutputFileError):
        write_policy(node, {"format": "ipu-policy"})
    with pytest.raises(OutputFileError):
        write_pomdp(None, node)             # refused before the model is even read
    assert untouched(node, "device")


def test_a_log_is_never_opened_on_a_device_or_a_pipe(special):
    # a pipe nobody reads would block the open; a device cannot be fsynced (OSError 22)
    kind = kind_of(special)
    with pytest.raises(OutputFileError, match="not a regular file"):
        JsonLinesLog(special)
    assert untouched(special, kind)


def test_a_log_over_a_regular_file_replaces_its_lines(tmp_path):
    path = tmp_path / "run.jsonl"
    path.write_text("old line, longer than the new one\n" * 3)
    log = JsonLinesLog(path)
    log.write({"t": 0})
    log.close()
    assert path.read_text() == '{"t": 0}\n'


def test_what_a_path_is():
    assert not_a_regular_file(ROOT / "no such file") is None
    assert not_a_regular_file(ROOT / TIGER) is None
    assert not_a_regular_file(ROOT / "tasks") == "a folder"


# ---------------------------------------------------------------- modes


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def test_export_follows_the_umask_like_every_other_output(tmp_path, capsys, umask_022):
    out = tmp_path / "tiger.pomdp"
    assert main(["export", TIGER, "-o", str(out)]) == 0
    assert stat.S_IMODE(out.stat().st_mode) == 0o644
    page = tmp_path / "tiger.md"
    assert main(["doc", TIGER, "-o", str(page)]) == 0
    assert stat.S_IMODE(page.stat().st_mode) == 0o644


def test_a_log_follows_the_umask(tmp_path, umask_022):
    path = tmp_path / "run.jsonl"
    JsonLinesLog(path).close()
    assert stat.S_IMODE(path.stat().st_mode) == 0o644


# ---------------------------------------------------------------- names


@pytest.mark.parametrize("command", [["doc", TIGER], ["export", TIGER]])
def test_an_output_name_that_starts_with_a_dash_is_refused(command, tmp_path, capsys):
    target = tmp_path / "-rf.md"
    capsys.readouterr()
    assert main([*command, f"-o{target}"]) == 2
    err = capsys.readouterr().err
    assert "starts with '-'" in err and "hint: name it without the '-', e.g. rf.md" in err
    assert not target.exists()
