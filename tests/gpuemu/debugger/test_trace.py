"""Traces agree with the engines bit for bit, and their values with float64 math."""
from __future__ import annotations

import pathlib

import numpy as np
import pytest

from gpuemu.debugger import open_session
from gpuemu.debugger.trace import fmt_scalar, resolve_register

DATA = pathlib.Path(__file__).parent / "data"
PROG = pathlib.Path(__file__).parents[3] / "programs" / "weiler2002"


def bits(a):
    return np.asarray(a, np.float32).view(np.uint32)


@pytest.fixture(scope="module")
def vp_session():
    return open_session([str(PROG / "cellproj.vp")], str(DATA / "cellproj_tet.npz"),
                        str(DATA / "cellproj_params.json"))


def test_vertex_trace_ends_with_the_engine_results_on_every_lane(vp_session):
    s = vp_session
    for engine in ("numpy", "numba"):
        run = s.run(engine=engine)
        for lane in range(s.n):
            t = s.trace(lane)
            for k, v in t.outputs.items():
                assert np.array_equal(bits(v), bits(run[k[2:-1]][lane])), (engine, lane, k)


def test_vertex_trace_values_match_float64_geometry(vp_session):
    inputs = np.load(DATA / "cellproj_tet.npz")
    tex0 = inputs["TEX0"].astype(np.float64)
    for lane in (0, 5, 11):
        t = vp_session.trace(lane)
        nx, ny = tex0[lane, 0], tex0[lane, 1]
        nz = np.sqrt(1 - nx * nx - ny * ny)
        r3 = t.states[-1]["R3"]
        assert r3[2] == pytest.approx(nz, abs=2e-6)
        # the ARL step loads floor(idx) into A0.x
        arl = next(st for st in t.steps if st.text.startswith("ARL"))
        assert arl.changes[0].after == int(tex0[lane, 2])
        # HPOS = identity MVP (v, 1)
        pos = inputs["OPOS"][lane].astype(np.float64)
        assert np.allclose(t.outputs["o[HPOS]"], [*pos[:3], 1.0])
        assert t.outputs["o[TEX3]"][0] == pytest.approx(tex0[lane, 3] * 0.5, rel=1e-6)


def test_every_step_records_the_changed_register_before_and_after(vp_session):
    t = vp_session.trace(2)
    for k, st in enumerate(t.steps):
        for c in st.changes:
            assert np.array_equal(np.asarray(t.states[k][c.name]), np.asarray(c.before))
            assert np.array_equal(np.asarray(t.states[k + 1][c.name]), np.asarray(c.after))


def test_parallel_face_produces_nan_in_the_literal_listings():
    names = [str(PROG / f"listing_{n}.vpfrag") for n in
             ("reconstruct_normal", "compute_ray_parameter", "overwrite_negatives")]
    s = open_session(names, str(DATA / "cellproj_tet.npz"), str(DATA / "cellproj_parallel.json"))
    # Lanes 6..8 are face 2 (opposite vertex 2); their opposite faces include face 2 itself
    # for the vertex... find a lane whose stored normal is perpendicular to c[12] = (1, 0, 0).
    tex0 = np.load(DATA / "cellproj_tet.npz")["TEX0"]
    lane = int(np.flatnonzero(np.abs(tex0[:, 0]) < 1e-7)[0])
    t = s.trace(lane)
    rcp = next(st for st in t.steps if st.text.startswith("RCP R6.x"))
    assert "inf" in rcp.flags and np.isinf(rcp.changes[0].after[0])
    # what RCP read is the value before it: n . c[12] = +0
    assert rcp.reads[0][0] == "R6" and rcp.reads[0][1][0] == 0 and not np.signbit(rcp.reads[0][1][0])
    nan_steps = [st for st in t.steps if "nan" in st.flags]
    assert nan_steps and nan_steps[0].text.startswith("MAD R5, R10, -R5, R5")
    assert nan_steps[0].lines[0][0].endswith("listing_overwrite_negatives.vpfrag")


