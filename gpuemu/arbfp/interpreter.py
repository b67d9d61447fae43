"""Vectorised NumPy executor of ``!!ARBfp1.0`` IR (the ``"numpy"`` engine).

Registers are channel-major float32 arrays of shape (4, N): temporaries (initialised to 0,
the spec leaves them undefined), the two result registers (initialised to 0), the attribute
registers (read-only, from the caller) and the program parameters (float32 (P, 4), the same
for every fragment). Each instruction computes only the components its write mask enables
(and what they need), evaluating its entry of :data:`gpuemu.arbfp.semantics.TABLE` on
arrays, and stores afterwards, so ``MUL t0, t0, t0.yzxw`` reads the old ``t0``. KIL clears lanes of the keep mask; instructions still run on killed
lanes (their results are discarded), as on SIMD hardware.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import gl
from ..texture import to_rgba, without_compare
from . import ir, ops, semantics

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
    """Components (after swizzle) of source k that the written components ``want`` need (from
    :data:`gpuemu.arbfp.semantics.TABLE`)."""
    return semantics.source_components(ins, k, want)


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
    """Result components ``{c: value}``: the instruction's table terms evaluated on arrays,
    or, for TEX/TXP/TXB, the texture lookup."""
    if semantics.TABLE[ins.opcode].kind == "sample":
        tex = texture_for(state.textures, ins.unit, ins.target)
        rgba = sample_rgba(tex, ins.opcode, [s[0][k] for k in range(4)],
                           state.lods.get(ins.unit), state.max_bias, state.n)
        return {c: rgba[c] for c in want}
    memo: dict = {}
    with np.errstate(all="ignore"):     # special values are the semantics, not errors
        return {c: semantics.evaluate(t, s, memo)
                for c, t in semantics.terms_for(ins, want).items()}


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
