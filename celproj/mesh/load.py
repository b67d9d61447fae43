"""What a renderer is given as its mesh, made a :class:`~celproj.mesh.tetmesh.TetMesh`: None (the
default scene), a file (any reader's format; a PLOT3D grid finds its solution file next to it),
a TetMesh, a ``meshio.Mesh`` or a VTK / PyVista unstructured grid
(:mod:`celproj.mesh.convert`). Every failure is a :class:`~celproj.errors.RenderError` (the command line's one
error line and exit status 2) naming the file.
"""
from __future__ import annotations

from pathlib import Path

from ..errors import MeshError, RenderError
from .tetmesh import TetMesh

__all__ = ["load_mesh"]


def load_mesh(mesh=None, scalar: str | None = None, q_path=None) -> TetMesh:
    """A :class:`TetMesh` from None (the default scene), a path, a TetMesh, a ``meshio.Mesh``
    or a VTK / PyVista unstructured grid."""
    try:
        if mesh is None:
            from .generators import default_scene
            m = default_scene(scalar or "density")
            return m
        from .convert import from_meshio, from_vtk, is_meshio_mesh, is_vtk_dataset
        if isinstance(mesh, TetMesh):
            m = mesh
        elif is_meshio_mesh(mesh):
            m = from_meshio(mesh, scalar)
            scalar = None
        elif is_vtk_dataset(mesh):
            m = from_vtk(mesh, scalar)
            scalar = None
        elif not isinstance(mesh, (str, bytes)) and not hasattr(mesh, "__fspath__"):
            raise RenderError(f"a mesh is a TetMesh, a meshio.Mesh, a VTK or PyVista "
                              f"unstructured grid, or a file path; got "
                              f"{type(mesh).__module__}.{type(mesh).__qualname__}")
        else:
            from .readers import read_mesh
            p = Path(mesh)
            if not p.exists():
                raise RenderError(f"mesh file {str(p)!r} does not exist")
            if q_path is None and p.suffix.lower() in (".xyz", ".x", ".g", ".p3d", ".bin"):
                q_path = _sibling_q(p)
            if q_path is not None or p.suffix.lower() in (".xyz", ".x", ".g", ".p3d", ".bin"):
                kw = {"scalar": scalar} if scalar else {}
                m = read_mesh(p, q_path, **kw)
                scalar = None
            else:
                m = read_mesh(p)
        if scalar and scalar != m.scalar_name:
            m = m.with_scalar(scalar)
        return m
    except RenderError:
        raise
    except (MeshError, OSError, ValueError, KeyError) as exc:
        what = "the default scene" if mesh is None else f"mesh {mesh!s}"
        text = str(exc)
        if mesh is not None and text.startswith(str(mesh)):   # the reader named the file
            raise RenderError(f"cannot read mesh {text}") from None
        raise RenderError(f"cannot read {what}: {text}") from None


def _sibling_q(xyz: Path):
    """The PLOT3D solution file next to ``xyz``: the name with 'xyz' replaced by 'q'."""
    name = xyz.name
    for a, b in (("xyz", "q"), ("XYZ", "Q")):
        if a in name:
            cand = xyz.with_name(name.replace(a, b))
            if cand.exists():
                return cand
    return None
