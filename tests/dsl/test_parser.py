"""Unit tests of the formula parser: shapes, every entry point, spans and error texts."""

import doctest
import logging

import lark
import pytest

from ipu.dsl import ast, parser, unparse as render_module
from ipu.dsl.errors import ExpressionSyntaxError
from ipu.dsl.parser import (
    parse_binding, parse_expression, parse_signature, parse_statement, parse_type,
)
from ipu.dsl.unparse import NO_SPAN, render, same_ast, strip_spans
from ipu.dsl.source import Origin, Span

O = Origin.plain("t.yaml", 3, 10)


def lisp(node) -> str:
    """A compact s-expression of an expression, to make tree shapes easy to read."""
    match node:
        case ast.Num(value=v) | ast.Bool(value=v):
            return repr(v)
        case ast.Name(id=i):
            return i
        case ast.Attr(obj=o, name=n):
            return f"(. {lisp(o)} {n})"
        case ast.Index(base=b, index=i):
            return f"([] {lisp(b)} {lisp(i)})"
        case ast.Unary(op=op, operand=x):
            return f"({op} {lisp(x)})"
        case ast.BinOp(op=op, left=a, right=b) | ast.BoolOp(op=op, left=a, right=b):
            return f"({op} {lisp(a)} {lisp(b)})"
        case ast.Compare(first=f, ops=ops, rest=rest):
            pairs = " ".join(f"{op} {lisp(r)}" for op, r in zip(ops, rest))
            return f"(cmp {lisp(f)} {pairs})"
        case ast.IfElse(cond=c, then=t, other=o):
            return f"(if {lisp(c)} {lisp(t)} {lisp(o)})"
        case ast.Range(lo=lo, hi=hi):
            return f"(.. {lisp(lo)} {lisp(hi)})"
        case ast.Call(func=f, args=args, kwargs=kwargs):
            parts = [lisp(a) for a in args] + [f"{k}={lisp(v)}" for k, v in kwargs]
            return f"({f} {' '.join(parts)})".replace(" )", ")")
        case ast.Comprehension(func=f, body=b, gens=gens, cond=c, default=d):
            text = f"({f} {lisp(b)}" + "".join(f" for {g.var} in {lisp(g.source)}" for g in gens)
            text += f" if {lisp(c)}" if c is not None else ""
            return text + (f" default={lisp(d)})" if d is not None else ")")
        case ast.ListLit(items=items):
            return "[" + " ".join(map(lisp, items)) + "]"
        case ast.TupleLit(items=items):
            return "(tuple " + " ".join(map(lisp, items)) + ")"
    raise TypeError(type(node).__name__)


def shape(text: str) -> str:
    return lisp(parse_expression(text, O))


def error(parse, text: str, origin: Origin = O) -> ExpressionSyntaxError:
    with pytest.raises(ExpressionSyntaxError) as info:
        parse(text, origin)
    return info.value


# ---------------------------------------------------------------- expressions


