"""GL 1.4 fixed-function lighting (sections 2.13.1-2.13.6 of the 1.4 spec, "2.14" in later
numbering): the lighting state with its commands, and the per-vertex lighting equation with
two engines (NumPy and Numba) giving bit-identical float32 results.

State
-----
:class:`LightingState` holds materials, lights and the light model (Table 2.7 defaults);
:class:`LightingCommands` is the mixin of :class:`gpuemu.Context` with ``Material*``,
``Light*``, ``LightModel*``, ``GetMaterialfv`` and ``GetLightfv``. ARB_fragment_program's
``state.*`` bindings read the same object (``Context._arb_lighting()``).

Arithmetic (docs/pipeline.md, "Conventional vertex stage")
-----------------------------------------------------------
Everything per vertex is float32 in the order the spec writes it; sums of products are
evaluated left to right (``(a0 b0 + a1 b1) + a2 b2``), unit vectors as ``v * (1 / sqrt(v.v))``
(a zero vector stays zero). Per-draw constants (light positions divided by w, unit spot
directions, cos(cutoff)) are computed once in float64 on the host and rounded to float32, so
both engines read the same values. The two powers of the equation, ``(n.h)^srm`` and
``(d.s)^srl``, are NV_vertex_program's LIT power, ``EXP_z(srm * LOG_z(x))`` with the EXP/LOG
approximations of :mod:`gpuemu.vp.ops` (|error| < 1.7e-7 on each, the VP spec allows 2^-11;
the power's relative error is about 1e-6 + 2e-7 e, as the log error is scaled by the
exponent e): the GeForce3/4 generation ran the fixed-function T&L as vertex-program microcode, so
this is what the hardware's power was built from, and it uses only + - * / and exact bit
operations (identical in NumPy and Numba). ``0^0 = 1`` and ``0^e = 0`` for ``e > 0``
("0 times anything is 0" of the VP multiply). Unlike LIT, the exponent is not clamped to
128 - 1/256: the GL range [0, 128] is used as is.
"""
from __future__ import annotations

import math

import numpy as np

from .. import gl
from ..runtime import jit
from ..errors import GLError
from ..vp import ops as _vops

__all__ = ["MAX_LIGHTS", "LightingState", "LightingCommands", "LightingSetup", "setup",
           "light_vertices", "power", "power_s", "normal_matrix",
           "transform_normals"]


def _name(v) -> str:
    return gl.name(int(v))


_MATERIAL_PNAMES = {gl.AMBIENT: "ambient", gl.DIFFUSE: "diffuse", gl.SPECULAR: "specular",
                    gl.EMISSION: "emission"}
_LIGHT_COLOURS = {gl.AMBIENT: "ambient", gl.DIFFUSE: "diffuse", gl.SPECULAR: "specular"}
MAX_LIGHTS = 8


def _colour_from_int(v) -> np.ndarray:
    """Table 2.9: a signed integer colour component maps to (2c + 1) / (2^32 - 1)."""
    return (2.0 * np.asarray(v, np.float64) + 1.0) / (2.0 ** 32 - 1.0)


