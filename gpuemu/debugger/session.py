"""From command-line arguments to a loaded program, its inputs and a trace (or a run).

:func:`open_session` is shared by ``gpuemu run`` and ``gpuemu debug`` (and by
``celproj debug-pixel`` when it hands a vertex or fragment to the debugger): it reads the
program(s), the inputs, parameters and textures, checks them against what the program reads,
and returns a :class:`Session` that can :meth:`~Session.run` every lane with an engine or
:meth:`~Session.trace` one lane.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import inputs as inp
from .sources import LoadedProgram, UsageError, load_programs
from .trace import Trace, fragment_trace, vertex_trace

__all__ = ["Session", "open_session"]


@dataclass
class Session:
    """A program with its inputs, ready to run or trace.

    Attributes
    ----------
    loaded : LoadedProgram
    n : int
        Number of lanes (vertices or fragments).
    warnings : list of str
    """

    loaded: LoadedProgram
    n: int
    vin: dict = field(default_factory=dict)
    params: object = None
    fin: dict = field(default_factory=dict)
    fprm: dict = field(default_factory=dict)
    textures: dict = field(default_factory=dict)
    precision: str = "float"
    cnd0: str = "ge"
    rounding: str = "nearest"
    warnings: list = field(default_factory=list)

    @property
    def kind(self) -> str:
        return self.loaded.kind

    def title(self) -> str:
        objs = ", ".join(_describe(o) for o in self.loaded.objects.values())
        names = " ".join(f.name for f in self.loaded.files if f.name != "<added>")
        return f"gpuemu debug: {names} ({objs})"

    def trace(self, lane: int) -> Trace:
        """Record lane ``lane`` (0-based) instruction by instruction."""
        if not 0 <= lane < self.n:
            raise UsageError(f"--lane {lane} is outside 0..{self.n - 1} (the inputs have "
                             f"{self.n} lane{'s' if self.n != 1 else ''})")
        if self.kind in ("vp", "vsp"):
            t = vertex_trace(self.loaded, self.vin, self.params, lane, self.n,
                             rounding=self.rounding)
        else:
            t = fragment_trace(self.loaded, self.fin, self.fprm, self.textures, lane,
                               precision=self.precision, cnd0=self.cnd0)
        t.notes = list(self.warnings)
        return t

    def run(self, engine: str = "numba") -> dict:
        """Run every lane with ``engine``; returns result name -> float32 (N, 4) (or (N,))."""
        objs = self.loaded.objects
        if self.kind == "vsp":
            if self.n != 1:
                raise UsageError("a !!VSP1.0 program runs once: give one v0 (or none)")
            v0 = self.vin.get(0, np.zeros((1, 4)))[0]
            c = objs["vp"].execute(self.params, v0, engine=engine, rounding=self.rounding)
            written = sorted(objs["vp"].written_params)
            return {f"c[{k}]": c[k:k + 1] for k in written}
        if self.kind == "vp":
            return objs["vp"].run(self.vin, self.params, engine=engine, rounding=self.rounding)
        fin = self.fin
        out = {}
        rgba = None
        if "ts" in objs:
            ts = objs["ts"]
            self._check_textures()
            tc = {u: np.asarray(v, np.float32) for u, v in fin["texcoords"].items()}
            if not tc:
                tc = {0: np.tile(np.array([0, 0, 0, 1], np.float32), (self.n, 1))}
            res = ts.run(tc, self.textures, engine=engine,
                         lods={u: np.asarray(v, np.float32) for u, v in fin["lods"].items()},
                         depth=np.zeros(self.n, np.float32))
            rgba = res.rgba
            for u, v in rgba.items():
                out[f"tex{u}"] = v
            out["keep"] = res.keep.astype(np.float32)
        if "rc" in objs:
            regs = {f"col{k}": np.asarray(v, np.float32) for k, v in fin["colors"].items()}
            if fin["fog"] is not None:
                regs["fog"] = np.asarray(fin["fog"], np.float32)
            if rgba is not None:
                regs.update({f"tex{u}": v for u, v in rgba.items() if u < 4})
            else:
                regs.update({f"tex{u}": np.asarray(v, np.float32)
                             for u, v in fin["texcoords"].items() if u < 4})
            if not regs:
                regs["col0"] = np.zeros((self.n, 4), np.float32)
            out["out"] = objs["rc"].run(regs, precision=self.precision, engine=engine,
                                        constants=self.fprm or None)
        if "arbfp" in objs:
            from .trace import arbfp_inputs

            fp = objs["arbfp"]
            try:
                res = fp.run(arbfp_inputs(fin), self.textures, env=self.fprm.get("env"),
                             local=self.fprm.get("local"), engine=engine,
                             lods={u: np.asarray(v, np.float32) for u, v in fin["lods"].items()},
                             n=self.n)
            except ValueError as exc:
                raise UsageError(str(exc)) from None
            out["result.color"] = res.color
            if res.depth is not None:
                out["result.depth"] = np.asarray(res.outputs["result.depth"])
            out["keep"] = res.keep.astype(np.float32)
        if "afs" in objs:
            colors = {}
            for k, name in ((0, "primary"), (1, "secondary")):
                if k in fin["colors"]:
                    colors[name] = fin["colors"][k]
            try:
                out["r0"] = objs["afs"].run(fin["texcoords"], self.textures, colors=colors,
                                            constants=self.fprm["constants"],
                                            env=self.fprm["env"], local=self.fprm["local"],
                                            precision=self.precision, engine=engine,
                                            cnd0=self.cnd0, n=self.n)
            except ValueError as exc:
                raise UsageError(str(exc)) from None
        return out

    def _check_textures(self) -> None:
        from ..ts import ir as tsir

        for u, st in enumerate(self.loaded.objects["ts"].program.stages):
            if st.operation in tsir.FETCH_TARGET and self.textures.get(u) is None:
                raise UsageError(f"texture unit {u} ({st.operation}) has no texture: give one "
                                 f"with --texture {u}=SPEC (e.g. {u}=min or {u}=table.npz)")


def open_session(programs, inputs=None, params=None, textures=(), *, precision="float",
                 cnd0="ge", rounding="nearest") -> Session:
    """Load programs and their inputs.

    Parameters
    ----------
    programs : list of str
        Program files (see :func:`gpuemu.debugger.sources.load_programs`).
    inputs, params : str or dict, optional
        File paths (``.npz`` / ``.json``), or already-read dicts of arrays.
    textures : iterable of str
        ``--texture UNIT=SPEC`` values.

    Raises
    ------
    UsageError, gpuemu.ProgramError
    """
    loaded = load_programs(programs)
    warnings = inp.Warnings()

    def arrays(x):
        if x is None:
            return None, {}
        if isinstance(x, dict):
            return "<given>", x
        return str(x), inp.read_arrays(x)

    ipath, iarr = arrays(inputs)
    ppath, parr = arrays(params)
    s = Session(loaded, 1, precision=precision, cnd0=cnd0, rounding=rounding)
    if loaded.kind in ("vp", "vsp"):
        prog = loaded.objects["vp"]
        s.vin, s.n = inp.vertex_inputs(ipath, iarr, prog, warnings)
        s.params = inp.vertex_params(ppath, parr, prog, warnings)
        if textures:
            raise UsageError("--texture: vertex programs read no textures")
    else:
        units = {"afs": 6, "arbfp": 8}.get(loaded.kind, 4)
        s.fin = inp.fragment_inputs(ipath, iarr, units)
        s.n = s.fin["n"]
        s.fprm = inp.fragment_params(ppath, parr, loaded.kind)
        if ipath and ipath != "<given>":
            s.textures.update(inp.textures_from_arrays(ipath, iarr))
        what = {"afs": "the ATI fragment shader's texture units",
                "arbfp": "ARB fragment program texture image units"}.get(
            loaded.kind, "the GeForce3's texture units")
        units = inp.TEXTURE_UNITS[loaded.kind]
        if loaded.kind == "arbfp":
            units = loaded.objects["arbfp"].limits.max_texture_image_units
        for spec in textures:
            u, tex = inp.load_texture_spec(spec, units, what)
            s.textures[u] = tex
        _fragment_warnings(s, warnings)
    s.warnings = list(warnings)
    return s


def _fragment_warnings(s: Session, warnings) -> None:
    objs = s.loaded.objects
    fin = s.fin
    if "afs" in objs:
        prog = objs["afs"].program
        need = sorted({r.src for p in prog.passes for r in p.routes if r.src_kind == "t"})
        missing = [u for u in need if u not in fin["texcoords"]]
        if missing:
            raise UsageError("the program reads texture coordinate set(s) "
                             + ", ".join(f"t{u}" for u in missing)
                             + ", which the inputs do not give (tex" + "/tex".join(map(str, missing))
                             + ")")
        for u in objs["afs"].texture_units:
            if u not in s.textures:
                raise UsageError(f"SampleMap r{u} samples texture unit {u}, which has no texture: "
                                 f"give one with --texture {u}=SPEC")
        used_colors = {a.kind for p in prog.passes for pr in p.pairs
                       for o in (pr.color, pr.alpha) if o is not None for a in o.args}
        for k in (0, 1):
            if f"color{k}" in used_colors and k not in fin["colors"]:
                warnings.warn(f"the program reads color{k}, which the inputs do not give; using 0")
    if "arbfp" in objs:
        # texture_units also holds the coordinate sets read: only the image units sampled count
        for u in sorted(objs["arbfp"].program.texture_targets):
            if u not in s.textures:
                warnings.warn(f"the program samples texture image unit {u}, which has no "
                              f"texture; it reads (0, 0, 0, 1) (ARB_fragment_program 3.11.6)")
    if "ts" in objs:
        for u, st in enumerate(objs["ts"].program.stages):
            if st.operation != "NONE" and u not in fin["texcoords"]:
                warnings.warn(f"texture unit {u} ({st.operation}) has no texture coordinates "
                              f"(tex{u}); using the GL's default (0, 0, 0, 1)")


def _describe(obj) -> str:
    name = type(obj).__name__
    prog = getattr(obj, "program", None)
    if name == "VertexProgram":
        return f"{obj.kind}, {len(prog.instructions)} instructions"
    if name == "TextureShader":
        ops = [st.operation for st in prog.stages if st.operation != "NONE"]
        return f"texture shader, {len(ops)} stage{'s' if len(ops) != 1 else ''}"
    if name == "RegisterCombiners":
        return f"register combiners, {len(prog.stages)} general + final"
    if name == "FragmentProgram":
        return f"ARBfp1.0, {len(prog.instructions)} instructions"
    if name == "AtiFragmentShader":
        pairs = sum(len(p.pairs) for p in prog.passes)
        return f"ATI fragment shader, {len(prog.passes)} pass(es), {pairs} instruction pairs"
    return name
