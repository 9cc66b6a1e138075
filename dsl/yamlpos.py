"""YAML with positions: task-file data whose values remember where they came from.

``load_yaml(text, filename)`` reads one YAML document that must be a mapping and
returns ``LocDict``/``LocList``/``LocStr``/``LocInt``/``LocFloat`` values (``bool``
and ``None`` stay plain), each with a 1-based ``Span``. ``LocStr`` also has an
``Origin`` that maps offsets inside its value back to the file, so the expression
parser can point at a token inside a quoted or folded scalar.

We build the values from the parser's *event stream* (``SafeLoader``, or its libyaml
twin ``CSafeLoader`` when installed) rather than from ``yaml.compose``: the composed
tree forgets anchors and where aliases were used, and events let us refuse those,
duplicate keys and deep nesting at the exact spot, without recursion.

Scalars follow the YAML 1.2 core schema, not PyYAML's YAML 1.1 rules, so ``yes``,
``no``, ``on``, ``off`` stay names (they are natural enum values and oracle
answers), ``012`` is 12 and ``1:30`` is text. Timestamps stay text; explicit tags
other than the core ones (``!!binary``, ``!!timestamp``, ``!foo``) are refused.

>>> data = load_yaml("task: demo\\ncount: 3\\n", "t.yaml")
>>> data["count"], data["count"].span.line
(3, 2)
"""

from __future__ import annotations

import re
from bisect import bisect_right

import yaml
from yaml.events import (
    AliasEvent,
    CollectionStartEvent,
    DocumentStartEvent,
    MappingEndEvent,
    MappingStartEvent,
    ScalarEvent,
    SequenceEndEvent,
)
from yaml.scanner import Scanner

from .errors import YamlError
from .source import Origin, Span

MAX_DEPTH = 64

_BREAKS = "\n\x85\u2028\u2029"
_BREAK_RE = re.compile("[\n\x85\u2028\u2029]")
_TAB_INDENT = re.compile(r"^ *\t", re.M)
# What PyYAML's reader refuses; checking first gives our own message and keeps
# lone surrogates away from libyaml, which would fail to encode them.
_NON_PRINTABLE = re.compile("[^\x09\x0a\x20-\x7e\x85\xa0-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")
_CORE = "tag:yaml.org,2002:"

# The YAML 1.2 core schema for plain scalars.
_NULL = re.compile(r"~|null|Null|NULL|")
_BOOL = {"true": True, "True": True, "TRUE": True, "false": False, "False": False, "FALSE": False}
_INT = re.compile(r"[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+")
_FLOAT = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?")
_SPECIAL_FLOAT = {
    sign + dot_inf: float(sign + "inf")
    for sign in ("", "+", "-")
    for dot_inf in (".inf", ".Inf", ".INF")
} | {nan: float("nan") for nan in (".nan", ".NaN", ".NAN")}


class LocStr(str):
    """A string from a task file, with its ``span`` and the ``origin`` of its value."""

    def __new__(cls, value: str, span: Span, origin: Origin | None = None):
        obj = super().__new__(cls, value)
        obj.span = span
        obj.origin = origin or Origin(span.file, span.line, span.col)
        return obj

    def __reduce__(self):
        return LocStr, (str(self), self.span, self.origin)


class LocInt(int):
    def __new__(cls, value: int, span: Span):
        obj = super().__new__(cls, value)
        obj.span = span
        return obj

    def __reduce__(self):
        return LocInt, (int(self), self.span)


class LocFloat(float):
    def __new__(cls, value: float, span: Span):
        obj = super().__new__(cls, value)
        obj.span = span
        return obj

    def __reduce__(self):
        return LocFloat, (float(self), self.span)


class LocDict(dict):
    """A mapping with its ``span``, ``key_spans[key]`` and ``value_spans[key]``.

    ``value_spans`` also covers ``bool`` and ``None`` values, which carry no span.
    """

    def __init__(self, span: Span | None = None):
        super().__init__()
        self.span = span
        self.key_spans: dict[str, Span] = {}
        self.value_spans: dict[str, Span] = {}