@pytest.mark.parametrize("text, expected", [
    ("a + b * c", "(+ a (* b c))"),
    ("a - b - c", "(- (- a b) c)"),
    ("a / b // c % d", "(% (// (/ a b) c) d)"),
    ("a ** b ** c", "(** a (** b c))"),
    ("-a ** 2", "(- (** a 2))"),
    ("2 ** -a", "(** 2 (- a))"),
    ("a * -b", "(* a (- b))"),
    ("+ - a", "(+ (- a))"),
    ("-x.y", "(- (. x y))"),
    ("(a + b) * c", "(* (+ a b) c)"),
    ("not a and b", "(and (not a) b)"),
    ("not not a", "(not (not a))"),
    ("not a == b", "(not (cmp a == b))"),
    ("a or b and c", "(or a (and b c))"),
    ("a and b or c and d", "(or (and a b) (and c d))"),
    ("a or b or c", "(or (or a b) c)"),
    ("a implies b implies c", "(implies a (implies b c))"),
    ("a or b implies c", "(implies (or a b) c)"),
    ("(a implies b) implies c", "(implies (implies a b) c)"),
    ("x if a implies b else y", "(if (implies a b) x y)"),
    ("x if c else y if d else z", "(if c x (if d y z))"),
    ("a + 1 if c else b", "(if c (+ a 1) b)"),
    ("a < b <= c", "(cmp a < b <= c)"),
    ("a == b != c > d >= e", "(cmp a == b != c > d >= e)"),
    ("(a < b) < c", "(cmp (cmp a < b) < c)"),
    ("a + 1 < b * 2", "(cmp (+ a 1) < (* b 2))"),
    ("x in s", "(cmp x in s)"),
    ("x not in s", "(cmp x not in s)"),
    ("not x in s", "(not (cmp x in s))"),
    ("x in 0..n - 1", "(cmp x in (.. 0 (- n 1)))"),
    ("b.level in (-1, top)", "(cmp (. b level) in (tuple (- 1) top))"),
    ("0..3", "(.. 0 3)"),
    ("-r..r", "(.. (- r) r)"),
    ("b.x[0].y", "(. ([] (. b x) 0) y)"),
    ("a[i + 1]", "([] a (+ i 1))"),
    ("(a)", "a"),
    ("((a))", "a"),
    ("(a,)", "(tuple a)"),
    ("(a, b, c)", "(tuple a b c)"),
    ("[]", "[]"),
    ("[a, 1]", "[a 1]"),
    ("f()", "(f)"),
    ("abs(x - 1)", "(abs (- x 1))"),
    ("min(a, b, key=c)", "(min a b key=c)"),
    ("pre(b.level)", "(pre (. b level))"),
    ("all(b.level >= 0 for b in box)", "(all (cmp (. b level) >= 0) for b in box)"),
    ("sum(b.x for b in box if b.level > k)", "(sum (. b x) for b in box if (cmp (. b level) > k))"),
    ("max(b.level for b in box, default=-1)", "(max (. b level) for b in box default=(- 1))"),
    ("count(1 for i in 0..n for b in box if b.x == i)",
     "(count 1 for i in (.. 0 n) for b in box if (cmp (. b x) == i))"),
    ("f(x if c else y for v in s)", "(f (if c x y) for v in s)"),
])
def test_expression_shapes(text, expected):
    assert shape(text) == expected


@pytest.mark.parametrize("text, value", [
    ("12", 12), ("0", 0), ("007", 7), ("0.85", 0.85), ("1e-3", 0.001), ("1E3", 1000.0),
    ("2.5e+2", 250.0), ("true", True), ("True", True), ("false", False), ("False", False),
])
def test_literals(text, value):
    node = parse_expression(text, O)
    assert node.value == value and type(node.value) is type(value)


def test_range_of_ints_is_not_a_float():
    # `0..3` must lex as 0 .. 3, never as `0.` `.3`.
    assert shape("0..3") == "(.. 0 3)"
    assert shape("1.5..2.5") == "(.. 1.5 2.5)"
    assert isinstance(parse_expression("0..3", O).lo.value, int)


@pytest.mark.parametrize("word", ["uniform", "every", "default", "int", "float", "bool",
                                  "enum", "hidden", "observable", "unobservable", "t"])
def test_soft_keywords_are_names_in_expressions(word):
    assert shape(f"{word} + 1") == f"(+ {word} 1)"
    assert shape(f"f({word}={word})") == f"(f {word}={word})"


@pytest.mark.parametrize("text, expected", [
    ("ordinal or android", "(or ordinal android)"),
    ("iffy if inx else note", "(if inx iffy note)"),
    ("forx + implies_ + true1", "(+ (+ forx implies_) true1)"),
])
def test_keywords_match_whole_words_only(text, expected):
    assert shape(text) == expected


# ---------------------------------------------------------------- statements


def stmt(text: str):
    return strip_spans(parse_statement(text, O))


def test_assignments():
    node = stmt("b.x = x + 1")
    assert isinstance(node, ast.Assign) and lisp(node.target) == "(. b x)"
    assert lisp(node.value) == "(+ x 1)"
    assert lisp(stmt("done = true").target) == "done"


def test_resampling():
    uniform = stmt("tiger.side ~ uniform")
    assert isinstance(uniform, ast.Resample) and uniform.dist is None
    drawn = stmt("rock.good ~ {true: p, false: 1 - p}")
    assert [(lisp(v), lisp(p)) for v, p in drawn.dist] == [("True", "p"), ("False", "(- 1 p)")]


