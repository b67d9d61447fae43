"""Fixed-function lighting (GL 1.4 section 2.13.1): the equation against a float64 evaluation
written here from the spec text, hand-worked cases, and the two engines bit for bit."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpuemu import gl
from gpuemu.pipeline import lighting as L

ENGINES = ("numpy", "numba")


# ------------------------------------------------------------------ float64 reference (spec)
def _unit(v):
    n = np.linalg.norm(v)
    return v / n if n > 0 else v * 0.0


def reference(li: L.LightingState, enabled, V, n, col=None, color_material=False):
    """cpri, csec (and back ones) of one vertex V (xyz, eye) with normal n, in float64,
    directly from equations 2.2-2.5."""
    res = {}
    faces = [("front", 1.0)] + ([("back", -1.0)] if li.two_side else [])
    track = set()
    if color_material:
        fs = {gl.FRONT: ["front"], gl.BACK: ["back"], gl.FRONT_AND_BACK: ["front", "back"]}[
            li.color_material_face]
        ps = {gl.AMBIENT: ["ambient"], gl.DIFFUSE: ["diffuse"], gl.SPECULAR: ["specular"],
              gl.EMISSION: ["emission"], gl.AMBIENT_AND_DIFFUSE: ["ambient", "diffuse"]}[
            li.color_material_mode]
        track = {(f, p) for f in fs for p in ps}
    for face, sign in faces:
        m = {p: (np.asarray(col, float) if (face, p) in track else li.material[face][p])
             for p in ("ambient", "diffuse", "specular", "emission")}
        nn = sign * np.asarray(n, float)
        pri = m["emission"][:3] + m["ambient"][:3] * li.model_ambient[:3]
        sec = np.zeros(3)
        for i in enabled:
            Lt = li.lights[i]
            P = Lt["position"]
            if P[3] != 0:
                d = P[:3] / P[3] - V
                vp = _unit(d)
                dist = np.linalg.norm(d)
                k0, k1, k2 = Lt["attenuation"]
                att = 1.0 / (k0 + k1 * dist + k2 * dist * dist)
            else:
                vp = _unit(P[:3])
                att = 1.0
            if Lt["spot_cutoff"] != 180.0:
                x = max(np.dot(-vp, _unit(Lt["spot_direction"])), 0.0)
                spot = x ** Lt["spot_exponent"] if x >= math.cos(math.radians(
                    Lt["spot_cutoff"])) else 0.0
            else:
                spot = 1.0
            ndvp = max(np.dot(nn, vp), 0.0)
            h = vp + (_unit(-V) if li.local_viewer else np.array([0.0, 0.0, 1.0]))
            ndh = max(np.dot(nn, _unit(h)), 0.0)
            f = 1.0 if ndvp != 0 else 0.0
            spec = f * ndh ** m_shin(li, face) * m["specular"][:3] * Lt["specular"][:3]
            base = m["ambient"][:3] * Lt["ambient"][:3] + ndvp * m["diffuse"][:3] * \
                Lt["diffuse"][:3]
            if li.color_control == gl.SEPARATE_SPECULAR_COLOR:
                pri = pri + att * spot * base
                sec = sec + att * spot * spec
            else:
                pri = pri + att * spot * (base + spec)
        res[face] = (np.r_[pri, m["diffuse"][3]], np.r_[sec, 1.0])
    return res


def m_shin(li, face):
    return li.material[face]["shininess"]


def run(li, enabled, V, n, col=None, color_material=False, engine="numpy"):
    V = np.atleast_2d(np.asarray(V, np.float32))
    eye = np.c_[V, np.ones(len(V), np.float32)]
    nn = np.atleast_2d(np.asarray(n, np.float32))
    c = np.ones((len(V), 4), np.float32) if col is None else \
        np.broadcast_to(np.asarray(col, np.float32), (len(V), 4))
    s = L.setup(li, list(enabled), color_material)
    return L.light_vertices(eye, nn, c, s, engine)


# ------------------------------------------------------------------ hand-worked cases
@pytest.mark.parametrize("engine", ENGINES)
def test_single_light_head_on(engine):
    # light 0 defaults: at infinity along +z, white diffuse and specular. Default material:
    # emission 0 + ambient 0.2 * scene 0.2 + diffuse 0.8 * (n.VP = 1) = 0.84, specular 0.
    li = L.LightingState()
    out = run(li, [0], [0, 0, 0], [0, 0, 1], engine=engine)
    np.testing.assert_allclose(out["COL0"][0], [0.84, 0.84, 0.84, 1.0], rtol=0, atol=1e-7)
    np.testing.assert_array_equal(out["COL1"][0], [0, 0, 0, 1])
    # specular (1,1,1), shininess 10: h = (0,0,1)+(0,0,1) -> n.h = 1 -> 1^10 = 1 exactly
    li.material["front"]["specular"] = np.array([0.5, 0.25, 1.0, 1.0])
    li.material["front"]["shininess"] = 10.0
    out = run(li, [0], [0, 0, 0], [0, 0, 1], engine=engine)
    np.testing.assert_allclose(out["COL0"][0], [1.34, 1.09, 1.84, 1.0], atol=1e-6)
    li.color_control = gl.SEPARATE_SPECULAR_COLOR
    out = run(li, [0], [0, 0, 0], [0, 0, 1], engine=engine)
    np.testing.assert_allclose(out["COL0"][0], [0.84, 0.84, 0.84, 1.0], atol=1e-7)
    np.testing.assert_allclose(out["COL1"][0], [0.5, 0.25, 1.0, 1.0], atol=1e-6)


@pytest.mark.parametrize("engine", ENGINES)
def test_light_behind_gives_ambient_only(engine):
    li = L.LightingState()
    li.material["front"]["specular"] = np.array([1.0, 1.0, 1.0, 1.0])
    out = run(li, [0], [0, 0, 0], [0, 0, -1], engine=engine)
    # n.VP = -1 -> 0, f = 0 kills the specular term even with shininess 0 (0^0 would be 1)
    np.testing.assert_allclose(out["COL0"][0], [0.04, 0.04, 0.04, 1.0], atol=1e-8)


@pytest.mark.parametrize("engine", ENGINES)
def test_attenuation(engine):
    # local light at (0, 0, 2), vertex at the origin: d = 2, att = 1 / (1 + 2 + 4) = 1/7
    li = L.LightingState()
    li.lights[0]["position"] = np.array([0.0, 0.0, 2.0, 1.0])
    li.lights[0]["attenuation"] = np.array([1.0, 1.0, 1.0])
    out = run(li, [0], [0, 0, 0], [0, 0, 1], engine=engine)
    np.testing.assert_allclose(out["COL0"][0, :3], 0.04 + 0.8 / 7.0, atol=1e-7)
    # a homogeneous position (0, 0, 4, 2) is the same point
    li.lights[0]["position"] = np.array([0.0, 0.0, 4.0, 2.0])
    out2 = run(li, [0], [0, 0, 0], [0, 0, 1], engine=engine)
    np.testing.assert_array_equal(out["COL0"], out2["COL0"])
    # a light at infinity is never attenuated (2.4)
    li.lights[0]["position"] = np.array([0.0, 0.0, 4.0, 0.0])
    out3 = run(li, [0], [0, 0, 0], [0, 0, 1], engine=engine)
    np.testing.assert_allclose(out3["COL0"][0, :3], 0.84, atol=1e-7)


@pytest.mark.parametrize("engine", ENGINES)
def test_spot_cutoff_edge(engine):
    # spot at (0, 0, 1) pointing down -z, cutoff 45 degrees, exponent 2; vertices on z = 0
    li = L.LightingState()
    li.lights[0]["position"] = np.array([0.0, 0.0, 1.0, 1.0])
    li.lights[0]["spot_direction"] = np.array([0.0, 0.0, -1.0])
    li.lights[0]["spot_cutoff"] = 45.0
    li.lights[0]["spot_exponent"] = 2.0
    xs = np.array([0.0, 0.9, 0.999, 1.001, 1.5])
    V = np.c_[xs, np.zeros(5), np.zeros(5)]
    out = run(li, [0], V, np.tile([0.0, 0.0, 1.0], (5, 1)), engine=engine)
    for k, x in enumerate(xs):
        r = math.hypot(x, 1.0)
        cosang = 1.0 / r                         # angle between PV and the spot direction
        spot = cosang ** 2 if cosang >= math.cos(math.radians(45)) else 0.0
        expect = 0.04 + spot * 0.8 * (1.0 / r)   # n.VP = 1/r
        assert abs(out["COL0"][k, 0] - expect) < 2e-6, (x, out["COL0"][k, 0], expect)
    # inside (x < 1) lit, outside (x > 1) ambient only
    assert out["COL0"][2, 0] > 0.3 and out["COL0"][3, 0] == np.float32(0.2) * np.float32(0.2)


@pytest.mark.parametrize("engine", ENGINES)
def test_two_sided_back_colour(engine):
    li = L.LightingState()
    li.two_side = True
    li.material["back"]["diffuse"] = np.array([0.0, 1.0, 0.0, 0.5])
    li.material["back"]["ambient"] = np.array([0.0, 0.0, 0.0, 1.0])
    out = run(li, [0], [0, 0, 0], [0, 0, -1], engine=engine)
    # front: normal away from the light -> ambient only; back: -n faces the light
    np.testing.assert_allclose(out["COL0"][0], [0.04, 0.04, 0.04, 1.0], atol=1e-8)
    np.testing.assert_allclose(out["BFC0"][0], [0.0, 1.0, 0.0, 0.5], atol=1e-7)
    np.testing.assert_array_equal(out["BFC1"][0], [0, 0, 0, 1])


@pytest.mark.parametrize("engine", ENGINES)
def test_local_viewer_half_vector(engine):
    # light at infinity along +x, vertex at (-1, 0.5, -1) (off the z axis: VPe is not +z)
    li = L.LightingState()
    li.local_viewer = True
    li.lights[0]["position"] = np.array([1.0, 0.0, 0.0, 0.0])
    li.material["front"]["specular"] = np.array([1.0, 1.0, 1.0, 1.0])
    li.material["front"]["shininess"] = 20.0
    V = np.array([-1.0, 0.5, -1.0])
    n = _unit(np.array([1.0, 0.3, 1.0]))
    ref = reference(li, [0], V, n)["front"][0]
    out = run(li, [0], V, n, engine=engine)
    np.testing.assert_allclose(out["COL0"][0], ref, atol=3e-6)
    li.local_viewer = False
    ref2 = reference(li, [0], V, n)["front"][0]
    assert abs(ref2[0] - ref[0]) > 1e-2             # the case distinguishes the two models
    np.testing.assert_allclose(run(li, [0], V, n, engine=engine)["COL0"][0], ref2, atol=3e-6)


def test_power():
    x = np.float32([0.0, 0.0, 1.0, 0.5, 0.25, 0.9, 1e-3])
    e = np.float32([0.0, 3.0, 128.0, 1.0, 0.5, 128.0, 2.0])
    got = L.power(x, e)
    expect = np.where((x == 0) & (e == 0), 1.0, x.astype(float) ** e.astype(float))
    # EXP/LOG approximations: |log2 error| < 1.7e-7 is scaled by e in the exponent
    for g, ex, ei in zip(got, expect, e):
        assert abs(g - ex) <= (1e-6 + 2e-7 * ei) * ex, (g, ex, ei)
    assert got[0] == 1.0 and got[1] == 0.0 and got[2] == 1.0 and got[3] == 0.5
    for xi, ei, g in zip(x, e, got):
        assert L.power_s(xi, ei) == g


# ------------------------------------------------------------------ random states
def random_state(rng, two_side, local, separate, n_lights, cm):
    li = L.LightingState()
    li.two_side, li.local_viewer = two_side, local
    li.color_control = gl.SEPARATE_SPECULAR_COLOR if separate else gl.SINGLE_COLOR
    li.model_ambient = rng.uniform(0, 0.5, 4)
    for f in ("front", "back"):
        for p in ("ambient", "diffuse", "specular", "emission"):
            li.material[f][p] = rng.uniform(0, 1, 4)
        li.material[f]["shininess"] = float(rng.choice([0.0, 1.0, 7.5, 64.0, 128.0]))
    for Lt in li.lights:
        for p in ("ambient", "diffuse", "specular"):
            Lt[p] = rng.uniform(0, 1, 4)
        if rng.random() < 0.5:
            Lt["position"] = np.r_[rng.uniform(-3, 3, 3), 0.0]
        else:
            Lt["position"] = np.r_[rng.uniform(-3, 3, 3), 1.0]
        Lt["attenuation"] = rng.uniform(0, 1, 3) + np.array([0.5, 0, 0])
        if rng.random() < 0.5:
            Lt["spot_cutoff"] = float(rng.uniform(5, 90))
            Lt["spot_exponent"] = float(rng.uniform(0, 128))
            Lt["spot_direction"] = rng.normal(size=3)
    li.color_material_face = [gl.FRONT, gl.BACK, gl.FRONT_AND_BACK][rng.integers(3)]
    li.color_material_mode = [gl.AMBIENT, gl.DIFFUSE, gl.SPECULAR, gl.EMISSION,
                              gl.AMBIENT_AND_DIFFUSE][rng.integers(5)]
    enabled = sorted(rng.choice(8, n_lights, replace=False).tolist())
    return li, enabled


@pytest.mark.parametrize("seed", range(6))
def test_random_against_float64_reference(seed):
    rng = np.random.default_rng(seed)
    li, enabled = random_state(rng, seed % 2 == 0, seed % 3 == 0, seed % 2 == 1, 1 + seed,
                               seed > 2)
    n = 40
    V = rng.uniform(-2, 2, (n, 3))
    N = np.array([_unit(v) for v in rng.normal(size=(n, 3))])
    col = rng.uniform(0, 1, (n, 4))
    out = run(li, enabled, V, N, col, seed > 2, engine="numpy")
    for i in range(n):
        # the reference reads the float32-rounded inputs the emulator gets
        ref = reference(li, enabled, V[i].astype(np.float32).astype(float),
                        N[i].astype(np.float32).astype(float),
                        col[i].astype(np.float32).astype(float), seed > 2)
        np.testing.assert_allclose(out["COL0"][i], ref["front"][0], atol=2e-5, rtol=2e-5)
        np.testing.assert_allclose(out["COL1"][i], ref["front"][1], atol=2e-5, rtol=2e-5)
        if li.two_side:
            np.testing.assert_allclose(out["BFC0"][i], ref["back"][0], atol=2e-5, rtol=2e-5)
            np.testing.assert_allclose(out["BFC1"][i], ref["back"][1], atol=2e-5, rtol=2e-5)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), two_side=st.booleans(), local=st.booleans(),
       separate=st.booleans(), n_lights=st.integers(0, 8), cm=st.booleans(),
       degenerate=st.booleans())
def test_engines_bit_identical(seed, two_side, local, separate, n_lights, cm, degenerate):
    rng = np.random.default_rng(seed)
    li, enabled = random_state(rng, two_side, local, separate, n_lights, cm)
    n = 33
    V = rng.uniform(-3, 3, (n, 3)).astype(np.float32)
    N = rng.normal(size=(n, 3)).astype(np.float32)
    if degenerate:
        # zero normals, vertices on a light, at the eye, unnormalised normals
        N[:5] = 0.0
        V[5:8] = 0.0
        for k, i in enumerate(enabled[:3]):
            p = li.lights[i]["position"]
            if p[3] != 0:
                V[8 + k] = (p[:3] / p[3]).astype(np.float32)
        N[12:] *= np.float32(7.0)
    col = rng.uniform(-0.5, 1.5, (n, 4)).astype(np.float32)
    a = run(li, enabled, V, N, col, cm, engine="numpy")
    b = run(li, enabled, V, N, col, cm, engine="numba")
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k].view(np.uint32), b[k].view(np.uint32), err_msg=k)


# ------------------------------------------------------------------ normal transformation
def test_normal_transformation_inverse_transpose():
    rng = np.random.default_rng(3)
    M = np.eye(4)
    M[:3, :3] = rng.normal(size=(3, 3)) + 2 * np.eye(3)
    M[:3, 3] = rng.normal(size=3)
    M32 = M.astype(np.float32)
    n = rng.normal(size=(20, 3))
    got = L.transform_normals(M32, n.astype(np.float32))
    # n' = n Mu^-1, i.e. the inverse transpose applied to a column normal
    expect = (np.linalg.inv(M32.astype(float)[:3, :3]).T @ n.astype(np.float32).T).T
    np.testing.assert_allclose(got, expect, rtol=1e-5, atol=1e-5)
    # transformed normals stay perpendicular to transformed tangent vectors
    t = np.cross(n, rng.normal(size=(20, 3)))
    tt = (M[:3, :3] @ t.T).T
    assert np.abs(np.einsum("ij,ij->i", got.astype(float), tt)).max() < 1e-3 * np.abs(
        got).max() * np.abs(tt).max()


def test_rescale_and_normalize():
    S = np.diag([3.0, 3.0, 3.0, 1.0]).astype(np.float32)   # uniform scale by 3
    n = np.float32([[0.6, 0.0, 0.8], [0.0, 1.0, 0.0]])
    plain = L.transform_normals(S, n)
    np.testing.assert_allclose(plain, n / 3.0, rtol=1e-6)
    # RESCALE: f = 1 / sqrt(m31^2 + m32^2 + m33^2) of M^-1 = 1 / (1/3) = 3 -> unit again
    np.testing.assert_allclose(L.transform_normals(S, n, rescale=True), n, rtol=1e-6)
    A = np.diag([1.0, 4.0, 2.0, 1.0]).astype(np.float32)     # non-uniform: rescale is not unit
    r = L.transform_normals(A, n, rescale=True)
    np.testing.assert_allclose(r, n * np.float32([1.0, 0.25, 0.5]) * 2.0, rtol=1e-6)
    u = L.transform_normals(A, n, normalize=True)
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0, rtol=1e-6)
    assert not np.any(np.isnan(L.transform_normals(A, np.zeros((2, 3), np.float32),
                                                    normalize=True)))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), rescale=st.booleans(), normalize=st.booleans())
def test_normal_engines_bit_identical(seed, rescale, normalize):
    rng = np.random.default_rng(seed)
    M = np.eye(4)
    M[:3, :] = rng.normal(size=(3, 4))
    n = rng.normal(size=(30, 4)).astype(np.float32)
    n[:4] = 0.0
    a = L.transform_normals(M.astype(np.float32), n, rescale=rescale, normalize=normalize,
                            engine="numpy")
    b = L.transform_normals(M.astype(np.float32), n, rescale=rescale, normalize=normalize,
                            engine="numba")
    np.testing.assert_array_equal(a.view(np.uint32), b.view(np.uint32))
