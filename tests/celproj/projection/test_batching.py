"""Vertex arrays expanded per draw from the cell table (celproj.projection.attributes.CellTable):
the same rows as the whole mesh's arrays, the same image whatever the batch, bounded memory."""
import numpy as np
import pytest

from celproj.mesh.generators import box
from celproj.projection.attributes import VERTICES_PER_CELL, build_table
from celproj.projection.edges import edge_fix_attributes
from celproj.projection.renderer import Renderer


def _mesh():
    return box(5, field="radial", jitter=0.15, seed=4)


def test_a_batch_is_the_rows_of_the_whole_arrays():
    mesh = _mesh()
    table = build_table(mesh)
    whole = table.arrays()
    assert whole.position.shape == (VERTICES_PER_CELL * mesh.n_cells, 4)
    rng = np.random.default_rng(0)
    cells = rng.permutation(mesh.n_cells)[:40]
    faces = rng.random((40, 4)) < 0.5
    part = table.arrays(cells, faces)
    rows = (cells[:, None, None] * 12 + np.arange(12).reshape(4, 3))[faces].reshape(-1)
    for k in ("position", "color", "texcoord", "cell"):
        assert np.array_equal(getattr(part, k), getattr(whole, k)[rows]), k
    edges = edge_fix_attributes(whole)
    for k, v in table.edge_fix_arrays(cells, faces).items():
        assert np.array_equal(v, edges[k][rows]), k
    # what the rows hold, from the mesh directly: vertex j of face f of cell t is the point
    # face_points[t, f, j], its scalar mapped to [0, 1], idx = j
    fp = table.face_points(cells)[faces].reshape(-1)
    lo, hi = mesh.scalar_range
    assert np.array_equal(part.position[:, :3], mesh.points[fp].astype(np.float32))
    assert np.allclose(part.color[:, 3], (mesh.scalars[fp] - lo) / (hi - lo), atol=1e-7)
    assert np.array_equal(part.texcoord[:, 2], np.tile([0, 1, 2], rows.size // 3))


def test_the_table_is_small():
    """The table holds about 70 bytes per cell (the whole arrays: 12 vertices x 3 attributes
    x 16 bytes = 576, the edge fix another 576)."""
    mesh = box(8)
    table = build_table(mesh)
    assert table.nbytes() / mesh.n_cells < 100


@pytest.mark.parametrize("path", ["geforce3", "float"])
def test_batching_leaves_the_image_bit_identical(path):
    mesh = _mesh()
    r = Renderer(mesh)
    kw = dict(size=(48, 40), path=path, view=(37.0, 24.0), progress=False)
    images, counts = [], []
    for stream, batch, precull in [(False, 10 ** 6, False), (True, 10 ** 6, True),
                                   (True, 1, True), (True, 7, False), (True, 33, True),
                                   (False, 5, True)]:
        r.stream_arrays = stream
        res = r.render(batch_cells=batch, precull=precull, **kw)
        assert res.stats["settings"]["vertex_arrays"] == ("per draw" if stream else "whole mesh")
        images.append(res.pixels.view(np.uint32))
        counts.append({k: res.stats["counts"][k] for k in ("front_faces", "back_faces",
                                                           "fragments")})
    assert images[0].any()
    for im, c in zip(images[1:], counts[1:]):
        assert np.array_equal(im, images[0])
        assert c == counts[0]
