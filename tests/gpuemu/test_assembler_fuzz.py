"""Fuzz test of the five assemblers: mutated program texts load or fail with a
``ProgramError`` whose diagnostics point into the lines they quote; accepted ones survive the
formatter (``parse(format(p)) == p``, with and without comments).

Bounded in time: a few hundred small mutants of short texts (the shipped programs and one
small program per language), no deadline per example.
"""
from __future__ import annotations

import importlib

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import gpuemu.programs
from gpuemu.diagnostics import MAX_ERRORS, ProgramError
from gpuemu.lang.text import split_lines
from gpuemu.loader import HEADERS, language_of, load

from .test_program_texts import PROGRAMS

SEEDS = [gpuemu.programs.read(n) for n in gpuemu.programs.names()] + list(PROGRAMS.values())

# Pieces that lexers and parsers treat specially: line breaks and other separators, comment
# openers, punctuation, numbers (long ones too), words of the languages, bytes no language has.
PIECES = ["\n", "\r", "\r\n", "\f", "\v", "\x85", "\u2028", "\t", " ", "\0", "@", "\u00e9",
          "#", "//", "/*", "*/", ";", ",", ".", "..", "{", "}", "[", "]", "(", ")", "-", "+",
          "=", "*", "0", "1", "7", ".5", "1.", "1e5", "2x", "0.0000001", "1" * 400, "9" * 5000,
          "R12", "r0", "c7", "t0", "tex0", "c[96]", "v[OPOS]", "o[HPOS]", "END", "MOV", "TEMP",
          "EndPass;", "nop();", "out.rgb", "spare0", "!!VP1.0", "!!ARBfp1.0"]


@st.composite
def mutants(draw):
    text = draw(st.sampled_from(SEEDS))
    for _ in range(draw(st.integers(1, 4))):
        at = draw(st.integers(0, len(text)))
        op = draw(st.sampled_from(["insert", "delete", "replace", "break"]))
        if op == "insert":
            text = text[:at] + draw(st.sampled_from(PIECES)) + text[at:]
        elif op == "delete":
            text = text[:at] + text[at + draw(st.integers(1, 8)):]
        elif op == "replace":
            text = text[:at] + draw(st.sampled_from(PIECES)) + text[at + draw(st.integers(1, 4)):]
        else:   # every line break of the text becomes another separator
            brk = draw(st.sampled_from(["\r\n", "\r", "\f", "\u2028"]))
            text = "\n".join(split_lines(text)).replace("\n", brk)
    return text


def check_diagnostics(text: str, err: ProgramError) -> None:
    lines = split_lines(text) + [""]
    assert 1 <= len(err.diagnostics) <= MAX_ERRORS
    for d in err.diagnostics:
        assert 1 <= d.line <= len(lines), d
        assert d.source_line == lines[d.line - 1], d
        assert 1 <= d.column <= len(d.source_line) + 1, d
        assert d.message
    assert str(err)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutants())
def test_mutated_texts_load_or_fail_with_positioned_diagnostics(text):
    try:
        prog = load(text)
    except ProgramError as err:
        event("rejected")
        check_diagnostics(text, err)
        return
    event("accepted")
    mod = importlib.import_module(HEADERS[language_of(text)])
    ir = prog.program
    assert mod.parse(mod.format_program(ir)) == ir
    assert mod.parse(mod.format_program(ir, comments=True)) == ir
