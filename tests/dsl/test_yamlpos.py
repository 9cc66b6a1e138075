"""load_yaml: located values, exact spans and origins, and every refusal."""

import copy
import pickle

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from ipu.dsl.errors import YamlError
from ipu.dsl.source import Span
from ipu.dsl.yamlpos import LocDict, LocFloat, LocInt, LocList, LocStr, load_yaml

F = "t.yaml"


@pytest.fixture(params=["libyaml", "pure"], autouse=True)
def backend(request, monkeypatch):
    """Run every test with libyaml's parser and with PyYAML's pure-Python one."""
    if request.param == "libyaml" and not getattr(yaml, "CSafeLoader", None):
        pytest.skip("libyaml is not installed")
    if request.param == "pure":
        monkeypatch.delattr(yaml, "CSafeLoader", raising=False)
    return request.param


def load(text):
    return load_yaml(text, F)


def refused(text) -> YamlError:
    with pytest.raises(YamlError) as info:
        load(text)
    return info.value


def chars(value: LocStr) -> list[tuple[int, int]]:
    return [value.origin.locate(i) for i in range(len(value))]


# --- values ---------------------------------------------------------------------------


def test_types_follow_the_yaml_1_2_core_schema():
    d = load("a: 12\nb: -3\nc: 0.5\nd: 1e-3\ne: true\nf: False\ng: ~\nh:\ni: 0o17\nj: 0x1F\n"
             "k: .inf\nl: yes\nm: no\nn: on\no: 012\np: 1:30\nq: 2001-12-14\nr: '12'\ns: !!str 7\n")
    assert d == {"a": 12, "b": -3, "c": 0.5, "d": 0.001, "e": True, "f": False, "g": None,
                 "h": None, "i": 15, "j": 31, "k": float("inf"), "l": "yes", "m": "no",
                 "n": "on", "o": 12, "p": "1:30", "q": "2001-12-14", "r": "12", "s": "7"}
    assert type(d["a"]) is LocInt and type(d["c"]) is LocFloat and type(d["l"]) is LocStr
    assert type(d["e"]) is bool and type(d["r"]) is LocStr


def test_keys_are_always_text():
    d = load("prior: {0: 0.5, true: 0.3, ~: 0.2}\n")
    assert list(d["prior"]) == ["0", "true", "~"]
    assert all(type(k) is LocStr for k in d["prior"])


def test_located_values_survive_copy_and_pickle():
    d = load("a: [x, 1, 2.5]\n")
    for clone in (copy.deepcopy(d), pickle.loads(pickle.dumps(d))):
        assert clone == d
        assert clone["a"][0].span == d["a"][0].span
        assert clone["a"][1].span == Span(F, 1, 8, 1, 9)
        assert clone.key_spans == d.key_spans


# --- spans ----------------------------------------------------------------------------


def test_spans_of_keys_and_plain_values():
    d = load("task: box_stacking\ncount: 12\n")
    assert d.key_spans["task"] == Span(F, 1, 1, 1, 5)
    assert d["task"].span == Span(F, 1, 7, 1, 19)
    assert d["count"].span == Span(F, 2, 8, 2, 10)
    assert d.span == Span(F, 1, 1, 2, 10)


def test_spans_of_quoted_scalars_include_the_quotes():
    d = load("\"move(b: box)\": 'it''s'\n")
    (key,) = d
    assert key == "move(b: box)"
    assert key.span == Span(F, 1, 1, 1, 15)
    assert d[key] == "it's"
    assert d[key].span == Span(F, 1, 17, 1, 24)


def test_spans_of_block_scalars_end_at_their_last_character():
    d = load("doc: |\n  line one\n  line two\n\nnext: 1\n")
    assert d["doc"] == "line one\nline two\n"
    assert d["doc"].span == Span(F, 1, 6, 3, 11)
    assert d["next"].span == Span(F, 5, 7, 5, 8)


def test_spans_of_collections():
    d = load("a:\n  b: [x, y]\n  c: {k: v}\n  # a comment\nd:\n  - 1\n  - 2\n")
    assert d["a"].span == Span(F, 2, 3, 3, 12)  # ends with its last value, not the comment
    assert d["a"]["b"].span == Span(F, 2, 6, 2, 12)
    assert d["a"]["b"].item_spans == [Span(F, 2, 7, 2, 8), Span(F, 2, 10, 2, 11)]
    assert d["a"]["c"].span == Span(F, 3, 6, 3, 12)
    assert d["d"].span == Span(F, 6, 3, 7, 6)
    assert isinstance(d["a"], LocDict) and isinstance(d["d"], LocList)


def test_bool_and_empty_values_have_value_spans():
    d = load("fixed: true\nempty:\nlist: [false]\n")
    assert d.value_spans["fixed"] == Span(F, 1, 8, 1, 12)
    assert d.value_spans["empty"] == d.key_spans["empty"] == Span(F, 2, 1, 2, 6)
    assert d["list"].item_spans == [Span(F, 3, 8, 3, 13)]


