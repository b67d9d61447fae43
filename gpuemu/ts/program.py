"""The :class:`TextureShader` object: a checked configuration plus its two executors."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..runtime import run_lanes
from ..texture.texture import without_compare
from . import ir
from .consistency import analyse
from .formatter import format_program
from .interpreter import execute
from .plan import build_plan, params_array

__all__ = ["TextureShader", "TextureShaderResult"]


@dataclass
class TextureShaderResult:
    """Per-fragment results of one run.

    Attributes
    ----------
    rgba : dict int -> float32 (N, 4)
        Texture unit RGBA results (what texenv or the combiners' TEXTUREi register gets), for
        the units the caller consumes (``outputs``).
    shader : dict int -> float32 (N, 4)
        Shader results that were computed: RGBA as in Table 3.E, HILO as (HI, LO, 0, 0),
        texture offset groups as (DS, DT, MAG, I), a dot product as (dot, 0, 0, 0). Units
        with an invalid result (NONE, CULL_FRAGMENT, DEPTH_REPLACE, inconsistent) are absent,
        and so, when the run names ``outputs``, are the units not in it (their results
        only feed later stages and are not stored).
    keep : bool (N,)
        False where CULL_FRAGMENT or the depth-replace range test discarded the fragment.
    depth : float32 (N,) or None
        The replaced window depth dotP/dotC when a consistent depth-replace stage exists,
        else the incoming ``depth`` passed to :meth:`TextureShader.run` (None if none).
    consistent : tuple of bool
        SHADER_CONSISTENT_NV per unit.
    trace : dict or None
        With ``record=True``: per unit, intermediate values (``coords`` of the texture access,
        ``texel`` as fetched, ``dot_input``, ``dot``, ``scale``, ``depth``).
    texenv_format : tuple of (str or None)
        Per unit, the base format the conventional texture environment must use with this
        RGBA result (TS 3.8.9 additions, FAITHFULNESS 47): None where the texture function
        acts as NONE (NONE, CULL_FRAGMENT, DOT_PRODUCT, DEPTH_REPLACE, inconsistent stages,
        HILO/DSDT/DSDT_MAG fetches), ``"RGBA"`` for PASS_THROUGH, ``"INTENSITY"`` for
        DSDT_MAG_INTENSITY, else the fetched texture's base format.
    """

    rgba: dict
    shader: dict
    keep: np.ndarray
    depth: np.ndarray | None
    consistent: tuple
    trace: dict | None = None
    texenv_format: tuple = ()

    def registers(self) -> dict:
        """The RGBA results as combiner texture registers ``"tex0"`` .. ``"tex3"``."""
        return {f"tex{u}": v for u, v in self.rgba.items()}


def _texenv_format(info):
    op = info.operation
    if op == "PASS_THROUGH":
        return "RGBA"
    base = info.fetch_base
    if base is None or base in ("HILO", "DSDT", "DSDT_MAG"):
        return None
    return "INTENSITY" if base == "DSDT_MAG_INTENSITY" else base


class TextureShader:
    """A texture shader configuration (NV_texture_shader / NV_texture_shader2).

    Parameters
    ----------
    program : ir.Program
        From :func:`gpuemu.ts.assemble` or ``ir.Program.from_stages``.
    depth_range : (float, float)
        DepthRange (near, far) for the depth-replace range test.
    """

    def __init__(self, program: ir.Program, depth_range=(0.0, 1.0)):
        self.program = program
        self.depth_range = (float(depth_range[0]), float(depth_range[1]))

    @property
    def stages(self) -> tuple:
        return self.program.stages

    def format(self) -> str:
        """The configuration as ``!!TS1.0`` text."""
        return format_program(self.program)

    def analyse(self, textures=None) -> tuple:
        """Consistency and result type of every stage (tuple of consistency.StageInfo)."""
        return analyse(self.program, textures)

    def shader_consistent(self, unit: int, textures=None) -> bool:
        """GetTexEnviv(TEXTURE_SHADER_NV, SHADER_CONSISTENT_NV) for ``unit``."""
        return self.analyse(textures)[unit].consistent

    def run(self, texcoords, textures=None, *, engine: str = "numpy", depth=None, lods=None,
            outputs=None, record: bool = False) -> TextureShaderResult:
        """Run the configuration over N fragments.

        Parameters
        ----------
        texcoords : dict int -> float32 (N, 4)
            Interpolated (s, t, r, q) per unit; a missing unit gets the current texture
            coordinate default (0, 0, 0, 1).
        textures : dict int -> gpuemu.texture.Texture
            The texture bound to each unit's target that its operation accesses.
        engine : {"numpy", "numba"}
        depth : float32 (N,), optional
            Incoming window depth (unused by the stages; kept for symmetry with the pipeline,
            the replaced depth is returned as ``.depth``).
        lods : dict int -> float32 (N,), optional
            lambda per unit for the conventional (non-dependent) fetches.
        outputs : iterable of int, optional
            Units whose RGBA results the caller consumes; fetches nothing reads are skipped,
            and ``.shader`` holds only these units (intermediate results are not stored).
        record : bool
            Record intermediate values per stage (uses the interpreter).

        Returns
        -------
        TextureShaderResult
        """
        # NV_texture_shader predates ARB_shadow and defines stage results only for its own
        # formats: its stages sample a depth texture as its DEPTH_TEXTURE_MODE base with the
        # comparison off, as the other programmable stages must (docs/textures.md)
        textures = {u: without_compare(t) for u, t in (textures or {}).items()}
        units = len(self.program.stages)
        n = None
        for v in texcoords.values():
            n = np.asarray(v).shape[0]
            break
        if n is None:
            n = 0 if depth is None else np.asarray(depth).shape[0]
        coords = {}
        for u, v in texcoords.items():
            v = np.asarray(v, np.float32)
            if v.shape != (n, 4):
                raise ValueError(f"texcoords[{u}] must have shape ({n}, 4), got {v.shape}")
            coords[int(u)] = v
        lods = {int(u): np.asarray(v, np.float32) for u, v in (lods or {}).items()}
        infos = analyse(self.program, textures)
        plans = build_plan(self.program, infos, outputs)
        params = params_array(self.program)
        consistent = tuple(i.consistent for i in infos)
        want = range(units) if outputs is None else sorted({int(u) for u in outputs})
        texenv = tuple(_texenv_format(i) for i in infos)
        in_depth = None if depth is None else np.asarray(depth, np.float32)
        if record or engine == "numpy":
            tc = np.empty((units, n, 4), np.float32)
            tc[:] = np.array([0, 0, 0, 1], np.float32)
            for u, v in coords.items():
                tc[u] = v
            lod = np.full((units, n), np.nan, np.float32)
            for u, v in lods.items():
                lod[u] = v
            res = execute(plans, params, list(tc), textures, list(lod), depth, self.depth_range, record)
            rgba = {u: res["rgba"].get(u, np.zeros((n, 4), np.float32)) for u in want}
            new_depth = res["depth"] if res["depth"] is not None else in_depth
            shader = {u: v for u, v in res["shader"].items() if plans[u].shader}
            return TextureShaderResult(rgba, shader, res["keep"], new_depth, consistent,
                                       res["trace"], texenv)
        if engine != "numba":
            raise ValueError(f"engine must be 'numpy' or 'numba', got {engine!r}")
        from .compiler import compile_plan

        kern, fetch_units, _, writes = compile_plan(plans)
        keep = np.ones(n, bool)
        has_dr = any(p.operation == "DOT_PRODUCT_DEPTH_REPLACE" for p in plans)
        depth_out = np.zeros(n if has_dr else 0, np.float32)
        # Only what the kernel reads or writes is passed at full size (the rest: no rows);
        # results it writes on every lane need no clearing.
        none4 = np.empty((0, 4), np.float32)
        tcs, lds, shs, rgs = [], [], [], []
        for u in range(units):
            if u not in writes["tc"]:
                tcs.append(none4)
            elif u in coords:
                tcs.append(np.ascontiguousarray(coords[u]))
            else:
                tcs.append(np.tile(np.array([0, 0, 0, 1], np.float32), (n, 1)))
            if u not in writes["lods"]:
                lds.append(none4[:, 0])
            elif u in lods:
                lds.append(np.ascontiguousarray(lods[u]))
            else:
                lds.append(np.full(n, np.nan, np.float32))
            if u in writes["shader"]:
                shs.append(np.empty((n, 4), np.float32))
            elif u in writes["dot"]:
                shs.append(np.zeros((n, 4), np.float32))
            else:
                shs.append(none4)
            if u in writes["rgba"]:
                rgs.append(np.empty((n, 4), np.float32))
            elif u in want:
                rgs.append(np.zeros((n, 4), np.float32))   # (0,0,0,0): no RGBA result
            else:
                rgs.append(none4)
        args = []
        for u in fetch_units:
            pk = textures[u].packed()
            args += [pk.texels, pk.levels, pk.iparams, pk.fparams]
        lo, hi = np.float32(min(self.depth_range)), np.float32(max(self.depth_range))
        per_lane = tcs + lds + shs + rgs

        def call(a, b):
            # lanes a..b of every full-size array (the empty placeholders stay as they are)
            rows = [x[a:b] if x.shape[0] == n else x for x in per_lane]
            kern(b - a, params, lo, hi, keep[a:b], depth_out[a:b] if has_dr else depth_out,
                 *rows, *args)

        run_lanes(call, n)
        rgba = {u: rgs[u] for u in want}
        shader = {p.unit: (shs[p.unit] if shs[p.unit].shape[0] == n else
                           np.zeros((n, 4), np.float32)) for p in plans
                  if p.shader and (p.fetch or p.operation == "PASS_THROUGH"
                                   or (p.operation == "DOT_PRODUCT" and p.dot))}
        return TextureShaderResult(rgba, shader, keep, depth_out if has_dr else in_depth,
                                   consistent, None, texenv)

    def shade(self, frags, textures, *, engine: str = "numba", outputs=None):
        """Run on a :class:`gpuemu.pipeline.fragments.Fragments` batch.

        Returns
        -------
        TextureShaderResult
            Its ``.registers()`` are the combiners' ``tex0``..``tex3`` inputs, ``.keep`` the
            fragments that survive CULL_FRAGMENT / depth replace, ``.depth`` the new depth.
        """
        texcoords = {u: frags.attrs[f"TEX{u}"] for u in range(len(self.program.stages))
                     if f"TEX{u}" in frags.attrs}
        if not texcoords:
            texcoords = {0: np.tile(np.array([0, 0, 0, 1], np.float32), (len(frags), 1))}
        return self.run(texcoords, textures, engine=engine, depth=frags.z,
                        lods=dict(frags.lod), outputs=outputs)
