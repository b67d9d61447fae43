"""An ARB fragment program as a fused fragment stage.

:func:`fused_stage` turns a :class:`~gpuemu.arbfp.program.BoundFragmentProgram` and the
textures bound now into a :class:`~gpuemu.pipeline.fused.FusedStage`: the program's own lane
code (:func:`gpuemu.arbfp.compiler.lane_source`, the lines the staged kernel loops over)
with the fused kernel's names, preceded by the attribute loads
:meth:`FragmentProgram.shade <gpuemu.arbfp.program.FragmentProgram.shade>` performs and
followed by its result processing (:meth:`~gpuemu.arbfp.program.FragmentProgram.finish`), the
same float32 operations in the same order:

* ``fragment.color.primary`` / ``.secondary`` / ``fragment.texcoord[n]``: the interpolated
  ``COL0`` / ``COL1`` / ``TEXn`` components;
* ``fragment.fogcoord``: ``(FOGC.x, 0, 0, 1)`` (Table X.1);
* ``fragment.position``: ``(float32(x) + 0.5, float32(y) + 0.5, z, 1)``, z the window depth
  the staged fragments carry (``frag_z``: the polygon offset folded in for a program that
  writes result.depth) and w = 1 as in the staged engine (``Fragments`` carries no clip w;
  docs/arb_fragment_program.md, "known gap");
* result.color clamped to [0, 1] unless the binding says ``clamp_color=False``; then the
  ``ARB_fog_*`` option's factor and blend;
* ``frag_depth`` = result.depth.z clamped to [0, 1] when the program writes it (the depth the
  per-fragment operations test); ``keep`` = False where a KIL discarded the fragment.

Parameters (env, local, ``state.*``) are resolved at each draw and passed as data, so a
program's kernel is compiled once per sampler state and per-fragment-operation state.

Texture lookups are printed for their static sampler state (:mod:`gpuemu.texture.codegen`)
where it has one, else they call :func:`gpuemu.texture.kernels.sample`. The staged engine
gives a lookup lambda' from the rasterizer's derivatives (``lod_for``) only where lambda can
change the lookup (a mipmap, or different minification and magnification filters) and the
texture is not a rectangle or cube map; elsewhere it passes 0 (plus TXB's clamped bias), and
so does the lane. A draw that needs the derivatives is declined (the staged engine runs it,
the draw statistics say why): they are NumPy float32 arithmetic over whole arrays (``log2``
included) that the lane cannot reproduce bit for bit.
"""
from __future__ import annotations

import re

import numpy as np

from .lanes import LaneCode, merge_env

__all__ = ["fused_stage"]

_XYZW = "xyzw"
#: Globals the attribute loads and the result processing add (prefixed: merged with the
#: per-fragment operations' and the lookups' globals).
_ENV = {"FA_HALF": np.float32(0.5)}


def _storage(tex, texels):
    """The texel storage of a lookup (:func:`gpuemu.texture.codegen.texel_storage`): the
    8-bit table only for unsigned normalised formats, so a float texture whose contents
    happen to be multiples of 1/255 (a cleared render-to-texture target) keeps one kernel."""
    from ..texture.codegen import texel_storage

    fmt = tex.internal_format
    if fmt is not None and all(k == "u" for k in fmt.kinds):
        return texel_storage(texels)
    return texels, "f32"


