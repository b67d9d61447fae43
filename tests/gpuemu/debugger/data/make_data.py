"""Write the debugger's example inputs (run once; the outputs are committed).

    python tests/gpuemu/debugger/data/make_data.py

``cellproj_tet.npz``: the 12 (face, vertex) pairs of one tetrahedron with the attribute layout
of programs/weiler2002/README.md (planes stored with n_z >= 0); ``cellproj_params.json``: the
parameters of cellproj.vp for an orthographic view along -z (c[12] = (0, 0, 1)), D = 2;
``cellproj_parallel.json``: the same with the view direction in the plane of a face
(c[12] = that face's in-plane direction), which gives the slides' NaN;
``enter_cell.json`` / ``enter_cell_params.json``: one fragment of the ray caster's
programs/kraus2002/enter_cell.fp (a boundary face z = 0.5 of cell (3, 1), face 2) and its
program.env[6] (opacity threshold, BIG, eps, stuck flag); with no ray textures bound, the ray
direction reads (0, 0, 0, 1) and the face is parallel to it.
"""
from __future__ import annotations

import json
import pathlib

import numpy as np

HERE = pathlib.Path(__file__).parent
X = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.25, 0.25, 1.0]])
S = np.array([0.1, 0.9, 0.5, 0.3])


def faces(X):
    n = np.zeros((4, 3))
    a = np.zeros(4)
    for k in range(4):
        p = X[[j for j in range(4) if j != k]]
        nk = np.cross(p[1] - p[0], p[2] - p[0])
        nk /= np.linalg.norm(nk)
        if nk @ (X[k] - p[0]) > 0:
            nk = -nk
        n[k], a[k] = nk, nk @ p[0]
    return n, a


def main():
    n, a = faces(X)
    g = np.linalg.solve(X[1:] - X[0], S[1:] - S[0])
    scale = max(np.linalg.norm(X[i] - X[j]) for i in range(4) for j in range(i + 1, 4))
    opos, col0, tex0 = [], [], []
    for f in range(4):
        for idx, j in enumerate(k for k in range(4) if k != f):
            nj, aj = n[j], a[j]
            if nj[2] < 0:
                nj, aj = -nj, -aj
            opos.append([*X[j], aj])
            col0.append([*g, S[j]])
            tex0.append([nj[0], nj[1], idx, scale])
    np.savez(HERE / "cellproj_tet.npz", OPOS=np.array(opos, np.float32),
             COL0=np.array(col0, np.float32), TEX0=np.array(tex0, np.float32))

    def params(c12):
        return {"c[0]": [1, 0, 0, 0], "c[1]": [0, 1, 0, 0], "c[2]": [0, 0, 1, 0],
                "c[3]": [0, 0, 0, 1], "c[8]": [1000, 0.5, 0, 0], "c[11]": [-1, -1, 1, 0],
                "c[12]": [*c12, 0], "c[18]": [1, 0, 0, 0], "c[19]": [0, 1, 0, 0],
                "c[20]": [0, 0, 1, 0]}
    (HERE / "cellproj_params.json").write_text(json.dumps(params([0, 0, 1]), indent=1) + "\n")
    # Face 2 (opposite vertex 2) is the plane y = 0 with normal (0, -1, 0), stored as (0, 1, 0):
    # a view direction (1, 0, 0) lies in it, so n . c[12] = 0.
    (HERE / "cellproj_parallel.json").write_text(json.dumps(params([1, 0, 0]), indent=1) + "\n")
    enter_cell()


def enter_cell():
    (HERE / "enter_cell.json").write_text(json.dumps(
        {"position": [[10.5, 20.5, 0.5, 1]], "tex0": [[3, 1, 2, 1]], "tex1": [[0, 0, 1, 0.5]]},
        indent=1) + "\n")
    (HERE / "enter_cell_params.json").write_text(json.dumps(
        {"env[6]": [0.99, 1e30, 1e-4, -3]}, indent=1) + "\n")


if __name__ == "__main__":
    main()
