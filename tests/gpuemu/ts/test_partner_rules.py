"""The partner-stage rules of every dot-product texture shader operation, table-driven.

Each row is read off the operation's consistency paragraphs in NV_texture_shader
3.8.13.1.15-21 and NV_texture_shader2 3.8.13.1.23, not from the implementation:

* DOT_PRODUCT_TEXTURE_2D / _RECTANGLE, DOT_PRODUCT_DEPTH_REPLACE: "If the i-1 texture
  shader stage operation is not DOT_PRODUCT_NV, then this texture shader stage is not
  consistent."
* DOT_PRODUCT_TEXTURE_CUBE_MAP, DOT_PRODUCT_TEXTURE_3D: "If either the i-1 or i-2 texture
  shader stage operation is not DOT_PRODUCT_NV ..."
* DOT_PRODUCT_(CONST_EYE_)REFLECT_CUBE_MAP: i-2 must be DOT_PRODUCT_NV, i-1 DOT_PRODUCT_NV
  or DOT_PRODUCT_DIFFUSE_CUBE_MAP_NV.
* DOT_PRODUCT_DIFFUSE_CUBE_MAP: i-1 must be DOT_PRODUCT_NV, i+1 (CONST_EYE_)REFLECT_CUBE_MAP.

and, for all of them, "If either the i-1 or i-2 [i+1] texture shader stage is not
consistent, then this texture shader stage is not consistent". An inconsistent stage
"operates as if it is the NONE operation": texture unit RGBA result (0,0,0,0), no fetch, no
depth replacement. A stage in the partner slot that is consistent but of the wrong kind
(NONE, PASS_THROUGH, a texture fetch, another dot-product operation) must make the stage
inconsistent on both engines; the correct configuration next to each row shows that the
stage fetches (1, 0, 0, 1) when consistent, so a missing rule cannot pass unnoticed.
"""
import numpy as np
import pytest

from gpuemu import gl
from gpuemu.ts import TextureShader, ir

from .helpers import const_texture

FETCHED = np.float32([1.0, 0.0, 0.0, 1.0])   # every texel of every texture below
N = 3
# Per unit (s, t, r, q): positive, distinct, so that dot products, the reflection and the
# depth quotient are all finite and non-zero; unit 0 (PASS_THROUGH) is the previous input.
COORDS = {0: [0.5, 0.25, 0.125, 1.0], 1: [0.2, 0.3, 0.4, 1.0], 2: [0.6, 0.1, 0.3, 1.0],
          3: [0.3, 0.5, 0.2, 1.0]}
TEXCOORDS = {u: np.tile(np.float32(c), (N, 1)) for u, c in COORDS.items()}
DEPTH_IN = np.full(N, 0.5, np.float32)

TARGET = {"DOT_PRODUCT_TEXTURE_2D": gl.TEXTURE_2D,
          "DOT_PRODUCT_TEXTURE_RECTANGLE": gl.TEXTURE_RECTANGLE_NV,
          "DOT_PRODUCT_TEXTURE_CUBE_MAP": gl.TEXTURE_CUBE_MAP,
          "DOT_PRODUCT_TEXTURE_3D": gl.TEXTURE_3D,
          "DOT_PRODUCT_REFLECT_CUBE_MAP": gl.TEXTURE_CUBE_MAP,
          "DOT_PRODUCT_CONST_EYE_REFLECT_CUBE_MAP": gl.TEXTURE_CUBE_MAP,
          "DOT_PRODUCT_DIFFUSE_CUBE_MAP": gl.TEXTURE_CUBE_MAP,
          "TEXTURE_2D": gl.TEXTURE_2D}

#: (operation, its unit, the correct configuration of units 0..3, the partner slots).
#: Unit 0 is PASS_THROUGH (an unsigned RGBA previous input, always consistent), and every
#: dot-product stage reads it (PREVIOUS_TEXTURE_INPUT = TEXTURE0; the reflect stages may not
#: name i-1 or i-2).
ROWS = [
    ("DOT_PRODUCT_TEXTURE_2D", 2, ["PASS_THROUGH", "DOT_PRODUCT", None, "NONE"], (1,)),
    ("DOT_PRODUCT_TEXTURE_RECTANGLE", 2, ["PASS_THROUGH", "DOT_PRODUCT", None, "NONE"], (1,)),
    ("DOT_PRODUCT_DEPTH_REPLACE", 2, ["PASS_THROUGH", "DOT_PRODUCT", None, "NONE"], (1,)),
    ("DOT_PRODUCT_TEXTURE_CUBE_MAP", 3, ["PASS_THROUGH", "DOT_PRODUCT", "DOT_PRODUCT", None],
     (1, 2)),
    ("DOT_PRODUCT_TEXTURE_3D", 3, ["PASS_THROUGH", "DOT_PRODUCT", "DOT_PRODUCT", None], (1, 2)),
    ("DOT_PRODUCT_REFLECT_CUBE_MAP", 3, ["PASS_THROUGH", "DOT_PRODUCT", "DOT_PRODUCT", None],
     (1, 2)),
    ("DOT_PRODUCT_CONST_EYE_REFLECT_CUBE_MAP", 3,
     ["PASS_THROUGH", "DOT_PRODUCT", "DOT_PRODUCT", None], (1, 2)),
    ("DOT_PRODUCT_DIFFUSE_CUBE_MAP", 2,
     ["PASS_THROUGH", "DOT_PRODUCT", None, "DOT_PRODUCT_REFLECT_CUBE_MAP"], (1, 3)),
]

