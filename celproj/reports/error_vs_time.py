"""``celproj report error-vs-time``: error against run time over the renderer's settings.

A sweep renders one scene with every :class:`Setting` (path, pre-integration table size,
GeForce3 minimum-texture size, combiner / ATI register precision, image size, edge fix; and the
multi-pass ray caster after ``k`` passes and at time limits), times each (median of repeats
after one warm-up render, which also compiles the kernels and builds the table), and measures
its error against the exact float64 reference (:mod:`celproj.reference`) of the same size with
:func:`celproj.reports.metrics.error_figures`. It writes

* ``results.csv``: one row per setting, all settings and figures (:data:`CSV_COLUMNS`);
* ``error_vs_time.png``: error (RMSE by default) against time, one series per path, the
  Pareto front (no other setting is both faster and more accurate) marked;
* ``report.md``: the table, the plot, and the Pareto-optimal (fastest) setting for each error
  target.

Reproducibility: every render is deterministic (bit-identical images for the same setting), so
the same command gives the same errors; only the times vary. The one exception is the ray
caster at a *time limit* (``--full``), whose image depends on how many passes the machine
finished in time; those rows have ``timing_dependent = 1`` and are excluded from the
reproducibility check.

>>> from celproj.reports import error_vs_time as evt
>>> rows = evt.run_sweep("box:3", evt.short_sweep()[:2], repeats=1)   # doctest: +SKIP
"""
from __future__ import annotations

import csv
import math
import os
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from .metrics import CHANNELS, error_figures

__all__ = ["Setting", "short_sweep", "full_sweep", "run_sweep", "pareto_front", "best_for_targets",
           "write_csv", "read_csv", "plot", "write_report", "error_vs_time", "load_scene",
           "CSV_COLUMNS", "TIME_COLUMNS", "ERROR_TARGETS", "SERIES", "failed",
           "succeeded", "write_outputs"]

#: Series of the plot (one per path; the ray caster's pass counts and time limits separately),
#: then the peers (VTK's mappers, :mod:`celproj.reports.peers`).
SERIES = ("geforce3", "radeon8500", "float", "raycast", "vtk-pt", "vtk-rc")
#: The peers' series: points on the plot and rows of the tables, not part of the Pareto front
#: or of the fastest-setting table (those choose a celproj setting); compared in "Peers".
PEER_SERIES = ("vtk-pt", "vtk-rc")
#: Models besides emission-absorption in the sweeps (each path at the base setting).
OTHER_MODELS = ("mip", "iso")
#: Opaque models: the hardware paths' framebuffer alpha is the alpha-tested table alpha, so
#: their rows compare coverage (alpha > 0) instead.
OPAQUE_MODELS = ("iso", "iso-lit")
#: Error targets of the report's "best setting" table (same units as the error metric).
ERROR_TARGETS = (1e-1, 3e-2, 1e-2, 5e-3, 3e-3, 2e-3, 1e-3, 3e-4, 1e-4)


@dataclass(frozen=True)
class Setting:
    """One point of the sweep.

    Attributes
    ----------
    path : {"geforce3", "radeon8500", "float", "raycast", "vtk-pt", "vtk-rc"}
        The last two: VTK's projected tetrahedra and unstructured ray cast mappers on the same
        mesh, transfer function and camera (:mod:`celproj.reports.peers`).
    table_size : int
        Pre-integration table texels per axis (scalar and length axes).
    min_texture_size : int
        GeForce3 minimum texture texels per axis (only the geforce3 path reads it).
    precision : {"hardware", "float"}
        Register combiner / ATI register precision (the float path is always "float").
    size : int
        Image width = height in pixels.
    edge_fix : bool
        The edge-artifact fix (:mod:`celproj.projection.edges`).
    passes : int or None
        Ray caster: the image after this many passes (None: run to completion).
    time_limit : float or None
        Ray caster: stop after this many seconds (timing dependent).
    model : str
        Optical model (``celproj.projection.models``; default ``"ea"``). The plot, the Pareto front and
        the error targets are over the ``"ea"`` rows (the other models draw other images);
        the report lists the other models' rows in a table of their own.
    """

    path: str = "geforce3"
    table_size: int = 64
    min_texture_size: int = 32
    precision: str = "hardware"
    size: int = 64
    edge_fix: bool = False
    passes: int | None = None
    time_limit: float | None = None
    model: str = "ea"

    def label(self) -> str:
        head = "" if self.model == "ea" else f"{self.model}: "
        return head + self._label()

    def _label(self) -> str:
        if self.path in PEER_SERIES:
            from .peers import KINDS
            return f"{KINDS[self.path]} {self.size}px"
        if self.path == "raycast":
            stop = (f"{self.passes} passes" if self.passes is not None else
                    f"{self.time_limit:g} s" if self.time_limit is not None else "complete")
            return f"raycast {self.size}px table {self.table_size} {stop}"
        bits = [self.path, f"{self.size}px"]
        if self.path != "float":
            bits.append(f"table {self.table_size}")
            if self.path == "geforce3":
                bits.append(f"min {self.min_texture_size}")
            if self.precision != "hardware":
                bits.append(f"{self.precision} precision")
        if self.edge_fix:
            bits.append("edge fix")
        return " ".join(bits)

    @property
    def timing_dependent(self) -> bool:
        return self.path == "raycast" and self.time_limit is not None


