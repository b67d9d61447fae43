"""Texture lookups against GL 1.4 3.8.6-3.8.9, with hand-derived values and a float64 reference
written from the spec's equations (independent of the float32 implementation)."""

import math

import numpy as np
import pytest

from gpuemu import gl
from gpuemu.texture import CUBE_FACES, Texture

UB = gl.UNSIGNED_BYTE
F = np.float32


def tex1d(values, wrap=gl.CLAMP, filt=gl.NEAREST, border=0, border_color=(0, 0, 0, 0)):
    """1D LUMINANCE8 texture from ubytes (the border texels included when border = 1)."""
    t = Texture(gl.TEXTURE_1D)
    t.tex_image_1d(gl.TEXTURE_1D, 0, gl.LUMINANCE8, len(values), border, gl.LUMINANCE, UB,
                   np.uint8(values))
    t.tex_parameter(gl.TEXTURE_MIN_FILTER, filt)
    t.tex_parameter(gl.TEXTURE_MAG_FILTER, filt)
    t.tex_parameter(gl.TEXTURE_WRAP_S, wrap)
    t.tex_parameter(gl.TEXTURE_BORDER_COLOR, border_color)
    return t


def look1d(t, s):
    return t.sample(np.float32(s).reshape(-1, 1))[:, 0]


VALS = [10, 20, 30, 40]  # texel i holds (i + 1) * 10 / 255


def texel(i):
    return F(VALS[i] / 255)


# --- float64 reference from the spec --------------------------------------------------------

def ref_wrap(s, n, mode):
    """3.8.7 in s space, float64."""
    if mode == gl.REPEAT:
        return s - math.floor(s)
    if mode == gl.CLAMP:
        return min(max(s, 0.0), 1.0)
    if mode == gl.CLAMP_TO_EDGE:
        return min(max(s, 1 / (2 * n)), 1 - 1 / (2 * n))
    if mode == gl.CLAMP_TO_BORDER:
        return min(max(s, -1 / (2 * n)), 1 + 1 / (2 * n))
    fl = math.floor(s)
    m = s - fl if fl % 2 == 0 else 1 - (s - fl)
    return min(max(m, 1 / (2 * n)), 1 - 1 / (2 * n))


def ref_tau(img, bs, sizes, ijk, border):
    """Texel or border colour (3.8.8 last paragraph). img is (D', H', W', C) with borders."""
    dims = len(sizes)
    idx = []
    for a in range(dims):
        if ijk[a] < -bs or ijk[a] >= sizes[a] + bs:
            return np.asarray(border, np.float64)
        idx.append(ijk[a] + bs)
    while len(idx) < 3:
        idx.append(0)
    return img[idx[2], idx[1], idx[0]].astype(np.float64)


def ref_linear(img, bs, sizes, wraps, coords, border):
    """Equation 3.22 and its 1D/3D forms, float64."""
    lo, fr = [], []
    for a, n in enumerate(sizes):
        u = n * ref_wrap(coords[a], n, wraps[a])
        i0 = math.floor(u - 0.5)
        fr.append(u - 0.5 - i0)
        lo.append(i0)
    total = 0.0
    for corner in np.ndindex(*(2,) * len(sizes)):
        wgt = 1.0
        ijk = []
        for a, bit in enumerate(corner):
            n = sizes[a]
            i = lo[a] + bit
            if wraps[a] == gl.REPEAT:
                i %= n
            ijk.append(i)
            wgt *= fr[a] if bit else 1 - fr[a]
        total = total + wgt * ref_tau(img, bs, sizes, ijk, border)
    return total


def ref_nearest(img, bs, sizes, wraps, coords, border):
    ijk = []
    for a, n in enumerate(sizes):
        s = ref_wrap(coords[a], n, wraps[a])
        ijk.append(n - 1 if s == 1 else math.floor(n * s))
    return ref_tau(img, bs, sizes, ijk, border)


# --- texel selection, wrap modes ------------------------------------------------------------

