"""Depth textures and the depth comparison (GL 1.4 3.8.1, 3.8.5, 3.8.14; ARB_depth_texture,
ARB_shadow; FAITHFULNESS 71), in the texture object and in both samplers.

Expected values come from the spec: Dt stored as the nearest k / (2^b - 1); with
TEXTURE_COMPARE_MODE COMPARE_R_TO_TEXTURE, r = 1.0 where R <= Dt (LEQUAL) or R >= Dt
(GEQUAL), else 0.0, with R the r coordinate clamped to [0, 1]; the result is L, I or A by
DEPTH_TEXTURE_MODE. Non-NEAREST filters are implementation-dependent ("r should be a value
in the range [0, 1] which is proportional to the number of comparison passes"): the choice
here is percentage-closer filtering, every texel the filter reads compared and then
weighted, checked against a float64 model of exactly that.
"""
import math

import numpy as np
import pytest

from gpuemu import gl
from gpuemu.errors import GLError
from gpuemu.texture import Texture, kernels, to_rgba, without_compare

F = np.float32


def depth_2d(values, fmt=gl.DEPTH_COMPONENT24, target=gl.TEXTURE_2D, filt=gl.NEAREST,
             wrap=gl.CLAMP_TO_EDGE):
    v = np.asarray(values, np.float32)
    t = Texture(target)
    t.tex_image_2d(target, 0, fmt, v.shape[1], v.shape[0], 0, gl.DEPTH_COMPONENT, gl.FLOAT, v)
    for p, x in ((gl.TEXTURE_MIN_FILTER, filt), (gl.TEXTURE_MAG_FILTER, filt),
                 (gl.TEXTURE_WRAP_S, wrap), (gl.TEXTURE_WRAP_T, wrap)):
        t.tex_parameter(p, x)
    return t


def stored(v, bits):
    """The float32 nearest to k / (2^b - 1), k = floor(v (2^b - 1) + 1/2)."""
    m = 2.0 ** bits - 1
    return F(math.floor(v * m + 0.5) / m)


def numba_sample(t, coords, lods=None):
    p = t.packed()
    n = coords.shape[0]
    c3 = np.zeros((n, 3), np.float32)
    c3[:, :coords.shape[1]] = coords
    out = np.zeros((n, p.ncomp), np.float32)
    lods = np.full(n, np.nan, np.float32) if lods is None else lods
    kernels.sample_many(p.texels, p.levels, p.iparams, p.fparams, c3, lods, out)
    return out


def same_bits(a, b):
    return np.array_equal(np.asarray(a, np.float32).view(np.uint32),
                          np.asarray(b, np.float32).view(np.uint32))


# --- the texture object ---------------------------------------------------------------------

@pytest.mark.parametrize("fmt, bits", [(gl.DEPTH_COMPONENT, 24), (gl.DEPTH_COMPONENT16, 16),
                                       (gl.DEPTH_COMPONENT24, 24), (gl.DEPTH_COMPONENT32, 32),
                                       (gl.DEPTH_COMPONENT16_ARB, 16)])
def test_depth_formats_store_unsigned_normalised_depth(fmt, bits):
    vals = [0.0, 1 / 3, 0.5, 1.0]
    t = Texture(gl.TEXTURE_1D)
    t.tex_image_1d(gl.TEXTURE_1D, 0, fmt, 4, 0, gl.DEPTH_COMPONENT, gl.FLOAT, F(vals))
    assert t.image(0).texels.ravel().tolist() == [stored(v, bits) for v in vals]
    assert t.get_tex_level_parameter(gl.TEXTURE_1D, 0, gl.TEXTURE_DEPTH_SIZE) == bits
    assert t.get_tex_level_parameter(gl.TEXTURE_1D, 0, gl.TEXTURE_LUMINANCE_SIZE) == 0
    assert t.get_tex_level_parameter(gl.TEXTURE_1D, 0, gl.TEXTURE_INTERNAL_FORMAT) == fmt
    assert t.is_depth and t.base_format == "LUMINANCE"


