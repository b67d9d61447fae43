"""``celproj info MESH``: what a mesh file holds and what celproj would render of it.

Points, cells by type (as in the file), the point and cell arrays with their components and
ranges, the bounds in VTK's order, and then the tetrahedral mesh celproj makes of it (cells
split, cell data converted: :mod:`celproj.mesh.convert`) with the findings of
:func:`celproj.mesh.validate.validate` (repairs it would make, zero-volume, near-degenerate
and folded cells). ``--json`` prints the same as one object.
"""
from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import numpy as np

from .common import register_subcommand

__all__ = ["mesh_info", "format_info"]


def _array_info(name: str, v, where: str) -> dict:
    v = np.asarray(v)
    comps = 1 if v.ndim == 1 else int(np.prod(v.shape[1:]))
    d = {"name": name, "association": where, "components": comps, "dtype": str(v.dtype)}
    if v.dtype.kind in "iuf" and v.size:
        f = v.astype(np.float64).reshape(v.shape[0], -1)
        finite = np.isfinite(f)
        if comps == 1:
            d["range"] = [float(np.min(f[finite])), float(np.max(f[finite]))] \
                if finite.any() else None
        else:
            mag = np.sqrt((f * f).sum(axis=1))
            d["range"] = [[float(f[:, c].min()), float(f[:, c].max())] for c in range(comps)]
            d["magnitude_range"] = [float(mag.min()), float(mag.max())]
        d["non_finite"] = int((~finite).sum())
    return d


def mesh_info(path, q_path=None) -> dict:
    """The facts :mod:`celproj.cli.info` prints, as a dict (the ``--json`` object)."""
    from ..mesh.readers import _meshio_read, read_mesh
    from ..mesh.tetmesh import as_vtk_bounds
    from ..mesh.validate import validate
    from ..mesh.convert import from_meshio

    p = Path(path)
    if not p.exists():
        raise OSError(f"{path}: no such file")
    info = {"file": str(p)}
    ext = p.suffix.lower()
    raw = None
    if ext not in (".off", ".xyz", ".bin", ".x", ".g", ".p3d") and q_path is None:
        raw = _meshio_read(p, None)
        pts = np.asarray(raw.points, np.float64)
        info["points"] = int(pts.shape[0])
        types = {}
        for b in raw.cells:
            types[b.type] = types.get(b.type, 0) + int(len(b.data))
        info["cells"] = int(sum(types.values()))
        info["cell_types"] = types
        arrays = [_array_info(k, v, "point") for k, v in raw.point_data.items()]
        for k, blocks in (raw.cell_data or {}).items():
            try:
                v = np.concatenate([np.asarray(b).reshape(len(b), -1) for b in blocks])
                v = v[:, 0] if v.shape[1] == 1 else v
            except ValueError:
                continue
            arrays.append(_array_info(k, v, "cell"))
        info["arrays"] = arrays
        if pts.size:
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            if lo.size == 2:
                lo, hi = np.append(lo, 0.0), np.append(hi, 0.0)
            info["bounds"] = as_vtk_bounds(np.stack([lo, hi])).tolist()
    found = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            if raw is not None:
                mesh = from_meshio(raw, name=p.name, validate=False)
            else:
                mesh = read_mesh(p, q_path, validate=False) if ext == ".off" else \
                    read_mesh(p, q_path)
            mesh, report = validate(mesh, return_report=True)
        except ValueError as exc:         # MeshError is a ValueError
            info["error"] = " ".join(str(exc).split())
            mesh = report = None
    found = [" ".join(str(w.message).split()) for w in caught]
    if mesh is not None:
        if raw is None:
            info["points"] = mesh.n_points
            info["cells"] = mesh.n_cells
            info["cell_types"] = {"tetra": mesh.n_cells}
            info["arrays"] = [_array_info(k, v, "point") for k, v in
                              {mesh.scalar_name: mesh.scalars, **mesh.point_data}.items()]
            info["bounds"] = mesh.bounds.tolist()
        info["tetrahedral"] = {
            "points": mesh.n_points, "cells": mesh.n_cells, "scalar": mesh.scalar_name,
            "fields": sorted({mesh.scalar_name, *mesh.point_data}),
            "notes": list(mesh.notes)}
        info["validation"] = {
            "flipped": int(report.flipped.size), "zero_volume": int(report.zero_volume.size),
            "near_degenerate": int(report.near_degenerate.size),
            "folded_faces": int(report.n_folded), "removed_vertices":
                int(report.removed_vertices.size),
            "min_quality": float(report.min_quality), "findings": found}
    else:
        info["validation"] = {"findings": found}
    return info


def _range_text(a: dict) -> str:
    r = a.get("range")
    if r is None:
        return "no finite values"
    if a["components"] == 1:
        return f"[{r[0]:.6g}, {r[1]:.6g}]"
    m = a["magnitude_range"]
    return f"{a['components']} components, magnitude [{m[0]:.6g}, {m[1]:.6g}]"


def format_info(info: dict) -> str:
    """The text ``celproj info`` prints."""
    out = [f"{info['file']}:"]
    if "points" in info:
        out.append(f"  points: {info['points']}")
        types = ", ".join(f"{n} {t}" for t, n in info.get("cell_types", {}).items())
        out.append(f"  cells: {info.get('cells', 0)} ({types})")
    if info.get("bounds") is not None:
        b = info["bounds"]
        out.append("  bounds (xmin, xmax, ymin, ymax, zmin, zmax): " +
                   ", ".join(f"{v:.6g}" for v in b))
    if info.get("arrays"):
        out.append("  arrays:")
        for a in info["arrays"]:
            bad = f", {a['non_finite']} not finite" if a.get("non_finite") else ""
            out.append(f"    {a['association']:5s} {a['name']}: {_range_text(a)}{bad}")
    else:
        out.append("  arrays: none")
    t = info.get("tetrahedral")
    if t:
        out.append(f"  as celproj renders it: {t['cells']} tetrahedra, {t['points']} points, "
                   f"fields {', '.join(t['fields'])} (default scalar {t['scalar']!r})")
        for n in t["notes"]:
            out.append(f"    note: {n}")
    if info.get("error"):
        out.append(f"  cannot render: {info['error']}")
    v = info.get("validation", {})
    if "min_quality" in v:
        out.append(f"  validation: {v['flipped']} inverted (would be fixed), "
                   f"{v['zero_volume']} zero-volume, {v['near_degenerate']} near-degenerate, "
                   f"{v['folded_faces']} folded faces, {v['removed_vertices']} unused "
                   f"vertices; smallest quality {v['min_quality']:.3g}")
    for f in v.get("findings", []):
        out.append(f"    finding: {f}")
    return "\n".join(out)


def _add(sub):
    p = sub.add_parser("info", help="list a mesh file's points, cells, arrays, bounds and "
                                    "validation findings")
    p.add_argument("mesh", metavar="MESH", help="mesh file")
    p.add_argument("--q", default=None, metavar="QFILE", help="PLOT3D solution file")
    p.add_argument("--json", action="store_true", help="one JSON object")
    return p


def _run(args, out=None, err=None) -> int:
    out = out or sys.stdout
    err = err or sys.stderr
    try:
        info = mesh_info(args.mesh, args.q)
    except (OSError, ValueError) as exc:
        print(f"celproj info: error: {' '.join(str(exc).split())}", file=err)
        return 2
    if args.json:
        print(json.dumps(info), file=out)
    else:
        print(format_info(info), file=out)
    return 0 if "error" not in info else 1


register_subcommand("info", _add, _run)
