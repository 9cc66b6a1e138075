"""Property tests: render and parse are inverse, and no text makes the parser crash."""

import dataclasses
import math
from datetime import timedelta

from hypothesis import HealthCheck, given, settings, strategies as st

from ipu.dsl import ast
from ipu.dsl.errors import ExpressionSyntaxError
from ipu.dsl.parser import (
    RESERVED, parse_binding, parse_expression, parse_signature, parse_statement, parse_type,
)
from ipu.dsl.unparse import NO_SPAN, render, strip_spans
from ipu.dsl.source import Origin, Span

O = Origin.plain("t.yaml", 3, 10)
PARSERS = (parse_expression, parse_statement, parse_type, parse_signature, parse_binding)
parse_expression("warm(up)", O)  # build the grammar before any deadline is running

FAST = settings(deadline=timedelta(milliseconds=500), max_examples=300,
                suppress_health_check=[HealthCheck.too_slow])

# Words that are keywords in some position; generated names avoid them all.
KEYWORDS = RESERVED | {"every", "uniform", "default", "hidden", "observable", "unobservable",
                       "int", "float", "bool", "enum"}
S = {"span": st.just(NO_SPAN)}

names = st.from_regex(r"[a-z_][a-z0-9_]{0,5}", fullmatch=True).filter(lambda n: n not in KEYWORDS)
numbers = st.one_of(
    st.integers(0, 2**63),
    st.floats(min_value=0, allow_nan=False, allow_infinity=False).filter(
        lambda f: math.copysign(1, f) > 0),
)
leaves = st.one_of(
    st.builds(ast.Num, numbers, **S),
    st.builds(ast.Bool, st.booleans(), **S),
    st.builds(ast.Name, names, **S),
)
arithmetic_ops = st.sampled_from(["+", "-", "*", "/", "//", "%", "**"])
compare_ops = st.sampled_from(["<", "<=", ">", ">=", "==", "!=", "in", "not in"])


def _sources(expr):
    return st.one_of(st.builds(ast.Name, names, **S), st.builds(ast.Range, expr, expr, **S))


def _compare(expr):
    return st.integers(1, 3).flatmap(lambda n: st.builds(
        ast.Compare, expr, st.lists(compare_ops, min_size=n, max_size=n).map(tuple),
        st.lists(expr, min_size=n, max_size=n).map(tuple), **S))


def _call(expr):
    kwargs = st.dictionaries(names, expr, max_size=2).map(lambda d: tuple(d.items()))
    return st.builds(ast.Call, names, st.lists(expr, max_size=3).map(tuple), kwargs, **S)


def _comprehension(expr):
    gens = st.lists(st.builds(ast.Generator, names, _sources(expr), **S), min_size=1, max_size=2)
    return st.builds(ast.Comprehension, names, expr, gens.map(tuple),
                     st.none() | expr, st.none() | expr, **S)


def _compound(expr):
    return st.one_of(
        st.builds(ast.Attr, expr, names, **S),
        st.builds(ast.Index, expr, expr, **S),
        st.builds(ast.Unary, st.sampled_from(["-", "+", "not"]), expr, **S),
        st.builds(ast.BinOp, arithmetic_ops, expr, expr, **S),
        st.builds(ast.BoolOp, st.sampled_from(["and", "or", "implies"]), expr, expr, **S),
        _compare(expr),
        st.builds(ast.IfElse, expr, expr, expr, **S),
        st.builds(ast.Range, expr, expr, **S),
        _call(expr),
        _comprehension(expr),
        st.builds(ast.ListLit, st.lists(expr, max_size=3).map(tuple), **S),
        st.builds(ast.TupleLit, st.lists(expr, min_size=1, max_size=3).map(tuple), **S),
    )


