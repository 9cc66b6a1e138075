"""Files ipu writes and reads back later (policies, knowledge, trial logs).

Written atomically; read with a size limit and validated field by field before any of
their numbers reach a kernel, because a user may have edited, truncated or made one.
"""

from __future__ import annotations

import fcntl
import json
import math
import os
import stat
import tempfile
from pathlib import Path

from pydantic import BaseModel, ValidationError

# A 15 x 15 policy graph of box stacking is about 200 kB; a file thousands of times
# larger is not one ipu wrote, and reading it would only fill the memory.
MAX_DOCUMENT_BYTES = 64 * 2**20


class InputFileError(ValueError):
    """A file ipu wrote earlier that cannot be used now: a message and a hint."""

    def __init__(self, message: str, hint: str | None = None):
        super().__init__(message)
        self.message, self.hint = message, hint


def read_json(path, error: type[InputFileError], kind: str, hint: str):
    """The JSON value in ``path``, or ``error`` naming the ``kind`` of file it should be."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_DOCUMENT_BYTES:
            raise error(f"{path}: {size:,} bytes is too large for {kind} (at most "
                        f"{MAX_DOCUMENT_BYTES:,})", hint)
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise error(f"{path}: no such {kind}", hint) from None
    except IsADirectoryError:
        raise error(f"{path}: is a folder, not {kind}", hint) from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        reason = "nested too deeply" if isinstance(exc, RecursionError) else str(exc)
        raise error(f"{path}: not a readable {kind} ({reason})", hint) from None


def validated(schema: type[BaseModel], data, path, error: type[InputFileError], hint: str):
    """``data`` as ``schema``, or ``error`` naming the first wrong field by its path in the
    file (``graph.nodes[3].action``) and how many more there are."""
    try:
        return schema.model_validate(data)
    except ValidationError as exc:
        problems = exc.errors(include_url=False)
        first = problems[0]
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        where = field_path(first["loc"]) or "the file"
        raise error(f"{path}: {where}: {first['msg']}{more}", hint) from None
    except RecursionError:
        raise error(f"{path}: nested too deeply", hint) from None


def is_version(value, expected: int) -> bool:
    """``value`` is the integer ``expected`` (JSON's ``true`` equals 1 in Python, and a
    file that says ``"version": true`` is not one ipu wrote)."""
    return type(value) is int and value == expected


def field_path(loc) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


class OutputFileError(InputFileError):
    """A path ipu was asked to write that it must not write: a device, a pipe, a socket
    or a folder. Renaming a new file over a device node would replace the node."""


_NOT_REGULAR = ((stat.S_ISDIR, "a folder"), (stat.S_ISCHR, "a character device"),
                (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a pipe (FIFO)"),
                (stat.S_ISSOCK, "a socket"))


def not_a_regular_file(path) -> str | None:
    """What ``path`` is ("a character device", ...) when something other than a regular
    file is there (a symbolic link is followed); None for a regular file or no file."""
    try:
        mode = os.stat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return None
    return _what(mode)


def _what(mode: int) -> str | None:
    if stat.S_ISREG(mode):
        return None
    return next((what for test, what in _NOT_REGULAR if test(mode)), "not a regular file")


def refuse_unless_writable_target(path) -> None:
    """OutputFileError unless ``path`` is a new path or a regular file: the writers below
    call it themselves, so that no front end can replace a device node with a file."""
    what = not_a_regular_file(path)
    if what is not None:
        raise OutputFileError(*output_refusal(path, what))


def output_refusal(path, what: str) -> tuple[str, str]:
    """(message, hint) refusing to write ``path``, which is ``what``."""
    return (f"{path}: that is {what}, not a regular file; ipu writes only new files and "
            "regular files",
            "name a new file (ipu never writes into a device, a pipe or a socket)")


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write atomically: a temporary file in the same folder, then a rename. The file
    gets the mode any tool gives a new file (0666 less the umask), not mkstemp's 0600.
    Refuses (OutputFileError) a path where a device, pipe, socket or folder is."""
    path = Path(path)
    refuse_unless_writable_target(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=str(path.parent or "."))
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, new_file_mode())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class JsonLinesLog:
    """One JSON line per record, flushed and fsynced as it is written: a run that dies
    or is interrupted leaves every record it wrote, each one whole. Only a new path or a
    regular file is opened (OutputFileError otherwise): a device cannot be fsynced, and
    opening a pipe nobody reads would wait forever."""

    def __init__(self, path: Path):
        self.path, self.lines = Path(path), 0
        self._file = os.fdopen(_open_log(self.path), "w", encoding="utf-8")

    def write(self, record: dict) -> None:
        self._file.write(json.dumps(record, sort_keys=True) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())
        self.lines += 1

    def close(self) -> None:
        self._file.close()


def _open_log(path: Path) -> int:
    """A descriptor of ``path`` emptied for writing, after checking (before opening, so
    no device is even opened, and again on the open file, so nothing swapped in between
    is written) that it is a regular file. O_NONBLOCK makes a pipe fail at once."""
    refuse_unless_writable_target(path)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_NONBLOCK | os.O_CLOEXEC, 0o666)
    except OSError as exc:
        raise OutputFileError(f"{path}: cannot write the log ({exc.strerror or exc})",
                              "write the log elsewhere") from None
    what = _what(os.fstat(fd).st_mode)
    if what is not None:
        os.close(fd)
        raise OutputFileError(*output_refusal(path, what))
    os.ftruncate(fd, 0)
    fcntl.fcntl(fd, fcntl.F_SETFL, fcntl.fcntl(fd, fcntl.F_GETFL) & ~os.O_NONBLOCK)
    return fd


def new_file_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def strict_json(value):
    """``value`` with every non-finite float replaced by None, so that strict JSON
    parsers read it (Python's json writes NaN otherwise)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: strict_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict_json(v) for v in value]
    return value
