"""ARB_fragment_program ``state.*`` bindings (3.11.4.1, Tables X.2.2-X.2.7) fed from the
context's current GL state at draw time: every family set through the GL entry points and read
back through a draw.

Each probe is a one-pixel draw of ``MAD result.color, p, 1/16, 1/2`` for the bound parameter
p: the colour buffer (float32) gives back ``p / 16 + 1/2`` (the multiplication by 1/16 is
exact, the addition rounds to 2^-25), so p is recovered to 1e-6 for |p| < 8. Expected values
are the spec's definitions evaluated here in float64.
"""
from __future__ import annotations

import numpy as np
import pytest

from gpuemu import Context, gl

TOL = 1e-6


def make_ctx():
    return Context(1, 1, color="float32", depth=False, engine="numpy")


def load(ctx, text):
    pid = int(ctx.GenProgramsARB(1)[0])
    ctx.BindProgramARB(gl.FRAGMENT_PROGRAM_ARB, pid)
    ctx.ProgramStringARB(gl.FRAGMENT_PROGRAM_ARB, gl.PROGRAM_FORMAT_ASCII_ARB, len(text), text)
    assert ctx.GetError() == gl.NO_ERROR, ctx.GetString(gl.PROGRAM_ERROR_STRING_ARB)
    ctx.Enable(gl.FRAGMENT_PROGRAM_ARB)
    return pid


def draw(ctx) -> np.ndarray:
    """A quad over the window whatever the modelview and projection are (positions are the
    clip-space corners taken back through the inverse of P M); the pixel's value p."""
    m = ctx.matrices
    pm = m.projection.top.astype(np.float64) @ m.modelview.top.astype(np.float64)
    corners = np.array([[-2, -2, 0, 1], [2, -2, 0, 1], [2, 2, 0, 1], [-2, 2, 0, 1]], np.float64)
    ctx.draw(gl.QUADS, (corners @ np.linalg.inv(pm).T).astype(np.float32))
    assert ctx.GetError() == gl.NO_ERROR
    px = ctx.ReadPixels(0, 0, 1, 1, gl.RGBA, gl.FLOAT)[0, 0].astype(np.float64)
    return (px - 0.5) * 16.0


def probe(ctx, binding: str, *, array: str | None = None) -> np.ndarray:
    """p = ``binding`` (or element ``array`` of ``PARAM a[] = { binding };``) at a draw."""
    if array is None:
        text = f"!!ARBfp1.0\nPARAM p = {binding};\nMAD result.color, p, 0.0625, 0.5;\nEND\n"
    else:
        text = (f"!!ARBfp1.0\nPARAM a[] = {{ {binding} }};\n"
                f"MAD result.color, a[{array}], 0.0625, 0.5;\nEND\n")
    load(ctx, text)
    return draw(ctx)


def check(ctx, binding, expected, **kw):
    got = probe(ctx, binding, **kw)
    np.testing.assert_allclose(got, np.asarray(expected, np.float64), rtol=0, atol=TOL,
                               err_msg=binding)


def gl_matrix(m) -> np.ndarray:
    """Column-major values for LoadMatrixf of the row-major matrix m."""
    return np.asarray(m, np.float64).T.ravel()


