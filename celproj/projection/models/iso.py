"""Opaque isosurfaces: flat and lit, any number of iso-values and of directional lights.

Slides "Flat shaded opaque isosurfaces" (no visibility ordering; a 2D table over
``(s_f, s_b)``: RGBA = diffuse material colour, alpha 1 where an iso-value lies between them,
0 elsewhere; "correct visibility via alpha-test and z-test"), "Isosurface Lighting" (the
vertex program computes the lighting as the primary colour from the cell's gradient, it
modulates the table colour; "virtually arbitrary number of directional light sources") and
"Multiple Isosurfaces". docs/cell_projection_models.md derives the choices:

* **Table**: 2D over (s_back, s_front), one slice of a 3D texture (so the slides' texture
  shader, ``cellproj_geforce3.ts``, and the Radeon program read it unchanged; the length
  coordinate clamps onto the slice). Texel ``[i_f, i_b]`` holds the colour of the *first*
  iso-value crossed from ``s_f`` towards ``s_b`` (the front-most along the ray), alpha 1 if
  one is crossed. Where none is crossed the colour is that of the iso-value nearest to being
  crossed, so bilinear filtering near the coverage boundary does not darken the colour.
  ``alpha="binary"`` is the slides' 0/1 alpha: with LINEAR filtering and the alpha test at 0.5
  the coverage boundary lands half-way between nodes (up to half a node spacing off in
  ``s``). ``alpha="ramp"`` stores ``clamp(0.5 + (margin + h/32) / (2 h))`` (``margin`` = how far
  inside the crossing region the node is, in scalar units; ``h`` the node spacing): its
  bilinear interpolation is exactly 0.5 at ``h/32`` outside the boundary ``s_f = iso`` /
  ``s_b = iso`` (away from the corners), so the alpha test places the surface to the table's
  8-bit precision, dilated by ``h/32`` (:data:`RAMP_BIAS`) so that neighbouring cells overlap.
* **State**: alpha test ``GREATER 0.5``, depth test ``LESS`` with depth writes, no blending,
  no sort. The depth written is the front face's (the entry point's), not the isosurface's:
  along a ray the cells' entry points are ordered like the cells, so the first cell with a
  crossing wins and the image is exact; only the depth *values* left in the buffer are those of
  the entry points (documented; see the docs for why DOT_PRODUCT_DEPTH_REPLACE does not fit).
* **Lighting** (``lit=True``): :func:`isolit_program` generates the vertex program for any
  number of lights (the slide's listing per light, its ``MAD`` corrected), the combiners
  (``cellproj_modulate_geforce3.rc``) or the ATI shader (``cellproj_modulate_radeon8500.afs``)
  multiply the table colour by the primary colour. With no light given, one white headlight
  (direction ``c[12]``, towards the viewer) is used.

The fragment stage is data (:class:`~celproj.projection.models.TableStage`: this table,
modulated when lit); each path builds its own version of it (:mod:`celproj.projection.paths`).
"""
from __future__ import annotations

import numpy as np

from gpuemu import gl, programs

from . import Blend, ModelRequest, ModelSetup, TableStage, register

__all__ = ["iso_table", "first_crossing", "isolit_program", "light_parameters", "iso_setup",
           "ISO_ALPHA", "RAMP_BIAS", "MAX_LIGHTS", "DEFAULT_COLORS", "ALPHA_TEST"]