def _operators(expr):
    return st.one_of(
        st.builds(ast.Unary, st.sampled_from(["-", "+", "not"]), expr, **S),
        st.builds(ast.BinOp, arithmetic_ops, expr, expr, **S),
        st.builds(ast.BoolOp, st.sampled_from(["and", "or", "implies"]), expr, expr, **S),
        _compare(expr),
        st.builds(ast.IfElse, expr, expr, expr, **S),
        st.builds(ast.Range, expr, expr, **S),
        st.builds(ast.Attr, expr, names, **S),
    )


exprs = st.recursive(leaves, _compound, max_leaves=12)
# Only operators, so that precedence and associativity meet each other often.
operator_mixes = st.recursive(leaves, _operators, max_leaves=16)


def _targets():
    name = st.builds(ast.Name, names, **S)
    return st.one_of(name, st.builds(ast.Attr, name | st.builds(ast.Attr, name, names, **S),
                                     names, **S))


def _simple_statements():
    dist = st.lists(st.tuples(exprs, exprs), min_size=1, max_size=3).map(tuple)
    return st.one_of(
        st.builds(ast.Assign, _targets(), exprs, **S),
        st.builds(ast.Resample, _targets(), st.none() | dist, **S),
    )


def _compound_statements(stmt):
    one = stmt.map(lambda s: (s,))
    return st.one_of(
        st.builds(ast.Every, names, _sources(exprs), st.none() | exprs, one, **S),
        st.builds(ast.If, exprs, one, st.just(()), **S),
        # With an else, the then-branch must be simple (the grammar has no dangling else).
        st.builds(ast.If, exprs, _simple_statements().map(lambda s: (s,)), one, **S),
    )


statements = st.recursive(_simple_statements(), _compound_statements, max_leaves=4)


@st.composite
def types(draw):
    kind = draw(st.sampled_from(["int", "float", "bool", "enum", "named"]))
    lo = hi = None
    if kind == "int" and draw(st.booleans()):
        lo, hi = draw(exprs), draw(exprs)
    values = draw(st.lists(names, min_size=1, max_size=4, unique=True)) if kind == "enum" else ()
    return ast.TypeExpr(
        kind, lo, hi, tuple(values), draw(names) if kind == "named" else None,
        draw(st.none() | st.sampled_from(["hidden", "observable", "unobservable"])),
        draw(st.none() | exprs), span=NO_SPAN,
    )


@st.composite
def params(draw):
    kind = draw(st.sampled_from([None, "int", "float", "bool", "named"]))
    lo = hi = None
    if kind == "int" and draw(st.booleans()):
        lo, hi = draw(exprs), draw(exprs)
    type_name = draw(names) if kind == "named" else None
    return ast.ParamDecl(draw(names), kind, type_name, lo, hi, span=NO_SPAN)


signatures = st.builds(
    ast.Signature, names,
    st.lists(params(), max_size=4, unique_by=lambda p: p.name).map(tuple), **S)
bindings = st.builds(ast.Binding, names, _sources(exprs), st.none() | exprs, **S)


def _round_trips(node, parse):
    text = render(node)
    assert strip_spans(parse(text, O)) == strip_spans(node), text


@FAST
@given(exprs)
def test_expressions_round_trip(node):
    _round_trips(node, parse_expression)


@FAST
@given(operator_mixes)
def test_operator_mixes_round_trip(node):
    _round_trips(node, parse_expression)


@FAST
@given(statements)
def test_statements_round_trip(node):
    _round_trips(node, parse_statement)


@FAST
@given(st.one_of(
    st.tuples(types(), st.just(parse_type)),
    st.tuples(signatures, st.just(parse_signature)),
    st.tuples(bindings, st.just(parse_binding)),
))
def test_types_and_heads_round_trip(case):
    _round_trips(*case)


def _children(node):
    for f in dataclasses.fields(node):
        yield from _nodes_in(getattr(node, f.name))


def _nodes_in(value):
    if isinstance(value, tuple):
        for item in value:
            yield from _nodes_in(item)
    elif dataclasses.is_dataclass(value) and not isinstance(value, Span):
        yield value


def _contains(outer: Span, inner: Span) -> bool:
    return (outer.line, outer.col) <= (inner.line, inner.col) and (
        (inner.end_line, inner.end_col) <= (outer.end_line, outer.end_col))