# ------------------------------------------------------------------ Table X.2.2
def test_material_bindings_follow_materialfv():
    ctx = make_ctx()
    # initial state (Table 6.9): ambient 0.2, diffuse 0.8, specular/emission 0, shininess 0
    check(ctx, "state.material.ambient", [0.2, 0.2, 0.2, 1.0])
    check(ctx, "state.material.back.diffuse", [0.8, 0.8, 0.8, 1.0])
    check(ctx, "state.material.shininess", [0.0, 0.0, 0.0, 1.0])
    ctx.Materialfv(gl.FRONT, gl.AMBIENT, (0.25, 0.5, 0.75, 0.5))
    ctx.Materialfv(gl.BACK, gl.DIFFUSE, (1.5, -0.5, 0.125, 0.25))
    ctx.Materialfv(gl.FRONT_AND_BACK, gl.SPECULAR, (0.1, 0.2, 0.3, 0.4))
    ctx.Materialfv(gl.FRONT, gl.EMISSION, (0.0, 0.5, 1.0, 0.75))
    ctx.Materialf(gl.BACK, gl.SHININESS, 5.5)
    assert ctx.GetError() == gl.NO_ERROR
    check(ctx, "state.material.ambient", [0.25, 0.5, 0.75, 0.5])        # no face: front
    check(ctx, "state.material.front.ambient", [0.25, 0.5, 0.75, 0.5])
    check(ctx, "state.material.back.ambient", [0.2, 0.2, 0.2, 1.0])     # unchanged
    check(ctx, "state.material.back.diffuse", [1.5, -0.5, 0.125, 0.25])
    check(ctx, "state.material.diffuse", [0.8, 0.8, 0.8, 1.0])
    check(ctx, "state.material.front.specular", [0.1, 0.2, 0.3, 0.4])
    check(ctx, "state.material.back.specular", [0.1, 0.2, 0.3, 0.4])
    check(ctx, "state.material.emission", [0.0, 0.5, 1.0, 0.75])
    check(ctx, "state.material.back.shininess", [5.5, 0.0, 0.0, 1.0])   # (s, 0, 0, 1)
    check(ctx, "state.material.front.shininess", [0.0, 0.0, 0.0, 1.0])
    ctx.Materialfv(gl.FRONT, gl.AMBIENT_AND_DIFFUSE, (0.5, 0.25, 0.125, 1.0))
    check(ctx, "state.material.ambient", [0.5, 0.25, 0.125, 1.0])
    check(ctx, "state.material.diffuse", [0.5, 0.25, 0.125, 1.0])
    # integer colours map to [-1, 1] (Table 2.9): (2c + 1) / (2^32 - 1)
    ctx.Materialiv(gl.FRONT, gl.EMISSION, (2 ** 31 - 1, 0, -2 ** 31, 2 ** 30))
    check(ctx, "state.material.emission",
          [1.0, 1.0 / (2 ** 32 - 1), -1.0, (2.0 ** 31 + 1) / (2 ** 32 - 1)])


def test_material_errors():
    ctx = make_ctx()
    ctx.Materialf(gl.FRONT, gl.SHININESS, 129.0)
    assert ctx.GetError() == gl.INVALID_VALUE
    ctx.Materialfv(gl.LEFT, gl.AMBIENT, (0, 0, 0, 1))
    assert ctx.GetError() == gl.INVALID_ENUM
    ctx.Materialfv(gl.FRONT, gl.POSITION, (0, 0, 0, 1))
    assert ctx.GetError() == gl.INVALID_ENUM
    ctx.Materialf(gl.FRONT, gl.AMBIENT, 1.0)                  # a vector needs Materialfv
    assert ctx.GetError() == gl.INVALID_ENUM
    np.testing.assert_array_equal(ctx.GetMaterialfv(gl.FRONT, gl.SHININESS), [0.0])


