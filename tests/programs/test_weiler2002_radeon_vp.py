"""cellproj_radeon8500.vp against cellproj.vp: identical results except o[TEX0], which holds
the routed ray parameter divided by the maximum edge length (and q = 1)."""
import numpy as np
import pytest

from celproj.projection.attributes import build_arrays, program_parameters
from celproj.projection.camera import Camera
from celproj.mesh.generators import box
from gpuemu import programs, vp


@pytest.fixture(scope="module")
def runs():
    mesh = box(2, field="radial")
    arrays = build_arrays(mesh)
    cam = Camera.orbit(mesh.bounds, 64, 64, azimuth=25, elevation=35)
    params = program_parameters(cam, thickness_range=arrays.max_scale)
    inputs = {"OPOS": arrays.position, "COL0": arrays.color, "TEX0": arrays.texcoord}
    ge = vp.assemble(programs.read("weiler2002/cellproj.vp"))
    ra = vp.assemble(programs.read("weiler2002/cellproj_radeon8500.vp"))
    out = {}
    for engine in ("numpy", "numba"):
        out[engine] = (ge.run(inputs, params, engine=engine), ra.run(inputs, params, engine=engine))
    return arrays, out


def test_only_tex0_differs(runs):
    _, out = runs
    g, r = out["numpy"]
    for k in ("HPOS", "TEX1", "TEX2", "TEX3", "COL0"):
        np.testing.assert_array_equal(g[k].view(np.uint32), r[k].view(np.uint32))


def test_tex0_is_the_routed_parameter_over_scale(runs):
    arrays, out = runs
    g, r = out["numpy"]
    scale = arrays.texcoord[:, 3].astype(np.float64)
    expected = g["TEX0"][:, :3].astype(np.float64) / scale[:, None]
    # float32 t * (1/scale) against float64 t / scale: two roundings
    np.testing.assert_allclose(r["TEX0"][:, :3], expected, rtol=3e-7, atol=0)
    np.testing.assert_array_equal(r["TEX0"][:, 3], 1.0)
    # exactly one non-zero routed component per vertex, in the component idx (or all zero at
    # a vertex whose opposite face is parallel to the view: not the case for this view)
    idx = arrays.texcoord[:, 2].astype(int)
    nz = r["TEX0"][:, :3] != 0
    assert np.all(nz.sum(axis=1) == 1)
    assert np.all(nz[np.arange(idx.size), idx])


def test_engines_bit_identical(runs):
    _, out = runs
    for a, b in zip(out["numpy"][1].values(), out["numba"][1].values()):
        np.testing.assert_array_equal(a.view(np.uint32), b.view(np.uint32))