def test_every():
    node = stmt("every u in box if u.level > k: u.level = -1")
    assert (node.var, lisp(node.source), lisp(node.cond)) == ("u", "box", "(cmp (. u level) > k)")
    assert [render(s) for s in node.body] == ["u.level = -1"]
    ranged = stmt("every k in 0..n - 1: x = k")
    assert lisp(ranged.source) == "(.. 0 (- n 1))" and ranged.cond is None


def test_inline_if():
    plain = stmt("if c: x = 1")
    assert lisp(plain.cond) == "c" and len(plain.then) == 1 and plain.other == ()
    both = stmt("if c: x = a if d else b else: x ~ uniform")
    assert render(both.then[0]) == "x = a if d else b"
    assert render(both.other[0]) == "x ~ uniform"
    assert isinstance(stmt("if c: every u in box: u.x = 0").then[0], ast.Every)
    chain = stmt("if c: x = 1 else: if d: x = 2 else: x = 3")
    assert isinstance(chain.other[0], ast.If)


def test_every_with_inline_if_else_body():
    node = stmt("every u in box: if u.x > 0: u.x = 0 else: u.x = 1")
    assert isinstance(node.body[0], ast.If) and len(node.body[0].other) == 1


# ---------------------------------------------------------------- types, heads, bindings


def test_types():
    t = strip_spans(parse_type("hidden int in 0..length-1 = 0", O))
    assert (t.kind, t.observability, lisp(t.lo), lisp(t.hi), lisp(t.default)) == (
        "int", "hidden", "0", "(- length 1)", "0")
    assert lisp(parse_type("int in -r..r", O).lo) == "(- r)"
    assert parse_type("int", O) == ast.TypeExpr("int", span=O.span(0, 3))
    assert parse_type("float", O).kind == "float"
    assert lisp(parse_type("bool = false", O).default) == "False"
    e = parse_type("unobservable enum(a, b, c)", O)
    assert (e.kind, e.values, e.observability) == ("enum", ("a", "b", "c"), "unobservable")
    named = parse_type("observable side = left", O)
    assert (named.kind, named.enum_name, lisp(named.default)) == ("named", "side", "left")


def test_signatures():
    sig = parse_signature("place(b: box, x: int in -r..r, k: int, d: side, flag: bool, y)", O)
    assert sig.name == "place"
    kinds = [(p.name, p.kind, p.type_name) for p in sig.params]
    assert kinds == [("b", "named", "box"), ("x", "int", None), ("k", "int", None),
                     ("d", "named", "side"), ("flag", "bool", None), ("y", None, None)]
    assert lisp(sig.params[1].lo) == "(- r)" and lisp(sig.params[1].hi) == "r"
    assert sig.params[2].lo is None and sig.params[0].span == O.span(6, 12)
    assert parse_signature("top", O).params == ()
    assert parse_signature("top()", O).params == ()
    assert [p.name for p in parse_signature("com_above(k)", O).params] == ["k"]


def test_bindings():
    b = parse_binding("u in box if u.level > k", O)
    assert (b.var, lisp(b.source), lisp(b.cond)) == ("u", "box", "(cmp (. u level) > k)")
    r = parse_binding("k in 0..top - 1", O)
    assert lisp(r.source) == "(.. 0 (- top 1))" and r.cond is None


# ---------------------------------------------------------------- spans


def span(col, end_col, line=3):
    return Span("t.yaml", line, col, line, end_col)


def test_spans_are_file_positions():
    node = parse_expression("a + bc", O)
    assert node.span == span(10, 16)
    assert node.left.span == span(10, 11) and node.right.span == span(14, 16)


def test_spans_cover_parentheses_of_operands_but_not_their_own():
    node = parse_expression("(a + b) * c", O)
    assert node.span == span(10, 21)
    assert node.left.span == span(11, 16)