class TestNearest:
    def test_texel_centres(self):
        t = tex1d(VALS)
        assert look1d(t, [0.125, 0.375, 0.625, 0.875]).tolist() == [texel(i) for i in range(4)]

    def test_boundaries_floor(self):
        t = tex1d(VALS)
        # u = 4 s: 0.25 -> u = 1 -> i = 1; just below -> 0
        assert look1d(t, [0.25, np.nextafter(F(0.25), F(0))]).tolist() == [texel(1), texel(0)]

    def test_s_one_gives_last_texel(self):
        for wrap in (gl.CLAMP, gl.CLAMP_TO_BORDER):
            assert look1d(tex1d(VALS, wrap), [1.0]).tolist() == [texel(3)]

    @pytest.mark.parametrize("wrap,s,expect", [
        # REPEAT: frac(s)
        (gl.REPEAT, 1.375, 1), (gl.REPEAT, -0.125, 3), (gl.REPEAT, 2.0, 0), (gl.REPEAT, -3.9, 0),
        # CLAMP: [0, 1]
        (gl.CLAMP, -5.0, 0), (gl.CLAMP, 5.0, 3),
        # CLAMP_TO_EDGE: [1/8, 7/8]
        (gl.CLAMP_TO_EDGE, -5.0, 0), (gl.CLAMP_TO_EDGE, 1.0, 3),
        # CLAMP_TO_BORDER: [-1/8, 9/8] -> border colour outside
        (gl.CLAMP_TO_BORDER, -0.01, -1), (gl.CLAMP_TO_BORDER, 1.01, -1),
        (gl.CLAMP_TO_BORDER, 0.0, 0),
        # MIRRORED_REPEAT: floor 1 odd -> 1 - frac; floor -1 odd; floor 2 even
        (gl.MIRRORED_REPEAT, 1.125, 3), (gl.MIRRORED_REPEAT, -0.375, 1),
        (gl.MIRRORED_REPEAT, 2.375, 1), (gl.MIRRORED_REPEAT, 1.0, 3),
    ])
    def test_wrap_modes(self, wrap, s, expect):
        t = tex1d(VALS, wrap, border_color=(0.6, 0.2, 0.2, 1))
        want = F(0.6) if expect == -1 else texel(expect)
        assert look1d(t, [s]).tolist() == [want]

    def test_border_texels_used_by_clamp_to_border(self):
        # 4 + 2 border texels: border texel i = -1 holds 5, i = 4 holds 250
        t = tex1d([5] + VALS + [250], gl.CLAMP_TO_BORDER, border=1, border_color=(1, 1, 1, 1))
        assert look1d(t, [-0.1, 1.1]).tolist() == [F(5 / 255), F(250 / 255)]


