"""The texture shader's tables (gpuemu.ts.semantics): every operation is one row, and both
engines (the NumPy interpreter and the generated kernel) take it from there.

The spec's values of every operation through both engines are checked in
test_interpreter.py; here each row is changed (its first term t replaced by -t) and both
engines must follow the change, bit for bit, with no other edit."""
import dataclasses

import numpy as np
import pytest

from gpuemu import gl
from gpuemu.lang.terms import Call, Const
from gpuemu.texture import Texture
from gpuemu.ts import compiler, ir, plan, semantics as sem

from .helpers import const_texture, ramp_2d, ramp_3d
from .test_interpreter import _cube_probe, coords, shader


def _rgba(v):
    return const_texture(gl.TEXTURE_2D, gl.RGBA_FLOAT32_ATI, "RGBA", v)


def _configs():
    """Operation -> (stages, textures, texture coordinate ranges) of a setup that uses it."""
    dsdt = const_texture(gl.TEXTURE_2D, gl.DSDT8_MAG8_NV, "DSDT_MAG", [0.5, -0.25, 0.5])
    t0 = _rgba([0.5, 0.25, 0.75, 1.0])
    cube, rect = _cube_probe(), ramp_2d(8, gl.TEXTURE_RECTANGLE_NV)
    S = ir.Stage
    t1 = Texture(gl.TEXTURE_1D)      # luminance ramp: texel i holds (i + 1/2) / 8
    t1.tex_image_1d(gl.TEXTURE_1D, 0, gl.LUMINANCE_FLOAT32_ATI, 8, 0, gl.LUMINANCE, gl.FLOAT,
                    ((np.arange(8) + 0.5) / 8).astype(np.float32)[:, None])
    t1.tex_parameter(gl.TEXTURE_MIN_FILTER, gl.NEAREST)
    t1.tex_parameter(gl.TEXTURE_MAG_FILTER, gl.NEAREST)
    m = (0.5, 0.25, -0.5, 1.0)
    offset = [S("TEXTURE_2D"), S("OFFSET_TEXTURE_2D", offset_matrix=m),
              S("OFFSET_TEXTURE_2D_SCALE", offset_matrix=m, offset_scale=1.5, offset_bias=0.125)]
    offset_rect = [S("TEXTURE_2D"), S("OFFSET_TEXTURE_RECTANGLE", offset_matrix=(4, 0, 0, 4)),
                   S("OFFSET_TEXTURE_RECTANGLE_SCALE", offset_matrix=(2, 0, 0, 2),
                     offset_scale=0.5)]
    dots = [S("TEXTURE_2D"), S("DOT_PRODUCT"), S("DOT_PRODUCT")]
    out = {
        "TEXTURE_1D": ([S("TEXTURE_1D")], {0: t1}),
        "TEXTURE_2D": ([S("TEXTURE_2D")], {0: ramp_2d(8)}),
        "TEXTURE_RECTANGLE": ([S("TEXTURE_RECTANGLE")], {0: rect}),
        "TEXTURE_3D": ([S("TEXTURE_3D")], {0: ramp_3d(4)}),
        "TEXTURE_CUBE_MAP": ([S("TEXTURE_CUBE_MAP")], {0: cube}),
        "PASS_THROUGH": ([S("PASS_THROUGH")], {}),
        "CULL_FRAGMENT": ([S("CULL_FRAGMENT", cull_modes=("LESS", "GEQUAL", "LESS", "GEQUAL"))],
                          {}),
        "OFFSET_TEXTURE_2D": (offset[:2], {0: dsdt, 1: ramp_2d(16)}),
        "OFFSET_TEXTURE_2D_SCALE": (offset, {0: dsdt, 1: ramp_2d(16), 2: ramp_2d(16)}),
        "OFFSET_TEXTURE_RECTANGLE": (offset_rect[:2], {0: dsdt, 1: rect}),
        "OFFSET_TEXTURE_RECTANGLE_SCALE": (offset_rect, {0: dsdt, 1: rect, 2: rect}),
        "DEPENDENT_AR_TEXTURE_2D": ([S("TEXTURE_2D"), S("DEPENDENT_AR_TEXTURE_2D")],
                                    {0: ramp_2d(16), 1: ramp_2d(8)}),
        "DEPENDENT_GB_TEXTURE_2D": ([S("TEXTURE_2D"), S("DEPENDENT_GB_TEXTURE_2D")],
                                    {0: ramp_2d(16), 1: ramp_2d(8)}),
        "DOT_PRODUCT": (dots[:2] + [S("DOT_PRODUCT_TEXTURE_2D")], {0: t0, 2: ramp_2d(16)}),
        "DOT_PRODUCT_DEPTH_REPLACE": (dots[:2] + [S("DOT_PRODUCT_DEPTH_REPLACE")],
                                      {0: _rgba([1.0, 0.0, 0.0, 1.0])}),
        "DOT_PRODUCT_TEXTURE_2D": (dots[:2] + [S("DOT_PRODUCT_TEXTURE_2D")],
                                   {0: t0, 2: ramp_2d(16)}),
        "DOT_PRODUCT_TEXTURE_RECTANGLE": (dots[:2] + [S("DOT_PRODUCT_TEXTURE_RECTANGLE")],
                                          {0: t0, 2: rect}),
        "DOT_PRODUCT_TEXTURE_CUBE_MAP": (dots + [S("DOT_PRODUCT_TEXTURE_CUBE_MAP")],
                                         {0: t0, 3: cube}),
        "DOT_PRODUCT_TEXTURE_3D": (dots + [S("DOT_PRODUCT_TEXTURE_3D")], {0: t0, 3: ramp_3d(8)}),
        "DOT_PRODUCT_DIFFUSE_CUBE_MAP": (
            dots[:2] + [S("DOT_PRODUCT_DIFFUSE_CUBE_MAP"), S("DOT_PRODUCT_REFLECT_CUBE_MAP")],
            {0: t0, 2: cube, 3: cube}),
        "DOT_PRODUCT_REFLECT_CUBE_MAP": (
            dots[:2] + [S("DOT_PRODUCT_DIFFUSE_CUBE_MAP"), S("DOT_PRODUCT_REFLECT_CUBE_MAP")],
            {0: t0, 2: cube, 3: cube}),
        "DOT_PRODUCT_CONST_EYE_REFLECT_CUBE_MAP": (
            dots + [S("DOT_PRODUCT_CONST_EYE_REFLECT_CUBE_MAP", const_eye=(0.25, -1.0, 0.5))],
            {0: t0, 3: cube}),
    }
    return out