class LocList(list):
    """A sequence with its ``span`` and ``item_spans[i]``."""

    def __init__(self, span: Span | None = None):
        super().__init__()
        self.span = span
        self.item_spans: list[Span] = []


def span_of(value, default: Span | None = None) -> Span | None:
    """The span of a located value, or ``default`` for ``bool``/``None``/plain data."""
    return getattr(value, "span", None) or default


# Far beyond any task (the reference task is 16 kB, its longest value under 1,000 characters),
# and small enough that reading, parsing and reporting stay within a few hundred MB.
MAX_TEXT_CHARS = 1_000_000
MAX_SCALAR_CHARS = 20_000


# The key every ipu file has (task, library and preference files): at the start of a
# line, perhaps quoted, perhaps in a flow mapping `{ipu: 1, ...}`.
_IPU_KEY = re.compile(r"""^\ufeff?[ {]*["']?(ipu|ipu-lib|ipu-prefs)["']?[ ]*:""", re.M)


def looks_like_ipu_file(text: str) -> bool:
    """Whether ``text`` can be an ipu task, library or preference file: it has one of
    their version keys. A file without one (``/etc/passwd``, a process environment) is
    not read as YAML by an import, and no error message quotes a line of it."""
    return _IPU_KEY.search(text) is not None


def load_yaml(text: str, filename: str) -> LocDict:
    """Read one YAML mapping with positions; any problem becomes a ``YamlError``."""
    if len(text) > MAX_TEXT_CHARS:
        raise YamlError(f"the file has {len(text):,} characters; ipu reads at most "
                        f"{MAX_TEXT_CHARS:,}", Span(filename, 1, 1, 1, 2),
                        hint="a task file is a description, not data: generate objects "
                        "with count: and expressions instead of listing them")
    text = _normalise(text)
    _precheck(text, filename)
    fast = getattr(yaml, "CSafeLoader", None)
    if fast is None:
        return _load(text, filename, yaml.SafeLoader)
    try:
        return _load(text, filename, fast)
    except YamlError as err:
        if not getattr(err, "from_parser", False):
            raise
        # libyaml words its errors differently; prefer PyYAML's wording, which the
        # docs and tests show, and fall back to libyaml's if PyYAML reads the file.
        _load(text, filename, yaml.SafeLoader)
        raise


def _normalise(text: str) -> str:
    # A BOM is invisible in editors, and libyaml and PyYAML count it differently.
    if text.startswith("\ufeff"):
        text = text[1:]
    # Line and column numbers do not change, and scanning the raw text gets simpler.
    return text.replace("\r\n", "\n").replace("\r", "\n")


def _precheck(text: str, filename: str) -> None:
    bad = _NON_PRINTABLE.search(text)
    if bad:
        code = ord(bad.group())
        what = "a lone surrogate" if 0xD800 <= code <= 0xDFFF else "a control character"
        raise YamlError(
            f"invalid character U+{code:04X} ({what})",
            _Source(text, filename).span(bad.start(), bad.start() + 1),
            hint="remove it; a YAML file may contain only printable characters",
        )
    # Also a tab inside a block scalar's indentation: rare, and the hint still fits.
    tab = _TAB_INDENT.search(text)
    if tab:
        at = tab.end() - 1
        raise YamlError(
            "tab character in indentation",
            _Source(text, filename).span(at, at + 1),
            hint="indent with spaces; YAML does not allow tabs",
        )


def _load(text: str, filename: str, loader_cls) -> LocDict:
    src = _Source(text, filename)
    loader = _guarded(src, loader_cls, text)
    try:
        return _Builder(src).run(_events(loader, src))
    finally:
        loader.dispose()


def _events(loader, src: _Source):
    while _guarded(src, loader.check_event):
        yield _guarded(src, loader.get_event)


