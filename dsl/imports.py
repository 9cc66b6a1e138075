"""``imports:``: enums, types and derived values taken from other files.

A task file (or a library file, headed ``ipu-lib: 1``) may list

    imports:
      - from: lib/household.yaml        # relative to the importing file
        take: [color, size, "fits(b: book, s: shelf)"]     # default: everything

and the entries taken are added to its own ``enums``, ``types`` and ``derived`` before
it is validated, keeping their positions in the file they come from, so a mistake in
an imported definition is reported there. A library may import others; a cycle, a
missing file, a name the library does not define and a name defined twice are errors
that name both places. ``resolve_imports`` returns the texts it read, which the task
hash covers.

An import stays in the importing file's folder or a folder below it (after symbolic
links are followed): an absolute path, ``../`` or a link that leads elsewhere is refused
at its ``from:``, unless it lands under ``import_root`` (``--allow-import-outside``).
A file is read as a library only when it has a version key (``ipu-lib:`` or ``ipu:``),
so that no message ever quotes a line of another kind of file.
"""

from __future__ import annotations

import os
from pathlib import Path

from .errors import SchemaError, shown
from .yamlpos import LocDict, LocList, load_yaml, looks_like_ipu_file

SECTIONS = ("enums", "types", "derived")
LIBRARY_KEYS = {"ipu-lib", "doc", "imports", *SECTIONS}
MAX_DEPTH = 16


def resolve_imports(data, path: str, read_text, chain: tuple[str, ...] = (),
                    import_root=None) -> list:
    """Merge the imports of ``data`` (the mapping of file ``path``) into it, in place.
    ``read_text(path)`` reads a file; ``import_root``, when given, is a folder whose
    files any import may also take. Returns [(path, text)] of every file imported,
    directly or not, in the order read."""
    if not isinstance(data, dict) or "imports" not in data:
        return []
    entries = data.pop("imports")
    where = data.key_spans.get("imports") if isinstance(data, LocDict) else None
    if not isinstance(entries, list):
        raise SchemaError("imports: must be a list of {from: FILE, take: [NAMES]}",
                          where, "e.g. imports: [{from: lib/household.yaml, take: [color]}]")
    here = Path(path).parent
    chain = chain + (str(Path(path).resolve()),)
    read: list = []
    taken: dict[tuple[str, str], object] = {}           # (section, name) -> span of take
    for i, entry in enumerate(entries):
        span = entries.item_spans[i] if isinstance(entries, LocList) else where
        source, names = _entry(entry, span)
        lib_path = os.path.normpath(here / str(source))
        _confined(lib_path, source, here, import_root, getattr(source, "span", span))
        lib, text = _library(lib_path, source, read_text, chain)
        read.append((lib_path, text))
        read += resolve_imports(lib, lib_path, read_text, chain, import_root)
        for section, name, key, value in _chosen(lib, names, source):
            _merge(data, section, name, key, value, taken, getattr(source, "span", span))
    return read


def _confined(lib_path: str, source, here: Path, import_root, span) -> None:
    """Refuse an import that leaves the importing file's folder tree (``here``), after
    symbolic links are followed, unless it lands under ``import_root``."""
    try:
        target = Path(lib_path).resolve()
        roots = [here.resolve()] + ([Path(import_root).resolve()] if import_root else [])
    except (OSError, RuntimeError, ValueError) as exc:       # a loop of symbolic links
        raise SchemaError(f"cannot import {shown(str(source))}: {exc}", span,
                          "the path is relative to the importing file") from None
    if any(target.is_relative_to(root) for root in roots):
        return
    folder = shown(str(here)) if str(here) != "." else "the current folder"
    hint = ("an import stays in the importing file's folder and the folders below it; "
            "move the library there, or name a folder it may come from with "
            "--allow-import-outside ROOT")
    raise SchemaError(f"cannot import {shown(str(source))}: it is outside {folder}, the "
                      "folder of the importing file", span, hint)