def test_integer_depth_data_is_converted_by_table_2_6_and_clamped():
    t = Texture(gl.TEXTURE_2D)
    t.tex_image_2d(gl.TEXTURE_2D, 0, gl.DEPTH_COMPONENT16, 2, 1, 0, gl.DEPTH_COMPONENT,
                   gl.UNSIGNED_SHORT, np.uint16([0, 65535]))
    assert t.image(0).texels.ravel().tolist() == [0.0, 1.0]
    t.tex_image_2d(gl.TEXTURE_2D, 0, gl.DEPTH_COMPONENT16, 2, 1, 0, gl.DEPTH_COMPONENT,
                   gl.FLOAT, F([-0.5, 2.0]))
    assert t.image(0).texels.ravel().tolist() == [0.0, 1.0]


def test_depth_format_errors():
    t = Texture(gl.TEXTURE_2D)
    with pytest.raises(GLError) as e:   # depth data only into depth formats, and vice versa
        t.tex_image_2d(gl.TEXTURE_2D, 0, gl.DEPTH_COMPONENT24, 1, 1, 0, gl.RGBA, gl.FLOAT,
                       F([0, 0, 0, 0]))
    assert e.value.code == gl.INVALID_OPERATION
    with pytest.raises(GLError) as e:
        t.tex_image_2d(gl.TEXTURE_2D, 0, gl.RGBA8, 1, 1, 0, gl.DEPTH_COMPONENT, gl.FLOAT, F([0]))
    assert e.value.code == gl.INVALID_OPERATION
    for target in (gl.TEXTURE_3D, gl.TEXTURE_CUBE_MAP):   # 3.8.1: 1D and 2D targets only
        t = Texture(target)
        with pytest.raises(GLError) as e:
            if target == gl.TEXTURE_3D:
                t.tex_image_3d(target, 0, gl.DEPTH_COMPONENT, 1, 1, 1, 0, gl.DEPTH_COMPONENT,
                               gl.FLOAT, F([0]))
            else:
                t.tex_image_2d(gl.TEXTURE_CUBE_MAP_POSITIVE_X, 0, gl.DEPTH_COMPONENT, 1, 1, 0,
                               gl.DEPTH_COMPONENT, gl.FLOAT, F([0]))
        assert e.value.code == gl.INVALID_OPERATION
    # NV_texture_rectangle allows rectangles (its issue on SGIX_shadow-style shadow mapping)
    assert depth_2d([[0.5, 0.5, 0.5]], target=gl.TEXTURE_RECTANGLE_NV).is_complete()


def test_parameters_initial_values_and_errors():
    t = Texture(gl.TEXTURE_2D)
    # table 6.17: LUMINANCE, NONE, LEQUAL
    assert (t.get_tex_parameter(gl.DEPTH_TEXTURE_MODE), t.get_tex_parameter(
        gl.TEXTURE_COMPARE_MODE), t.get_tex_parameter(gl.TEXTURE_COMPARE_FUNC)) == \
        (gl.LUMINANCE, gl.NONE, gl.LEQUAL)
    t.tex_parameter(gl.DEPTH_TEXTURE_MODE_ARB, gl.ALPHA)
    t.tex_parameter(gl.TEXTURE_COMPARE_MODE_ARB, gl.COMPARE_R_TO_TEXTURE_ARB)
    t.tex_parameter(gl.TEXTURE_COMPARE_FUNC_ARB, gl.GEQUAL)
    assert (t.depth_texture_mode, t.compare_mode, t.compare_func) == \
        (gl.ALPHA, gl.COMPARE_R_TO_TEXTURE, gl.GEQUAL)
    for pname, bad in ((gl.DEPTH_TEXTURE_MODE, gl.RGBA), (gl.TEXTURE_COMPARE_MODE, gl.LEQUAL),
                       (gl.TEXTURE_COMPARE_FUNC, gl.LESS), (gl.TEXTURE_COMPARE_FUNC, gl.NEVER)):
        with pytest.raises(GLError) as e:
            t.tex_parameter(pname, bad)
        assert e.value.code == gl.INVALID_ENUM
    # the state is kept on colour textures too, where the comparison is bypassed
    t.tex_image_2d(gl.TEXTURE_2D, 0, gl.LUMINANCE8, 1, 1, 0, gl.LUMINANCE, gl.FLOAT, F([0.5]))
    t.tex_parameter(gl.TEXTURE_MIN_FILTER, gl.NEAREST)
    assert not t.compares and t.base_format == "LUMINANCE"
    assert t.sample(F([[0.5, 0.5, 1.0]]))[0, 0] == stored(0.5, 8)


