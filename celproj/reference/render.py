"""render_reference: the reference ray caster's entry point (models, lights, statistics).

Part of :mod:`celproj.reference` (the package docstring describes the method).
"""
from __future__ import annotations

import time

import numba
import numpy as np

from ..mesh.tetmesh import TetMesh
from ..projection.camera import Camera
from ..optics.transfer import TransferFunction
from ..optics.optical import (AbsorptionOnly, DepthCue, EmissionAbsorption, EmissionOnly,
                              Isosurface, MaximumIntensity, OpticalModel, get_model)
from .quadrature import AMBIENT, ENTRY_REL, HEADLIGHT, _G3W, _G3X, _GW, _GX, quadrature_levels
from .rays import _check_camera, _find_entries, pixel_ray_field, prepare_mesh
from .walk import _render_rows


# ------------------------------------------------------------------ public API
def _resolve_model(model, iso, mesh):
    if isinstance(model, OpticalModel):
        if iso is not None and not isinstance(model, Isosurface):
            raise ValueError("iso= is only used by the isosurface models")
        return model
    if isinstance(model, str):
        key = model.lower().replace("-", "_")
        if key in ("iso", "isosurface", "iso_flat", "isosurface_flat", "iso_lit", "isosurface_lit", "lit"):
            if iso is None:
                lo, hi = mesh.scalar_range
                iso = (0.5 * (lo + hi),)
            return Isosurface(isovalues=tuple(np.atleast_1d(np.asarray(iso, np.float64)).tolist()),
                              lit=key in ("iso_lit", "isosurface_lit", "lit"))
        if iso is not None:
            raise ValueError(f"iso= is only used by the isosurface models, not {model!r}")
        return get_model(key)
    raise ValueError(f"unknown optical model {model!r}")


def _lights(lights, ambient, camera, lit):
    if not lit:
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(3)
    if not lights:
        lights = [(camera.towards_viewer(), (HEADLIGHT,) * 3)]
    if ambient is None:
        ambient = (AMBIENT,) * 3
    ambient = np.broadcast_to(np.asarray(ambient, np.float64), (3,)) if np.ndim(ambient) == 0 else ambient
    dirs = []
    cols = []
    for item in lights:
        try:
            d, c = item
        except (TypeError, ValueError):
            raise ValueError("lights must be a list of (direction (3,), colour (3,)) pairs") from None
        d = np.asarray(d, np.float64).reshape(-1)
        c = np.asarray(c, np.float64).reshape(-1)
        if d.size != 3 or c.size != 3 or not np.all(np.isfinite(d)) or not np.all(np.isfinite(c)):
            raise ValueError("each light needs a finite direction (3,) and colour (3,)")
        nd = np.linalg.norm(d)
        if nd == 0:
            raise ValueError("a light direction must not be the zero vector")
        dirs.append(d / nd)
        cols.append(c)
    amb = np.asarray(ambient, np.float64).reshape(-1)
    if amb.size != 3:
        raise ValueError("ambient must be an (r, g, b) colour")
    return (np.array(np.reshape(dirs, (-1, 3)), order="C"), np.array(np.reshape(cols, (-1, 3)), order="C"),
            np.array(amb, order="C"))


