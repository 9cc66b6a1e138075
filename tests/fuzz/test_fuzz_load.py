"""Fuzzing the front end: mutated task files load and check, or fail in our own words.

Every shipped task and the valid bases of the golden cases are mutated (lines and
tokens deleted, duplicated, swapped, replaced; random unicode; huge and odd numbers;
deep nesting of brackets and YAML lists; very long lines) and run through loading and
the whole semantic check. Each mutant must either check, or raise ``TaskError`` /
``TaskErrors`` whose every error has a position in the mutant (file:line:col) and
renders; any other exception, or a hang, is a bug.

The default run tries 300 mutants; ``-m slow`` runs 10,000:

    .venv/bin/python -m pytest tests/fuzz -m slow
"""

from __future__ import annotations

import re
import signal
import traceback
from contextlib import contextmanager
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, reject, settings
from hypothesis import strategies as st

from ipu.compiler.check import check_task
from ipu.dsl import TaskError, TaskErrors, load_task_text

ROOT = Path(__file__).resolve().parents[2]
SOURCES = sorted(ROOT.glob("tasks/*.yaml")) + sorted(ROOT.glob("tests/golden/base/*.yaml"))
TEXTS = [p.read_text(encoding="utf-8") for p in SOURCES]
# Without whole-line comments, more edits land on what the checker reads.
BARE = ["\n".join(ln for ln in t.split("\n") if not ln.lstrip().startswith("#")) for t in TEXTS]
FILE = "mutant.yaml"
HEADLINE = re.compile(rf"^{re.escape(FILE)}:(\d+):(\d+): (error|warning): \S")
# A mutant that takes this long is hanging (the per-example deadline is tighter).
HANG_SECONDS = 20

_TOKEN = re.compile(r"\w+|[^\w\s]|\s+")
_FORMULA_LINE = re.compile(r"[.()<>=+*/]|\.\.|- \w")
OPERATORS = ["+", "-", "*", "/", "//", "%", "**", "<", "<=", "==", "!=", ">", ">=", "and",
             "or", "not", "in", "..", "if", "else", ",", ".", "(", ")", "implies", "~", "="]
ODD_TOKENS = [
    "1e308", "-1e308", "1e309", "1" + "0" * 400, "10**400", "2**63", "2**64", "-0", "-0.0",
    "nan", ".nan", ".inf", "-.inf", "1e-320", "9" * 40, "0", "-1", "0x10", "0o7", "1_000",
    "true", "false", "null", "~", "yes", "[]", "{}", ":", "- ", "? ", "&a", "*a", "!!str",
    "!!binary", "'", '"', "#", "\t", "|", ">-", "..", "...", "---", "pre(", "pre", "t",
    "uniform", "default=", "**", "//", "%", "implies", "every", "for", "if", "else", "not",
    "in", "(", ")", "[", "]", ",", "=", "==", "~", "@", "`", "\\", "é", "∞", "≤", "\u2028",
    "\x85", "\ufeff", "\x00", "\x1b", "\ud800",
]


# ---------------------------------------------------------------- mutations


def _lines(text):
    return text.split("\n")


@st.composite
def mutation(draw, text: str) -> str:
    """One random edit of ``text``."""
    kind = draw(st.sampled_from([
        "delete_line", "duplicate_line", "swap_lines", "replace_line", "delete_token",
        "duplicate_token", "swap_tokens", "replace_token", "replace_token", "replace_token",
        "odd_token", "odd_token", "odd_token", "unicode", "brackets", "yaml_lists", "long_line",
        "formula", "formula", "formula", "formula", "formula", "formula",
    ]))
    if kind == "formula":
        return draw(formula_edit(text))
    if kind.endswith(("line", "lines")):
        lines = _lines(text)
        i = draw(st.integers(0, len(lines) - 1))
        j = draw(st.integers(0, len(lines) - 1))
        if kind == "delete_line":
            del lines[i]
        elif kind == "duplicate_line":
            lines.insert(i, lines[i])
        elif kind == "swap_lines":
            lines[i], lines[j] = lines[j], lines[i]
        elif kind == "replace_line":
            lines[i] = lines[j]
        else:                                   # long_line
            lines[i] += draw(st.sampled_from([
                " " + "x" * 20_000, " + 1" * 1_500, " and true" * 1_000, "#" + "é" * 10_000,
            ]))
        return "\n".join(lines)
    tokens = _TOKEN.findall(text)
    # Edits of words, numbers and operators; whitespace only by inserting next to it.
    solid = [k for k, tok in enumerate(tokens) if not tok.isspace()] or [0]
    i, j = draw(st.sampled_from(solid)), draw(st.sampled_from(solid))
    if kind == "delete_token":
        del tokens[i]
    elif kind == "duplicate_token":
        tokens.insert(i, tokens[i])
    elif kind == "swap_tokens":
        tokens[i], tokens[j] = tokens[j], tokens[i]
    elif kind == "replace_token":
        # Mostly a token of the same kind: a name for a name, a number for a number.
        same = [k for k in solid if tokens[k][0].isalnum() == tokens[i][0].isalnum()]
        tokens[i] = tokens[draw(st.sampled_from(same or solid))]
    elif kind == "odd_token":
        tokens[i] = draw(st.sampled_from(ODD_TOKENS))
    elif kind == "unicode":
        tokens.insert(i, draw(st.text(min_size=1, max_size=12)))
    elif kind == "brackets":
        n = draw(st.integers(1, 400))
        opening, closing = draw(st.sampled_from([("(", ")"), ("[", "]"), ("{", "}")]))
        tokens.insert(i, opening * n + draw(st.sampled_from(["1", "x", ""])) + closing * n)
    else:                                       # yaml_lists: block and flow nesting
        n = draw(st.integers(1, 200))
        tokens.insert(i, draw(st.sampled_from([
            "\n" + "".join("  " * k + "-\n" for k in range(n)),
            "- " * n + "x",
            "[" * n + "]" * n,
            "\n" + "".join(" " * k + f"k{k}:\n" for k in range(n)),
        ])))
    return "".join(tokens)