@pytest.mark.parametrize("mode, base", [(gl.LUMINANCE, "LUMINANCE"),
                                        (gl.INTENSITY, "INTENSITY"), (gl.ALPHA, "ALPHA")])
def test_depth_texture_mode_names_the_base_format(mode, base):
    t = depth_2d([[0.5]])
    t.tex_parameter(gl.DEPTH_TEXTURE_MODE, mode)
    assert t.base_format == base
    v = t.sample(F([[0.5, 0.5, 0.25]]))
    want = {"LUMINANCE": [0.5, 0.5, 0.5, 1], "INTENSITY": [0.5] * 4,
            "ALPHA": [0, 0, 0, 0.5]}[base]
    np.testing.assert_allclose(to_rgba(v, t.base_format, "texenv")[0], want, atol=1e-7)


def test_combiner_table_ignores_depth_texture_mode():
    v = F([[0.25]])
    np.testing.assert_array_equal(to_rgba(v, "DEPTH_COMPONENT", "combiner"), [[0, 0, 0, 0.25]])
    np.testing.assert_array_equal(to_rgba(v, "DEPTH_COMPONENT", "combiner", compared=True),
                                  [[0.25] * 4])
    with pytest.raises(ValueError, match="DEPTH_TEXTURE_MODE"):
        to_rgba(v, "DEPTH_COMPONENT", "texenv")


# --- the comparison -------------------------------------------------------------------------

DEPTHS = [[0.125, 0.375], [0.625, 0.875]]     # compared as stored (nearest k / (2^24 - 1))


@pytest.mark.parametrize("func", [gl.LEQUAL, gl.GEQUAL])
@pytest.mark.parametrize("sampler", ["numpy", "numba"])
def test_nearest_comparison_is_the_spec_rule(func, sampler):
    t = depth_2d(DEPTHS)
    t.tex_parameter(gl.TEXTURE_COMPARE_MODE, gl.COMPARE_R_TO_TEXTURE)
    t.tex_parameter(gl.TEXTURE_COMPARE_FUNC, func)
    assert t.compares
    rng = np.random.default_rng(71)
    n = 400
    st = rng.uniform(0, 1, (n, 2))
    r = rng.uniform(-0.25, 1.25, n)
    # R exactly on stored depths (ties), and the clamp's ends
    dts = [stored(v, 24) for row in DEPTHS for v in row]
    r[:8] = dts + dts
    r[8:12] = [-0.0, 0.0, 1.0, np.nan]
    coords = np.column_stack([st, r]).astype(np.float32)
    got = t.sample(coords) if sampler == "numpy" else numba_sample(t, coords)
    for lane in range(n):
        s, tt, rr = (float(x) for x in coords[lane])
        i, j = min(int(2 * s), 1), min(int(2 * tt), 1)
        dt = float(stored(DEPTHS[j][i], 24))
        R = 0.0 if not rr > 0 else min(rr, 1.0)
        passed = R <= dt if func == gl.LEQUAL else R >= dt
        assert got[lane, 0] == (1.0 if passed else 0.0), (coords[lane], dt)


def test_compare_none_and_the_compare_free_view_return_dt():
    t = depth_2d(DEPTHS)
    c = F([[0.25, 0.25, 0.9], [0.75, 0.75, 0.1]])
    dt = [stored(0.125, 24), stored(0.875, 24)]
    assert t.sample(c)[:, 0].tolist() == dt
    t.tex_parameter(gl.TEXTURE_COMPARE_MODE, gl.COMPARE_R_TO_TEXTURE)
    assert t.sample(c)[:, 0].tolist() == [0.0, 1.0]
    assert t.sample(c, compare=False)[:, 0].tolist() == dt
    view = without_compare(t)
    assert not view.compares and view.base_format == "LUMINANCE" and view.is_complete()
    assert view.sample(c)[:, 0].tolist() == dt
    assert numba_sample(view, c)[:, 0].tolist() == dt
    assert t.packed(compare=False).texels is t.packed().texels
    assert without_compare(None) is None
    plain = Texture(gl.TEXTURE_2D)
    assert without_compare(plain) is plain