def test_crlf_and_bom_do_not_shift_positions():
    d = load("\ufeffa: 1\r\nb: two\r\n")
    assert d["b"].span == Span(F, 2, 4, 2, 7)
    assert d.key_spans["a"] == Span(F, 1, 1, 1, 2)


# --- origins: where each character of a value is --------------------------------------


def test_origin_of_a_plain_scalar_is_a_constant_offset():
    d = load("when: not b.fixed\n")
    assert d["when"].origin.positions == ()
    assert d["when"].origin.span(4, 11) == Span(F, 1, 11, 1, 18)


def test_origin_of_a_quoted_scalar_skips_the_quote():
    d = load('goal: "all(b.x > 0 for b in box)"\n')
    assert d["goal"].origin.span(0, 3) == Span(F, 1, 8, 1, 11)


def test_origin_maps_escapes_in_double_quotes():
    d = load('a: "x\\ty\\u00e9z"\n')
    assert d["a"] == "x\tyéz"
    # x at col 5; \t is two characters; é is six
    assert chars(d["a"]) == [(1, 5), (1, 6), (1, 8), (1, 9), (1, 15)]


def test_origin_maps_doubled_quotes_in_single_quotes():
    d = load("a: 'it''s b'\n")
    assert d["a"] == "it's b"
    assert chars(d["a"]) == [(1, 5), (1, 6), (1, 7), (1, 9), (1, 10), (1, 11)]


def test_origin_of_a_multi_line_plain_scalar():
    d = load("risk: any(b.level > 3\n  for b in box)\n")
    value = d["risk"]
    assert value == "any(b.level > 3 for b in box)"
    assert value.origin.locate(value.index("for")) == (2, 3)
    assert value.origin.locate(value.index("3")) == (1, 21)
    assert value.origin.span(value.index("box"), value.index("box") + 3) == Span(F, 2, 12, 2, 15)


def test_origin_of_a_literal_block():
    d = load("do: |\n  b.x = 1\n    b.y = 2\n")
    value = d["do"]
    assert value == "b.x = 1\n  b.y = 2\n"
    assert value.origin.locate(0) == (2, 3)
    assert value.origin.locate(value.index("b.y")) == (3, 5)
    assert value.origin.locate(value.index("  b.y")) == (3, 3)


def test_origin_of_a_folded_block():
    d = load("goal: >\n  all(b.level >= 0\n  for b in box)\n")
    value = d["goal"]
    assert value == "all(b.level >= 0 for b in box)\n"
    assert value.origin.locate(value.index("for")) == (3, 3)
    assert value.origin.locate(value.index(" for")) == (2, 19)  # the folded line break


def test_origin_with_an_explicit_indentation_indicator():
    d = load("a: |2\n    indented\n")
    assert d["a"] == "  indented\n"
    assert chars(d["a"])[:3] == [(2, 3), (2, 4), (2, 5)]


def test_origin_of_a_multi_line_double_quoted_scalar():
    d = load('a: "one\n  two\\\n  three"\n')
    assert d["a"] == "one twothree"
    assert d["a"].origin.locate(4) == (2, 3)
    assert d["a"].origin.locate(7) == (3, 3)


# --- refusals -------------------------------------------------------------------------


def test_syntax_error():
    err = refused("a: b: c\n")
    assert err.message == "invalid YAML: mapping values are not allowed here"
    assert err.span == Span(F, 1, 5, 1, 6)
    assert "must be quoted" in err.hint


def test_unclosed_quote_points_at_the_quote():
    err = refused('a: "open\n')
    assert err.message == "invalid YAML: found unexpected end of stream"
    assert (err.span.line, err.span.col) == (1, 4)
    assert err.hint == "close the quote"


def test_bad_indentation():
    err = refused("a:\n  b: 1\n c: 2\n")
    assert err.message.startswith("invalid YAML: expected <block end>")
    assert (err.span.line, err.span.col) == (3, 2)
    assert "indentation" in err.hint


def test_tab_indentation():
    err = refused("a:\n\tb: 1\n")
    assert err.message == "tab character in indentation"
    assert err.span == Span(F, 2, 1, 2, 2)
    assert err.hint == "indent with spaces; YAML does not allow tabs"


def test_a_tab_after_indentation_spaces_is_refused_but_not_one_inside_a_value():
    err = refused("a:\n  \tb: 1\n")
    assert err.span == Span(F, 2, 3, 2, 4)
    assert load("c: 'x\ty'\n") == {"c": "x\ty"}


def test_duplicate_key():
    err = refused("a: 1\nb: 2\na: 3\n")
    assert err.message == "duplicate key 'a'"
    assert err.span == Span(F, 3, 1, 3, 2)
    assert err.hint == "the first 'a' is at t.yaml:1:1; remove one of them"


