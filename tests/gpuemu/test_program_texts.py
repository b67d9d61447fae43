"""Program texts in every language: line breaks, long lines and literals, error floods, the
error cap, numbers and comments through the formatters (issue 15, "Program texts")."""
from __future__ import annotations

import importlib
import math

import pytest

from gpuemu.diagnostics import MAX_ERRORS, ProgramError
from gpuemu.lang.text import split_lines
from gpuemu.loader import load

# One small valid program per language, one statement per line; "@" is no token anywhere.
PROGRAMS = {
    "vp": "!!VP1.0\nMOV R0, v[OPOS];\nADD R1, R0, c[4];\nMOV o[HPOS], R1;\nEND\n",
    "ts": "!!TS1.0\ntexture_2d();\ndependent_ar(tex0);\nnop();\n",
    "rc": "!!RC1.0\n{\n  rgb {\n    spare0 = tex0 * col0;\n  }\n}\nout.rgb = spare0;\n"
          "out.a = tex0.a;\n",
    "afs": "!!ATIfs1.0\nStartOutputPass;\n  SampleMap r0, t0.str;\n  MUL r0, r0, color0;\n"
           "EndPass;\n",
    "arbfp": "!!ARBfp1.0\nTEMP t;\nTEX t, fragment.texcoord[0], texture[0], 2D;\n"
             "MUL result.color, t, fragment.color;\nEND\n",
}
MODULES = {"vp": "gpuemu.vp", "ts": "gpuemu.ts", "rc": "gpuemu.rc", "afs": "gpuemu.afs",
           "arbfp": "gpuemu.arbfp"}


def errors_of(text):
    with pytest.raises(ProgramError) as info:
        load(text)
    return info.value


def with_error(lang, line):
    """The language's program with '@' put at the start of statement line ``line``."""
    lines = PROGRAMS[lang].split("\n")
    lines[line - 1] = "@" + lines[line - 1]
    return "\n".join(lines)


@pytest.mark.parametrize("lang", PROGRAMS)
def test_programs_are_valid(lang):
    load(PROGRAMS[lang])


@pytest.mark.parametrize("brk", ["\r\n", "\r"])
@pytest.mark.parametrize("lang", PROGRAMS)
def test_crlf_and_cr_texts_have_the_same_diagnostics_as_lf_texts(lang, brk):
    text = with_error(lang, 3)
    expected = [(d.line, d.column, d.message, d.source_line) for d in errors_of(text).diagnostics]
    assert expected[0][:2] == (3, 1)
    got = errors_of(text.replace("\n", brk)).diagnostics
    assert [(d.line, d.column, d.message, d.source_line) for d in got] == expected
    load(PROGRAMS[lang].replace("\n", brk))


@pytest.mark.parametrize("ch", ["\f", "\v", "\x85", "\u2028", "\u2029", "\x1e"])
@pytest.mark.parametrize("lang", PROGRAMS)
def test_other_separators_are_not_line_breaks(lang, ch):
    # A form feed (or U+2028, NEL, ...) where a line break was is a character of the line: an
    # invalid character (whitespace is spaces, tabs, newlines and carriage returns in every
    # language), reported on the line it is on, the caret under it.
    lines = PROGRAMS[lang].split("\n")
    text = "\n".join(lines[:2]) + "\n" + lines[2] + ch + "\n".join(lines[3:])
    err = errors_of(text)
    for d in err.diagnostics:
        assert 1 <= d.column <= len(d.source_line) + 1
        assert d.source_line == (split_lines(text) + [""])[d.line - 1]
    d = err.diagnostics[0]
    assert (d.line, d.column) == (3, len(lines[2]) + 1)
    assert d.source_line[d.column - 1] == ch


@pytest.mark.parametrize("lang", ["ts", "rc"])
@pytest.mark.parametrize("opener", ["//", "#"])
def test_line_comment_ends_at_a_lone_carriage_return(lang, opener):
    # it used to run to the next \n, swallowing the statement after it
    text = PROGRAMS[lang].replace("\n", f" {opener} a comment\r", 2)
    assert load(text).program == load(PROGRAMS[lang]).program


@pytest.mark.parametrize("lang", PROGRAMS)
def test_a_line_of_invalid_characters_reports_the_first_errors_and_counts_the_rest(lang):
    head = PROGRAMS[lang].split("\n")[0]
    err = errors_of(head + "\n" + "@" * 10_000 + "\n")
    assert len(err.diagnostics) == MAX_ERRORS
    at = [(d.line, d.column) for d in err.diagnostics if "'@'" in d.message]
    assert at[:3] == [(2, 1), (2, 2), (2, 3)]
    assert err.omitted >= 10_000 - MAX_ERRORS
    assert f"{err.omitted} more errors not shown" in str(err)
    # each quoted line is a window, not the whole line
    assert len(str(err)) < MAX_ERRORS * 400


@pytest.mark.parametrize("lang", PROGRAMS)
def test_nul_bytes(lang):
    head = PROGRAMS[lang].split("\n")[0]
    err = errors_of(head + "\0" * 100_000)
    assert len(err.diagnostics) == MAX_ERRORS
    assert err.diagnostics[0].column == len(head) + 1
    assert "\0" not in str(err)


LONG = "7" * 5000