def test_border_depth_is_compared_too():
    # CLAMP_TO_BORDER far outside: every texel read is the border value (R of the border
    # colour, the depth component's source in table 3.15)
    t = depth_2d(DEPTHS, wrap=gl.CLAMP_TO_BORDER)
    t.tex_parameter(gl.TEXTURE_BORDER_COLOR, (0.5, 0, 0, 0))
    t.tex_parameter(gl.TEXTURE_COMPARE_MODE, gl.COMPARE_R_TO_TEXTURE)
    c = F([[-3, -3, 0.25], [-3, -3, 0.75]])
    assert t.sample(c)[:, 0].tolist() == [1.0, 0.0]
    assert numba_sample(t, c)[:, 0].tolist() == [1.0, 0.0]


def _pcf_reference(depths, bits, s, t, r, func):
    """LINEAR (eq. 3.22) over compared texels, CLAMP_TO_EDGE, float64."""
    h, w = len(depths), len(depths[0])
    R = 0.0 if not r > 0 else min(r, 1.0)
    u = w * min(max(s, 0.5 / w), 1 - 0.5 / w)
    v = h * min(max(t, 0.5 / h), 1 - 0.5 / h)
    i0, j0 = math.floor(u - 0.5), math.floor(v - 0.5)
    a, b = u - 0.5 - i0, v - 0.5 - j0
    total = 0.0
    for di, dj, wgt in ((0, 0, (1 - a) * (1 - b)), (1, 0, a * (1 - b)), (0, 1, (1 - a) * b),
                        (1, 1, a * b)):
        i, j = min(max(i0 + di, 0), w - 1), min(max(j0 + dj, 0), h - 1)
        dt = float(stored(depths[j][i], bits))
        total += wgt * (1.0 if (R <= dt if func == gl.LEQUAL else R >= dt) else 0.0)
    return total


@pytest.mark.parametrize("func", [gl.LEQUAL, gl.GEQUAL])
def test_linear_is_percentage_closer_filtering(func):
    rng = np.random.default_rng(14)
    depths = rng.uniform(0, 1, (4, 4)).tolist()
    t = depth_2d(depths, filt=gl.LINEAR)
    t.tex_parameter(gl.TEXTURE_COMPARE_MODE, gl.COMPARE_R_TO_TEXTURE)
    t.tex_parameter(gl.TEXTURE_COMPARE_FUNC, func)
    coords = rng.uniform(-0.1, 1.1, (300, 3)).astype(np.float32)
    got = t.sample(coords)[:, 0]
    assert same_bits(got, numba_sample(t, coords)[:, 0])
    for lane in range(coords.shape[0]):
        s, tt, r = (float(x) for x in coords[lane])
        assert got[lane] == pytest.approx(_pcf_reference(depths, 24, s, tt, r, func), abs=2e-7)
    assert 0 < np.count_nonzero((got > 0) & (got < 1))     # partial shadow exists


def test_a_depth_comparison_needs_the_r_coordinate():
    t = depth_2d(DEPTHS)
    t.tex_parameter(gl.TEXTURE_COMPARE_MODE, gl.COMPARE_R_TO_TEXTURE)
    with pytest.raises(ValueError, match="r coordinate"):
        t.sample(F([[0.5, 0.5]]))


# --- engine identity, hypothesis-style as the other sampler features ----------------------

FILTERS = [gl.NEAREST, gl.LINEAR, gl.NEAREST_MIPMAP_NEAREST, gl.LINEAR_MIPMAP_NEAREST,
           gl.NEAREST_MIPMAP_LINEAR, gl.LINEAR_MIPMAP_LINEAR]
WRAPS = [gl.REPEAT, gl.CLAMP, gl.CLAMP_TO_EDGE, gl.CLAMP_TO_BORDER, gl.MIRRORED_REPEAT]