ISO_ALPHA = ("binary", "ramp")
#: The ramp table's half level lies ``RAMP_BIAS * h`` outside the crossing region: two cells
#: that share a face then overlap by that much in ``s`` instead of leaving a gap where rounding
#: (8-bit alpha, the cards' exit-point error) puts both boundaries a hair inside; measured in
#: docs/cell_projection_models.md ("Multiple isosurfaces").
RAMP_BIAS = 1.0 / 32.0
#: Alpha test of the opaque isosurfaces.
ALPHA_TEST = (gl.GREATER, 0.5)
#: c[30] ambient, c[32 + 2i] / c[33 + 2i] direction / colour of light i: 32 lights fill c[95];
#: the instruction limit (128) allows fewer: see isolit_program.
MAX_LIGHTS = 25
#: Default iso-value colours (cycled).
DEFAULT_COLORS = ((0.9, 0.9, 0.9), (0.95, 0.55, 0.2), (0.3, 0.6, 0.95), (0.45, 0.85, 0.35),
                  (0.9, 0.3, 0.5), (0.95, 0.85, 0.3))
AMBIENT = 0.2
HEADLIGHT = 0.8


# ------------------------------------------------------------------------------ the table
def _margins(isovalues, sf, sb):
    """``(..., k)`` float64: how far each iso-value is inside [min(sf, sb), max(sf, sb)]
    (>= 0: crossed), and ``(..., k)`` position of the crossing along the segment (0 front)."""
    iso = np.asarray(isovalues, np.float64)
    sf = np.asarray(sf, np.float64)[..., None]
    sb = np.asarray(sb, np.float64)[..., None]
    lo, hi = np.minimum(sf, sb), np.maximum(sf, sb)
    margin = np.minimum(iso - lo, hi - iso)
    ds = sb - sf
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(ds != 0, (iso - sf) / np.where(ds != 0, ds, 1.0), 0.0)
    return margin, u


def first_crossing(isovalues, sf, sb):
    """Index of the first iso-value crossed from ``sf`` towards ``sb`` (float64 math).

    Parameters
    ----------
    isovalues : (k,) float
    sf, sb : array_like
        Front and back scalars, broadcast together.

    Returns
    -------
    index : int64 array
        The iso-value with the smallest crossing position among those with ``min(sf, sb) <=
        iso <= max(sf, sb)``; -1 where none is crossed.
    margin : float64 array
        The largest crossing margin (>= 0 iff some iso-value is crossed).
    nearest : int64 array
        The iso-value with the largest margin (the one nearest to being crossed).
    """
    margin, u = _margins(isovalues, sf, sb)
    hit = margin >= 0
    u = np.where(hit, u, np.inf)
    idx = np.argmin(u, axis=-1)
    any_hit = hit.any(axis=-1)
    return np.where(any_hit, idx, -1), margin.max(axis=-1), np.argmax(margin, axis=-1)


def iso_table(isovalues, colors, nodes, n_s: int, alpha: str = "binary") -> np.ndarray:
    """The 2D isosurface table as TexImage3D texels of one slice.

    Parameters
    ----------
    isovalues : (k,) float
        In the scalar's units.
    colors : (k, 3) float
        Material colour per iso-value, in [0, 1].
    nodes : (float, float)
        Scalars of the first and last node (the texel centres).
    n_s : int
        Texels per axis.
    alpha : {"binary", "ramp"}

    Returns
    -------
    float32 (1, n_s, n_s, 4)
        ``[0, i_f, i_b]`` (depth 1, height = t = s_front, width = s = s_back).
    """
    if alpha not in ISO_ALPHA:
        raise ValueError(f"iso alpha must be one of {ISO_ALPHA}, got {alpha!r}")
    cols = np.asarray(colors, np.float64)
    s = np.linspace(nodes[0], nodes[1], n_s)
    SF, SB = np.meshgrid(s, s, indexing="ij")
    idx, margin, nearest = first_crossing(isovalues, SF, SB)
    pick = np.where(idx >= 0, idx, nearest)
    out = np.empty((n_s, n_s, 4))
    out[..., :3] = cols[pick]
    if alpha == "binary":
        out[..., 3] = (idx >= 0).astype(np.float64)
    else:
        h = (nodes[1] - nodes[0]) / (n_s - 1)
        out[..., 3] = np.clip(0.5 + (margin + RAMP_BIAS * h) / (2.0 * h), 0.0, 1.0)
    return out[None].astype(np.float32)


