"""Traces of one lane (a vertex or a fragment) through a program, for the debugger.

A trace is recorded once, by the same interpreter functions the engines use
(:meth:`VertexProgram.trace`, ``TextureShader.run(record=True)``,
``RegisterCombiners.run(record=True)``, and the ATI fragment shader's
:func:`~gpuemu.afs.interpreter.run_pass_interpreter` one instruction pair at a time), and then
stepped through in both directions by :class:`~gpuemu.debugger.monitor.Monitor`.

A :class:`Trace` is a list of :class:`Step` objects and the register file before every step
(``states[k]`` is before step ``k``, ``states[len(steps)]`` the end). Registers are
``(4,)`` float32 vectors (``A0.x`` an int), named as the program text names them:
``R3``, ``o[TEX0]``, ``v[OPOS]``, ``c[12]``, ``A0.x`` (vertex programs); ``tex0``, ``col0``,
``spare0``, ``out`` (texture shader and register combiners); ``r0``..``r5``, ``c0``..``c7``,
``color0``, ``color1``, ``t0``.. (ATI fragment shader).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Change", "Step", "Trace", "fmt_value", "vertex_trace", "fragment_trace",
           "resolve_register"]

_COMP = {"x": 0, "y": 1, "z": 2, "w": 3, "r": 0, "g": 1, "b": 2, "a": 3}


def fmt_scalar(x) -> str:
    """A float32 as the shortest text that reads back to the same float32 (stable)."""
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    x = np.float32(x)
    if np.isnan(x):
        return "nan"
    if np.isinf(x):
        return "inf" if x > 0 else "-inf"
    if x == 0:
        return "-0" if np.signbit(x) else "0"
    s = np.format_float_positional(x, unique=True, trim="-") if 1e-4 <= abs(x) < 1e7 else \
        np.format_float_scientific(x, unique=True, trim="-")
    return s


def json_number(x):
    """A float32 for JSON: the number that prints as its shortest text; NaN and the
    infinities (which JSON lacks) as the strings ``"nan"``, ``"inf"``, ``"-inf"``."""
    t = fmt_scalar(x)
    return t if t in ("nan", "inf", "-inf") else (float(t) if t != "-0" else -0.0)


def fmt_value(v) -> str:
    """``(x, y, z, w)`` of a register, an int for ``A0.x``."""
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    v = np.asarray(v)
    if v.ndim == 0 or v.size == 1:
        return fmt_scalar(v.reshape(-1)[0])
    return "(" + ", ".join(fmt_scalar(x) for x in v) + ")"


@dataclass(frozen=True)
class Change:
    """One register an instruction changed: its value before and after."""

    name: str
    before: object
    after: object


@dataclass
class Step:
    """One instruction (or stage, or instruction pair) executed on the lane.

    Attributes
    ----------
    index : int
    part : str
        ``"vp"``, ``"ts"``, ``"rc"`` or ``"afs"``: which program of the configuration.
    lines : tuple of (str, int)
        (file name, line) of the source the step comes from (empty if unknown).
    text : str
        The instruction in canonical form.
    source : str
        The source line as written ("" if unknown).
    changes : tuple of Change
    reads : tuple of (str, value)
        Registers read, as written in the source, with their values (before swizzles).
    details : tuple of (str, value)
        Intermediate values (texture coordinates, texels, dot products, final-combiner
        variables).
    events : tuple of str
        Human-readable events (``"NaN produced in R5"``, ``"fragment killed"``, ...).
    flags : frozenset of str
        ``"nan"``, ``"inf"``, ``"kill"``, ``"oor"`` (out-of-range relative read),
        ``"nancoord"`` (a texture lookup at a NaN coordinate).
    point : tuple
        The program point (``("vp", 12)``, ``("ts", 3)``, ``("rc", "stage", 0)``,
        ``("afs", 1, "pair", 2)``, ...): the same in every lane's trace, where the step
        numbers may differ (a combiner register load that changes nothing is left out).
    """

    index: int
    part: str
    lines: tuple
    text: str
    source: str = ""
    changes: tuple = ()
    reads: tuple = ()
    details: tuple = ()
    events: tuple = ()
    flags: frozenset = frozenset()
    point: tuple = ()


@dataclass
class Trace:
    """A recorded run of one lane.

    Attributes
    ----------
    kind : str
        Program kind (``"vp"``, ``"vsp"``, ``"ts"``, ``"rc"``, ``"afs"``, ``"ts+rc"``).
    lane, lanes : int
        The lane traced and how many the inputs have.
    steps : list of Step
    states : list of dict
        ``states[k]``: register name -> value before step ``k`` (``len(steps) + 1`` entries).
    shown : tuple of str
        Registers ``regs`` prints, in order.
    outputs : dict
        The program's results on this lane (name -> value).
    notes : list of str
        Facts about the run worth printing at the start (defaults used, precision, ...).
    aliases : dict str -> str
        Other names of registers (an ARB fragment program's ATTRIB/ALIAS names, bindings,
        the canonical form's ``a0``, ``p1``, ``t2``) -> the name in :attr:`states`.
    """

    kind: str
    lane: int
    lanes: int
    steps: list
    states: list
    shown: tuple
    outputs: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    aliases: dict = field(default_factory=dict)

    @property
    def letters(self) -> str:
        """Component letters of this program's registers (``xyzw`` or ``rgba``)."""
        return "xyzw" if self.kind in ("vp", "vsp", "arbfp") else "rgba"

    def to_json(self) -> dict:
        """The whole trace as JSON-ready data (floats as their shortest decimal text)."""
        def val(v):
            if isinstance(v, (int, np.integer)):
                return int(v)
            a = np.asarray(v, np.float32)
            return [json_number(x) for x in a.reshape(-1)]
        return {
            "kind": self.kind, "lane": self.lane, "lanes": self.lanes, "notes": self.notes,
            "initial": {k: val(self.states[0][k]) for k in self.shown},
            "steps": [{
                "index": s.index, "part": s.part, "lines": [list(x) for x in s.lines],
                "text": s.text, "source": s.source,
                "changes": [{"register": c.name, "before": val(c.before), "after": val(c.after)}
                            for c in s.changes],
                "reads": [[name, val(v)] for name, v in s.reads],
                "details": [[name, val(v)] for name, v in s.details],
                "events": list(s.events), "flags": sorted(s.flags),
                "point": list(s.point)} for s in self.steps],
            "outputs": {k: val(v) for k, v in self.outputs.items()},
        }


def _states(initial: dict, steps: list) -> list:
    states = [dict(initial)]
    cur = dict(initial)
    for s in steps:
        for c in s.changes:
            cur[c.name] = c.after
        states.append(dict(cur))
    return states


def _changed(a, b) -> bool:
    a = np.asarray(a)
    b = np.asarray(b)
    if a.shape != b.shape:
        return True
    if a.dtype.kind == "f":
        return not np.array_equal(a.astype(np.float32).view(np.uint32),
                                  b.astype(np.float32).view(np.uint32))
    return not np.array_equal(a, b)


def _nan_inf_events(name, before, after, comps=range(4)):
    events, flags = [], set()
    b = np.asarray(before, np.float32)
    a = np.asarray(after, np.float32)
    for c in comps:
        if np.isnan(a[c]) and not np.isnan(b[c]):
            flags.add("nan")
        if np.isinf(a[c]) and not np.isinf(b[c]):
            flags.add("inf")
    if "nan" in flags:
        events.append(f"NaN produced in {name}")
    if "inf" in flags:
        events.append(f"Inf produced in {name}")
    return events, flags


def _where(loaded, key, pos):
    if pos is None:
        return (), ""
    loc = loaded.locate(key, pos.line)
    if loc is None:
        return (), ""
    f, line = loc
    text = f.lines[line - 1].strip() if 1 <= line <= len(f.lines) else ""
    return ((f.name, line),), text


# ------------------------------------------------------------------ vertex programs

def vertex_trace(loaded, inputs: dict, params, lane: int, n: int, *,
                 rounding: str = "nearest") -> Trace:
    """Trace one vertex (or the one run of a ``!!VSP1.0`` program).

    Parameters
    ----------
    loaded : LoadedProgram
    inputs : dict int -> (N, 4)
        Attributes by index (``v0`` of a VSP1.0 program is index 0).
    params : float (96, 4)
    lane : int
    n : int
    """
    from ..vp import ir
    from ..vp.formatter import format_instruction
    from ..vp.program import prepare_attribs, prepare_params

    prog = loaded.objects["vp"]
    p32 = prepare_params(params)
    state_prog = prog.program.is_state_program
    if state_prog:
        v0 = inputs[0][lane] if 0 in inputs else np.zeros(4)
        records = prog.trace(None, p32, v0=v0, rounding=rounding)
        attribs = {0: np.asarray(v0, np.float32)[None]}
    else:
        attribs, _ = prepare_attribs(inputs)
        records = prog.trace(inputs, p32, lane=lane, rounding=rounding)
    initial = {}
    for i in range(ir.NUM_TEMPS):
        initial[f"R{i}"] = np.zeros(4, np.float32)
    initial["A0.x"] = 0
    for j, name in enumerate(ir.OUTPUT_NAMES):
        initial[f"o[{name}]"] = np.array([0, 0, 0, 1], np.float32)
    for i in range(ir.NUM_ATTRIBS):
        a = attribs.get(i)
        vname = f"v[{ir.ATTRIB_NAMES.get(i, i)}]"
        initial[vname] = (np.asarray(a[0 if state_prog else lane], np.float32) if a is not None
                          else np.array([0, 0, 0, 1], np.float32))
    for k in range(ir.NUM_PARAMS):
        initial[f"c[{k}]"] = p32[k].astype(np.float32)
    steps = []
    for r in records:
        ins = r.instruction
        lines, src = _where(loaded, "vp", ins.pos)
        events, flags = [], set()
        if r.destination != "A0.x":
            comps = ["xyzw".index(ch) for ch in ins.dst.mask]
            ev, fl = _nan_inf_events(r.destination, r.before, r.after, comps)
            events += ev
            flags |= fl
        if r.out_of_range:
            flags.add("oor")
            events.append(f"out-of-range relative read: A0.x + offset = {r.relative_index} is "
                          f"outside c[0..95] and reads (0, 0, 0, 0)")
        before = r.before if isinstance(r.before, int) else np.asarray(r.before, np.float32)
        after = r.after if isinstance(r.after, int) else np.asarray(r.after, np.float32)
        steps.append(Step(r.step, "vp", lines, format_instruction(ins, prog.kind), src,
                          (Change(r.destination, before, after),),
                          tuple((name, v) for name, v in r.reads), (), tuple(events),
                          frozenset(flags), ("vp", r.step)))
    states = _states(initial, steps)
    # The registers each instruction read, from the state before it (relative reads through
    # A0.x as it was then; outside c[0..95] they read (0, 0, 0, 0), VP 2.14.1.3).
    for k, st in enumerate(steps):
        reads = []
        for src in records[k].instruction.srcs:
            if src.file == "v":
                name = f"v[{ir.ATTRIB_NAMES.get(src.index, src.index)}]"
                reads.append((name, states[k][name]))
            elif src.file == "R":
                reads.append((f"R{src.index}", states[k][f"R{src.index}"]))
            elif not src.relative:
                reads.append((f"c[{src.index}]", states[k][f"c[{src.index}]"]))
            else:
                off = src.index
                idx = int(states[k]["A0.x"]) + off
                label = "c[A0.x]" if off == 0 else (f"c[A0.x+{off}]" if off > 0 else
                                                    f"c[A0.x-{-off}]")
                val = states[k][f"c[{idx}]"] if 0 <= idx < ir.NUM_PARAMS else \
                    np.zeros(4, np.float32)
                reads.append((f"{label} = c[{idx}]" if 0 <= idx < ir.NUM_PARAMS else
                              f"{label} (index {idx}, out of range)", val))
        st.reads = tuple(reads)
    written = [f"o[{ir.OUTPUT_NAMES[i.dst.index]}]" for i in prog.program.instructions
               if i.dst.file == "o"]
    temps = sorted({f"R{i.dst.index}" for i in prog.program.instructions if i.dst.file == "R"},
                   key=lambda s: int(s[1:]))
    shown = []
    if state_prog:
        shown += ["v[OPOS]"]
    else:
        shown += [f"v[{ir.ATTRIB_NAMES.get(i, i)}]" for i in sorted(prog.used_attribs)]
    shown += temps
    if any(i.opcode == "ARL" for i in prog.program.instructions):
        shown.append("A0.x")
    shown += list(dict.fromkeys(sorted(set(written), key=lambda s: ir.OUTPUT_INDEX[s[2:-1]])))
    if state_prog:
        shown += [f"c[{k}]" for k in sorted(prog.written_params)]
        outputs = {f"c[{k}]": states[-1][f"c[{k}]"] for k in sorted(prog.written_params)}
    else:
        outs = set(written) | {"o[HPOS]"}
        outputs = {k: states[-1][k] for k in sorted(outs, key=lambda s: ir.OUTPUT_INDEX[s[2:-1]])}
    return Trace("vsp" if state_prog else "vp", lane, n, steps, states, tuple(shown), outputs)


# ------------------------------------------------------------------ fragment configurations

def _lane_rows(d: dict, lane: int) -> dict:
    return {k: np.asarray(v, np.float32)[lane:lane + 1] for k, v in d.items()}


def _ts_steps(loaded, ts, fin, textures, lane, steps, initial):
    """Texture shader stages of one fragment; returns (rgba by unit, keep, new depth)."""
    from ..ts import ops as tsops

    tc = _lane_rows(fin["texcoords"], lane)
    lods = {u: np.asarray(v, np.float32)[lane:lane + 1] for u, v in fin["lods"].items()}
    units = len(ts.program.stages)
    for u in range(units):
        if u not in tc:
            tc[u] = np.array([[0, 0, 0, 1]], np.float32)
    for u in range(units):
        initial.setdefault(f"t{u}", tc[u][0].copy())
        initial.setdefault(f"tex{u}", np.zeros(4, np.float32))
    infos = ts.analyse(textures)
    from ..ts import ir as tsir
    from .sources import UsageError

    for u, st in enumerate(ts.program.stages):
        if st.operation in tsir.FETCH_TARGET and textures.get(u) is None:
            raise UsageError(f"texture unit {u} ({st.operation}) has no texture: give one with "
                             f"--texture {u}=SPEC (e.g. {u}=min or {u}=table.npz)")
    res = ts.run(tc, textures, engine="numpy", lods=lods, record=True,
                 depth=np.zeros(1, np.float32))
    kill_done = False
    for u, st in enumerate(ts.program.stages):
        if st.operation == "NONE":
            continue
        lines, src = _where(loaded, "ts", st.pos)
        details = []
        tr = (res.trace or {}).get(u, {})
        for key in ("dot_input", "dot", "coords", "texel", "scale", "depth"):
            if key in tr:
                v = np.asarray(tr[key])[0]
                details.append((key, v))
        if not infos[u].consistent:
            details.append(("consistent", 0))
        changes, events, flags = [], [], set()
        if u in res.rgba:
            after = np.asarray(res.rgba[u][0], np.float32)
            before = initial[f"tex{u}"]
            if _changed(before, after):
                changes.append(Change(f"tex{u}", before, after))
                ev, fl = _nan_inf_events(f"tex{u}", before, after)
                events += ev
                flags |= fl
        if u in res.shader and (u not in res.rgba or _changed(res.shader[u][0], res.rgba[u][0])):
            details.append(("shader result", np.asarray(res.shader[u][0], np.float32)))
        killed_here = False
        if not kill_done and not bool(res.keep[0]):
            if st.operation == "CULL_FRAGMENT":
                s = tc[u][0]
                ok = True
                for x, mode in zip(s, st.cull_modes):
                    x = np.asarray([x], np.float32)
                    ok &= bool((tsops.cull_less(x) if mode == "LESS" else tsops.cull_gequal(x))[0])
                killed_here = not ok
            elif st.operation == "DOT_PRODUCT_DEPTH_REPLACE":
                killed_here = True
        if killed_here:
            kill_done = True
            flags.add("kill")
            events.append(f"fragment killed by unit {u} ({st.operation})")
        if "coords" in tr and "texel" in tr:
            _nan_coord_event(np.asarray(tr["coords"])[0], np.asarray(tr["texel"])[0],
                             "str", events, flags)
        text = f"unit {u}: {st.operation}"
        steps.append(Step(len(steps), "ts", lines, text, src, tuple(changes), (),
                          tuple(details), tuple(events), frozenset(flags), ("ts", u)))
    rgba = {u: np.asarray(v, np.float32) for u, v in res.rgba.items()}
    return rgba, res.keep, res.depth


def _nan_coord_event(coords, texel, letters, events, flags) -> None:
    """Flag a texture lookup at a NaN coordinate (the filter then reads what the sampler
    makes of NaN, not a NaN: nothing else would show it)."""
    bad = [letters[c] for c in range(min(len(letters), len(coords))) if np.isnan(coords[c])]
    if bad:
        flags.add("nancoord")
        events.append(f"NaN texture coordinate ({', '.join(bad)} of {fmt_value(coords)}): the "
                      f"lookup reads {fmt_value(texel)}")


def _final_pos(loaded):
    """Where the final combiner's text starts (the first ``out.``/``final_product``
    statement), for programs whose IR carries no position for it."""
    from ..diagnostics import SourcePos

    fi = loaded.line_map["rc"](1)[0] if "rc" in loaded.line_map else None
    if fi is None:
        return None
    for ln, text in enumerate(loaded.files[fi].lines, start=1):
        t = text.split("#", 1)[0].strip()
        if t.startswith(("out.", "final_product", "color_sum")):
            return SourcePos(ln, 1)
    return None


def _rc_steps(loaded, rc, regs_in: dict, precision, const_over, steps, initial, outputs):
    from ..rc import formatter as rcfmt

    hardware = precision == "hardware"
    stc, fin = rc.constants(const_over)
    if hardware:
        from ..rc import ops as rcops
        stc, fin = rcops.quantize9(stc), rcops.quantize9(fin)
    loaded_regs = rc.load_registers(regs_in, hardware)     # the same register load the engines do
    cur = dict(initial)
    for st in steps:
        for c in st.changes:
            cur[c.name] = c.after
    load_changes = []
    for k, v in loaded_regs.items():
        if k == "zero":
            continue
        val = np.asarray(v[:, 0], np.float32)
        prev = cur.get(k)
        if prev is None:
            initial[k] = val
        elif _changed(prev, val):
            load_changes.append(Change(k, prev, val))
    if load_changes:
        steps.append(Step(len(steps), "rc", (), "combiner register load (clamp to [-1, 1]"
                          + (", 9-bit" if hardware else "") + ")", "", tuple(load_changes),
                          point=("rc", "load")))
    out, trace = rc.run(regs_in, precision=precision, engine="numpy", record=True,
                        constants=const_over)
    prev = {k: np.asarray(v[:, 0], np.float32) for k, v in loaded_regs.items()}
    for entry in trace:
        if entry["stage"] == "final":
            f = rc.program.final
            lines, src = _where(loaded, "rc", f.pos or _final_pos(loaded))
            vals = entry["variables"]
            details = [(k, np.asarray(vals[k][0], np.float32)) for k in "abcdefg"]
            changes = []
            for k in ("final_product", "color_sum"):
                if k in vals:
                    v = np.asarray(vals[k][0], np.float32)
                    initial.setdefault(k, np.zeros(4, np.float32))
                    changes.append(Change(k, initial[k], v))
            o = np.asarray(vals["out"][0], np.float32)
            initial.setdefault("out", np.zeros(4, np.float32))
            changes.append(Change("out", initial["out"], o))
            ev, fl = _nan_inf_events("out", initial["out"], o)
            steps.append(Step(len(steps), "rc", lines, "final combiner: out.rgb = A*B + (1-A)*C "
                              "+ D, out.a = G", src, tuple(changes), (), tuple(details),
                              tuple(ev), frozenset(fl), ("rc", "final")))
            continue
        s = entry["stage"]
        stage = rc.program.stages[s]
        lines, src = _where(loaded, "rc", stage.pos)
        changes, events, flags = [], [], set()
        for k, v in entry["registers"].items():
            if k in ("const0", "const1"):
                continue
            val = np.asarray(v[0], np.float32)
            if k in prev and _changed(prev[k], val):
                changes.append(Change(k, prev[k], val))
                ev, fl = _nan_inf_events(k, prev[k], val)
                events += ev
                flags |= fl
            prev[k] = val
        try:
            desc = " ".join(x.strip() for x in rcfmt.format_portion(stage.rgb, False, "")
                            + rcfmt.format_portion(stage.alpha, True, "")
                            if not x.strip().startswith("discard")) or "(writes nothing)"
        except Exception:  # pragma: no cover - formatter internals changed
            desc = ""
        details = [("const0", np.asarray(stc[s, 0], np.float32)),
                   ("const1", np.asarray(stc[s, 1], np.float32))]
        steps.append(Step(len(steps), "rc", lines, f"general combiner {s}: {desc}", src,
                          tuple(changes), (), tuple(details), tuple(events), frozenset(flags),
                          ("rc", "stage", s)))
    outputs["out"] = np.asarray(out[0], np.float32)


def _afs_steps(loaded, afs, fin, textures, prm, precision, cnd0, lane, steps, initial, outputs):
    from ..afs import formatter as afsfmt
    from ..afs import ir as air
    from ..afs import ops as aops
    from ..afs.interpreter import run_pass_interpreter
    from ..afs.program import route_coordinates
    from .sources import UsageError

    hardware = precision == "hardware"
    q = aops.quantize12 if hardware else (lambda x: x)
    consts = afs.constant_values(prm.get("constants"), prm.get("env"), prm.get("local"))
    if hardware:
        consts = q(consts)
    col = np.zeros((2, 4, 1), np.float32)
    for k in (0, 1):
        if k in fin["colors"]:
            col[k] = q(np.asarray(fin["colors"][k][lane:lane + 1], np.float32).T)
    tc = {u: np.ascontiguousarray(np.asarray(v[lane:lane + 1], np.float32).T)
          for u, v in fin["texcoords"].items()}
    for k in range(air.NUM_CONSTANTS):
        initial[f"c{k}"] = consts[k].copy()
    initial["color0"], initial["color1"] = col[0, :, 0].copy(), col[1, :, 0].copy()
    for u, v in tc.items():
        initial[f"t{u}"] = v[:, 0].copy()
    regs = np.zeros((air.NUM_REGISTERS, 4, 1), np.float32)
    for i in range(air.NUM_REGISTERS):
        initial[f"r{i}"] = np.zeros(4, np.float32)
    cur = {f"r{i}": regs[i, :, 0].copy() for i in range(air.NUM_REGISTERS)}

    def diff(new, part_lines, text, src, point, details=(), extra_events=(), extra_flags=()):
        changes, events, flags = [], list(extra_events), set(extra_flags)
        for i in range(air.NUM_REGISTERS):
            v = new[i, :, 0].copy()
            if _changed(cur[f"r{i}"], v):
                changes.append(Change(f"r{i}", cur[f"r{i}"], v))
                ev, fl = _nan_inf_events(f"r{i}", cur[f"r{i}"], v)
                events += ev
                flags |= fl
                cur[f"r{i}"] = v
        steps.append(Step(len(steps), "afs", part_lines, text, src, tuple(changes), (),
                          tuple(details), tuple(events), frozenset(flags), point))

    for pi, p in enumerate(afs.program.passes):
        new = np.zeros_like(regs)
        routed = []
        for r in p.routes:
            if r.src_kind == "t":
                if r.src not in tc:
                    raise UsageError(f"{r.op} r{r.dst}, t{r.src}.{r.swizzle} reads texture "
                                     f"coordinate set {r.src}, which the inputs do not give "
                                     f"(tex{r.src})")
                v = route_coordinates(tc[r.src], r.swizzle)
            else:
                v = route_coordinates(regs[r.src], r.swizzle)
            details = [("coords", v[:, 0].copy())]
            events, flags = [], set()
            if r.op == "SampleMap":
                if textures.get(r.dst) is None:
                    raise UsageError(f"SampleMap r{r.dst} samples texture unit {r.dst}, which has "
                                     f"no texture: give one with --texture {r.dst}=SPEC")
                coords = v[:, 0].copy()
                v = afs.sample_route(textures, r, v)
                details.append(("texel (texenv RGBA)", v[:, 0].copy()))
                dims = int(getattr(textures[r.dst], "dims", 3) or 3)
                _nan_coord_event(coords, v[:, 0], "str"[:dims], events, flags)
            new[r.dst] = q(aops.range_clamp(v))
            routed.append((r, details, events, flags))
        # At a pass boundary every register the routing does not write starts at 0 (undefined
        # in the spec; Mesa's choice, as the engines); the first route shows that reset.
        stepped = np.zeros_like(regs)
        for k, (r, details, events, flags) in enumerate(routed):
            lines, src = _where(loaded, "afs", r.pos)
            stepped = stepped.copy()
            stepped[r.dst] = new[r.dst]
            src_txt = f"t{r.src}" if r.src_kind == "t" else f"r{r.src}"
            note = (f"pass {pi + 1} begins: registers its routing does not write are undefined "
                    f"(0 here, as in the engines)",) if pi > 0 and k == 0 else ()
            diff(stepped, lines, f"{r.op} r{r.dst}, {src_txt}.{r.swizzle}", src,
                 ("afs", pi, "route", k), details, tuple(events) + note, flags)
        if not routed and pi > 0:
            diff(np.zeros_like(regs), (), f"pass {pi + 1} starts (registers are 0)", "",
                 ("afs", pi, "start"))
        regs = new
        for k, pair in enumerate(p.pairs):
            op = pair.color or pair.alpha
            lines = []
            srcs = []
            for o in (pair.color, pair.alpha):
                if o is not None:
                    ln, s = _where(loaded, "afs", o.pos)
                    for x in ln:
                        if x not in lines:
                            lines.append(x)
                            srcs.append(s)
            try:
                text = " ".join(x.strip() for x in afsfmt.format_pair(pair)).rstrip(";")
            except Exception:  # pragma: no cover
                text = op.op
            regs = run_pass_interpreter(air.Pass((), (pair,)), None, regs, consts, col,
                                        hardware, cnd0)
            diff(regs, tuple(lines), text, " | ".join(srcs), ("afs", pi, "pair", k))
    outputs["r0"] = regs[0, :, 0].copy()


def arbfp_inputs(fin: dict) -> dict:
    """The debugger's fragment inputs as ARB fragment program attribute keys."""
    out = {f"texcoord[{u}]": v for u, v in fin["texcoords"].items()}
    for k, name in ((0, "color.primary"), (1, "color.secondary")):
        if k in fin["colors"]:
            out[name] = fin["colors"][k]
    if fin.get("fog") is not None:
        out["fogcoord"] = fin["fog"][:, :1]
    if fin.get("position") is not None:
        out["position"] = fin["position"]
    return out


@dataclass(frozen=True)
class ArbfpNames:
    """What an ARB fragment program calls its registers, for the debugger.

    Attributes
    ----------
    temps : tuple of str
        The TEMP name of each temporary (``t<i>`` where the text is not at hand).
    params : tuple of str
        Each parameter vector's PARAM name (``name`` or ``name[k]`` for array entries), else its
        binding (``program.env[6]``, ``{0.5, 0.5, 0.5, 0.5}``).
    attribs : tuple of str
        The attribute bindings (``fragment.position``).
    aliases : dict str -> str
        Every other name that means one of these registers: the program's ATTRIB, OUTPUT and
        ALIAS names, the bindings, and the canonical form's generated ``a<i>``, ``p<i>``,
        ``t<i>`` (where the program does not use those names itself).
    """

    temps: tuple
    params: tuple
    attribs: tuple
    aliases: dict


def arbfp_names(program) -> ArbfpNames:
    """The register names of ``program`` (an :class:`gpuemu.arbfp.ir.Program`), read from its
    declarations (the assembler's own symbol table, built again from ``program.text``)."""
    from ..arbfp import ir as air

    temps = [f"t{i}" for i in range(program.num_temps)]
    params = [p.text() for p in program.params]
    attribs = list(program.attribs)
    declared = {}
    try:
        from ..arbfp.lexer import tokenize
        from ..arbfp.parser import DEFAULT_LIMITS, _Parser
        from ..diagnostics import DiagnosticSink

        sink = DiagnosticSink(program.text, program.source)
        p = _Parser(tokenize(program.text, sink), sink, DEFAULT_LIMITS)
        p.program()
        if (p.num_temps, tuple(p.attribs), tuple(p.params)) == \
                (program.num_temps, program.attribs, program.params):
            declared = dict(p.names)
    except Exception:  # noqa: BLE001 - no text, or an assembler change: generated names only
        declared = {}
    aliases = {}
    first = {}
    for name, sym in declared.items():       # declaration order; ALIAS shares the symbol
        key = (sym.kind, sym.value if not isinstance(sym.value, list) else tuple(sym.value))
        if key in first:
            aliases[name] = first[key]
            continue
        if sym.kind == "temp":
            temps[sym.value] = name
            first[key] = name
        elif sym.kind == "param":
            if params[sym.value] == program.params[sym.value].text():
                params[sym.value] = name
                first[key] = name
            else:
                aliases[name] = params[sym.value]
        elif sym.kind == "array":
            for k, idx in enumerate(sym.value):
                if params[idx] == program.params[idx].text():
                    params[idx] = f"{name}[{k}]"
                else:
                    aliases[f"{name}[{k}]"] = params[idx]
            first[key] = name
        elif sym.kind == "attrib":
            aliases[name] = attribs[sym.value]
            first[key] = attribs[sym.value]
        elif sym.kind == "output":
            aliases[name] = air.OUTPUT_NAMES[sym.value]
            first[key] = air.OUTPUT_NAMES[sym.value]
    # array names alone (``print arr`` is not one register), then the other spellings
    for name, sym in declared.items():
        if name in aliases and sym.kind == "array":
            del aliases[name]
    own = set(temps) | set(params) | set(attribs) | set(aliases) | set(air.OUTPUT_NAMES)
    for i, p in enumerate(program.params):
        if p.text() not in own:
            aliases[p.text()] = params[i]
    for prefix, names in (("t", temps), ("p", params), ("a", attribs)):
        for i, name in enumerate(names):
            if f"{prefix}{i}" not in own:
                aliases[f"{prefix}{i}"] = name
    return ArbfpNames(tuple(temps), tuple(params), tuple(attribs), aliases)


_XYZW = "xyzw"


def _arbfp_operand(s, names: ArbfpNames, scalar: bool) -> str:
    from ..arbfp import ir as air

    base = {"temp": names.temps, "param": names.params, "attrib": names.attribs}[s.file][s.index]
    sw = s.swizzle
    if sw == air.IDENTITY_SWIZZLE:
        suffix = ".x" if scalar else ""
    elif len(set(sw)) == 1:
        suffix = "." + _XYZW[sw[0]]
    else:
        suffix = "." + "".join(_XYZW[c] for c in sw)
    return ("-" if s.negate else "") + base + suffix


def arbfp_text(ins, names: ArbfpNames) -> str:
    """One instruction in canonical form with the program's own register names."""
    from ..arbfp import ir as air

    op = ins.opcode + ("_SAT" if ins.saturate else "")
    if ins.opcode == "KIL":
        return f"KIL {_arbfp_operand(ins.srcs[0], names, False)}"
    d = ins.dst
    dst = (names.temps[d.index] if d.file == "temp" else air.OUTPUT_NAMES[d.index]) + \
        ("" if d.mask == "xyzw" else "." + d.mask)
    if ins.opcode == "SWZ":
        comps = []
        for sel, neg in ins.ext_swizzle:
            c = "0" if sel == air.SWZ_ZERO else ("1" if sel == air.SWZ_ONE else _XYZW[sel])
            comps.append(("-" if neg else "") + c)
        s0 = ins.srcs[0]
        base = {"temp": names.temps, "param": names.params,
                "attrib": names.attribs}[s0.file][s0.index]
        return f"{op} {dst}, {base}, {','.join(comps)}"
    scalar = ins.opcode in air.SCALAR_OPCODES or ins.opcode == "POW"
    parts = [dst] + [_arbfp_operand(s, names, scalar) for s in ins.srcs]
    if ins.unit is not None:
        parts += [f"texture[{ins.unit}]", ins.target]
    return f"{op} " + ", ".join(parts)


#: Coordinate components a lookup reads, by target (TXP also divides by q, TXB adds w as the
#: bias), after the source swizzle.
_TARGET_COORDS = {"1D": (0,), "2D": (0, 1), "RECT": (0, 1), "3D": (0, 1, 2), "CUBE": (0, 1, 2)}


def _arbfp_steps(loaded, fin, prm, textures, lane, steps, initial, outputs):
    from ..arbfp import ir as air
    from ..arbfp.program import prepare_inputs, resolve_params

    fp = loaded.objects["arbfp"]
    prog = fp.program
    names = arbfp_names(prog)
    inputs = arbfp_inputs(fin)
    lods = {u: np.asarray(v, np.float32) for u, v in fin["lods"].items()}
    records = fp.trace(inputs, textures, lane=lane, env=prm.get("env"), local=prm.get("local"),
                       lods=lods, n=fin["n"])
    attribs, _ = prepare_inputs(prog, inputs, fin["n"])
    for name, a in zip(prog.attribs, attribs):
        initial[name] = np.asarray(a[lane], np.float32)
    params = resolve_params(prog, prm.get("env"), prm.get("local"), None, fp.limits)
    for name, v in zip(names.params, params):
        initial[name] = np.asarray(v, np.float32)
    for name in names.temps:
        initial[name] = np.zeros(4, np.float32)
    for name in air.OUTPUT_NAMES:
        initial[name] = np.zeros(4, np.float32)
    killed = False
    cur = dict(initial)
    for r in records:
        ins = r.instruction
        lines, src = _where(loaded, "arbfp", ins.pos)
        changes, events, flags = [], [], set()
        dest = ""
        if ins.dst is not None:
            dest = names.temps[ins.dst.index] if ins.dst.file == "temp" else \
                air.OUTPUT_NAMES[ins.dst.index]
            before = np.asarray(cur[dest], np.float32)
            after = np.asarray(r.after, np.float32)
            changes.append(Change(dest, before, after))
        reads = []
        for s_ in ins.srcs:
            key = {"temp": names.temps, "param": names.params,
                   "attrib": names.attribs}[s_.file][s_.index]
            reads.append((key, np.asarray(cur[key], np.float32)))
        if ins.unit is not None:
            coords = reads[0][1][list(ins.srcs[0].swizzle)]
            comps = _TARGET_COORDS[ins.target] + ((3,) if ins.opcode in ("TXP", "TXB") else ())
            bad = [_XYZW[c] for c in comps if np.isnan(coords[c])]
            if bad:
                flags.add("nancoord")
                events.append(f"NaN texture coordinate ({', '.join(bad)} of "
                              f"{fmt_value(coords)}): the lookup reads {fmt_value(r.after)}")
        if dest:
            cur[dest] = np.asarray(r.after, np.float32)
        if r.nan_produced:
            flags.add("nan")
            events.append(f"NaN produced in {dest}")
        if r.inf_produced:
            flags.add("inf")
            events.append(f"Inf produced in {dest}")
        if r.killed and not killed:
            killed = True
            flags.add("kill")
            events.append("fragment killed (KIL: a component < 0)")
        steps.append(Step(len(steps), "arbfp", lines, arbfp_text(ins, names), src,
                          tuple(changes), tuple(reads), (), tuple(events), frozenset(flags),
                          ("arbfp", r.step)))
    outputs["result.color"] = cur["result.color"]
    if prog.writes_depth:
        outputs["result.depth"] = cur["result.depth"]
    outputs["keep"] = 0 if killed else 1
    return names


def fragment_trace(loaded, fin: dict, prm: dict, textures: dict, lane: int, *,
                   precision: str = "float", cnd0: str = "ge") -> Trace:
    """Trace one fragment through a texture shader, register combiners, both, or an ATI
    fragment shader.

    Parameters
    ----------
    loaded : LoadedProgram
    fin : dict
        From :func:`gpuemu.debugger.inputs.fragment_inputs`.
    prm : dict
        From :func:`gpuemu.debugger.inputs.fragment_params`.
    textures : dict int -> Texture
    lane : int
    precision : {"float", "hardware"}
    cnd0 : {"ge", "gt"}
    """
    n = fin["n"]
    steps, initial, outputs = [], {}, {}
    kind = loaded.kind
    shown = []
    if "ts" in loaded.objects:
        ts = loaded.objects["ts"]
        rgba, keep, depth = _ts_steps(loaded, ts, fin, textures, lane, steps, initial)
        units = len(ts.program.stages)
        shown += [f"t{u}" for u in range(units)] + [f"tex{u}" for u in range(units)]
        for u, v in rgba.items():
            outputs[f"tex{u}"] = v[0]
        outputs["keep"] = int(bool(keep[0]))
    if "rc" in loaded.objects:
        rc = loaded.objects["rc"]
        regs = {}
        for k in (0, 1):
            if k in fin["colors"]:
                regs[f"col{k}"] = np.asarray(fin["colors"][k][lane:lane + 1], np.float32)
        if fin["fog"] is not None:
            regs["fog"] = np.asarray(fin["fog"][lane:lane + 1], np.float32)
        if "ts" in loaded.objects:
            for u, v in rgba.items():
                if u < 4:
                    regs[f"tex{u}"] = v
        else:
            for u, v in fin["texcoords"].items():
                if u < 4:
                    regs[f"tex{u}"] = np.asarray(v[lane:lane + 1], np.float32)
        if not regs:
            regs["col0"] = np.zeros((1, 4), np.float32)
        _rc_steps(loaded, rc, regs, precision, prm or None, steps, initial, outputs)
        for k in ("col0", "col1", "tex0", "tex1", "tex2", "tex3", "fog", "spare0", "spare1"):
            if k not in shown:
                shown.append(k)
        shown += ["final_product", "color_sum", "out"]
    aliases = {}
    if "arbfp" in loaded.objects:
        names = _arbfp_steps(loaded, fin, prm, textures, lane, steps, initial, outputs)
        fp = loaded.objects["arbfp"].program
        shown += list(names.attribs) + list(names.params) + list(names.temps) + ["result.color"]
        if fp.writes_depth:
            shown.append("result.depth")
        aliases = dict(names.aliases)
    if "afs" in loaded.objects:
        _afs_steps(loaded, loaded.objects["afs"], fin, textures, prm, precision, cnd0, lane,
                   steps, initial, outputs)
        shown += [f"r{i}" for i in range(6)]
    for s in steps:
        for c in s.changes:
            initial.setdefault(c.name, c.before)
    shown = [k for k in shown if k in initial]
    states = _states(initial, steps)
    # The results are the registers as they end, the values 'print' shows there (after a
    # texture shader, the combiners' register load converts tex0..tex3: those are shown).
    for k in outputs:
        if k in states[-1]:
            outputs[k] = states[-1][k]
    return Trace(kind, lane, n, steps, states, tuple(shown), outputs, aliases=aliases)


# ------------------------------------------------------------------ names

def resolve_register(trace: Trace, text: str) -> tuple:
    """``"R3.x"``, ``"o[TEX0]"``, ``"A0.x"``, ``"tex0.rgb"``, ``"cell.w"`` -> (register name,
    components or None).

    Raises
    ------
    KeyError
        With a message naming the problem.
    """
    t = text.strip()
    names = trace.states[0]
    key = _canonical(trace, t)
    if key is not None:
        return key, None
    base, comps = t, None
    if "." in t and not t.endswith("]"):
        base, _, suffix = t.rpartition(".")
        sl = suffix.lower()
        if sl == "rgb":
            comps = (0, 1, 2)
        elif sl and all(ch in _COMP for ch in sl) and len(sl) <= 4:
            comps = tuple(_COMP[ch] for ch in sl)
        else:
            raise KeyError(f"bad component suffix {suffix!r} (use x, y, z, w or r, g, b, a)")
    key = _canonical(trace, base)
    if key is None:
        raise KeyError(f"no register {base!r} in this program (try 'regs')")
    if comps is not None and isinstance(names[key], (int, np.integer)):
        raise KeyError(f"{key} has no components")
    return key, comps


def _canonical(trace, base):
    """The name in ``trace.states`` of register ``base`` (as the user may write it), or None."""
    names = trace.states[0]
    if base in names:
        return base
    if base in trace.aliases:
        return trace.aliases[base]
    if trace.kind in ("vp", "vsp"):
        from ..vp import ir

        u = base.upper().replace(" ", "")
        if u in ("A0.X", "A0") and "A0.x" in names:
            return "A0.x"
        if u in names:
            return u
        if u.startswith("V[") and u.endswith("]"):
            inner = u[2:-1]
            if inner.isdigit():
                i = int(inner)
                name = f"v[{ir.ATTRIB_NAMES.get(i, i)}]"
                return name if name in names else None
            return f"v[{inner}]" if f"v[{inner}]" in names else None
        if u.startswith("O[") and u.endswith("]"):
            name = f"o[{u[2:-1]}]"
            return name if name in names else None
        if u.startswith("C[") and u.endswith("]"):
            name = f"c[{u[2:-1]}]"
            return name if name in names else None
        return None
    if trace.kind == "arbfp":
        return None              # the program's names are case-sensitive (ARBfp 3.11.2)
    low = base.lower()
    return low if low in names else None
