"""Lines of a program text: \\r\\n, \\r and \\n end a line; nothing else does."""
from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpuemu.lang.text import LineIndex, split_lines

NOT_BREAKS = ["\f", "\v", "\x1c", "\x1d", "\x1e", "\x85", "\u2028", "\u2029"]


def test_crlf_is_one_line_break_and_a_lone_cr_is_one():
    text = "ab\r\ncd\ref\ngh"
    li = LineIndex(text)
    assert split_lines(text) == ["ab", "cd", "ef", "gh"]
    for word, line in (("ab", 1), ("cd", 2), ("ef", 3), ("gh", 4)):
        assert li.line_col(text.index(word)) == (line, 1)
        assert li.line_text(line) == word
    assert li.line_col(text.index("d")) == (2, 2)


@pytest.mark.parametrize("ch", NOT_BREAKS)
def test_other_separators_are_ordinary_characters_of_their_line(ch):
    # str.splitlines would split here; the specs' line breaks are newlines and carriage returns
    text = f"a{ch}b\nc"
    li = LineIndex(text)
    assert split_lines(text) == [f"a{ch}b", "c"]
    assert li.line_col(text.index("b")) == (1, 3)
    assert li.line_text(1) == f"a{ch}b"
    assert li.line_col(text.index("c")) == (2, 1)


def test_end_of_text_is_on_the_last_line_or_a_new_one_after_a_final_break():
    assert LineIndex("ab").line_col(2) == (1, 3)
    assert LineIndex("ab\n").line_col(3) == (2, 1)
    assert LineIndex("ab\r\n").line_col(4) == (2, 1)
    assert LineIndex("").line_col(0) == (1, 1)
    assert LineIndex("ab\n").line_text(2) == ""
    assert LineIndex("ab").line_text(5) == ""
    assert split_lines("ab\n") == ["ab"] and split_lines("") == []


def test_offsets_in_any_order():
    text = "one\ntwo\r\nthree\rfour"
    li = LineIndex(text)
    expected = {}
    for k, line in enumerate(split_lines(text), start=1):
        start = text.index(line)
        for c in range(len(line)):
            expected[start + c] = (k, c + 1)
    for off in sorted(expected, reverse=True) + sorted(expected):
        assert li.line_col(off) == expected[off]
        assert li.offset(*expected[off]) == off


def test_quoted_lines_are_shared_between_diagnostics():
    li = LineIndex("x" * 1000 + "\ny")
    assert li.line_text(1) is li.line_text(1)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.sampled_from(["a", "b", "\n", "\r", "\r\n", "\t"] + NOT_BREAKS)).map("".join))
def test_positions_agree_with_the_quoted_lines(text):
    li = LineIndex(text)
    lines = split_lines(text)
    for off in range(len(text) + 1):
        line, col = li.line_col(off)
        quoted = li.line_text(line)
        if off < len(text) and text[off] not in "\r\n":
            # a character of a line is in that line's quote, at its column
            assert quoted == lines[line - 1]
            assert quoted[col - 1] == text[off]
        else:
            assert col == len(quoted) + 1 or text[off - 1] == "\r"