class TestLinear:
    def test_clamp_to_edge_never_reaches_border(self):
        t = tex1d(VALS, gl.CLAMP_TO_EDGE, gl.LINEAR, border_color=(1, 1, 1, 1))
        assert look1d(t, [0.0, -3.0, 1.0, 4.0]).tolist() == [texel(0), texel(0),
                                                             texel(3), texel(3)]

    def test_clamp_blends_border_colour(self):
        # CLAMP: s = 0 -> u = 0, i0 = -1 (border), alpha = 1/2 (FAITHFULNESS 78)
        t = tex1d(VALS, gl.CLAMP, gl.LINEAR, border_color=(0.8, 0, 0, 0))
        got = look1d(t, [0.0, 1.0, -2.0])
        assert got == pytest.approx([0.5 * 0.8 + 0.5 * 10 / 255, 0.5 * 40 / 255 + 0.5 * 0.8,
                                     0.5 * 0.8 + 0.5 * 10 / 255], abs=1e-7)

    def test_clamp_blends_border_texels(self):
        t = tex1d([200] + VALS + [100], gl.CLAMP, gl.LINEAR, border=1,
                  border_color=(1, 1, 1, 1))
        got = look1d(t, [0.0, 1.0])
        assert got == pytest.approx([0.5 * (200 + 10) / 255, 0.5 * (40 + 100) / 255], abs=1e-7)

    def test_repeat_wraps_neighbours(self):
        t = tex1d(VALS, gl.REPEAT, gl.LINEAR)
        # s = 0: u - 1/2 = -1/2 -> i0 = -1 mod 4 = 3, i1 = 0, alpha = 1/2
        assert look1d(t, [0.0]) == pytest.approx([0.5 * (40 + 10) / 255], abs=1e-7)

    def test_weights(self):
        t = tex1d(VALS, gl.CLAMP_TO_EDGE, gl.LINEAR)
        s = F(0.3)
        u = 4 * np.float64(s)
        a = u - 0.5 - math.floor(u - 0.5)  # u = 1.2: i0 = 0, i1 = 1, alpha = 0.7
        assert look1d(t, [s]) == pytest.approx([(1 - a) * 10 / 255 + a * 20 / 255], abs=1e-7)

    @pytest.mark.parametrize("wrap", [gl.REPEAT, gl.CLAMP, gl.CLAMP_TO_EDGE,
                                      gl.CLAMP_TO_BORDER, gl.MIRRORED_REPEAT])
    @pytest.mark.parametrize("border", [0, 1])
    def test_bilinear_against_reference(self, wrap, border):
        rng = np.random.default_rng(7)
        w, h = 8, 4
        data = rng.integers(0, 256, size=(h + 2 * border, w + 2 * border, 4), dtype=np.uint8)
        t = Texture(gl.TEXTURE_2D)
        t.tex_image_2d(gl.TEXTURE_2D, 0, gl.RGBA8, w + 2 * border, h + 2 * border, border,
                       gl.RGBA, UB, data)
        for p, v in ((gl.TEXTURE_MIN_FILTER, gl.LINEAR), (gl.TEXTURE_WRAP_S, wrap),
                     (gl.TEXTURE_WRAP_T, wrap), (gl.TEXTURE_BORDER_COLOR, (0.1, 0.9, 0.4, 0.7))):
            t.tex_parameter(p, v)
        coords = rng.uniform(-1.5, 2.5, size=(300, 2)).astype(np.float32)
        coords[:8] = [[0, 0], [1, 1], [0, 1], [1, 0], [-1 / 16, 0.5], [17 / 16, 0.5],
                      [0.5, -1 / 8], [0.5, 9 / 8]]
        got = t.sample(coords)
        img = t.image(0).texels
        for lane in range(coords.shape[0]):
            want = ref_linear(img, border, (w, h), (wrap, wrap), coords[lane].astype(np.float64),
                              t.border_values)
            assert got[lane] == pytest.approx(want, abs=2e-6), coords[lane]
        t.tex_parameter(gl.TEXTURE_MAG_FILTER, gl.NEAREST)  # lod None: magnification
        near = t.sample(coords)
        for lane in range(coords.shape[0]):
            want = ref_nearest(img, border, (w, h), (wrap, wrap),
                               coords[lane].astype(np.float64), t.border_values)
            assert np.array_equal(near[lane], want.astype(np.float32)), coords[lane]

    def test_trilinear_against_reference(self):
        rng = np.random.default_rng(3)
        w, h, d = 4, 2, 8
        data = rng.integers(0, 256, size=(d, h, w, 2), dtype=np.uint8)
        t = Texture(gl.TEXTURE_3D)
        t.tex_image_3d(gl.TEXTURE_3D, 0, gl.LUMINANCE8_ALPHA8, w, h, d, 0, gl.LUMINANCE_ALPHA,
                       UB, data)
        wraps = (gl.REPEAT, gl.CLAMP, gl.MIRRORED_REPEAT)
        for p, v in ((gl.TEXTURE_MIN_FILTER, gl.LINEAR), (gl.TEXTURE_WRAP_S, wraps[0]),
                     (gl.TEXTURE_WRAP_T, wraps[1]), (gl.TEXTURE_WRAP_R, wraps[2]),
                     (gl.TEXTURE_BORDER_COLOR, (0.25, 0, 0, 0.75))):
            t.tex_parameter(p, v)
        coords = rng.uniform(-1, 2, size=(200, 3)).astype(np.float32)
        got = t.sample(coords)
        assert got.shape == (200, 2)
        img = t.image(0).texels
        for lane in range(coords.shape[0]):
            want = ref_linear(img, 0, (w, h, d), wraps, coords[lane].astype(np.float64),
                              [0.25, 0.75])
            assert got[lane] == pytest.approx(want, abs=2e-6)

    def test_weight_quantization(self):
        t = tex1d([0, 255], gl.CLAMP_TO_EDGE, gl.LINEAR)
        s = F(0.4)  # u = 0.8, alpha = 0.3 (in float32)
        exact = look1d(t, [s])[0]
        alpha = F(F(0.8) - F(0.5))
        assert exact == alpha
        t.weight_bits = 8
        assert look1d(t, [s]).tolist() == [77 / 256]  # round(0.3 * 256) = 77


# --- level of detail ------------------------------------------------------------------------