def test_span_details():
    attr = parse_expression("box.colour", O)
    assert attr.span == span(10, 20) and attr.name_span == span(14, 20)
    call = parse_expression("  f(x, k=1)  ", O)
    assert call.span == span(12, 21)
    every = parse_statement("every u in box: u.x = 1", O)
    assert every.span == span(10, 33) and every.body[0].span == span(26, 33)
    gen = parse_expression("all(b for b in box)", O).gens[0]
    assert gen.span == span(16, 28) and gen.source.span == span(25, 28)


def test_error_in_column_5_of_the_text_is_reported_at_column_14():
    err = error(parse_expression, "a + )")
    assert (err.span.line, err.span.col, err.span.end_col) == (3, 14, 15)


def test_error_positions_follow_multiline_scalars():
    # A folded scalar: characters 0-3 sit on line 5 from column 7, the rest on line 6.
    positions = tuple((5, 7 + i) for i in range(4)) + ((6, 3), (6, 4))
    origin = Origin("t.yaml", 5, 7, positions)
    err = error(parse_expression, "a + )", origin)
    assert (err.span.line, err.span.col) == (6, 3)


def test_end_of_input_is_reported_just_after_the_last_character():
    for text in ("a +", "a +   "):
        err = error(parse_expression, text)
        assert err.message == "unexpected end of expression"
        assert (err.span.col, err.span.end_col) == (13, 14)


# ---------------------------------------------------------------- error messages


@pytest.mark.parametrize("parse, text, message, col, hint", [
    (parse_expression, "a + )", "unexpected ')' in expression", 14, "expected an expression"),
    (parse_expression, "(a b", "unexpected name 'b' in expression", 13,
     "expected an operator, ')' or ','"),
    (parse_expression, "f(a, b", "unexpected end of expression", 16,
     "expected an operator, ')', ',' or '='"),
    (parse_expression, "a $ b", "unknown character '$'", 12,
     "expected an operator or the end of the expression"),
    (parse_expression, "b.color == 'red'", "unknown character \"'\"", 21,
     "names and enum values are written without quotes"),
    (parse_expression, "a = b", "unexpected '=' in expression", 12,
     "expected an operator or the end of the expression; to compare, write '=='"),
    (parse_expression, "x.in", "unexpected 'in' in expression", 12,
     "expected a name; 'in' is a reserved word and cannot be a name"),
    (parse_expression, "", "empty expression", 10, None),
    (parse_expression, "a\u00a0b", "unknown character U+00A0 (NO-BREAK SPACE)", 11,
     "expected an operator or the end of the expression"),
    (parse_statement, "b.level == 0", "unexpected '==' in statement", 18,
     "expected '=', '~', '.' or '['; to assign, write '='"),
    (parse_statement, "every u box: u.x = 1", "unexpected name 'box' in statement", 18,
     "expected 'in'"),
    (parse_statement, "x ~ 3", "unexpected number 3 in statement", 14,
     "expected 'uniform', '{' or a name"),
    (parse_type, "int in 0", "unexpected end of type", 18, "expected an operator or '..'"),
    (parse_type, "hidden", "unexpected end of type", 16, "expected a type"),
    (parse_signature, "f(b: box", "unexpected end of signature", 18, "expected ')' or ','"),
    (parse_binding, "k in", "unexpected end of loop head", 14, "expected an expression"),
])
def test_golden_errors(parse, text, message, col, hint):
    err = error(parse, text)
    assert (err.message, err.span.line, err.span.col, err.hint) == (message, 3, col, hint)


def test_error_render_shows_a_caret_under_the_token():
    line = "  when: a + )"
    err = error(parse_expression, "a + )", Origin.plain("t.yaml", 1, 9))
    assert err.render(line) == (
        "t.yaml:1:13: error: unexpected ')' in expression\n"
        "    " + line + "\n"
        "    " + " " * 12 + "^\n"
        "  hint: expected an expression"
    )


