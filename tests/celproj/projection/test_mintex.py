"""The minimum texture helper."""
import numpy as np

from gpuemu import gl
from celproj.projection.mintex import make_min_texture


def test_min_texture_lookup_nearest_is_texel_centre_min():
    tex = make_min_texture(8, gl.NEAREST)
    assert tex.is_complete() and tex.base_format == "RGB"
    p = np.array([[0.1, 0.6, 0.9], [0.99, 0.99, 0.99], [0.0, 0.5, 0.5], [2.0, 3.0, 0.3]], np.float32)
    got = tex.sample(p)
    i = np.clip(np.floor(p.astype(np.float64) * 8), 0, 7)
    want = np.round(((i + 0.5) / 8).min(axis=1) * 255) / 255
    np.testing.assert_allclose(got[:, 0], want, atol=1e-7)
    np.testing.assert_array_equal(got[:, 2], 1.0)