def mip2d(min_filter, mag_filter=gl.NEAREST, size=8, base=0):
    """Level l of a size x size chain is constant (l + 1) * 20 / 255 (LUMINANCE8)."""
    t = Texture(gl.TEXTURE_2D)
    lv, n = 0, size
    while n >= 1:
        t.tex_image_2d(gl.TEXTURE_2D, lv, gl.LUMINANCE8, n, n, 0, gl.LUMINANCE, UB,
                       np.full(n * n, (lv + 1) * 20, np.uint8))
        lv, n = lv + 1, n // 2
    t.tex_parameter(gl.TEXTURE_MIN_FILTER, min_filter)
    t.tex_parameter(gl.TEXTURE_MAG_FILTER, mag_filter)
    t.tex_parameter(gl.TEXTURE_BASE_LEVEL, base)
    return t


def level_value(lv):
    return (lv + 1) * 20 / 255


def at_lods(t, lods):
    n = len(lods)
    return t.sample(np.full((n, 2), 0.3, np.float32), np.float32(lods))[:, 0]


class TestMipmaps:
    @pytest.mark.parametrize("lam,level", [
        (0.25, 0), (0.5, 0), (0.51, 1), (1.5, 1), (1.51, 2), (2.6, 3), (3.49, 3), (10.0, 3),
    ])
    def test_nearest_level_selection(self, lam, level):
        # eq. 3.23 with levelbase 0, q = 3: d = ceil(lambda + 1/2) - 1 for lambda > 1/2
        t = mip2d(gl.NEAREST_MIPMAP_NEAREST)
        assert at_lods(t, [lam]).tolist() == [F(level_value(level))]

    def test_nearest_level_selection_with_levelbase(self):
        t = mip2d(gl.LINEAR_MIPMAP_NEAREST, base=1)  # q = 3
        # d = ceil(1 + 0.6 + 1/2) - 1 = 2; lambda <= 1/2 -> levelbase; 1 + 2.6 > q + 1/2 -> q
        assert at_lods(t, [0.6, 0.4, 2.6]) == pytest.approx(
            [level_value(2), level_value(1), level_value(3)], abs=1e-7)

    def test_linear_between_levels(self):
        t = mip2d(gl.NEAREST_MIPMAP_LINEAR)
        got = at_lods(t, [1.25, 2.0, 3.0, 7.0])
        assert got == pytest.approx([0.75 * level_value(1) + 0.25 * level_value(2),
                                     level_value(2), level_value(3), level_value(3)], abs=1e-7)

    def test_linear_between_levels_with_levelbase(self):
        t = mip2d(gl.LINEAR_MIPMAP_LINEAR, base=1)
        # d1 = floor(1 + 0.25) = 1, d2 = 2, weight frac(0.25)
        got = at_lods(t, [0.25, 1.75, 2.5])
        assert got == pytest.approx([0.75 * level_value(1) + 0.25 * level_value(2),
                                     0.25 * level_value(2) + 0.75 * level_value(3),
                                     level_value(3)], abs=1e-7)

    def test_magnification_uses_levelbase(self):
        t = mip2d(gl.LINEAR_MIPMAP_LINEAR, base=2)
        assert at_lods(t, [-3.0, 0.0]).tolist() == [F(level_value(2))] * 2
        assert t.sample(np.zeros((1, 2), np.float32)).tolist() == [[F(level_value(2))]]

    def test_lod_clamp(self):
        t = mip2d(gl.NEAREST_MIPMAP_NEAREST)
        t.tex_parameter(gl.TEXTURE_MAX_LOD, 1.0)
        t.tex_parameter(gl.TEXTURE_MIN_LOD, 0.75)
        # 5 -> 1 -> d = ceil(1.5) - 1 = 1; -2 -> 0.75 (minified, c = 0) -> d = 1
        assert at_lods(t, [5.0, -2.0]).tolist() == [F(level_value(1))] * 2

    def test_switch_over_point(self):
        """c = 1/2 when MAG is LINEAR and MIN is NEAREST_MIPMAP_*, else 0 (3.8.9)."""
        t = Texture(gl.TEXTURE_1D)
        t.tex_image_1d(gl.TEXTURE_1D, 0, gl.LUMINANCE8, 2, 0, gl.LUMINANCE, UB, np.uint8([0, 255]))
        t.tex_image_1d(gl.TEXTURE_1D, 1, gl.LUMINANCE8, 1, 0, gl.LUMINANCE, UB, np.uint8([0]))
        t.tex_parameter(gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE)
        s = np.float32([[0.375]])  # u = 0.75: NEAREST -> texel 0; LINEAR -> alpha 1/4
        t.tex_parameter(gl.TEXTURE_MIN_FILTER, gl.NEAREST_MIPMAP_NEAREST)
        assert t.switch_over_c == 0.5
        # lambda = 0.4 and 0.5 <= c: magnified, LINEAR on level 0
        assert t.sample(s, np.float32([0.4])).tolist() == [[0.25]]
        assert t.sample(s, np.float32([0.5])).tolist() == [[0.25]]
        # lambda = 0.6 > c: minified, d = ceil(1.1) - 1 = 1
        assert t.sample(s, np.float32([0.6])).tolist() == [[0.0]]
        t.tex_parameter(gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_NEAREST)
        assert t.switch_over_c == 0.0
        t.tex_parameter(gl.TEXTURE_MIN_FILTER, gl.NEAREST_MIPMAP_LINEAR)
        t.tex_parameter(gl.TEXTURE_MAG_FILTER, gl.NEAREST)
        assert t.switch_over_c == 0.0
        # lambda = 0.4 > c = 0: minified NEAREST blend 0.6 * level 0 + 0.4 * level 1 = 0
        assert t.sample(s, np.float32([0.4])).tolist() == [[0.0]]

    def test_nan_lod_is_zero(self):
        t = mip2d(gl.NEAREST_MIPMAP_NEAREST)
        assert at_lods(t, [np.nan]).tolist() == [F(level_value(0))]


