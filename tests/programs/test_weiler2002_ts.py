"""The slides' GeForce3 texture shader setup (programs/weiler2002/cellproj_geforce3.ts)
against float64 math on fragments with known ray parameters."""
import numpy as np
import pytest

from gpuemu import gl, programs, ts
from celproj.projection.mintex import make_min_texture, min_lookup_error, min_texture_data
from tests.gpuemu.ts.helpers import ramp_3d

SIZE = 16


def fragments():
    """(t_r, t_s, t_t) ray parameters, scale, g.r, s, D per fragment, with the special cases."""
    rows = [
        # t_r,  t_s,  t_t, scale,  g.r,   s,   D
        (0.30, 0.80, 0.55, 1.0, 0.5, 0.25, 2.0),     # plain
        (0.40, 0.40, 0.90, 1.0, -0.2, 0.5, 2.0),     # tie r = s
        (0.60, 0.60, 0.60, 2.0, 0.1, 0.1, 1.0),      # three-way tie, q = 2
        (0.00, 0.50, 0.70, 1.0, 1.0, 0.3, 2.0),      # zero thickness (edge of the cell)
        (1000.0, 0.35, 1000.0, 1.0, 0.3, 0.2, 2.0),  # invalid (non-leaving) faces: > 1
        (1000.0, 1000.0, 1000.0, 0.5, 0.3, 0.2, 2.0),  # all invalid: clamps to the last texel
    ]
    rng = np.random.default_rng(7)
    for _ in range(200):
        t = rng.uniform(0, 1.2, 3)
        rows.append((*t, rng.uniform(0.5, 2), rng.uniform(-1, 1), rng.uniform(0, 1), 2.0))
    a = np.array(rows, np.float64)
    return a


def texcoords(a):
    t_r, t_s, t_t, scale, gr, s, D = a.T
    one, zero = np.ones_like(s), np.zeros_like(s)
    tc = {0: np.stack([t_r * 1, t_s, t_t, scale], 1),            # q = maximum edge length
          1: np.stack([scale * gr, zero, s, one], 1),
          2: np.stack([zero, zero, s, one], 1),
          3: np.stack([scale / D, zero, zero, one], 1)}
    return {u: v.astype(np.float32) for u, v in tc.items()}


def nearest_min(p, size):
    """What a NEAREST CLAMP_TO_EDGE lookup of the min texture returns, in float64."""
    i = np.clip(np.floor(np.asarray(p, np.float64) * size), 0, size - 1)
    return np.round(((i + 0.5) / size).min(axis=1) * 255) / 255   # RGB8 texels


@pytest.fixture(scope="module")
def shader():
    return ts.assemble(programs.read("weiler2002/cellproj_geforce3.ts"), "cellproj_geforce3.ts")


def test_program_text(shader):
    assert [s.operation for s in shader.stages] == [
        "TEXTURE_3D", "DOT_PRODUCT", "DOT_PRODUCT", "DOT_PRODUCT_TEXTURE_3D"]
    assert ts.parse(shader.format()) == shader.program


@pytest.mark.parametrize("engine", ["numpy", "numba"])
def test_setup_against_float64(shader, engine):
    a = fragments()
    tc = texcoords(a)
    t_r, t_s, t_t, scale, gr, s, D = a.T
    textures = {0: make_min_texture(SIZE, gl.NEAREST), 3: ramp_3d(8)}
    res = shader.run(tc, textures, engine=engine)
    assert res.consistent == (True,) * 4
    # stage 0: (s/q, t/q, r/q) with q = maximum edge length, then min; invalid (> 1) clamps
    p = np.stack([(tc[0][:, k] / tc[0][:, 3]).astype(np.float64) for k in range(3)], 1)
    m = nearest_min(p, SIZE)
    np.testing.assert_allclose(res.rgba[0][:, 0], m, atol=1e-7)
    np.testing.assert_allclose(res.rgba[0][:, 1], m, atol=1e-7)
    np.testing.assert_array_equal(res.rgba[0][:, 2], 1.0)
    # the min texture is within half a texel (+ 8-bit rounding) of the exact min of the
    # clamped parameters, including ties, zero thickness and invalid parameters
    exact = np.minimum(p, 1.0).min(axis=1)
    assert np.all(np.abs(m - exact) <= 0.5 / SIZE + 0.5 / 255 + 1e-9)
    assert abs(m[3] - 0.5 / SIZE) < 1 / 255          # zero thickness gives half a texel, not 0
    assert abs(m[5] - (1 - 0.5 / SIZE)) < 1 / 255    # all invalid: the last texel
    # stages 1-3: s_back, s_front, l/D = TEXi.str . (m, m, 1)
    sb = scale * gr * m + s
    sf = s
    l_d = scale / D * m
    rec = shader.run(tc, textures, record=True)
    c = rec.trace[3]["coords"].astype(np.float64)
    np.testing.assert_allclose(c[:, 0], sb.astype(np.float32), rtol=2e-6, atol=2e-6)
    np.testing.assert_allclose(c[:, 1], sf, rtol=2e-6, atol=2e-6)
    np.testing.assert_allclose(c[:, 2], l_d, rtol=2e-6, atol=2e-6)
    # unit 3 fetched the (NEAREST, texel-centre) table at exactly those coordinates
    i = np.clip(np.floor(c * 8), 0, 7)
    np.testing.assert_allclose(res.rgba[3][:, :3], (i + 0.5) / 8, atol=1e-7)
    assert not res.rgba[1].any() and not res.rgba[2].any()


def test_engines_bit_identical_linear(shader):
    a = fragments()
    tc = texcoords(a)
    textures = {0: make_min_texture(SIZE, gl.LINEAR), 3: ramp_3d(8)}
    x = shader.run(tc, textures, engine="numpy")
    y = shader.run(tc, textures, engine="numba")
    for u in range(4):
        np.testing.assert_array_equal(x.rgba[u], y.rgba[u])


def test_nvparse_literal_breaks_the_setup():
    lit = ts.assemble(programs.read("weiler2002/cellproj_geforce3.ts"), nvparse_bugs=True)
    # unit 3 becomes DOT_PRODUCT_TEXTURE_2D: the pre-integration 3D table makes it inconsistent
    info = lit.analyse({0: make_min_texture(8, gl.NEAREST), 3: ramp_3d(8)})
    assert info[3].requested == "DOT_PRODUCT_TEXTURE_2D" and not info[3].consistent


def test_min_texture_data_and_error_shrinks():
    d = min_texture_data(4)
    assert d.shape == (4, 4, 4, 3)
    assert d[1, 2, 3, 0] == np.float32(1.5 / 4) and d[3, 3, 0, 1] == np.float32(0.5 / 4)
    np.testing.assert_array_equal(d[..., 2], 1.0)
    e8 = min_lookup_error(8, gl.LINEAR, samples=4000)
    e32 = min_lookup_error(32, gl.LINEAR, samples=4000)
    # LINEAR: the edge clamp costs up to half a texel; the kink of min inside a texel less
    assert e8["max"] <= 0.5 / 8 + 1 / 255 and e32["max"] <= 0.5 / 32 + 1 / 255
    assert e32["max"] < e8["max"] and e32["mean"] < e8["mean"]
    assert e8["max_interior"] > 1 / 255      # the kink error is real, not just quantization