class LightingState:
    """GL 1.4 lighting state (section 2.13, Tables 6.8-6.10): what the fixed-function lighting
    of the vertex stage reads, and what ARB_fragment_program's ``state.material``,
    ``state.light``, ``state.lightmodel`` and ``state.lightprod`` bindings name.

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
    color_material_face, color_material_mode : int
        ColorMaterial's face (FRONT_AND_BACK) and mode (AMBIENT_AND_DIFFUSE).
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
        # ColorMaterial (2.13.3): initially FRONT_AND_BACK, AMBIENT_AND_DIFFUSE
        self.color_material_face = gl.FRONT_AND_BACK
        self.color_material_mode = gl.AMBIENT_AND_DIFFUSE




class LightingCommands:
    """GL 1.4 lighting commands (section 2.13.2, 2.13.3); mixed into :class:`gpuemu.Context`."""

    def _arb_lighting(self) -> LightingState:
        """The context's one LightingState (created on first use)."""
        li = self.__dict__.get("_arb_lighting_state")
        if li is None:
            li = LightingState()
            self.__dict__["_arb_lighting_state"] = li
        return li

    _lighting = _arb_lighting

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
            self._sync_color_material()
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

    # ---------------------------------------------------------------- ColorMaterial (2.13.3)
    def _color_material_targets(self) -> list[tuple[str, str]]:
        """(face, parameter) pairs that track the current color under the current mode."""
        li = self._arb_lighting()
        faces = {gl.FRONT: ("front",), gl.BACK: ("back",),
                 gl.FRONT_AND_BACK: ("front", "back")}[li.color_material_face]
        params = {gl.EMISSION: ("emission",), gl.AMBIENT: ("ambient",),
                  gl.DIFFUSE: ("diffuse",), gl.SPECULAR: ("specular",),
                  gl.AMBIENT_AND_DIFFUSE: ("ambient", "diffuse")}[li.color_material_mode]
        return [(f, p) for f in faces for p in params]

    def _sync_color_material(self) -> None:
        """While COLOR_MATERIAL is enabled the tracked parameters *are* the current color, and
        the replacement is permanent (2.13.3): store it, so that queries, Disable and the
        ARB state bindings see it."""
        if gl.COLOR_MATERIAL not in self.enables:
            return
        li = self._arb_lighting()
        c = np.asarray(self.current[3], np.float32).astype(np.float64)   # A_COLOR
        for f, p in self._color_material_targets():
            li.material[f][p] = c.copy()

    def ColorMaterial(self, face: int, mode: int) -> None:
        """ColorMaterial(face, mode): which material parameters track the current color."""
        try:
            if getattr(self, "_in_begin", False):
                raise GLError(gl.INVALID_OPERATION, "ColorMaterial between Begin and End")
            if face not in (gl.FRONT, gl.BACK, gl.FRONT_AND_BACK):
                raise GLError(gl.INVALID_ENUM, f"ColorMaterial: face {_name(face)}")
            if mode not in (gl.EMISSION, gl.AMBIENT, gl.DIFFUSE, gl.SPECULAR,
                            gl.AMBIENT_AND_DIFFUSE):
                raise GLError(gl.INVALID_ENUM, f"ColorMaterial: mode {_name(mode)}")
            self._sync_color_material()
            li = self._arb_lighting()
            li.color_material_face, li.color_material_mode = int(face), int(mode)
            # "calling ColorMaterial(FRONT, AMBIENT) while COLOR_MATERIAL is enabled sets the
            # front material acm to the value of the current color"
            self._sync_color_material()
        except GLError as e:
            self._record(e)


# ============================================================================ the equation
F32 = np.float32
ZERO = F32(0.0)
ONE = F32(1.0)

# Packed per-light row (float32): the per-draw constants of one enabled light.
L_AMB, L_DIFF, L_SPEC = 0, 4, 8          # acli, dcli, scli (4 each)
L_POS = 12                               # Ppli xyz / w (local) or unit direction (w = 0)
L_LOCAL = 15                             # 1 if Ppli's w != 0
L_SDIR = 16                              # unit spot direction (3)
L_SEXP = 19                              # srli
L_COSC = 20                              # cos(crli)
L_SPOT = 21                              # 1 if crli != 180
L_K = 22                                 # k0, k1, k2
L_WIDTH = 25
# Packed material row (float32): acm, dcm, scm, ecm (4 each), srm.
M_AMB, M_DIFF, M_SPEC, M_EMIS, M_SHIN = 0, 4, 8, 12, 16
M_WIDTH = 17


class LightingSetup:
    """Per-draw float32 constants of the lighting equation, shared by both engines.

    Attributes
    ----------
    lights : float32 (L, 25)
        One row per enabled light (layout ``L_*``), in light-number order.
    materials : float32 (2, 17)
        Front and back material (layout ``M_*``).
    scene_ambient : float32 (4,)
        acs.
    track : int32 (2, 4)
        1 where (face, acm / dcm / scm / ecm) tracks the vertex color (COLOR_MATERIAL).
    local_viewer, separate_specular, two_side : bool
    """

    def __init__(self, lights, materials, scene_ambient, track, local_viewer,
                 separate_specular, two_side) -> None:
        self.lights = lights
        self.materials = materials
        self.scene_ambient = scene_ambient
        self.track = track
        self.local_viewer = bool(local_viewer)
        self.separate_specular = bool(separate_specular)
        self.two_side = bool(two_side)


def _unit64(v) -> np.ndarray:
    v = np.asarray(v, np.float64)
    n = math.sqrt(float(v @ v))
    return v / n if n > 0 else np.zeros_like(v)


