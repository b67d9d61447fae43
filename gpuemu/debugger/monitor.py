"""The instruction-level debugger: a ``cmd.Cmd`` monitor over a recorded :class:`Trace`.

Commands (short aliases in brackets)::

    step [n]        (s)    execute the next n instructions (default 1), showing each
    back [n]        (bk)   undo the last n instructions (default 1)
    continue        (c)    run to the next breakpoint, watchpoint, NaN/Inf stop or the end
    reverse-continue (rc)  run backwards to the previous breakpoint, watchpoint, NaN/Inf
                           stop or the start
    break LINE      (b)    stop before the instruction on LINE (also FILE:LINE)
    break LINE if EXPR     ... only when EXPR is not 0 there (e.g. break 12 if R5.x < 0)
    break nan              stop after an instruction that produces NaN or Inf (or samples a
                           texture at a NaN coordinate)
    break                  list breakpoints and watchpoints
    condition N [EXPR]     set (or, without EXPR, remove) breakpoint N's condition
    delete N|all    (d)    delete breakpoint or watchpoint N
    watch REG[.c]   (w)    stop after an instruction that changes REG (or its components)
    print EXPR, ... (p)    registers or expressions now (p R3.z, p o[TEX0], p R5.x - R6.x,
                           p dot(R3, R3), p abs(cell.z - 2) < 0.5)
    regs            (r)    every register the program uses
    list [LINE]     (l)    the source around the next instruction (or LINE)
    where                  the position
    lane N                 trace another vertex/fragment at the same program point
    quit            (q)    leave (Ctrl-C interrupts a continue, never the debugger)

The monitor writes plain text to ``stdout`` (a file object), so it can be driven by a
script (``--batch``) and tested with a ``StringIO``.
"""
from __future__ import annotations

import cmd
import os
import re

import numpy as np

from .expr import ExprError, parse_expression
from .trace import Trace, fmt_scalar, fmt_value, resolve_register

__all__ = ["Monitor", "ALIASES"]

ALIASES = {"s": "step", "n": "step", "next": "step", "bk": "back", "rs": "back",
           "reverse-step": "back", "c": "continue", "cont": "continue",
           "rc": "reverse_continue", "reverse-continue": "reverse_continue",
           "b": "break", "d": "delete", "w": "watch", "p": "print", "r": "regs", "l": "list",
           "q": "quit", "exit": "quit", "h": "help", "?": "help"}

_BOLD, _RESET = "\033[1;33m", "\033[0m"


