"""Non-antialiased points (GL 1.4 §3.3.1, Figure 3.2), expected pixel sets worked by hand."""
from __future__ import annotations

import numpy as np
import pytest

from gpuemu.pipeline.points import point_width, rasterize_points

ENGINES = ["numpy", "numba"]


def pixels(x, y, size, engine, window=(16, 16)):
    pf = rasterize_points(np.float32([x]), np.float32([y]), point_width([size], 64), window,
                          engine=engine)
    return set(zip(pf.x.tolist(), pf.y.tolist()))


def test_point_width_rounding():
    assert point_width([0.1, 0.5, 1.49, 1.5, 2.5, 100.0], 64).tolist() == [1, 1, 1, 2, 3, 64]


@pytest.mark.parametrize("engine", ENGINES)
def test_width_one_truncates(engine):
    assert pixels(3.99, 2.0, 1, engine) == {(3, 2)}
    assert pixels(4.0, 2.99, 1, engine) == {(4, 2)}


@pytest.mark.parametrize("engine", ENGINES)
def test_odd_width_centre(engine):
    # width 3: centre (floor(xw) + 1/2, floor(yw) + 1/2) = (5.5, 2.5): pixels 4..6 x 1..3.
    assert pixels(5.9, 2.1, 3, engine) == {(i, j) for i in (4, 5, 6) for j in (1, 2, 3)}


@pytest.mark.parametrize("engine", ENGINES)
def test_even_width_centre(engine):
    # width 2: centre (floor(xw + 1/2), floor(yw + 1/2)); at (5.4, 2.6) that is (5, 3): the
    # pixel centres within 1 of it are 4.5, 5.5 x 2.5, 3.5.
    assert pixels(5.4, 2.6, 2, engine) == {(4, 2), (5, 2), (4, 3), (5, 3)}
    # width 4 at (5.6, 2.4) -> centre (6, 2): pixels 4..7 x 0..3.
    assert pixels(5.6, 2.4, 4, engine) == {(i, j) for i in range(4, 8) for j in range(4)}


@pytest.mark.parametrize("engine", ENGINES)
def test_window_bounds(engine):
    assert pixels(0.2, 0.2, 3, engine) == {(0, 0), (0, 1), (1, 0), (1, 1)}


def test_engines_identical():
    rng = np.random.default_rng(3)
    x = rng.uniform(-4, 40, 200).astype(np.float32)
    y = rng.uniform(-4, 40, 200).astype(np.float32)
    w = rng.integers(1, 9, 200)
    a = rasterize_points(x, y, w, (32, 32), engine="numpy")
    b = rasterize_points(x, y, w, (32, 32), engine="numba")
    for f in ("x", "y", "point"):
        assert np.array_equal(getattr(a, f), getattr(b, f))
