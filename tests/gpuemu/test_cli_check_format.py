"""``gpuemu check`` and ``gpuemu format``: any program ``run`` reads, diagnostics without
tracebacks, comments kept."""
from __future__ import annotations

import pathlib

import pytest

import gpuemu.programs
from gpuemu.cli import main
from gpuemu.loader import load

PROG = pathlib.Path(__file__).parents[2] / "programs" / "weiler2002"


def cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_check_accepts_shipped_program_names(capsys):
    # ``gpuemu run`` read them; check and format looked for a file of that name only
    code, out, err = cli(capsys, "check", "weiler2002/cellproj.vp", "weiler2002/cellproj_geforce3.rc")
    assert code == 0, err
    assert "weiler2002/cellproj.vp: ok (VertexProgram" in out
    assert "weiler2002/cellproj_geforce3.rc: ok (" in out


def test_check_and_format_accept_slide_fragments(capsys):
    frag = str(PROG / "listing_routing.vpfrag")
    code, out, err = cli(capsys, "check", frag)
    assert code == 0, err
    assert out.startswith(f"{frag}: ok (VertexProgram")
    code, out, err = cli(capsys, "format", "weiler2002/listing_routing.vpfrag")
    assert code == 0, err
    assert out.startswith("!!VP1.0\n") and out.rstrip().endswith("END")
    assert "MUL o[TEX0], R5.x, c[A0.x+18];" in out
    assert "# Routing parameter" in out


def test_format_keeps_comments(capsys, tmp_path):
    src = tmp_path / "p.vp"
    src.write_text("!!VP1.0\r\n# position\r\nMOV   o[HPOS] , v[OPOS] ;   # copied\r\nEND\r\n",
                   encoding="utf-8")
    code, out, err = cli(capsys, "format", str(src))
    assert code == 0, err
    assert out == "!!VP1.0\n# position\nMOV o[HPOS], v[OPOS]; # copied\nEND\n"


@pytest.mark.parametrize("name", gpuemu.programs.names())
def test_format_of_every_shipped_program_keeps_every_comment_and_reads_back(capsys, name):
    code, out, err = cli(capsys, "format", name)
    assert code == 0, err
    text = gpuemu.programs.read(name)
    comment_chars = sum(line.count("#") + line.count("//") for line in text.splitlines())
    assert sum(line.count("#") + line.count("//") for line in out.splitlines()) == comment_chars
    assert load(out).program == load(text).program


def test_check_reports_a_long_literal_as_a_diagnostic_not_a_traceback(capsys, tmp_path):
    src = tmp_path / "long.vp"
    src.write_text("!!VP1.0\nMOV o[HPOS], c[" + "9" * 5000 + "];\nEND\n", encoding="utf-8")
    code, out, err = cli(capsys, "check", str(src))
    assert code == 1
    assert f"{src}:2:16: error: program parameter register c[999999999999...999999 " \
           "(5000 digits)] does not exist (c[0] to c[95])" in err
    assert "Traceback" not in err


def test_check_exit_statuses_for_missing_and_binary_files(capsys, tmp_path):
    binary = tmp_path / "x.vp"
    binary.write_bytes(b"!!VP1.0\n\xff\xfe END\n")
    code, out, err = cli(capsys, "check", str(tmp_path / "nope.vp"), str(binary),
                         "weiler2002/cellproj.vp")
    assert code == 2
    assert "nope.vp: no such file" in err and "not a text file" in err
    assert "weiler2002/cellproj.vp: ok" in out