# ------------------------------------------------------------------ Table X.2.3
def test_light_bindings_follow_lightfv_in_eye_coordinates():
    ctx = make_ctx()
    # initial state (Table 6.10): light 0 diffuse/specular white, others black; position
    # (0, 0, 1, 0); spot (0, 0, -1), cutoff 180 (cosine -1); attenuation (1, 0, 0), exponent 0
    check(ctx, "state.light[0].diffuse", [1.0, 1.0, 1.0, 1.0])
    check(ctx, "state.light[3].specular", [0.0, 0.0, 0.0, 1.0])
    check(ctx, "state.light[3].position", [0.0, 0.0, 1.0, 0.0])
    check(ctx, "state.light[3].spot.direction", [0.0, 0.0, -1.0, -1.0])
    check(ctx, "state.light[3].attenuation", [1.0, 0.0, 0.0, 0.0])
    # a modelview at the time of Lightfv: rotation by 90 degrees about z, then a translation
    M = np.array([[0.0, -1.0, 0.0, 0.5], [1.0, 0.0, 0.0, -0.25], [0.0, 0.0, 1.0, 1.0],
                  [0.0, 0.0, 0.0, 1.0]])
    ctx.MatrixMode(gl.MODELVIEW)
    ctx.LoadMatrixf(gl_matrix(M))
    ctx.Lightfv(gl.LIGHT2, gl.POSITION, (1.0, 2.0, 3.0, 1.0))
    ctx.Lightfv(gl.LIGHT2, gl.SPOT_DIRECTION, (0.0, 1.0, -1.0))
    ctx.Lightfv(gl.LIGHT5, gl.POSITION, (0.0, 0.0, 4.0, 0.0))           # infinite light
    ctx.Lightfv(gl.LIGHT6, gl.POSITION, (1.0, 2.0, -2.0, -0.5))         # the point xyz / w
    ctx.LoadIdentity()              # later modelview changes do not move the lights
    ctx.Lightfv(gl.LIGHT2, gl.AMBIENT, (0.125, 0.25, 0.5, 1.0))
    ctx.Lightfv(gl.LIGHT2, gl.DIFFUSE, (0.5, 1.0, 2.0, 0.5))
    ctx.Lightfv(gl.LIGHT2, gl.SPECULAR, (1.0, 0.5, 0.25, 0.75))
    ctx.Lightf(gl.LIGHT2, gl.SPOT_CUTOFF, 60.0)
    ctx.Lightf(gl.LIGHT2, gl.SPOT_EXPONENT, 4.0)
    ctx.Lightf(gl.LIGHT2, gl.CONSTANT_ATTENUATION, 0.5)
    ctx.Lightf(gl.LIGHT2, gl.LINEAR_ATTENUATION, 0.25)
    ctx.Lightf(gl.LIGHT2, gl.QUADRATIC_ATTENUATION, 0.125)
    assert ctx.GetError() == gl.NO_ERROR
    pos = M @ np.array([1.0, 2.0, 3.0, 1.0])                          # (-1.5, 0.75, 4, 1)
    check(ctx, "state.light[2].position", pos)
    spot = M[:3, :3] @ np.array([0.0, 1.0, -1.0])
    check(ctx, "state.light[2].spot.direction", np.r_[spot, np.cos(np.radians(60.0))])
    check(ctx, "state.light[2].attenuation", [0.5, 0.25, 0.125, 4.0])
    check(ctx, "state.light[2].ambient", [0.125, 0.25, 0.5, 1.0])
    check(ctx, "state.light[2].diffuse", [0.5, 1.0, 2.0, 0.5])
    check(ctx, "state.light[5].position", M @ np.array([0.0, 0.0, 4.0, 0.0]))
    # half: || P + (0, 0, 1) || with P the unit vector from the eye to the light
    pos6 = M @ np.array([1.0, 2.0, -2.0, -0.5])
    for n, p in ((2, pos[:3] / pos[3]), (5, (M @ np.array([0.0, 0.0, 4.0, 0.0]))[:3]),
                 (6, pos6[:3] / pos6[3])):
        h = p / np.linalg.norm(p) + (0.0, 0.0, 1.0)
        check(ctx, f"state.light[{n}].half", np.r_[h / np.linalg.norm(h), 1.0])
    np.testing.assert_allclose(ctx.GetLightfv(gl.LIGHT2, gl.POSITION), pos)