def _guarded(src: _Source, call, *args):
    """Call into the YAML parser; whatever it raises becomes a ``YamlError``."""
    try:
        return call(*args)
    except yaml.MarkedYAMLError as exc:
        raise _syntax_error(exc, src) from None
    except Exception as exc:  # e.g. a reader or encoding error: never leak it
        raise YamlError(
            f"invalid YAML: {exc}".splitlines()[0],
            Span.point(src.file, 1, 1),
            hint="the file could not be read as YAML",
        ) from None


class _Source:
    """The text being read, with a table of line starts to turn offsets into positions."""

    def __init__(self, text: str, filename: str):
        self.text = text
        self.file = filename
        self.line_starts = [0] + [m.end() for m in _BREAK_RE.finditer(text)]

    def pos(self, index: int) -> tuple[int, int]:
        line = bisect_right(self.line_starts, index) - 1
        return line + 1, index - self.line_starts[line] + 1

    def span(self, start: int, end: int) -> Span:
        line, col = self.pos(start)
        if end <= start:
            return Span.point(self.file, line, col)
        end_line, end_col = self.pos(end - 1)
        return Span(self.file, line, col, end_line, end_col + 1)

    def trimmed_end(self, start: int, end: int) -> int:
        """``end`` moved back over trailing blanks and line breaks (block scalars)."""
        text = self.text
        while end > start and (text[end - 1] in " \t" or text[end - 1] in _BREAKS):
            end -= 1
        return end


class _Frame:
    """A mapping or sequence being filled while events arrive."""

    __slots__ = ("node", "start", "end", "key", "flow")

    def __init__(self, node, start: int, flow: bool):
        self.node, self.start, self.end, self.flow = node, start, start, flow
        self.key = None  # a mapping's key waiting for its value