def test_fragment_chain_trace_matches_the_engines():
    s = open_session([str(PROG / "cellproj_geforce3.ts"), str(PROG / "cellproj_geforce3.rc")],
                     str(DATA / "fragments.npz"), None,
                     ["0=min:16", f"3={DATA / 'table.npz'}"])
    for engine in ("numpy", "numba"):
        run = s.run(engine=engine)
        for lane in range(s.n):
            t = s.trace(lane)
            assert np.array_equal(bits(t.outputs["out"]), bits(run["out"][lane]))
            # the texture shader's result is unit 3's step; the results show tex3 after the
            # combiners' register load (float precision: a clamp to [-1, 1])
            ts3 = next(st for st in t.steps if st.point == ("ts", 3)).changes[0].after
            assert np.array_equal(bits(ts3), bits(run["tex3"][lane]))
            assert np.array_equal(bits(t.outputs["tex3"]),
                                  bits(np.clip(run["tex3"][lane], -1, 1)))


def test_texture_shader_stage_values_are_the_dot_products():
    s = open_session([str(PROG / "cellproj_geforce3.ts"), str(PROG / "cellproj_geforce3.rc")],
                     str(DATA / "fragments.npz"), None, ["0=min:16:nearest", f"3={DATA / 'table.npz'}"])
    f = np.load(DATA / "fragments.npz")
    t = s.trace(1)
    m = t.states[-1]["tex0"]              # (m, m, 1) of the min texture
    tc0 = f["tex0"][1, :3].astype(np.float64)
    # nearest texel centre of a 16^3 minimum texture: min of the three centres, 8-bit
    centre = (np.floor(np.clip(tc0, 0, 1 - 1e-9) * 16) + 0.5) / 16
    assert m[0] == pytest.approx(np.round(centre.min() * 255) / 255, abs=1e-7)
    dots = {st.text: dict(st.details).get("dot") for st in t.steps if st.part == "ts"}
    t1 = f["tex1"][1, :3].astype(np.float64)
    assert float(dots["unit 1: DOT_PRODUCT"]) == pytest.approx(
        t1 @ np.array([m[0], m[1], m[2]], np.float64), rel=1e-6)


def test_ati_trace_matches_the_engines_and_the_minimum():
    s = open_session([str(PROG / "cellproj_radeon8500.afs")], str(DATA / "fragments.npz"), None,
                     [f"0={DATA / 'table.npz'}"])
    f = np.load(DATA / "fragments.npz")
    for engine in ("numpy", "numba"):
        run = s.run(engine=engine)
        for lane in range(s.n):
            t = s.trace(lane)
            assert np.array_equal(bits(t.outputs["r0"]), bits(run["r0"][lane]))
            r4 = next(st for st in t.steps if st.text.startswith("CND0 r4.sat")).changes[0].after
            assert r4[0] == pytest.approx(min(1.0, f["tex0"][lane, :3].min()), abs=1e-7)


def test_reads_are_the_values_before_the_instruction(vp_session):
    t = vp_session.trace(4)
    for k, st in enumerate(t.steps):
        for name, v in st.reads:
            key = name.split(" = ")[-1] if " = " in name else name
            if key in t.states[k]:
                assert np.array_equal(np.asarray(v), np.asarray(t.states[k][key]))
    mul = next(st for st in t.steps if st.text.startswith("MUL o[TEX0].xyz"))
    idx = int(np.load(DATA / "cellproj_tet.npz")["TEX0"][4, 2])
    assert mul.reads[1][0] == f"c[A0.x+18] = c[{18 + idx}]"
    assert np.array_equal(mul.reads[1][1], np.eye(4, dtype=np.float32)[idx])


def test_fmt_scalar_reads_back_to_the_same_float32():
    for x in np.float32([0.1, 1 / 3, 1e-30, 3.4e38, -2.5, 1e7, 123456.78]):
        assert np.float32(float(fmt_scalar(x))) == x
    assert fmt_scalar(np.float32(-0.0)) == "-0"
    assert fmt_scalar(np.float32(np.nan)) == "nan"
    assert fmt_scalar(np.float32(-np.inf)) == "-inf"


def test_register_names_resolve_as_written(vp_session):
    t = vp_session.trace(0)
    assert resolve_register(t, "r3.z") == ("R3", (2,))
    assert resolve_register(t, "o[tex0].xy") == ("o[TEX0]", (0, 1))
    assert resolve_register(t, "v[8]") == ("v[TEX0]", None)
    assert resolve_register(t, "A0.x") == ("A0.x", None)
    with pytest.raises(KeyError, match="no register"):
        resolve_register(t, "R12")
    with pytest.raises(KeyError, match="component"):
        resolve_register(t, "R3.q")


