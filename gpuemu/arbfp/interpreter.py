"""Vectorised NumPy executor of ``!!ARBfp1.0`` IR (the ``"numpy"`` engine).

Registers are channel-major float32 arrays of shape (4, N): temporaries (initialised to 0,
the spec leaves them undefined), the two result registers (initialised to 0), the attribute
registers (read-only, from the caller) and the program parameters (float32 (P, 4), the same
for every fragment). Each instruction computes only the components its write mask enables
(and what they need), into fresh arrays, and stores afterwards, so ``MUL t0, t0, t0.yzxw``
reads the old ``t0``. KIL clears lanes of the keep mask; instructions still run on killed
lanes (their results are discarded), as on SIMD hardware.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import gl
from ..texture import to_rgba, without_compare
from . import ir, ops

__all__ = ["State", "new_state", "step", "run", "source_components", "sample_rgba",
           "texture_for", "TARGET_ENUMS"]

TARGET_ENUMS = {"1D": gl.TEXTURE_1D, "2D": gl.TEXTURE_2D, "3D": gl.TEXTURE_3D,
                "CUBE": gl.TEXTURE_CUBE_MAP, "RECT": gl.TEXTURE_RECTANGLE_NV}
_ABSENT = np.array([0.0, 0.0, 0.0, 1.0], np.float32)


def texture_for(textures, unit: int, target: str):
    """The complete texture an instruction samples, or None ((0, 0, 0, 1) results).

    ``textures[unit]`` is a :class:`~gpuemu.texture.Texture` (used when its target is the
    instruction's) or a dict target -> Texture (keys ``"2D"`` or ``gl.TEXTURE_2D`` ...), the
    per-target bindings of one image unit; the context's ``BoundTextures`` is asked for the
    (unit, target) binding. A missing, other-target or incomplete texture
    gives None (3.11.6: an incomplete texture samples as (0, 0, 0, 1)). A depth texture
    comes back with its comparison off ("Interactions with ARB_shadow": in fragment program
    mode the GL behaves as if TEXTURE_COMPARE_MODE_ARB is NONE).
    """
    enum = TARGET_ENUMS[target]
    if hasattr(textures, "get_target"):
        # the context's BoundTextures: every (unit, target) binding
        t = textures.get_target(unit, enum)
        if t is None or getattr(t, "target", None) != enum or not t.is_complete():
            return None
        return without_compare(t)
    if not textures:
        return None
    t = textures.get(unit)
    if t is None:
        return None
    if isinstance(t, dict):
        t = t.get(target, t.get(enum))
        if t is None:
            return None
    if getattr(t, "target", None) != enum or not t.is_complete():
        return None
    return without_compare(t)


def sample_rgba(tex, opcode: str, coord: list, lam, max_bias: float, n: int) -> list:
    """TEX / TXP / TXB: four float32 (N,) arrays of the RGBA result (table 3.21 mapping).

    Parameters
    ----------
    tex : Texture or None
    opcode : {"TEX", "TXP", "TXB"}
    coord : list of 4 float32 (N,) arrays (the loaded operand)
    lam : float32 (N,) or None
        The unit's lambda' (None: 0).
    max_bias : float
        MAX_TEXTURE_LOD_BIAS clamp of the fragment bias (TXB).
    n : int
        Number of fragments (operands from parameters are scalars).
    """
    with np.errstate(all="ignore"):
        s, t, r, q = (np.broadcast_to(np.asarray(c, np.float32), (n,)) for c in coord)
        if tex is None:
            return [np.full(n, v, np.float32) for v in _ABSENT]
        if opcode == "TXP":
            s, t, r = s / q, t / q, r / q
        base = np.zeros(n, np.float32) if lam is None else np.asarray(lam, np.float32)
        if opcode == "TXB":
            mb = np.float32(max_bias)
            bias = np.where(q < -mb, -mb, np.where(q > mb, mb, q))
            base = (base + bias).astype(np.float32)
        vals = tex.sample(np.stack([s, t, r], axis=1).astype(np.float32), base)
    rgba = to_rgba(vals, tex.base_format, "texenv")
    return [np.ascontiguousarray(rgba[:, c]) for c in range(4)]


@dataclass
class State:
    """Registers of one run: ``temps`` (T, 4, N), ``outputs`` (2, 4, N), ``keep`` (N,)."""

    n: int
    temps: np.ndarray
    outputs: np.ndarray
    attribs: dict
    params: np.ndarray
    keep: np.ndarray
    textures: dict = field(default_factory=dict)
    lods: dict = field(default_factory=dict)
    max_bias: float = 4.0


def new_state(program: ir.Program, attribs: dict, params: np.ndarray, n: int,
              textures=None, lods=None, max_bias: float = 4.0) -> State:
    """Fresh registers for N fragments.

    Parameters
    ----------
    attribs : dict str -> float32 (4, N)
        Keyed by the canonical names of ``program.attribs``.
    params : float32 (P, 4)
        Values of ``program.params`` in order.
    """
    return State(n, np.zeros((program.num_temps, 4, n), np.float32),
                 np.zeros((2, 4, n), np.float32), attribs, params, np.ones(n, bool),
                 {} if textures is None else textures, lods or {}, max_bias)


def source_components(ins: ir.Instruction, k: int, want: frozenset) -> frozenset:
    """Components (after swizzle) of source k that the written components ``want`` need."""
    op = ins.opcode
    if op in ir.SCALAR_OPCODES or op == "POW":
        return frozenset({0})
    if op in ("DP3",):
        return frozenset({0, 1, 2})
    if op in ("DP4", "KIL") or op in ir.SAMPLE_OPCODES:
        return frozenset({0, 1, 2, 3})
    if op == "DPH":
        return frozenset({0, 1, 2}) if k == 0 else frozenset({0, 1, 2, 3})
    if op == "XPD":
        need = set()
        for c in want & {0, 1, 2}:
            need |= {0: {1, 2}, 1: {0, 2}, 2: {0, 1}}[c]
        return frozenset(need)
    if op == "DST":
        need = set()
        if 1 in want:
            need.add(1)
        if k == 0 and 2 in want:
            need.add(2)
        if k == 1 and 3 in want:
            need.add(3)
        return frozenset(need)
    if op == "LIT":
        need = set()
        if want & {1, 2}:
            need.add(0)
        if 2 in want:
            need |= {1, 3}
        return frozenset(need)
    if op == "SWZ":
        return frozenset(sel for sel, _ in ins.ext_swizzle if sel < 4)
    return frozenset(want)


def _register(state: State, src: ir.SrcReg):
    """The 4 components of the register read (before swizzle and negation)."""
    if src.file == "temp":
        return state.temps[src.index]
    if src.file == "attrib":
        return state.attribs[src.index]
    return state.params[src.index]


def _fetch(state: State, src: ir.SrcReg, comps: frozenset) -> dict:
    reg = _register(state, src)
    out = {}
    for c in comps:
        v = reg[src.swizzle[c]]
        out[c] = np.negative(v) if src.negate else v
    return out


def _compute(state: State, ins: ir.Instruction, want: frozenset, s: list) -> dict:
    op = ins.opcode
    res = {}
    if op == "MOV":
        return {c: s[0][c] for c in want}
    if op in ("ADD", "SUB", "MUL", "MAX", "MIN", "SGE", "SLT"):
        f = {"ADD": ops.add, "SUB": ops.sub, "MUL": ops.mul, "MAX": ops.vmax, "MIN": ops.vmin,
             "SGE": ops.sge, "SLT": ops.slt}[op]
        return {c: f(s[0][c], s[1][c]) for c in want}
    if op in ("ABS", "FLR", "FRC"):
        f = {"ABS": ops.absolute, "FLR": ops.flr, "FRC": ops.frc}[op]
        return {c: f(s[0][c]) for c in want}
    if op in ("MAD", "LRP", "CMP"):
        f = {"MAD": ops.mad, "LRP": ops.lrp, "CMP": ops.cmp}[op]
        return {c: f(s[0][c], s[1][c], s[2][c]) for c in want}
    if op in ("DP3", "DP4", "DPH"):
        f = {"DP3": ops.dp3, "DP4": ops.dp4, "DPH": ops.dph}[op]
        d = f(s[0], s[1])
        return {c: d for c in want}
    if op in ("RCP", "RSQ", "EX2", "LG2", "SIN", "COS"):
        f = {"RCP": ops.rcp, "RSQ": ops.rsq, "EX2": ops.ex2, "LG2": ops.lg2, "SIN": ops.sin,
             "COS": ops.cos}[op]
        d = f(s[0][0])
        return {c: d for c in want}
    if op == "POW":
        d = ops.power(s[0][0], s[1][0])
        return {c: d for c in want}
    if op == "SCS":
        for c in want:
            res[c] = ops.cos(s[0][0]) if c == 0 else (ops.sin(s[0][0]) if c == 1 else ops.ZERO)
        return res
    if op == "XPD":
        if want & {0, 1, 2}:
            t, u = s[0], s[1]
            full = [t.get(k, ops.ZERO) for k in range(3)], [u.get(k, ops.ZERO) for k in range(3)]
            x, y, z = ops.xpd(*full)
            got = {0: x, 1: y, 2: z}
        for c in want:
            res[c] = got[c] if c < 3 else ops.ZERO
        return res
    if op == "DST":
        for c in want:
            res[c] = {0: ops.ONE, 1: None, 2: s[0].get(2), 3: s[1].get(3)}[c] if c != 1 else \
                ops.mul(s[0][1], s[1][1])
        return res
    if op == "LIT":
        for c in want:
            if c in (0, 3):
                res[c] = ops.ONE
            elif c == 1:
                x = s[0][0]
                res[c] = np.where(x < ops.ZERO, ops.ZERO, x).astype(np.float32)
            else:
                res[c] = ops.lit_z(s[0][0], s[0][1], s[0][3])
        return res
    if op == "SWZ":
        for c in want:
            sel, neg = ins.ext_swizzle[c]
            v = ops.ZERO if sel == ir.SWZ_ZERO else (ops.ONE if sel == ir.SWZ_ONE else s[0][sel])
            res[c] = np.negative(v) if neg else v
        return res
    if op in ir.SAMPLE_OPCODES:
        tex = texture_for(state.textures, ins.unit, ins.target)
        rgba = sample_rgba(tex, op, [s[0][k] for k in range(4)], state.lods.get(ins.unit),
                           state.max_bias, state.n)
        return {c: rgba[c] for c in want}
    raise ValueError(f"unknown opcode {op}")   # pragma: no cover


def step(state: State, ins: ir.Instruction, record: dict | None = None) -> None:
    """Execute one instruction on all lanes (in place on ``state``).

    ``record``, if given, receives ``"reads"`` (list of (SrcReg, float32 (4, N) register
    value)), ``"before"`` and ``"after"`` (float32 (4, N) destination), ``"keep"``.
    """
    if record is not None:
        record["reads"] = [(s, np.array(np.broadcast_to(
            np.asarray(_register(state, s), np.float32).reshape(4, -1), (4, state.n))))
            for s in ins.srcs]
    if ins.opcode == "KIL":
        v = _fetch(state, ins.srcs[0], frozenset(range(4)))
        with np.errstate(invalid="ignore"):
            neg = (v[0] < 0) | (v[1] < 0) | (v[2] < 0) | (v[3] < 0)
        state.keep &= ~np.broadcast_to(neg, (state.n,))
        if record is not None:
            record["keep"] = state.keep.copy()
        return
    d = ins.dst
    want = frozenset("xyzw".index(ch) for ch in d.mask)
    s = [_fetch(state, src, source_components(ins, k, want)) for k, src in enumerate(ins.srcs)]
    res = _compute(state, ins, want, s)
    reg = state.temps[d.index] if d.file == "temp" else state.outputs[d.index]
    if record is not None:
        record["before"] = reg.copy()
    for c in sorted(want):
        v = res[c]
        if ins.saturate:
            v = ops.saturate(v)
        reg[c] = v          # broadcasts parameters and constants over the lanes
    if record is not None:
        record["after"] = reg.copy()
        record["keep"] = state.keep.copy()


def run(program: ir.Program, attribs: dict, params: np.ndarray, n: int, textures=None,
        lods=None, max_bias: float = 4.0) -> State:
    """Run the whole program on N fragments; returns the final :class:`State`.

    Parameters
    ----------
    attribs : dict int -> float32 (4, N)
        Attribute registers by index into ``program.attribs``.
    params : float32 (P, 4)
    textures : dict int -> Texture, optional
    lods : dict int -> float32 (N,), optional
        lambda' per texture image unit.
    """
    state = new_state(program, attribs, params, n, textures, lods, max_bias)
    for ins in program.instructions:
        step(state, ins)
    return state
