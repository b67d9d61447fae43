"""The :class:`AtiFragmentShader` object: a checked ``!!ATIfs1.0`` program and its executors."""
from __future__ import annotations

import numpy as np

from ..texture.texture import without_compare
from ..lang.terms import evaluate
from . import ir, semantics as sem
from .formatter import format_program
from .interpreter import run_pass_interpreter
from .plan import make_plan

__all__ = ["AtiFragmentShader", "route_coordinates", "PRECISIONS", "ENGINES", "CND0_MODES"]

PRECISIONS = ("float", "hardware")
ENGINES = ("numpy", "numba")
CND0_MODES = ("ge", "gt")


def route_coordinates(v: np.ndarray, swizzle: str) -> np.ndarray:
    """The three components a routing instruction takes from ``v`` (AFS Table 3.20).

    Parameters
    ----------
    v : float32 (4, n)
        s, t, r, q (a texture coordinate set) or r, g, b, a (a pass-1 register).
    swizzle : {"str", "stq", "str_dr", "stq_dq"}

    Returns
    -------
    float32 (4, n)
        The selected (projected) components and a 4th component of 0 (undefined in the
        spec; Mesa's choice).
    """
    out = np.zeros_like(v, dtype=np.float32)
    with np.errstate(divide="ignore", invalid="ignore"):
        for k, term in enumerate(sem.ROUTE_SWIZZLES[swizzle]):   # AFS Table 3.20
            out[k] = evaluate(term, [v], sem.CONSTANTS)
    return out