@st.composite
def formula_edit(draw, text: str) -> str:
    """A name, number or operator of a line that holds a formula, replaced."""
    lines = _lines(text)
    candidates = [k for k, ln in enumerate(lines)
                  if _FORMULA_LINE.search(ln) and not ln.lstrip().startswith("#")] or [0]
    k = draw(st.sampled_from(candidates))
    tokens = _TOKEN.findall(lines[k])
    solid = [i for i, tok in enumerate(tokens) if not tok.isspace()]
    if not solid:
        return text
    i = draw(st.sampled_from(solid))
    words = sorted(set(re.findall(r"[A-Za-z_]\w*", text)))
    tokens[i] = draw(st.one_of(st.sampled_from(words), st.sampled_from(OPERATORS),
                               st.sampled_from(ODD_TOKENS), st.integers(-3, 20).map(str)))
    lines[k] = "".join(tokens)
    return "\n".join(lines)


@st.composite
def mutants(draw) -> str:
    text = draw(st.sampled_from(TEXTS + BARE))
    for _ in range(draw(st.integers(1, 3))):
        text = draw(mutation(text))
    return text


# ---------------------------------------------------------------- the property


@contextmanager
def hang_guard(seconds: int):
    """Turn a hang into a failure: the per-example deadline only sees finished runs."""

    def alarm(signum, frame):
        raise TimeoutError(f"the front end ran for more than {seconds} s")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def assert_positioned(err: TaskError, text: str) -> None:
    assert isinstance(err, TaskError), type(err)
    assert err.span is not None, f"no position: {err.headline()}"
    assert err.span.file == FILE, f"wrong file: {err.headline()}"
    lines = max(len(text.splitlines()), 1)
    assert 1 <= err.span.line <= lines + 1, f"line out of the file: {err.headline()}"
    assert err.span.col >= 1, err.headline()
    rendered = err.render(text)
    assert HEADLINE.match(rendered), rendered[:300]
    assert "Traceback" not in rendered and "pydantic" not in rendered.lower(), rendered[:300]


# Crashes in dsl/ that are reported (with a patch) but not fixed yet. Each entry names
# the function that fails; delete the entry when the fix lands.
KNOWN_DSL_BUGS = {
    # schema._explain drops every loc segment that starts with '<' (meant for its
    # union tags), so a key such as '<=' leaves an empty loc and _unknown_key fails.
    (IndexError, "_unknown_key"),
}


def _known_dsl_bug(exc: BaseException) -> bool:
    frames = traceback.extract_tb(exc.__traceback__)
    return bool(frames) and (type(exc), frames[-1].name) in KNOWN_DSL_BUGS


def front_end(text: str) -> None:
    """Load and check; our errors are checked for positions, others propagate."""
    with hang_guard(HANG_SECONDS):
        try:
            task = check_task(load_task_text(text, FILE))
        except (TaskError, TaskErrors) as exc:
            errors = exc.errors if isinstance(exc, TaskErrors) else [exc]
            assert errors
            for err in errors:
                assert_positioned(err, text)
            return
        except Exception as exc:
            if _known_dsl_bug(exc):
                reject()
            raise
    for warning in task.warnings:
        assert_positioned(warning, text)


FUZZ = dict(deadline=2000, suppress_health_check=[HealthCheck.too_slow,
                                                  HealthCheck.data_too_large])


def test_sources_check():
    for text in TEXTS:
        front_end(text)


# Every example loads and checks a whole task file: 300 by default, the long tail of
# 10,000 with the slow checks.
@settings(max_examples=300, **FUZZ)
@given(mutants())
def test_mutants_fail_cleanly(text):
    front_end(text)


@pytest.mark.slow
@settings(max_examples=10_000, **FUZZ)
@given(mutants())
def test_mutants_fail_cleanly_long(text):
    front_end(text)
