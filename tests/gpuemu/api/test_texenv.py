"""GetTexEnv*, GetBooleanv and the fog queries (GL 1.4 6.1.2, 6.1.3, Tables 6.9 and 6.18)."""
import numpy as np
import pytest

from gpuemu import gl

from ._scene import context, errors


def test_texture_environment_initial_state_and_queries():
    ctx = context(strict=True)
    iv = lambda p: list(ctx.GetTexEnviv(gl.TEXTURE_ENV, p))        # noqa: E731
    assert iv(gl.TEXTURE_ENV_MODE) == [gl.MODULATE]
    assert list(ctx.GetTexEnvfv(gl.TEXTURE_ENV, gl.TEXTURE_ENV_COLOR)) == [0, 0, 0, 0]
    assert iv(gl.COMBINE_RGB) == [gl.MODULATE] and iv(gl.COMBINE_ALPHA) == [gl.MODULATE]
    assert [iv(gl.SOURCE0_RGB + n)[0] for n in range(3)] == [gl.TEXTURE, gl.PREVIOUS,
                                                              gl.CONSTANT]
    assert [iv(gl.OPERAND0_RGB + n)[0] for n in range(3)] == [gl.SRC_COLOR, gl.SRC_COLOR,
                                                               gl.SRC_ALPHA]
    assert [iv(gl.OPERAND0_ALPHA + n)[0] for n in range(3)] == [gl.SRC_ALPHA] * 3
    assert ctx.GetTexEnvfv(gl.TEXTURE_ENV, gl.RGB_SCALE)[0] == 1.0
    ctx.ActiveTexture(gl.TEXTURE2)
    ctx.TexEnvi(gl.TEXTURE_ENV, gl.TEXTURE_ENV_MODE, gl.COMBINE)
    ctx.TexEnviv(gl.TEXTURE_ENV, gl.SOURCE1_ALPHA, [gl.TEXTURE0])
    ctx.TexEnvf(gl.TEXTURE_ENV, gl.ALPHA_SCALE, 4.0)
    ctx.TexEnvfv(gl.TEXTURE_ENV, gl.TEXTURE_ENV_COLOR, [1.0, 0.5, 0.0, 2.0])
    assert iv(gl.TEXTURE_ENV_MODE) == [gl.COMBINE] and iv(gl.SOURCE1_ALPHA) == [gl.TEXTURE0]
    assert ctx.GetTexEnviv(gl.TEXTURE_ENV, gl.ALPHA_SCALE)[0] == 4
    np.testing.assert_array_equal(ctx.GetTexEnvfv(gl.TEXTURE_ENV, gl.TEXTURE_ENV_COLOR),
                                  [1, 0.5, 0, 1])
    # colours map linearly onto the integers: 1.0 -> 2^31 - 1, 0 -> 0 (6.1.2)
    c = ctx.GetTexEnviv(gl.TEXTURE_ENV, gl.TEXTURE_ENV_COLOR)
    assert c[0] == 2 ** 31 - 1 and c[2] == 0 and abs(c[1] - 2 ** 30) <= 1
    ctx.ActiveTexture(gl.TEXTURE0)
    assert iv(gl.TEXTURE_ENV_MODE) == [gl.MODULATE]


def test_get_tex_env_errors():
    ctx = context()
    assert ctx.GetTexEnviv(gl.TEXTURE_ENV, gl.CULL_MODES_NV) is None
    assert ctx.GetTexEnviv(gl.TEXTURE_2D, gl.TEXTURE_ENV_MODE) is None
    assert errors(ctx) == [gl.INVALID_ENUM]
    ctx.ActiveTexture(gl.TEXTURE9)          # an image unit only (ARB_fragment_program)
    assert ctx.GetTexEnviv(gl.TEXTURE_ENV, gl.TEXTURE_ENV_MODE) is None
    assert errors(ctx) == [gl.INVALID_OPERATION]


def test_fog_queries_and_integer_forms():
    ctx = context(strict=True)
    assert ctx.GetIntegerv(gl.FOG_MODE)[0] == gl.EXP
    assert ctx.GetFloatv(gl.FOG_DENSITY)[0] == 1.0
    assert list(ctx.GetFloatv(gl.FOG_COLOR)) == [0, 0, 0, 0]
    ctx.Fogi(gl.FOG_MODE, gl.LINEAR)
    ctx.Fogiv(gl.FOG_COORDINATE_SOURCE, [gl.FOG_COORDINATE])
    ctx.Fogf(gl.FOG_START, 0.25)
    ctx.Fogfv(gl.FOG_END, [0.75])
    assert ctx.GetIntegerv(gl.FOG_MODE)[0] == gl.LINEAR
    assert ctx.GetIntegerv(gl.FOG_COORDINATE_SOURCE)[0] == gl.FOG_COORDINATE
    assert list(ctx.GetFloatv(gl.FOG_START)) + list(ctx.GetFloatv(gl.FOG_END)) == [0.25, 0.75]
    assert ctx.GetIntegerv(gl.FOG_DISTANCE_MODE_NV)[0] == gl.EYE_PLANE_ABSOLUTE_NV


@pytest.mark.parametrize("pname, want", [(gl.FOG, False), (gl.DITHER, True),
                                         (gl.COLOR_SUM_CLAMP_NV, True)])
def test_get_booleanv(pname, want):
    ctx = context(strict=True)
    assert ctx.GetBooleanv(pname).tolist() == [want]
