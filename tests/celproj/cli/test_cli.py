import io
import re

import numpy as np

from celproj.cli import vertex_demo


def test_vertex_demo_prints_ray_parameters_that_match_float64():
    buf = io.StringIO()
    assert vertex_demo(out=buf, azimuth=30, elevation=20) == 0
    text = buf.getvalue()
    assert "engines bit-identical: yes" in text
    # The unit tetrahedron seen from azimuth 30, elevation 20 shows exactly its y = 0 face.
    assert "1 front faces of 4" in text
    az, el = np.radians(30), np.radians(20)
    towards = np.array([np.sin(az) * np.cos(el), -np.cos(az) * np.cos(el), np.sin(el)])
    r = -towards
    # Vertex (1, 0, 0) of the face y = 0: the opposite plane is x = 0 (normal (-1, 0, 0)),
    # reached along r after lambda = (a - n.p) / (n.r) = (0 - (-1)) / (-r_x).
    lam = 1.0 / (-r[0]) if -r[0] > 0 else 1000.0
    block = text.split("v = [1. 0. 0.]")[1]
    tex0 = re.search(r"o\[TEX0\] = \(([^)]*)\)", block).group(1).split()
    # printed with 6 decimals
    assert abs(float(tex0[1]) - lam) <= 5e-7 + 1e-6 * lam
    assert float(tex0[0]) == 0.0 and float(tex0[2]) == 0.0
    assert abs(float(tex0[3]) - np.sqrt(2.0)) <= 5e-7