def render_reference(mesh: TetMesh, camera: Camera, tf: TransferFunction | None = None, model="ea", *,
                     iso=None, lights=None, ambient=None, tol: float = 1e-6, background=(0.0, 0.0, 0.0, 0.0),
                     progress=None, depth_cue_sampling: str = "continuous", depth_reference=None,
                     clamp_lighting: bool = True, mip_mode: str = "channel",
                     max_steps: int | None = None, tile_rows: int = 32):
    """Render ``mesh`` by exact ray casting in float64.

    Parameters
    ----------
    mesh : TetMesh
    camera : Camera
        Orthographic (``Camera.orbit`` or any GL-style matrices with last rows (0, 0, 0, 1))
        or perspective (glFrustum-style projection; the whole mesh in front of the eye):
        every pixel's ray runs from the near to the far plane through its centre
        (:func:`pixel_ray_field`).
    tf : TransferFunction
        Colour and extinction per mesh unit (:mod:`celproj.optics.transfer`); not needed for
        isosurfaces.
    model : OpticalModel or str
        ``"ea"`` / ``"emission_absorption"``, ``"emission_only"``, ``"absorption_only"``,
        ``"mip"``, ``"depth_cue"``, ``"iso"`` (flat) or ``"iso_lit"`` (with ``iso=`` the
        iso-value(s)), or an instance of :mod:`celproj.optics.optical`'s models.
    iso : float or sequence of float, optional
        Iso-values when ``model`` is given by an isosurface name (default: the mid-range).
    lights : list of (direction (3,), colour (3,)), optional
        Directional lights of lit isosurfaces, model coordinates (double-sided, so the sign of
        a direction does not matter). Default (``None`` or empty): one headlight
        ``towards_viewer()`` of colour 0.8.
    ambient : float or (r, g, b), optional
        Ambient light colour of lit isosurfaces (default 0.2).
    tol : float
        Bound on the absolute error of every channel of every pixel from the evaluation of the
        volume rendering integral (quadrature and early ray termination), ``1e-15 <= tol <=
        0.5``. Geometry is exact up to float64 rounding (docs/reference_renderer.md).
    background : (r, g, b, a)
        Premultiplied; combined as the model's blending combines fragments with the cleared
        framebuffer (over, add, multiply, max).
    progress : callable(done_rows, total_rows), optional
        Called after each tile of rows.
    depth_cue_sampling : {"continuous", "front"}
        Depth cueing weight integrated along the ray (``"continuous"``, the definition) or
        taken at each cell's entry point (``"front"``: what a per-fragment fog does).
    depth_reference : (3,) array_like, optional
        Depth cueing: the depth ``z`` of a point ``x`` is its eye distance ``-z_eye``
        (default), or, with a model-space point ``c`` given, ``(x - c) . r``: the distance
        beyond the plane through ``c`` perpendicular to the rays (``celproj.projection.models.depthcue``
        measures from the bounding-sphere centre).
    clamp_lighting : bool
        Clamp the lit isosurface light colour to [0, 1] (GL clamps the vertex program's
        primary colour).
    mip_mode : {"channel", "scalar"}
        Maximum intensity projection: per channel the largest TF colour met along the ray and
        alpha the largest mapped scalar (``"channel"``, :mod:`celproj.optics.optical`'s definition,
        what MAX blending of the per-cell table values gives), or the TF colour of the
        largest scalar met (``"scalar"``); the same for a monotone TF.
    max_steps : int, optional
        Cell steps per pixel before the walk is abandoned (default ``2 n_cells + 64``);
        abandoned pixels are counted in ``stats["step_cap_pixels"]``.
    tile_rows : int
        Rows per kernel call (granularity of ``progress``).

    Returns
    -------
    image : ndarray, shape (H, W, 4), float64
        Premultiplied RGBA, rows bottom to top, not clamped.
    stats : dict
        Counters, the largest per-pixel error bound, timing, and per-pixel planes
        ``"error_bound"`` (H, W) float64, ``"transmittance"`` (H, W) float64 (EA, absorption,
        isosurfaces: the fraction of the background that shows through), ``"segments"``
        (H, W) int64, ``"entries"`` (H, W) int64, ``"first_hit"`` (H, W) float64 (isosurfaces:
        ray parameter of the first crossing, -1 where none).
    """
    t_start = time.perf_counter()
    if not isinstance(mesh, TetMesh):
        raise TypeError(f"mesh must be a TetMesh, got {type(mesh).__name__}")
    tol = float(tol)
    if not (1e-15 <= tol <= 0.5):
        raise ValueError(f"tol must lie in [1e-15, 0.5], got {tol!r}")
    if mip_mode not in ("channel", "scalar"):
        raise ValueError(f"mip_mode must be 'channel' or 'scalar', got {mip_mode!r}")
    if depth_cue_sampling not in ("continuous", "front"):
        raise ValueError(f"depth_cue_sampling must be 'continuous' or 'front', got {depth_cue_sampling!r}")
    m = _resolve_model(model, iso, mesh)
    bg = np.asarray(background, np.float64).reshape(-1)
    if bg.size != 4 or not np.all(np.isfinite(bg)):
        raise ValueError("background must be a finite (r, g, b, a)")
    if isinstance(m, EmissionAbsorption):
        code = 0
    elif isinstance(m, DepthCue):
        code = 5
    elif isinstance(m, EmissionOnly):
        code = 1
    elif isinstance(m, AbsorptionOnly):
        code = 2
    elif isinstance(m, MaximumIntensity):
        code = 3
    elif isinstance(m, Isosurface):
        code = 4
    else:
        raise ValueError(f"the reference renderer has no rule for model {m!r}")
    if code != 4:
        if not isinstance(tf, TransferFunction):
            raise ValueError(f"model {m.name} needs a TransferFunction (tf=)")
        # writable copies: Numba types read-only arrays separately (one more compilation)
        ts, rgb, tau = (np.array(a, dtype=np.float64, order="C", copy=True) for a in (tf.s, tf.rgb, tf.tau))
    else:
        ts, rgb, tau = np.zeros(1), np.zeros((1, 3)), np.zeros(1)
    emission = getattr(m, "emission", "associated")
    assoc = emission == "associated"
    escale = float(getattr(m, "emission_scale", 1.0))
    dmode, near, far, density = 0, 0.0, 1.0, 1.0
    if code == 5:
        if m.mode not in ("linear", "exp"):
            raise ValueError(f"unknown depth-cue mode {m.mode!r}")
        dmode = 0 if m.mode == "linear" else 1
        near, far, density = float(m.near), float(m.far), float(m.density)
    if code == 4:
        isov = np.array(m.isovalues, dtype=np.float64)
        icol = np.array(m.colors, dtype=np.float64).reshape(-1, 3).copy()
        iop = np.array(m.opacities, dtype=np.float64)
        lit = bool(m.lit)
    else:
        isov, icol, iop, lit = np.zeros(0), np.zeros((0, 3)), np.zeros(0), False
    ldir, lcol, amb = _lights(lights, ambient, camera, lit)

    mvp, (vx, vy, vw, vh), persp = _check_camera(camera, with_kind=True)
    setup = prepare_mesh(mesh)
    origin, r, lam_far = pixel_ray_field(camera)
    mv = np.asarray(camera.modelview, np.float64)
    if depth_reference is None:
        zo = -(origin @ mv[2, :3] + mv[2, 3])                  # eye distance at the near plane
        z1 = -(r @ mv[2, :3])
    else:
        c = np.asarray(depth_reference, np.float64).reshape(-1)
        if c.size != 3 or not np.all(np.isfinite(c)):
            raise ValueError("depth_reference must be a finite model-space point (3,)")
        zo = np.einsum("hwk,hwk->hw", origin - c, r)
        z1 = np.ones(zo.shape)
    if persp:
        ptr, e_lam, e_cell, e_face = _find_entries(setup, mvp, vw, vh, None, True, origin, r)
    else:
        ptr, e_lam, e_cell, e_face = _find_entries(setup, mvp, vw, vh, float(lam_far.flat[0]))
    deltas, econsts, Zs = quadrature_levels(tol)
    t_stop = 0.5 * tol if code in (0, 2, 4) else -1.0
    if max_steps is None:
        max_steps = 2 * setup.n_cells + 64
    entry_tol = ENTRY_REL * max(setup.diagonal, 1e-300)

    npx = vw * vh
    origin_f = np.ascontiguousarray(origin.reshape(npx, 3))
    r_f = np.ascontiguousarray(r.reshape(npx, 3))
    lam_f = np.ascontiguousarray(lam_far.reshape(npx))
    z1_f = np.ascontiguousarray(np.asarray(z1, np.float64).reshape(npx))
    zo_f = np.ascontiguousarray(zo.reshape(npx))
    out = np.zeros((npx, 7))
    bound = np.zeros(npx)
    counts = np.zeros((npx, 6), np.int64)
    level = np.zeros(npx, np.int64)
    tile_rows = max(1, int(tile_rows))
    t_kernel = time.perf_counter()
    for j0 in range(0, vh, tile_rows):
        j1 = min(vh, j0 + tile_rows)
        _render_rows(j0 * vw, j1 * vw, origin_f, r_f, lam_f, zo_f, z1_f, ptr, e_lam, e_cell, e_face,
                     setup.normals, setup.offsets, setup.neighbor, setup.neighbor_face, setup.gradient,
                     setup.gradient_constant, setup.tie_tol, entry_tol, int(max_steps), code, ts, rgb, tau,
                     assoc, escale, t_stop, tol, deltas, econsts, Zs, _GX, _GW, _G3X, _G3W, dmode, near, far,
                     density, depth_cue_sampling == "continuous", isov, icol, iop, lit, ldir, lcol, amb,
                     bool(clamp_lighting), mip_mode == "scalar", out, bound, counts, level)
        if progress is not None:
            progress(j1, vh)
    t_done = time.perf_counter()

    raw = out.reshape(vh, vw, 7)
    img = np.empty((vh, vw, 4))
    if code == 0:
        T = np.exp(-raw[..., 3])
        alpha = -np.expm1(-raw[..., 3])
        img[..., :3] = raw[..., :3] + T[..., None] * bg[:3]
        img[..., 3] = alpha + T * bg[3]
    elif code == 4:
        T = raw[..., 3].copy()
        img[..., :3] = raw[..., :3] + T[..., None] * bg[:3]
        img[..., 3] = (1.0 - T) + T * bg[3]
    elif code in (1, 5):
        T = np.ones((vh, vw))
        img[..., :3] = raw[..., :3] + bg[:3]
        img[..., 3] = bg[3]
    elif code == 2:
        T = np.exp(-raw[..., 3])
        img[...] = T[..., None] * bg
    else:
        T = np.ones((vh, vw))
        img[...] = np.maximum(raw[..., :4], bg)
    cnt = counts.reshape(vh, vw, 6)
    nseg = int(cnt[..., 0].sum())
    elapsed = t_done - t_kernel
    stats = {
        "path": "reference", "model": m.name, "tol": tol, "delta": float(deltas[0]),
        "width": vw, "height": vh, "rays": npx,
        "rays_hit": int(np.count_nonzero(cnt[..., 1])), "segments": nseg,
        "entries_used": int(cnt[..., 1].sum()), "entries_found": int(ptr[-1]),
        "entries_skipped": int(cnt[..., 2].sum()), "step_cap_pixels": int(cnt[..., 3].sum()),
        "flat_exits": int(cnt[..., 4].sum()), "fold_exits": int(cnt[..., 5].sum()),
        "folded_faces": setup.n_folded_faces, "max_error_bound": float(bound.max()) if npx else 0.0,
        "refined_pixels": int(np.count_nonzero(level)), "unconverged_pixels": int(np.count_nonzero(bound > tol)),
        "degenerate_cells_removed": setup.n_removed, "time_total_s": time.perf_counter() - t_start,
        "time_kernel_s": elapsed, "rays_per_second": npx / elapsed if elapsed > 0 else float("inf"),
        "threads": numba.get_num_threads(),
        "error_bound": bound.reshape(vh, vw), "transmittance": T, "segments_per_pixel": cnt[..., 0].copy(),
        "entries": cnt[..., 1].copy(), "first_hit": raw[..., 6].copy() if code == 4 else np.full((vh, vw), -1.0),
    }
    return img, stats