def _entry(entry, span):
    if not isinstance(entry, dict) or "from" not in entry:
        raise SchemaError("an import is a mapping {from: FILE, take: [NAMES]}", span,
                          "e.g. - {from: lib/household.yaml, take: [color, size]}")
    extra = set(entry) - {"from", "take"}
    if extra:
        key = sorted(extra)[0]
        raise SchemaError(f"an import has 'from' and 'take', not '{shown(key)}'",
                          entry.key_spans.get(key, span))
    source, names = entry["from"], entry.get("take")
    if not isinstance(source, str) or not source.strip():
        raise SchemaError("from: is the path of a file", entry.value_spans.get("from", span),
                          "e.g. from: lib/household.yaml")
    control = next((c for c in source if ord(c) < 32 or ord(c) == 127), None)
    if control is not None:
        raise SchemaError(f"an import path cannot hold a control character "
                          f"({shown(control)}): {shown(source)}",
                          getattr(source, "span", entry.value_spans.get("from", span)),
                          "write the path of a .yaml file, relative to the importing file")
    if names is not None and not (isinstance(names, list)
                                  and all(isinstance(n, str) for n in names)):
        raise SchemaError("take: is a list of names", entry.value_spans.get("take", span),
                          "e.g. take: [color, size]")
    return source, names


def _library(lib_path: str, source, read_text, chain):
    span = getattr(source, "span", None)
    resolved = str(Path(lib_path).resolve())
    if resolved in chain:
        cycle = " -> ".join([*(Path(c).name for c in chain), Path(resolved).name])
        raise SchemaError(f"imports go round in a circle: {cycle}", span,
                          "move what both files need into a library file of its own")
    if len(chain) > MAX_DEPTH:
        raise SchemaError(f"imports nest more than {MAX_DEPTH} files deep", span)
    try:
        text = read_text(lib_path)
    except SchemaError:
        raise
    except Exception as exc:
        message = getattr(exc, "message", None) or str(exc)
        raise SchemaError(f"cannot import {shown(str(source))}: {message}", span,
                          "the path is relative to the importing file") from None
    if not looks_like_ipu_file(text):           # not parsed, so no error quotes it
        raise SchemaError(f"{shown(str(source))} is neither a library ('ipu-lib: 1') nor a "
                          "task file", span, "a library file starts with 'ipu-lib: 1'")
    lib = load_yaml(text, lib_path)
    if not isinstance(lib, dict) or not ({"ipu-lib", "ipu"} & set(lib)):
        raise SchemaError(f"{shown(str(source))} is neither a library ('ipu-lib: 1') nor a "
                          "task file", span)
    if "ipu-lib" in lib:
        unknown = [k for k in lib if k not in LIBRARY_KEYS]
        if unknown:
            raise SchemaError(f"a library file holds {', '.join(sorted(LIBRARY_KEYS))}, "
                              f"not '{shown(unknown[0])}'", lib.key_spans.get(unknown[0]),
                              "objects, actions and the rest belong in the task file")
    return lib, text


def _name_of(section: str, key: str) -> str:
    return key.split("(", 1)[0].strip() if section == "derived" else key


def _chosen(lib, names, source):
    """(section, name, key, value) of what an import takes from a library."""
    offered = {}
    for section in SECTIONS:
        block = lib.get(section) or {}
        if isinstance(block, dict):
            for key, value in block.items():
                offered.setdefault(_name_of(section, str(key)), []).append(
                    (section, key, value, block))
    wanted = list(offered) if names is None else names
    for name in wanted:
        if str(name) not in offered:
            raise SchemaError(f"{shown(str(source))} defines no enum, type or derived value "
                              f"'{shown(str(name))}'", getattr(name, "span", None),
                              "it defines " + (", ".join(sorted(offered)) or "nothing"))
        for section, key, value, block in offered[str(name)]:
            yield section, str(name), (key, block), value


def _merge(data, section, name, key_and_block, value, taken, import_span) -> None:
    key, block = key_and_block
    target = data.get(section)
    if target is None:
        target = data[section] = LocDict(None)
    local = next((k for k in target if _name_of(section, str(k)) == name), None)
    if local is not None:
        here = target.key_spans.get(local) if isinstance(target, LocDict) else None
        first = taken.get((section, name))
        other = first if first is not None else getattr(key, "span", None)
        raise SchemaError(f"'{shown(name)}' is defined twice: here and at {other}",
                          here if first is None else import_span,
                          "rename one of them, or leave it out of take:")
    taken[(section, name)] = getattr(key, "span", None)
    merged = LocDict(getattr(target, "span", None))
    merged[key] = value
    if isinstance(block, LocDict):
        merged.key_spans[key] = block.key_spans.get(key)
        merged.value_spans[key] = block.value_spans.get(key)
    for k, v in target.items():
        merged[k] = v
        if isinstance(target, LocDict):
            merged.key_spans[k] = target.key_spans.get(k)
            merged.value_spans[k] = target.value_spans.get(k)
    data[section] = merged