class AtiFragmentShader:
    """An ATI_fragment_shader program (Radeon 8500), as given by ATI_text_fragment_shader.

    Parameters
    ----------
    program : gpuemu.afs.ir.Program

    Notes
    -----
    Values the spec leaves undefined are 0: the registers at the start of each pass (except
    what the pass's routing writes), the 4th component written by PassTexCoord, constants
    bound to parameters that were never set. Constants are clamped to [0, 1] (values outside
    are undefined). Every register write is clamped to [-8, 8].
    """

    #: The shader replaces texture application and texenv only; the context applies color
    #: sum and fog to its output (ATI_text_fragment_shader 3.10, FAITHFULNESS 61).
    replaces_color_sum_and_fog = False

    def __init__(self, program: ir.Program):
        self.program = program
        self._plan = make_plan(program)

    def __repr__(self) -> str:
        return f"AtiFragmentShader({len(self.program.passes)} pass(es))"

    @property
    def text(self) -> str:
        return format_program(self.program)

    @property
    def texture_units(self) -> tuple:
        """The texture units the program samples (SampleMap destinations), sorted."""
        return tuple(sorted({r.dst for p in self.program.passes for r in p.routes
                             if r.op == "SampleMap"}))

    def constant_values(self, constants=None, env=None, local=None) -> np.ndarray:
        """CON_0..7 as float32 (8, 4).

        Parameters
        ----------
        constants : dict int -> (4,), optional
            Direct values for c<k> (override the text's binding).
        env, local : dict int -> (4,), optional
            program.env[i] / program.local[i] parameters (ProgramEnv/LocalParameter4fARB).

        Notes
        -----
        A literal with fewer than 4 components (fill rule unspecified, FAITHFULNESS 70) is
        filled with 0 for the missing components.
        """
        out = np.zeros((ir.NUM_CONSTANTS, 4), np.float32)
        for b in self.program.constants:
            if b.kind == "literal":
                vals = list(b.values) + [0.0] * (4 - len(b.values))
            else:
                table = env if b.kind == "env" else local
                vals = (table or {}).get(b.param, (0.0, 0.0, 0.0, 0.0))
            out[b.index] = np.asarray(vals, np.float32)
        for k, v in (constants or {}).items():
            out[int(k)] = np.asarray(v, np.float32)
        return np.clip(out, 0.0, 1.0).astype(np.float32)

    def run(self, texcoords: dict | None = None, textures: dict | None = None, *, colors: dict | None = None,
            constants: dict | None = None, env: dict | None = None, local: dict | None = None,
            precision: str = "float", engine: str = "numpy", cnd0: str = "ge",
            n: int | None = None, record: bool = False):
        """Shade a batch of fragments.

        Parameters
        ----------
        texcoords : dict int -> array_like (N, 4)
            Texture coordinate set k (s, t, r, q) per fragment, interpolated each on its own.
        textures : dict int -> Texture
            Texture bound to unit k (SampleMap r<k> samples unit k); sampled with
            ``tex.sample(coords (N, 3))`` and expanded with ``to_rgba(..., "texenv")``.
        colors : dict, optional
            ``{"primary": (N, 4), "secondary": (N, 4)}`` (color0, color1).
        constants, env, local : dict, optional
            See :meth:`constant_values`.
        precision : {"float", "hardware"}
            ``"hardware"`` quantizes every register write, constant and color to 16-bit
            fixed point with 12 fraction bits (:func:`~gpuemu.afs.semantics.quantize12`).
        engine : {"numpy", "numba"}
            Interpreter or compiled ALU kernels (bit-identical).
        cnd0 : {"ge", "gt"}
            CND0 as the spec has it since rev 1.3 (``a3 >= 0``) or before (``a3 > 0``, as on
            the Weiler 2002 slides).
        n : int, optional
            Number of fragments when no array argument fixes it.
        record : bool
            Also return a trace (interpreter, every op computed): per pass, the registers
            after routing and after each pair, float32 (6, N, 4) each.

        Returns
        -------
        rgba : float32 (N, 4)
            r0 at the end of the output pass (the fragment color before fog and color sum).
        trace : list of dict
            Only with ``record=True``: ``{"pass": p, "pair": k or "routing", "registers"}``.
        """
        if precision not in PRECISIONS:
            raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
        if engine not in ENGINES:
            raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
        if cnd0 not in CND0_MODES:
            raise ValueError(f"cnd0 must be one of {CND0_MODES}, got {cnd0!r}")
        hardware = precision == "hardware"
        # AFS "Interactions with ARB_shadow": the GL behaves as if TEXTURE_COMPARE_MODE_ARB
        # is NONE while the shader is enabled
        textures = {k: without_compare(v) for k, v in (textures or {}).items()}
        arrays = {}
        for k, v in (texcoords or {}).items():
            arrays[f"texcoord {k}"] = np.asarray(v, np.float32)
        for k, v in (colors or {}).items():
            if k not in ("primary", "secondary"):
                raise ValueError(f"colors keys are 'primary' and 'secondary', not {k!r}")
            arrays[f"{k} color"] = np.asarray(v, np.float32)
        for name, a in arrays.items():
            if a.ndim != 2 or a.shape[1] != 4:
                raise ValueError(f"{name} must have shape (N, 4), got {a.shape}")
            if n is None:
                n = a.shape[0]
            elif a.shape[0] != n:
                raise ValueError(f"{name} has {a.shape[0]} fragments, expected {n}")
        if n is None:
            raise ValueError("cannot tell the number of fragments: pass texcoords, colors or n")
        store = sem.resolver(hardware, cnd0)
        q = store("store") or (lambda x: x)
        consts = self.constant_values(constants, env, local)
        if hardware:
            consts = q(consts)
        col = np.zeros((2, 4, n), np.float32)
        for k, name in enumerate(("primary", "secondary")):
            if colors and name in colors:
                col[k] = q(np.asarray(colors[name], np.float32).T)
        tc = {int(k): np.ascontiguousarray(np.asarray(v, np.float32).T)
              for k, v in (texcoords or {}).items()}
        if engine == "numba" and not record:
            fused = self._run_fused(texcoords or {}, textures, col, consts, hardware, cnd0, n)
            if fused is not None:
                return fused
        regs = np.zeros((ir.NUM_REGISTERS, 4, n), np.float32)
        trace = [] if record else None
        for pi, (p, plan) in enumerate(zip(self.program.passes, self._plan)):
            if record:
                plan = type(plan)((True,) * len(p.routes), None)
            new = np.zeros_like(regs)
            for r, on in zip(p.routes, plan.routes):
                if not on:
                    continue
                if r.src_kind == "t":
                    if r.src not in tc:
                        raise ValueError(f"{r.op} r{r.dst}, t{r.src}.{r.swizzle}: no texture "
                                         f"coordinate set {r.src} was given")
                    v = route_coordinates(tc[r.src], r.swizzle)
                else:
                    v = route_coordinates(regs[r.src], r.swizzle)
                if r.op == "SampleMap":
                    v = self.sample_route(textures, r, v)
                new[r.dst] = evaluate(sem.ROUTE_STORE, [[v]], sem.CONSTANTS, store)
            regs = new
            if record:
                trace.append({"pass": pi, "pair": "routing",
                              "registers": regs.transpose(0, 2, 1).copy()})
                steps = []
                regs = run_pass_interpreter(p, None, regs, consts, col, hardware, cnd0, steps)
                trace.extend({"pass": pi, **st} for st in steps)
            elif engine == "numpy":
                regs = run_pass_interpreter(p, plan, regs, consts, col, hardware, cnd0)
            else:
                from .compiler import run_pass_compiled
                regs = run_pass_compiled(p, plan, regs, consts, col, hardware, cnd0)
        out = np.ascontiguousarray(regs[0].T)
        return (out, trace) if record else out

    def _run_fused(self, texcoords, textures, col, consts, hardware, cnd0, n):
        """The whole program in one Numba kernel (routing and per-lane texture lookups
        included), when every sampled texture offers ``packed()``; else None."""
        from .compiler import TEXENV_RGBA, compile_program
        sets, units = set(), {}
        for p, plan in zip(self.program.passes, self._plan):
            for r, on in zip(p.routes, plan.routes):
                if not on:
                    continue
                if r.src_kind == "t":
                    if r.src not in texcoords:
                        raise ValueError(f"{r.op} r{r.dst}, t{r.src}.{r.swizzle}: no texture "
                                         f"coordinate set {r.src} was given")
                    sets.add(r.src)
                if r.op == "SampleMap":
                    tex = textures.get(r.dst)
                    if tex is None:
                        raise ValueError(f"SampleMap r{r.dst} samples texture unit {r.dst}, "
                                         f"but no texture is bound to unit {r.dst}")
                    if not hasattr(tex, "packed") or tex.base_format not in TEXENV_RGBA:
                        return None
                    units[r.dst] = tex
        packed = []
        for u in sorted(units):
            try:
                pk = units[u].packed()
            except ValueError as exc:
                raise ValueError(f"SampleMap r{u}: the texture on unit {u} cannot be "
                                 f"sampled: {exc}") from exc
            packed += [pk.texels, pk.levels, pk.iparams, pk.fparams]
        sets = tuple(sorted(sets))
        fn = compile_program(self.program, self._plan, hardware, cnd0, sets,
                             {u: t.base_format for u, t in units.items()})
        tcs = [np.ascontiguousarray(texcoords[k], np.float32) for k in sets]
        out = np.empty((n, 4), np.float32)
        fn(*tcs, np.ascontiguousarray(col[0].T), np.ascontiguousarray(col[1].T), consts,
           *packed, out)
        return out

    @staticmethod
    def sample_route(textures: dict, r: ir.Route, coords: np.ndarray) -> np.ndarray:
        """The SampleMap of route ``r``: texture unit ``r.dst`` of ``textures`` sampled at
        ``coords`` (float32 (4, N), s t r used), as both engines do it; float32 (4, N).
        Public for the debugger (gpuemu.debugger.trace)."""
        tex = without_compare(textures.get(r.dst))
        if tex is None:
            raise ValueError(f"SampleMap r{r.dst} samples texture unit {r.dst}, but no texture "
                             f"is bound to unit {r.dst}")
        try:
            values = tex.sample(np.ascontiguousarray(coords[:3].T), lod=None)
        except ValueError as exc:       # e.g. IncompleteTextureError
            raise ValueError(f"SampleMap r{r.dst}: the texture on unit {r.dst} cannot be "
                             f"sampled: {exc}") from exc
        values = np.asarray(values, np.float32)
        # FRAGMENT_SHADER_ATI replaces texenv, so a texel reaches the register as the texture
        # environment would see it (ALPHA -> (0, 0, 0, A)).
        from ..texture.rgba import to_rgba
        return np.ascontiguousarray(to_rgba(values, tex.base_format, "texenv").T)

    def shade(self, frags, textures: dict | None = None, *, precision: str = "float",
              engine: str = "numpy", cnd0: str = "ge", constants=None, env=None, local=None):
        """Fragment shading for the pipeline (FRAGMENT_SHADER_ATI replaces texenv).

        Parameters
        ----------
        frags : gpuemu.pipeline.fragments.Fragments
            ``attrs["TEX0".."TEX5"]`` (s, t, r, q each interpolated on its own),
            ``attrs["COL0"]``, ``attrs["COL1"]``.
        textures : dict int -> Texture

        Returns
        -------
        rgba : float32 (N, 4)
            r0; the context applies color sum and fog to it afterwards (FAITHFULNESS 61,
            :func:`gpuemu.pipeline.texenv.color_sum_and_fog`).
        keep : bool (N,)
            All True (the shader has no kill).
        """
        n = len(frags)
        tc = {k: frags.attrs[f"TEX{k}"] for k in range(ir.NUM_TEXTURE_UNITS)
              if f"TEX{k}" in frags.attrs}
        colors = {}
        if "COL0" in frags.attrs:
            colors["primary"] = frags.attrs["COL0"]
        if "COL1" in frags.attrs:
            colors["secondary"] = frags.attrs["COL1"]
        rgba = self.run(tc, textures, colors=colors, constants=constants, env=env, local=local,
                        precision=precision, engine=engine, cnd0=cnd0, n=n)
        return rgba, np.ones(n, bool)
