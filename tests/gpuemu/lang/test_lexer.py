"""The table-driven lexer: rules in priority order, skipped and error rules, conditions on the
previous token, comments on request, positions from the text's line index."""
from __future__ import annotations

import re

from gpuemu.diagnostics import DiagnosticSink
from gpuemu.lang.lexer import COMMENT, Rule, Token, TokenTable

TABLE = TokenTable([
    Rule(None, r"[ \t\r\n]+"),
    Rule(None, r"\#[^\r\n]*", comment=True),
    Rule(None, r"/\*.*?\*/", comment=True),
    Rule(None, r"/\*", error="unterminated comment", stop=True),
    Rule("num", r"[0-9]+"),
    Rule("dot", r"\.[a-z]+", when=lambda prev: prev is None or prev.kind != "num",
         value=lambda s: s[1:]),
    Rule("word", r"[a-z]+"),
    Rule("punct", r"[.;]"),
    Rule(None, r"[A-Z]+", error="shouting {text!r}"),
], eof="end", invalid=lambda ch: f"bad {ch!r}", flags=re.DOTALL)


def lex(text, **kw):
    sink = DiagnosticSink(text)
    return TABLE.tokenize(text, sink, **kw), sink


def test_kinds_texts_offsets_and_positions():
    toks, sink = lex("ab 12;\r\n  cd")
    assert not sink.errors
    assert toks == [Token("word", "ab", 0, 2, 1, 1), Token("num", "12", 3, 5, 1, 4),
                    Token("punct", ";", 5, 6, 1, 6), Token("word", "cd", 10, 12, 2, 3),
                    Token("end", "", 12, 12, 2, 5)]
    assert toks[0].value == "ab" and str(toks[3].pos) == "2:3"


def test_bad_characters_and_error_rules_are_reported_where_they_are_and_skipped():
    toks, sink = lex("a @ b\n\tXY c!")
    assert [t.text for t in toks] == ["a", "b", "c", ""]
    assert [(d.line, d.column, d.message) for d in sink.errors] == [
        (1, 3, "bad '@'"), (2, 2, "shouting 'XY'"), (2, 6, "bad '!'")]


def test_a_bad_character_after_whitespace_is_reported_at_itself():
    # the whitespace before a token is matched with it; it must not move the error
    toks, sink = lex("   \n  @")
    assert [(d.line, d.column) for d in sink.errors] == [(2, 3)]
    assert toks[-1].kind == "end"


def test_conditional_rule_depends_on_the_previous_token():
    toks, _ = lex("x.ab 1.ab")
    assert [(t.kind, t.text) for t in toks[:-1]] == [
        ("word", "x"), ("dot", "ab"), ("num", "1"), ("punct", "."), ("word", "ab")]
    assert (toks[1].offset, toks[1].end) == (1, 4)


def test_stop_rule_ends_lexing_and_the_end_token_goes_where_asked():
    toks, sink = lex("a /* open\nb c", eof_offset=1)
    assert [t.text for t in toks] == ["a", ""]
    assert toks[-1].offset == 1 and (toks[-1].line, toks[-1].column) == (1, 2)
    assert [(d.line, d.column, d.message) for d in sink.errors] == [(1, 3, "unterminated comment")]


def test_comments_only_on_request():
    text = "a # one\n/* two\nlines */ b"
    plain, _ = lex(text)
    assert [t.text for t in plain] == ["a", "b", ""]
    kept, _ = lex(text, comments=True)
    assert [(t.kind, t.text, t.line, t.column) for t in kept] == [
        ("word", "a", 1, 1), (COMMENT, "# one", 1, 3), (COMMENT, "/* two\nlines */", 2, 1),
        ("word", "b", 3, 10), ("end", "", 3, 11)]


def test_start_offset():
    toks, _ = lex("HEAD ab", start=4)
    assert [(t.text, t.column) for t in toks] == [("ab", 6), ("", 8)]


def test_many_errors_on_one_line_are_counted_beyond_the_cap():
    toks, sink = lex("@" * 5000)
    assert len(sink.errors) == 100 and sink.omitted == 4900
    assert [d.column for d in sink.errors] == list(range(1, 101))


def test_conditions_look_past_comments_when_comments_are_kept():
    for comments in (False, True):
        toks, _ = lex("1 # c\n.ab", comments=comments)
        assert [(t.kind, t.text) for t in toks if t.kind != COMMENT][:-1] == [
            ("num", "1"), ("punct", "."), ("word", "ab")]
