"""JSON from outside (a robot link's line, a web request's body) parsed with a limit on
its nesting: Python's parser recurses once per level, so a short line of 30,000 brackets
raises RecursionError instead of an answer. The depth is measured first, without
recursion, and a text nested deeper than the limit is refused as a ValueError like any
other text that is not JSON ipu reads."""

from __future__ import annotations

import json
import re

_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"', re.S)
_BRACKET = re.compile(r"[\[\]{}]")


class TooDeep(ValueError):
    """JSON nested deeper than the limit."""


def nesting(text: str, limit: int) -> int:
    """How deep the arrays and objects of ``text`` nest, counted up to ``limit + 1``
    (strings skipped; for text that is not JSON, a number that parsing then refuses);
    0 for a text with no more brackets that open than ``limit`` (the common case)."""
    if text.count("[") + text.count("{") <= limit:     # no deeper than its openers
        return 0
    depth = deepest = 0
    for bracket in _BRACKET.finditer(_STRING.sub("", text)):
        if bracket.group() in "[{":
            depth += 1
            if depth > deepest:
                deepest = depth
                if deepest > limit:
                    break
        else:
            depth -= 1
    return deepest


def loads(text: str, max_depth: int, **options):
    """``json.loads(text, **options)``; TooDeep when it nests deeper than ``max_depth``."""
    if nesting(text, max_depth) > max_depth:
        raise TooDeep(f"nested deeper than {max_depth} levels")
    return json.loads(text, **options)
