"""Edge artifacts (celproj.projection.edges): the program rewrite and its attributes against float64
geometry, and the artifacts reproduced and removed in renders (thickness per pixel against the
exact ray length through a box; an isosurface hidden behind one showing through)."""
import numpy as np
import pytest

import celproj
from celproj.projection import edges
from celproj.mesh import generators
from celproj.projection.attributes import build_arrays
from celproj.optics.transfer import TransferFunction
from gpuemu import programs, vp
from tests.celproj.projection.test_models_iso import rays

# ------------------------------------------------------------------------------ the rewrite


def test_rewrite_errors_are_clear():
    with pytest.raises(ValueError, match=r"x\.vp: the edge fix needs exactly one routing "
                       r"instruction 'MUL <dst>, R5\.x, c\[A0\.x \+ 18\];' \(found 0\)"):
        edges.apply_edge_fix("!!VP1.0\nMOV o[HPOS], v[OPOS];\nEND\n", source="x.vp")
    busy = programs.read("weiler2002/cellproj.vp").replace(
        "END", "".join(f"MOV R{k}, c[0];\n" for k in range(12)) + "END")
    with pytest.raises(ValueError, match="two temporary registers"):
        edges.apply_edge_fix(busy)
    no_tex3 = programs.read("weiler2002/cellproj.vp").replace(
        "MUL o[TEX3].x, v[TEX0].w, c[8].y;", "MOV o[TEX3].x, c[8].y;")
    with pytest.raises(ValueError, match="centred length axis needs exactly one"):
        edges.apply_edge_fix(no_tex3)
    text = edges.apply_edge_fix(no_tex3, centred_length_axis=False)
    vp.assemble(text, "no_tex3.vp")
    assert "c[9].z" not in text and "c[9].x" in text


def random_tets(rng, k):
    out = []
    while len(out) < k:
        X = rng.normal(size=(4, 3))
        if abs(np.linalg.det(X[1:] - X[0])) > 0.3:
            out.append(X)
    return out


@pytest.mark.parametrize("engine", ["numpy", "numba"])
def test_fixed_program_routes_constant_invalid_components(engine):
    """Per vertex of every face of random cells: component k of o[TEX0] is (1 - 1/n) lambda_k +
    scale/(2n) with lambda_k the float64 ray parameter of face G_k at that vertex (0 at the
    two vertices on G_k) when G_k is a leaving face, else the invalid value at all three."""
    n = 32
    text = edges.apply_edge_fix(programs.read("weiler2002/cellproj.vp"))
    prog = vp.assemble(text, "fixed.vp")
    rng = np.random.default_rng(5)
    from celproj.mesh.tetmesh import TetMesh
    for X in random_tets(rng, 6):
        cells = np.array([[0, 1, 2, 3]])
        if np.linalg.det(X[1:] - X[0]) < 0:
            cells = np.array([[0, 2, 1, 3]])
        mesh = TetMesh(X, cells, rng.uniform(0, 1, 4))
        arr = build_arrays(mesh)
        e = rng.normal(size=3)
        e /= np.linalg.norm(e)
        r = -e
        params = np.zeros((96, 4), np.float32)
        params[0:4] = np.eye(4)
        params[8] = (1000, 1, 0, 0)
        params[11] = (-1, -1, 1, 0)
        params[12, :3] = e
        params[18:21, :3] = np.eye(3)
        params[9] = edges.edge_fix_parameters(n)[9]
        ins = {"OPOS": arr.position, "COL0": arr.color, "TEX0": arr.texcoord}
        for a, v in edges.edge_fix_attributes(arr).items():
            ins[a] = v
        out = prog.run(ins, params, engine=engine, outputs=["TEX0"])["TEX0"].astype(np.float64)
        out = out.reshape(-1, 3, 4)
        scale = arr.texcoord[0, 3].astype(np.float64)
        pos = arr.position.reshape(-1, 3, 4)[..., :3].astype(np.float64)
        for f in range(4):
            W = pos[f]                                  # the triangle's vertices w_0, w_1, w_2
            for k in range(3):
                # face G_k: through the two vertices of F other than w_k and the fourth vertex
                others = [W[j] for j in range(3) if j != k]
                fourth = [x for x in X if not any(np.allclose(x, w) for w in W)][0]
                nrm = np.cross(others[1] - others[0], fourth - others[0])
                if nrm @ (W[k] - others[0]) > 0:
                    nrm = -nrm                          # outward: w_k on the inside
                leaving = nrm @ r > 0
                for j in range(3):
                    if leaving:
                        lam = (nrm @ others[0] - nrm @ W[j]) / (nrm @ r) if j == k else 0.0
                        want = (1 - 1 / n) * lam + scale / (2 * n)
                        tol = 1e-4 * max(1.0, abs(lam))
                    else:
                        want = (1 - 1 / n) * 1000 + scale / (2 * n)
                        tol = 1e-3
                    assert out[f, j, k] == pytest.approx(want, abs=tol), (f, j, k, leaving)
        np.testing.assert_array_equal(out[..., 3], scale.astype(np.float32))