#: Consistent stages that are not what a partner slot asks for, per unit they may sit on.
WRONG = {1: ("NONE", "PASS_THROUGH", "TEXTURE_2D"),
         2: ("NONE", "PASS_THROUGH", "TEXTURE_2D", "DOT_PRODUCT_TEXTURE_2D"),
         3: ("NONE", "PASS_THROUGH", "TEXTURE_2D")}


def _texture(op):
    return const_texture(TARGET[op], gl.RGBA8, "RGBA", FETCHED)


def _program(ops):
    return TextureShader(ir.Program.from_stages([ir.Stage(op) for op in ops]))


def _textures(ops):
    return {u: _texture(op) for u, op in enumerate(ops) if op in TARGET}


def _configurations():
    for op, unit, base, slots in ROWS:
        right = list(base)
        right[unit] = op
        for slot in slots:
            for wrong in WRONG[slot]:
                ops = list(right)
                ops[slot] = wrong
                yield pytest.param(op, unit, tuple(right), tuple(ops),
                                   id=f"{op}-unit{slot}={wrong}")
        # the partner has the right operation but is itself inconsistent
        if op == "DOT_PRODUCT_DIFFUSE_CUBE_MAP":
            # the reflect stage at i+1 without its cube map
            yield pytest.param(op, unit, tuple(right), tuple(right), id=f"{op}-i+1-inconsistent")


def _run(ops, engine, textures=None):
    sh = _program(ops)
    tex = _textures(ops) if textures is None else textures
    return sh.run(TEXCOORDS, tex, engine=engine, depth=DEPTH_IN)


def _assert_acts_as_none(res, op, unit):
    assert res.consistent[unit] is False
    np.testing.assert_array_equal(res.rgba[unit], np.zeros((N, 4), np.float32))
    assert res.keep.all()
    if op == "DOT_PRODUCT_DEPTH_REPLACE":
        # no depth replacement: the fragment keeps its incoming depth
        np.testing.assert_array_equal(res.depth, DEPTH_IN)


@pytest.mark.parametrize("engine", ["numpy", "numba"])
@pytest.mark.parametrize("op, unit, right, ops", list(_configurations()))
def test_wrong_partner_stage_makes_the_stage_act_as_none(op, unit, right, ops, engine):
    # control: with the right partners the stage is consistent and does its work
    good = _run(right, engine)
    assert good.consistent[unit] is True
    if op == "DOT_PRODUCT_DEPTH_REPLACE":
        d1 = np.dot(np.float64(COORDS[1][:3]), np.float64(COORDS[0][:3]))
        d2 = np.dot(np.float64(COORDS[2][:3]), np.float64(COORDS[0][:3]))
        np.testing.assert_allclose(good.depth, d1 / d2, rtol=1e-6)
        assert not np.allclose(d1 / d2, DEPTH_IN)
    else:
        np.testing.assert_array_equal(good.rgba[unit], np.tile(FETCHED, (N, 1)))
    if ops == right:
        # DIFFUSE with its i+1 reflect stage inconsistent (no cube map on unit 3)
        tex = _textures(ops)
        del tex[3]
        res = _run(ops, engine, tex)
        assert res.consistent[3] is False
    else:
        res = _run(ops, engine)
        # the wrong partner itself is consistent: only the partner rule can reject the stage
        slot = next(u for u in range(4) if ops[u] != right[u])
        assert res.consistent[slot] is True
    _assert_acts_as_none(res, op, unit)


@pytest.mark.parametrize("engine", ["numpy", "numba"])
@pytest.mark.parametrize("op, unit", [("DOT_PRODUCT_TEXTURE_2D", 2),
                                      ("DOT_PRODUCT_TEXTURE_3D", 3),
                                      ("DOT_PRODUCT_TEXTURE_CUBE_MAP", 3),
                                      ("DOT_PRODUCT_REFLECT_CUBE_MAP", 3)])
def test_inconsistent_dot_product_partner_makes_the_stage_act_as_none(op, unit, engine):
    # A DOT_PRODUCT at unit 2 whose previous input is the DOT_PRODUCT at unit 1 is
    # inconsistent ("If the previous texture input texture shader operation ... is
    # DOT_PRODUCT_NV"). It is the i-1 partner of a stage on unit 3 (and the i-2 partner of
    # none, so the i-2 slot's consistency rule is covered by the unit-1 rows above only
    # through the wrong-operation cases).
    stages = [ir.Stage("PASS_THROUGH"), ir.Stage("DOT_PRODUCT"),
              ir.Stage("DOT_PRODUCT", previous_input=1), ir.Stage(op)]
    if op == "DOT_PRODUCT_TEXTURE_2D":
        unit = 3
    sh = TextureShader(ir.Program.from_stages(stages))
    res = sh.run(TEXCOORDS, {unit: _texture(op)}, engine=engine, depth=DEPTH_IN)
    assert res.consistent[:3] == (True, True, False)
    _assert_acts_as_none(res, op, unit)
