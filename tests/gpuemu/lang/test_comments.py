"""Comments put back into formatted text next to the code they were next to."""
from __future__ import annotations

from gpuemu.diagnostics import DiagnosticSink
from gpuemu.lang.comments import weave
from gpuemu.vp.lexer import tokenize


def tokens(text):
    return tokenize(text, DiagnosticSink(text), comments=True)


def test_trailing_and_own_line_comments():
    text = ("!!VP1.0 # head\n"
            "# about the move\n"
            "MOV   R0, v[0];   # trailing\n"
            "\n"
            "  # before END\n"
            "END\n"
            "# after END\n")
    lines = [("!!VP1.0", None), ("MOV R0, v[OPOS];", 3), ("END", None)]
    assert weave(lines, tokens(text)) == (
        "!!VP1.0 # head\n"
        "# about the move\n"
        "MOV R0, v[OPOS]; # trailing\n"
        "# before END\n"
        "END\n"
        "# after END\n")


def test_own_line_comments_take_the_indentation_of_the_next_line():
    text = "!!VP1.0\n# c\nMOV R0, R1;\nEND\n"
    lines = [("!!VP1.0", None), ("    MOV R0, R1;", 3), ("END", None)]
    assert weave(lines, tokens(text)).split("\n")[1] == "    # c"


def test_lines_without_position_find_their_first_word_in_the_source():
    # END has no position in the IR; its comment stays on it, not on the instruction before
    text = "!!VP1.0\nMOV R0, R1;\n\nEND # done\n"
    lines = [("!!VP1.0", None), ("MOV R0, R1;", 2), ("END", None)]
    assert weave(lines, tokens(text)) == "!!VP1.0\nMOV R0, R1;\nEND # done\n"


def test_no_comments_gives_the_lines():
    lines = [("!!VP1.0", None), ("MOV R0, R1;", 2), ("END", None)]
    assert weave(lines, tokens("!!VP1.0\nMOV R0, R1;\nEND\n")) == "!!VP1.0\nMOV R0, R1;\nEND\n"
