"""The :class:`RegisterCombiners` object: a checked ``!!RC1.0`` configuration and its executors."""
from __future__ import annotations

import numpy as np

from ..lang.terms import evaluate
from . import ir, semantics as sem
from .formatter import format_program
from .interpreter import run_interpreter
from .plan import REGISTER_INPUTS, make_plan

__all__ = ["RegisterCombiners", "REGISTER_INPUTS", "PRECISIONS", "ENGINES"]

PRECISIONS = ("float", "hardware")
ENGINES = ("numpy", "numba")


class RegisterCombiners:
    """A register-combiner configuration (NV_register_combiners + NV_register_combiners2).

    Parameters
    ----------
    program : gpuemu.rc.ir.Program

    Notes
    -----
    Register values the spec leaves undefined are 0 here: spare0.rgb and spare1 at stage 0,
    and a texture register whose unit supplies nothing. spare0.a starts as tex0's alpha
    (RC Table 1). An absent ``fog`` register is (0, 0, 0, 1): fog off gives fog alpha 1
    (FAITHFULNESS 91a). Secondary-color alpha is taken as given (RC2: NV2x interpolates it).
    """

    def __init__(self, program: ir.Program):
        self.program = program
        self._plan = make_plan(program)

    def __repr__(self) -> str:
        return f"RegisterCombiners({len(self.program.stages)} general combiners)"

    @property
    def text(self) -> str:
        """The configuration as ``!!RC1.0`` text (formatter output)."""
        return format_program(self.program)

    @property
    def num_general_combiners(self) -> int:
        return len(self.program.stages)

    @property
    def registers_read(self) -> frozenset:
        """Input registers (:data:`REGISTER_INPUTS` names) whose values can reach the
        output: what a caller must supply (and so interpolate); the others are never loaded
        (:mod:`gpuemu.rc.plan`). ``tex0`` is included when the initial ``spare0.a`` (texture
        0's alpha) is read."""
        from .compiler import _registers_read
        return frozenset(r for r in _registers_read(self.program) if r in REGISTER_INPUTS)

    # -- constants -----------------------------------------------------------------------
    def constants(self, overrides: dict | None = None, stage_constants: str = "clamp") -> tuple:
        """CONSTANT_COLOR0/1 as each stage reads them.

        Parameters
        ----------
        overrides : dict, optional
            ``{"const0": (4,), "const1": (4,)}`` replacing the global constants of the text.
        stage_constants : {"clamp", "frac"}
            How per-stage constants are stored: clamped to [0, 1] (RC2 rev 1.1, drivers from
            May 2003) or ``x - floor(x)`` (earlier drivers, FAITHFULNESS 60 [impl]).

        Returns
        -------
        stage_consts : float32 (num_stages, 2, 4)
        final_consts : float32 (2, 4)
            Clamped to [0, 1] when set (RC §3.8.12, RC2 rev 1.1).
        """
        p = self.program
        glob = [p.const0, p.const1]
        for k, v in (overrides or {}).items():
            glob[("const0", "const1").index(k)] = tuple(v)
        glob = np.array([g if g is not None else (0.0,) * 4 for g in glob], np.float32)
        glob = np.clip(glob, 0.0, 1.0).astype(np.float32)
        st = np.repeat(glob[None], len(p.stages), axis=0)
        if p.per_stage_constants:
            # nvparse's SetUnusedLocalConsts: a stage that defines no constant N gets the
            # global one copied into its per-stage slot.
            for s, stage in enumerate(p.stages):
                for k, v in enumerate((stage.const0, stage.const1)):
                    if v is None:
                        continue
                    v = np.array(v, np.float32)
                    if stage_constants == "frac":
                        st[s, k] = v - np.floor(v)
                    else:
                        st[s, k] = np.clip(v, 0.0, 1.0)
        return st.astype(np.float32), glob

    # -- execution -----------------------------------------------------------------------
    def _check(self, registers: dict) -> int:
        unknown = set(registers) - set(REGISTER_INPUTS)
        if unknown:
            raise ValueError(f"unknown combiner register(s) {sorted(unknown)}; expected "
                             f"some of {REGISTER_INPUTS}")
        n = None
        for k, v in registers.items():
            a = np.asarray(v)
            if a.ndim != 2 or a.shape[1] != 4:
                raise ValueError(f"register {k!r} must have shape (N, 4), got {a.shape}")
            if n is not None and a.shape[0] != n:
                raise ValueError("all registers must have the same number of fragments")
            n = a.shape[0]
        if n is None:
            raise ValueError("no registers given; pass at least one of "
                             f"{REGISTER_INPUTS} to fix the number of fragments")
        return n

    def load_registers(self, registers: dict, hardware: bool) -> dict:
        """The combiners' register load, as both engines do it: each given register
        (name -> (N, 4) float) clamped to [0, 1] on load and, with ``hardware``, quantized to
        the 9-bit register precision. Public for the debugger (gpuemu.debugger.trace).

        Returns
        -------
        dict name -> float32 (4, N)
        """
        n = self._check(registers)
        regs = {}
        for name in ir.REGISTER_SLOTS:
            if name in registers:
                v = np.asarray(registers[name], np.float32).T
                v = evaluate(sem.LOAD, [[v]], sem.CONSTANTS, sem.resolver(hardware))
                regs[name] = np.ascontiguousarray(v, np.float32)
            else:
                regs[name] = np.zeros((4, n), np.float32)
        if "fog" not in registers:
            regs["fog"][3] = 1.0
        regs["spare0"] = np.zeros((4, n), np.float32)
        regs["spare0"][3] = regs["tex0"][3]
        return regs

    def run(self, registers: dict, *, precision: str = "float", engine: str = "numpy",
            record: bool = False, constants: dict | None = None,
            stage_constants: str = "clamp"):
        """Run the general combiners and the final combiner on a batch of fragments.

        Parameters
        ----------
        registers : dict str -> array_like (N, 4)
            Initial register values by nvparse name: ``"col0"``, ``"col1"``, ``"tex0"`` ..
            ``"tex3"``, ``"fog"`` (fog color, fog factor in alpha). Clamped to [-1, 1].
        precision : {"float", "hardware"}
            ``"float"``: the spec's arithmetic in float32. ``"hardware"``: every register
            load and write quantized to NV2x's 9-bit k/255 (:func:`~gpuemu.rc.semantics.quantize9`).
        engine : {"numpy", "numba"}
            The vectorised interpreter or the compiled kernel (bit-identical results).
        record : bool
            Also return a trace (always produced by the interpreter): one dict per general
            stage with the register set after it, then the final combiner's variables.
        constants : dict, optional
            Replacement global constants ``{"const0": (4,), "const1": (4,)}``.
        stage_constants : {"clamp", "frac"}
            See :meth:`constants`.

        Returns
        -------
        rgba : float32 (N, 4)
            The final combiner output (the fragment color).
        trace : list of dict
            Only with ``record=True``.
        """
        if precision not in PRECISIONS:
            raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
        if engine not in ENGINES:
            raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
        hardware = precision == "hardware"
        if stage_constants not in ("clamp", "frac"):
            raise ValueError(f"stage_constants must be 'clamp' or 'frac', got {stage_constants!r}")
        st, fin = self.constants(constants, stage_constants)
        if hardware:
            st, fin = sem.quantize9(st), sem.quantize9(fin)
        if engine == "numba" and not record:
            self._check(registers)
            from .compiler import run_compiled
            return run_compiled(self.program, registers, np.concatenate([st, fin[None]]),
                                hardware)
        regs = self.load_registers(registers, hardware)
        if record:
            trace = []
            out = run_interpreter(self.program, regs, st, fin, hardware, None, trace)
            return np.ascontiguousarray(out.T), trace
        out = run_interpreter(self.program, regs, st, fin, hardware, self._plan)
        return np.ascontiguousarray(out.T)

    def shade(self, frags, textures=None, *, tex=None, fog=None, precision: str = "float",
              engine: str = "numpy"):
        """Fragment shading for the pipeline: the combiners replace texenv, color sum and fog.

        Parameters
        ----------
        frags : gpuemu.pipeline.fragments.Fragments
            ``attrs["COL0"]`` and ``attrs["COL1"]`` give the primary and secondary color.
        textures : dict int -> Texture, optional
            Unused here: the texture registers come from the texture units (texture shader
            RGBA results or conventional texturing), passed as ``tex``.
        tex : dict int -> float32 (N, 4), optional
            TEXTUREi register values by absolute unit number.
        fog : float32 (N, 4), optional
            Fog color and per-fragment fog factor.

        Returns
        -------
        rgba : float32 (N, 4)
        keep : bool (N,)
            All True (the combiners discard nothing).
        """
        n = len(frags)
        regs = {}
        for name, key in (("col0", "COL0"), ("col1", "COL1")):
            if key in frags.attrs:
                regs[name] = frags.attrs[key]
        for unit, v in (tex or {}).items():
            regs[f"tex{int(unit)}"] = v
        if fog is not None:
            regs["fog"] = fog
        if not regs:
            regs["col0"] = np.zeros((n, 4), np.float32)
        rgba = self.run(regs, precision=precision, engine=engine)
        return rgba, np.ones(n, bool)