class _Builder:
    """Turns parser events into located values, refusing what task files must not use."""

    def __init__(self, src: _Source):
        self.src = src
        self.stack: list[_Frame] = []
        self.root = None
        self.documents = 0

    def run(self, events) -> LocDict:
        for event in events:
            self.on_event(event)
        return self.finish()

    def on_event(self, ev) -> None:
        if isinstance(ev, ScalarEvent):
            if len(ev.value) > MAX_SCALAR_CHARS:
                start = ev.start_mark.index
                raise YamlError(f"a value of {len(ev.value):,} characters; at most "
                                f"{MAX_SCALAR_CHARS:,} are allowed",
                                self.src.span(start, start + 1),
                                hint="split a long expression into derived: expressions")
            self.check_anchor_and_tag(ev, "scalar")
            self.on_scalar(ev)
        elif isinstance(ev, CollectionStartEvent):
            self.check_anchor_and_tag(ev, "map" if isinstance(ev, MappingStartEvent) else "seq")
            self.open(ev)
        elif isinstance(ev, (MappingEndEvent, SequenceEndEvent)):
            self.close(ev)
        elif isinstance(ev, AliasEvent):
            raise YamlError(
                "YAML aliases are not allowed in task files",
                self.event_span(ev),
                hint=f"task files are data: write the value out instead of '*{ev.anchor}'",
            )
        elif isinstance(ev, DocumentStartEvent):
            self.documents += 1
            if self.documents > 1:
                raise YamlError(
                    "more than one YAML document in the file",
                    self.event_span(ev),
                    hint="a task file is one document; remove the '---' separator",
                )

    def check_anchor_and_tag(self, ev, kind: str) -> None:
        if ev.anchor is not None:
            start = ev.start_mark.index
            raise YamlError(
                "YAML anchors are not allowed in task files",
                self.src.span(start, start + 1 + len(ev.anchor)),
                hint=f"task files are data: repeat the value instead of '&{ev.anchor}'",
            )
        tag = ev.tag
        if tag is None or tag == "!":
            return
        allowed = ("str", "int", "float", "bool", "null") if kind == "scalar" else (kind,)
        if not (tag.startswith(_CORE) and tag[len(_CORE):] in allowed):
            shown = "!!" + tag[len(_CORE):] if tag.startswith(_CORE) else tag
            raise YamlError(
                f"unsupported YAML tag '{shown}'",
                self.event_span(ev),
                hint="task files hold plain values (text, numbers, true/false, lists, "
                "mappings); remove the tag",
            )

    def event_span(self, ev) -> Span:
        start = ev.start_mark.index
        return self.src.span(start, max(ev.end_mark.index, start + 1))

    def on_scalar(self, ev) -> None:
        start, end = ev.start_mark.index, ev.end_mark.index
        if ev.end_mark.line != ev.start_mark.line:
            end = self.src.trimmed_end(start, end)
        frame = self.stack[-1] if self.stack else None
        if frame is not None and isinstance(frame.node, LocDict) and frame.key is None:
            self.add_key(frame, self.located_str(ev, start, end), end)
            return
        span = self.src.span(start, end)
        value = _resolve(ev, span)
        if value is _STR:
            value = self.located_str(ev, start, end)
        empty = value is None and not ev.value
        if empty:
            end = start  # an empty value ends where it starts, not at the next token
            span = self.src.span(start, end)
        self.add(value, span, end, empty)

    def located_str(self, ev, start: int, end: int) -> LocStr:
        return LocStr(ev.value, self.src.span(start, end), _origin(self.src, ev, start, end))

    def add_key(self, frame: _Frame, key: LocStr, end: int) -> None:
        # Keys are always text, whatever they look like: `0:` in a prior is the
        # value 0 written as an expression, which the checker parses like any other.
        mapping = frame.node
        if key in mapping:
            raise YamlError(
                f"duplicate key '{key}'",
                key.span,
                hint=f"the first '{key}' is at {mapping.key_spans[key]}; remove one of them",
            )
        mapping.key_spans[key] = key.span
        frame.key = key
        frame.end = max(frame.end, end)

    def add(self, value, span: Span, end: int, empty: bool = False) -> None:
        if not self.stack:
            self.root = (value, span)
            return
        frame = self.stack[-1]
        node = frame.node
        if isinstance(node, LocList):
            node.append(value)
            node.item_spans.append(span)
        else:
            key, frame.key = frame.key, None
            node[key] = value
            # `key:` with nothing after it: the key is the only place to point at.
            node.value_spans[key] = key.span if empty else span
        frame.end = max(frame.end, end)

    def open(self, ev) -> None:
        if len(self.stack) >= MAX_DEPTH:
            raise YamlError(
                f"nesting deeper than {MAX_DEPTH} levels",
                self.event_span(ev),
                hint="task files never need this much nesting; flatten the structure",
            )
        frame = self.stack[-1] if self.stack else None
        if frame is not None and isinstance(frame.node, LocDict) and frame.key is None:
            kind = "mapping" if isinstance(ev, MappingStartEvent) else "list"
            raise YamlError(
                f"a mapping key must be plain text, not a {kind}",
                self.event_span(ev),
                hint="keys are names, action heads or values; write the key as text",
            )
        node = LocDict() if isinstance(ev, MappingStartEvent) else LocList()
        self.stack.append(_Frame(node, ev.start_mark.index, bool(ev.flow_style)))

    def close(self, ev) -> None:
        frame = self.stack.pop()
        # A block collection ends with its last item, not at the next token (which may
        # be lines further down, after comments); a flow one ends at its bracket.
        end = ev.end_mark.index if frame.flow else frame.end
        frame.node.span = self.src.span(frame.start, end)
        self.add(frame.node, frame.node.span, end)

    def finish(self) -> LocDict:
        if self.root is None or self.root[0] is None:
            raise YamlError(
                "the file is empty",
                Span.point(self.src.file, 1, 1),
                hint="a task file is a YAML mapping; start it with 'ipu: 1'",
            )
        value, span = self.root
        if not isinstance(value, LocDict):
            raise YamlError(
                f"the top level of the file must be a mapping, not {kind_of(value)}",
                span,
                hint="a task file is a YAML mapping of keys such as 'ipu: 1' and 'task: name'",
            )
        return value


_STR = object()  # _resolve's answer for "this scalar is text"