def iso_segment(isovalues, colors):
    """``segment(sf, sb, l) -> (..., 4)`` float64: the exact first-crossing RGBA (colour,
    alpha 1) or 0 where nothing is crossed; the length is ignored."""
    cols = np.asarray(colors, np.float64)

    def segment(sf, sb, l=None):
        idx, _, _ = first_crossing(isovalues, sf, sb)
        out = np.zeros(np.shape(idx) + (4,))
        hit = idx >= 0
        out[hit, :3] = cols[idx[hit]]
        out[hit, 3] = 1.0
        return out

    return segment


# ------------------------------------------------------------------------------ lighting
def isolit_program(n_lights: int, headlight: bool = False) -> str:
    """``cellproj_isolit.vp`` with the slide's lighting block for ``n_lights`` lights.

    Light ``i`` reads its direction from ``c[32 + 2i]`` and its colour from ``c[33 + 2i]``
    (``headlight``: one light whose direction is ``c[12]``, towards the viewer, colour
    ``c[33]``). Three instructions per light.

    Raises
    ------
    ValueError
        ``n_lights`` outside 1..MAX_LIGHTS (parameters end at c[95], instructions at 128).
    """
    n = int(n_lights)
    if headlight:
        n = 1
    if not 1 <= n <= MAX_LIGHTS:
        raise ValueError(f"lit isosurfaces take 1 to {MAX_LIGHTS} directional lights (VP1.0: "
                         f"128 instructions, 3 per light), got {n_lights}")
    text = programs.read("weiler2002/cellproj_isolit.vp")
    start = text.index("MOV R3, c[30];")
    end = text.index("MOV o[COL0], R3;")
    block = ["MOV R3, c[30];                      # ambient color"]
    for i in range(n):
        d = "c[12]" if headlight else f"c[{32 + 2 * i}]"
        block += [f"DP3 R2, R1, {d};{' ' * (19 - len(d))}# <dir {i + 1}; gradient>",
                  "MAX R2, R2, -R2;                    # double sided lighting",
                  f"MAD R3, c[{33 + 2 * i}], R2, R3;{' ' * (14 - len(str(33 + 2 * i)))}"
                  f"# add light {i + 1}"]
    what = "one headlight (direction c[12], towards the viewer)" if headlight else \
        f"{n} directional light{'s' * (n != 1)} (light i: c[32 + 2i] direction, c[33 + 2i] colour)"
    head = text[:start].replace("!!VP1.0\n", "!!VP1.0\n# Generated by celproj.projection.models.iso."
                                f"isolit_program: {what}.\n# The header below is that of "
                                "cellproj_isolit.vp, the two-light original.\n", 1)
    out = head + "\n".join(block) + "\n" + text[end:]
    from gpuemu import vp
    vp.assemble(out, f"<isolit_program({n_lights})>")      # the limits are the assembler's
    return out


def light_parameters(lights, ambient=AMBIENT, headlight: bool = False) -> dict:
    """Program parameters of :func:`isolit_program`: ``{30: ambient, 32 + 2i: direction,
    33 + 2i: colour}`` (float32 (4,)); directions normalized, colour alpha 0, ambient alpha 1."""
    amb = np.broadcast_to(np.asarray(ambient, np.float64), (3,))
    p = {30: np.array([*amb, 1.0], np.float32)}
    if headlight:
        p[33] = np.array([HEADLIGHT] * 3 + [0.0], np.float32)
        return p
    for i, (d, c) in enumerate(lights):
        d = np.asarray(d, np.float64).reshape(3)
        nrm = np.linalg.norm(d)
        if not (np.isfinite(nrm) and nrm > 0):
            raise ValueError(f"light {i + 1}: direction must be a non-zero finite vector, got {d}")
        c = np.broadcast_to(np.asarray(c, np.float64), (3,))
        p[32 + 2 * i] = np.array([*(d / nrm), 0.0], np.float32)
        p[33 + 2 * i] = np.array([*c, 0.0], np.float32)
    return p