def _hypothesis_case():
    from hypothesis import given, settings, strategies as st

    coord = st.floats(-2, 3, width=32) | st.sampled_from(
        [0.0, 1.0, -0.0, 0.5, 0.25, 1e-30, -1e30, float("nan"), float("inf"), float("-inf")])

    @settings(max_examples=60, deadline=None, derandomize=True)
    @given(target=st.sampled_from([gl.TEXTURE_1D, gl.TEXTURE_2D, gl.TEXTURE_RECTANGLE_NV]),
           ln=st.tuples(st.integers(0, 3), st.integers(0, 3)), border=st.integers(0, 1),
           fmt=st.sampled_from([gl.DEPTH_COMPONENT16, gl.DEPTH_COMPONENT24,
                                gl.DEPTH_COMPONENT32]),
           minf=st.sampled_from(FILTERS), magf=st.sampled_from([gl.NEAREST, gl.LINEAR]),
           wraps=st.tuples(st.sampled_from(WRAPS), st.sampled_from(WRAPS)),
           func=st.sampled_from([gl.LEQUAL, gl.GEQUAL]), weight_bits=st.sampled_from([None, 8]),
           seed=st.integers(0, 2**16),
           lanes=st.lists(st.tuples(coord, coord, coord, st.floats(-2, 4, width=32)),
                          min_size=1, max_size=24))
    def check(target, ln, border, fmt, minf, magf, wraps, func, weight_bits, seed, lanes):
        rng = np.random.default_rng(seed)
        t = Texture(target, weight_bits=weight_bits)
        rect = target == gl.TEXTURE_RECTANGLE_NV
        w, h = 2 ** ln[0], (1 if target == gl.TEXTURE_1D else 2 ** ln[1])
        if rect:
            w, h, border = w + 1, h + 2, 0
        levels = 1 if rect else max(w, h).bit_length()
        for lv in range(levels):
            lw, lh = max(w >> lv, 1), max(h >> lv, 1)
            bw, bh = lw + 2 * border, (lh + 2 * border if target != gl.TEXTURE_1D else 1)
            # quantized depths so that R often ties with a stored value
            data = (rng.integers(0, 9, bw * bh) / 8.0).astype(np.float32)
            if target == gl.TEXTURE_1D:
                t.tex_image_1d(target, lv, fmt, bw, border, gl.DEPTH_COMPONENT, gl.FLOAT, data)
            else:
                t.tex_image_2d(target, lv, fmt, bw, bh, border, gl.DEPTH_COMPONENT, gl.FLOAT,
                               data)
        if rect:
            minf = gl.LINEAR if minf != gl.NEAREST else gl.NEAREST
            wraps = tuple(x if x not in (gl.REPEAT, gl.MIRRORED_REPEAT) else gl.CLAMP
                          for x in wraps)
        for p, v in ((gl.TEXTURE_MIN_FILTER, minf), (gl.TEXTURE_MAG_FILTER, magf),
                     (gl.TEXTURE_WRAP_S, wraps[0]), (gl.TEXTURE_WRAP_T, wraps[1]),
                     (gl.TEXTURE_BORDER_COLOR, (rng.uniform(), 0, 0, 0)),
                     (gl.TEXTURE_COMPARE_MODE, gl.COMPARE_R_TO_TEXTURE),
                     (gl.TEXTURE_COMPARE_FUNC, func)):
            t.tex_parameter(p, v)
        assert t.is_complete() and t.compares
        c = np.float32([x[:3] for x in lanes])
        if rect:
            c[:, :2] *= F([w, h])
        lods = np.float32([x[3] for x in lanes])
        got = t.sample(c, lods)
        assert same_bits(got, numba_sample(t, c, lods))
        # every result is a weighted count of passes: in [0, 1], exactly 0 or 1 for NEAREST
        assert ((got >= 0) & (got <= 1)).all()
        if minf in (gl.NEAREST, gl.NEAREST_MIPMAP_NEAREST) and magf == gl.NEAREST:
            assert set(np.unique(got).tolist()) <= {0.0, 1.0}
        # and the compare-free lookups are Dt, in both engines
        raw = t.sample(c, lods, compare=False)
        assert same_bits(raw, numba_sample(without_compare(t), c, lods))

    return check


test_random_depth_lookups_numpy_numba_identical = _hypothesis_case()
