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
texture environment colours. The context has no fixed-function lighting, so the lighting
state those bindings name (materials, lights, light model) is kept here, with GL 1.4's
entry points (``Materialfv``, ``Lightfv``, ``LightModelfv`` and their variants, section
2.13.2) and initial values (Table 6.8-6.10); lights are transformed by the modelview matrix
when specified (2.13.1).
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from . import gl
from .errors import GLError

__all__ = ["ArbFragmentProgramMixin", "ContextState", "LightingState"]


def _name(v) -> str:
    return gl.name(int(v))


def _offset(text: str, line: int, column: int) -> int:
    """0-based character offset of a 1-based (line, column) position."""
    return sum(len(row) + 1 for row in text.split("\n")[: line - 1]) + column - 1


# ------------------------------------------------------------------------------ lighting state
_MATERIAL_PNAMES = {gl.AMBIENT: "ambient", gl.DIFFUSE: "diffuse", gl.SPECULAR: "specular",
                    gl.EMISSION: "emission"}
_LIGHT_COLOURS = {gl.AMBIENT: "ambient", gl.DIFFUSE: "diffuse", gl.SPECULAR: "specular"}
MAX_LIGHTS = 8


def _colour_from_int(v) -> np.ndarray:
    """Table 2.9: a signed integer colour component maps to (2c + 1) / (2^32 - 1)."""
    return (2.0 * np.asarray(v, np.float64) + 1.0) / (2.0 ** 32 - 1.0)


class LightingState:
    """GL 1.4 lighting state (section 2.13, Tables 6.8-6.10), for the ``state.material``,
    ``state.light``, ``state.lightmodel`` and ``state.lightprod`` bindings.

    Attributes
    ----------
    material : dict "front"/"back" -> dict name -> float64 (4,)
        ambient (0.2, 0.2, 0.2, 1), diffuse (0.8, 0.8, 0.8, 1), specular and emission
        (0, 0, 0, 1); ``shininess`` float.
    lights : list of dict (MAX_LIGHTS)
        ambient (0, 0, 0, 1); diffuse and specular (1, 1, 1, 1) for light 0, (0, 0, 0, 1)
        else; position (0, 0, 1, 0) and spot direction (0, 0, -1) in eye coordinates; spot
        exponent 0, cutoff 180; attenuation constant 1, linear 0, quadratic 0.
    model_ambient : float64 (4,)
        (0.2, 0.2, 0.2, 1).
    local_viewer, two_side : bool
    color_control : int
        SINGLE_COLOR.
    """

    def __init__(self) -> None:
        self.material = {f: {"ambient": np.array([0.2, 0.2, 0.2, 1.0]),
                             "diffuse": np.array([0.8, 0.8, 0.8, 1.0]),
                             "specular": np.array([0.0, 0.0, 0.0, 1.0]),
                             "emission": np.array([0.0, 0.0, 0.0, 1.0]),
                             "shininess": 0.0} for f in ("front", "back")}
        self.lights = []
        for i in range(MAX_LIGHTS):
            on = np.array([1.0, 1.0, 1.0, 1.0]) if i == 0 else np.array([0.0, 0.0, 0.0, 1.0])
            self.lights.append({"ambient": np.array([0.0, 0.0, 0.0, 1.0]), "diffuse": on.copy(),
                                "specular": on.copy(), "position": np.array([0.0, 0.0, 1.0, 0.0]),
                                "spot_direction": np.array([0.0, 0.0, -1.0]),
                                "spot_exponent": 0.0, "spot_cutoff": 180.0,
                                "attenuation": np.array([1.0, 0.0, 0.0])})
        self.model_ambient = np.array([0.2, 0.2, 0.2, 1.0])
        self.local_viewer = False
        self.two_side = False
        self.color_control = gl.SINGLE_COLOR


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