def _results(ts, tex):
    tc = {u: coords(64, 7 + u, -1, 1) for u in range(4)}
    tc[1][:, 3] = np.abs(tc[1][:, 3]) + 0.5
    res = {}
    for engine in ("numpy", "numba"):
        r = ts.run(tc, tex, engine=engine)
        parts = [("keep", r.keep), ("depth", r.depth)]
        parts += [(f"rgba{u}", v) for u, v in sorted(r.rgba.items())]
        parts += [(f"shader{u}", v) for u, v in sorted(r.shader.items())]
        res[engine] = {k: np.asarray(v).tobytes() for k, v in parts if v is not None}
    assert res["numpy"] == res["numba"]            # bit for bit, every result
    return res["numpy"]


def _changed(term):
    """-term, composed of the table's element functions: term / expand_normal(0)."""
    return Call(sem.project, (term, Call(sem.expand_normal, (Const("F0"),))))


def _perturbed(row: sem.Operation) -> sem.Operation:
    """The row with its first coordinate / shader / RGBA / depth term t replaced by -t."""
    changes = {}
    for field in ("coords", "shader", "rgba"):
        terms = getattr(row, field)
        if terms is not None:
            changes[field] = (_changed(terms[0]),) + terms[1:]
            break
    if row.depth is not None:
        changes["depth"] = _changed(row.depth)
    return dataclasses.replace(row, **changes)


def test_the_table_has_one_row_per_operation_the_parser_knows():
    assert set(sem.TABLE) == set(ir.OPERATIONS)
    assert {op for op, row in sem.TABLE.items() if row.coords is not None} == set(ir.FETCH_TARGET)
    assert {op for op, row in sem.TABLE.items() if row.conventional} == plan.CONVENTIONAL
    assert set(_configs()) == set(ir.OPERATIONS) - {"NONE"}
    for base, (sh, rgba) in sem.SHADER_RESULTS.items():
        assert len(sh) == 4 and (rgba is None or len(rgba) == 4)
    assert compiler.NCOMP["RGB"] == 3 and compiler.NCOMP["DSDT_MAG_INTENSITY"] == 4


@pytest.mark.parametrize("op", sorted(set(ir.OPERATIONS) - {"NONE"}))
def test_both_engines_take_the_operation_from_its_row(op, monkeypatch):
    stages, tex = _configs()[op]
    ts = shader(*stages)
    before = _results(ts, tex)
    monkeypatch.setattr(compiler, "_CACHE", {})
    if op == "CULL_FRAGMENT":        # the row's test is the CULL_MODES rows
        monkeypatch.setitem(sem.CULL_MODES, "LESS", sem.CULL_MODES["GEQUAL"])
    else:
        monkeypatch.setitem(sem.TABLE, op, _perturbed(sem.TABLE[op]))
    after = _results(ts, tex)
    assert after != before


@pytest.mark.parametrize("table, key", [("DOT_INPUTS", "rgb"), ("SHADER_RESULTS", "RGBA")])
def test_both_engines_take_dot_inputs_and_texel_results_from_the_tables(table, key,
                                                                        monkeypatch):
    stages, tex = _configs()["DOT_PRODUCT_TEXTURE_2D"]
    ts = shader(*stages)
    before = _results(ts, tex)
    monkeypatch.setattr(compiler, "_CACHE", {})
    rows = getattr(sem, table)
    if table == "DOT_INPUTS":
        new = (_changed(rows[key][0]),) + rows[key][1:]
    else:
        sh = (_changed(rows[key][0][0]),) + rows[key][0][1:]
        new = (sh, sh)
    monkeypatch.setitem(rows, key, new)
    assert _results(ts, tex) != before
