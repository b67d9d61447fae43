"""Run-time accounting: which parts of the pipeline a render left out, and the time saved.

Every render reports what it did not run in ``stats["left_out"]`` (:mod:`celproj.render`,
:mod:`celproj.projection.models`). The time saved by a left-out part is **measured** where the renderer
can force the part back on (``Renderer.render(force=...)``, which keeps the image bit for bit):
the median time of the render with the part forced on minus the median time without, the same
scene and settings, the renders interleaved in one run (method ``"forced"``). The difference is
of two noisy medians: on a small scene it can be slightly negative (the forced 3D table is the
one exception to bit for bit, below). Where no switch exists the
part is timed in isolation with the code the renderer would have run (method ``"isolated"``),
or reported as not measured, with the reason:

=====================================  ===================================================
left-out part (``left_out`` text)      measurement
=====================================  ===================================================
visibility sort                        forced: ``force=("sort",)`` computes the visibility
                                       order (and draws in mesh order, so the commutative
                                       blend rounds as before); also ``"isolated"``:
                                       :func:`celproj.projection.ordering.visibility_order` alone
depth buffer                           forced: ``force=("depth_buffer",)``: a depth buffer
                                       is allocated and cleared, test ALWAYS, writes on
lighting instructions                  forced: ``force=("lighting",)``: the lit program's
                                       lighting block (7 instructions, one light) into
                                       temporaries
blending                               forced: ``force=("blending",)``: BlendFunc(ONE, ZERO)
3D table (a 2D table serves)           forced: ``force=("table_3d",)``: the model's
                                       one-slice table built and uploaded as a full
                                       ``n_l``-slice 3D table (every slice evaluated, the
                                       same fetch); the image agrees within 1/255, not bit
                                       for bit (trilinear weights between equal slices
                                       round differently in float32). Warm (the table cached,
                                       per frame) and, as ``"forced-cold"``, with the table
                                       cache cleared before every render (what a new TF
                                       costs; not added to the total)
pre-integration table (float path, or  isolated: :func:`celproj.optics.preintegration.build_table`
a model without a table)               of the render's TF at its table size (cache off);
                                       the renderer caches its table per TF and geometry,
                                       so this is saved once per TF, not per frame
the emulated pipeline (reference)      not measured
=====================================  ===================================================
"""
from __future__ import annotations

import time

import numpy as np

__all__ = ["time_saved", "total_saved", "TIMED_PARTS"]

#: The parts timed in isolation (keywords matched in the left_out texts); the parts of
#: :data:`celproj.render.FORCEABLE` are measured by forcing them on.
TIMED_PARTS = ("visibility sort", "pre-integration table")


def _median_time(fn, repeats: int) -> float:
    ts = []
    for _ in range(max(int(repeats), 1)):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def forced_savings(renderer, render_kwargs: dict, parts, *, repeats: int = 3,
                   cold_tables: bool = False) -> dict:
    """Median render time with each of ``parts`` forced on minus the median without.

    Parameters
    ----------
    renderer : celproj.projection.renderer.Renderer
    render_kwargs : dict
        The render's keyword arguments (without ``force``).
    parts : sequence of str
        Names of :data:`celproj.render.FORCEABLE`.
    repeats : int
        Timed renders per variant (each variant rendered once more first, untimed, so compiled
        kernels and cached tables are warm); the variants are interleaved.
    cold_tables : bool
        Clear the pre-integration table cache before every timed render (both variants pay
        their table build).

    Returns
    -------
    dict
        ``part -> (seconds saved (float, may be slightly negative), median seconds without,
        median seconds forced)``.
    """
    from ..projection.paths import clear_table_cache

    kw = {k: v for k, v in render_kwargs.items() if k != "force"}
    kw.setdefault("progress", False)
    variants = [()] + [(p,) for p in parts]
    for v in variants:                              # warm
        renderer.render(force=v, **kw)
    ts = {v: [] for v in variants}
    for _ in range(max(int(repeats), 1)):
        for v in variants:
            if cold_tables:
                clear_table_cache()
            t0 = time.perf_counter()
            renderer.render(force=v, **kw)
            ts[v].append(time.perf_counter() - t0)
    base = float(np.median(ts[()]))
    return {v[0]: (float(np.median(ts[v])) - base, base, float(np.median(ts[v])))
            for v in variants[1:]}