def _dedupe(settings):
    seen, out = set(), []
    for s in settings:
        if s.path == "float":                 # no table, no minimum texture, exact arithmetic
            s = replace(s, table_size=64, min_texture_size=32, precision="float")
        elif s.path == "radeon8500":
            s = replace(s, min_texture_size=32)
        if s.path in PEER_SERIES:
            if s.model != "ea":
                raise ValueError(f"the VTK peers render emission-absorption only, not "
                                 f"{s.model!r}")
            s = replace(s, table_size=64, min_texture_size=32, precision="float",
                        edge_fix=False, passes=None, time_limit=None)
        if s.path == "raycast":
            if s.model != "ea":
                raise ValueError(f"the ray caster renders emission-absorption only, not "
                                 f"{s.model!r}")
            s = replace(s, min_texture_size=32, precision="float", edge_fix=False)
        if s not in seen:
            seen.add(s)
            out.append(s)
    return out


def peer_settings(sizes, peers=None) -> list[Setting]:
    """The VTK peers at each size (:mod:`celproj.reports.peers`): none when ``peers`` is False
    or when it is None and VTK is not installed."""
    from .peers import have_vtk
    if peers is None:
        peers = have_vtk()
    if not peers:
        return []
    return [Setting(path=k, size=n) for n in sizes for k in PEER_SERIES]


