"""Source positions: spans in task files and the mapping from scalar text to them."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Span:
    """A region of a file: 1-based line and column, ``end_col`` exclusive."""

    file: str
    line: int
    col: int
    end_line: int
    end_col: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}"

    @staticmethod
    def point(file: str, line: int, col: int, width: int = 1) -> "Span":
        return Span(file, line, col, line, col + max(width, 1))


@dataclass(frozen=True)
class Origin:
    """Where the characters of a YAML scalar's value sit in its file.

    ``positions[i]`` is the (line, col) of value character ``i``; one extra entry
    marks the end. Plain and single-line scalars use a constant offset instead of a
    table (``positions`` is empty), which keeps the common case cheap.
    """

    file: str
    line: int
    col: int
    positions: tuple[tuple[int, int], ...] = ()

    @staticmethod
    def plain(file: str, line: int, col: int) -> "Origin":
        return Origin(file, line, col)

    def locate(self, offset: int) -> tuple[int, int]:
        if not self.positions:
            return self.line, self.col + offset
        offset = min(max(offset, 0), len(self.positions) - 1)
        return self.positions[offset]

    def span(self, start: int, end: int) -> Span:
        line, col = self.locate(start)
        end_line, end_col = self.locate(max(end, start + 1) - 1)
        return Span(self.file, line, col, end_line, end_col + 1)


# Text that is not in a file but that errors point into, such as the -p options of a
# command line or the parameters recorded in a policy file: name -> text. Whoever
# renders an error's excerpt looks here before it opens a file.
TEXTS: dict[str, str] = {}


def remember_text(name: str, text: str) -> None:
    """Keep ``text`` as the source that spans with file ``name`` point into."""
    TEXTS[name] = text