@pytest.mark.parametrize("parse, text, message, col", [
    (parse_expression, "f(a=1, b)", "a positional argument cannot follow a keyword argument", 17),
    (parse_expression, "f(a=1, a=2)", "keyword argument 'a' is given twice", 17),
    (parse_statement, "f(x) = 2", "cannot assign to a call", 10),
    (parse_statement, "every u in 1: u.x = 1",
     "a loop runs over a type name or a range lo..hi", 21),
    (parse_binding, "k in box.x", "a loop runs over a type name or a range lo..hi", 15),
    (parse_type, "enum(a, b, a)", "enum value 'a' is listed twice", 21),
    (parse_signature, "f(a, b: box, a: int)", "parameter 'a' is declared twice", 23),
])
def test_checks_made_while_building_the_tree(parse, text, message, col):
    err = error(parse, text)
    assert (err.message, err.span.col) == (message, col)


def test_only_plain_names_can_be_called():
    err = error(parse_expression, "b.f(x)")
    assert err.span.col == 13 and err.hint.endswith("only a plain name can be called, as in f(x)")


# ---------------------------------------------------------------- numbers and limits


def test_integer_limit():
    assert parse_expression(str(2**63), O).value == 2**63
    err = error(parse_expression, str(2**63 + 1))
    assert err.message == "integer 9223372036854775809 is too large"
    huge = error(parse_expression, "x + " + "9" * 5000)
    assert huge.message == "integer 99999999999999999999... is too large"
    assert (huge.span.col, huge.span.end_col) == (14, 5014)


def test_float_limits():
    assert error(parse_expression, "1e400").message == "number 1e400 is too large"
    assert parse_expression("1e-400", O).value == 0.0  # underflow rounds to zero
    assert parse_expression("0." + "3" * 5000, O).value == pytest.approx(1 / 3)


def test_deep_parentheses_are_free():
    text = "(" * 5000 + "x" + ")" * 5000
    assert strip_spans(parse_expression(text, O)) == ast.Name("x", span=NO_SPAN)


@pytest.mark.parametrize("text", ["-" * 5000 + "x", "not " * 3000 + "x", "[" * 5000 + "]" * 5000,
                                  " + ".join(["a"] * 500), "a implies " * 500 + "b"])
def test_deep_nesting_is_a_clear_error(text):
    err = error(parse_expression, text)
    assert err.message == f"expression is nested too deeply (more than {parser.MAX_DEPTH} levels)"
    assert err.hint == "split it into named derived expressions"


def test_unclosed_deep_nesting():
    assert error(parse_expression, "f(" * 3000).message == "unexpected end of expression"


# ---------------------------------------------------------------- grammar and render


def test_grammar_has_no_lalr_conflicts(caplog):
    # lark resolves shift/reduce conflicts silently (as shift) and only says so in its log.
    with caplog.at_level(logging.DEBUG, logger=lark.logger.name):
        parser._build()
    assert not [r for r in caplog.records if "conflict" in r.getMessage().lower()]


@pytest.mark.parametrize("text", [
    "(a + b) * c if x else -y", "a - (b - c)", "(-a) ** 2", "a ** b ** c", "(a < b) < c",
    "(a implies b) implies c", "x not in [1, 2]", "- -x", "(a if b else c) if d else e",
    "f(x for v in 0..n - 1 for w in box if w.x > 0, default=0)", "(0..1)..2", "(a,)",
    "1.x", "1e+16 + 5e-324",
])
def test_render_round_trips(text):
    node = parse_expression(text, O)
    assert render(node) == text
    assert same_ast(parse_expression(render(node), O), node)


def test_render_statements_types_and_heads():
    for parse, text in [
        (parse_statement, "every u in box if u.level > k: u.level = -1"),
        (parse_statement, "if c: x = 1 else: y ~ {a: 0.5, b: 0.5}"),
        (parse_type, "hidden int in 0..length - 1 = 0"),
        (parse_type, "enum(a, b)"),
        (parse_signature, "place(b: box, x: int in -r..r, k)"),
        (parse_binding, "k in 0..top - 1 if k > 0"),
    ]:
        assert render(parse(text, O)) == text


def test_render_refuses_forms_without_text():
    one_of = ast.OneOf(((ast.Num(1, span=NO_SPAN), ()),), span=NO_SPAN)
    with pytest.raises(ValueError):
        render(one_of)
    with pytest.raises(TypeError, match="cannot render int"):
        render(3)


def test_docstring_examples():
    for module in (parser, render_module):
        assert doctest.testmod(module).failed == 0