# --- cube maps, rectangles ------------------------------------------------------------------

# table 3.20 retyped: face -> (sc, tc, ma) as functions of (rx, ry, rz)
TABLE_3_20 = {
    0: lambda x, y, z: (-z, -y, x), 1: lambda x, y, z: (z, -y, x),
    2: lambda x, y, z: (x, z, y), 3: lambda x, y, z: (x, -z, y),
    4: lambda x, y, z: (x, -y, z), 5: lambda x, y, z: (-x, -y, z),
}


def cube_texture(n=4):
    """Face f texel (i, j) holds luminance (f * 16 + j * 4 + i + 1) / 255."""
    t = Texture(gl.TEXTURE_CUBE_MAP)
    for f, target in enumerate(CUBE_FACES):
        vals = np.array([[f * 16 + j * 4 + i + 1 for i in range(n)] for j in range(n)], np.uint8)
        t.tex_image_2d(target, 0, gl.LUMINANCE8, n, n, 0, gl.LUMINANCE, UB, vals)
    t.tex_parameter(gl.TEXTURE_MIN_FILTER, gl.NEAREST)
    t.tex_parameter(gl.TEXTURE_MAG_FILTER, gl.NEAREST)
    t.tex_parameter(gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE)
    t.tex_parameter(gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE)
    return t