def setup(li: LightingState, enabled: list[int], color_material: bool) -> LightingSetup:
    """Pack ``li`` for a draw: ``enabled`` lists the enabled light numbers (0..7);
    ``color_material`` says whether COLOR_MATERIAL is enabled."""
    rows = np.zeros((len(enabled), L_WIDTH), np.float64)
    for r, i in enumerate(enabled):
        L = li.lights[i]
        rows[r, L_AMB:L_AMB + 4] = L["ambient"]
        rows[r, L_DIFF:L_DIFF + 4] = L["diffuse"]
        rows[r, L_SPEC:L_SPEC + 4] = L["specular"]
        p = np.asarray(L["position"], np.float64)
        if p[3] != 0.0:
            rows[r, L_POS:L_POS + 3] = p[:3] / p[3]
            rows[r, L_LOCAL] = 1.0
        else:
            # VP_pli for a light at infinity: the unit vector of its direction (2.13.1)
            rows[r, L_POS:L_POS + 3] = _unit64(p[:3])
        rows[r, L_SDIR:L_SDIR + 3] = _unit64(L["spot_direction"])
        rows[r, L_SEXP] = L["spot_exponent"]
        rows[r, L_COSC] = math.cos(math.radians(L["spot_cutoff"]))
        rows[r, L_SPOT] = 0.0 if L["spot_cutoff"] == 180.0 else 1.0
        rows[r, L_K:L_K + 3] = L["attenuation"]
    mats = np.zeros((2, M_WIDTH), np.float64)
    for f, face in enumerate(("front", "back")):
        m = li.material[face]
        mats[f, M_AMB:M_AMB + 4] = m["ambient"]
        mats[f, M_DIFF:M_DIFF + 4] = m["diffuse"]
        mats[f, M_SPEC:M_SPEC + 4] = m["specular"]
        mats[f, M_EMIS:M_EMIS + 4] = m["emission"]
        mats[f, M_SHIN] = m["shininess"]
    track = np.zeros((2, 4), np.int32)
    if color_material:
        faces = {gl.FRONT: (0,), gl.BACK: (1,), gl.FRONT_AND_BACK: (0, 1)}[
            li.color_material_face]
        params = {gl.AMBIENT: (0,), gl.DIFFUSE: (1,), gl.SPECULAR: (2,), gl.EMISSION: (3,),
                  gl.AMBIENT_AND_DIFFUSE: (0, 1)}[li.color_material_mode]
        for f in faces:
            for p in params:
                track[f, p] = 1
    return LightingSetup(rows.astype(np.float32), mats.astype(np.float32),
                         np.asarray(li.model_ambient, np.float64).astype(np.float32), track,
                         li.local_viewer, li.color_control == gl.SEPARATE_SPECULAR_COLOR,
                         li.two_side)


# ---------------------------------------------------------------------------- normals
def normal_matrix(modelview, rescale: bool) -> np.ndarray:
    """The float32 (3, 3) matrix A with n' = n A (2.10.3): A = f Mu^-1, Mu the upper left 3x3
    of the (float32) modelview matrix, inverted in float64; f = 1 / sqrt(m31^2 + m32^2 +
    m33^2) from the third row of Mu^-1 under RESCALE_NORMAL, else 1. A singular Mu gives
    A = 0 (the spec leaves the normal undefined; lighting then sees n = 0)."""
    mu = np.asarray(modelview, np.float64)[:3, :3]
    try:
        inv = np.linalg.inv(mu)
    except np.linalg.LinAlgError:
        return np.zeros((3, 3), np.float32)
    if not np.all(np.isfinite(inv)):
        return np.zeros((3, 3), np.float32)
    if rescale:
        r = math.sqrt(float(inv[2] @ inv[2]))
        inv = inv / r if r > 0 else inv
    return inv.astype(np.float32)


