"""Vectorised NumPy executor of NV_vertex_program / VSP1.0 IR (the ``"numpy"`` engine).

Mesa style: every register is channel-major, shape ``(4, n)`` float32 (one row per component,
one column per lane, i.e. per vertex). :func:`fetch` applies swizzle and negation, the
operation (its entry of :data:`gpuemu.vp.semantics.TABLE`, evaluated on arrays) computes
temporaries, and :func:`step` stores the masked components, so ``MUL R0, R0, R0.yzxw`` reads
the old R0 (FAITHFULNESS 9-10).

The same :func:`step` runs one instruction for :func:`run` (all lanes, in chunks that stay in
cache) and for the tracer of :meth:`gpuemu.vp.VertexProgram.trace`.

:func:`liveness` is the dataflow analysis that both engines use for dead-code elimination:
an instruction whose written components reach no consumed output is skipped. Skipping it
cannot change a consumed output (instructions have no side effects besides their
destination), so the consumed outputs are identical with and without elimination.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import ir, semantics

__all__ = [
    "COMPONENTWISE", "liveness", "source_components", "State", "new_state", "fetch", "step",
    "run", "execute_state_program", "CHUNK",
]

CHUNK = 16384          # lanes per pass: (4, CHUNK) float32 rows stay in L2 cache


def _sources_of(term) -> set:
    found: set = set()
    semantics._refs(term, found)
    return found


#: Opcodes whose result component c reads only component c of each source.
COMPONENTWISE = frozenset(
    op for op, d in semantics.TABLE.items()
    if all(t is not None and all(r.comp == c for r in _sources_of(t)) for c, t in enumerate(d.results)))
_XYZW = "xyzw"


def source_components(opcode: str, k: int, result: frozenset) -> frozenset:
    """Logical components (after swizzle, 0..3) of source ``k`` that the operation reads to
    produce the ``result`` components (0..3) of its destination (from the semantics table)."""
    return semantics.source_components(opcode, k, result)


def liveness(program: ir.Program, consumed_outputs) -> tuple:
    """Components each instruction must compute so that the consumed outputs are exact.

    Parameters
    ----------
    program : ir.Program
    consumed_outputs : iterable of int
        Output register indices (into ``ir.OUTPUT_NAMES``) the caller reads. Ignored for
        VSP1.0, where every ``c[]`` write is consumed.

    Returns
    -------
    tuple of frozenset
        For each instruction, the destination components (0..3) to compute; an empty set means
        the instruction is dead and is skipped.
    """
    consumed = frozenset(consumed_outputs)
    live_r = [set() for _ in range(ir.NUM_TEMPS)]
    live_o = [set(range(4)) if j in consumed else set() for j in range(len(ir.OUTPUT_NAMES))]
    live_a0 = False
    result = []
    for ins in reversed(program.instructions):
        d = ins.dst
        mask = frozenset(_XYZW.index(ch) for ch in d.mask)
        if d.file == "R":
            want = mask & live_r[d.index]
        elif d.file == "o":
            want = mask & live_o[d.index]
        elif d.file == "c":
            want = mask
        else:  # "A"
            want = frozenset({0}) if live_a0 else frozenset()
        result.append(frozenset(want))
        if not want:
            continue
        if d.file == "R":
            live_r[d.index] -= mask
        elif d.file == "o":
            live_o[d.index] -= mask
        elif d.file == "A":
            live_a0 = False
        for k, src in enumerate(ins.srcs):
            logical = source_components(ins.opcode, k, want)
            if not logical:
                continue
            if src.file == "R":
                live_r[src.index] |= {src.swizzle[c] for c in logical}
            if src.file == "c" and src.relative:
                live_a0 = True
    return tuple(reversed(result))


@dataclass
class State:
    """Registers of ``n`` lanes.

    Attributes
    ----------
    v : list of 16 numpy.ndarray, each (4, n) float32 (may be read-only broadcast views)
    c : numpy.ndarray (96, 4) float32 (written only by VSP1.0 programs)
    R : numpy.ndarray (12, 4, n) float32, reset to 0
    o : numpy.ndarray (15, 4, n) float32, reset to (0, 0, 0, 1)
    a0 : numpy.ndarray (n,) int32, reset to 0
    """

    v: list
    c: np.ndarray
    R: np.ndarray
    o: np.ndarray
    a0: np.ndarray
    n: int = 0
    rounding: str = "nearest"
    flags: dict = field(default_factory=dict)


_DEFAULT_ATTRIB = np.array([0, 0, 0, 1], np.float32)


def new_state(attribs: dict, params: np.ndarray, n: int, rounding: str = "nearest") -> State:
    """Fresh registers for ``n`` lanes (FAITHFULNESS 1-5).

    Parameters
    ----------
    attribs : dict int -> numpy.ndarray (4, n) float32
        Channel-major attribute values (already flushed); missing ones read (0, 0, 0, 1).
    params : numpy.ndarray (96, 4) float32
    """
    v = []
    for i in range(ir.NUM_ATTRIBS):
        a = attribs.get(i)
        v.append(a if a is not None else np.broadcast_to(_DEFAULT_ATTRIB[:, None], (4, n)))
    o = np.zeros((len(ir.OUTPUT_NAMES), 4, n), np.float32)
    o[:, 3, :] = 1.0
    return State(v=v, c=params, R=np.zeros((ir.NUM_TEMPS, 4, n), np.float32), o=o,
                 a0=np.zeros(n, np.int32), n=n, rounding=rounding)


def fetch(state: State, src: ir.SrcReg, logical) -> tuple:
    """Swizzled, negated source components.

    Returns
    -------
    values : list of 4 (numpy.ndarray (n,) float32 or None)
        ``values[c]`` for each logical component ``c`` in ``logical`` (None elsewhere).
    info : dict
        ``register`` (the 4 register components read, each (n,)), and for relative reads
        ``index`` (n,) int and ``out_of_range`` (n,) bool.
    """
    n = state.n
    info = {}
    if src.file == "R":
        reg = state.R[src.index]
    elif src.file == "v":
        reg = state.v[src.index]
    elif src.relative:
        idx = state.a0 + src.index
        bad = (idx < 0) | (idx >= ir.NUM_PARAMS)
        table = np.concatenate([state.c, np.zeros((1, 4), np.float32)])
        reg = table[np.where(bad, ir.NUM_PARAMS, idx)].T          # out of range: (0,0,0,0)
        info["index"] = idx
        info["out_of_range"] = bad
    else:
        reg = np.broadcast_to(state.c[src.index].copy()[:, None], (4, n))
    info["register"] = reg
    values = [None] * 4
    for comp in logical:
        x = reg[src.swizzle[comp]]
        values[comp] = np.negative(x) if src.negate else x
    return values, info


def _compute(opcode: str, s: list, want, rounding: str) -> dict:
    """Result components ``{c: value}`` of one operation (its :data:`~.semantics.TABLE`
    entry evaluated on arrays); ``s`` are the fetched source lists."""
    memo: dict = {}
    with np.errstate(all="ignore"):     # special values are the semantics, not errors
        return {c: semantics.evaluate(term, s, rounding, memo)
                for c, term in semantics.terms_for(opcode, want).items()}


def step(state: State, ins: ir.Instruction, want, record: dict | None = None) -> None:
    """Execute one instruction on every lane, computing only the ``want`` components.

    Parameters
    ----------
    state : State
        Updated in place.
    ins : ir.Instruction
    want : frozenset of int
        Destination components to compute (from :func:`liveness`; all of the mask when not
        eliminating). Must be a subset of the write mask.
    record : dict, optional
        When given, filled with what the tracer needs: ``reads`` (list of (SrcReg, register
        value (4, n), info)), ``before`` / ``after`` (4, n) of the destination.
    """
    srcs = []
    reads = []
    for k, src in enumerate(ins.srcs):
        logical = source_components(ins.opcode, k, frozenset(want))
        if src.negate and not semantics.TABLE[ins.opcode].negate:
            # ABS's RTL applies no source negation (VP1.1 2.14.1.10.21).
            src = ir.SrcReg(src.file, src.index, src.relative, src.swizzle, False, src.pos)
        vals, info = fetch(state, src, logical)
        srcs.append(vals)
        if record is not None:
            # The register may be a view of the destination: keep the value it had when read.
            info = dict(info, register=np.array(info["register"], copy=True))
        reads.append((ins.srcs[k], info))
    out = _compute(ins.opcode, srcs, frozenset(want), state.rounding)
    d = ins.dst
    if d.file == "A":
        if record is not None:
            record["before"] = state.a0.copy()
        if 0 in out:
            state.a0 = np.broadcast_to(out[0], (state.n,)).astype(np.int32)
        if record is not None:
            record["after"] = state.a0.copy()
            record["reads"] = reads
        return
    if d.file == "R":
        target = state.R[d.index]
    elif d.file == "o":
        target = state.o[d.index]
    else:  # VSP c[n]: the program parameters are registers of the one lane
        target = state.c[d.index][:, None]
    if record is not None:
        record["before"] = np.array(target, copy=True)
    # Every source was read above; values that are views of the destination are copied
    # before the first component is stored.
    vals = {c: (np.array(v, copy=True) if isinstance(v, np.ndarray) and np.may_share_memory(v, target) else v)
            for c, v in out.items()}
    for c, v in vals.items():
        if d.file == "c":
            state.c[d.index, c] = np.asarray(v, np.float32).reshape(-1)[0]
        else:
            target[c] = v
    if record is not None:
        if d.file == "c":
            target = state.c[d.index][:, None]
        record["after"] = np.array(target, copy=True)
        record["reads"] = reads


def run(program: ir.Program, attribs: dict, params: np.ndarray, n: int,
        consumed_outputs, rounding: str = "nearest", eliminate: bool = True) -> dict:
    """Run a vertex program on ``n`` lanes.

    Parameters
    ----------
    program : ir.Program (VP1.0 or VP1.1)
    attribs : dict int -> numpy.ndarray (n, 4) float32
        Attribute arrays, already converted and flushed; missing ones read (0, 0, 0, 1).
    params : numpy.ndarray (96, 4) float32
    n : int
    consumed_outputs : iterable of int
        Output indices to return.
    rounding : {"nearest", "zero"}
    eliminate : bool
        Skip instructions that reach no consumed output (dead-code elimination).

    Returns
    -------
    dict int -> numpy.ndarray (n, 4) float32
    """
    consumed = sorted(set(consumed_outputs))
    if eliminate:
        wants = liveness(program, consumed)
    else:
        wants = tuple(frozenset(_XYZW.index(ch) for ch in ins.dst.mask) for ins in program.instructions)
    outs = {j: np.empty((n, 4), np.float32) for j in consumed}
    # Registers are allocated once and only the ones the program touches are reset per chunk.
    temps = sorted({ins.dst.index for ins in program.instructions if ins.dst.file == "R"}
                   | {s.index for ins in program.instructions for s in ins.srcs if s.file == "R"})
    results = sorted(set(consumed) | {ins.dst.index for ins in program.instructions if ins.dst.file == "o"})
    state = None
    with np.errstate(all="ignore"):
        for lo in range(0, max(n, 1), CHUNK):
            hi = min(n, lo + CHUNK)
            m = hi - lo
            if m <= 0:
                break
            chunk = {i: np.ascontiguousarray(a[lo:hi].T) for i, a in attribs.items()}
            if state is None or state.n != m:
                state = new_state(chunk, params, m, rounding)
            else:
                for r in temps:
                    state.R[r] = 0.0
                for j in results:
                    state.o[j, :3] = 0.0
                    state.o[j, 3] = 1.0
                state.a0 = np.zeros(m, np.int32)
                state.v = [chunk[i] if i in chunk else state.v[i] for i in range(ir.NUM_ATTRIBS)]
            for ins, want in zip(program.instructions, wants):
                if want:
                    step(state, ins, want)
            for j in consumed:
                outs[j][lo:hi] = state.o[j].T
    return outs


def execute_state_program(program: ir.Program, params: np.ndarray, v0: np.ndarray,
                          rounding: str = "nearest") -> np.ndarray:
    """Run a VSP1.0 program once (ExecuteProgramNV): ``v[0] = v0``; returns the new params.

    Parameters
    ----------
    params : numpy.ndarray (96, 4) float32 (not modified)
    v0 : numpy.ndarray (4,) float32

    Returns
    -------
    numpy.ndarray (96, 4) float32
    """
    c = np.array(params, np.float32, copy=True)
    state = new_state({0: np.asarray(v0, np.float32).reshape(4, 1)}, c, 1, rounding)
    wants = liveness(program, ())
    with np.errstate(all="ignore"):
        for ins, want in zip(program.instructions, wants):
            if want:
                step(state, ins, want)
    return state.c