class TestCube:
    @pytest.mark.parametrize("r,face", [
        ((1.0, 0.3, -0.6), 0), ((-2.0, 0.3, 0.6), 1), ((0.1, 1.0, -0.7), 2),
        ((0.9, -1.0, 0.2), 3), ((0.3, -0.3, 5.0), 4), ((-0.5, 0.2, -0.8), 5),
    ])
    def test_face_and_coordinates(self, r, face):
        t = cube_texture()
        sc, tc, ma = TABLE_3_20[face](*r)
        s, tt = 0.5 * (sc / abs(ma) + 1), 0.5 * (tc / abs(ma) + 1)
        i, j = min(int(4 * s), 3), min(int(4 * tt), 3)
        got = t.sample(np.float32([r]))
        assert got.tolist() == [[F((face * 16 + j * 4 + i + 1) / 255)]]

    def test_ties_prefer_x_then_y(self):
        t = cube_texture()
        got = t.sample(np.float32([[1, 1, 0], [0, -1, 1], [-1, 1, 1]]))[:, 0] * 255
        faces = [int((v - 1) // 16) for v in np.rint(got)]
        assert faces == [0, 3, 1]

    def test_faces_use_own_levels_linear(self):
        t = cube_texture()
        t.tex_parameter(gl.TEXTURE_MAG_FILTER, gl.LINEAR)
        # +Z face centre: s = t = 1/2, u = v = 2 -> mean of texels (1,1), (2,1), (1,2), (2,2)
        got = t.sample(np.float32([[0, 0, 1]]))
        want = (4 * 64 + (5 + 6 + 9 + 10) + 4) / 4 / 255  # face 4: 64 + j*4 + i + 1
        assert got[0, 0] == pytest.approx(want, abs=1e-7)


class TestRectangle:
    def rect(self, filt=gl.NEAREST, wrap=gl.CLAMP_TO_EDGE):
        t = Texture(gl.TEXTURE_RECTANGLE_NV)
        vals = np.array([[10, 20, 30], [40, 50, 60]], np.uint8)  # 3 wide, 2 high
        t.tex_image_2d(gl.TEXTURE_RECTANGLE_NV, 0, gl.INTENSITY8, 3, 2, 0, gl.LUMINANCE, UB,
                       vals)
        for p, v in ((gl.TEXTURE_MIN_FILTER, filt), (gl.TEXTURE_MAG_FILTER, filt),
                     (gl.TEXTURE_WRAP_S, wrap), (gl.TEXTURE_WRAP_T, wrap),
                     (gl.TEXTURE_BORDER_COLOR, (1, 1, 1, 1))):
            t.tex_parameter(p, v)
        return t

    def test_unnormalised_nearest(self):
        t = self.rect()
        got = t.sample(np.float32([[2.5, 1.5], [0.2, 0.9], [7, -3]]))[:, 0]
        assert got.tolist() == [F(60 / 255), F(10 / 255), F(30 / 255)]

    def test_clamp_s_equal_width(self):
        t = self.rect(wrap=gl.CLAMP)
        assert t.sample(np.float32([[3.0, 2.0]])).tolist() == [[F(60 / 255)]]

    def test_linear(self):
        t = self.rect(gl.LINEAR)
        got = t.sample(np.float32([[1.0, 0.5], [0.0, 0.0]]))[:, 0]
        assert got == pytest.approx([15 / 255, 10 / 255], abs=1e-7)
        t = self.rect(gl.LINEAR, gl.CLAMP_TO_BORDER)
        # s clamped to -0.5: i0 = -1 (border 1.0), alpha = 0 -> border
        assert t.sample(np.float32([[-4.0, 0.5]])).tolist() == [[1.0]]


class TestSpecialValues:
    def test_nan_coordinate_is_zero(self):
        t = tex1d(VALS, gl.CLAMP_TO_EDGE)
        assert look1d(t, [np.nan]).tolist() == look1d(t, [0.0]).tolist()

    def test_infinite_coordinates(self):
        t = tex1d(VALS, gl.REPEAT)
        assert look1d(t, [np.inf, -np.inf]).tolist() == [texel(0)] * 2
        t = tex1d(VALS, gl.CLAMP)
        assert look1d(t, [np.inf, -np.inf]).tolist() == [texel(3), texel(0)]

    def test_float_texture_exact(self):
        t = Texture(gl.TEXTURE_2D)
        data = np.float32([[1e6, -2.5], [np.pi, 1 / 3]]).reshape(2, 2, 1)
        t.tex_image_2d(gl.TEXTURE_2D, 0, gl.LUMINANCE_FLOAT32_ATI, 2, 2, 0, gl.LUMINANCE,
                       gl.FLOAT, data)
        t.tex_parameter(gl.TEXTURE_MIN_FILTER, gl.NEAREST)
        t.tex_parameter(gl.TEXTURE_MAG_FILTER, gl.NEAREST)
        got = t.sample(np.float32([[0.25, 0.25], [0.75, 0.25], [0.25, 0.75], [0.75, 0.75]]))
        assert np.array_equal(got[:, 0], data.reshape(-1))

    def test_hilo_returns_two_components(self):
        t = Texture(gl.TEXTURE_2D)
        t.tex_image_2d(gl.TEXTURE_2D, 0, gl.SIGNED_HILO16_NV, 1, 1, 0, gl.HILO_NV, gl.SHORT,
                       np.int16([-16384, 16384]))
        t.tex_parameter(gl.TEXTURE_MIN_FILTER, gl.LINEAR)
        assert t.base_format == "HILO"
        assert t.sample(np.float32([[0.5, 0.5]])).tolist() == [[-0.5, 0.5]]

    def test_coordinate_shape_checked(self):
        t = cube_texture()
        with pytest.raises(ValueError, match="shape"):
            t.sample(np.zeros((3, 2), np.float32))