def _resolve(ev, span: Span):
    """A scalar event's value under the YAML 1.2 core schema (``_STR`` for text)."""
    text, tag = ev.value, ev.tag
    if tag == "!" or (tag is None and (ev.style or not ev.implicit[0])):
        return _STR  # quoted, or the non-specific tag: always text
    kind = _implicit_kind(text) if tag is None else tag[len(_CORE):]
    if kind == "str":
        return _STR
    if kind == "null" and _NULL.fullmatch(text):
        return None
    if kind == "bool" and text in _BOOL:
        return _BOOL[text]
    if kind == "int" and _INT.fullmatch(text):
        if len(text) > 40:       # the kernels hold 64-bit integers: 19 digits
            raise YamlError(f"an integer of {len(text):,} digits is too large",
                            span, hint="task integers fit in 64 bits (about 19 digits)")
        return LocInt(_to_int(text), span)
    if kind == "float" and (_FLOAT.fullmatch(text) or text in _SPECIAL_FLOAT):
        return LocFloat(_SPECIAL_FLOAT[text] if text in _SPECIAL_FLOAT else float(text), span)
    raise YamlError(
        f"'{text}' is not a valid !!{kind}", span, hint="remove the tag or fix the value"
    )


def _implicit_kind(text: str) -> str:
    if _NULL.fullmatch(text):
        return "null"
    if text in _BOOL:
        return "bool"
    if _INT.fullmatch(text):
        return "int"
    if _FLOAT.fullmatch(text) or text in _SPECIAL_FLOAT:
        return "float"
    return "str"


def _to_int(text: str) -> int:
    if text.startswith(("0o", "0x")):
        return int(text[2:], 8 if text[1] == "o" else 16)
    return int(text)


# --- where the characters of a string value sit in the file -----------------------


def _origin(src: _Source, ev, start: int, end: int) -> Origin:
    value, style = ev.value, ev.style or ""
    raw = src.text[start:end]
    line, col = src.pos(start)
    quoted = style in ("'", '"')
    if not style and raw == value:
        return Origin(src.file, line, col)
    if not value or (quoted and raw[1:-1] == value and "\n" not in raw):
        return Origin(src.file, line, col + quoted)
    indices = _align(value, _atoms(src.text, start, ev.end_mark.index, style, value))
    if indices is None:
        return Origin(src.file, line, col + quoted)  # best effort: where the scalar starts
    return Origin(src.file, line, col, tuple(src.pos(i) for i in indices))


def _atoms(text: str, start: int, end: int, style: str, value: str) -> list[tuple[str, int, bool]]:
    """The scalar's source as (character, offset, is-a-line-break) after undoing quoting.

    Escapes and ``''`` become the one character they stand for, at the offset where
    they start; indentation at the start of a line is dropped.
    """
    if style in ("|", ">"):
        start = _after_header(text, start, end)
        indent = _block_indent(text, start, end, value)
    else:
        indent = None  # plain and quoted: all leading blanks of a line are folded away
        if style:
            start, end = start + 1, end - 1
    # Only a block scalar's content starts at the start of a line.
    atoms, i, line_start = [], start, indent is not None
    while i < end:
        if line_start:
            i = _skip_indent(text, i, end, indent)
            line_start = False
            continue
        ch = text[i]
        if ch in _BREAKS:
            atoms.append((ch, i, True))
            i, line_start = i + 1, True
        elif style == '"' and ch == "\\":
            i = _escape(text, i, end, atoms)
            line_start = i > 0 and text[i - 1] in _BREAKS
        elif style == "'" and text.startswith("''", i):
            atoms.append(("'", i, False))
            i += 2
        else:
            atoms.append((ch, i, False))
            i += 1
    return atoms


def _after_header(text: str, start: int, end: int) -> int:
    m = _BREAK_RE.search(text, start, end)
    return m.end() if m else end