LONG_INTEGERS = [
    ("vp", f"!!VP1.0\nMOV o[HPOS], c[{LONG}];\nEND\n",
     "program parameter register c[777777777777...777777 (5000 digits)] does not exist"),
    ("vp", f"!!VP1.0\nMOV o[HPOS], v[{LONG}];\nEND\n",
     "vertex attribute register v[777777777777...777777 (5000 digits)] does not exist"),
    ("vp", f"!!VP1.0\nMOV o[HPOS], R{LONG};\nEND\n",
     "'R777777777777...777777 (5000 digits)' is not a temporary register"),
    ("vp", f"!!VP1.0\nARL A0.x, v[0].x;\nMOV o[HPOS], c[A0.x+{LONG}];\nEND\n",
     "relative offset +777777777777...777777 (5000 digits) out of range"),
    ("arbfp", f"!!ARBfp1.0\nTEX result.color, fragment.texcoord[0], texture[{LONG}], 2D;\nEND\n",
     "texture image unit 777777777777...777777 (5000 digits) out of range"),
    ("arbfp", f"!!ARBfp1.0\nPARAM a[{LONG}] = {{ program.env[0] }};\nMOV result.color, a[0];\n"
              "END\n", "array size 777777777777...777777 (5000 digits) out of range"),
    ("arbfp", "!!ARBfp1.0\nPARAM a[] = { program.env[0] };\n"
              f"MOV result.color, a[{LONG}];\nEND\n",
     "array index 777777777777...777777 (5000 digits) out of range"),
    ("afs", f"!!ATIfs1.0\nStartOutputPass;\n  MOV r0, c{LONG};\nEndPass;\n",
     "there is no program constant c7777"),
    ("afs", f"!!ATIfs1.0\nStartOutputPass;\n  MOV r{LONG}, r0;\nEndPass;\n",
     "there is no register r7777"),
    ("afs", f"!!ATIfs1.0\nStartOutputPass;\n  PassTexCoord r0, t{LONG}.str;\nEndPass;\n",
     "there is no texture coordinate set t7777"),
    ("afs", f"!!ATIfs1.0\nStartConstants;\n  CONSTANT c0 = program.env[{LONG}];\nEndConstants;\n"
            "StartOutputPass;\n  MOV r0, c0;\nEndPass;\n",
     "program.env[777777777777...777777 (5000 digits)]: the parameter number must be 0 .. 7"),
]


@pytest.mark.parametrize("lang,text,message", LONG_INTEGERS)
def test_integer_literals_longer_than_python_converts_are_program_errors(lang, text, message):
    # int() of more than 4300 digits raised ValueError out of the assemblers
    err = errors_of(text)
    assert any(message in d.message for d in err.diagnostics), [d.message for d in err.diagnostics]


def round_trip(lang, text):
    mod = importlib.import_module(MODULES[lang])
    prog = mod.parse(text)
    again = mod.parse(mod.format_program(prog))
    assert again == prog
    return prog


def test_rc_constants_that_repr_writes_with_an_exponent_or_as_inf_round_trip():
    over = "1" + "0" * 400        # an overlong literal reads as inf
    prog = round_trip("rc", f"!!RC1.0\nconst0 = (0.0000001, {over}, 0.5, 1);\n"
                            "out.rgb = const0;\nout.a = const0.a;\n")
    assert prog.const0 == (1e-07, math.inf, 0.5, 1.0)


def test_ts_literal_read_as_inf_round_trips():
    over = "1" + "0" * 400
    prog = round_trip("ts", f"!!TS1.0\ntexture_2d();\noffset_2d(tex0, {over}, 0.0000001, "
                            f"-{over}, 1);\n")
    assert prog.stages[1].offset_matrix == (math.inf, 1e-07, -math.inf, 1.0)


COMMENTED = {
    "vp": ("!!VP1.0  # header note\n# about the position\nMOV o[HPOS], v[OPOS];  # copy\n"
           "END  # done\n", ["# about the position\nMOV o[HPOS], v[OPOS]; # copy\n",
                            "END # done\n", "!!VP1.0 # header note\n"]),
    "ts": ("!!TS1.0 /* block\n  comment */\ntexture_2d(); // unit 0\n# unit 1\nnop();\n",
           ["/* block\n  comment */\ntexture_2d(); // unit 0\n# unit 1\nnop();\n"]),
    "rc": ("!!RC1.0\n{ // stage 0\n  rgb {\n    spare0 = tex0 * col0; # product\n  }\n}\n"
           "out.rgb = spare0; /* final */\nout.a = tex0.a;\n",
           ["{ // stage 0\n", "spare0.rgb = tex0.rgb * col0.rgb; # product\n",
            "out.rgb = spare0.rgb; /* final */\n"]),
    "afs": ("!!ATIfs1.0\n# the only pass\nStartOutputPass;\n  SampleMap r0, t0.str; # fetch\n"
            "  MUL r0, r0, color0;\nEndPass; # end\n",
            ["# the only pass\nStartOutputPass;\n", "SampleMap r0, t0.str; # fetch\n",
             "EndPass; # end\n"]),
    "arbfp": ("!!ARBfp1.0\nTEMP t;\n# sample\nTEX t, fragment.texcoord[0], texture[0], 2D;\n"
              "MUL result.color, t, fragment.color; # modulate\nEND\n",
              ["# sample\nTEX t0, a0, texture[0], 2D;\n", "MUL result.color, t0, a1; # modulate\n"]),
}


@pytest.mark.parametrize("lang", COMMENTED)
def test_formatting_keeps_the_comments_next_to_their_code(lang):
    text, pieces = COMMENTED[lang]
    mod = importlib.import_module(MODULES[lang])
    prog = mod.parse(text)
    out = mod.format_program(prog, comments=True)
    for piece in pieces:
        assert piece in out, out
    assert mod.parse(out) == prog
    # formatting the formatted text again changes nothing
    assert mod.format_program(mod.parse(out), comments=True) == out
    # without comments=True the canonical text has none
    assert mod.format_program(prog) == mod.format_program(mod.parse(mod.format_program(prog)))