def short_sweep(size: int = 64, peers: bool | None = False) -> list[Setting]:
    """The default sweep (a few minutes): one axis at a time around the base setting
    (table 64, minimum texture 32, hardware precision, ``size`` pixels, no edge fix); with
    ``peers`` (None: if VTK is installed) VTK's two mappers too."""
    out = []
    for path in ("geforce3", "radeon8500", "float"):
        base = Setting(path=path, size=size)
        out.append(base)
        out.append(replace(base, edge_fix=True))
        out.append(replace(base, size=size // 2))
        if path != "float":
            out += [replace(base, table_size=n) for n in (8, 16, 32)]
            out.append(replace(base, precision="float"))
        if path == "geforce3":
            out += [replace(base, min_texture_size=n) for n in (8, 16, 64)]
    out += [Setting(path="raycast", size=size, passes=k) for k in (2, 4, 8)]
    out.append(Setting(path="raycast", size=size))
    # Other optical models at the base setting: their own errors, and what they leave out
    # (the visibility sort, the depth buffer, blending, the 3D table) with the time saved.
    out += [Setting(path=p, size=size, model=m) for m in OTHER_MODELS
            for p in ("geforce3", "radeon8500", "float")]
    return _dedupe(out + peer_settings([size], peers))


def sizes_sweep(sizes=(512, 800), peers: bool | None = None) -> list[Setting]:
    """The full-size sweep (``--sizes``): at each image size, every axis one at a time around
    the base setting (table 64, minimum texture 32, hardware precision, no edge fix): every
    table size (8 ... 128) on both hardware paths, every GeForce3 minimum texture size
    (8 ... 64), float precision, the edge fix; the float path with and without the edge fix;
    the ray caster after 1 ... 64 passes and complete; the other optical models at the base
    setting; and, with ``peers`` (None: if VTK is installed), VTK's projected tetrahedra and
    ray cast mappers. The full product of the axes is ``--full``'s (hours at small sizes)."""
    out = []
    for size in sizes:
        for path in ("geforce3", "radeon8500"):
            base = Setting(path=path, size=size)
            out.append(base)
            out += [replace(base, table_size=n) for n in (8, 16, 32, 128)]
            if path == "geforce3":
                out += [replace(base, min_texture_size=n) for n in (8, 16, 64)]
            out.append(replace(base, precision="float"))
            out.append(replace(base, edge_fix=True))
        out += [Setting(path="float", size=size), Setting(path="float", size=size, edge_fix=True)]
        out += [Setting(path="raycast", size=size, passes=k) for k in (1, 2, 4, 8, 16, 32, 64)]
        out.append(Setting(path="raycast", size=size))
        out += [Setting(path=p, size=size, model=m) for m in OTHER_MODELS
                for p in ("geforce3", "radeon8500", "float")]
    return _dedupe(out + peer_settings(sizes, peers))


def full_sweep(peers: bool | None = None) -> list[Setting]:
    """The ``--full`` sweep: every combination of table size (8 ... 128), minimum texture size
    (8 ... 64, GeForce3), precision, image size (64, 128, 256) and edge fix per path, the ray
    caster after 1 ... 64 passes and at time limits, and (``peers``; None: if VTK is
    installed) VTK's two mappers at each size."""
    out = []
    for size in (64, 128, 256):
        for edge_fix in (False, True):
            out.append(Setting(path="float", size=size, edge_fix=edge_fix))
            for n in (8, 16, 32, 64, 128):
                for prec in ("hardware", "float"):
                    for m in (8, 16, 32, 64):
                        out.append(Setting("geforce3", n, m, prec, size, edge_fix))
                    out.append(Setting("radeon8500", n, 32, prec, size, edge_fix))
        for n in (16, 64):
            out += [Setting(path="raycast", table_size=n, size=size, passes=k)
                    for k in (1, 2, 4, 8, 16, 32, 64)]
            out.append(Setting(path="raycast", table_size=n, size=size))
        out += [Setting(path="raycast", size=size, time_limit=t) for t in (0.25, 0.5, 1.0, 2.0)]
        for m in OTHER_MODELS:
            for n in (16, 64):
                out += [Setting("geforce3", n, 32, "hardware", size, False, model=m),
                        Setting("radeon8500", n, 32, "hardware", size, False, model=m)]
            out.append(Setting(path="float", size=size, model=m))
    return _dedupe(out + peer_settings((64, 128, 256), peers))


# ------------------------------------------------------------------------------ scene
def load_scene(mesh):
    """The sweep's mesh: a TetMesh, a file, ``"chamber"`` (the default scene, 215,040 cells) or
    ``"box:N"`` (:func:`celproj.mesh.generators.box` of ``N``; the short sweep's default is
    ``box:8``, 2,560 cells)."""
    from ..mesh.generators import box
    from ..mesh.tetmesh import TetMesh
    from ..mesh.load import load_mesh

    if isinstance(mesh, TetMesh):
        return mesh
    if mesh in (None, "chamber", "default"):
        return load_mesh(None)
    if isinstance(mesh, str) and mesh.startswith("box:"):
        try:
            n = int(mesh[4:])
        except ValueError:
            from ..errors import RenderError
            raise RenderError(f"box:N wants an integer N, got {mesh!r}") from None
        return box(n)
    return load_mesh(mesh)


# ------------------------------------------------------------------------------ sweep
def _median(values):
    return float(np.median(np.asarray(values, np.float64))) if values else math.nan


PHASES = ("setup", "sort", "vertex", "raster", "fragment", "blend", "fused", "fetch")


def _render_kwargs(s: Setting, camera, tf) -> dict:
    """``Renderer.render`` keyword arguments of an emulated setting."""
    return dict(size=(s.size, s.size), path=s.path, model=s.model, tf=tf, camera=camera,
                table_size=s.table_size, min_texture_size=s.min_texture_size,
                precision=None if s.path == "float" else s.precision, edge_fix=s.edge_fix,
                progress=False)


def _render_emulated(renderer, s: Setting, camera, tf, repeats):
    kw = _render_kwargs(s, camera, tf)
    t0 = time.perf_counter()
    res = renderer.render(**kw)                # warm-up: compiles, builds and caches the table
    first = time.perf_counter() - t0
    times, phases = [], {k: [] for k in PHASES}
    for _ in range(repeats):
        t0 = time.perf_counter()
        r2 = renderer.render(**kw)
        times.append(time.perf_counter() - t0)
        for k in PHASES:
            phases[k].append(r2.stats["times"].get(k, 0.0))
        if not np.array_equal(r2.pixels.view(np.uint32), res.pixels.view(np.uint32)):
            raise RuntimeError(f"{s.label()}: two renders of the same setting differ")
    info = {"seconds": _median(times), "seconds_min": float(min(times)) if times else math.nan,
            "first_seconds": first, "fragments": res.stats["counts"].get("fragments", 0),
            "left_out": list(res.stats.get("left_out", []))}
    for k in PHASES:
        info[f"t_{k}"] = _median(phases[k])
    return res.pixels, info


def _render_raycast(mesh, group, camera, tf, repeats, encoded):
    """All settings of one ray-caster group (same size and table): images after the requested
    pass counts from one frame (``on_pass``), the complete frame, and each time limit."""
    from ..raycast.caster import render_raycast

    ks = sorted({s.passes for s in group if s.passes is not None})
    tbl = group[0].table_size
    results = {}

    def frame(record, **kw):
        seen = {}

        def on_pass(f):
            if f.passes in record:
                seen[f.passes] = (f.image().copy(), f.elapsed)
        t0 = time.perf_counter()
        res = render_raycast(mesh, camera=camera, tf=tf, table_size=tbl, on_pass=on_pass,
                             encoded=encoded, **kw)
        return res, seen, time.perf_counter() - t0

    t0 = time.perf_counter()
    frame(set(ks))                                              # warm-up (compiles)
    first = time.perf_counter() - t0
    runs = [frame(set(ks)) for _ in range(max(repeats, 1))]
    res0, seen0, _ = runs[0]
    done = res0.stats["raycast"]["passes"]
    base_info = {"left_out": list(res0.stats.get("left_out", [])), "first_seconds": first,
                 "fragments": int(sum(res0.stats["raycast"].get("fragments_shaded", {}).values()))}
    for s in group:
        if s.time_limit is not None:
            continue
        if s.passes is None or s.passes >= done:
            img = res0.pixels
            ts = [r[2] for r in runs]
            n_done = done
        else:
            img = seen0[s.passes][0]
            ts = [r[1][s.passes][1] for r in runs]
            n_done = s.passes
        results[s] = (img, {**base_info, "seconds": _median(ts), "seconds_min": float(min(ts)),
                            "passes_done": n_done})
    for s in group:
        if s.time_limit is None:
            continue
        ts, img, n_done = [], None, 0
        for _ in range(max(repeats, 1)):
            t0 = time.perf_counter()
            r = render_raycast(mesh, camera=camera, tf=tf, table_size=tbl, time_limit=s.time_limit,
                               encoded=encoded)
            ts.append(time.perf_counter() - t0)
            img, n_done = r.pixels, r.stats["raycast"]["passes"]
        results[s] = (img, {**base_info, "seconds": _median(ts), "seconds_min": float(min(ts)),
                            "passes_done": n_done})
    return results


@dataclass(frozen=True)
class _Scene:
    """What every task of a sweep shares (scattered once to a cluster): the mesh, the TFs, the
    view and the reference's tolerance."""

    mesh: object
    tf: object                     # emission-absorption TF (default_tf of the mesh, or given)
    user_tf: object                # the TF given (None: each other model's own default)
    view: tuple
    reference_tol: float

    def tf_for(self, model):
        return self.tf if model == "ea" else self.user_tf


# Per process (in this one, or on each worker): one Renderer per scene mesh, so the tasks a
# process runs share its table cache and connectivity as the one-process sweep always did.
_PROCESS_CACHE: dict = {}


def _cached(mesh, what, build):
    key = (id(mesh), what)
    hit = _PROCESS_CACHE.get(key)
    if hit is None or hit[0] is not mesh:
        if len(_PROCESS_CACHE) > 16:
            _PROCESS_CACHE.clear()
        hit = (mesh, build())
        _PROCESS_CACHE[key] = hit
    return hit[1]


def _renderer(mesh):
    from ..projection.renderer import Renderer
    return _cached(mesh, "renderer", lambda: Renderer(mesh))


def _camera(scene, size):
    from ..projection.camera import Camera
    return Camera.orbit(scene.mesh.bounds, size, size, *scene.view)


def _reference_task(scene: _Scene, size: int, model: str):
    """The float64 reference of one size and model: ``(pixels, error bound, seconds)``."""
    t0 = time.perf_counter()
    # Through the renderer: the model's own optical model and clear colour.
    res = _renderer(scene.mesh).render(path="reference", model=model, tf=scene.tf_for(model),
                                       camera=_camera(scene, size), size=(size, size),
                                       reference_tol=scene.reference_tol, progress=False)
    return (res.pixels, float(res.stats["reference"]["max_error_bound"]),
            time.perf_counter() - t0)


def _row(scene, s: Setting, img, info, ref, repeats, accounting, saved=None):
    from .accounting import describe, time_saved, total_saved

    m = scene.mesh
    ref_img, ref_bound, ref_seconds = ref
    if s.model in OPAQUE_MODELS and s.path != "float":
        # The opaque isosurfaces' framebuffer alpha is the filtered table alpha that
        # passed the alpha test (0.5 .. 1), not an opacity: compare coverage.
        img = np.array(img, copy=True)
        img[..., 3] = (img[..., 3] > 0).astype(img.dtype)
    fig = error_figures(img, ref_img)
    row = {**asdict(s), "label": s.label(), "series": s.path,
           "timing_dependent": int(s.timing_dependent), "repeats": int(repeats),
           "cells": int(m.n_cells), "reference_bound": ref_bound,
           "reference_seconds": ref_seconds, **fig}
    row.update({k: v for k, v in info.items() if k != "left_out"})
    row["left_out"] = "; ".join(info["left_out"])
    row["error"] = ""
    if accounting:
        # Forced parts are measured per emulated setting (same scene, same process, the
        # report's repeats); the ray caster's left-out parts have no switch.
        if saved is None:
            emulated = s.path != "raycast"
            cam = _camera(scene, s.size)
            saved = time_saved(
                info["left_out"], m, cam, scene.tf_for(s.model), table_size=s.table_size,
                repeats=repeats, renderer=_renderer(m) if emulated else None,
                render_kwargs=_render_kwargs(s, cam, scene.tf_for(s.model)) if emulated
                else None)
        row["time_saved_s"] = total_saved(saved)
        row["time_saved"] = describe(saved)
    return row, saved


def _check_reference(ref, s):
    from ..distributed.scheduler import TaskFailure

    if isinstance(ref, TaskFailure):
        raise RuntimeError(f"its reference ({s.model} {s.size}x{s.size}) failed: {ref.error}")
    return ref


def _setting_task(scene: _Scene, s: Setting, ref, repeats: int, accounting: bool) -> list:
    """One emulated setting: warm-up, timed renders, error against ``ref``, accounting."""
    ref = _check_reference(ref, s)
    img, info = _render_emulated(_renderer(scene.mesh), s, _camera(scene, s.size),
                                 scene.tf_for(s.model), repeats)
    return [_row(scene, s, img, info, ref, repeats, accounting)[0]]


def _raycast_task(scene: _Scene, group: tuple, ref, repeats: int, accounting: bool) -> list:
    """One ray-caster group (same size and table: the pass counts come from one frame)."""
    from ..raycast.maps import encode_mesh

    ref = _check_reference(ref, group[0])
    encoded = _cached(scene.mesh, "encoded", lambda: encode_mesh(scene.mesh))
    outputs = _render_raycast(scene.mesh, list(group), _camera(scene, group[0].size), scene.tf,
                              repeats, encoded)
    rows, saved = [], {}
    for s in group:
        img, info = outputs[s]
        key = tuple(info["left_out"])
        row, saved[key] = _row(scene, s, img, info, ref, repeats, accounting, saved.get(key))
        rows.append(row)
    return rows


def _vtk_task(scene: _Scene, s: Setting, ref, repeats: int) -> list:
    """One VTK peer: its warm renders' time and its error against the same reference."""
    from .peers import render_vtk, vtk_grid

    ref = _check_reference(ref, s)
    grid = _cached(scene.mesh, "vtk-grid", lambda: vtk_grid(scene.mesh))
    img, info = render_vtk(scene.mesh, scene.tf, _camera(scene, s.size), s.size, s.path,
                           repeats=repeats, grid=grid)
    return [_row(scene, s, img, info, ref, repeats, False)[0]]


def failed_row(s: Setting, error: str, *, repeats: int, cells: int) -> dict:
    """The row of a setting whose task failed: the setting, no figures, ``error``."""
    return {**asdict(s), "label": s.label(), "series": s.path,
            "timing_dependent": int(s.timing_dependent), "repeats": int(repeats),
            "cells": int(cells), "error": error}


def failed(rows) -> list:
    """The rows whose task failed (``error`` set)."""
    return [r for r in rows if r.get("error")]


def succeeded(rows) -> list:
    """The rows with figures (no ``error``)."""
    return [r for r in rows if not r.get("error")]


def run_sweep(mesh, settings, *, repeats: int = 3, view=(30.0, 20.0), tf=None,
              reference_tol: float = 1e-7, accounting: bool = True, log=None,
              scheduler=None, client=None) -> list[dict]:
    """Render every setting and measure its time and error.

    Parameters
    ----------
    mesh : TetMesh, path, "chamber" or "box:N"
    settings : list of Setting
    repeats : int
        Timed renders per setting (after one warm-up); the time is their median.
    view : (azimuth, elevation)
    tf : TransferFunction, optional
        Default: :func:`celproj.optics.transfer.default_tf` of the mesh for emission-absorption, and
        each other model's own default (MIP: the grey ramp; isosurfaces use no TF).
    reference_tol : float
        Error bound of the reference (:func:`celproj.reference.render_reference`).
    accounting : bool
        Estimate the time saved by the left-out parts (:mod:`celproj.reports.accounting`).
    log : callable(str), optional
        Progress messages (``[done/total]`` per task).
    scheduler : str, optional
        ``none`` (default: this process), ``local[:N]`` or ``tcp://host:port``
        (:mod:`celproj.distributed.scheduler`). Each emulated setting is one task, each
        ray-caster group (size, table) one; the reference of each size and model is one task
        whose image the settings' tasks share; the scene is scattered once.
    client : dask.distributed.Client, optional
        An open client to use instead of ``scheduler``.

    Returns
    -------
    list of dict
        One row per setting, in the order of ``settings`` (deduplicated) whatever the
        scheduler (the keys of :data:`CSV_COLUMNS`). A setting whose task failed has a row
        with ``error`` (``ExceptionType: message``) and no figures (:func:`failed`).
    """
    import contextlib

    from ..distributed.scheduler import TaskFailure, open_client, run_tasks
    from ..optics.transfer import default_tf

    m = load_scene(mesh)
    scene = _Scene(m, tf if tf is not None else default_tf(m), tf, tuple(view),
                   float(reference_tol))
    settings = _dedupe(list(settings))
    ref_keys = list(dict.fromkeys((s.size, s.model) for s in settings))
    jobs, ray_groups = [], {}
    for s in settings:
        if s.path == "raycast":
            key = (s.size, s.table_size)
            if key not in ray_groups:
                ray_groups[key] = []
                jobs.append(("raycast", ray_groups[key]))
            ray_groups[key].append(s)
        elif s.path in PEER_SERIES:
            jobs.append(("vtk", [s]))
        else:
            jobs.append(("emulated", [s]))

    def job_label(kind, group):
        s = group[0]
        return (f"raycast {s.size}px table {s.table_size} ({len(group)} settings)"
                if kind == "raycast" else s.label())

    ctx = contextlib.nullcontext(client) if client is not None else open_client(scheduler,
                                                                                log=log)
    with ctx as cl:
        if cl is None:
            refs = dict(zip(ref_keys, run_tasks(
                None, _reference_task, [(scene, size, model) for size, model in ref_keys],
                labels=[f"reference {model} {size}x{size}" for size, model in ref_keys],
                log=log, what="references",
                describe=lambda r: f": {r[2]:.2f} s, error bound {r[1]:.2g}")))
            shared_scene = scene
        else:
            from ..distributed.scheduler import _guarded
            shared_scene = cl.scatter(scene)          # once: every task reads it there
            refs = {k: cl.submit(_guarded, _reference_task, f"reference {k[1]} {k[0]}",
                                 (shared_scene, k[0], k[1]), {}, pure=False, retries=2)
                    for k in ref_keys}
        items = [(shared_scene, tuple(group), refs[(group[0].size, group[0].model)], repeats,
                  accounting) for _kind, group in jobs]
        # The two kinds of task share the argument list; one function per kind.
        results = run_tasks(cl, _job_task, [(kind,) + it for (kind, _g), it in zip(jobs, items)],
                            labels=[job_label(k, g) for k, g in jobs], log=log,
                            what="settings", describe=_progress_note)
    by_setting = {}
    for (kind, group), res in zip(jobs, results):
        if isinstance(res, TaskFailure):
            for s in group:
                by_setting[s] = failed_row(s, res.error, repeats=repeats, cells=m.n_cells)
        else:
            for s, row in zip(group, res):
                by_setting[s] = row
    if log:
        bad = failed(by_setting.values())
        if bad:
            log(f"{len(bad)} of {len(settings)} settings failed; listed in the report")
    return [by_setting[s] for s in settings]


def _progress_note(rows) -> str:
    return ": " + ", ".join(f"{r['seconds']:.3f} s, RMSE {r['rmse']:.3g}" for r in rows)


def _job_task(kind, scene, group, ref, repeats, accounting):
    if kind == "raycast":
        return _raycast_task(scene, group, ref, repeats, accounting)
    if kind == "vtk":
        return _vtk_task(scene, group[0], ref, repeats)
    return _setting_task(scene, group[0], ref, repeats, accounting)


# ------------------------------------------------------------------------------ analysis
def pareto_front(rows, x: str = "seconds", y: str = "rmse") -> list[int]:
    """Indices of the rows that no other row dominates (at most as slow and at most as
    inaccurate, better in one), sorted by ``x``."""
    pts = [(float(r[x]), float(r[y]), i) for i, r in enumerate(rows)
           if math.isfinite(float(r[x])) and math.isfinite(float(r[y]))]
    pts.sort(key=lambda p: (p[0], p[1]))
    front, best = [], math.inf
    for xv, yv, i in pts:
        if yv < best:
            front.append(i)
            best = yv
    return front


def best_for_targets(rows, targets=ERROR_TARGETS, x: str = "seconds", y: str = "rmse") -> list:
    """For each error target, the fastest row with ``y <= target`` (a Pareto-optimal one), or
    None. Returns a list of ``(target, row index or None)``."""
    out = []
    for t in targets:
        ok = [i for i, r in enumerate(rows) if float(r[y]) <= t and math.isfinite(float(r[x]))]
        out.append((t, min(ok, key=lambda i: (float(rows[i][x]), float(rows[i][y])))
                    if ok else None))
    return out


# ------------------------------------------------------------------------------ output
CSV_COLUMNS = (["label", "series", "path", "model", "table_size", "min_texture_size", "precision", "size",
                "edge_fix", "passes", "time_limit", "timing_dependent", "cells", "repeats",
                "seconds", "seconds_min", "first_seconds", "passes_done", "fragments"]
               + [f"t_{k}" for k in PHASES]
               + ["rmse", "max", "p99", "psnr"]
               + [f"{f}_{c}" for f in ("rmse", "max", "p99") for c in CHANNELS]
               + ["nan", "inf", "pixels", "reference_bound", "reference_seconds",
                  "left_out", "time_saved_s", "time_saved", "error"])


#: The measured times of a row (they differ between any two runs; everything else in a row
#: depends only on the setting, the scene and the code, not on the scheduler or the machine's
#: load, except ``passes_done`` of a time-limited ray caster row).
TIME_COLUMNS = (["seconds", "seconds_min", "first_seconds"] + [f"t_{k}" for k in PHASES]
                + ["reference_seconds", "time_saved_s", "time_saved"])


def write_csv(rows, path) -> None:
    """One row per setting, the columns of :data:`CSV_COLUMNS` (floats with 17 digits, so the
    errors read back bit for bit)."""
    def fmt(v):
        if v is None:
            return ""
        if isinstance(v, bool):
            return int(v)
        if isinstance(v, float):
            return repr(v)
        return v
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=CSV_COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: fmt(r.get(k)) for k in CSV_COLUMNS})