def transform_normals(modelview, normal, *, rescale: bool = False,
                      normalize: bool = False, engine: str = "numpy") -> np.ndarray:
    """The final eye-space normals nf (2.10.3) of n vertices.

    Parameters
    ----------
    modelview : float32 (4, 4)
    normal : float32 (n, >= 3)
        Object-space normals (only x, y, z are read).
    rescale, normalize : bool
        RESCALE_NORMAL (folded into the matrix, see :func:`normal_matrix`) and NORMALIZE
        (nf = n'' * (1 / sqrt(n''.n'')) in float32; a zero normal stays zero).
    engine : {"numpy", "numba"}
        Bit-identical results.

    Returns
    -------
    float32 (n, 3)
        ``(n0 A0j + n1 A1j) + n2 A2j`` per component, float32.
    """
    a = normal_matrix(modelview, rescale)
    n = np.asarray(normal, np.float32)
    if engine == "numba":
        out = np.empty((n.shape[0], 3), np.float32)
        _normals_kernel(np.ascontiguousarray(n[:, :3]), a, bool(normalize), out)
        return out
    if engine != "numpy":
        raise ValueError(f"engine must be 'numba' or 'numpy', not {engine!r}")
    x, y, z = n[:, 0], n[:, 1], n[:, 2]
    out = np.empty((n.shape[0], 3), np.float32)
    for j in range(3):
        out[:, j] = (x * a[0, j] + y * a[1, j]) + z * a[2, j]
    if normalize:
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            ux, uy, uz = _unit(out[:, 0], out[:, 1], out[:, 2])
        out = np.stack([ux, uy, uz], axis=1).astype(np.float32)
    return out


# ---------------------------------------------------------------------------- the power
def power(x, e) -> np.ndarray:
    """x^e for x >= 0 (float32 arrays, broadcast): ``EXP_z(e * LOG_z(x))`` of
    NV_vertex_program (see the module docstring); 0^0 = 1, 0^e = 0 for e > 0."""
    x = np.asarray(x, np.float32)
    e = np.broadcast_to(np.asarray(e, np.float32), x.shape)
    return _vops.exp(_vops.mul(e, _vops.log(x)[2]))[2]


@jit(fastmath=False, error_model="numpy", nogil=True)
def power_s(x, e):
    """Scalar :func:`power` (Numba)."""
    return _vops.exp_s(_vops.mul_s(e, _vops.log_s(x)[2]))[2]


# ---------------------------------------------------------------------------- NumPy engine
def _dot3(ax, ay, az, bx, by, bz):
    return (ax * bx + ay * by) + az * bz


def _clamp0(x):
    return np.where(x > ZERO, x, ZERO).astype(np.float32)


def _unit(x, y, z):
    d = _dot3(x, y, z, x, y, z)
    ln = np.sqrt(d)
    ok = ln > ZERO
    inv = np.where(ok, ONE / np.where(ok, ln, ONE), ZERO).astype(np.float32)
    return x * inv, y * inv, z * inv


def _face_numpy(V, N, col, s: LightingSetup, f: int, sign):
    n = V.shape[0]
    vx, vy, vz = V[:, 0], V[:, 1], V[:, 2]
    nx, ny, nz = N[:, 0] * sign, N[:, 1] * sign, N[:, 2] * sign
    m = s.materials[f]

    def param(p, off):
        if s.track[f, p]:
            return col
        return np.broadcast_to(m[off:off + 4], (n, 4))

    acm, dcm, scm, ecm = param(0, M_AMB), param(1, M_DIFF), param(2, M_SPEC), param(3, M_EMIS)
    srm = m[M_SHIN]
    acs = s.scene_ambient
    pri = [ecm[:, c] + acm[:, c] * acs[c] for c in range(3)]
    sec = [np.zeros(n, np.float32) for _ in range(3)]
    if s.local_viewer:
        ex, ey, ez = _unit(-vx, -vy, -vz)
    for L in s.lights:
        if L[L_LOCAL] != ZERO:
            dx, dy, dz = L[L_POS] - vx, L[L_POS + 1] - vy, L[L_POS + 2] - vz
            d2 = _dot3(dx, dy, dz, dx, dy, dz)
            dist = np.sqrt(d2)
            ok = dist > ZERO
            inv = np.where(ok, ONE / np.where(ok, dist, ONE), ZERO).astype(np.float32)
            px, py, pz = dx * inv, dy * inv, dz * inv
            att = ONE / ((L[L_K] + L[L_K + 1] * dist) + L[L_K + 2] * d2)
        else:
            px, py, pz = (np.full(n, L[L_POS + k], np.float32) for k in range(3))
            att = np.full(n, ONE)
        if L[L_SPOT] != ZERO:
            x = _clamp0(_dot3(-px, -py, -pz, L[L_SDIR], L[L_SDIR + 1], L[L_SDIR + 2]))
            spot = np.where(x >= L[L_COSC], power(x, L[L_SEXP]), ZERO).astype(np.float32)
        else:
            spot = np.full(n, ONE)
        ndvp = _clamp0(_dot3(nx, ny, nz, px, py, pz))
        if s.local_viewer:
            hx, hy, hz = _unit(px + ex, py + ey, pz + ez)
        else:
            hx, hy, hz = _unit(px, py, pz + ONE)
        ndh = _clamp0(_dot3(nx, ny, nz, hx, hy, hz))
        sp = np.where(ndvp != ZERO, power(ndh, srm), ZERO).astype(np.float32)
        k = att * spot
        for c in range(3):
            t = acm[:, c] * L[L_AMB + c] + ndvp * (dcm[:, c] * L[L_DIFF + c])
            u = sp * (scm[:, c] * L[L_SPEC + c])
            if s.separate_specular:
                pri[c] = pri[c] + k * t
                sec[c] = sec[c] + k * u
            else:
                pri[c] = pri[c] + k * (t + u)
    cp = np.empty((n, 4), np.float32)
    cs = np.empty((n, 4), np.float32)
    for c in range(3):
        cp[:, c] = pri[c]
        cs[:, c] = sec[c]
    cp[:, 3] = dcm[:, 3]
    cs[:, 3] = ONE
    return cp, cs