def test_light_model_scene_colour_and_light_products():
    ctx = make_ctx()
    check(ctx, "state.lightmodel.ambient", [0.2, 0.2, 0.2, 1.0])
    ctx.LightModelfv(gl.LIGHT_MODEL_AMBIENT, (0.5, 0.25, 1.0, 0.5))
    ctx.Materialfv(gl.FRONT, gl.AMBIENT, (0.5, 0.5, 0.25, 0.5))
    ctx.Materialfv(gl.FRONT, gl.EMISSION, (0.125, 0.0, 0.25, 1.0))
    ctx.Materialfv(gl.FRONT, gl.DIFFUSE, (0.75, 0.5, 0.25, 0.375))
    ctx.Materialfv(gl.BACK, gl.AMBIENT, (1.0, 0.0, 0.5, 1.0))
    ctx.Materialfv(gl.BACK, gl.SPECULAR, (0.25, 0.5, 0.75, 0.625))
    ctx.Lightfv(gl.LIGHT1, gl.DIFFUSE, (2.0, 0.5, 1.0, 0.25))
    ctx.Lightfv(gl.LIGHT1, gl.SPECULAR, (0.5, 4.0, 1.0, 1.0))
    ctx.Lightfv(gl.LIGHT1, gl.AMBIENT, (0.25, 0.5, 0.75, 1.0))
    assert ctx.GetError() == gl.NO_ERROR
    check(ctx, "state.lightmodel.ambient", [0.5, 0.25, 1.0, 0.5])
    # c_scene = a_cs * a_cm + e_cm, alpha the diffuse material alpha
    a_cs = np.array([0.5, 0.25, 1.0])
    check(ctx, "state.lightmodel.scenecolor",
          np.r_[a_cs * [0.5, 0.5, 0.25] + [0.125, 0.0, 0.25], 0.375])
    check(ctx, "state.lightmodel.front.scenecolor",
          np.r_[a_cs * [0.5, 0.5, 0.25] + [0.125, 0.0, 0.25], 0.375])
    check(ctx, "state.lightmodel.back.scenecolor", np.r_[a_cs * [1.0, 0.0, 0.5], 1.0])
    # light products: rgb = light colour * material colour, alpha the material's
    check(ctx, "state.lightprod[1].diffuse", [1.5, 0.25, 0.25, 0.375])
    check(ctx, "state.lightprod[1].front.ambient", [0.125, 0.25, 0.1875, 0.5])
    check(ctx, "state.lightprod[1].back.specular", [0.125, 2.0, 0.75, 0.625])
    check(ctx, "state.lightprod[1].back.ambient", [0.25, 0.0, 0.375, 1.0])


def test_light_errors():
    ctx = make_ctx()
    ctx.Lightf(gl.LIGHT0, gl.SPOT_CUTOFF, 91.0)
    assert ctx.GetError() == gl.INVALID_VALUE
    ctx.Lightf(gl.LIGHT0, gl.SPOT_CUTOFF, 180.0)
    assert ctx.GetError() == gl.NO_ERROR
    ctx.Lightf(gl.LIGHT0, gl.SPOT_EXPONENT, -1.0)
    assert ctx.GetError() == gl.INVALID_VALUE
    ctx.Lightf(gl.LIGHT0, gl.LINEAR_ATTENUATION, -0.5)
    assert ctx.GetError() == gl.INVALID_VALUE
    ctx.Lightfv(gl.LIGHT0 + 8, gl.DIFFUSE, (1, 1, 1, 1))
    assert ctx.GetError() == gl.INVALID_ENUM
    ctx.Lightf(gl.LIGHT0, gl.POSITION, 1.0)
    assert ctx.GetError() == gl.INVALID_ENUM
    ctx.LightModeli(gl.LIGHT_MODEL_COLOR_CONTROL, gl.LINEAR)
    assert ctx.GetError() == gl.INVALID_ENUM
    ctx.LightModeli(gl.LIGHT_MODEL_COLOR_CONTROL, gl.SEPARATE_SPECULAR_COLOR)
    assert ctx.GetError() == gl.NO_ERROR
    ctx.Begin(gl.TRIANGLES)
    ctx.Lightfv(gl.LIGHT0, gl.DIFFUSE, (1, 1, 1, 1))
    ctx.Materialfv(gl.FRONT, gl.DIFFUSE, (0.5, 0.5, 0.5, 1))    # allowed inside Begin/End
    ctx.End()
    assert ctx.GetError() == gl.INVALID_OPERATION
    assert ctx.GetError() == gl.NO_ERROR
    np.testing.assert_array_equal(ctx.GetMaterialfv(gl.FRONT, gl.DIFFUSE), [0.5, 0.5, 0.5, 1])


