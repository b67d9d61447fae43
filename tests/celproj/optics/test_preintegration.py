import numpy as np
import pytest

from celproj.mesh.generators import box
from celproj.optics.optical import EmissionAbsorption, Isosurface, segment_integral
from celproj.optics.preintegration import (PreintegrationTable, build_table, cache_info,
                                           clear_cache, length_scales, table_error,
                                           table_for_mesh)
from celproj.optics.transfer import TransferFunction

TF = TransferFunction([0, 0.3, 0.6, 1], [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]], [0.5, 4, 0.1, 10])


def test_exact_entries_match_closed_form():
    # constant colour and tau linear in s: C = c * alpha, alpha = 1 - exp(-l * mean tau) exactly
    tf = TransferFunction([0, 1], [[0.2, 0.4, 0.6]] * 2, [1.0, 50.0])
    t = build_table(tf, n_s=9, n_l=5, l_max=2.0, cache=False)
    s = np.linspace(0, 1, 9)
    l = np.linspace(0, 2, 5)
    SF, SB, L = np.meshgrid(s, s, l, indexing="ij")
    a = -np.expm1(-L * (1.0 + 49.0 * (SF + SB) / 2))
    np.testing.assert_allclose(t.data[..., 3], a, rtol=1e-13, atol=1e-300)
    np.testing.assert_allclose(t.data[..., 0], 0.2 * a, rtol=1e-12, atol=1e-300)
    assert t.data.shape == (9, 9, 5, 4)


def test_error_decreases_with_resolution():
    errs = {}
    for n in (16, 32, 64):
        t = build_table(TF, n_s=n, n_l=n, l_max=1.0, cache=False)
        errs[n] = table_error(t, TF, n=1500, seed=1)
    print("\nexact table error (max, rms) by resolution:", {k: (f"{v['max']:.2e}", f"{v['rms']:.2e}") for k, v in errs.items()})
    assert errs[64]["rms"] < errs[32]["rms"] < errs[16]["rms"]
    assert errs[64]["rms"] < 1e-3 and errs[64]["max"] < 2e-2


def test_engel_alpha_exact_colour_overestimated():
    tf = TransferFunction([0, 1], [[1, 1, 1], [1, 1, 1]], [1.0, 3.0])
    ex = build_table(tf, n_s=8, n_l=6, l_max=1.5, cache=False)
    en = build_table(tf, n_s=8, n_l=6, l_max=1.5, method="engel", cache=False)
    np.testing.assert_allclose(en.data[..., 3], ex.data[..., 3], rtol=1e-12)
    # white: exact colour = alpha; Engel's colour = optical depth >= alpha
    depth = -np.log1p(-ex.data[..., 3])
    np.testing.assert_allclose(en.data[..., 0], depth, rtol=1e-12)
    assert np.all(en.data[..., 0] >= ex.data[..., 0] - 1e-15)
    with pytest.raises(ValueError, match="Engel approximation is an emission-absorption"):
        build_table(tf, "absorption_only", method="engel")


def test_lookup_is_trilinear():
    rng = np.random.default_rng(0)
    n_s, n_l = 5, 4
    s = np.linspace(-1, 1, n_s)
    l = np.linspace(0, 2, n_l)
    SF, SB, L = np.meshgrid(s, s, l, indexing="ij")
    f = lambda a, b, c: np.stack([a + 2 * b + 3 * c, a * b, b * c, np.ones_like(a)], -1)
    data = f(SF, SB, L)
    t = PreintegrationTable(data, "3d", (-1.0, 1.0), 2.0, "linear", 1e-3, "exact", EmissionAbsorption())
    sf, sb, ll = rng.uniform(-1, 1, 50), rng.uniform(-1, 1, 50), rng.uniform(0, 2, 50)
    got = t.lookup(sf, sb, ll)
    np.testing.assert_allclose(got[:, 0], sf + 2 * sb + 3 * ll, rtol=1e-12)
    # products are bilinear inside a cell only at nodes; check node values exactly
    np.testing.assert_allclose(t.lookup(s[2], s[3], l[1]), data[2, 3, 1])
    # clamped outside
    np.testing.assert_allclose(t.lookup(5.0, -5.0, 9.0), data[-1, 0, -1])
    u, v, w = t.texcoords(s[0], s[-1], l[2])
    assert (u, v, w) == pytest.approx((0.5 / 5, 4.5 / 5, 2.5 / 4))


def test_log_length_axis():
    t = build_table(TF, n_s=8, n_l=6, l_max=2.0, length_axis="log", log_min=1e-2, cache=False)
    ln = t.l_nodes()
    np.testing.assert_allclose(ln, np.r_[0, np.geomspace(0.02, 2.0, 5)])
    s = t.s_nodes()
    for k in range(6):
        np.testing.assert_allclose(t.lookup(s[3], s[5], ln[k]), segment_integral(TF, s[3], s[5], ln[k]), rtol=1e-12,
                                   atol=1e-15)
    with pytest.raises(ValueError, match="log length axis needs"):
        build_table(TF, n_l=2, length_axis="log", cache=False)