def fused_stage(bound, textures):
    """The :class:`~gpuemu.pipeline.fused.FusedStage` of ``bound`` (a
    :class:`~gpuemu.arbfp.program.BoundFragmentProgram`) with ``textures`` (the context's
    ``BoundTextures``).

    Raises
    ------
    gpuemu.pipeline.fused.Unsupported
        Where the staged engine must run the draw (the message says why).
    """
    from ..arbfp import compiler, interpreter
    from ..arbfp import semantics
    from ..arbfp.params import lod_matters, resolve_params, state_vector
    from ..texture.codegen import sampler_key
    from .fused import FusedStage, Unsupported

    fp = bound.program
    prog = fp.program
    try:
        params = resolve_params(prog, bound.env, bound.local, bound.state, fp.limits)
    except Exception as exc:  # noqa: BLE001 - the staged engine reports it as it would
        raise Unsupported(f"ARB fragment program parameters: {exc}") from None

    wants = compiler.liveness(prog)
    live = [ins for ins, w in zip(prog.instructions, wants) if w]
    units = sorted({ins.unit for ins in live if ins.unit is not None})
    biased = {ins.unit for ins in live if ins.opcode == "TXB"}
    lookups, values = {}, {}
    for u in units:
        tex = interpreter.texture_for(textures, u, prog.texture_targets[u])
        if tex is None:
            lookups[u] = (None, 0)            # (0, 0, 0, 1), nothing sampled
            continue
        if lod_matters(tex) and not (getattr(tex, "rect", False) or
                                      getattr(tex, "cube", False)):
            raise Unsupported(f"ARB fragment program: texture image unit {u} needs lambda "
                              "from the rasterizer's derivatives (mipmapped, or minification "
                              "and magnification filters differ)")
        code = compiler.FORMAT_CODES.get(tex.base_format)
        if code is None:
            raise Unsupported(f"ARB fragment program: texture image unit {u} has base format "
                              f"{tex.base_format}")
        pk = tex.packed()
        texels, storage = _storage(tex, pk.texels)
        # lambda is 0 for TEX / TXP; TXB adds its clamped bias, so the filter may vary
        key = sampler_key(pk, storage, lod_constant=u not in biased)
        comps = [e for e in compiler.EXPANSION[code] if not isinstance(e, str)]
        if key is not None and (not comps or max(comps) < key.ncomp):
            lookups[u] = (key, code)
            values.update({f"fa_x{u}_tx": texels, f"fa_x{u}_lv": pk.levels,
                           f"fa_x{u}_fp": pk.fparams})
        else:
            values.update({f"fa_tx{u}": pk.texels, f"fa_lv{u}": pk.levels,
                           f"fa_ip{u}": pk.iparams, f"fa_fq{u}": pk.fparams,
                           f"fa_fm{u}": np.int64(code)})

    lane = LaneCode()
    pre = []
    sources = {}

    def attrib(index: int, comp: int) -> str:
        name = prog.attribs[index]
        if name == "fragment.position":
            if comp == 3:
                return "ONE"
            if comp == 2:
                lane.inputs["frag_z"] = "window depth"
                return "frag_z"
            loc = f"fa_pos{_XYZW[comp]}"
            if loc not in sources:
                src = "frag_x" if comp == 0 else "frag_y"
                lane.inputs[src] = "pixel"
                sources[loc] = f"{loc} = np.float32({src}) + FA_HALF"
            return loc
        if name == "fragment.fogcoord":
            if comp:
                return "ONE" if comp == 3 else "ZERO"
            attr = "FOGC"
        elif name == "fragment.color.primary":
            attr = "COL0"
        elif name == "fragment.color.secondary":
            attr = "COL1"
        else:
            m = re.fullmatch(r"fragment\.texcoord\[(\d+)\]", name)
            if m is None:       # pragma: no cover - the parser knows no other binding
                raise Unsupported(f"ARB fragment program attribute {name}")
            attr = f"TEX{m.group(1)}"
        lane.inputs[f"a_{attr}_{comp}"] = attr
        return f"a_{attr}_{comp}"

    names = compiler.LaneNames(
        attrib=attrib, param="fa_P[{index}, {comp}]", lod="ZERO",
        texture=("fa_tx{unit}", "fa_lv{unit}", "fa_ip{unit}", "fa_fq{unit}", "fa_fm{unit}"),
        max_bias="fa_maxb", color="fa_o0_{comp}", depth="fa_o1_{comp}", keep="keep",
        prefix="fa_", lane="fa_i")
    src = compiler.lane_source(prog, names, lookups=lookups)
    if "fa_P" in src.data_args:
        values["fa_P"] = params
    if "fa_maxb" in src.data_args:
        values["fa_maxb"] = np.float32(fp.max_lod_bias)
    pre += list(sources.values())

    # result processing (FragmentProgram.finish)
    clamp = fp.clamp_color if bound.clamp_color is None else bool(bound.clamp_color)
    post = [f"fa_c{k} = saturate(fa_o0_{_XYZW[k]})" if clamp else f"fa_c{k} = fa_o0_{_XYZW[k]}"
            for k in range(4)]
    fog = prog.fog_option
    args = list(src.data_args)
    if fog is not None:
        lane.inputs["a_FOGC_0"] = "FOGC"
        fp_ = state_vector("state.fog.params", bound.state).astype(np.float32)
        fc_ = state_vector("state.fog.color", bound.state).astype(np.float32)
        values["fa_fogp"] = np.ascontiguousarray(fp_)
        values["fa_fogc"] = np.ascontiguousarray(fc_)
        args += ["fa_fogp", "fa_fogc"]
        # ops.fog_factor: d, end, 1/(end - start) as float32 scalars
        if fog == "ARB_fog_exp":
            post.append("fa_ff = ex2(-(fa_fogp[0] * a_FOGC_0) * FA_LOG2E)")
        elif fog == "ARB_fog_exp2":
            post += ["fa_dc = fa_fogp[0] * a_FOGC_0",
                     "fa_ff = ex2(-(fa_dc * fa_dc) * FA_LOG2E)"]
        else:
            post.append("fa_ff = (fa_fogp[2] - a_FOGC_0) * fa_fogp[3]")
        post += ["fa_ff = saturate(fa_ff)", "fa_g = ONE - fa_ff"]
        post += [f"fa_c{k} = fa_ff * fa_c{k} + fa_g * fa_fogc[{k}]" for k in range(3)]
    post += [f"col_{k} = fa_c{k}" for k in range(4)]
    lane.outputs = {f"col_{k}": "color" for k in range(4)}
    if prog.writes_depth:
        # np.clip(result.depth.z, 0, 1) (NaN stays NaN: the depth quantisation makes it 0)
        post += ["frag_depth = fa_o1_z", "if frag_depth < ZERO:", "    frag_depth = ZERO",
                 "elif frag_depth > ONE:", "    frag_depth = ONE"]
        lane.outputs["frag_depth"] = "result.depth.z"
    if any(ins.opcode == "KIL" for ins in live):
        lane.outputs["keep"] = "KIL"
    lane.body = pre + list(src.lines) + post
    lane.setup = list(src.setup)
    lane.args = args
    lane.env = merge_env(src.namespace, _ENV, {"FA_LOG2E": semantics.LOG2E})
    lane.key = ("arbfp", prog.instructions, prog.num_temps, prog.attribs, len(prog.params),
                fog, clamp, prog.writes_depth, tuple(sorted(lookups.items())),
                tuple(u for u in units if u not in lookups))
    return FusedStage(lane, values, "ARB fragment program")