# ---------------------------------------------------------------------------- Numba engine
@jit(fastmath=False, error_model="numpy", nogil=True)
def _unit_s(x, y, z):
    d = (x * x + y * y) + z * z
    ln = np.sqrt(d)
    if ln > ZERO:
        inv = ONE / ln
        return x * inv, y * inv, z * inv
    return x * ZERO, y * ZERO, z * ZERO


@jit(fastmath=False, error_model="numpy", nogil=True)
def _normals_kernel(n, a, normalize, out):
    for i in range(n.shape[0]):
        x, y, z = n[i, 0], n[i, 1], n[i, 2]
        tx = (x * a[0, 0] + y * a[1, 0]) + z * a[2, 0]
        ty = (x * a[0, 1] + y * a[1, 1]) + z * a[2, 1]
        tz = (x * a[0, 2] + y * a[1, 2]) + z * a[2, 2]
        if normalize:
            tx, ty, tz = _unit_s(tx, ty, tz)
        out[i, 0] = tx
        out[i, 1] = ty
        out[i, 2] = tz


@jit(fastmath=False, error_model="numpy", nogil=True)
def _light_kernel(V, N, col, lights, mats, acs, track, local_viewer, separate, nfaces, out):
    n = V.shape[0]
    nl = lights.shape[0]
    mat4 = np.empty((4, 4), np.float32)
    for i in range(n):
        vx, vy, vz = V[i, 0], V[i, 1], V[i, 2]
        ex, ey, ez = ZERO, ZERO, ZERO
        if local_viewer:
            ex, ey, ez = _unit_s(-vx, -vy, -vz)
        for f in range(nfaces):
            sign = ONE if f == 0 else -ONE
            nx, ny, nz = N[i, 0] * sign, N[i, 1] * sign, N[i, 2] * sign
            for p in range(4):
                for c in range(4):
                    mat4[p, c] = col[i, c] if track[f, p] != 0 else mats[f, 4 * p + c]
            srm = mats[f, M_SHIN]
            pr = mat4[3, 0] + mat4[0, 0] * acs[0]
            pg = mat4[3, 1] + mat4[0, 1] * acs[1]
            pb = mat4[3, 2] + mat4[0, 2] * acs[2]
            sr, sg, sb = ZERO, ZERO, ZERO
            for j in range(nl):
                if lights[j, L_LOCAL] != ZERO:
                    dx = lights[j, L_POS] - vx
                    dy = lights[j, L_POS + 1] - vy
                    dz = lights[j, L_POS + 2] - vz
                    d2 = (dx * dx + dy * dy) + dz * dz
                    dist = np.sqrt(d2)
                    inv = ONE / dist if dist > ZERO else ZERO
                    px, py, pz = dx * inv, dy * inv, dz * inv
                    att = ONE / ((lights[j, L_K] + lights[j, L_K + 1] * dist)
                                 + lights[j, L_K + 2] * d2)
                else:
                    px, py, pz = lights[j, L_POS], lights[j, L_POS + 1], lights[j, L_POS + 2]
                    att = ONE
                if lights[j, L_SPOT] != ZERO:
                    x = ((-px) * lights[j, L_SDIR] + (-py) * lights[j, L_SDIR + 1]) \
                        + (-pz) * lights[j, L_SDIR + 2]
                    x = x if x > ZERO else ZERO
                    spot = power_s(x, lights[j, L_SEXP]) if x >= lights[j, L_COSC] else ZERO
                else:
                    spot = ONE
                ndvp = (nx * px + ny * py) + nz * pz
                ndvp = ndvp if ndvp > ZERO else ZERO
                if local_viewer:
                    hx, hy, hz = _unit_s(px + ex, py + ey, pz + ez)
                else:
                    hx, hy, hz = _unit_s(px, py, pz + ONE)
                ndh = (nx * hx + ny * hy) + nz * hz
                ndh = ndh if ndh > ZERO else ZERO
                sp = power_s(ndh, srm) if ndvp != ZERO else ZERO
                k = att * spot
                tr = mat4[0, 0] * lights[j, L_AMB] + ndvp * (mat4[1, 0] * lights[j, L_DIFF])
                tg = mat4[0, 1] * lights[j, L_AMB + 1] + ndvp * (mat4[1, 1] * lights[j, L_DIFF + 1])
                tb = mat4[0, 2] * lights[j, L_AMB + 2] + ndvp * (mat4[1, 2] * lights[j, L_DIFF + 2])
                ur = sp * (mat4[2, 0] * lights[j, L_SPEC])
                ug = sp * (mat4[2, 1] * lights[j, L_SPEC + 1])
                ub = sp * (mat4[2, 2] * lights[j, L_SPEC + 2])
                if separate:
                    pr = pr + k * tr
                    pg = pg + k * tg
                    pb = pb + k * tb
                    sr = sr + k * ur
                    sg = sg + k * ug
                    sb = sb + k * ub
                else:
                    pr = pr + k * (tr + ur)
                    pg = pg + k * (tg + ug)
                    pb = pb + k * (tb + ub)
            out[f, 0, i, 0] = pr
            out[f, 0, i, 1] = pg
            out[f, 0, i, 2] = pb
            out[f, 0, i, 3] = mat4[1, 3]
            out[f, 1, i, 0] = sr
            out[f, 1, i, 1] = sg
            out[f, 1, i, 2] = sb
            out[f, 1, i, 3] = ONE


