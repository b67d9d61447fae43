"""Point and line clipping in clip space (GL 1.4 §2.11, §2.13.8)."""
from __future__ import annotations

import numpy as np

from gpuemu import gl
from gpuemu.pipeline.clip_lines import assemble_lines, clip_lines, clip_points


def test_assembly():
    a = assemble_lines(gl.LINES, 5)
    assert a.seg.tolist() == [[0, 1], [2, 3]] and a.group.tolist() == [0, 1]
    assert a.provoking.tolist() == [1, 3]                     # Table 2.9: vertex 2i
    s = assemble_lines(gl.LINE_STRIP, 4)
    assert s.seg.tolist() == [[0, 1], [1, 2], [2, 3]] and s.group.tolist() == [0, 0, 0]
    lp = assemble_lines(gl.LINE_LOOP, 3)
    assert lp.seg.tolist() == [[0, 1], [1, 2], [2, 0]]
    assert lp.provoking.tolist() == [1, 2, 0]                 # the closing one: vertex 1
    assert assemble_lines(gl.LINE_LOOP, 1).seg.shape == (0, 2)


def test_points_inside_or_discarded():
    clip = np.float32([[0, 0, 0, 1], [1, 0, 0, 1], [1.01, 0, 0, 1], [0, 0, -2, 1]])
    assert clip_points(clip).tolist() == [0, 1]


def test_line_clipped_from_inside_end_with_attributes():
    a = np.float32([[0.0, 0.0, 0.0, 1.0, 0.0]])       # x y z w, one attribute
    b = np.float32([[3.0, 0.0, 0.0, 1.0, 1.0]])
    keep, ca, cb, clipped = clip_lines(a, b)
    assert keep.tolist() == [True] and clipped.tolist() == [True]
    # x = w plane: d_in = 1, d_out = 1 - 3 = -2, t = 1/3: x = 1, attribute 1/3 (float32).
    t = np.float32(1) / np.float32(3)
    assert cb[0, 0] == np.float32(0 + t * 3) and cb[0, 4] == t
    assert np.array_equal(ca, a)
    # Wholly outside one plane: dropped; both ends inside: unchanged.
    keep, *_ = clip_lines(np.float32([[2, 0, 0, 1, 0], [0, 0, 0, 1, 0]]),
                          np.float32([[3, 0, 0, 1, 0], [0.5, 0.5, 0, 1, 0]]))
    assert keep.tolist() == [False, True]


def test_shared_vertex_is_bit_identical():
    # Two segments of a strip leaving through the same plane from their common inside end.
    p = np.float32([[0.3, 0.1, 0.2, 1.0], [5.0, 0.7, 0.1, 1.3], [4.0, -3.0, 0.3, 0.9]])
    _, a1, b1, _ = clip_lines(p[[0]], p[[1]])
    _, a2, b2, _ = clip_lines(p[[1]], p[[0]])
    assert np.array_equal(b1, a2) and np.array_equal(a1, b2)