class ArbFragmentProgramMixin:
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
                          state=ContextState(self), engine=self.engine)
            st["binding"][st["bound"]] = b
        return b

    # ================================================================== lighting state
    # GL 1.4 section 2.13.2; the context does not light (docs/pipeline.md), but
    # ARB_fragment_program's state bindings name this state (Tables X.2.2, X.2.3).
    def _arb_lighting(self) -> LightingState:
        li = self.__dict__.get("_arb_lighting_state")
        if li is None:
            li = LightingState()
            self.__dict__["_arb_lighting_state"] = li
        return li

    def _material(self, face, pname, vals, ints: bool) -> None:
        faces = {gl.FRONT: ("front",), gl.BACK: ("back",), gl.FRONT_AND_BACK: ("front", "back")}
        if face not in faces:
            raise GLError(gl.INVALID_ENUM, f"Material: face {_name(face)}")
        li = self._arb_lighting()
        if pname == gl.SHININESS:
            v = float(vals[0])
            if not 0.0 <= v <= 128.0:
                raise GLError(gl.INVALID_VALUE, f"Material SHININESS {v} outside [0, 128]")
            for f in faces[face]:
                li.material[f]["shininess"] = v
            return
        names = {**{k: (n,) for k, n in _MATERIAL_PNAMES.items()},
                 gl.AMBIENT_AND_DIFFUSE: ("ambient", "diffuse")}
        if pname == gl.COLOR_INDEXES:
            if len(vals) != 3:
                raise GLError(gl.INVALID_VALUE, "Material COLOR_INDEXES needs 3 values")
            return                              # colour-index lighting: no RGBA state
        if pname not in names:
            raise GLError(gl.INVALID_ENUM, f"Material: pname {_name(pname)}")
        if len(vals) != 4:
            raise GLError(gl.INVALID_ENUM, f"Material {_name(pname)} needs 4 values "
                                           f"(Materialfv)")
        c = _colour_from_int(vals) if ints else np.asarray(vals, np.float64)
        for f in faces[face]:
            for n in names[pname]:
                li.material[f][n] = c.copy()

    def Materialf(self, face: int, pname: int, param) -> None:
        """Materialf(face, SHININESS, s) (allowed between Begin and End)."""
        try:
            if pname != gl.SHININESS:
                raise GLError(gl.INVALID_ENUM, f"Materialf: pname {_name(pname)} needs "
                                               "Materialfv")
            self._material(face, pname, [param], False)
        except GLError as e:
            self._record(e)

    Materiali = Materialf

    def Materialfv(self, face: int, pname: int, params) -> None:
        """Materialfv(face, pname, params): AMBIENT, DIFFUSE, SPECULAR, EMISSION,
        AMBIENT_AND_DIFFUSE (4 values), SHININESS in [0, 128], COLOR_INDEXES."""
        try:
            self._material(face, pname, list(np.ravel(params)), False)
        except GLError as e:
            self._record(e)

    def Materialiv(self, face: int, pname: int, params) -> None:
        """Materialiv: colours converted from integers as Table 2.9 says."""
        try:
            self._material(face, pname, list(np.ravel(params)), pname != gl.SHININESS)
        except GLError as e:
            self._record(e)

    def _light(self, light, pname, vals, ints: bool) -> None:
        if getattr(self, "_in_begin", False):
            raise GLError(gl.INVALID_OPERATION, "Light between Begin and End")
        i = int(light) - gl.LIGHT0
        if not 0 <= i < MAX_LIGHTS:
            raise GLError(gl.INVALID_ENUM, f"Light: light {_name(light)}")
        L = self._arb_lighting().lights[i]
        scalar = {gl.SPOT_EXPONENT: ("spot_exponent", 0.0, 128.0),
                  gl.SPOT_CUTOFF: ("spot_cutoff", 0.0, 90.0),
                  gl.CONSTANT_ATTENUATION: ("attenuation", 0, None),
                  gl.LINEAR_ATTENUATION: ("attenuation", 1, None),
                  gl.QUADRATIC_ATTENUATION: ("attenuation", 2, None)}
        if pname in scalar:
            v = float(vals[0])
            key, a, b = scalar[pname]
            if key == "attenuation":
                if v < 0:
                    raise GLError(gl.INVALID_VALUE, f"Light {_name(pname)} {v} is negative")
                L["attenuation"][a] = v
            elif key == "spot_cutoff":
                if not (0.0 <= v <= 90.0 or v == 180.0):
                    raise GLError(gl.INVALID_VALUE, f"Light SPOT_CUTOFF {v} outside [0, 90] "
                                                    "and not 180")
                L[key] = v
            else:
                if not a <= v <= b:
                    raise GLError(gl.INVALID_VALUE, f"Light SPOT_EXPONENT {v} outside [0, 128]")
                L[key] = v
            return
        mv = self.matrices.modelview.top.astype(np.float64)
        if pname in _LIGHT_COLOURS:
            if len(vals) != 4:
                raise GLError(gl.INVALID_ENUM, f"Light {_name(pname)} needs 4 values (Lightfv)")
            L[_LIGHT_COLOURS[pname]] = (_colour_from_int(vals) if ints else
                                        np.asarray(vals, np.float64))
        elif pname == gl.POSITION:
            if len(vals) != 4:
                raise GLError(gl.INVALID_ENUM, "Light POSITION needs 4 values (Lightfv)")
            # 2.13.1: transformed by the modelview matrix when specified (eye coordinates)
            L["position"] = mv @ np.asarray(vals, np.float64)
        elif pname == gl.SPOT_DIRECTION:
            if len(vals) != 3:
                raise GLError(gl.INVALID_ENUM, "Light SPOT_DIRECTION needs 3 values (Lightfv)")
            # transformed by the upper leftmost 3x3 of the modelview matrix
            L["spot_direction"] = mv[:3, :3] @ np.asarray(vals, np.float64)
        else:
            raise GLError(gl.INVALID_ENUM, f"Light: pname {_name(pname)}")

    def Lightf(self, light: int, pname: int, param) -> None:
        """Lightf(light, pname, param): SPOT_EXPONENT, SPOT_CUTOFF and the attenuations."""
        try:
            if pname in (gl.AMBIENT, gl.DIFFUSE, gl.SPECULAR, gl.POSITION, gl.SPOT_DIRECTION):
                raise GLError(gl.INVALID_ENUM, f"Lightf: pname {_name(pname)} needs Lightfv")
            self._light(light, pname, [param], False)
        except GLError as e:
            self._record(e)

    Lighti = Lightf

    def Lightfv(self, light: int, pname: int, params) -> None:
        """Lightfv(light, pname, params); POSITION and SPOT_DIRECTION are transformed by the
        current modelview matrix (2.13.1)."""
        try:
            self._light(light, pname, list(np.ravel(params)), False)
        except GLError as e:
            self._record(e)

    def Lightiv(self, light: int, pname: int, params) -> None:
        """Lightiv: colours converted from integers as Table 2.9 says."""
        try:
            self._light(light, pname, list(np.ravel(params)), True)
        except GLError as e:
            self._record(e)

    def _light_model(self, pname, vals, ints: bool) -> None:
        if getattr(self, "_in_begin", False):
            raise GLError(gl.INVALID_OPERATION, "LightModel between Begin and End")
        li = self._arb_lighting()
        if pname == gl.LIGHT_MODEL_AMBIENT:
            if len(vals) != 4:
                raise GLError(gl.INVALID_ENUM, "LightModel LIGHT_MODEL_AMBIENT needs 4 values")
            li.model_ambient = _colour_from_int(vals) if ints else np.asarray(vals, np.float64)
        elif pname == gl.LIGHT_MODEL_LOCAL_VIEWER:
            li.local_viewer = float(vals[0]) != 0.0
        elif pname == gl.LIGHT_MODEL_TWO_SIDE:
            li.two_side = float(vals[0]) != 0.0
        elif pname == gl.LIGHT_MODEL_COLOR_CONTROL:
            v = int(vals[0])
            if v not in (gl.SINGLE_COLOR, gl.SEPARATE_SPECULAR_COLOR):
                raise GLError(gl.INVALID_ENUM, f"LightModel COLOR_CONTROL {_name(v)}")
            li.color_control = v
        else:
            raise GLError(gl.INVALID_ENUM, f"LightModel: pname {_name(pname)}")

    def LightModelf(self, pname: int, param) -> None:
        try:
            if pname == gl.LIGHT_MODEL_AMBIENT:
                raise GLError(gl.INVALID_ENUM, "LightModelf: LIGHT_MODEL_AMBIENT needs "
                                               "LightModelfv")
            self._light_model(pname, [param], False)
        except GLError as e:
            self._record(e)

    LightModeli = LightModelf

    def LightModelfv(self, pname: int, params) -> None:
        """LightModelfv: LIGHT_MODEL_AMBIENT (4 values), LOCAL_VIEWER, TWO_SIDE,
        COLOR_CONTROL."""
        try:
            self._light_model(pname, list(np.ravel(params)), False)
        except GLError as e:
            self._record(e)

    def LightModeliv(self, pname: int, params) -> None:
        try:
            self._light_model(pname, list(np.ravel(params)), True)
        except GLError as e:
            self._record(e)

    def GetMaterialfv(self, face: int, pname: int) -> np.ndarray | None:
        """GetMaterialfv(FRONT or BACK, pname)."""
        try:
            f = {gl.FRONT: "front", gl.BACK: "back"}.get(face)
            if f is None:
                raise GLError(gl.INVALID_ENUM, f"GetMaterialfv: face {_name(face)}")
            mat = self._arb_lighting().material[f]
            if pname == gl.SHININESS:
                return np.array([mat["shininess"]], np.float32)
            if pname not in _MATERIAL_PNAMES:
                raise GLError(gl.INVALID_ENUM, f"GetMaterialfv: pname {_name(pname)}")
            return mat[_MATERIAL_PNAMES[pname]].astype(np.float32)
        except GLError as e:
            self._record(e)
            return None

    def GetLightfv(self, light: int, pname: int) -> np.ndarray | None:
        """GetLightfv(light, pname): positions and directions in eye coordinates."""
        try:
            i = int(light) - gl.LIGHT0
            if not 0 <= i < MAX_LIGHTS:
                raise GLError(gl.INVALID_ENUM, f"GetLightfv: light {_name(light)}")
            L = self._arb_lighting().lights[i]
            if pname in _LIGHT_COLOURS:
                v = L[_LIGHT_COLOURS[pname]]
            else:
                v = {gl.POSITION: L["position"], gl.SPOT_DIRECTION: L["spot_direction"],
                     gl.SPOT_EXPONENT: [L["spot_exponent"]], gl.SPOT_CUTOFF: [L["spot_cutoff"]],
                     gl.CONSTANT_ATTENUATION: [L["attenuation"][0]],
                     gl.LINEAR_ATTENUATION: [L["attenuation"][1]],
                     gl.QUADRATIC_ATTENUATION: [L["attenuation"][2]]}.get(pname)
                if v is None:
                    raise GLError(gl.INVALID_ENUM, f"GetLightfv: pname {_name(pname)}")
            return np.asarray(v, np.float32)
        except GLError as e:
            self._record(e)
            return None