def _block_indent(text: str, start: int, end: int, value: str) -> int:
    # The first line with content keeps its extra indentation in the value; what it
    # lost is the block's indentation (also right with an explicit `|2` indicator).
    source = next((ln for ln in _BREAK_RE.split(text[start:end]) if ln.strip(" ")), "")
    kept = next((ln for ln in _BREAK_RE.split(value) if ln.strip(" ")), "")
    return _leading_spaces(source) - _leading_spaces(kept)


def _leading_spaces(line: str) -> int:
    return len(line) - len(line.lstrip(" "))


def _skip_indent(text: str, i: int, end: int, indent: int | None) -> int:
    stop = end if indent is None else min(end, i + indent)
    while i < stop and (text[i] == " " or (indent is None and text[i] == "\t")):
        i += 1
    return i


def _escape(text: str, i: int, end: int, atoms: list) -> int:
    nxt = text[i + 1] if i + 1 < end else ""
    if nxt and nxt in _BREAKS:
        return i + 2  # an escaped line break joins the lines; it stands for nothing
    width = Scanner.ESCAPE_CODES.get(nxt)
    if width:
        try:
            atoms.append((chr(int(text[i + 2 : i + 2 + width], 16)), i, False))
        except ValueError:
            pass
        return i + 2 + width
    atoms.append((Scanner.ESCAPE_REPLACEMENTS.get(nxt, nxt), i, False))
    return i + 2


def _align(value: str, atoms: list[tuple[str, int, bool]]) -> list[int] | None:
    """Source offset of each value character, plus one for the end; None if lost.

    Walks both in step. A source character that has no counterpart in the value
    (trailing blanks, the breaks and blank lines that folding removed) is skipped; a
    folded line break that became a space in the value is matched to the break.
    """
    out, j, n = [], 0, len(atoms)
    for c in value:
        while j < n and atoms[j][0] != c and not (c == " " and atoms[j][2]):
            j += 1
        if j == n:
            return None
        out.append(atoms[j][1])
        j += 1
    out.append(out[-1] + 1)
    return out


# --- syntax errors ----------------------------------------------------------------

_INDENTATION = "check the indentation: this line does not line up with the ones above"
_SYNTAX_HINTS = (
    ("mapping values are not allowed",
     "a value that contains ': ' must be quoted, e.g. \"move(b: box, x: int)\":"),
    ("could not find expected ':'", "a key needs ': ' after it; check this line and the one above"),
    ("expected <block end>", _INDENTATION),
    ("did not find expected key", _INDENTATION),
    ("expected ',' or ']'", "close the list with ']' and separate its items with ','"),
    ("expected ',' or '}'", "close the mapping with '}' and separate its entries with ','"),
    ("'\\t' that cannot start", "use spaces instead of tabs; YAML does not allow tabs here"),
    ("that cannot start any token", "quote a value that starts with '@', '`' or '%'"),
    ("while scanning a quoted scalar", "close the quote"),
)


def _syntax_error(exc: yaml.MarkedYAMLError, src: _Source) -> YamlError:
    mark = exc.problem_mark or exc.context_mark
    if exc.context_mark and mark.index >= len(src.text.rstrip()):
        mark = exc.context_mark  # "unexpected end of stream": point at what is unclosed
    problem = exc.problem or exc.context or "unreadable YAML"
    line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
    span = Span.point(src.file, line, col)
    err = YamlError(f"invalid YAML: {problem}", span, hint=_syntax_hint(exc))
    err.from_parser = True
    return err


def _syntax_hint(exc: yaml.MarkedYAMLError) -> str | None:
    words = f"{exc.problem} {exc.context}"
    for needle, hint in _SYNTAX_HINTS:
        if needle in words:
            return hint
    if exc.context and exc.context_mark:
        mark = exc.context_mark
        return f"{exc.context} that starts at line {mark.line + 1}, column {mark.column + 1}"
    return None


def kind_of(value) -> str:
    """How a value reads in an error message: 'a list', 'a number', 'true/false'..."""
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, bool):
        return "true/false"
    if isinstance(value, (int, float)):
        return "a number"
    if value is None:
        return "empty"
    return "text"