def test_2d_tables_and_per_length():
    em = build_table(TF, "emission_only", n_s=33, cache=False)
    assert em.kind == "2d_per_length" and em.data.shape == (33, 33, 4)
    s = em.s_nodes()
    np.testing.assert_allclose(em.lookup(s[4], s[20], 2.5), segment_integral(TF, s[4], s[20], 2.5, "emission_only"),
                               rtol=1e-12)
    with pytest.raises(ValueError, match="needs the segment length"):
        em.lookup(0.1, 0.2)
    iso = build_table(None, Isosurface((0.25,)), n_s=17, s_range=(0, 1), cache=False)
    assert iso.kind == "2d"
    np.testing.assert_allclose(iso.lookup(0.0, 0.5), [1, 1, 1, 1])
    np.testing.assert_allclose(iso.lookup(0.5, 0.75), [0, 0, 0, 0])
    mip = build_table(TF, "mip", n_s=5, cache=False)
    assert mip.data.shape == (5, 5, 4)


def test_stiff_table_has_no_nan():
    tf = TransferFunction([0, 1], [[1, 0.5, 0], [0, 0.5, 1]], [1e7, 1e9])
    t = build_table(tf, n_s=16, n_l=8, l_max=10.0, cache=False)
    assert np.all(np.isfinite(t.data))
    np.testing.assert_allclose(t.data[:, :, 1:, 3], 1.0)
    np.testing.assert_allclose(t.data[3, 3, 1:, :3], np.broadcast_to(tf.color(t.s_nodes()[3]), (7, 3)), rtol=1e-6)


def test_cache_by_tf_and_resolution():
    clear_cache()
    a = build_table(TF, n_s=8, n_l=4)
    b = build_table(TransferFunction(TF.s, TF.rgb, TF.tau), n_s=8, n_l=4)
    assert a is b and cache_info() == 1
    c = build_table(TF, n_s=8, n_l=8)
    assert c is not a and cache_info() == 2
    # 2D tables ignore n_l: one entry
    d1 = build_table(TF, "mip", n_s=8, n_l=4)
    assert build_table(TF, "mip", n_s=8, n_l=16) is d1
    clear_cache()
    assert cache_info() == 0


def test_mesh_helpers():
    m = box(2)
    t = table_for_mesh(m, TF, n_s=4, n_l=3, cache=False)
    assert t.l_max == pytest.approx(m.max_edge_length()) and t.s_range == TF.domain
    g, p = length_scales(m, "global"), length_scales(m, "per_cell")
    assert np.all(g == m.max_edge_length()) and np.all(p <= g) and np.all(p > 0)


@pytest.mark.parametrize("kw,msg", [(dict(n_s=1), "n_s must be"), (dict(l_max=0.0), "l_max must be positive"),
                                    (dict(method="fast"), "method must be"), (dict(s_range=(1, 1)), "s_max > s_min"),
                                    (dict(length_axis="cubic"), "length_axis must be")])
def test_build_errors(kw, msg):
    with pytest.raises(ValueError, match=msg):
        build_table(TF, cache=False, **kw)


def _simpson_ea(tf, sf, sb, l, n=40001):
    """Independent float64 quadrature of the emission-absorption integral (Simpson, fine grid)."""
    x = np.linspace(0, l, n)
    s = sf + (sb - sf) * x / l
    c = np.stack([np.interp(s, tf.s, tf.rgb[:, k]) for k in range(3)], axis=1)
    t = np.interp(s, tf.s, tf.tau)
    D = np.concatenate([[0], np.cumsum(0.5 * (t[1:] + t[:-1]) * np.diff(x))])
    f = c * t[:, None] * np.exp(-D)[:, None]
    h = x[1] - x[0]
    return np.r_[h / 3 * (f[0] + f[-1] + 4 * f[1:-1:2].sum(0) + 2 * f[2:-1:2].sum(0)), 1 - np.exp(-D[-1])]


def test_table_entries_against_quadrature():
    t = build_table(TF, n_s=21, n_l=9, l_max=2.0, cache=False)
    s, ln = t.s_nodes(), t.l_nodes()
    rng = np.random.default_rng(5)
    for _ in range(8):
        i, j, k = rng.integers(0, 21), rng.integers(0, 21), rng.integers(1, 9)
        np.testing.assert_allclose(t.data[i, j, k], _simpson_ea(TF, s[i], s[j], ln[k]), atol=1e-8)