class Monitor(cmd.Cmd):
    """Step through a trace both ways.

    Parameters
    ----------
    trace : Trace
    retrace : callable int -> Trace, optional
        Records the trace of another lane (for ``lane N``).
    title : str
        What is being debugged (printed at the start).
    stdin, stdout : file objects
    batch : bool
        Echo each command (``> step``) and print no prompt, for scripts.
    color : bool, optional
        Highlight the components an instruction changed with terminal colours; default: when
        not ``batch`` and ``stdout`` is a terminal (not ``TERM=dumb``, no ``NO_COLOR``).
    """

    prompt = "(gpuemu) "

    def __init__(self, trace: Trace, retrace=None, title: str = "", stdin=None, stdout=None,
                 batch: bool = False, color: bool | None = None):
        super().__init__(stdin=stdin, stdout=stdout)
        self.trace = trace
        self.retrace = retrace
        self.title = title
        self.batch = batch
        if batch:
            self.use_rawinput = False
            self.prompt = ""
        if color is None:
            isatty = getattr(self.stdout, "isatty", None)
            color = (not batch and bool(isatty and isatty())
                     and os.environ.get("TERM", "") not in ("", "dumb")
                     and "NO_COLOR" not in os.environ)
        self.color = bool(color)
        self.pos = 0
        # number -> ("line", (file, line), condition Expression or None)
        #         | ("watch", (name, comps)) | ("nan",)
        self.points = {}
        self.next_point = 1
        self.errors = 0
        self.intro = None

    # -- output ------------------------------------------------------------------------
    def out(self, text: str = "") -> None:
        self.stdout.write(text + "\n")

    def error(self, text: str) -> None:
        self.errors += 1
        self.out(f"error: {text}")

    def banner(self) -> None:
        t = self.trace
        what = "vertex" if t.kind in ("vp",) else ("run" if t.kind == "vsp" else "fragment")
        self.out(f"{self.title}")
        self.out(f"{what} {t.lane} of {t.lanes}, {len(t.steps)} steps")
        for note in t.notes:
            self.out(note)
        self.show_next()

    @staticmethod
    def _loc(step) -> str:
        if not step.lines:
            return "-"
        return ", ".join(f"{f}:{ln}" for f, ln in step.lines)

    def _head(self, step, mark: str = "") -> str:
        src = step.source if step.source else step.text
        return f"{mark}[{step.index}] {self._loc(step)}: {src}"

    def _change(self, c, undo: bool = False) -> str:
        """``name: before -> after [.xz]``: the components that changed (bit for bit) are
        listed, and highlighted on a terminal."""
        a, b = (c.after, c.before) if undo else (c.before, c.after)
        if isinstance(a, (int, np.integer)) or np.asarray(a).size != 4:
            return f"    {c.name}: {fmt_value(a)} -> {fmt_value(b)}"
        av = np.asarray(a, np.float32).view(np.uint32)
        bv = np.asarray(b, np.float32).view(np.uint32)
        comps = [k for k in range(4) if av[k] != bv[k]]
        after = fmt_value(b)
        if self.color and comps:
            parts = [fmt_scalar(x) for x in np.asarray(b, np.float32)]
            after = "(" + ", ".join(f"{_BOLD}{x}{_RESET}" if k in comps else x
                                    for k, x in enumerate(parts)) + ")"
        letters = self.trace.letters
        mark = ("." + "".join(letters[k] for k in comps)) if comps else "unchanged"
        return f"    {c.name}: {fmt_value(a)} -> {after}  [{mark}]"

    def show_step(self, step) -> None:
        self.out(self._head(step))
        if step.source and _strip(step.source) != _strip(step.text):
            self.out(f"    = {step.text}")
        for name, v in step.reads:
            self.out(f"    read {name} = {fmt_value(v)}")
        for name, v in step.details:
            self.out(f"    {name} = {fmt_value(v)}")
        for c in step.changes:
            self.out(self._change(c))
        if not step.changes:
            self.out("    (no register changed)")
        for e in step.events:
            self.out(f"    !! {e}")

    def show_next(self) -> None:
        t = self.trace
        if self.pos >= len(t.steps):
            self.out(f"at the end ({len(t.steps)} steps done)")
            return
        self.out("next: " + self._head(t.steps[self.pos]))

    def show_end(self) -> None:
        self.out(f"end of program ({len(self.trace.steps)} steps); results:")
        for k, v in self.trace.outputs.items():
            self.out(f"    {k} = {fmt_value(v)}")

    # -- cmd.Cmd plumbing ----------------------------------------------------------------
    def cmdloop(self, intro=None) -> None:
        """The command loop; Ctrl-C at the prompt (or in a command that does not catch it
        itself) cancels the line and the loop goes on: only 'quit' or end of input leave."""
        while True:
            try:
                super().cmdloop(intro)
                return
            except KeyboardInterrupt:
                self.out("")
                self.out("interrupted (type 'quit' to leave)")
                intro = ""

    def precmd(self, line: str) -> str:
        if self.batch and line.strip():
            self.out(f"> {line.rstrip()}")
        words = line.strip().split(None, 1)
        if words and words[0] in ALIASES:
            return ALIASES[words[0]] + (" " + words[1] if len(words) > 1 else "")
        return line

    def emptyline(self) -> bool:
        return False        # an empty line does nothing (no repeat of the last command)

    def default(self, line: str) -> bool:
        if line.strip() == "EOF":
            return True
        word = line.split()[0]
        self.error(f"unknown command {word!r} (type 'help' for the list)")
        return False

    def do_EOF(self, arg) -> bool:
        if not self.batch:
            self.out("")
        return True

    def do_quit(self, arg) -> bool:
        """quit (q): leave the debugger."""
        return True

    # -- moving --------------------------------------------------------------------------
    def _count(self, arg: str, name: str):
        arg = arg.strip()
        if not arg:
            return 1
        try:
            n = int(arg)
        except ValueError:
            self.error(f"{name}: expected a number of steps, got {arg!r}")
            return None
        if n < 1:
            self.error(f"{name}: the number of steps must be at least 1, got {n}")
            return None
        return n

    def _break_at(self, pos: int):
        """The first line breakpoint on the instruction at ``pos`` whose condition holds in
        the state before it (a condition is true where it is not 0, NaN included, as in C)."""
        if pos >= len(self.trace.steps):
            return None
        step = self.trace.steps[pos]
        for num, p in sorted(self.points.items()):
            if p[0] != "line" or p[1] not in step.lines:
                continue
            cond = p[2]
            if cond is None or bool(self._value(cond, pos)[0] != 0):
                return num
        return None

    def _report_break(self, num) -> None:
        self.out(f"breakpoint {num}, before " + self._head(self.trace.steps[self.pos]))

    def _arrived(self) -> bool:
        """After a move: report a breakpoint on the instruction the position is now before
        (so it counts as hit: the next 'continue' starts by executing it)."""
        num = self._break_at(self.pos)
        if num is not None:
            self._report_break(num)
            return True
        return False

    def do_step(self, arg) -> None:
        """step [n] (s): execute the next n instructions and show what each changed (stops
        early before an instruction with a breakpoint)."""
        n = self._count(arg, "step")
        if n is None:
            return
        steps = self.trace.steps
        if self.pos >= len(steps):
            self.out("at the end: nothing to step (use 'back')")
            return
        for _ in range(n):
            if self.pos >= len(steps):
                break
            self.show_step(steps[self.pos])
            self.pos += 1
            if self._arrived():
                break
        if self.pos >= len(steps):
            self.show_end()

    def do_back(self, arg) -> None:
        """back [n] (bk, rs): undo the last n instructions (step backwards; stops early
        before an instruction with a breakpoint)."""
        n = self._count(arg, "back")
        if n is None:
            return
        if self.pos == 0:
            self.out("at the start: nothing to undo")
            return
        for _ in range(n):
            if self.pos == 0:
                break
            self.pos -= 1
            step = self.trace.steps[self.pos]
            self.out("undo " + self._head(step))
            for c in step.changes:
                self.out(self._change(c, undo=True))
            if self._arrived():
                return
        self.show_next()

    def _watch_hits(self, k):
        hits = []
        before, after = self.trace.states[k], self.trace.states[k + 1]
        for num, p in sorted(self.points.items()):
            if p[0] != "watch":
                continue
            name, comps = p[1]
            a, b = _pick(before[name], comps), _pick(after[name], comps)
            if _differs(a, b):
                hits.append((num, _label(self.trace, name, comps), a, b))
        return hits

    def _nan_stop(self, step) -> str | None:
        """Why ``break nan`` stops after ``step`` ("NaN produced", ...) or None."""
        if not any(p[0] == "nan" for p in self.points.values()):
            return None
        kinds = " and ".join(x for x, f in (("NaN", "nan"), ("Inf", "inf")) if f in step.flags)
        if kinds:
            return f"{kinds} produced by [{step.index}]"
        if "nancoord" in step.flags:
            return f"NaN texture coordinate at [{step.index}]"
        return None

    def do_continue(self, arg) -> None:
        """continue (c): run to a breakpoint (stops before its instruction), a watchpoint or
        a NaN/Inf stop (after the instruction), or the end. Ctrl-C interrupts it."""
        if arg.strip():
            self.error("continue takes no argument")
            return
        steps = self.trace.steps
        if self.pos >= len(steps):
            self.out("at the end: nothing to run (use 'back')")
            return
        try:
            while self.pos < len(steps):
                step = steps[self.pos]
                k = self.pos
                self.pos += 1
                hits = self._watch_hits(k)
                nan = self._nan_stop(step)
                if hits or nan:
                    self.show_step(step)
                    for num, label, a, b in hits:
                        self.out(f"watchpoint {num}: {label}: {fmt_value(a)} -> {fmt_value(b)}")
                    if nan:
                        self.out(f"stopped: {nan}")
                if self._arrived() or hits or nan:
                    if self.pos >= len(steps):
                        self.show_end()
                    return
        except KeyboardInterrupt:
            self.out("")
            self.out(f"interrupted after [{self.pos - 1}]")
            self.show_next()
            return
        self.show_end()

    def do_reverse_continue(self, arg) -> None:
        """reverse-continue (rc): run backwards to a breakpoint (stops before its
        instruction), the instruction that changed a watched register or produced NaN/Inf
        (stops before it), or the start. Ctrl-C interrupts it."""
        if arg.strip():
            self.error("reverse-continue takes no argument")
            return
        if self.pos == 0:
            self.out("at the start: nothing to undo")
            return
        undone = 0
        try:
            while self.pos > 0:
                self.pos -= 1
                undone += 1
                step = self.trace.steps[self.pos]
                hits = self._watch_hits(self.pos)
                nan = self._nan_stop(step)
                if hits or nan:
                    self.out("before " + self._head(step))
                    for c in step.changes:
                        self.out(self._change(c))
                    for num, label, a, b in hits:
                        self.out(f"watchpoint {num}: {label} changes here: {fmt_value(a)} -> "
                                 f"{fmt_value(b)}")
                    if nan:
                        self.out(f"stopped: {nan}")
                    return
                if self._arrived():
                    return
        except KeyboardInterrupt:
            self.out("")
            self.out(f"interrupted ({undone} instructions undone)")
            self.show_next()
            return
        self.out(f"at the start ({undone} instructions undone)")
        self.show_next()

    # -- break points --------------------------------------------------------------------
    def _lines_of_steps(self):
        out = set()
        for s in self.trace.steps:
            out.update(s.lines)
        return out

    def _resolve(self, text):
        return resolve_register(self.trace, text)

    def _value(self, expr, pos=None):
        st = self.trace.states[self.pos if pos is None else pos]
        return expr.evaluate(lambda key: _as_float(_pick(st[key[0]], key[1])))

    def _condition(self, text: str, what: str):
        """A parsed breakpoint condition (one number), or None after an error."""
        try:
            e = parse_expression(text, self._resolve)
            v = self._value(e)
        except ExprError as exc:
            self.error(f"{what}: {_expr_message(exc, text)}")
            return None
        if v.size != 1:
            self.error(f"{what}: the condition must be one number, not {v.size} components "
                       f"(use a component, e.g. R5.x, or dot(), min(), max())")
            return None
        return e

    def _point_text(self, p) -> str:
        if p[0] == "line":
            cond = f" if {p[2].text.strip()}" if p[2] is not None else ""
            return f"break at {p[1][0]}:{p[1][1]}{cond}"
        if p[0] == "nan":
            return "break on NaN or Inf"
        return f"watch {_label(self.trace, *p[1])}"

    def do_break(self, arg) -> None:
        """break LINE | FILE:LINE [if EXPR] | nan (b): stop before the instruction on LINE
        (only where EXPR is not 0, if given), or after one that produces NaN or Inf or samples
        a texture at a NaN coordinate; with no argument, list the breakpoints."""
        arg = arg.strip()
        if not arg:
            if not self.points:
                self.out("no breakpoints or watchpoints")
            for num, p in sorted(self.points.items()):
                self.out(f"{num}: {self._point_text(p)}")
            return
        if arg.lower() in ("nan", "inf"):
            if any(p[0] == "nan" for p in self.points.values()):
                self.out("already breaking on NaN or Inf")
                return
            self._add(("nan",), "break on NaN or Inf")
            return
        where, cond_text = arg, None
        m = re.search(r"\s+if(\s+|$)", arg)
        if m:
            where, cond_text = arg[:m.start()], arg[m.end():]
            if not cond_text.strip():
                self.error("break: 'if' needs a condition (e.g. break 12 if R5.x < 0)")
                return
        fname, _, num = where.rpartition(":")
        try:
            line = int(num)
        except ValueError:
            self.error(f"break: expected a line number, FILE:LINE or 'nan', got {where!r}")
            return
        lines = self._lines_of_steps()
        files = sorted({f for f, _ in lines})
        if fname:
            cand = [f for f in files if f == fname or f.endswith("/" + fname)]
            if not cand:
                self.error(f"break: no file {fname!r} in this program (files: {', '.join(files)})")
                return
            fname = cand[0]
        else:
            cand = [f for f in files if (f, line) in lines]
            if len(cand) > 1:
                self.error(f"break: line {line} is in several files; write FILE:{line} "
                           f"({', '.join(cand)})")
                return
            fname = cand[0] if cand else (files[0] if files else "")
        if (fname, line) not in lines:
            have = sorted(ln for f, ln in lines if f == fname)
            hint = f" (instructions are on lines {_span(have)})" if have else ""
            self.error(f"break: no instruction on line {line} of {fname}{hint}")
            return
        cond = None
        if cond_text is not None:
            cond = self._condition(cond_text, "break")
            if cond is None:
                return
        point = ("line", (fname, line), cond)
        self._add(point, self._point_text(point))

    def do_condition(self, arg) -> None:
        """condition N [EXPR]: stop at breakpoint N only where EXPR is not 0; without EXPR,
        always."""
        words = arg.strip().split(None, 1)
        try:
            num = int(words[0]) if words else None
        except ValueError:
            num = None
        if num is None:
            self.error("condition: expected a breakpoint number (see 'break'), e.g. "
                       "condition 1 R5.x < 0")
            return
        p = self.points.get(num)
        if p is None or p[0] != "line":
            self.error(f"condition: no breakpoint {num} (see 'break')")
            return
        if len(words) == 1:
            self.points[num] = ("line", p[1], None)
            self.out(f"{num}: {self._point_text(self.points[num])}")
            return
        cond = self._condition(words[1], "condition")
        if cond is None:
            return
        self.points[num] = ("line", p[1], cond)
        self.out(f"{num}: {self._point_text(self.points[num])}")

    def _add(self, point, text) -> None:
        num = self.next_point
        self.next_point += 1
        self.points[num] = point
        self.out(f"{num}: {text}")

    def do_delete(self, arg) -> None:
        """delete N | all (d): delete breakpoint or watchpoint N (numbers as 'break' lists)."""
        arg = arg.strip()
        if arg == "all":
            self.points.clear()
            self.out("deleted all breakpoints and watchpoints")
            return
        try:
            num = int(arg)
        except ValueError:
            self.error(f"delete: expected a breakpoint number or 'all', got {arg!r}")
            return
        if num not in self.points:
            self.error(f"delete: no breakpoint or watchpoint {num} (see 'break')")
            return
        del self.points[num]
        self.out(f"deleted {num}")

    def do_watch(self, arg) -> None:
        """watch REG[.c] (w): stop after an instruction that changes REG (or components c)."""
        arg = arg.strip()
        if not arg:
            self.error("watch: which register? (e.g. watch R5.x)")
            return
        try:
            name, comps = resolve_register(self.trace, arg)
        except KeyError as exc:
            self.error(f"watch: {exc.args[0]}")
            return
        self._add(("watch", (name, comps)), f"watch {_label(self.trace, name, comps)}")

    # -- looking -------------------------------------------------------------------------
    def do_print(self, arg) -> None:
        """print EXPR[, EXPR ...] (p): registers or expressions before the next instruction:
        R3, R3.z, o[TEX0].xy, A0.x, cell.w, program.env[6]; R5.x - R6.x, -R3 * 2,
        dot(R3, R3), abs(x), min(a, b), max(a, b), sqrt(x), floor(x), isnan(x), isinf(x),
        comparisons (1 or 0). Plain registers may also be separated by spaces (p R3 R6.x)."""
        text = arg.strip()
        if not text:
            self.error("print: which register? (e.g. print R3, print o[TEX0].xy, print A0.x)")
            return
        for part in _split_commas(text):
            words = part.split()
            try:
                exprs = [parse_expression(part, self._resolve)]
            except ExprError as exc:
                if not (len(words) > 1 and all(_REGISTER.fullmatch(w) for w in words)):
                    self.error(f"print: {_expr_message(exc, part)}")
                    continue
                # 'print R3 R6.x': registers separated by spaces
                exprs = []
                for w in words:
                    try:
                        exprs.append(parse_expression(w, self._resolve))
                    except ExprError as wexc:
                        exprs.append(f"print: {_expr_message(wexc, w)}")
            for e in exprs:
                if isinstance(e, str):
                    self.error(e)
                    continue
                try:
                    v = self._value(e)
                except ExprError as exc:
                    self.error(f"print: {_expr_message(exc, e.text)}")
                    continue
                if e.is_register:
                    name, comps = e.tree[1]
                    raw = self.trace.states[self.pos][name]
                    self.out(f"{_label(self.trace, name, comps)} = {fmt_value(_pick(raw, comps))}")
                else:
                    self.out(f"{e.text.strip()} = {fmt_value(v)}")

    def do_regs(self, arg) -> None:
        """regs (r): every register the program uses, before the next instruction."""
        if arg.strip():
            self.error("regs takes no argument (use 'print REG')")
            return
        st = self.trace.states[self.pos]
        width = max((len(k) for k in self.trace.shown), default=0)
        for k in self.trace.shown:
            self.out(f"{k.ljust(width)} = {fmt_value(st[k])}")

    def do_list(self, arg) -> None:
        """list [LINE | FILE:LINE] (l): source lines around the next instruction."""
        t = self.trace
        step = t.steps[self.pos] if self.pos < len(t.steps) else (t.steps[-1] if t.steps else None)
        files = self.files
        if not files:
            self.error("list: no source text")
            return
        arg = arg.strip()
        if arg:
            fname, _, num = arg.rpartition(":")
            try:
                center = int(num)
            except ValueError:
                self.error(f"list: expected a line number, got {arg!r}")
                return
            fobj = next((f for f in files if not fname or f.name == fname
                         or f.name.endswith("/" + fname)), None)
            if fobj is None:
                self.error(f"list: no file {fname!r}")
                return
            if not 1 <= center <= len(fobj.lines):
                self.error(f"list: {fobj.name} has lines 1..{len(fobj.lines)}")
                return
        else:
            if step is None or not step.lines:
                fobj, center = files[0], 1
            else:
                fobj = next(f for f in files if f.name == step.lines[0][0])
                center = step.lines[0][1]
        here = set(step.lines) if step is not None and self.pos < len(t.steps) else set()
        bps = {p[1] for p in self.points.values() if p[0] == "line"}
        lo, hi = max(1, center - 5), min(len(fobj.lines), center + 5)
        for ln in range(lo, hi + 1):
            mark = ("=>" if (fobj.name, ln) in here else "  ") + \
                   ("B" if (fobj.name, ln) in bps else " ")
            self.out(f"{mark}{ln:4d}  {fobj.lines[ln - 1]}")

    files = ()

    def do_where(self, arg) -> None:
        """where: the position in the trace."""
        self.out(f"lane {self.trace.lane}, {self.pos} of {len(self.trace.steps)} steps done")
        self.show_next()

    def do_lane(self, arg) -> None:
        """lane N: trace lane N instead, at the same program point (the next instruction
        stays the same; breakpoints are kept)."""
        arg = arg.strip()
        try:
            n = int(arg)
        except ValueError:
            self.error(f"lane: expected a lane number, got {arg!r}")
            return
        if not 0 <= n < self.trace.lanes:
            self.error(f"lane: {n} is outside 0..{self.trace.lanes - 1}")
            return
        if self.retrace is None:
            self.error("lane: this trace cannot be re-recorded")
            return
        old, pos = self.trace, self.pos
        self.trace = self.retrace(n)
        self.pos = _same_point(old, pos, self.trace)
        self.out(f"lane {n}: {self.pos} of {len(self.trace.steps)} steps done")
        if not self._arrived():
            self.show_next()

    def do_help(self, arg) -> None:
        """help [COMMAND] (h): the commands, or one command's description."""
        arg = ALIASES.get(arg.strip(), arg.strip())
        if arg:
            fn = getattr(self, "do_" + arg, None)
            if fn is None or arg == "EOF":
                self.error(f"help: unknown command {arg!r}")
                return
            self.out(fn.__doc__.strip())
            return
        self.out(__doc__.split("Commands (short aliases in brackets)::", 1)[1]
                 .split("The monitor writes", 1)[0].strip("\n").rstrip())