def test_cull_fragment_is_flagged_on_its_unit(tmp_path):
    prog = tmp_path / "cull.ts"
    prog.write_text("!!TS1.0\ncull_fragment(GEQUAL_TO_ZERO, GEQUAL_TO_ZERO, GEQUAL_TO_ZERO, "
                    "GEQUAL_TO_ZERO);\npass_through();\n")
    inputs = {"tex0": np.array([[0.5, 0.2, 0.0, 1.0], [0.5, -0.25, 0.0, 1.0]]),
              "tex1": np.array([[0.3, 0.4, 1.5, -1.0], [0.1, 0.2, 0.3, 0.4]])}
    s = open_session([str(prog)], inputs)
    kept, killed = s.trace(0), s.trace(1)
    assert not any("kill" in st.flags for st in kept.steps) and kept.outputs["keep"] == 1
    unit0 = killed.steps[0]
    assert "kill" in unit0.flags and unit0.events == ("fragment killed by unit 0 (CULL_FRAGMENT)",)
    assert killed.outputs["keep"] == 0
    # PASS_THROUGH clamps (s, t, r, q) to [0, 1]
    assert np.array_equal(kept.outputs["tex1"], np.float32([0.3, 0.4, 1.0, 0.0]))
    assert np.array_equal(s.run("numba")["keep"], [1.0, 0.0])


def test_out_of_range_relative_read_is_flagged(tmp_path):
    prog = tmp_path / "rel.vp"
    prog.write_text("!!VP1.0\nARL A0.x, v[TEX0].x;\nMOV R0, c[A0.x + 60];\n"
                    "MOV o[HPOS], R0;\nEND\n")
    s = open_session([str(prog)], {"TEX0": np.array([[33.0, 0, 0, 1], [37.5, 0, 0, 1]]),
                                   "OPOS": np.zeros((2, 4))},
                     {"c[93]": [1, 2, 3, 4]})
    ok, bad = s.trace(0), s.trace(1)
    assert np.array_equal(ok.outputs["o[HPOS]"], np.float32([1, 2, 3, 4]))
    mov = bad.steps[1]
    assert "oor" in mov.flags and "A0.x + offset = 97 is outside c[0..95]" in mov.events[0]
    assert mov.reads[0] == ("c[A0.x+60] (index 97, out of range)", mov.reads[0][1])
    assert np.array_equal(bad.outputs["o[HPOS]"], np.zeros(4, np.float32))


ARBFP = """!!ARBfp1.0
TEMP t, u;
PARAM half = {0.5, 0.5, 0.5, 0.5};
TEX t, fragment.texcoord[0], texture[0], 3D;
MUL u, t, half;
SUB u.x, u.x, fragment.color.primary.x;
KIL u;
MOV result.color, u;
END
"""


def test_arb_fragment_program_trace_matches_the_engines(tmp_path):
    prog = tmp_path / "t.fp"
    prog.write_text(ARBFP)
    f = np.load(DATA / "fragments.npz")
    col = f["col0"].copy()
    col[1, 0] = 0.0          # lane 1: u.x = m/2 >= 0, the fragment survives
    inputs = {"tex0": f["tex0"], "col0": col}
    s = open_session([str(prog)], inputs, None, ["0=min:16"])
    for engine in ("numpy", "numba"):
        run = s.run(engine=engine)
        for lane in range(s.n):
            t = s.trace(lane)
            assert np.array_equal(bits(t.outputs["result.color"]), bits(run["result.color"][lane]))
            assert t.outputs["keep"] == run["keep"][lane]
    t0, t1 = s.trace(0), s.trace(1)
    kil = t0.steps[3]
    assert kil.text.startswith("KIL") and "kill" in kil.flags and t0.outputs["keep"] == 0
    assert not any("kill" in st.flags for st in t1.steps) and t1.outputs["keep"] == 1
    # u = texel / 2, then u.x -= primary.x (reads come from the state before each step)
    sub = t0.steps[2]
    assert sub.reads[0] == ("u", sub.changes[0].before)       # the TEMP name, not t1
    assert sub.changes[0].after[0] == np.float32(sub.changes[0].before[0] - np.float32(0.4))
