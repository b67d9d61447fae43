"""The :class:`FragmentProgram` object: a checked ``!!ARBfp1.0`` program and its executors.

>>> fp = gpuemu.arbfp.assemble(text)                                  # doctest: +SKIP
>>> res = fp.run({"texcoord0": st}, {0: tex}, local={0: (1, 0, 0, 1)})  # doctest: +SKIP
>>> res.color.shape, res.keep.shape                                   # doctest: +SKIP
((N, 4), (N,))
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from . import compiler, interpreter, ir, ops
from .formatter import format_instruction
from .params import lod_matters, resolve_params, state_vector
from .parser import DEFAULT_LIMITS, Limits, resources

__all__ = ["prepare_inputs", "FragmentProgram", "BoundFragmentProgram", "FragmentResult", "TraceRecord",
           "ENGINES", "resolve_params",
           "state_vector", "attribute_name"]

ENGINES = ("numpy", "numba")
_XYZW = "xyzw"


# ---------------------------------------------------------------------------------------------
# inputs
# ---------------------------------------------------------------------------------------------

def attribute_name(key: str) -> str:
    """Canonical attribute binding for an input key.

    Accepted: ``"fragment.texcoord[n]"``, ``"texcoord[n]"``, ``"texcoordn"``, ``"texcoord"``
    (set 0), ``"fragment.color"``, ``"color"``, ``"color.primary"``, ``"color.secondary"``,
    ``"position"``, ``"fogcoord"`` (with or without the ``fragment.`` prefix).
    """
    k = str(key)
    if k.startswith("fragment."):
        k = k[len("fragment."):]
    if k in ("color", "color.primary", "primary"):
        return "fragment.color.primary"
    if k in ("color.secondary", "secondary"):
        return "fragment.color.secondary"
    if k in ("position", "fogcoord"):
        return "fragment." + k
    m = re.fullmatch(r"texcoord(?:\[(\d+)\]|(\d+))?", k)
    if m:
        n = int(m.group(1) or m.group(2) or 0)
        return f"fragment.texcoord[{n}]"
    raise ValueError(f"unknown fragment attribute {key!r}; use fragment.texcoord[n], "
                     f"texcoordN, color, color.primary, color.secondary, position or fogcoord")


def prepare_inputs(program: ir.Program, inputs, n: int | None) -> tuple:
    """-> (list of float32 (N, 4) per program attribute, N)."""
    given = {}
    for key, value in (inputs or {}).items():
        name = attribute_name(key)
        if name in given:
            raise ValueError(f"fragment attribute {name} given twice")
        a = np.asarray(value)
        if not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
            raise ValueError(f"fragment attribute {key!r} must be numeric, not {a.dtype}")
        if a.ndim == 1:
            a = a[:, None]
        if a.ndim != 2 or not 1 <= a.shape[1] <= 4:
            raise ValueError(f"fragment attribute {key!r} must have shape (N, 4), not {a.shape}")
        if a.shape[1] == 4 and a.dtype == np.float32 and name != "fragment.fogcoord":
            full = np.ascontiguousarray(a)    # read only: no copy needed
        else:
            full = np.zeros((a.shape[0], 4), np.float32)
            full[:, 3] = 1.0
            with np.errstate(over="ignore"):
                full[:, :a.shape[1]] = a
            if name == "fragment.fogcoord":
                full[:, 1:] = (0.0, 0.0, 1.0)     # Table X.1: (f, 0, 0, 1)
        if n is None:
            n = full.shape[0]
        elif full.shape[0] != n:
            raise ValueError(f"fragment attribute {key!r} has {full.shape[0]} fragments, "
                             f"expected {n}")
        given[name] = full
    n = 0 if n is None else int(n)
    default = np.zeros((n, 4), np.float32)
    default[:, 3] = 1.0
    return [given.get(a, default) for a in program.attribs], n


# ---------------------------------------------------------------------------------------------
# results and trace
# ---------------------------------------------------------------------------------------------

@dataclass
class FragmentResult:
    """What a run produced.

    Attributes
    ----------
    color : float32 (N, 4)
        result.color as the program left it (not clamped; (0,0,0,0) if never written).
    depth : float32 (N,) or None
        result.depth.z (not clamped) if the program writes result.depth, else None.
    keep : bool (N,)
        False for fragments a KIL discarded.
    outputs : dict str -> float32 (N, 4)
        Every result register the program writes, by binding name.
    """

    color: np.ndarray
    depth: np.ndarray | None
    keep: np.ndarray
    outputs: dict


@dataclass(frozen=True)
class TraceRecord:
    """What one instruction did to one lane (mirrors :class:`gpuemu.vp.program.TraceRecord`).

    Attributes
    ----------
    step : int
    instruction : ir.Instruction
    text : str
        The instruction as text (generated names: ``t0``, ``a1``, ``p2``).
    reads : tuple of (str, numpy.ndarray (4,) float32)
        Each source register (before swizzle and negation) with its value.
    destination : str
        ``"t3"``, ``"result.color"``, or ``""`` for KIL.
    before, after : numpy.ndarray (4,) float32 or None
    killed : bool
        The fragment has been killed by this or an earlier KIL.
    nan_produced, inf_produced : bool
        A written component became NaN / +-Inf that was not before.
    """

    step: int
    instruction: ir.Instruction
    text: str
    reads: tuple
    destination: str
    before: object
    after: object
    killed: bool
    nan_produced: bool
    inf_produced: bool


def _src_name(program: ir.Program, s: ir.SrcReg) -> str:
    if s.file == "temp":
        return f"t{s.index}"
    if s.file == "attrib":
        return program.attribs[s.index]
    return program.params[s.index].text()


# ---------------------------------------------------------------------------------------------
# the program object
# ---------------------------------------------------------------------------------------------

class FragmentProgram:
    """A loaded ARB_fragment_program 1.0 program.

    Parameters
    ----------
    program : ir.Program
    limits : Limits
        The limits it was checked against (for MAX_TEXTURE_LOD_BIAS-like run-time values and
        the env/local parameter counts).

    Attributes
    ----------
    program : ir.Program
    text, source : str
    max_lod_bias : float
        MAX_TEXTURE_LOD_BIAS: TXB's fragment bias is clamped to +-this (GL 1.4 3.8.8;
        4.0, the spec's minimum, as the context uses).
    clamp_color : bool
        Result processing clamps result.color to [0, 1] (3.11.4.4, True). False models a
        floating-point render target of the time (ATI_pixel_format_float /
        NV_float_buffer pbuffers), where fragment program colors reach the framebuffer
        unclamped: what multi-pass ray casters store their intermediate results in.
    """

    max_lod_bias = 4.0
    clamp_color = True

    def __init__(self, program: ir.Program, limits: Limits = DEFAULT_LIMITS):
        if not isinstance(program, ir.Program):
            raise TypeError(f"FragmentProgram needs an ir.Program, not {type(program).__name__}")
        self.program = program
        self.limits = limits
        self.text = program.text
        self.source = program.source

    def __repr__(self) -> str:
        return (f"FragmentProgram({len(self.program.instructions)} instructions, "
                f"{self.source})")

    @property
    def resources(self) -> dict:
        """Instruction, indirection, temporary, parameter and attribute counts."""
        return resources(self.program)

    @property
    def texture_units(self) -> tuple:
        """Texture coordinate sets read and texture image units sampled (what the pipeline
        must interpolate and bind), sorted."""
        return tuple(sorted(set(self.program.texcoord_sets) | set(self.program.texture_targets)))

    @property
    def writes_depth(self) -> bool:
        """Whether the program writes result.depth: a context may test depth before shading
        (early depth test) only for programs that do not."""
        return bool(self.program.writes_depth)

    # -- execution ---------------------------------------------------------------------------
    def _setup(self, inputs, env, local, state, n):
        attribs, n = prepare_inputs(self.program, inputs, n)
        params = resolve_params(self.program, env, local, state, self.limits)
        return attribs, params, n

    def run(self, inputs, textures=None, *, env=None, local=None, state=None,
            engine: str = "numpy", lods=None, n: int | None = None,
            inline_textures: bool = False) -> FragmentResult:
        """Run the program on N fragments.

        Parameters
        ----------
        inputs : dict
            Attribute key (see :func:`attribute_name`) -> array (N, 4) (or (N, 1..3), filled
            as (., 0, 0, 1); ``fogcoord`` may be (N,)). Missing attributes read (0, 0, 0, 1).
        textures : dict int -> Texture (or dict target -> Texture), optional
            Texture image units. Missing, other-target or incomplete: (0, 0, 0, 1).
        env, local : (n, 4) array or dict int -> 4 values, optional
        state : dict, optional
            GL state for ``state.*`` bindings (:func:`state_vector`).
        engine : {"numpy", "numba"}
            Vectorised interpreter or compiled kernel; bit-identical results.
        lods : dict int -> float32 (N,), optional
            lambda' per texture image unit (None: 0, i.e. magnification / level base).
        n : int, optional
            Fragment count when ``inputs`` is empty.
        inline_textures : bool
            numba engine: inline the texture lookups into the kernel (faster lookups,
            longer compilation; same results).

        Returns
        -------
        FragmentResult
        """
        if engine not in ENGINES:
            raise ValueError(f"engine must be one of {ENGINES}, not {engine!r}")
        attribs, params, n = self._setup(inputs, env, local, state, n)
        lods = {int(k): (None if v is None else np.asarray(v, np.float32).reshape(n))
                for k, v in (lods or {}).items()}
        prog = self.program
        if engine == "numpy":
            regs = {i: np.ascontiguousarray(a.T) for i, a in enumerate(attribs)}
            st = interpreter.run(prog, regs, params, n, textures, lods, self.max_lod_bias)
            color = np.ascontiguousarray(st.outputs[0].T)
            depth4 = np.ascontiguousarray(st.outputs[1].T)
            keep = st.keep.copy()
        else:
            kernel = compiler.compile_program(prog, inline_textures)
            A = np.ascontiguousarray(np.stack(attribs) if attribs else
                                     np.zeros((0, n, 4), np.float32), dtype=np.float32)
            tex = {}
            for u in kernel.units:
                t = interpreter.texture_for(textures, u, prog.texture_targets[u])
                tex[u] = (None, 0) if t is None else \
                    (t.packed(), compiler.FORMAT_CODES[t.base_format])
            color, depth4, keep = kernel(A, params, n, tex, lods, self.max_lod_bias)
        outputs = {}
        if prog.writes_color:
            outputs["result.color"] = color
        if prog.writes_depth:
            outputs["result.depth"] = depth4
        depth = np.ascontiguousarray(depth4[:, 2]) if prog.writes_depth else None
        return FragmentResult(color, depth, keep, outputs)

    def finish(self, result: FragmentResult, fogcoord=None, state=None,
               clamp: bool | None = None) -> np.ndarray:
        """Result processing (3.11.4.4) and the fog option (3.11.4.5.1) of a run's color.

        Parameters
        ----------
        result : FragmentResult
        fogcoord : float32 (N,), optional
            The fog coordinate c (fragment.fogcoord.x); needed with a fog option.
        state : dict, optional
            For state.fog.color and state.fog.params.
        clamp : bool, optional
            Clamp to [0, 1]; None: :attr:`clamp_color`.

        Returns
        -------
        float32 (N, 4)
            result.color clamped to [0, 1] (unless ``clamp`` is False); with ARB_fog_*:
            rgb = f C + (1 - f) Cf, alpha unchanged (f clamped to [0, 1], Cf the fog colour).
        """
        clamp = self.clamp_color if clamp is None else bool(clamp)
        c = ops.saturate(result.color) if clamp else np.array(result.color, np.float32)
        fog = self.program.fog_option
        if fog is None:
            return c
        n = c.shape[0]
        fc = np.zeros(n, np.float32) if fogcoord is None else \
            np.asarray(fogcoord, np.float32).reshape(n)
        params = state_vector("state.fog.params", state).astype(np.float32)
        color = state_vector("state.fog.color", state).astype(np.float32)
        f = ops.fog_factor(fc, fog, params)
        out = c.copy()
        with np.errstate(all="ignore"):
            g = (ops.ONE - f).astype(np.float32)
            for k in range(3):
                out[:, k] = f * c[:, k] + g * color[k]
        return out

    def shade(self, frags, textures=None, *, engine: str = "numba", env=None, local=None,
              state=None, clamp_color: bool | None = None):
        """Fragment shading for the pipeline (FRAGMENT_PROGRAM_ARB replaces texturing, color
        sum and fog).

        Parameters
        ----------
        frags : gpuemu.pipeline.fragments.Fragments
            ``attrs["COL0"]``, ``["COL1"]``, ``["FOGC"]``, ``["TEX0"..]``; ``x, y, z`` give
            fragment.position = (x + 0.5, y + 0.5, z, 1): the fragments carry no clip w, so
            1/w is 1.0 (see docs/arb_fragment_program.md). ``lod[unit]`` is used as lambda',
            else the context's ``textures.lod_for(unit, texture)`` where available.
        textures : dict int -> Texture

        Returns
        -------
        rgba : float32 (N, 4)
            :meth:`finish` of result.color (clamped, fog option applied).
        keep : bool (N,)
            False for killed fragments.

        Notes
        -----
        If the program writes result.depth, ``frags.z`` is replaced in place by result.depth.z
        clamped to [0, 1] (3.11.4.4), which the depth test then uses.
        """
        n = len(frags)
        inputs = {}
        for attr, key in (("COL0", "color.primary"), ("COL1", "color.secondary"),
                          ("FOGC", "fogcoord")):
            if attr in frags.attrs:
                inputs[key] = frags.attrs[attr]
        for k in self.program.texcoord_sets:
            if f"TEX{k}" in frags.attrs:
                inputs[f"texcoord[{k}]"] = frags.attrs[f"TEX{k}"]
        if "fragment.position" in self.program.attribs:
            pos = np.empty((n, 4), np.float32)
            pos[:, 0] = np.asarray(frags.x, np.float32) + np.float32(0.5)
            pos[:, 1] = np.asarray(frags.y, np.float32) + np.float32(0.5)
            pos[:, 2] = frags.z
            pos[:, 3] = 1.0
            inputs["position"] = pos
        lods = dict(frags.lod)
        if hasattr(textures, "lod_for"):
            # lambda' of unit u from the derivatives of texture coordinate set u (s/q, t/q,
            # r/q): exact for TEX/TXP of fragment.texcoord[u], an approximation otherwise.
            for u, target in self.program.texture_targets.items():
                if u not in lods:
                    tex = interpreter.texture_for(textures, u, target)
                    if tex is not None and lod_matters(tex):
                        lam = textures.lod_for(u, tex)
                        if lam is not None:
                            lods[u] = lam
        res = self.run(inputs, textures, env=env, local=local, state=state, engine=engine,
                       lods=lods, n=n)
        fogc = frags.attrs["FOGC"][:, 0] if "FOGC" in frags.attrs else None
        rgba = self.finish(res, fogc, state, clamp_color)
        if res.depth is not None:
            # the depth is clamped and used as a window z whatever the color buffer is
            frags.z[...] = np.clip(res.depth, 0.0, 1.0)
        return rgba, res.keep

    def bind(self, *, env=None, local=None, state=None, engine: str = "numba",
             clamp_color: bool | None = None) -> "BoundFragmentProgram":
        """This program with its parameters, as a shading configuration for
        ``Context.set_fragment_shader``: an object with ``texture_units`` and
        ``shade(frags, textures)``. ``env``/``local``/``state`` are read at each draw (pass
        mutable containers to change them between draws, as ProgramEnvParameter would)."""
        if engine not in ENGINES:
            raise ValueError(f"engine must be one of {ENGINES}, not {engine!r}")
        return BoundFragmentProgram(self, env, local, state, engine, clamp_color)

    def trace(self, inputs, textures=None, *, lane: int = 0, env=None, local=None,
              state=None, lods=None, n: int | None = None) -> list:
        """Instruction-by-instruction record of one fragment (for the debugger).

        Runs the interpreter's own :func:`~gpuemu.arbfp.interpreter.step` on that lane.

        Returns
        -------
        list of TraceRecord
        """
        attribs, params, n = self._setup(inputs, env, local, state, n)
        if not 0 <= lane < max(n, 1):
            raise ValueError(f"lane {lane} outside 0..{n - 1}")
        regs = {i: np.ascontiguousarray(a[lane:lane + 1].T) for i, a in enumerate(attribs)}
        one_lods = {int(k): np.asarray(v, np.float32).reshape(n)[lane:lane + 1]
                    for k, v in (lods or {}).items() if v is not None}
        st = interpreter.new_state(self.program, regs, params, 1, textures, one_lods,
                                   self.max_lod_bias)
        out = []
        with np.errstate(all="ignore"):
            for k, ins in enumerate(self.program.instructions):
                rec = {}
                interpreter.step(st, ins, rec)
                reads = tuple((_src_name(self.program, s), v[:, 0].copy())
                              for s, v in rec["reads"])
                if ins.dst is None:
                    before = after = None
                    dest = ""
                    nan = inf = False
                else:
                    before = rec["before"][:, 0].copy()
                    after = rec["after"][:, 0].copy()
                    dest = f"t{ins.dst.index}" if ins.dst.file == "temp" else \
                        ir.OUTPUT_NAMES[ins.dst.index]
                    comps = [_XYZW.index(ch) for ch in ins.dst.mask]
                    nan = bool(np.any(np.isnan(after[comps]) & ~np.isnan(before[comps])))
                    inf = bool(np.any(np.isinf(after[comps]) & ~np.isinf(before[comps])))
                out.append(TraceRecord(k, ins, format_instruction(ins), reads, dest, before,
                                       after, not bool(st.keep[0]), nan, inf))
        return out


class BoundFragmentProgram:
    """A :class:`FragmentProgram` with its parameters: ``shade(frags, textures)`` for the
    pipeline (see :meth:`FragmentProgram.bind`)."""

    def __init__(self, program: FragmentProgram, env, local, state, engine: str,
                 clamp_color: bool | None):
        self.program = program
        self.env = env
        self.local = local
        self.state = state
        self.engine = engine
        self.clamp_color = clamp_color

    @property
    def texture_units(self) -> tuple:
        return self.program.texture_units

    @property
    def writes_depth(self) -> bool:
        """See :attr:`FragmentProgram.writes_depth` (the context's early depth test)."""
        return self.program.writes_depth

    def shade(self, frags, textures=None):
        """(rgba float32 (N, 4), keep bool (N,)); see :meth:`FragmentProgram.shade`."""
        return self.program.shade(frags, textures, engine=self.engine, env=self.env,
                                  local=self.local, state=self.state,
                                  clamp_color=self.clamp_color)

    def fused_stage(self, textures):
        """This program with the parameters and ``textures`` of the draw as a fused fragment
        stage (:func:`gpuemu.pipeline.arbfp_stage.fused_stage`): the same bits as
        :meth:`shade`. Raises :class:`gpuemu.pipeline.fused.Unsupported` where the draw must
        run staged."""
        from ..pipeline.arbfp_stage import fused_stage
        return fused_stage(self, textures)
