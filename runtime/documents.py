"""Files ipu writes and reads back later (policies, knowledge, trial logs).

Written atomically; read with a size limit and validated field by field before any of
their numbers reach a kernel, because a user may have edited, truncated or made one.
"""

from __future__ import annotations

import json
import os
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


def field_path(loc) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write atomically: a temporary file in the same folder, then a rename. The file
    gets the mode any tool gives a new file (0666 less the umask), not mkstemp's 0600."""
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
    or is interrupted leaves every record it wrote, each one whole."""

    def __init__(self, path: Path):
        self.path, self.lines = Path(path), 0
        self._file = open(self.path, "w", encoding="utf-8")

    def write(self, record: dict) -> None:
        self._file.write(json.dumps(record, sort_keys=True) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())
        self.lines += 1

    def close(self) -> None:
        self._file.close()


def new_file_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask
