"""The monitor, driven by scripted commands (a StringIO for stdin and stdout)."""
from __future__ import annotations

import io
import os
import pathlib
import sys

import numpy as np
import pytest

from gpuemu.debugger import Monitor, open_session

DATA = pathlib.Path(__file__).parent / "data"
PROG = pathlib.Path(__file__).parents[3] / "programs" / "weiler2002"


@pytest.fixture(scope="module")
def session():
    return open_session([str(PROG / "cellproj.vp")], str(DATA / "cellproj_tet.npz"),
                        str(DATA / "cellproj_params.json"))


def drive(session, commands, lane=0):
    out = io.StringIO()
    m = Monitor(session.trace(lane), session.trace, "test", stdin=io.StringIO(commands),
                stdout=out, batch=True)
    m.files = session.loaded.files
    m.banner()
    m.cmdloop()
    return out.getvalue(), m


def line_of(text, needle):
    return next(i for i, ln in enumerate(PROG.joinpath("cellproj.vp").read_text().splitlines(), 1)
                if needle in ln)


def test_step_shows_source_instruction_and_changed_register(session):
    out, m = drive(session, "step\nquit\n", lane=2)
    ln = line_of("", "MUL R4.xy, v[TEX0], v[TEX0]")
    assert f"[0] {PROG / 'cellproj.vp'}:{ln}: MUL R4.xy, v[TEX0], v[TEX0];" in out
    assert "    read v[TEX0] = (0, 0, 2, 1.4142135)" in out
    assert "    R4: (0, 0, 0, 0) -> (0, 0, 0, 0)" in out
    assert m.pos == 1 and m.errors == 0


def test_breakpoint_stops_before_the_line_and_print_shows_registers(session):
    ln = line_of("", "RCP R3.z, R3.z;")
    out, m = drive(session, f"break {ln}\ncontinue\nprint R3.z\nstep\nprint R3.z\nquit\n", lane=0)
    assert f"1: break at {PROG / 'cellproj.vp'}:{ln}" in out
    assert f"breakpoint 1, before [4] {PROG / 'cellproj.vp'}:{ln}: RCP R3.z, R3.z;" in out
    tex0 = np.load(DATA / "cellproj_tet.npz")["TEX0"][0].astype(np.float64)
    q = 1 - tex0[0] ** 2 - tex0[1] ** 2
    vals = [float(l.split("= ")[1]) for l in out.splitlines() if l.startswith("R3.z = ")]
    assert vals[0] == pytest.approx(1 / np.sqrt(q), rel=1e-6)      # after RSQ
    assert vals[1] == pytest.approx(np.sqrt(q), rel=1e-6)          # after RCP


def test_back_undoes_and_restores_values(session):
    out, m = drive(session, "step 3\nprint R3\nback 2\nprint R3 R4\nwhere\nback 5\nquit\n", lane=0)
    r3 = [l for l in out.splitlines() if l.startswith("R3 = ")]
    assert r3[0] != r3[1] and r3[1] == "R3 = (0, 0, 0, 0)"
    assert "undo [2]" in out and "undo [1]" in out
    assert "lane 0, 1 of 31 steps done" in out
    assert "at the start: nothing to undo" not in out.split("back 5")[0]
    assert m.pos == 0


def test_watch_stops_where_the_register_changes(session):
    out, m = drive(session, "watch A0.x\ncontinue\nprint A0.x\nquit\n", lane=11)
    assert "1: watch A0.x" in out
    assert "watchpoint 1: A0.x: 0 -> 2" in out
    assert "A0.x = 2" in out
    assert m.trace.steps[m.pos - 1].text.startswith("ARL A0.x")


def test_print_result_register_components(session):
    out, _ = drive(session, "continue\nprint o[TEX0].w o[TEX3].x\nquit\n", lane=3)
    tex0 = np.load(DATA / "cellproj_tet.npz")["TEX0"][3]
    got = {l.split(" = ")[0]: float(l.split(" = ")[1]) for l in out.splitlines()
           if l.startswith(("o[TEX0].w = ", "o[TEX3].x = "))}
    assert np.float32(got["o[TEX0].w"]) == np.float32(tex0[3])          # scale, passed on
    assert got["o[TEX3].x"] == pytest.approx(float(tex0[3]) * 0.5, rel=1e-7)   # scale / D
    assert "end of program (31 steps); results:" in out


def test_lane_switch_keeps_position(session):
    out, m = drive(session, "step 19\nprint A0.x\nlane 1\nprint A0.x\nquit\n", lane=0)
    assert "A0.x = 0\n" in out and "A0.x = 1\n" in out
    assert m.trace.lane == 1 and m.pos == 19


def test_break_nan_stops_at_the_instruction_that_produces_it():
    names = [str(PROG / f"listing_{n}.vpfrag") for n in
             ("reconstruct_normal", "compute_ray_parameter", "overwrite_negatives")]
    s = open_session(names, str(DATA / "cellproj_tet.npz"), str(DATA / "cellproj_parallel.json"))
    tex0 = np.load(DATA / "cellproj_tet.npz")["TEX0"]
    lane = int(np.flatnonzero(np.abs(tex0[:, 0]) < 1e-7)[0])
    out, m = drive(s, "break nan\ncontinue\ncontinue\ncontinue\nquit\n", lane=lane)
    stops = out.split("> continue")[1:]
    # RCP(+0) = +Inf, then (n.v - a) * Inf = -Inf, then the slide's MAD: 1 * Inf + (-Inf) = NaN
    assert "RCP R6.x, R6.x;" in stops[0] and "!! Inf produced in R6" in stops[0]
    assert "stopped: Inf produced by [9]" in stops[0]
    assert "MUL R5, R5, R6.x;" in stops[1] and "-> (-inf, -inf, -inf, -inf)" in stops[1]
    second = stops[2]
    assert "MAD R5, R10, -R5, R5;" in second and "stopped: NaN produced by" in second
    assert "!! NaN produced in R5" in second
    assert "listing_overwrite_negatives.vpfrag" in second


def test_bad_commands_and_arguments_give_clear_errors(session):
    out, m = drive(session, "frobnicate\nstep -1\nstep two\nbreak 1\nbreak x.vp:40\n"
                            "delete 9\ndelete x\nprint R99\nprint\nwatch\nlane 99\nlane x\n"
                            "list 9999\nregs x\ncontinue now\nhelp nothing\nquit\n")
    expected = [
        "error: unknown command 'frobnicate' (type 'help' for the list)",
        "error: step: the number of steps must be at least 1, got -1",
        "error: step: expected a number of steps, got 'two'",
        "error: break: no instruction on line 1 of",
        "error: break: no file 'x.vp' in this program",
        "error: delete: no breakpoint or watchpoint 9 (see 'break')",
        "error: delete: expected a breakpoint number or 'all', got 'x'",
        "error: print: no register 'R99' in this program (try 'regs')",
        "error: print: which register?",
        "error: watch: which register?",
        "error: lane: 99 is outside 0..11",
        "error: lane: expected a lane number, got 'x'",
        "error: list: ",
        "error: regs takes no argument",
        "error: continue takes no argument",
        "error: help: unknown command 'nothing'",
    ]
    for e in expected:
        assert e in out, e
    assert m.errors == len(expected)


def test_aliases_and_help(session):
    out, m = drive(session, "s\nbk\nh\nh s\nb\nl\nr\nq\n")
    assert "step [n]        (s)" in out
    assert "step [n] (s): execute the next n instructions" in out
    assert "no breakpoints or watchpoints" in out
    assert "=>" in out and m.errors == 0


def test_delete_removes_a_breakpoint(session):
    ln = line_of("", "RCP R6.x, R6.x;")
    out, m = drive(session, f"b {ln}\nb\nd 1\nc\nq\n")
    assert f"1: break at" in out and "deleted 1" in out
    assert "end of program" in out and "breakpoint 1, before" not in out


# ---------------------------------------------------------------- issue #15

ARBFP = """!!ARBfp1.0
# the ray caster's naming: TEMP and PARAM names, one parameter array, an ATTRIB and an ALIAS
ATTRIB where = fragment.position;
PARAM misc = program.env[6];
PARAM pair[2] = { {1, 2, 3, 4}, program.local[1] };
TEMP cell, lam;
ALIAS cell2 = cell;
TEX cell, fragment.texcoord[0], texture[10], 2D;
MUL lam, cell, misc.y;
ADD lam.x, lam.x, pair[1].z;
MOV result.color, lam;
END
"""


@pytest.fixture(scope="module")
def arbfp_session(tmp_path_factory):
    p = tmp_path_factory.mktemp("fp") / "names.fp"
    p.write_text(ARBFP)
    inputs = {"tex0": np.array([[0.25, 0.75, 0, 1], [np.nan, 0.5, 0, 1]]),
              "position": np.array([[3.5, 4.5, 0.25, 1], [5.5, 6.5, 0.5, 1]])}
    params = {"env[6]": [0, 2, 0, 0], "local[1]": [0, 0, 10, 0]}
    return open_session([str(p)], inputs, params, ["10=min:4"])


def test_arbfp_print_of_the_canonical_attribute_name_is_no_traceback(arbfp_session):
    # 'a0' is how the canonical form names fragment.position (it used to raise KeyError)
    out, m = drive(arbfp_session, "print a0\nprint where.xy\nquit\n")
    assert "fragment.position = (3.5, 4.5, 0.25, 1)" in out
    assert "fragment.position.xy = (3.5, 4.5)" in out and m.errors == 0


def test_arbfp_sessions_use_the_programs_own_names_and_show_parameters(arbfp_session):
    out, m = drive(arbfp_session, "step 2\nprint cell2 misc p0 program.env[6] pair[1] "
                                  "pair[0].w\nregs\nprint t1\nquit\n")
    assert "    lam: (0, 0, 0, 0) -> (" in out and "t1:" not in out.split("> print")[0]
    assert "misc = (0, 2, 0, 0)" in out and "pair[1] = (0, 0, 10, 0)" in out
    assert "pair[0].w = 4\n" in out
    printed = out.split("> print cell2")[1].split("> regs")[0]
    assert printed.count("misc = (0, 2, 0, 0)") == 3  # misc, p0 (its canonical name), binding
    assert "cell = (" in out.split("> regs")[0]        # the ALIAS prints its register
    regs = out.split("> regs")[1].split("> print t1")[0]
    for name in ("fragment.position", "misc", "pair[0]", "pair[1]", "cell", "lam"):
        assert f"\n{name} " in regs, name
    assert "lam = (" in out.split("> print t1")[1]      # t1, the canonical name, is lam
    # the canonical instruction uses those names too: no '= MUL t1, t0, p0.y' line
    assert "= MUL" not in out and m.errors == 0


def test_texture_units_beyond_5_for_fragment_programs(arbfp_session, tmp_path):
    assert 10 in arbfp_session.textures
    p = tmp_path / "names.fp"
    p.write_text(ARBFP)
    from gpuemu.debugger import UsageError
    with pytest.raises(UsageError, match="texture image units are 0..15"):
        open_session([str(p)], None, None, ["16=min"])
    with pytest.raises(UsageError, match="texture units are 0..5"):
        open_session([str(PROG / "cellproj_radeon8500.afs")], str(DATA / "fragments.npz"), None,
                     ["6=min"])


def test_nan_texture_coordinate_is_flagged_and_stops_break_nan(arbfp_session):
    out, m = drive(arbfp_session, "break nan\ncontinue\nquit\n", lane=1)
    assert "!! NaN texture coordinate (x of (nan, 0.5, 0, 1)): the lookup reads" in out
    assert "stopped: NaN texture coordinate at [0]" in out
    out0, _ = drive(arbfp_session, "break nan\ncontinue\nquit\n", lane=0)
    assert "NaN texture coordinate" not in out0 and "end of program" in out0


def test_nan_texture_coordinate_of_a_texture_shader_stage():
    inputs = {"tex0": np.array([[0.3, np.nan, 0.2, 1.0]]), "tex1": np.zeros((1, 4)),
              "tex2": np.zeros((1, 4)), "tex3": np.zeros((1, 4))}
    s = open_session([str(PROG / "cellproj_geforce3.ts")], inputs, None,
                     ["0=min:16", f"3={DATA / 'table.npz'}"])
    t = s.trace(0)
    assert "nancoord" in t.steps[0].flags
    assert t.steps[0].events[0].startswith("NaN texture coordinate (t of (0.3, nan, 0.2))")


def line_after_first_change(trace):
    """(k, register) of the first step that changes a register no earlier step changed."""
    for k, st in enumerate(trace.steps[:-1]):
        for c in st.changes:
            if not isinstance(c.before, int) and not np.array_equal(c.before, c.after):
                return k, c.name
    raise AssertionError("no change")


def test_breakpoint_right_after_a_watchpoint_stop_is_hit(session):
    t = session.trace(0)
    k, reg = line_after_first_change(t)
    line = t.steps[k + 1].lines[0][1]
    out, m = drive(session, f"watch {reg}\nbreak {line}\ncontinue\ncontinue\nquit\n")
    first, second = out.split("> continue")[1:3]
    assert f"watchpoint 1: {reg}:" in first
    assert f"breakpoint 2, before [{k + 1}]" in first      # reported where it stopped
    # the next continue executes that instruction (it was hit) and goes on
    assert f"[{k + 1}]" not in second.split("\n")[1] or "breakpoint" not in second
    assert m.errors == 0


def test_continue_stops_at_a_breakpoint_after_a_step_onto_it(session):
    t = session.trace(0)
    line = t.steps[3].lines[0][1]
    out, m = drive(session, f"break {line}\nstep 3\ncontinue\nquit\n")
    assert "breakpoint 1, before [3]" in out.split("> continue")[0]
    assert "end of program" in out.split("> continue")[1]


RC = """!!RC1.0
{ rgb { spare0 = tex0 * col0; } }
out.rgb = spare0;
out.a = col0.a;
"""


def test_lane_switch_keeps_the_program_point_not_the_step_number(tmp_path):
    ts, rc = tmp_path / "pass.ts", tmp_path / "two.rc"
    ts.write_text("!!TS1.0\npass_through();\n")
    rc.write_text(RC)
    # In hardware precision the combiners' register load rounds tex0 to 8 bits: lane 0's
    # (0.3, 0.6, 0.9) changes, so its trace has a load step; lane 1's (0, 1, 0) does not.
    s = open_session([str(ts), str(rc)],
                     {"tex0": np.array([[0.3, 0.6, 0.9, 1], [0, 1, 0, 1.0]]),
                      "col0": np.array([[1, 1, 1, 1], [1, 1, 1, 1.0]])}, precision="hardware")
    t0, t1 = s.trace(0), s.trace(1)
    assert len(t0.steps) == len(t1.steps) + 1 and t0.steps[1].point == ("rc", "load")
    out, m = drive(s, "step 2\nlane 1\nquit\n", lane=0)
    after = out.split("> lane 1")[1]
    assert "lane 1: 1 of 3 steps done" in after
    assert "next: [1] " in after and "spare0 = tex0 * col0" in after
    assert m.trace.steps[m.pos].point == ("rc", "stage", 0)
    out, m = drive(s, "step\nlane 0\nquit\n", lane=1)
    # before general combiner 0 in lane 0 is after its register load
    assert m.pos == 2 and m.trace.steps[2].point == ("rc", "stage", 0)
    out, m = drive(s, "step 3\nlane 0\nquit\n", lane=1)
    assert m.pos == 4 and "at the end" in out


def test_results_and_print_agree_on_the_combiner_registers():
    s = open_session([str(PROG / "cellproj_geforce3.ts"), str(PROG / "cellproj_geforce3.rc")],
                     str(DATA / "fragments.npz"), None, ["0=min:16", f"3={DATA / 'table.npz'}"],
                     precision="hardware")
    out, m = drive(s, "continue\nprint tex3 tex0\nquit\n")
    results = dict(l.strip().split(" = ") for l in out.split("results:")[1].split("> print")[0]
                   .strip().splitlines())
    printed = dict(l.split(" = ") for l in out.split("> print")[1].strip().splitlines()[1:3])
    assert results["tex3"] == printed["tex3"] and results["tex0"] == printed["tex0"]
    # and they are the texture shader's result after the 9-bit register load
    ts = m.trace.steps[3].changes[0].after
    want = np.round(np.clip(ts.astype(np.float64), -1, 1) * 255) / 255
    got = np.array([float(x) for x in results["tex3"].strip("()").split(", ")])
    assert np.allclose(got, want, atol=1e-7)


class _Interrupting(io.StringIO):
    """Standard input on which the first read is a Ctrl-C."""

    def __init__(self, text):
        super().__init__(text)
        self.hit = False

    def readline(self, *a):
        if not self.hit:
            self.hit = True
            raise KeyboardInterrupt
        return super().readline(*a)


def test_ctrl_c_at_the_prompt_does_not_leave(session):
    out = io.StringIO()
    m = Monitor(session.trace(0), session.trace, "test", stdin=_Interrupting("step\nquit\n"),
                stdout=out, batch=True)
    try:
        m.cmdloop()
    except KeyboardInterrupt:
        pytest.fail("Ctrl-C at the prompt left the debugger")
    assert "interrupted (type 'quit' to leave)" in out.getvalue()
    assert m.pos == 1                              # the step after the Ctrl-C ran


def test_ctrl_c_interrupts_continue(session, monkeypatch):
    calls = []
    real = Monitor._watch_hits

    def slow(self, k):
        calls.append(k)
        if len(calls) == 5:
            raise KeyboardInterrupt
        return real(self, k)

    monkeypatch.setattr(Monitor, "_watch_hits", slow)
    try:
        out, m = drive(session, "continue\nprint A0.x\nquit\n")
    except KeyboardInterrupt:
        pytest.fail("Ctrl-C during continue left the debugger")
    assert "interrupted after [4]" in out and "next: [5]" in out
    assert m.pos == 5 and "A0.x = " in out and "end of program" not in out


def test_changed_components_are_marked(session):
    tex0 = np.load(DATA / "cellproj_tet.npz")["TEX0"]
    lane = int(np.flatnonzero((tex0[:, 0] != 0) & (tex0[:, 1] != 0))[0])
    out, m = drive(session, "step\nquit\n", lane=lane)
    assert "    R4: (0, 0, 0, 0) -> (" in out and ")  [.xy]" in out       # MUL R4.xy
    out, m = drive(session, "step\nquit\n", lane=2)                       # TEX0.xy = 0
    assert "    R4: (0, 0, 0, 0) -> (0, 0, 0, 0)  [unchanged]" in out
    # on a terminal the changed components are highlighted, the others not
    buf = io.StringIO()
    m = Monitor(session.trace(lane), None, "", stdin=io.StringIO("step\nquit\n"), stdout=buf,
                batch=True, color=True)
    m.cmdloop()
    line = next(l for l in buf.getvalue().splitlines() if l.startswith("    R4:"))
    after = line.split(" -> ")[1]
    assert after.count("\033[1;33m") == 2 and after.endswith("0, 0)  [.xy]")


def test_conditional_breakpoints(session):
    ln = line_of("", "ARL A0.x")
    idx = np.load(DATA / "cellproj_tet.npz")["TEX0"][:, 2]
    lanes = [k for k in range(12) if idx[k] >= 1.5]
    assert lanes and len(lanes) < 12
    for lane in range(12):
        out, m = drive(session, f"break {ln} if v[TEX0].z > 1.5\ncontinue\nquit\n", lane=lane)
        hit = "breakpoint 1, before" in out
        assert hit == (lane in lanes), lane
    out, m = drive(session, f"break {ln} if v[TEX0].z > 1.5\nbreak\ncondition 1\nbreak\n"
                            f"condition 1 abs(v[TEX0].z - 1) < 0.25\nbreak\nquit\n")
    assert f"break at {PROG / 'cellproj.vp'}:{ln} if v[TEX0].z > 1.5" in out
    assert out.count(f"1: break at {PROG / 'cellproj.vp'}:{ln}\n") == 2
    assert f":{ln} if abs(v[TEX0].z - 1) < 0.25" in out
    out, m = drive(session, f"break {ln} if R99.x < 0\nbreak {ln} if R3 < 0\nbreak {ln} if\n"
                            f"break {ln} if (R3.x\ncondition 7 R3.x\nquit\n")
    assert "error: break: no register 'R99' in this program" in out
    assert "error: break: the condition must be one number, not 4 components" in out
    assert "error: break: 'if' needs a condition" in out
    assert "error: break: expected ')'" in out
    assert "error: condition: no breakpoint 7" in out
    assert m.errors == 5 and not m.points


def test_reverse_continue(session):
    ln = line_of("", "RCP R3.z, R3.z;")
    out, m = drive(session, "continue\nwatch A0.x\nreverse-continue\nprint A0.x\nrc\n"
                            f"delete all\nbreak {ln}\ncontinue\nrc\nquit\n", lane=11)
    parts = out.split("\n> ")
    rc1 = next(p for p in parts if p.startswith("reverse-continue"))
    assert "before [" in rc1 and "ARL A0.x" in rc1
    assert "watchpoint 1: A0.x changes here: 0 -> 2" in rc1
    assert "A0.x = 0" in out                       # before the ARL
    rc2 = [p for p in parts if p.startswith("rc")][0]
    assert "at the start (" in rc2
    rc3 = [p for p in parts if p.startswith("rc")][1]
    assert "at the start" in rc3                   # the breakpoint at [4] is where it started
    out, m = drive(session, f"break {ln}\ncontinue\nstep 3\nrc\nquit\n")
    assert out.split("> rc")[1].startswith("\nbreakpoint 1, before [4]")
    assert m.pos == 4


def test_reverse_continue_stops_before_the_nan():
    names = [str(PROG / f"listing_{n}.vpfrag") for n in
             ("reconstruct_normal", "compute_ray_parameter", "overwrite_negatives")]
    s = open_session(names, str(DATA / "cellproj_tet.npz"), str(DATA / "cellproj_parallel.json"))
    tex0 = np.load(DATA / "cellproj_tet.npz")["TEX0"]
    lane = int(np.flatnonzero(np.abs(tex0[:, 0]) < 1e-7)[0])
    out, m = drive(s, "continue\nbreak nan\nrc\nprint R5\nquit\n", lane=lane)
    assert "stopped: NaN produced by [12]" in out and m.pos == 12
    assert "R5 = (-inf, -inf, -inf, -inf)" in out


def test_print_expressions(session):
    t = session.trace(3)
    end = t.states[-1]
    out, m = drive(session, "continue\nprint R3.z * R3.z, -R3.x, (1 + 2) * 3, 1 / 0, -0\n"
                            "print dot(R3, R3), min(R3.x, R3.y, 0.5), R3.z < 100, R3 * 2\n"
                            "print R3 R6.x\nprint sqrt(R3.z) >= 0, isnan(0 / 0), A0.x + 1\n"
                            "quit\n", lane=3)
    vals = dict(l.split(" = ", 1) for l in out.splitlines() if " = " in l and not
                l.startswith(("    ", ">", "next")))
    r3 = end["R3"]
    assert vals["R3.z * R3.z"] == fmt(np.float32(r3[2] * r3[2]))
    assert vals["-R3.x"] == fmt(-r3[0])
    assert vals["(1 + 2) * 3"] == "9" and vals["1 / 0"] == "inf" and vals["-0"] == "-0"
    acc = np.float32(0)
    for x in r3:
        acc = np.float32(acc + np.float32(x * x))
    assert vals["dot(R3, R3)"] == fmt(acc)
    assert vals["min(R3.x, R3.y, 0.5)"] == fmt(min(r3[0], r3[1], np.float32(0.5)))
    assert vals["R3.z < 100"] == ("1" if r3[2] < 100 else "0")
    assert vals["R3 * 2"] == "(" + ", ".join(fmt(x * np.float32(2)) for x in r3) + ")"
    assert vals["R3"] == "(" + ", ".join(fmt(x) for x in r3) + ")" and "R6.x" in vals
    assert vals["isnan(0 / 0)"] == "1" and vals["A0.x + 1"] == fmt(np.float32(end["A0.x"] + 1))
    assert m.errors == 0


def fmt(x):
    from gpuemu.debugger import fmt_scalar

    return fmt_scalar(np.float32(x))


def test_print_expression_errors_and_no_python_eval(session):
    out, m = drive(session, "print R3 +\nprint (R3.x\nprint R3 + R3.xy\n"
                            "print __import__('os').system('echo hi')\nprint 3 $ 4\n"
                            "print dot(R3)\nquit\n")
    assert "error: print: the expression ends too early (column 5 of 'R3 +')" in out
    assert "error: print: expected ')' (column 6 of '(R3.x')" in out
    assert "error: print: a 4-component value and a 2-component one do not combine" in out
    assert "error: print: unexpected \"'\" (column 12 of" in out and "\nhi\n" not in out
    assert "error: print: unexpected '$'" in out
    assert "error: print: dot takes 2 arguments, got 1" in out
    assert m.errors == 6


#: Run as a session leader (start_new_session), this opens its standard input's terminal, which
#: makes it the controlling terminal, then becomes the program: so Ctrl-C (byte 3) on the
#: terminal is a SIGINT to the program, as in a shell. (Python code between fork and exec in a
#: process with threads, as pty.fork needs, could hang; this runs after the exec.)
#: SIGINT back to its default and unblocked first, as a shell's child starts: a parent that
#: ignores it or blocks it (a test runner's worker; its signal mask depends on which tests ran
#: in it before) would hand that on through exec, and Ctrl-C would do nothing.
_CTTY = ("import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); "
         "signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT}); "
         "os.close(os.open(os.ttyname(0), os.O_RDWR)); "
         "os.execv(sys.argv[1], sys.argv[1:])")


def _terminal_session(argv, exchanges, timeout=float(os.environ.get("GPUEMU_TEST_PTY_TIMEOUT", 300))):
    """Run ``argv`` in a new pseudo-terminal that is its controlling terminal; for each
    (keys, expected) send keys after the prompt and require the expected bytes in the reply.
    Returns (transcript, exit status). ``timeout`` only catches a hang: a loaded machine
    compiling kernels for the first time can take minutes."""
    import os
    import pty
    import select
    import subprocess
    import time

    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-c", _CTTY, *argv], stdin=slave, stdout=slave,
                            stderr=slave, start_new_session=True, close_fds=True,
                            cwd=str(PROG.parents[1]),
                            env=dict(os.environ, PYTHONUNBUFFERED="1", TERM="dumb"))
    os.close(slave)

    def until(marker):
        buf, end = b"", time.monotonic() + timeout
        while marker not in buf:
            left = end - time.monotonic()
            assert left > 0, (marker, buf[-2000:])
            r, _, _ = select.select([master], [], [], left)
            if r:
                try:
                    chunk = os.read(master, 4096)
                except OSError:
                    break
                if not chunk:
                    break
                buf += chunk
        return buf

    transcript = b""
    try:
        transcript += until(b"(gpuemu) ")
        for keys, expected in exchanges:
            os.write(master, keys)
            got = until(b"(gpuemu) ") if expected else b""
            transcript += got
            for e in expected:
                assert e in got, (e, got[-2000:])
        code = proc.wait(timeout=timeout)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        os.close(master)
    return transcript, code


@pytest.mark.skipif(sys.platform == "win32", reason="needs a POSIX pseudo-terminal")
def test_ctrl_c_in_a_terminal_keeps_the_session():
    out, code = _terminal_session(
        [sys.executable, "-m", "gpuemu.cli", "debug", str(PROG / "cellproj.vp"), "--inputs",
         str(DATA / "cellproj_tet.npz"), "--params", str(DATA / "cellproj_params.json")],
        [(b"\x03", [b"interrupted (type 'quit' to leave)"]),
         (b"s\n", [b"MUL R4.xy, v[TEX0], v[TEX0];"]),
         (b"p R4.x + 1\n", [b"R4.x + 1 = "]),
         (b"quit\n", [])])
    assert b"Traceback" not in out and code == 0


def test_arbfp_warns_only_about_the_image_units_it_samples():
    s = open_session([str(PROG.parent / "kraus2002" / "enter_cell.fp")],
                     str(DATA / "enter_cell.json"), str(DATA / "enter_cell_params.json"))
    units = sorted(int(w.split("texture image unit ")[1].split(",")[0]) for w in s.warnings
                   if "texture image unit" in w)
    assert units == [4, 5, 6, 7]          # TEX ... texture[4..7]; texcoord[0], [1] are no units