def test_attributes_are_outward_unit_normals():
    mesh = generators.box(2, jitter=0.1, seed=3)
    arr = build_arrays(mesh)
    att = edges.edge_fix_attributes(arr)
    assert sorted(att) == [9, 10, 11]
    pos = arr.position.reshape(mesh.n_cells, 4, 3, 4)[..., :3].astype(np.float64)
    for cell in range(0, mesh.n_cells, 7):
        P = mesh.points[mesh.cells[cell]]
        for f in range(4):
            W = pos[cell, f]
            for k in range(3):
                nrm = att[9 + k].reshape(mesh.n_cells, 4, 3, 4)[cell, f, :, :3].astype(np.float64)
                assert np.allclose(nrm, nrm[0])           # the same at the three vertices
                assert np.linalg.norm(nrm[0]) == pytest.approx(1, abs=1e-6)
                # G_k contains the other two vertices of F; the cell lies on its negative side
                others = [W[j] for j in range(3) if j != k]
                assert abs(nrm[0] @ (others[1] - others[0])) < 1e-5
                assert np.all((P - others[0]) @ nrm[0] < 1e-6)
                assert (W[k] - others[0]) @ nrm[0] < -1e-3


def test_centred_min_texture_is_exact_at_the_ends():
    from gpuemu import gl
    t = edges.make_centred_min_texture(16, gl.LINEAR)
    n = 16
    # coordinate (1 - 1/n) x + 1/(2n) reads min(x...) exactly at texel centres, 0 and 1 included
    for k in (0, 3, 7, 15):
        x = k / (n - 1)
        u = (1 - 1 / n) * x + 0.5 / n
        got = t.sample(np.float32([[u, u, u], [u, 1.0, 7.0]]))[:, 0]
        assert np.all(np.abs(got - x) <= 0.5 / 255 + 1e-6)      # RGB8 rounding only
    # invalid (> 1) clamps to 1 exactly, a zero parameter gives 0 exactly
    got = t.sample(np.float32([[5.0, 5.0, 5.0], [0.5 / n, 0.7, 5.0]]))[:, 0]
    assert got[0] == 1.0 and got[1] == 0.0


# ------------------------------------------------------------------------------ renders

def thickness_render(path, fix, size=64, view=(30.0, 25.0)):
    """Emission of a constant field with c tau = 0.5: pixel = 0.5 x ray length in the box."""
    mesh = generators.box(2, field=lambda x, y, z: 0.5 + 0.0 * x)
    tf = TransferFunction([0.0, 1.0], [[1, 1, 1], [1, 1, 1]], [0.5, 0.5])
    r = celproj.render(mesh, size=(size, size), path=path, model="emission", tf=tf, view=view,
                       zoom=1.2, edge_fix=fix)
    o, d = rays(r.camera, size, size)
    with np.errstate(divide="ignore", invalid="ignore"):
        t0, t1 = (0 - o) / d, (1 - o) / d
    L = np.clip(np.maximum(t0, t1).min(axis=1) - np.minimum(t0, t1).max(axis=1), 0, None)
    return r.pixels[..., 0].astype(np.float64).ravel() / 0.5, L