def time_saved(left_out, mesh, camera, tf=None, *, table_size: int = 64, repeats: int = 3,
               renderer=None, render_kwargs: dict | None = None) -> list:
    """The time each left-out part would have taken.

    Parameters
    ----------
    left_out : list of str
        ``stats["left_out"]`` of a render.
    mesh : TetMesh
    camera : Camera
        The render's camera (its view direction orders the cells).
    tf : TransferFunction, optional
        The render's TF (for the table).
    table_size : int
        Table texels per axis.
    repeats : int
        Median of this many runs (forced renders: per variant).
    renderer : celproj.projection.renderer.Renderer, optional
        With ``render_kwargs``: measure the forceable parts by forcing them on
        (:func:`forced_savings`); without, they are not measured.
    render_kwargs : dict, optional
        The render's keyword arguments (``path``, ``model``, ``camera``, ``size``, ...).

    Returns
    -------
    list of dict
        One per left-out part (and, for the visibility sort, a second ``"isolated"`` entry
        when it was also forced; for the 3D table a second ``"forced-cold"`` one): ``part``
        (the text), ``seconds`` (float or None), ``method`` (``"forced"``,
        ``"forced-cold"``, ``"isolated"`` or ``"not measured"``), ``how``; forced entries add
        ``base_seconds`` and ``forced_seconds`` (the two medians).
    """
    from ..projection.options import FORCEABLE, left_out_part

    forced = {}
    if renderer is not None and render_kwargs is not None:
        parts = [p for p in FORCEABLE if p in {left_out_part(t) for t in left_out}
                 and not (p == "table_3d" and render_kwargs.get("path") == "float")]
        if parts:
            forced = forced_savings(renderer, render_kwargs, parts, repeats=repeats)
    out = []
    for part in left_out:
        low = part.lower()
        key = left_out_part(part)
        if key in forced:
            sec, base, with_part = forced[key]
            note = (" (image within 1/255: trilinear weights between equal slices round "
                    "differently; the table cached, per frame)" if key == "table_3d" else "")
            out.append({"part": part, "seconds": sec, "method": "forced",
                        "base_seconds": base, "forced_seconds": with_part,
                        "how": f"median render with force=({key!r},) minus median without, "
                               f"{repeats} interleaved renders each" + note})
            if key == "table_3d":
                sec, base, with_part = forced_savings(renderer, render_kwargs, [key],
                                                      repeats=repeats, cold_tables=True)[key]
                out.append({"part": part, "seconds": sec, "method": "forced-cold",
                            "base_seconds": base, "forced_seconds": with_part,
                            "how": "the same with the table cache cleared before every "
                                   "render: what a new TF costs more with the 3D table (not "
                                   "added: the per-frame figure counts)"})
            if key != "sort":
                continue
        if "visibility sort" in low:
            from ..projection.ordering import visibility_order

            direction = -camera.towards_viewer()
            mesh.connectivity()                 # the renderer keeps it; not part of a sort
            visibility_order(mesh, direction=direction)       # warm (compiles once)
            sec = _median_time(lambda: visibility_order(mesh, direction=direction), repeats)
            out.append({"part": part, "seconds": sec, "method": "isolated",
                        "how": "visibility_order(mesh, view direction), median of "
                               f"{repeats}" + (" (not added: the forced figure counts)"
                                               if key in forced else "")})
        elif "pre-integration table" in low and tf is not None:
            from ..optics.preintegration import build_table

            n = int(table_size)
            l_max = float(mesh.max_edge_length())
            build_table(tf, n_s=8, n_l=8, l_max=l_max, cache=False)      # warm
            sec = _median_time(lambda: build_table(tf, n_s=n, n_l=n, l_max=l_max, cache=False),
                               max(1, repeats // 2))
            out.append({"part": part, "seconds": sec, "method": "isolated",
                        "how": f"build_table(tf, {n}^3, cache off): once per TF, "
                               "the renderer caches it"})
        elif key == "table_3d" and renderer is not None and render_kwargs is not None:
            out.append({"part": part, "seconds": None, "method": "not measured",
                        "how": "the float path has no table to make 3D"})
        elif key in FORCEABLE:
            out.append({"part": part, "seconds": None, "method": "not measured",
                        "how": "no renderer given to force it on"})
        else:
            out.append({"part": part, "seconds": None, "method": "not measured",
                        "how": "no switch forces it on and no isolated equivalent"})
    return out


def total_saved(entries) -> float:
    """Sum of the measured savings: the forced figures and the isolated ones of parts not
    forced (a sort both forced and timed alone counts once; parts not measured count 0)."""
    forced_parts = {e["part"] for e in entries if e["method"] == "forced"}
    return float(sum(e["seconds"] for e in entries if e["seconds"] is not None
                     and (e["method"] == "forced" or e["part"] not in forced_parts)))


def describe(entries) -> str:
    """One line: ``part: seconds (method); ...`` (for the CSV and the Markdown tables)."""
    return "; ".join(
        f"{e['part']}: " + (f"{e['seconds']:.4f} s ({e['method']})" if e["seconds"] is not None
                            else e["method"]) for e in entries)