def read_csv(path) -> list[dict]:
    """Rows of a ``results.csv`` (numbers as float where they parse)."""
    out = []
    with open(path, newline="", encoding="utf-8") as fh:
        for r in csv.DictReader(fh):
            row = {}
            for k, v in r.items():
                try:
                    row[k] = float(v)
                except (TypeError, ValueError):
                    row[k] = v
            out.append(row)
    return out


_STYLE = {"geforce3": ("tab:green", "o"), "radeon8500": ("tab:red", "s"),
          "float": ("tab:blue", "^"), "raycast": ("tab:purple", "D"),
          "vtk-pt": ("black", "X"), "vtk-rc": ("tab:gray", "P")}


def ea_rows(rows) -> list:
    """The emission-absorption rows with figures (the sweep's main axis; rows without a model
    count; failed settings are listed apart, :func:`failed`)."""
    return [r for r in succeeded(rows) if str(r.get("model") or "ea") == "ea"]


def own_rows(rows) -> list:
    """The rows of celproj's own settings (not the VTK peers)."""
    return [r for r in rows if r["series"] not in PEER_SERIES]


def peer_rows(rows) -> list:
    """The rows of the VTK peers."""
    return [r for r in rows if r["series"] in PEER_SERIES]


def plot(rows, path, y: str = "rmse", title: str | None = None) -> None:
    """Error against time, one series per path, the Pareto front as a step line (Agg); the
    emission-absorption rows only."""
    rows = ea_rows(rows)
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, 5.0), dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    floor = 1e-7
    for series in SERIES:
        pts = [(float(r["seconds"]), max(float(r[y]), floor)) for r in rows
               if r["series"] == series and math.isfinite(float(r[y]))]
        if pts:
            c, mk = _STYLE[series]
            ax.scatter(*zip(*pts), color=c, marker=mk, label=series, alpha=0.8, s=28)
    own = own_rows(rows)
    front = pareto_front(own, y=y)
    if front:
        fx = [float(own[i]["seconds"]) for i in front]
        fy = [max(float(own[i][y]), floor) for i in front]
        ax.step(fx, fy, where="post", color="black", lw=1.0, label="Pareto front")
        ax.scatter(fx, fy, facecolors="none", edgecolors="black", s=90, lw=1.2)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("time per frame (s, median)")
    ax.set_ylabel(f"{y.upper()} against the float64 reference")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path)