# ------------------------------------------------------------------ Tables X.2.4-X.2.6
def test_texenv_fog_and_depth_range_bindings():
    ctx = make_ctx()
    check(ctx, "state.texenv[3].color", [0.0, 0.0, 0.0, 0.0])
    check(ctx, "state.fog.color", [0.0, 0.0, 0.0, 0.0])
    check(ctx, "state.fog.params", [1.0, 0.0, 1.0, 1.0])
    check(ctx, "state.depth.range", [0.0, 1.0, 1.0, 1.0])
    ctx.ActiveTexture(gl.TEXTURE3)
    ctx.TexEnvfv(gl.TEXTURE_ENV, gl.TEXTURE_ENV_COLOR, (0.25, 0.5, 0.75, 1.0))
    ctx.ActiveTexture(gl.TEXTURE0)
    ctx.TexEnvfv(gl.TEXTURE_ENV, gl.TEXTURE_ENV_COLOR, (1.0, 0.125, 0.0, 0.5))
    ctx.Fogfv(gl.FOG_COLOR, (0.5, 0.25, 0.125, 0.75))
    ctx.Fogf(gl.FOG_DENSITY, 0.75)
    ctx.Fogf(gl.FOG_START, 1.0)
    ctx.Fogf(gl.FOG_END, 3.0)
    ctx.DepthRange(0.25, 0.875)
    assert ctx.GetError() == gl.NO_ERROR
    check(ctx, "state.texenv[3].color", [0.25, 0.5, 0.75, 1.0])
    check(ctx, "state.texenv.color", [1.0, 0.125, 0.0, 0.5])          # no unit: unit 0
    check(ctx, "state.texenv[0].color", [1.0, 0.125, 0.0, 0.5])
    check(ctx, "state.fog.color", [0.5, 0.25, 0.125, 0.75])
    check(ctx, "state.fog.params", [0.75, 1.0, 3.0, 0.5])             # (d, s, e, 1/(e - s))
    check(ctx, "state.depth.range", [0.25, 0.875, 0.625, 1.0])        # (n, f, f - n, 1)


# ------------------------------------------------------------------ Table X.2.7
def test_matrix_bindings_with_modifiers_rows_and_arrays():
    ctx = make_ctx()
    c, s = np.cos(0.5), np.sin(0.5)
    M = np.array([[c, 0.0, s, 0.5], [0.0, 1.0, 0.0, -1.0], [-s, 0.0, c, -3.0],
                  [0.0, 0.0, 0.0, 1.0]])
    ctx.MatrixMode(gl.PROJECTION)
    ctx.Ortho(-2.0, 2.0, -1.0, 1.0, 1.0, 5.0)
    P = np.array([[0.5, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, -0.5, -1.5], [0, 0, 0, 1.0]])
    ctx.MatrixMode(gl.MODELVIEW)
    ctx.LoadMatrixf(gl_matrix(M))
    T = np.array([[1.0, 2.0, 0.0, 0.25], [0.0, 1.0, 0.0, 0.5], [0.0, 0.0, 2.0, 0.0],
                  [0.0, 0.0, 0.0, 1.0]])
    ctx.ActiveTexture(gl.TEXTURE1)
    ctx.MatrixMode(gl.TEXTURE)
    ctx.LoadMatrixf(gl_matrix(T))
    ctx.ActiveTexture(gl.TEXTURE0)
    G = np.array([[2.0, 0.0, 0.0, 1.0], [0.0, 0.5, 0.0, 0.0], [0.0, 1.0, 1.0, 0.0],
                  [0.0, 0.0, 0.0, 4.0]])
    ctx.MatrixMode(gl.MATRIX0_NV + 2)        # program matrix 2 (= tracking matrix 2)
    ctx.LoadMatrixf(gl_matrix(G))
    ctx.MatrixMode(gl.MODELVIEW)
    assert ctx.GetError() == gl.NO_ERROR
    M32 = M.astype(np.float32).astype(np.float64)        # the stacks hold float32
    check(ctx, "state.matrix.modelview.row[1]", M32[1])
    check(ctx, "state.matrix.modelview[0].row[0]", M32[0])
    check(ctx, "state.matrix.projection.row[2]", P[2])
    check(ctx, "state.matrix.projection.transpose.row[3]", P.T[3])
    check(ctx, "state.matrix.mvp.row[0]", (P @ M32)[0])              # MVP = P * M0
    check(ctx, "state.matrix.mvp.row[2]", (P @ M32)[2])
    check(ctx, "state.matrix.modelview.inverse.row[2]", np.linalg.inv(M32)[2])
    check(ctx, "state.matrix.modelview.invtrans.row[0]", np.linalg.inv(M32).T[0])
    check(ctx, "state.matrix.texture[1].row[0]", T[0])
    check(ctx, "state.matrix.texture.row[0]", [1.0, 0.0, 0.0, 0.0])  # unit 0: identity
    check(ctx, "state.matrix.program[2].row[3]", G[3])
    check(ctx, "state.matrix.program[2].inverse.row[0]", np.linalg.inv(G)[0])
    check(ctx, "state.matrix.program[2].transpose.row[1]", G.T[1])
    # arrays: a whole matrix is rows 0..3, a range its rows in order
    check(ctx, "state.matrix.mvp", (P @ M32)[3], array="3")
    check(ctx, "state.matrix.texture[1].row[1..2]", T[2], array="1")
    check(ctx, "state.matrix.program[2].invtrans", np.linalg.inv(G).T[1], array="1")


