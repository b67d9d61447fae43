"""Line rasterization (GL 1.4 §3.4) against the diamond-exit rule evaluated here by brute force
in exact rational arithmetic, with the spec's perturbation (eps, eps^2) for a tiny eps."""
from __future__ import annotations

from fractions import Fraction as F

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hs

from gpuemu.pipeline.lines import line_parameter, rasterize_lines, stipple_counters, \
    stipple_mask

ENGINES = ["numpy", "numba"]
EPS = F(1, 2 ** 40)


def diamond_exit(a, b):
    """The fragments of segment a -> b by the spec's words: the perturbed segment meets
    R_f = {|x - xf| + |y - yf| < 1/2} and the perturbed end point is not in R_f. The distance
    |x - xf| + |y - yf| is convex and piecewise linear along the segment, so its minimum is at
    an end or where x = xf or y = yf."""
    ax, ay = F(a[0]) - EPS, F(a[1]) - EPS * EPS
    bx, by = F(b[0]) - EPS, F(b[1]) - EPS * EPS
    out = set()
    for i in range(int(min(ax, bx)) - 2, int(max(ax, bx)) + 3):
        for j in range(int(min(ay, by)) - 2, int(max(ay, by)) + 3):
            xf, yf = F(2 * i + 1, 2), F(2 * j + 1, 2)
            ts = [F(0), F(1)]
            if bx != ax:
                ts.append((xf - ax) / (bx - ax))
            if by != ay:
                ts.append((yf - ay) / (by - ay))
            m = min(abs(ax + t * (bx - ax) - xf) + abs(ay + t * (by - ay) - yf)
                    for t in ts if 0 <= t <= 1)
            if m < F(1, 2) and not abs(bx - xf) + abs(by - yf) < F(1, 2):
                out.add((i, j))
    return out


def run(a, b, engine, width=1):
    lf = rasterize_lines(np.array([[a[0], b[0]]], np.float32),
                         np.array([[a[1], b[1]]], np.float32), width, engine=engine)
    return lf, list(zip(lf.x.tolist(), lf.y.tolist()))


@pytest.mark.parametrize("engine", ENGINES)
def test_bresenham_half_open_on_pixel_centres(engine):
    # Endpoints on centres: Bresenham without the last fragment (§3.4.1).
    _, got = run((0.5, 0.5), (4.5, 0.5), engine)
    assert got == [(0, 0), (1, 0), (2, 0), (3, 0)]
    _, got = run((2.5, 4.5), (2.5, 0.5), engine)
    assert got == [(2, 4), (2, 3), (2, 2), (2, 1)]
    # Slope 1/2 from (0.5, 0.5): the crossing heights are 0.5, 1.0, 1.5, 2.0 at x = 0.5..3.5;
    # 1.0 and 2.0 lie on diamond corners, where eps^2 pushes the segment down but eps pushes
    # the crossing up by dy/dx eps: the tie goes up (dy > 0).
    _, got = run((0.5, 0.5), (4.5, 2.5), engine)
    assert got == [(0, 0), (1, 1), (2, 1), (3, 2)]


@pytest.mark.parametrize("engine", ENGINES)
def test_endpoint_on_diamond_corner(engine):
    # (0, 0.5) is the left corner of pixel 0's diamond; perturbed by -eps it lies inside
    # pixel -1's diamond, which the segment exits: -1 is produced. (3, 0.5) perturbed lies in
    # pixel 2's diamond: excluded.
    _, got = run((0.0, 0.5), (3.0, 0.5), engine)
    assert got == [(-1, 0), (0, 0), (1, 0)]
    # Reversed direction: starts in pixel 2's diamond (exits it), ends in pixel -1's.
    _, got = run((3.0, 0.5), (0.0, 0.5), engine)
    assert got == [(2, 0), (1, 0), (0, 0)]


