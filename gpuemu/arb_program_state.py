"""The ARB_fragment_program entry points of :class:`gpuemu.Context` (ARB_fragment_program
sections 2.14.1 "Program Objects", 2.14.1.1 "Program Parameters" and 3.11, as the extension
defines them on top of GL 1.4), kept apart from the fixed-function context for readability.

A C program of 2002 ports line by line::

    GenProgramsARB(1, ids); BindProgramARB(FRAGMENT_PROGRAM_ARB, ids[0]);
    ProgramStringARB(FRAGMENT_PROGRAM_ARB, PROGRAM_FORMAT_ASCII_ARB, len(text), text);
    ProgramEnvParameter4fARB(FRAGMENT_PROGRAM_ARB, 0, x, y, z, w);
    Enable(FRAGMENT_PROGRAM_ARB); ... DrawArrays(...)

While FRAGMENT_PROGRAM_ARB is enabled and the bound program is valid, it replaces texture
application, color sum and fog (and any texture shader, register combiner or ATI fragment
shader configuration).

``state.*`` bindings (3.11.4.1, Tables X.2.2-X.2.7) are fed from the context's current state
at every draw through :class:`ContextState`: matrices (the tops of the MODELVIEW, PROJECTION,
TEXTURE and program-matrix stacks; the program matrices MATRIXi_ARB are NV_vertex_program's
tracking matrices MATRIXi_NV, which ARB_vertex_program says they are), fog, depth range and
texture environment colours. The lighting state those bindings name (materials, lights,
light model) is the one the fixed-function lighting reads: :class:`LightingState` and its
GL 1.4 entry points (``Materialfv``, ``Lightfv``, ``LightModelfv``...) live in
:mod:`gpuemu.pipeline.lighting`; this mixin inherits them.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from . import gl
from .errors import GLError
from .pipeline.lighting import MAX_LIGHTS, LightingCommands, LightingState

__all__ = ["ArbFragmentProgramMixin", "ContextState", "LightingState"]


def _name(v) -> str:
    return gl.name(int(v))


def _offset(text: str, line: int, column: int) -> int:
    """0-based character offset of a 1-based (line, column) position."""
    return sum(len(row) + 1 for row in text.split("\n")[: line - 1]) + column - 1


class ContextState(Mapping):
    """The context's current GL state under the names :func:`gpuemu.arbfp.program.state_vector`
    reads (``"matrix.modelview[0]"``, ``"fog.color"``, ``"light[1].position"``, ...), read at
    lookup time, so a bound program sees the state of each draw.

    Base values only: inverse, transposed and MVP matrices, light products, scene colours and
    half-angle vectors are derived from them by ``state_vector`` (in float64, then float32 once
    per draw). Matrices are the stacks' float32 tops (as the fixed-function transform uses
    them).
    """

    def __init__(self, ctx) -> None:
        self._ctx = ctx

    # -- the names -------------------------------------------------------------------------
    def _keys(self) -> list:
        ctx = self._ctx
        keys = ["matrix.modelview[0]", "matrix.projection", "fog.color", "fog.density",
                "fog.start", "fog.end", "depth.range", "lightmodel.ambient"]
        keys += [f"matrix.texture[{u}]" for u in range(len(ctx.matrices.texture))]
        keys += [f"matrix.program[{u}]" for u in range(len(ctx.matrices.program))]
        keys += [f"texenv[{u}].color" for u in range(len(ctx.tex_units))]
        keys += [f"material.{f}.{p}" for f in ("front", "back")
                 for p in ("ambient", "diffuse", "specular", "emission", "shininess")]
        keys += [f"light[{i}].{p}" for i in range(MAX_LIGHTS)
                 for p in ("ambient", "diffuse", "specular", "position", "attenuation",
                           "spot.direction")]
        return keys

    def __iter__(self):
        return iter(self._keys())

    def __len__(self) -> int:
        return len(self._keys())

    def __contains__(self, key) -> bool:
        try:
            self[key]
        except KeyError:
            return False
        return True

    def __getitem__(self, key):
        import re

        ctx = self._ctx
        k = str(key)
        if k.startswith("state."):
            k = k[len("state."):]
        m = ctx.matrices
        if k in ("matrix.modelview[0]", "matrix.modelview"):
            return m.modelview.top.astype(np.float64)
        if k == "matrix.projection":
            return m.projection.top.astype(np.float64)
        r = re.fullmatch(r"matrix\.(texture|program)\[(\d+)\]", k)
        if r:
            stacks = m.texture if r.group(1) == "texture" else m.program
            i = int(r.group(2))
            if i < len(stacks):
                return stacks[i].top.astype(np.float64)
            raise KeyError(key)
        if k == "matrix.texture":
            return m.texture[0].top.astype(np.float64)
        if k == "fog.color":
            return np.asarray(ctx.fog.color, np.float64)
        if k in ("fog.density", "fog.start", "fog.end"):
            return float(getattr(ctx.fog, k[4:]))
        if k == "depth.range":
            return np.asarray(ctx.depth_range, np.float64)
        r = re.fullmatch(r"texenv(?:\[(\d+)\])?\.color", k)
        if r:
            u = int(r.group(1) or 0)
            if u < len(ctx.tex_units):
                return np.asarray(ctx.tex_units[u].env_color, np.float64)
            raise KeyError(key)
        li = ctx._arb_lighting()
        r = re.fullmatch(r"material\.(front|back)\.(ambient|diffuse|specular|emission|"
                         r"shininess)", k)
        if r:
            v = li.material[r.group(1)][r.group(2)]
            return np.array([v, 0.0, 0.0, 1.0]) if r.group(2) == "shininess" else v.copy()
        r = re.fullmatch(r"light\[(\d+)\]\.(ambient|diffuse|specular|position|attenuation|"
                         r"spot\.direction)", k)
        if r and int(r.group(1)) < MAX_LIGHTS:
            L = li.lights[int(r.group(1))]
            p = r.group(2)
            if p == "attenuation":
                return np.r_[L["attenuation"], L["spot_exponent"]]
            if p == "spot.direction":
                return np.r_[L["spot_direction"], np.cos(np.radians(L["spot_cutoff"]))]
            return L[p].copy()
        if k == "lightmodel.ambient":
            return li.model_ambient.copy()
        raise KeyError(key)


class ArbFragmentProgramMixin(LightingCommands):
    """GL entry points of ARB_fragment_program; mixed into :class:`gpuemu.Context`."""

    # Program objects: id -> FragmentProgram or None (a name that was bound but never loaded).
    # Id 0 is the default object, which exists from the start (spec 2.14.1).
    def _arb(self) -> dict:
        st = self.__dict__.get("_arb_state")
        if st is None:
            from .arbfp.parser import Limits

            lim = Limits()
            st = {"objects": {0: None}, "bound": 0, "next": 1,
                  "env": np.zeros((lim.max_env_parameters, 4), np.float32),
                  "local": {0: np.zeros((lim.max_local_parameters, 4), np.float32)},
                  "error_position": -1, "error_string": "", "binding": {}}
            self.__dict__["_arb_state"] = st
        return st

    @staticmethod
    def _arb_target(target, what: str) -> None:
        if target != gl.FRAGMENT_PROGRAM_ARB:
            raise GLError(gl.INVALID_ENUM, f"{what}: target {_name(target)} (only "
                          "FRAGMENT_PROGRAM_ARB is emulated)")

    def GenProgramsARB(self, n: int) -> np.ndarray:
        """GenProgramsARB(n): n unused program names (uint32 array)."""
        st = self._arb()
        if int(n) < 0:
            self._record(GLError(gl.INVALID_VALUE, "GenProgramsARB: n < 0"))
            return np.zeros(0, np.uint32)
        ids = []
        while len(ids) < int(n):
            if st["next"] not in st["objects"]:
                ids.append(st["next"])
                st["objects"][st["next"]] = None
            st["next"] += 1
        return np.array(ids, np.uint32)

    def BindProgramARB(self, target: int, program: int) -> None:
        """BindProgramARB(target, program): creates the object on first bind."""
        try:
            self._arb_target(target, "BindProgramARB")
            st = self._arb()
            pid = int(program)
            st["objects"].setdefault(pid, None)
            st["local"].setdefault(pid, np.zeros_like(st["local"][0]))
            st["bound"] = pid
        except GLError as e:
            self._record(e)

    def DeleteProgramsARB(self, n: int, programs) -> None:
        """DeleteProgramsARB(n, programs): a deleted bound program reverts the binding to 0."""
        st = self._arb()
        for pid in np.ravel(np.asarray(programs))[: int(n)]:
            pid = int(pid)
            if pid == 0:
                continue                     # the default object cannot be deleted
            st["objects"].pop(pid, None)
            st["local"].pop(pid, None)
            st["binding"].pop(pid, None)
            if st["bound"] == pid:
                st["bound"] = 0

    def IsProgramARB(self, program: int) -> bool:
        return int(program) != 0 and self._arb()["objects"].get(int(program)) is not None

    def ProgramStringARB(self, target: int, format: int, len: int, string) -> None:
        """ProgramStringARB(target, format, len, string): load the bound program object.

        A program that fails to load leaves the object as it was and records
        INVALID_OPERATION; PROGRAM_ERROR_POSITION_ARB then holds the byte offset of the first
        error and PROGRAM_ERROR_STRING_ARB the diagnostics (GetString)."""
        from . import arbfp
        from .diagnostics import ProgramError

        try:
            self._arb_target(target, "ProgramStringARB")
            if format != gl.PROGRAM_FORMAT_ASCII_ARB:
                raise GLError(gl.INVALID_ENUM, f"ProgramStringARB: format {_name(format)}")
            st = self._arb()
            text = string.decode("ascii") if isinstance(string, (bytes, bytearray)) else str(string)
            text = text[: int(len)]
            try:
                prog = arbfp.assemble(text, source=f"<program {st['bound']}>")
            except ProgramError as exc:
                d = exc.diagnostics[0]
                st["error_position"] = _offset(text, d.line, d.column)
                st["error_string"] = str(exc)
                raise GLError(gl.INVALID_OPERATION, f"ProgramStringARB: {exc}") from None
            st["error_position"] = -1
            st["error_string"] = ""
            st["objects"][st["bound"]] = prog
            st["binding"].pop(st["bound"], None)
        except GLError as e:
            self._record(e)

    def _arb_param(self, table: np.ndarray, index, values, what: str) -> None:
        if not 0 <= int(index) < table.shape[0]:
            raise GLError(gl.INVALID_VALUE, f"{what}: index {index} outside 0..{table.shape[0] - 1}")
        table[int(index)] = np.asarray(values, np.float32).reshape(4)

    def ProgramEnvParameter4fARB(self, target, index, x, y, z, w) -> None:
        self.ProgramEnvParameter4fvARB(target, index, (x, y, z, w))

    def ProgramEnvParameter4fvARB(self, target, index, params) -> None:
        try:
            self._arb_target(target, "ProgramEnvParameter4fvARB")
            self._arb_param(self._arb()["env"], index, params, "ProgramEnvParameter4fvARB")
        except GLError as e:
            self._record(e)

    def ProgramLocalParameter4fARB(self, target, index, x, y, z, w) -> None:
        self.ProgramLocalParameter4fvARB(target, index, (x, y, z, w))

    def ProgramLocalParameter4fvARB(self, target, index, params) -> None:
        try:
            self._arb_target(target, "ProgramLocalParameter4fvARB")
            st = self._arb()
            self._arb_param(st["local"][st["bound"]], index, params, "ProgramLocalParameter4fvARB")
        except GLError as e:
            self._record(e)

    def GetProgramEnvParameterfvARB(self, target, index) -> np.ndarray | None:
        try:
            self._arb_target(target, "GetProgramEnvParameterfvARB")
            env = self._arb()["env"]
            if not 0 <= int(index) < env.shape[0]:
                raise GLError(gl.INVALID_VALUE, f"GetProgramEnvParameterfvARB: index {index}")
            return env[int(index)].copy()
        except GLError as e:
            self._record(e)
            return None

    def GetProgramLocalParameterfvARB(self, target, index) -> np.ndarray | None:
        try:
            self._arb_target(target, "GetProgramLocalParameterfvARB")
            st = self._arb()
            loc = st["local"][st["bound"]]
            if not 0 <= int(index) < loc.shape[0]:
                raise GLError(gl.INVALID_VALUE, f"GetProgramLocalParameterfvARB: index {index}")
            return loc[int(index)].copy()
        except GLError as e:
            self._record(e)
            return None

    @property
    def program_error_position_arb(self) -> int:
        """PROGRAM_ERROR_POSITION_ARB: byte offset of the last load error, -1 if none."""
        return self._arb()["error_position"]

    def GetString(self, name: int) -> str | None:
        """GetString(PROGRAM_ERROR_STRING_ARB) (the only string the emulator keeps), VENDOR,
        RENDERER, VERSION, EXTENSIONS."""
        if name == gl.PROGRAM_ERROR_STRING_ARB:
            return self._arb()["error_string"]
        fixed = {gl.VENDOR: "gpuemu", gl.RENDERER: "gpuemu software emulator of the 2002 pipeline",
                 gl.VERSION: "1.4 gpuemu",
                 gl.EXTENSIONS: " ".join(["GL_NV_vertex_program", "GL_NV_vertex_program1_1",
                                          "GL_NV_texture_shader", "GL_NV_texture_shader2",
                                          "GL_NV_register_combiners", "GL_NV_register_combiners2",
                                          "GL_ATI_fragment_shader", "GL_ARB_fragment_program",
                                          "GL_EXT_texture3D", "GL_EXT_blend_minmax",
                                          "GL_EXT_blend_subtract", "GL_EXT_secondary_color",
                                          "GL_NV_texture_rectangle", "GL_NV_fog_distance",
                                          "GL_ARB_occlusion_query", "GL_NV_occlusion_query"])}
        if name not in fixed:
            self._record(GLError(gl.INVALID_ENUM, f"GetString: {_name(name)}"))
            return None
        return fixed[name]

    def _arb_fragment_configuration(self):
        """The bound program as a shading configuration while FRAGMENT_PROGRAM_ARB is enabled
        and the bound object holds a valid program; else None."""
        if gl.FRAGMENT_PROGRAM_ARB not in self.enables:
            return None
        st = self._arb()
        prog = st["objects"].get(st["bound"])
        if prog is None:
            return None
        b = st["binding"].get(st["bound"])
        if b is None:
            # env/local are the context's arrays and state a view of the context: the bound
            # program reads them at each draw (3.11.4.1: parameters bound to GL state track it)
            b = prog.bind(env=st["env"], local=st["local"][st["bound"]],
                          state=ContextState(self), engine=self._staged_engine)
            st["binding"][st["bound"]] = b
        return b
