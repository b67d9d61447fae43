"""The :class:`VertexProgram` object: a checked program and its two executors.

>>> prog = VertexProgram(ir_program)                         # doctest: +SKIP
>>> out = prog.run({"OPOS": xyzw}, params)                   # doctest: +SKIP
>>> out["HPOS"].shape, out["HPOS"].dtype                     # doctest: +SKIP
((N, 4), dtype('float32'))
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import compiler, interpreter, ir, ops
from .tracking import ParameterFile, fixed_function_position

__all__ = ["VertexProgram", "TraceRecord", "ENGINES", "prepare_attribs", "prepare_params"]

ENGINES = ("numpy", "numba")
_XYZW = "xyzw"


def _attrib_index(key) -> int:
    if isinstance(key, str):
        k = key.upper()
        if k in ir.ATTRIB_INDEX:
            return ir.ATTRIB_INDEX[k]
        if k.startswith("V[") and k.endswith("]"):
            return _attrib_index(k[2:-1])
        if k.isdigit():
            return _attrib_index(int(k))
        raise ValueError(f"unknown vertex attribute {key!r}; use one of "
                         f"{', '.join(ir.ATTRIB_INDEX)} or an index 0..15")
    i = int(key)
    if not 0 <= i < ir.NUM_ATTRIBS:
        raise ValueError(f"vertex attribute index {key!r} outside 0..15")
    return i


def _output_index(key) -> int:
    if isinstance(key, str):
        k = key.upper()
        if k.startswith("O[") and k.endswith("]"):
            k = k[2:-1]
        if k in ir.OUTPUT_INDEX:
            return ir.OUTPUT_INDEX[k]
        raise ValueError(f"unknown vertex result register {key!r}; use one of "
                         f"{', '.join(ir.OUTPUT_NAMES)}")
    i = int(key)
    if not 0 <= i < len(ir.OUTPUT_NAMES):
        raise ValueError(f"vertex result register index {key!r} outside 0..14")
    return i


def prepare_attribs(inputs, flush: bool = True) -> tuple:
    """Attribute arrays -> ({index: (n, 4) float32 C-contiguous}, n).

    ``flush=False`` leaves denormals in place (the compiled kernel flushes what it loads):
    float32 C-contiguous (N, 4) arrays are then passed on without a copy.
    """
    attribs = {}
    n = None
    for key, value in (inputs or {}).items():
        i = _attrib_index(key)
        if i in attribs:
            raise ValueError(f"vertex attribute {i} given twice")
        a = np.asarray(value)
        if a.ndim == 1:
            a = a[:, None]
        if a.ndim != 2 or not 1 <= a.shape[1] <= 4:
            raise ValueError(f"vertex attribute {key!r} must have shape (N, 4) (or (N, 1..3)), "
                             f"not {a.shape}")
        if not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
            raise ValueError(f"vertex attribute {key!r} must be numeric, not {a.dtype}")
        if a.shape[1] < 4:
            # VertexAttrib1/2/3: missing components are (., 0, 0, 1) (FAITHFULNESS 1)
            full = np.zeros((a.shape[0], 4), np.float64)
            full[:, 3] = 1.0
            full[:, : a.shape[1]] = a
            a = full
        if n is None:
            n = a.shape[0]
        elif a.shape[0] != n:
            raise ValueError(f"vertex attribute {key!r} has {a.shape[0]} vertices, others {n}")
        if flush:
            attribs[i] = np.ascontiguousarray(ops.flush_denormals(a))
        else:
            with np.errstate(all="ignore"):
                attribs[i] = np.ascontiguousarray(a, dtype=np.float32)
    return attribs, (0 if n is None else n)


def prepare_params(params) -> np.ndarray:
    """Program parameters (None, a ParameterFile or (96, 4) float) -> float32 (96, 4) flushed,
    as every engine takes them."""
    if params is None:
        return np.zeros((ir.NUM_PARAMS, 4), np.float32)
    if isinstance(params, ParameterFile):
        params = params.values
    p = np.asarray(params)
    if p.shape != (ir.NUM_PARAMS, 4):
        raise ValueError(f"program parameters must have shape (96, 4), not {p.shape}")
    return np.ascontiguousarray(ops.flush_denormals(p))


def _check_engine(engine: str) -> None:
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, not {engine!r}")


@dataclass(frozen=True)
class TraceRecord:
    """What one instruction did to one lane.

    Attributes
    ----------
    step : int
        Instruction number (0-based).
    instruction : ir.Instruction
    reads : tuple of (str, numpy.ndarray (4,) float32)
        Each source as written (``"c[A0.x+18]"``) with the register value it read (before
        swizzle and negation; (0,0,0,0) for an out-of-range relative read).
    destination : str
        ``"R3"``, ``"o[TEX0]"``, ``"c[4]"`` or ``"A0.x"``.
    before, after : numpy.ndarray (4,) float32, or int for A0.x
        The destination register before and after the instruction.
    a0 : int
        A0.x after the instruction.
    nan_produced, inf_produced : bool
        A written component became NaN / +-Inf that was not before.
    out_of_range : bool
        A relative read fell outside c[0..95] and read (0,0,0,0).
    relative_index : int or None
        A0.x + offset of the relative read, if any.
    """

    step: int
    instruction: ir.Instruction
    reads: tuple
    destination: str
    before: object
    after: object
    a0: int
    nan_produced: bool
    inf_produced: bool
    out_of_range: bool
    relative_index: int | None


def _src_text(src: ir.SrcReg) -> str:
    if src.file == "v":
        return f"v[{ir.ATTRIB_NAMES.get(src.index, src.index)}]"
    if src.file == "R":
        return f"R{src.index}"
    if src.relative:
        k = src.index
        return "c[A0.x]" if k == 0 else (f"c[A0.x+{k}]" if k > 0 else f"c[A0.x-{-k}]")
    return f"c[{src.index}]"


def _dst_text(d: ir.DstReg) -> str:
    if d.file == "R":
        return f"R{d.index}"
    if d.file == "o":
        return f"o[{ir.OUTPUT_NAMES[d.index]}]"
    if d.file == "c":
        return f"c[{d.index}]"
    return "A0.x"


class VertexProgram:
    """A loaded NV_vertex_program 1.0/1.1 or VSP1.0 program.

    Parameters
    ----------
    program : ir.Program
        Checked IR (from :func:`gpuemu.vp.parse`).

    Attributes
    ----------
    program : ir.Program
    kind : str
        ``"VP1.0"``, ``"VP1.1"`` or ``"VSP1.0"``.
    text, source : str
        The original text and its name.
    """

    def __init__(self, program: ir.Program):
        if not isinstance(program, ir.Program):
            raise TypeError(f"VertexProgram needs an ir.Program, not {type(program).__name__}")
        self.program = program
        self.kind = program.kind
        self.text = program.text
        self.source = program.source

    def __repr__(self) -> str:
        return f"VertexProgram({self.kind}, {len(self.program.instructions)} instructions, {self.source})"

    # -- static properties -------------------------------------------------------------------
    @property
    def written_outputs(self) -> frozenset:
        """Names of the output registers some instruction writes."""
        return frozenset(ir.OUTPUT_NAMES[i.dst.index] for i in self.program.instructions
                         if i.dst.file == "o")

    @property
    def used_outputs(self) -> frozenset:
        """Outputs the vertex stage receives from the program: the written ones, plus HPOS
        for position-invariant programs (the GL computes it)."""
        out = set(self.written_outputs)
        if self.program.position_invariant:
            out.add("HPOS")
        return frozenset(out)

    @property
    def used_params(self) -> frozenset:
        """Absolute c[] indices read; all of 0..95 if any relative read (or VSP write)."""
        used = set()
        for ins in self.program.instructions:
            for s in ins.srcs:
                if s.file == "c":
                    if s.relative:
                        return frozenset(range(ir.NUM_PARAMS))
                    used.add(s.index)
        return frozenset(used)

    @property
    def written_params(self) -> frozenset:
        """c[] indices a VSP1.0 program writes."""
        return frozenset(i.dst.index for i in self.program.instructions if i.dst.file == "c")

    @property
    def used_attribs(self) -> frozenset:
        """Attribute register indices read (plus 0 for a position-invariant program)."""
        used = {s.index for ins in self.program.instructions for s in ins.srcs if s.file == "v"}
        if self.program.position_invariant:
            used.add(0)
        return frozenset(used)

    # -- execution ---------------------------------------------------------------------------
    def _consumed(self, outputs) -> list:
        if outputs is None:
            names = set(self.written_outputs) | {"HPOS"}
            return sorted(ir.OUTPUT_INDEX[k] for k in names)
        return sorted({_output_index(k) for k in outputs})

    def run(self, inputs, params=None, *, engine: str = "numpy", outputs=None,
            rounding: str = "nearest", modelview=None, projection=None,
            parallel: bool = False) -> dict:
        """Run the vertex program on N vertices.

        Parameters
        ----------
        inputs : dict
            Attribute name (``"OPOS"``, ``"NRML"``, ``"TEX0"``, ...) or index 0..15 ->
            array (N, 4) of any float dtype ((N, 1..3) is filled as VertexAttrib1/2/3 does).
            Converted to float32 with denormals flushed; missing attributes are (0,0,0,1).
        params : numpy.ndarray (96, 4) or ParameterFile, optional
            c[0..95]; None gives zeros.
        engine : {"numpy", "numba"}
            Vectorised interpreter or compiled kernel; the results are bit-identical.
        outputs : iterable of str, optional
            Output names the caller consumes; None = every written output and HPOS.
            Instructions that reach none of them are skipped (dead-code elimination).
        rounding : {"nearest", "zero"}
            IEEE round-to-nearest (default) or the spec's round-toward-zero for + - *.
        modelview, projection : array_like (4, 4), optional
            For NV_position_invariant programs HPOS = P·(M·v[OPOS]) computed by
            :func:`gpuemu.vp.tracking.fixed_function_position`. When omitted, the matrices
            of ``params`` if it is a :class:`ParameterFile`, else identity (the GL's
            initial matrices).
        parallel : bool
            numba engine only: ``prange`` over vertices (identical results).

        Returns
        -------
        dict str -> numpy.ndarray (N, 4) float32
            The consumed outputs (unwritten ones are (0, 0, 0, 1)).
        """
        if self.program.is_state_program:
            raise ValueError(f"{self.source}: a !!VSP1.0 program is run with execute(), not run()")
        _check_engine(engine)
        ops._check_rounding(rounding)
        # the kernel flushes the attributes it loads: no flushed copy for the numba engine
        attribs, n = prepare_attribs(inputs, flush=engine == "numpy")
        consumed = self._consumed(outputs)
        p = prepare_params(params)
        hpos = ir.OUTPUT_INDEX["HPOS"]
        if engine == "numpy":
            got = interpreter.run(self.program, attribs, p, n, consumed, rounding)
        else:
            kernel = compiler.compile_program(self.program, consumed, rounding, parallel)
            got = kernel(attribs, p, n)
        result = {}
        for j in consumed:
            arr = got.get(j)
            if arr is None:
                arr = np.zeros((n, 4), np.float32)
                arr[:, 3] = 1.0
            result[ir.OUTPUT_NAMES[j]] = arr
        if self.program.position_invariant and hpos in consumed:
            if modelview is None or projection is None:
                mats = params.matrices if isinstance(params, ParameterFile) else {}
                eye = np.eye(4, dtype=np.float32)
                modelview = mats.get("MODELVIEW", eye) if modelview is None else modelview
                projection = mats.get("PROJECTION", eye) if projection is None else projection
            pos = attribs.get(0)
            if pos is not None:
                pos = ops.flush_denormals(pos)
            else:
                pos = np.tile(np.array([0, 0, 0, 1], np.float32), (n, 1))
            result["HPOS"] = fixed_function_position(pos, modelview, projection)
        return result

    def execute(self, params, v0=(0.0, 0.0, 0.0, 0.0), *, engine: str = "numpy",
                rounding: str = "nearest") -> np.ndarray:
        """ExecuteProgramNV for a VSP1.0 program: ``v[0] = v0``; returns the new c[0..95].

        Parameters
        ----------
        params : numpy.ndarray (96, 4) or ParameterFile
            Not modified (use :meth:`ParameterFile.execute_program` for the GL's in-place
            update with its tracked-register check).
        v0 : array_like (4,)

        Returns
        -------
        numpy.ndarray (96, 4) float32
        """
        if not self.program.is_state_program:
            raise ValueError(f"{self.source}: execute() runs !!VSP1.0 programs; use run()")
        _check_engine(engine)
        ops._check_rounding(rounding)
        p = prepare_params(params)
        v = ops.flush_denormals(np.asarray(v0, np.float64).reshape(4))
        if engine == "numpy":
            return interpreter.execute_state_program(self.program, p, v, rounding)
        kernel = compiler.compile_program(self.program, (), rounding, False)
        out = p.copy()
        kernel({0: v.reshape(1, 4)}, out, 1)
        return out

    def trace(self, inputs, params=None, *, lane: int = 0, rounding: str = "nearest",
              v0=None) -> list:
        """Instruction-by-instruction record of one lane (for the debugger).

        Runs the interpreter's own :func:`~gpuemu.vp.interpreter.step` (the same per-op
        functions) on that lane, without dead-code elimination.

        Parameters
        ----------
        inputs : dict
            As for :meth:`run` (for a VSP1.0 program: ignored, use ``v0``).
        params : numpy.ndarray (96, 4) or ParameterFile, optional
        lane : int
            Which vertex.
        v0 : array_like (4,), optional
            v[0] of a VSP1.0 program.

        Returns
        -------
        list of TraceRecord
        """
        ops._check_rounding(rounding)
        p = prepare_params(params).copy()
        if self.program.is_state_program:
            attribs = {0: ops.flush_denormals(np.asarray(v0 if v0 is not None else (0, 0, 0, 0),
                                                         np.float64).reshape(1, 4))}
            n = 1
            lane = 0
        else:
            attribs, n = prepare_attribs(inputs)
        if not 0 <= lane < max(n, 1):
            raise ValueError(f"lane {lane} outside 0..{n - 1}")
        one = {i: np.ascontiguousarray(a[lane:lane + 1].T) for i, a in attribs.items()}
        state = interpreter.new_state(one, p, 1, rounding)
        records = []
        with np.errstate(all="ignore"):
            for k, ins in enumerate(self.program.instructions):
                want = frozenset(_XYZW.index(ch) for ch in ins.dst.mask)
                rec = {}
                interpreter.step(state, ins, want, rec)
                reads = []
                oor = False
                rel = None
                for src, info in rec["reads"]:
                    reg = np.array([np.asarray(info["register"][c]).reshape(-1)[0] for c in range(4)],
                                   np.float32)
                    reads.append((_src_text(src), reg))
                    if "out_of_range" in info:
                        oor = oor or bool(info["out_of_range"][0])
                        rel = int(info["index"][0])
                if ins.dst.file == "A":
                    before = int(rec["before"][0])
                    after = int(rec["after"][0])
                    nan = inf = False
                else:
                    before = rec["before"][:, 0].copy()
                    after = rec["after"][:, 0].copy()
                    comps = [_XYZW.index(ch) for ch in ins.dst.mask]
                    nan = bool(np.any(np.isnan(after[comps]) & ~np.isnan(before[comps])))
                    inf = bool(np.any(np.isinf(after[comps]) & ~np.isinf(before[comps])))
                records.append(TraceRecord(k, ins, tuple(reads), _dst_text(ins.dst), before, after,
                                           int(state.a0[0]), nan, inf, oor, rel))
        return records