def _same_point(old: Trace, pos: int, new: Trace) -> int:
    """The position in ``new`` before the program point that ``old`` is before at ``pos``
    (or, where ``new`` lacks that point, before the first later one it has)."""
    where = {s.point: k for k, s in enumerate(new.steps) if s.point}
    if not where:
        return min(pos, len(new.steps))
    for s in old.steps[pos:]:
        if s.point in where:
            return where[s.point]
    return len(new.steps)


def _split_commas(text: str) -> list:
    """``text`` split at the commas outside brackets and parentheses."""
    out, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        if ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append(text[start:i])
            start = i + 1
    out.append(text[start:])
    return [p for p in (x.strip() for x in out) if p]


#: A word that is one register reference (R3, o[TEX0].xy, c[A0.x+18], fragment.texcoord[0]).
_REGISTER = re.compile(r"[A-Za-z_][\w.]*(?:\[[^\]]*\][\w.]*)*")


def _simple(word: str) -> bool:
    """A word that can only be meant as one register (no operator, no call)."""
    return not re.search(r"[-+*/<>=!(),]", word)


def _expr_message(exc: ExprError, text: str) -> str:
    if _simple(text.strip()):
        return exc.message
    return f"{exc.message} (column {exc.column} of {text.strip()!r})"


def _as_float(v):
    if isinstance(v, (int, np.integer)):
        return np.float32(v)
    return v


def _strip(s: str) -> str:
    return " ".join(s.split("#", 1)[0].split()).rstrip(";").rstrip()


def _pick(v, comps):
    if comps is None or isinstance(v, (int, np.integer)):
        return v
    if len(comps) == 1:
        return np.asarray(v)[comps[0]]
    return np.asarray(v)[list(comps)]


def _differs(a, b) -> bool:
    if isinstance(a, (int, np.integer)):
        return int(a) != int(b)
    return not np.array_equal(np.asarray(a, np.float32).view(np.uint32),
                              np.asarray(b, np.float32).view(np.uint32))


def _label(trace, name, comps) -> str:
    if comps is None:
        return name
    return name + "." + "".join(trace.letters[c] for c in comps)


def _span(lines) -> str:
    if not lines:
        return ""
    return f"{lines[0]}..{lines[-1]}"


# fmt_scalar is part of the debugger's public text format
__all__ += ["fmt_scalar"]
