"""Texture coordinate generation (GL 1.4 section 2.10.4 with ARB_texture_cube_map's modes):
each function against its formula evaluated here in float64, and the command's errors."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpuemu import gl
from gpuemu.errors import GLError
from gpuemu.pipeline import texgen as T


def state(**modes):
    st = T.TexGenState()
    for c, mode in modes.items():
        k = "strq".index(c)
        st.enabled[k] = True
        st.mode[k] = mode
    return st


def test_initial_state():
    st = T.TexGenState()
    assert st.enabled == [False] * 4 and st.mode == [gl.EYE_LINEAR] * 4
    np.testing.assert_array_equal(st.object_plane, [[1, 0, 0, 0], [0, 1, 0, 0], [0] * 4, [0] * 4])
    np.testing.assert_array_equal(st.eye_plane, st.object_plane)


def test_object_linear_and_disabled_coordinates_kept():
    rng = np.random.default_rng(0)
    obj = rng.normal(size=(10, 4)).astype(np.float32)
    tc = rng.normal(size=(10, 4)).astype(np.float32)
    st = state(t=gl.OBJECT_LINEAR)
    p = np.array([0.5, -2.0, 0.25, 3.0])
    T.texgen_command(st, gl.T, gl.OBJECT_PLANE, p, np.eye(4, dtype=np.float32))
    out = T.generate(st, tc, obj, obj, None)
    np.testing.assert_allclose(out[:, 1], obj.astype(float) @ p, rtol=1e-6, atol=1e-6)
    np.testing.assert_array_equal(out[:, [0, 2, 3]], tc[:, [0, 2, 3]])


def test_eye_linear_plane_uses_inverse_modelview_at_specification():
    M = np.eye(4)
    M[:3, 3] = (1.0, 2.0, 0.0)          # translate(1, 2, 0)
    M[0, 0] = 2.0                       # and scale x by 2
    st = state(s=gl.EYE_LINEAR)
    T.texgen_command(st, gl.S, gl.EYE_PLANE, [1.0, 0.0, 0.0, 0.0], M.astype(np.float32))
    # p' = p M^-1: the plane x_o = 0 of object space, x_e = 2 x_o + 1 -> x_e/2 - 1/2
    np.testing.assert_allclose(T.get_texgen(st, gl.S, gl.EYE_PLANE), [0.5, 0.0, 0.0, -0.5])
    # so at the eye coordinates of object point x_o the generated s is x_o
    xo = np.float32([[0.0, 0, 0, 1], [1.5, 0, 0, 1], [-3.0, 1, 2, 1]])
    eye = (M.astype(np.float32) @ xo.T).T
    out = T.generate(st, np.zeros((3, 4), np.float32), xo, eye, None)
    np.testing.assert_allclose(out[:, 0], xo[:, 0], atol=1e-6)


def test_sphere_map_known_normals():
    # vertex straight ahead (u = (0, 0, -1)) with the normal facing the viewer: r = (0, 0, 1),
    # m = 2 sqrt(0 + 0 + 4) = 4, s = t = 1/2
    st = state(s=gl.SPHERE_MAP, t=gl.SPHERE_MAP)
    eye = np.float32([[0, 0, -1, 1], [0, 0, -5, 1]])
    a = math.radians(30)
    nf = np.float32([[0, 0, 1], [math.sin(a), 0, math.cos(a)]])
    out = T.generate(st, np.zeros((2, 4), np.float32), eye, eye, nf)
    np.testing.assert_allclose(out[0], [0.5, 0.5, 0, 0], atol=1e-7)
    # tilted by 30 degrees about y: r = u - 2 n (n.u) with u = (0, 0, -1), n.u = -cos a
    n = np.array([math.sin(a), 0, math.cos(a)])
    r = np.array([0, 0, -1.0]) + 2 * n * math.cos(a)
    m = 2 * math.sqrt(r[0] ** 2 + r[1] ** 2 + (r[2] + 1) ** 2)
    np.testing.assert_allclose(out[1, :2], [r[0] / m + 0.5, r[1] / m + 0.5], atol=1e-6)
    assert abs(out[1, 0] - (0.5 + 0.5 * math.sin(2 * a) / (2 * math.cos(a)))) < 1e-6


def test_reflection_and_normal_map():
    rng = np.random.default_rng(1)
    eye = np.c_[rng.normal(size=(8, 3)), np.ones(8)].astype(np.float32)
    nf = rng.normal(size=(8, 3))
    nf = (nf / np.linalg.norm(nf, axis=1)[:, None]).astype(np.float32)
    st = state(s=gl.REFLECTION_MAP, t=gl.REFLECTION_MAP, r=gl.REFLECTION_MAP)
    out = T.generate(st, np.zeros((8, 4), np.float32), eye, eye, nf)
    u = eye[:, :3].astype(float)
    u /= np.linalg.norm(u, axis=1)[:, None]
    n = nf.astype(float)
    r = u - 2 * n * np.einsum("ij,ij->i", n, u)[:, None]
    np.testing.assert_allclose(out[:, :3], r, atol=1e-6)
    st = state(s=gl.NORMAL_MAP, t=gl.NORMAL_MAP, r=gl.NORMAL_MAP)
    out = T.generate(st, np.ones((8, 4), np.float32), eye, eye, nf)
    np.testing.assert_array_equal(out[:, :3], nf)
    np.testing.assert_array_equal(out[:, 3], 1.0)


@pytest.mark.parametrize("coord,mode", [(gl.R, gl.SPHERE_MAP), (gl.Q, gl.SPHERE_MAP),
                                        (gl.Q, gl.REFLECTION_MAP), (gl.Q, gl.NORMAL_MAP),
                                        (gl.S, gl.LINEAR), (0x1234, gl.EYE_LINEAR)])
def test_invalid_enum(coord, mode):
    st = T.TexGenState()
    with pytest.raises(GLError) as e:
        T.texgen_command(st, coord, gl.TEXTURE_GEN_MODE, [mode], np.eye(4, dtype=np.float32))
    assert e.value.code == gl.INVALID_ENUM
    assert st.mode == [gl.EYE_LINEAR] * 4


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1),
       modes=st.lists(st.sampled_from(["off", "obj", "eye", "sph", "ref", "nrm"]),
                      min_size=4, max_size=4))
def test_engines_bit_identical(seed, modes):
    rng = np.random.default_rng(seed)
    n = 25
    obj = rng.normal(size=(n, 4)).astype(np.float32)
    eye = rng.normal(size=(n, 4)).astype(np.float32)
    eye[:3, :3] = 0.0                                  # vertex at the eye: u = 0
    nf = rng.normal(size=(n, 3)).astype(np.float32)
    nf[3:5] = 0.0
    eye[5, :3] = (0.0, 0.0, -2.0)                      # r = (0, 0, -1): m = 0
    nf[5] = (0.0, 0.0, 0.0)
    tc = rng.normal(size=(n, 4)).astype(np.float32)
    st_ = T.TexGenState()
    names = {"obj": gl.OBJECT_LINEAR, "eye": gl.EYE_LINEAR, "sph": gl.SPHERE_MAP,
             "ref": gl.REFLECTION_MAP, "nrm": gl.NORMAL_MAP}
    M = (np.eye(4) + 0.3 * rng.normal(size=(4, 4))).astype(np.float32)
    for c, m in enumerate(modes):
        coord = T.COORDS[c]
        T.texgen_command(st_, coord, gl.OBJECT_PLANE, rng.normal(size=4), M)
        T.texgen_command(st_, coord, gl.EYE_PLANE, rng.normal(size=4), M)
        if m == "off" or (m == "sph" and c >= 2) or (m in ("ref", "nrm") and c == 3):
            continue
        T.texgen_command(st_, coord, gl.TEXTURE_GEN_MODE, [names[m]], M)
        st_.enabled[c] = True
    a = T.generate(st_, tc, obj, eye, nf, "numpy")
    b = T.generate(st_, tc, obj, eye, nf, "numba")
    np.testing.assert_array_equal(a.view(np.uint32), b.view(np.uint32))
