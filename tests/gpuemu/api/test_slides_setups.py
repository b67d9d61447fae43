"""The slides' GeForce3 and Radeon 8500 setups built from GL calls -- the ports written in
docs/gl_entry_points.md, run from the page itself -- render the cell projection
bit-identically to the shipped .ts / .rc / .afs texts, and celproj debug-pixel shows the
call-built configuration as its text form."""
import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

import celproj
from celproj.mesh import generators
from celproj.projection import models
from celproj.projection.paths import table_texels
from gpuemu import Context, afs, gl, programs, rc, ts
from gpuemu.api import nvparse
from celproj.projection.mintex import centred_min_texture_data, min_texture_data

DOC = Path(__file__).resolve().parents[3] / "docs" / "gl_entry_points.md"


def _doc_setups() -> dict:
    text = DOC.read_text()
    section = text[text.index("## The slides' setups, call for call"):]
    ns: dict = {}
    for block in re.findall(r"```python\n(.*?)```", section, re.S):
        exec(compile(block, str(DOC), "exec"), ns)
    return ns


SETUPS = _doc_setups()


def _geforce3(path, setup, res, ctx):
    ctx.combiner_precision = res.precision
    n = res.min_texture_size
    # the path's minimum texture: texel-centred where the edge fix is on
    mintex = centred_min_texture_data(n) if res.edge_fix else min_texture_data(n)
    SETUPS["geforce3_setup"](ctx, mintex, table_texels(setup, res))
    return None          # nothing plugged: the draw uses the GL state


def _radeon8500(path, setup, res, ctx):
    ctx.ati_precision = res.precision
    SETUPS["radeon8500_setup"](ctx, table_texels(setup, res))
    return None


def _calls_model(req):
    setup = models.model_setup("ea", req)
    by_path = {"geforce3": _geforce3, "radeon8500": _radeon8500}
    return dataclasses.replace(setup, shader=lambda path, s, res, ctx: by_path[path.name](
        path, s, res, ctx))


models.register("_ea_gl_calls", _calls_model)


@pytest.fixture(scope="module")
def mesh():
    return generators.box(3, field="linear")


@pytest.mark.parametrize("path", ["geforce3", "radeon8500"])
@pytest.mark.parametrize("engine", ["numba", "fused"])
def test_call_built_setups_render_as_the_shipped_texts(mesh, path, engine):
    kw = dict(size=(40, 40), path=path, engine=engine, table_size=16, progress=False,
              edge_fix=False)     # the slides' programs as printed (no edge-fix variant)
    shipped = celproj.render(mesh, model="ea", **kw)
    calls = celproj.render(mesh, model="_ea_gl_calls", **kw)
    assert shipped.image.tobytes() == calls.image.tobytes()
    assert np.count_nonzero(shipped.image[..., 3]) > 100      # the mesh covers the image


def test_the_ports_build_the_state_of_the_texts():
    ctx = Context(4, 4)
    SETUPS["geforce3_setup"](ctx, min_texture_data(4), np.zeros((2, 4, 4, 4), np.float32))
    assert ctx.texture_shader_program() == ts.parse(programs.read(
        "weiler2002/cellproj_geforce3.ts"))
    shipped = rc.parse(programs.read("weiler2002/cellproj_geforce3.rc"))
    got = ctx.register_combiners_program()
    # one general combiner whose outputs are all discarded (its inputs, unread, stay GL's
    # initial ones in the port and are zero in nvparse's)
    assert len(got.stages) == len(shipped.stages) == 1
    for p in (got.stages[0].rgb, got.stages[0].alpha):
        assert p.outputs == ("discard",) * 3
    # the text's nvparse road also sets COLOR_SUM_CLAMP_NV FALSE; the port leaves GL's TRUE,
    # which nothing reads here (no variable takes SPARE0_PLUS_SECONDARY_COLOR_NV)
    assert got.final == dataclasses.replace(shipped.final, color_sum_clamp=True)
    SETUPS["radeon8500_setup"](ctx, np.zeros((2, 4, 4, 4), np.float32))
    sid = ctx.fragment_shader_binding_ati
    assert ctx.fragment_shaders_ati[sid].definition.program() == afs.parse(programs.read(
        "weiler2002/cellproj_radeon8500.afs"))
    assert ctx.GetError() == gl.NO_ERROR


def test_nvparse_road_gives_the_ports_bits(mesh):
    """The same scene through nvparse of the texts (the text road) and through the ports."""
    def _texts(path, setup, res, ctx):
        ctx.combiner_precision = res.precision
        SETUPS["geforce3_setup"](ctx, min_texture_data(res.min_texture_size),
                                 table_texels(setup, res))
        unit = ctx.active_texture
        nvparse(ctx, programs.read("weiler2002/cellproj_geforce3.ts"))
        nvparse(ctx, programs.read("weiler2002/cellproj_geforce3.rc"))
        assert ctx.active_texture == unit
        return None

    models.register("_ea_nvparse", lambda req: dataclasses.replace(
        models.model_setup("ea", req), shader=_texts))
    kw = dict(size=(32, 32), path="geforce3", table_size=16, progress=False, edge_fix=False)
    a = celproj.render(mesh, model="_ea_nvparse", **kw)
    b = celproj.render(mesh, model="_ea_gl_calls", **kw)
    assert a.image.tobytes() == b.image.tobytes()


@pytest.mark.parametrize("path", ["geforce3", "radeon8500"])
def test_debug_pixel_shows_the_call_built_configuration_as_text(mesh, path):
    from celproj.cli.debug_pixel import pixel_history
    h = pixel_history(20, 20, mesh, size=(40, 40), path=path, model="_ea_gl_calls",
                      table_size=16, progress=False)
    assert h.problems == []          # the debugger's replay of the text form == the render
    assert len(h.fragments) > 1
    files = h.fragments[0].session.loaded.files
    text = "\n".join(line for f in files for line in f.lines)
    if path == "geforce3":
        assert [f.name for f in files] == ["<GL state: ts>", "<GL state: rc>"]
        assert "dot_product_3d_3of3(tex0);" in text and "out.rgb = tex3.rgb;" in text
    else:
        assert files[0].name == "<GL state: afs>"
        assert "SampleMap r0, r5.str;" in text and "CND0 r4.sat, r0.b, r2, r4;" in text