@pytest.mark.parametrize("engine", ENGINES)
def test_random_segments_match_brute_force(engine):
    rng = np.random.default_rng(5)
    for _ in range(150):
        p = rng.integers(0, 28, 4) / 4.0          # quarter pixels: many ties
        lf, got = run(p[:2], p[2:], engine)
        assert len(got) == len(set(got))
        assert set(got) == diamond_exit(p[:2], p[2:]), p
        assert lf.count[0] == len(got)
        assert lf.k.tolist() == list(range(len(got)))


def test_engines_identical_on_many_segments():
    rng = np.random.default_rng(2)
    xw = rng.uniform(-5, 60, (300, 2)).astype(np.float32)
    yw = rng.uniform(-5, 60, (300, 2)).astype(np.float32)
    xw[:20, 1] = xw[:20, 0]                       # vertical and degenerate ones
    yw[10:20, 1] = yw[10:20, 0]
    for width in (1, 2, 3):
        a = rasterize_lines(xw, yw, width, engine="numpy")
        b = rasterize_lines(xw, yw, width, engine="numba")
        for f in ("x", "y", "seg", "k", "count"):
            assert np.array_equal(getattr(a, f), getattr(b, f)), (f, width)


@pytest.mark.parametrize("engine", ENGINES)
def test_wide_lines_offset_and_replicate(engine):
    # §3.4.2: width 3, x-major from (0.5, 2.5) to (3.5, 2.5): offset by -(3-1)/2 = -1 to
    # y = 1.5, columns x = 0..2 of rows 1..3.
    lf, got = run((0.5, 2.5), (3.5, 2.5), engine, width=3)
    assert got == [(x, y) for x in range(3) for y in (1, 2, 3)]
    assert lf.k.tolist() == [0, 0, 0, 1, 1, 1, 2, 2, 2]
    # width 2, y-major from (2.5, 0.5) up to (2.5, 3.5): offset x to 2.0 (a diamond corner,
    # eps pushes it left: column 1), rows of 2 fragments 1..2.
    _, got = run((2.5, 0.5), (2.5, 3.5), engine, width=2)
    assert set(got) == {(x, y) for y in range(3) for x in (1, 2)}
    assert set(got) == {(i, j) for (i0, j) in diamond_exit((2.0, 0.5), (2.0, 3.5))
                        for i in (i0, i0 + 1)}


def test_line_parameter():
    lf = rasterize_lines(np.array([[0.5, 4.5]], np.float32), np.array([[0.5, 2.5]], np.float32))
    t = line_parameter(lf)
    # t = (pr - pa).(pb - pa) / |pb - pa|^2 with pb - pa = (4, 2), |.|^2 = 20.
    want = [((x + 0.5 - 0.5) * 4 + (y + 0.5 - 0.5) * 2) / 20 for x, y in zip(lf.x, lf.y)]
    np.testing.assert_array_equal(t, want)


def test_stipple_counter_and_mask():
    # Two groups: segments 0, 1 (a strip) and 2 (new group).
    s0 = stipple_counters(np.array([3, 4, 5]), np.array([0, 0, 1]))
    assert s0.tolist() == [0, 3, 0]
    # pattern 0b0110 with repeat 2: b = floor(s / 2) mod 16.
    m = stipple_mask(np.arange(10), 2, 0b0110)
    assert m.tolist() == [False, False, True, True, True, True, False, False, False, False]


@settings(max_examples=60, deadline=None)
@given(hs.lists(hs.integers(-64, 64 * 20), min_size=4, max_size=4))
def test_sub_pixel_segments_match_brute_force(c):
    # Arbitrary 1/64-pixel coordinates (exact on the 8-bit grid): both engines.
    p = np.asarray(c, np.float64) / 64.0
    want = diamond_exit(p[:2], p[2:])
    for engine in ENGINES:
        _, got = run(p[:2], p[2:], engine)
        assert set(got) == want and len(got) == len(want)


def test_far_coordinates_are_refused():
    with pytest.raises(ValueError, match="2\\^30"):
        rasterize_lines(np.float32([[0, 5e6]]), np.float32([[0, 1]]))
