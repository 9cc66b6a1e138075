"""Files of a task for other tools: the flat model as a .pomdp file (Cassandra's format,
which SARSOP, APPL and pomdp_py read)."""

from __future__ import annotations

import os
from pathlib import Path

from ipu.compiler.export import pomdp_text
from ipu.runtime.documents import atomic_write_bytes, refuse_unless_writable_target


def write_pomdp(flat, path) -> None:
    """Write the .pomdp file atomically, with the mode any new file gets (0666 less the
    umask); a device, pipe or folder at ``path`` is refused, never replaced."""
    path = Path(os.fspath(path))
    refuse_unless_writable_target(path)          # before a text of many megabytes
    atomic_write_bytes(path, pomdp_text(flat).encode("utf-8"))