@pytest.mark.parametrize("path", ["geforce3", "radeon8500", "float"])
def test_thickness_error_before_and_after_the_fix(path):
    got_off, L = thickness_render(path, "off")
    got_on, _ = thickness_render(path, "on")
    assert np.all(np.isfinite(got_off)) and np.all(np.isfinite(got_on))
    err_off = np.abs(got_off - L)
    err_on = np.abs(got_on - L)
    assert L.max() > 1.0                                     # rays through several cells
    # before: the slides' trick loses (or, on the GeForce3, gains) thickness along edges
    assert err_off.max() > 0.05
    # after: only the min texture's interior kink, the table's 8-bit texels summed in the 8-bit
    # framebuffer remain (both cards use the texel-centred length axis); float: attribute
    # rounding at 8-bit sub-pixel snapping near grazing faces
    bound = {"geforce3": 0.03, "radeon8500": 0.03, "float": 2e-3}[path]
    assert err_on.max() < bound < err_off.max()


def test_isosurface_behind_shows_through_the_edges_without_the_fix():
    # s = x, iso 0.3 (red) behind 0.6 (blue) seen from +x: rays along the grid lines meet
    # edges between two front faces of one cell, get a zero-length segment, miss the blue
    # surface, and the red one behind shows through
    mesh = generators.box(3, field=lambda x, y, z: x)
    cols = [(1.0, 0.0, 0.0), (0.0, 0.0, 1.0)]
    out = {}
    for fix in ("off", "on"):
        r = celproj.render(mesh, size=(40, 40), path="geforce3", model="iso", iso=[0.3, 0.6],
                           view=(90.0, 0.0), model_options={"colors": cols}, edge_fix=fix)
        out[fix] = (r.pixels[..., 3] > 0.5) & (r.pixels[..., 0] > 0.5)
        o, _ = rays(r.camera, 40, 40)
    assert out["off"].sum() > 0 and out["on"].sum() == 0
    # every red pixel lies on the projection of an edge of the grid (y or z on a grid line,
    # or on a face diagonal y + z or y - z = grid value: the 5-tet split's edges)
    y, z = o[:, 1].reshape(40, 40)[out["off"]], o[:, 2].reshape(40, 40)[out["off"]]
    near = lambda v: np.abs(v * 3 - np.round(v * 3)) < 0.02
    assert np.all(near(y) | near(z) | near(y + z) | near(y - z))


@pytest.mark.parametrize("name", ["cellproj.vp", "cellproj_depthcue.vp", "isolit1", "isolit25",
                                  "cellproj_radeon8500.vp"])
@pytest.mark.parametrize("radeon", [False, True])
def test_every_model_program_takes_the_fix(name, radeon):
    from celproj.projection.models.iso import isolit_program
    from celproj.projection.paths.radeon8500 import radeon_vertex_program
    if name == "cellproj_radeon8500.vp" and not radeon:
        pytest.skip("the shipped Radeon program is only used on the Radeon path")
    text = isolit_program(int(name[6:])) if name.startswith("isolit") else \
        programs.read("weiler2002/" + name)
    if radeon and name != "cellproj_radeon8500.vp":
        text = radeon_vertex_program(text)
    fixed = edges.apply_edge_fix(text, centred_min_texture=not radeon,
                                 centred_length_axis=True)
    prog = vp.assemble(fixed, name)
    assert set(prog.used_attribs) == {0, 3, 8, 9, 10, 11}
    assert len(prog.program.instructions) <= 128


@pytest.mark.parametrize("text_name", ["weiler2002/cellproj_radeon8500.afs",
                                       "weiler2002/cellproj_modulate_radeon8500.afs"])
def test_centred_length_afs_adds_the_offset(text_name):
    from gpuemu import afs
    from tests.gpuemu.afs._fake import CoordTexture
    prog = afs.assemble(edges.centred_length_afs(programs.read(text_name)), text_name)
    n, nl = 64, 16
    rng = np.random.default_rng(2)
    t0 = np.zeros((n, 4), np.float32)
    t0[:, :3] = rng.uniform(0, 1.2, (n, 3))
    t1 = np.zeros((n, 4), np.float32)
    t3 = np.zeros((n, 4), np.float32)
    k = rng.uniform(0.2, 1.0, n)
    t3[:, 0] = (1 - 1 / nl) * k
    t3[:, 2] = 0.5 / nl
    table = CoordTexture(clamp=False)
    for engine in ("numpy", "numba"):
        prog.run({0: t0, 1: t1, 3: t3}, {0: table}, engine=engine,
                 colors={"primary": np.ones((n, 4), np.float32),
                         "secondary": np.zeros((n, 4), np.float32)})
    m = np.clip(t0[:, :3].astype(np.float64).min(axis=1), 0, 1)
    want = t3[:, 0].astype(np.float64) * m + 0.5 / nl
    for call in table.calls:
        np.testing.assert_allclose(call[:, 2].astype(np.float64), want, atol=1e-6)