# ------------------------------------------------------------------------------ the model
def iso_setup(req: ModelRequest, lit: bool = False) -> ModelSetup:
    """The :class:`~celproj.projection.models.ModelSetup` of flat (``lit=False``) or lit isosurfaces.

    ``req.iso`` gives the iso-values (default: the middle of the scalar range); options:
    ``colors`` (one (r, g, b) per iso-value), ``alpha`` (``"binary"``/``"ramp"``), ``ambient``
    (lit), ``lit``.
    """
    from ...optics.optical import Isosurface

    opts = dict(req.options or {})
    lit = bool(opts.pop("lit", lit))
    alpha = opts.pop("alpha", "binary")
    if alpha not in ISO_ALPHA:
        raise ValueError(f"iso alpha must be one of {', '.join(ISO_ALPHA)}, got {alpha!r}")
    lo, hi = req.scalar_range
    iso = tuple(float(v) for v in req.iso) or (0.5 * (lo + hi),)
    if not all(np.isfinite(iso)):
        raise ValueError(f"iso-values must be finite, got {iso}")
    cols = opts.pop("colors", None)
    if cols is None:
        cols = [DEFAULT_COLORS[i % len(DEFAULT_COLORS)] for i in range(len(iso))]
    cols = np.asarray(cols, np.float64)
    if cols.shape != (len(iso), 3) or not np.all(np.isfinite(cols)):
        raise ValueError(f"need one (r, g, b) colour per iso-value ({len(iso)}), got shape "
                         f"{cols.shape}")
    cols = np.clip(cols, 0.0, 1.0)
    ambient = opts.pop("ambient", AMBIENT)
    if opts:
        raise ValueError(f"unknown iso model options: {', '.join(sorted(opts))}")
    notes = []
    if req.path in ("geforce3", "radeon8500"):
        notes.append("framebuffer alpha is the filtered table alpha that passed the alpha "
                     "test (0.5 to 1), as the slides' fragment stage passes it on: read it as "
                     "coverage, not opacity")
    outside = [v for v in iso if not lo <= v <= hi]
    if outside:
        notes.append(f"iso-values {outside} lie outside the scalar range [{lo:g}, {hi:g}]: "
                     f"nothing to draw for them")
    segment = iso_segment(iso, cols)

    def texels(setup, res):
        return iso_table(iso, cols, res.nodes, res.n_s, alpha)

    params, text, vp_name = {}, None, "weiler2002/cellproj.vp"
    left_out = ["visibility sort (opaque: alpha and depth test)", "blending",
                "3D table (the first crossing does not depend on the length: one slice)"]
    if lit:
        headlight = not req.lights
        text = isolit_program(max(len(req.lights), 1), headlight=headlight)
        params = light_parameters(req.lights, ambient, headlight)
        vp_name = "weiler2002/cellproj_isolit.vp"
        if headlight:
            notes.append("no light given: one white headlight (direction towards the viewer)")
    else:
        left_out.append("lighting instructions (flat shading)")
    return ModelSetup(
        name="iso-lit" if lit else "iso",
        optical=Isosurface(iso, tuple(map(tuple, cols)), lit=lit), tf=None,
        vertex_program=vp_name, vertex_program_text=text, parameters=params, table="2d",
        table_format=gl.RGBA8, segment=segment, blend=Blend(enabled=False), sort=False,
        depth_test=True, clear_color=(0.0, 0.0, 0.0, 0.0), alpha_test=ALPHA_TEST,
        stage=TableStage(texels=texels, modulate=lit), left_out=left_out, notes=notes,
        reference_options={"ambient": ambient} if lit else {})


register("iso", lambda req: iso_setup(req, lit=False), aliases=("isosurface", "flat-iso"))
register("iso-lit", lambda req: iso_setup(req, lit=True), aliases=("isolit", "lit-iso", "iso_lit"))