def _g(v, digits=3):
    try:
        v = float(v)
    except (TypeError, ValueError):
        return str(v)
    if not math.isfinite(v):
        return str(v)
    return f"{v:.{digits}g}"


def write_report(rows, path, *, mesh_label: str, command: str, y: str = "rmse",
                 png_name: str = "error_vs_time.png") -> None:
    """``report.md``: the plot, the Pareto front, the best setting per error target, the table
    (emission-absorption), the other models' rows, and the time saved per left-out part."""
    bad = failed(rows)
    rows = succeeded(rows)
    all_rows = rows
    others = [r for r in rows if str(r.get("model") or "ea") != "ea"]
    peers = peer_rows(ea_rows(rows))
    rows = own_rows(ea_rows(rows))
    repeats = int(float((rows or all_rows or bad or [{"repeats": 0}])[0]["repeats"]))
    front = set(pareto_front(rows, y=y))
    lines = [f"# Error against run time: {mesh_label}", "",
             f"Generated by `{command}`. Errors are against the exact float64 reference "
             f"(`celproj.reference`) of the same view and size, on premultiplied RGBA "
             f"(`celproj.reports.metrics`); times are the median of {repeats} "
             f"warm renders (kernels compiled, table built). `*`: on the Pareto front of "
             f"{y.upper()} against time.", "", f"![error against time]({png_name})", "",
             f"## Fastest setting for each error target ({y.upper()})", "",
             "Per image size (a smaller image is a different picture, so its error is not "
             "comparable with a larger one's), and over all sizes.", "",
             "| size | target | setting | time (s) | RMSE | max | p99 | PSNR (dB) |",
             "|---|---|---|---|---|---|---|---|"]
    sizes = sorted({int(float(r["size"])) for r in rows}, reverse=True)
    for size in sizes + [None]:
        idx = [i for i, r in enumerate(rows) if size is None or int(float(r["size"])) == size]
        sub = [rows[i] for i in idx]
        for t, j in best_for_targets(sub, y=y):
            tag = "all" if size is None else f"{size}px"
            if j is None:
                lines.append(f"| {tag} | {_g(t)} | (none reaches it) | | | | | |")
            else:
                r = sub[j]
                lines.append(f"| {tag} | {_g(t)} | {r['label']} | {_g(r['seconds'])} | "
                             f"{_g(r['rmse'])} | {_g(r['max'])} | {_g(r['p99'])} | "
                             f"{_g(r['psnr'])} |")
    lines += ["", "## All settings", "",
              "| | setting | time (s) | RMSE | max | p99 | PSNR (dB) | RMSE R/G/B/A | NaN/Inf | "
              "left out | time saved (s) |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    order = sorted(range(len(rows)), key=lambda i: float(rows[i]["seconds"]))
    for i in order:
        r = rows[i]
        per = "/".join(_g(r[f"rmse_{c}"], 2) for c in CHANNELS)
        lines.append(f"| {'*' if i in front else ''} | {r['label']} | {_g(r['seconds'])} | "
                     f"{_g(r['rmse'])} | {_g(r['max'])} | {_g(r['p99'])} | {_g(r['psnr'])} | "
                     f"{per} | {int(float(r['nan']))}/{int(float(r['inf']))} | "
                     f"{r.get('left_out', '')} | {_g(r.get('time_saved_s', ''))} |")
    if peers:
        lines += ["", "## Peers (VTK)", "",
                  "VTK's mappers on the same mesh, transfer function (its colour points, the "
                  "extinction as opacity with a `ScalarOpacityUnitDistance`) and camera, in the "
                  "same run, against the same reference (`celproj.reports.peers`: 8-bit RGBA "
                  "read back, alpha from a second render over white). On the plot, not on the "
                  "Pareto front. `celproj at least as accurate`: the fastest celproj setting of "
                  "the same size whose error is at most the peer's, and its time over the "
                  "peer's.", "",
                  f"| peer | time (s) | RMSE | max | p99 | PSNR (dB) | celproj at least as "
                  f"accurate ({y.upper()}) | time ratio |", "|---|---|---|---|---|---|---|---|"]
        for r in peers:
            same = [q for q in rows if int(float(q["size"])) == int(float(r["size"]))
                    and math.isfinite(float(q["seconds"])) and float(q[y]) <= float(r[y])]
            if same:
                q = min(same, key=lambda q: (float(q["seconds"]), float(q[y])))
                vs = f"{q['label']} ({_g(q['seconds'])} s)"
                ratio = f"{float(q['seconds']) / float(r['seconds']):.2f}x"
            else:
                vs, ratio = "(none)", ""
            lines.append(f"| {r['label']} | {_g(r['seconds'])} | {_g(r['rmse'])} | "
                         f"{_g(r['max'])} | {_g(r['p99'])} | {_g(r['psnr'])} | {vs} | {ratio} |")
    if others:
        lines += ["", "## Other optical models", "",
                  "Each path at the base setting with the model's own default transfer "
                  "function, against the reference of the same model (not on the plot: "
                  "another image). Isosurfaces on the hardware paths: the framebuffer alpha is "
                  "the filtered table alpha that passed the alpha test (0.5 to 1), not an "
                  "opacity, so their alpha is compared as coverage (alpha > 0).", "",
                  "| setting | time (s) | RMSE | max | p99 | PSNR (dB) | NaN/Inf | left out | "
                  "time saved (s) |", "|---|---|---|---|---|---|---|---|---|"]
        for r in others:
            lines.append(f"| {r['label']} | {_g(r['seconds'])} | {_g(r['rmse'])} | "
                         f"{_g(r['max'])} | {_g(r['p99'])} | {_g(r['psnr'])} | "
                         f"{int(float(r['nan']))}/{int(float(r['inf']))} | "
                         f"{r.get('left_out', '')} | {_g(r.get('time_saved_s', ''))} |")
    if bad:
        lines += ["", "## Failed settings", "",
                  f"{len(bad)} setting(s) raised; every other setting finished and is above.",
                  "", "| setting | error |", "|---|---|"]
        for r in bad:
            err = str(r["error"]).replace("|", "\\|").replace("\n", " ")
            lines.append(f"| {r['label']} | {err} |")
    rows = all_rows
    order = sorted(range(len(rows)), key=lambda i: float(rows[i]["seconds"]))
    lines += ["", "Time saved (`celproj.reports.accounting`): per left-out part, `forced`: the "
              "median render time with the part forced on (`force=`, same image; the 3D "
              "table within 1/255) minus the median without, same scene, same run, the "
              "report's repeats (a difference of two medians: it can be slightly negative "
              "where the part costs next to nothing); `forced-cold`: the 3D table again with "
              "the table cache cleared before every render (its build, once per TF; not "
              "added); `isolated`: the part timed alone (the float path's pre-integration "
              "table, and the visibility sort as a second figure, not added); `not measured`: "
              "no switch and no isolated equivalent.", "",
              "| setting | time saved per left-out part |", "|---|---|"]
    for i in order:
        r = rows[i]
        if r.get("time_saved"):
            lines.append(f"| {r['label']} | {r['time_saved']} |")
    lines.append("")
    Path(path).write_text("\n".join(lines), encoding="utf-8")


def summary_table(rows, y: str = "rmse") -> str:
    """Markdown: the Pareto front of the largest image size (setting, time, figures), over the
    emission-absorption rows."""
    rows = own_rows(ea_rows(rows))
    size = max(int(float(r["size"])) for r in rows)
    sub = [r for r in rows if int(float(r["size"])) == size]
    lines = [f"Pareto front at {size}x{size} ({y.upper()} against time; the fastest setting "
             "for an error target is the first row at or below it):", "",
             "| setting | time (s) | RMSE | max | p99 | PSNR (dB) |", "|---|---|---|---|---|---|"]
    for i in pareto_front(sub, y=y):
        r = sub[i]
        lines.append(f"| {r['label']} | {_g(r['seconds'])} | {_g(r['rmse'])} | {_g(r['max'])} | "
                     f"{_g(r['p99'])} | {_g(r['psnr'])} |")
    return "\n".join(lines)


def error_vs_time(mesh=None, out_dir="report", *, full: bool = False, repeats: int | None = None,
                  size: int | None = None, settings=None, view=(30.0, 20.0), y: str = "rmse",
                  command: str | None = None, log=None, doc=None, scheduler=None,
                  client=None, sizes=None, peers: bool | None = None) -> list[dict]:
    """Run the sweep and write ``results.csv``, ``error_vs_time.png`` and ``report.md`` to
    ``out_dir`` (and, with ``doc``, the Pareto table into that Markdown file's
    ``error-vs-time`` block). ``scheduler`` / ``client``: where the tasks run
    (:func:`run_sweep`). ``sizes``: the full-size sweep at those image sizes
    (:func:`sizes_sweep`) instead of the short or full one. ``peers``: include VTK's mappers
    (None: with ``full`` or ``sizes`` when VTK is installed; the short sweep only when True).
    Returns the rows."""
    if mesh is None:
        mesh = "chamber" if (full or sizes) else "box:8"
    if settings is None:
        if sizes:
            if full:
                raise ValueError("sizes= is its own sweep; not with full=True")
            settings = sizes_sweep(tuple(int(n) for n in sizes), peers)
        elif full:
            settings = full_sweep(peers)
            if size is not None:
                settings = _dedupe([replace(s, size=size) for s in settings])
        else:
            settings = short_sweep(size or 64, bool(peers))
    repeats = repeats if repeats is not None else (5 if full else 3)
    rows = run_sweep(mesh, settings, repeats=repeats, view=view, log=log, scheduler=scheduler,
                     client=client)
    write_outputs(rows, out_dir, mesh=mesh, full=full, y=y, command=command, doc=doc)
    return rows


def write_outputs(rows, out_dir, *, mesh, full: bool = False, y: str = "rmse",
                  command: str | None = None, doc=None) -> None:
    """``results.csv``, ``error_vs_time.png`` and ``report.md`` of a sweep's rows (functions of
    the rows alone: the same rows give the same bytes)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(rows, out / "results.csv")
    label = mesh if isinstance(mesh, str) else getattr(mesh, "name", "mesh")
    plot(rows, out / "error_vs_time.png", y=y, title=f"{label}: error against time")
    write_report(rows, out / "report.md", mesh_label=str(label),
                 command=command or f"celproj report error-vs-time {label} -o {os.fspath(out_dir)}"
                 + (" --full" if full else ""), y=y)
    if doc is not None:
        from . import update_doc_block
        update_doc_block(doc, "error-vs-time", summary_table(rows, y=y))