@pytest.mark.parametrize("radeon", [False, True])
def test_fixed_program_engines_bit_identical(radeon):
    from celproj.projection.paths.radeon8500 import radeon_vertex_program
    from tests.celproj.projection.test_models_iso import _random_params, _random_vertex_inputs
    text = programs.read("weiler2002/cellproj.vp")
    if radeon:
        text = radeon_vertex_program(text)
    prog = vp.assemble(edges.apply_edge_fix(text, centred_min_texture=not radeon))
    rng = np.random.default_rng(10)
    ins, params = _random_vertex_inputs(rng, 300), _random_params(rng)
    params[9] = edges.edge_fix_parameters(32, 16)[9]
    a = prog.run(ins, params, engine="numpy")
    b = prog.run(ins, params, engine="numba")
    for k in a:
        np.testing.assert_array_equal(a[k].view(np.uint32), b[k].view(np.uint32))


@pytest.mark.parametrize("fix", [False, True])
def test_shipped_radeon_program_equals_the_generated_division(fix):
    # The Radeon path loads programs/weiler2002/cellproj_radeon8500.vp for cellproj.vp; the
    # generator (radeon_vertex_program) remains for the models' own programs. Same float32
    # operations (RCP of scale, MUL), so the same bits, with and without the edge fix.
    from celproj.projection.paths.radeon8500 import SHIPPED, radeon_vertex_program
    from tests.celproj.projection.test_models_iso import _random_params, _random_vertex_inputs
    texts = [programs.read(SHIPPED), radeon_vertex_program(programs.read("weiler2002/cellproj.vp"))]
    if fix:
        texts = [edges.apply_edge_fix(t, centred_min_texture=False, centred_length_axis=True)
                 for t in texts]
    progs = [vp.assemble(t) for t in texts]
    rng = np.random.default_rng(11)
    ins, params = _random_vertex_inputs(rng, 400), _random_params(rng)
    params[9] = edges.edge_fix_parameters(32, 16)[9]
    a, b = (p.run(ins, params, engine="numba") for p in progs)
    assert set(a) == set(b)
    for k in a:
        # o[TEX0].q: 1 in the shipped program, scale in cellproj.vp; the ATI program reads
        # t0.str only, so q reaches nothing
        cols = slice(0, 3) if k == "TEX0" else slice(None)
        np.testing.assert_array_equal(a[k][:, cols].view(np.uint32),
                                      b[k][:, cols].view(np.uint32))
    np.testing.assert_array_equal(a["TEX0"][:, 3], 1.0)


@pytest.mark.parametrize("fix", ["off", "on"])
def test_radeon_images_from_the_shipped_and_the_generated_program_agree(fix, monkeypatch):
    from celproj.projection.paths import radeon8500
    mesh = generators.box(2)
    a = celproj.render(mesh, size=(20, 20), path="radeon8500", edge_fix=fix)
    monkeypatch.setattr(radeon8500, "_PLAIN", "none")            # force the generator
    b = celproj.render(mesh, size=(20, 20), path="radeon8500", edge_fix=fix)
    assert "(t0 divided by scale)" in b.stats["settings"]["vertex_program"]
    assert a.stats["counts"]["fragments"] > 100
    np.testing.assert_array_equal(a.pixels.view(np.uint32), b.pixels.view(np.uint32))


def test_radeon_render_uses_the_shipped_program_and_the_centred_length_axis():
    mesh = generators.box(2)
    for fix, afs_name in (("off", "cellproj_radeon8500.afs"),
                          ("on", "cellproj_radeon8500_edgefix.afs")):
        s = celproj.render(mesh, size=(8, 8), path="radeon8500", edge_fix=fix).stats["settings"]
        assert s["vertex_program"].startswith("weiler2002/cellproj_radeon8500.vp")
        assert s["path_setup"]["fragment_shader"] == "weiler2002/" + afs_name
