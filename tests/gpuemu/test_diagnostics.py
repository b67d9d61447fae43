import pytest

from gpuemu import ProgramError
from gpuemu.diagnostics import Diagnostic, DiagnosticSink


def test_format_has_position_source_line_and_caret():
    text = "!!VP1.0\n  MAD R0, c[1], v[OPOS], c[2];\nEND\n"
    sink = DiagnosticSink(text, "x.vp")
    sink.error(2, 26, "reads two different program parameter registers")
    with pytest.raises(ProgramError) as info:
        sink.raise_if_errors()
    lines = str(info.value).split("\n")
    assert lines[0] == "x.vp:2:26: error: reads two different program parameter registers"
    assert lines[1] == "      MAD R0, c[1], v[OPOS], c[2];"
    # The caret sits under column 26 of the quoted line (4 spaces of indent first).
    assert lines[2].index("^") - 4 == 25
    assert lines[1][4 + 25] == "c"


def test_every_error_is_kept_and_program_error_is_a_value_error():
    sink = DiagnosticSink("a\nb\n", "t")
    sink.error(1, 1, "first")
    sink.warning(2, 1, "only a warning")
    sink.error(2, 1, "second")
    with pytest.raises(ValueError) as info:
        sink.raise_if_errors()
    err = info.value
    assert isinstance(err, ProgramError)
    assert [d.message for d in err.diagnostics] == ["first", "second"]
    assert [(d.line, d.column) for d in err.diagnostics] == [(1, 1), (2, 1)]


def test_no_errors_no_raise():
    sink = DiagnosticSink("x", "t")
    sink.warning(1, 1, "w")
    sink.raise_if_errors()


def test_position_from_offset_is_one_based():
    text = "ab\ncde\nf"
    assert str(DiagnosticSink.position(text, 0)) == "1:1"
    pos = DiagnosticSink.position(text, text.index("e"))
    assert (pos.line, pos.column) == (2, 3)
    pos = DiagnosticSink.position(text, text.index("f"))
    assert (pos.line, pos.column) == (3, 1)


def test_tabs_keep_the_caret_aligned():
    d = Diagnostic(1, 3, "m", source_line="\tX Y")
    assert d.format().split("\n")[2] == "    \t ^"


def test_errors_beyond_the_cap_are_counted_and_the_first_in_the_text_are_kept():
    text = "\n".join(f"line {k}" for k in range(1, 301))
    sink = DiagnosticSink(text, "t", limit=10)
    # reported out of order (a parser reports whole-program errors last)
    for k in list(range(300, 100, -1)) + list(range(1, 101)):
        sink.error(k, 1, f"e{k}")
    assert sink.omitted == 290 and sink.error_count == 300
    assert sorted(d.line for d in sink.errors) == list(range(1, 11))
    with pytest.raises(ProgramError) as info:
        sink.raise_if_errors(sort=True)
    err = info.value
    assert [d.line for d in err.diagnostics] == list(range(1, 11))
    assert err.omitted == 290
    assert str(err).split("\n")[-1] == (
        "t: note: 290 more errors not shown (only the first 10 are listed)")


def test_errors_keep_the_order_they_were_reported_in_unless_sorted():
    sink = DiagnosticSink("a\nb\nc", "t")
    sink.error(3, 1, "c")
    sink.error(1, 1, "a")
    assert [d.message for d in sink.errors] == ["c", "a"]
    with pytest.raises(ProgramError) as info:
        sink.raise_if_errors(sort=True)
    assert [d.message for d in info.value.diagnostics] == ["a", "c"]


def test_a_flood_of_errors_on_one_long_line_prints_a_window_of_it():
    # 10^4 diagnostics used to quote the whole 10^4-character line each (quadratic output)
    line = "@" * 10_000
    sink = DiagnosticSink(line, "t")
    for col in range(1, 10_001):
        sink.error(1, col, "invalid character '@' in program")
    with pytest.raises(ProgramError) as info:
        sink.raise_if_errors()
    shown = str(info.value)
    assert len(info.value.diagnostics) == 100
    assert len(shown) < 100 * 300
    assert shown.endswith("9900 more errors not shown (only the first 100 are listed)")


def test_window_keeps_the_caret_under_its_character():
    text = "x" * 500 + "Y" + "x" * 500
    d = Diagnostic(1, 501, "m", source_line=text)
    _, quoted, caret = d.format().split("\n")
    assert len(quoted) < 140 and quoted[caret.index("^")] == "Y"
    assert quoted.startswith("    ...") and quoted.endswith("...")


def test_control_characters_are_shown_as_one_visible_character_each():
    d = Diagnostic(1, 3, "m", source_line="a\0b\x0cc\u2028d")
    _, quoted, caret = d.format().split("\n")
    assert quoted == "    a\u2400b\u240cc\ufffdd"
    assert quoted[caret.index("^")] == "b"


def test_position_counts_crlf_as_one_line_break():
    text = "ab\r\ncd\ref"
    assert str(DiagnosticSink.position(text, text.index("d"))) == "2:2"
    assert str(DiagnosticSink.position(text, text.index("f"))) == "3:2"


def test_program_error_survives_pickling():
    # multiprocessing sends exceptions back pickled
    import pickle

    err = ProgramError([Diagnostic(2, 3, "m", source="s", source_line="abcd")], omitted=4)
    again = pickle.loads(pickle.dumps(err))
    assert again.diagnostics == err.diagnostics and again.omitted == 4
    assert str(again) == str(err)