def light_vertices(eye: np.ndarray, normal: np.ndarray, color: np.ndarray, s: LightingSetup,
                   engine: str = "numba") -> dict:
    """Evaluate the lighting equation (2.13.1) at n vertices.

    Parameters
    ----------
    eye : float32 (n, 4)
        Vertex positions in eye coordinates; V is (x/w, y/w, z/w) (w = 1 exactly leaves the
        coordinates unchanged).
    normal : float32 (n, 3)
        The final transformed normals nf (2.10.3).
    color : float32 (n, 4)
        The current (vertex) colors, read by the COLOR_MATERIAL-tracked parameters.
    s : LightingSetup
    engine : {"numba", "numpy"}
        Bit-identical results.

    Returns
    -------
    dict "COL0", "COL1" (and "BFC0", "BFC1" in two-sided mode) -> float32 (n, 4)
        Primary and secondary colors, unclamped (the caller clamps, 2.13.6). In
        SINGLE_COLOR mode the secondary color is (0, 0, 0, 1).
    """
    eye = np.asarray(eye, np.float32)
    n = eye.shape[0]
    w = eye[:, 3:4]
    with np.errstate(divide="ignore", invalid="ignore"):
        V = np.ascontiguousarray(np.where(w == ONE, eye[:, :3], eye[:, :3] / w), np.float32)
    N = np.ascontiguousarray(normal, np.float32)
    col = np.ascontiguousarray(np.broadcast_to(color, (n, 4)), np.float32)
    nfaces = 2 if s.two_side else 1
    if engine == "numba":
        out = np.empty((nfaces, 2, n, 4), np.float32)
        _light_kernel(V, N, col, s.lights, s.materials, s.scene_ambient, s.track,
                      s.local_viewer, s.separate_specular, nfaces, out)
        res = {"COL0": out[0, 0], "COL1": out[0, 1]}
        if nfaces == 2:
            res["BFC0"], res["BFC1"] = out[1, 0], out[1, 1]
        return res
    if engine != "numpy":
        raise ValueError(f"engine must be 'numba' or 'numpy', not {engine!r}")
    with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):
        cp, cs = _face_numpy(V, N, col, s, 0, ONE)
        res = {"COL0": cp, "COL1": cs}
        if nfaces == 2:
            res["BFC0"], res["BFC1"] = _face_numpy(V, N, col, s, 1, -ONE)
    return res
