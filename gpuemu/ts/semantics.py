"""NV_texture_shader / NV_texture_shader2 operations, each defined once (TS 3.8.13.1, TS2).

The layout of :mod:`gpuemu.vp.semantics`, read by every engine (the NumPy interpreter
:mod:`gpuemu.ts.interpreter`, the generated kernel of :mod:`gpuemu.ts.compiler` and the fused
engine's texture-shader + combiners lane, which inlines it):

* **Element functions** (:func:`gpuemu._elementwise.element`): written with ``+ - * /``,
  comparisons, ``np.minimum`` / ``np.maximum`` and ``np.sqrt`` only (IEEE correctly rounded
  in NumPy and in Numba), in the spec's evaluation order, one body for NumPy arrays and Numba
  float32 scalars. Constants are float32 so nothing is promoted to float64.
* **The tables**, as :mod:`gpuemu.lang.terms` terms over the operands of one stage (unit u),
  ``Src(k, c)`` with k one of

  ========  =====================================================================
  ``TC``    the unit's interpolated (s, t, r, q)
  ``PREV``  the shader result of the unit's previous texture input (4 components)
  ``PARAM`` the unit's parameters (:data:`gpuemu.ts.plan.N_PARAMS`: a1 a2 a3 a4 scale
            bias eye_x eye_y eye_z)
  ``DOT``   the dot products of units u-2, u-1, u, u+1 (c = 0..3)
  ``EYE``   the q coordinate of units u-2, u-1, u (c = 0..2): the eye vector of REFLECT
  ``TEXEL`` the unit's fetched shader result (after :data:`SHADER_RESULTS`)
  ``RANGE`` DepthRange (min, max)
  ========  =====================================================================

  - :data:`TABLE`: one :class:`Operation` per shader operation: the texture coordinates of
    its fetch, the shader result it computes without one, its RGBA result where it differs
    from the shader result, the depth it replaces and the tests that discard the fragment.
  - :data:`DOT_INPUTS`: how the previous input enters a dot product (TS 3.8.13.1.14),
    :data:`DOT_PRODUCT` the dot product over them.
  - :data:`CULL_MODES`: the CULL_FRAGMENT tests (TS 3.8.13.1.5).
  - :data:`SHADER_RESULTS`: the shader and RGBA results of a fetched texel by base format
    (TS Tables 3.D and 3.E), over the texel's components ``Src(0, k)``.

Adding an operation: one :data:`TABLE` row (and an element function if the existing ones do
not compose to it), its name in :mod:`gpuemu.ts.ir` (and :mod:`gpuemu.ts.plan` /
:mod:`gpuemu.ts.consistency` for the dependencies it has), and tests
(``tests/gpuemu/ts/test_semantics.py`` runs every row through both engines).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._elementwise import element
from ..lang.terms import Call, Const, Src

__all__ = [
    "F0", "F1", "F2", "clamp01", "project", "dot3", "expand_normal", "signed_hilo_z",
    "offset_coord", "offset_scale_factor", "reflect", "depth_replace", "depth_in_range",
    "cull_less", "cull_gequal", "scale_by",
    "TC", "PREV", "PARAM", "DOT", "EYE", "TEXEL", "RANGE", "Operation", "TABLE",
    "DOT_INPUTS", "DOT_PRODUCT", "CULL_MODES", "SHADER_RESULTS", "OFFSET_SCALE", "CONSTANTS",
    "ELEMENTS", "element_name", "texel_components",
]

F0 = np.float32(0.0)
F1 = np.float32(1.0)
F2 = np.float32(2.0)


# ---------------------------------------------------------------------------------------------
# Element functions
# ---------------------------------------------------------------------------------------------

@element
def clamp01(x):
    """max(0, min(1, x)) as written in TS Table 3.D (PASS_THROUGH)."""
    return np.maximum(F0, np.minimum(F1, x))


@element
def project(c, q):
    """The projective division of TEXTURE_1D/2D/RECTANGLE/3D: c / q."""
    return c / q


@element
def dot3(s, t, r, x, y, z):
    """s*x + t*y + r*z, summed left to right (TS 3.8.13.1.14)."""
    return s * x + t * y + r * z


@element
def expand_normal(x):
    """EXPAND_NORMAL_NV mapping of an unsigned component: 2.0*x - 1.0."""
    return F2 * x - F1


@element
def signed_hilo_z(hi, lo):
    """Third component of a signed HILO dot product: sqrt(max(0, 1.0 - HI*HI - LO*LO))."""
    return np.sqrt(np.maximum(F0, F1 - hi * hi - lo * lo))


@element
def offset_coord(c, ds, dt, a_ds, a_dt):
    """s' = s + a1*DS + a3*DT (or t' = t + a2*DS + a4*DT), TS 3.8.13.1.8."""
    return c + a_ds * ds + a_dt * dt


@element
def offset_scale_factor(bias, scale, mag):
    """Scale = max(0, min(1, bias + scale*MAG)), TS 3.8.13.1.9."""
    return np.maximum(F0, np.minimum(F1, bias + scale * mag))


@element
def scale_by(k, x):
    """The RGB of an OFFSET_*_SCALE fetch: Scale * texel component."""
    return k * x


@element
def reflect(nx, ny, nz, ex, ey, ez):
    """R = 2*(N.E)/(N.N)*N - E (TS 3.8.13.1.18), evaluated left to right.

    Returns
    -------
    rx, ry, rz
    """
    k = F2 * (nx * ex + ny * ey + nz * ez) / (nx * nx + ny * ny + nz * nz)
    return k * nx - ex, k * ny - ey, k * nz - ez


@element
def depth_replace(dot_p, dot_c):
    """The replacement window depth dotP / dotC (TS 3.8.13.1.21)."""
    return dot_p / dot_c


@element
def depth_in_range(depth, lo, hi):
    """Whether a replaced depth lies in [near, far] (lo = min, hi = max); NaN is outside."""
    return (depth >= lo) & (depth <= hi)


@element
def cull_less(x):
    """CULL_FRAGMENT mode LESS: passes iff x < 0 (so -0.0 fails)."""
    return x < F0


@element
def cull_gequal(x):
    """CULL_FRAGMENT mode GEQUAL: passes iff x >= 0 (so -0.0 passes)."""
    return x >= F0


# ---------------------------------------------------------------------------------------------
# The tables
# ---------------------------------------------------------------------------------------------

#: Operand kinds of a stage's terms (``Src(k, c)``; see the module notes).
TC, PREV, PARAM, DOT, EYE, TEXEL, RANGE = range(7)
_F0 = Const("F0")
_F1 = Const("F1")


def _tc(c):
    return Src(TC, c)


def _prev(c):
    return Src(PREV, c)


def _dot(du):
    """The dot product of unit u + du (du = -2 .. 1)."""
    return Src(DOT, du + 2)


@dataclass(frozen=True)
class Operation:
    """What one shader operation reads and writes.

    Attributes
    ----------
    name : str
    coords : tuple of 3 terms, or None
        The (s, t, r) of its texture fetch; None: no fetch.
    shader : tuple of terms, or None
        The shader result it computes without a fetch (PASS_THROUGH: 4 components,
        DOT_PRODUCT: the dot product as component 0); a fetch's is :data:`SHADER_RESULTS`.
    rgba : tuple of 4 terms, or None
        The RGBA result where it is not the shader result (OFFSET_*_SCALE: over ``TEXEL``).
    depth : term or None
        The replaced window depth.
    tests : tuple of terms
        Conditions the fragment must pass (``"cull"``: the CULL_MODES tests of the stage's
        configuration).
    conventional : bool
        The fetch uses the unit's own coordinates, so the rasterizer's lambda applies
        (dependent fetches use lambda = 0, FAITHFULNESS 49).
    """

    name: str
    coords: tuple | None = None
    shader: tuple | None = None
    rgba: tuple | None = None
    depth: object = None
    tests: tuple = ()
    conventional: bool = False


def _project(c):
    return Call(project, (_tc(c), _tc(3)))


def _offset(c, a_ds, a_dt):
    return Call(offset_coord, (_tc(c), _prev(0), _prev(1), Src(PARAM, a_ds), Src(PARAM, a_dt)))


#: The OFFSET_*_SCALE factor: max(0, min(1, bias + scale * MAG)), MAG the previous input's.
OFFSET_SCALE = Call(offset_scale_factor, (Src(PARAM, 5), Src(PARAM, 4), _prev(2)))
_SCALED = tuple(Call(scale_by, (OFFSET_SCALE, Src(TEXEL, c))) for c in range(3)) + \
    (Src(TEXEL, 3),)
_OFFSET = (_offset(0, 0, 2), _offset(1, 1, 3), _F0)
_DEPTH = Call(depth_replace, (_dot(-1), _dot(0)))


def _reflect(e):
    call = Call(reflect, (_dot(-2), _dot(-1), _dot(0)) + e)
    return tuple(Call(call.fn, call.args, k) for k in range(3))


def _table() -> dict:
    ops = [
        Operation("NONE"),
        Operation("TEXTURE_1D", (_project(0), _F0, _F0), conventional=True),
        Operation("TEXTURE_2D", (_project(0), _project(1), _F0), conventional=True),
        Operation("TEXTURE_RECTANGLE", (_project(0), _project(1), _F0), conventional=True),
        Operation("TEXTURE_3D", (_project(0), _project(1), _project(2)), conventional=True),
        Operation("TEXTURE_CUBE_MAP", (_tc(0), _tc(1), _tc(2)), conventional=True),
        Operation("PASS_THROUGH", shader=tuple(Call(clamp01, (_tc(c),)) for c in range(4))),
        Operation("CULL_FRAGMENT", tests=("cull",)),
        Operation("OFFSET_TEXTURE_2D", _OFFSET),
        Operation("OFFSET_TEXTURE_2D_SCALE", _OFFSET, rgba=_SCALED),
        Operation("OFFSET_TEXTURE_RECTANGLE", _OFFSET),
        Operation("OFFSET_TEXTURE_RECTANGLE_SCALE", _OFFSET, rgba=_SCALED),
        Operation("DEPENDENT_AR_TEXTURE_2D", (_prev(3), _prev(0), _F0)),
        Operation("DEPENDENT_GB_TEXTURE_2D", (_prev(1), _prev(2), _F0)),
        Operation("DOT_PRODUCT", shader=(_dot(0),)),
        Operation("DOT_PRODUCT_DEPTH_REPLACE", depth=_DEPTH,
                  tests=(Call(depth_in_range, (_DEPTH, Src(RANGE, 0), Src(RANGE, 1))),)),
        Operation("DOT_PRODUCT_TEXTURE_2D", (_dot(-1), _dot(0), _F0)),
        Operation("DOT_PRODUCT_TEXTURE_RECTANGLE", (_dot(-1), _dot(0), _F0)),
        Operation("DOT_PRODUCT_TEXTURE_CUBE_MAP", (_dot(-2), _dot(-1), _dot(0))),
        Operation("DOT_PRODUCT_TEXTURE_3D", (_dot(-2), _dot(-1), _dot(0))),
        # dotN comes from unit i+1 (a forward dependency; its own input is at most unit i-2)
        Operation("DOT_PRODUCT_DIFFUSE_CUBE_MAP", (_dot(-1), _dot(0), _dot(1))),
        Operation("DOT_PRODUCT_REFLECT_CUBE_MAP",
                  _reflect((Src(EYE, 0), Src(EYE, 1), Src(EYE, 2)))),
        Operation("DOT_PRODUCT_CONST_EYE_REFLECT_CUBE_MAP",
                  _reflect((Src(PARAM, 6), Src(PARAM, 7), Src(PARAM, 8)))),
    ]
    return {op.name: op for op in ops}


TABLE = _table()

#: How the previous input (``PREV``) enters a dot product, by the plan's ``dot_mode``.
DOT_INPUTS = {
    "rgb": (_prev(0), _prev(1), _prev(2)),
    "hilo_unsigned": (_prev(0), _prev(1), _F1),
    "hilo_signed": (_prev(0), _prev(1), Call(signed_hilo_z, (_prev(0), _prev(1)))),
    "expand": tuple(Call(expand_normal, (_prev(c),)) for c in range(3)),
}


def DOT_PRODUCT(mode: str):
    """The dot product of a unit: (s, t, r) . the previous input by ``mode``."""
    return Call(dot3, (_tc(0), _tc(1), _tc(2)) + DOT_INPUTS[mode])


#: CULL_FRAGMENT: the test of each CULL_MODES_NV value on its coordinate ``Src(TC, 0)``.
CULL_MODES = {"LESS": Call(cull_less, (_tc(0),)), "GEQUAL": Call(cull_gequal, (_tc(0),))}

_T = tuple(Src(0, k) for k in range(4))
_COLOR = {
    "ALPHA": (_F1, _F1, _F1, _T[0]),
    "LUMINANCE": (_T[0], _T[0], _T[0], _F1),
    "INTENSITY": (_T[0],) * 4,
    "LUMINANCE_ALPHA": (_T[0], _T[0], _T[0], _T[1]),
    "RGB": (_T[0], _T[1], _T[2], _F1),
    "RGBA": _T,
}
#: Base format -> (shader result, RGBA result or None for (0, 0, 0, 0)) of a fetched texel
#: whose components are ``Src(0, k)`` (TS Tables 3.E and 3.D): colour formats expand to RGBA
#: and are their own RGBA result; HILO gives (HI, LO, 0, 0) and the offset groups (DS, DT,
#: MAG, I) with missing components 0, with RGBA (I, I, I, I) for DSDT_MAG_INTENSITY.
SHADER_RESULTS = {
    **{base: (sh, sh) for base, sh in _COLOR.items()},
    "HILO": (_T[:2] + (_F0, _F0), None),
    "DSDT": (_T[:2] + (_F0, _F0), None),
    "DSDT_MAG": (_T[:3] + (_F0,), None),
    "DSDT_MAG_INTENSITY": (_T, (_T[3],) * 4),
}

CONSTANTS = {"F0": F0, "F1": F1}

#: Every function a term may call, by the name generated kernels use.
ELEMENTS = {f.__name__: f for f in (
    clamp01, project, dot3, expand_normal, signed_hilo_z, offset_coord, offset_scale_factor,
    scale_by, reflect, depth_replace, depth_in_range, cull_less, cull_gequal)}
_NAMES = {id(f): name for name, f in ELEMENTS.items()}


def element_name(fn) -> str:
    """``name(fn)`` for :func:`gpuemu.lang.terms.render`."""
    return _NAMES[id(fn)]


def texel_components(base: str) -> int:
    """How many components a fetched texel of ``base`` has (what the results read)."""
    sh, rgba = SHADER_RESULTS[base]
    return 1 + max(t.comp for t in sh + (rgba or ()) if isinstance(t, Src))