@FAST
@given(exprs)
def test_spans_nest_and_stay_inside_the_text(node):
    text = render(node)
    parsed = parse_expression(text, O)
    assert _contains(O.span(0, len(text)), parsed.span)
    stack = [parsed]
    while stack:
        parent = stack.pop()
        for child in _children(parent):
            assert _contains(parent.span, child.span), (text, parent, child)
            stack.append(child)


# ---------------------------------------------------------------- fuzzing

VOCABULARY = [
    "a", "b", "box", "x1", "_", "0", "12", "0.5", "1e3", "1e", "9" * 30, "(", ")", "[", "]",
    "{", "}", ",", ":", ".", "..", "...", "=", "==", "~", "+", "-", "*", "**", "/", "//", "%",
    "<", "<=", ">=", "!=", "!", "and", "or", "not", "in", "if", "else", "implies", "for",
    "every", "uniform", "default", "int", "hidden", "enum", "bool", "true", "False", "$", "é",
    "'", " ", "\n", "\t",
]
token_soup = st.lists(st.sampled_from(VOCABULARY), max_size=30).map(" ".join) | st.lists(
    st.sampled_from(VOCABULARY), max_size=30).map("".join)


def _never_crashes(parse, text):
    try:
        parse(text, O)
    except ExpressionSyntaxError as err:
        assert err.message and err.span is not None
        assert err.span.line == 3 and 10 <= err.span.col <= 10 + len(text)
        assert err.span.end_col > err.span.col


@FAST
@given(st.sampled_from(PARSERS), st.text(max_size=60))
def test_random_text_gives_only_syntax_errors(parse, text):
    _never_crashes(parse, text)


@FAST
@given(st.sampled_from(PARSERS), token_soup)
def test_token_soup_gives_only_syntax_errors(parse, text):
    _never_crashes(parse, text)


@FAST
@given(exprs, st.integers(0, 200), st.sampled_from(VOCABULARY))
def test_damaged_expressions_give_only_syntax_errors(node, at, junk):
    text = render(node)
    at = min(at, len(text))
    _never_crashes(parse_expression, text[:at] + junk + text[at:])


# ---------------------------------------------------------------- every pair of operators


def _n(name):
    return ast.Name(name, span=NO_SPAN)


def _binary_forms():
    ops = [lambda a, b, op=op: ast.BinOp(op, a, b, span=NO_SPAN)
           for op in ("+", "-", "*", "/", "//", "%", "**")]
    ops += [lambda a, b, op=op: ast.BoolOp(op, a, b, span=NO_SPAN)
            for op in ("and", "or", "implies")]
    ops += [lambda a, b, op=op: ast.Compare(a, (op,), (b,), span=NO_SPAN)
            for op in ("<", "==", "in", "not in")]
    ops.append(lambda a, b: ast.Range(a, b, span=NO_SPAN))
    ops.append(lambda a, b: ast.IfElse(_n("c"), a, b, span=NO_SPAN))
    ops.append(lambda a, b: ast.IfElse(a, _n("t"), b, span=NO_SPAN))
    return ops


def _unary_forms():
    forms = [lambda a, op=op: ast.Unary(op, a, span=NO_SPAN) for op in ("-", "+", "not")]
    forms.append(lambda a: ast.Attr(a, "f", span=NO_SPAN))
    forms.append(lambda a: ast.Index(a, _n("i"), span=NO_SPAN))
    return forms


def test_every_pair_of_operators_round_trips():
    # Random trees rarely nest two given operators; this checks each pair in each place.
    inner = [f(_n("a"), _n("b")) for f in _binary_forms()] + [f(_n("a")) for f in _unary_forms()]
    for node in inner:
        for outer in _binary_forms():
            _round_trips(outer(node, _n("z")), parse_expression)
            _round_trips(outer(_n("z"), node), parse_expression)
        for outer in _unary_forms():
            _round_trips(outer(node), parse_expression)