def test_anchor():
    err = refused("a: &base {x: 1}\n")
    assert err.message == "YAML anchors are not allowed in task files"
    assert err.span == Span(F, 1, 4, 1, 9)
    assert "repeat the value" in err.hint


def test_alias():
    err = refused("a: [1]\nb: *base\n")
    assert err.message == "YAML aliases are not allowed in task files"
    assert err.span == Span(F, 2, 4, 2, 9)


def test_nesting_deeper_than_64():
    assert load("a: " + "[" * 63 + "]" * 63 + "\n")  # 64 levels with the top mapping
    err = refused("a: " + "[" * 64 + "]" * 64 + "\n")
    assert err.message == "nesting deeper than 64 levels"
    assert err.span.col == 67


def test_empty_file():
    for text in ("", "# only a comment\n", "---\n"):
        err = refused(text)
        assert err.message == "the file is empty"
        assert err.span == Span(F, 1, 1, 1, 2)


def test_top_level_must_be_a_mapping():
    not_a_mapping = "the top level of the file must be a mapping, not "
    assert refused("- a\n- b\n").message == not_a_mapping + "a list"
    assert refused("just text\n").message == not_a_mapping + "text"


def test_more_than_one_document():
    err = refused("a: 1\n---\nb: 2\n")
    assert err.message == "more than one YAML document in the file"
    assert err.span == Span(F, 2, 1, 2, 4)


def test_unsupported_tags():
    assert refused("a: !!binary aGk=\n").message == "unsupported YAML tag '!!binary'"
    assert refused("a: !!timestamp 2001-12-14\n").message == "unsupported YAML tag '!!timestamp'"
    assert refused("a: !python/object x\n").message == "unsupported YAML tag '!python/object'"
    assert refused("a: !!int abc\n").message == "'abc' is not a valid !!int"


def test_complex_key():
    err = refused("? [a, b]\n: 1\n")
    assert err.message == "a mapping key must be plain text, not a list"


def test_control_characters_and_surrogates():
    err = refused("a: b\x07\n")
    assert err.message == "invalid character U+0007 (a control character)"
    assert err.span == Span(F, 1, 5, 1, 6)
    assert refused("a: \ud800\n").message == "invalid character U+D800 (a lone surrogate)"


# --- robustness -----------------------------------------------------------------------

_TRICKY = list("ab: -[]{},\"'\\|>#&*!?%@`~0.\n\t é😀")
_TRICKY += ["\u2028", "\x85", "\ud800", "\x00", "\r", "\ufeff"]


@settings(max_examples=300, deadline=None)
@given(st.text(st.sampled_from(_TRICKY), max_size=40) | st.text(max_size=30))
def test_any_text_loads_or_raises_yaml_error(text):
    try:
        data = load(text)
    except YamlError as err:
        assert err.span is not None and err.message
        return
    assert isinstance(data, LocDict)


_WORDS = st.text(st.sampled_from(list("abc xyz:#'\"\\-é😀\t\n")), min_size=1, max_size=50)


@settings(max_examples=300, deadline=None)
@given(st.lists(_WORDS, min_size=1, max_size=3), st.sampled_from([None, '"', "'", "|", ">"]),
       st.integers(10, 40))
def test_origins_point_at_the_characters_of_the_value(values, style, width):
    """Whatever style PyYAML writes a string in, each visible character maps to itself."""
    text = yaml.dump({f"k{i}": v for i, v in enumerate(values)}, default_style=style, width=width,
                     allow_unicode=True)
    data = load(text)
    assert data == yaml.safe_load(text)
    lines = text.split("\n")
    for value in data.values():
        for i, c in enumerate(value):
            line, col = value.origin.locate(i)
            if c in " \n\t":
                continue
            source = lines[line - 1][col - 1]
            assert source == c or source == "\\", (text, i)  # or where its escape starts


def test_a_200_kb_file_keeps_positions_to_the_end(backend):
    # Load time of such a file is measured in bench/bench_loading.py, not asserted here.
    block = (
        '  "move_{0}(b: box, x: int in -r..r)":\n'
        "    doc: >\n      Move a box somewhere else,\n      if nothing sits on it.\n"
        "    when: not b.fixed and b.level in (-1, top)\n"
        "    do:\n      - b.level = top + 1\n      - 'b.x = x'\n"
        "      - {{if: b.level > 3, then: [b.broken = true]}}\n"
        "    cost: 1\n"
    )
    text = "ipu: 1\nactions:\n" + "".join(block.format(i) for i in range(800))
    assert len(text) > 200_000
    data = load(text)
    assert len(data["actions"]) == 800
    last = list(data["actions"])[-1]
    assert last.span.line == text.count("\n", 0, text.rindex('"move_799')) + 1