def test_bindings_track_state_changes_between_draws():
    """The bound program is not reloaded: each draw reads the state of that moment."""
    ctx = make_ctx()
    load(ctx, "!!ARBfp1.0\nPARAM p = state.fog.color;\nPARAM q = state.matrix.modelview.row[0];\n"
              "TEMP r0;\nADD r0, p, q;\nMAD result.color, r0, 0.0625, 0.5;\nEND\n")
    np.testing.assert_allclose(draw(ctx), [1.0, 0.0, 0.0, 0.0], atol=TOL)
    ctx.Fogfv(gl.FOG_COLOR, (0.5, 0.25, 0.0, 1.0))
    np.testing.assert_allclose(draw(ctx), [1.5, 0.25, 0.0, 1.0], atol=TOL)
    ctx.Translatef(2.0, 0.0, 0.0)
    ctx.Scalef(0.5, 1.0, 1.0)
    np.testing.assert_allclose(draw(ctx), [1.0, 0.25, 0.0, 3.0], atol=TOL)


def test_engines_read_the_same_state():
    """Both executors get the same fed parameters: bit-identical pixels."""
    out = []
    for engine in ("numpy", "numba"):
        ctx = Context(2, 2, color="float32", depth=False, engine=engine)
        ctx.Lightfv(gl.LIGHT4, gl.POSITION, (0.5, -1.0, 2.0, 1.0))
        ctx.Materialfv(gl.BACK, gl.EMISSION, (0.25, 0.5, 0.75, 1.0))
        ctx.MatrixMode(gl.MATRIX0_NV + 1)
        ctx.Rotatef(30.0, 0.0, 0.0, 1.0)
        ctx.MatrixMode(gl.MODELVIEW)
        load(ctx, "!!ARBfp1.0\nPARAM p = state.light[4].half;\n"
                  "PARAM q = state.material.back.emission;\n"
                  "PARAM m = state.matrix.program[1].invtrans.row[0];\n"
                  "TEMP r;\nMAD r, p, q, m;\nMAD result.color, r, 0.0625, 0.5;\nEND\n")
        out.append(draw(ctx))
    p = np.array([0.5, -1.0, 2.0])
    h = p / np.linalg.norm(p) + (0.0, 0.0, 1.0)
    h /= np.linalg.norm(h)
    c, s = np.cos(np.radians(30.0)), np.sin(np.radians(30.0))
    R = np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    expect = np.r_[h, 1.0] * [0.25, 0.5, 0.75, 1.0] + np.linalg.inv(R).T[0]
    np.testing.assert_allclose(out[0], expect, atol=1e-5)
    np.testing.assert_array_equal(out[0], out[1])
