"""What each stage computes for one draw: the static decisions shared by both executors.

:func:`build_plan` turns a configuration plus the consistency analysis into one
:class:`StagePlan` per unit: the operation actually performed, how the previous input is
mapped for dot products, the base format of the fetched texture, and whether the fetch is
needed at all. When the caller names the RGBA ``outputs`` it consumes, a fetch or dot product
is skipped when nothing live reads it. NONE stages do
nothing (their RGBA result is the constant (0,0,0,0)).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import ir
from .consistency import COLOR_BASES

__all__ = ["StagePlan", "build_plan", "params_array", "N_PARAMS", "FETCH_DIMS", "CONVENTIONAL"]

# Parameters per unit passed as data: a1 a2 a3 a4 scale bias eye_x eye_y eye_z.
N_PARAMS = 9
FETCH_DIMS = {"TEXTURE_1D": 1, "TEXTURE_2D": 2, "TEXTURE_RECTANGLE": 2, "TEXTURE_3D": 3,
              "TEXTURE_CUBE_MAP": 3}
# Operations that access their texture with the unit's own interpolated coordinates, so the
# rasterizer's lambda applies; dependent fetches use lambda = 0 (FAITHFULNESS 49).
CONVENTIONAL = frozenset({"TEXTURE_1D", "TEXTURE_2D", "TEXTURE_RECTANGLE", "TEXTURE_3D",
                          "TEXTURE_CUBE_MAP"})


@dataclass(frozen=True)
class StagePlan:
    """Static description of one stage's work (hashable: part of the compiled kernel's key).

    Attributes
    ----------
    unit : int
    operation : str
        The operation performed (NONE if inconsistent).
    base : str or None
        Base format of the fetched texture.
    fetch : bool
        Whether the texture access is performed.
    rgba : bool
        Whether the RGBA result is produced for the caller.
    dot_mode : str or None
        How the previous input enters a dot product: ``"hilo_unsigned"`` (HI, LO, 1),
        ``"hilo_signed"`` (HI, LO, sqrt(max(0, 1-HI^2-LO^2))), ``"rgb"`` (R, G, B) or
        ``"expand"`` (2R-1, 2G-1, 2B-1).
    previous : int
    cull_modes : tuple of str
    dot : bool
        Whether this stage's dot product is computed (some live stage uses it).
    shader : bool
        Whether the shader result is stored for the caller (``TextureShaderResult.shader``):
        always when the caller names no ``outputs`` (inspection), else only for the units it
        consumes; a result that only feeds later stages stays inside the kernel.
    """

    unit: int
    operation: str
    base: str | None
    fetch: bool
    rgba: bool
    dot_mode: str | None
    previous: int
    cull_modes: tuple
    dot: bool = False
    shader: bool = True


def _dot_mode(prev_result, mapping: str) -> str:
    if prev_result.kind == "HILO":
        return "hilo_signed" if prev_result.signedness == "signed" else "hilo_unsigned"
    if prev_result.signedness == "signed":
        return "rgb"
    return "expand" if mapping == "EXPAND_NORMAL" else "rgb"


def build_plan(program: ir.Program, infos, outputs=None) -> tuple:
    """One :class:`StagePlan` per unit.

    Parameters
    ----------
    program : ir.Program
    infos : tuple of consistency.StageInfo
    outputs : iterable of int, optional
        Units whose RGBA result the caller consumes. None (default): compute everything a
        consistent stage can produce (all fetches and dot products, for inspection). Given:
        only what those RGBA results, CULL_FRAGMENT and depth replace need, found by a
        backward liveness pass over the units.
    """
    n = len(program.stages)
    ops = [info.operation for info in infos]
    prev = [st.previous_input for st in program.stages]
    rgba_kind = [(ops[u] in ir.FETCH_TARGET and (infos[u].fetch_base in COLOR_BASES
                                                 or infos[u].fetch_base == "DSDT_MAG_INTENSITY"))
                 or ops[u] == "PASS_THROUGH" for u in range(n)]
    if outputs is None:
        want = set(range(n))
        fetch = {u for u in range(n) if ops[u] in ir.FETCH_TARGET}
        need_dot = {u for u in range(n) if ops[u] in ir.DOT_OPERATIONS}
    else:
        want = {int(u) for u in outputs}
        fetch, need_dot, need_sh = set(), set(), set()

        def mark_dot(v):
            if v not in need_dot:
                need_dot.add(v)
                need_sh.add(prev[v])

        # Backward: every dependency points to a lower unit, except DIFFUSE's dotN of unit
        # i+1, whose own input (its previous texture input, at most unit i-2) is marked here.
        for u in reversed(range(n)):
            op = ops[u]
            if op == "NONE":
                continue
            live = (u in want and rgba_kind[u]) or u in need_sh
            if op in ir.FETCH_TARGET and live:
                fetch.add(u)
                if op.startswith(("OFFSET_TEXTURE", "DEPENDENT_")):
                    need_sh.add(prev[u])
                elif op in ("DOT_PRODUCT_TEXTURE_2D", "DOT_PRODUCT_TEXTURE_RECTANGLE"):
                    mark_dot(u - 1)
                    mark_dot(u)
                elif op == "DOT_PRODUCT_DIFFUSE_CUBE_MAP":
                    mark_dot(u - 1)
                    mark_dot(u)
                    mark_dot(u + 1)
                elif op in ir.DOT_OPERATIONS:
                    mark_dot(u - 2)
                    mark_dot(u - 1)
                    mark_dot(u)
            if op == "DOT_PRODUCT_DEPTH_REPLACE":
                mark_dot(u - 1)
                mark_dot(u)
    plans = []
    for unit, st in enumerate(program.stages):
        op = ops[unit]
        dot_mode = None
        if op in ir.DOT_OPERATIONS:
            dot_mode = _dot_mode(infos[st.previous_input].result, st.mapping)
        plans.append(StagePlan(unit, op, infos[unit].fetch_base, unit in fetch,
                               unit in want and rgba_kind[unit], dot_mode,
                               st.previous_input, st.cull_modes, unit in need_dot,
                               outputs is None or unit in want))
    return tuple(plans)


def params_array(program: ir.Program) -> np.ndarray:
    """float32 (units, N_PARAMS): offset matrix, scale, bias and constant eye per unit."""
    out = np.zeros((len(program.stages), N_PARAMS), np.float32)
    for unit, st in enumerate(program.stages):
        out[unit, 0:4] = st.offset_matrix
        out[unit, 4] = st.offset_scale
        out[unit, 5] = st.offset_bias
        out[unit, 6:9] = st.const_eye
    return out
