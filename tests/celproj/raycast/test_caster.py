"""The multi-pass ray caster (celproj.raycast) against float64 ground truth: analytic
single-cell segments, the reference renderer, the pass limit, re-entry, early ray
termination, the early depth test, program diagnostics and engine identity."""
from __future__ import annotations

import numpy as np
import pytest

from celproj.mesh import generators
from celproj import raycast
from celproj.projection.camera import Camera
from celproj.mesh.connectivity import SEED_FACES
from celproj.optics.preintegration import build_table, table_error
from celproj.optics.transfer import default_tf
from gpuemu import ProgramError, arbfp, programs

SIZE = (32, 32)


def run(mesh, **kw):
    kw.setdefault("size", SIZE)
    kw.setdefault("table_format", "float32")
    kw.setdefault("engine", "numpy")
    return raycast.render_raycast(mesh, **kw)


def table_for(mesh, tf, n=64):
    return build_table(tf, "emission_absorption", n_s=n, n_l=n, l_max=mesh.max_edge_length(),
                       s_range=tf.domain)


@pytest.fixture(scope="module")
def box():
    return generators.box(3)


@pytest.fixture(scope="module")
def box_full(box):
    return run(box)


@pytest.fixture(scope="module")
def box_reference(box, box_full):
    from celproj.reference import render_reference
    return render_reference(box, box_full.camera, default_tf(box))


# ------------------------------------------------------------------ Table 1
def test_encode_mesh_holds_table_1_over_two_components():
    mesh = generators.box(2)
    enc = raycast.encode_mesh(mesh, cells_per_row=4)
    n = mesh.n_cells
    assert (enc.width, enc.height) == (4, 16) and n > enc.width   # far more than one row
    t = np.arange(n)
    col, row = t % 4, t // 4
    C = mesh.cells
    # positions relative to the bounding-box centre (float64, then float32)
    centre = 0.5 * (mesh.points.min(axis=0) + mesh.points.max(axis=0))
    assert np.array_equal(enc.origin, centre)
    P = mesh.points - centre
    for i in range(4):
        v = enc.vertices[i, row, col, :3]
        assert np.array_equal(v, P[C[:, i]].astype(np.float32))
        # v_{t,i} lies in face i, whose normal points away from the opposite vertex
        nrm = enc.normals[i, row, col, :3].astype(np.float64)
        face = P[C[:, SEED_FACES[i]]]                              # (n, 3, 3)
        e1, e2 = face[:, 1] - face[:, 0], face[:, 2] - face[:, 0]
        cross = np.cross(e1, e2)
        assert np.allclose(nrm, cross / np.linalg.norm(cross, axis=1)[:, None], atol=1e-6)
        opposite = P[C[:, (i + 3) % 4]]
        assert np.all(np.einsum("ij,ij->i", opposite - v, nrm) < 0)
        # a_{t,i}, f_{t,i}: the neighbour's face f has the same three vertices
        nb = enc.neighbours[i, row, col]
        a = enc.cell_of(nb[:, 0], nb[:, 1])
        f = nb[:, 2].astype(int)
        for k in np.flatnonzero(a >= 0):
            assert set(C[k, SEED_FACES[i]]) == set(C[a[k], SEED_FACES[f[k]]])
        # boundary faces are those no other cell shares
        keys = [tuple(sorted(C[k, SEED_FACES[i]])) for k in range(n)]
        all_faces = [tuple(sorted(C[k, SEED_FACES[j]])) for k in range(n) for j in range(4)]
        shared = np.array([all_faces.count(kk) == 2 for kk in keys])
        assert np.array_equal(a >= 0, shared)
    # s_t(x) = g_t . x + g^_t reproduces the vertex scalars, mapped to [0, 1] of s_range
    # (default the mesh's scalar range)
    lo, hi = mesh.scalars.min(), mesh.scalars.max()
    assert enc.s_range == (lo, hi)
    g = enc.scalar[0, row, col].astype(np.float64)
    for j in range(4):
        s = np.einsum("ij,ij->i", g[:, :3], P[C[:, j]]) + g[:, 3]
        assert np.allclose(s, (mesh.scalars[C[:, j]] - lo) / (hi - lo), atol=1e-5)
    assert np.array_equal(enc.scalar[0], enc.scalar[3])


def test_encode_mesh_limits():
    with pytest.raises(raycast.RaycastError, match="power of two"):
        raycast.encode_mesh(generators.box(2), cells_per_row=3)
    with pytest.raises(raycast.RaycastError, match="MAX_3D_TEXTURE_SIZE"):
        raycast.encode_mesh(generators.box(6), cells_per_row=1)       # 1080 rows > 512


# ------------------------------------------------------------------ one cell, analytic
def _analytic_single_tet(mesh, camera, tf, table):
    """Per pixel: the float64 segment through the one tetrahedron, looked up in the table.

    Rays are unprojected here from the camera (origin at the near plane or the eye)."""
    mv, pr = camera.modelview, camera.projection
    _, _, w, h = camera.viewport
    inv = np.linalg.inv(pr @ mv)
    xn = 2 * (np.arange(w) + 0.5) / w - 1
    yn = 2 * (np.arange(h) + 0.5) / h - 1
    X, Y = np.meshgrid(xn, yn)

    def unproject(z):
        p = np.stack([X, Y, np.full_like(X, z), np.ones_like(X)], -1) @ inv.T
        return p[..., :3] / p[..., 3:]

    near, far = unproject(-1.0), unproject(1.0)
    if abs(pr[3, 3]) < 0.5:                                     # perspective
        eye = np.linalg.inv(mv)[:3, 3]
        o = np.broadcast_to(eye, near.shape)
        d = near - o
    else:
        o, d = near, far - near
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    P = mesh.points[mesh.cells[0]]
    lam_in = np.full((h, w), -np.inf)
    lam_out = np.full((h, w), np.inf)
    for opp in range(4):
        face = [k for k in range(4) if k != opp]
        nrm = np.cross(P[face[1]] - P[face[0]], P[face[2]] - P[face[0]])
        if np.dot(nrm, P[opp] - P[face[0]]) > 0:
            nrm = -nrm                                           # outward
        den = d @ nrm
        lam = ((P[face[0]] - o) @ nrm) / den
        lam_in = np.where(den < 0, np.maximum(lam_in, lam), lam_in)
        lam_out = np.where(den > 0, np.minimum(lam_out, lam), lam_out)
    hit = lam_out > lam_in
    A = np.c_[P, np.ones(4)]
    coef = np.linalg.solve(A, mesh.scalars[mesh.cells[0]])
    s = lambda lam: (o + lam[..., None] * d) @ coef[:3] + coef[3]   # noqa: E731
    li, lo = np.where(hit, lam_in, 0), np.where(hit, lam_out, 0)
    val = table.lookup(s(li), s(lo), lo - li)
    return np.where(hit[..., None], val, 0.0), hit


@pytest.mark.parametrize("perspective", [None, 35.0])
def test_single_cell_matches_the_analytic_segment_through_the_table(perspective):
    mesh = generators.single_tetrahedron()
    tf = default_tf(mesh)
    res = run(mesh, perspective=perspective, view=(40.0, 25.0))
    want, hit = _analytic_single_tet(mesh, res.camera, tf, table_for(mesh, tf))
    assert hit.sum() > 100 and want[..., 3].max() > 0.5
    err = np.abs(res.pixels - want)
    # float32 geometry and texture filtering against float64: far below the table's own
    # error; at most a pixel's worth of silhouette disagreement (zero-length segments)
    inside = hit & (want[..., 3] > 1e-3)
    assert err[inside].max() < 2e-5
    assert err.max() < 2e-3
    rc = res.stats["raycast"]
    assert rc["passes"] == 1 and abs(rc["alive_per_pass"][0] - int(hit.sum())) <= 3


# ------------------------------------------------------------------ convex mesh
def test_convex_mesh_agrees_with_the_reference_to_the_tables_precision(box, box_full,
                                                                      box_reference):
    ref, st = box_reference
    tf = default_tf(box)
    e_table = table_error(table_for(box, tf), tf, n=4000)["max"]
    segs = st["segments_per_pixel"]
    err = np.abs(box_full.pixels - ref).max(axis=-1)
    bound = segs * e_table + 2e-5
    assert ref[..., 3].max() > 0.8
    assert np.all(err <= bound), float((err - bound).max())
    # and not by a wide margin of luck: the error is of the table's order somewhere
    assert err.max() > 0.05 * e_table


@pytest.mark.parametrize("kind", ["sliver", "needle"])
def test_degenerate_cells_do_not_pass_their_rounding_on(kind):
    # A tetrahedron split at a point 1e-12 from an edge (two slivers) or a vertex (three
    # needles): the degenerate cells' gradients are of order 1e12, so a scalar evaluated
    # there at a float32 point is off by far more than the TF's range. composite.fp takes
    # both scalars of a segment from the cell it lies in, so that error stays in the
    # degenerate cells' zero-length segments instead of becoming the next cell's s_f.
    from celproj.reference import render_reference
    from celproj.reports.stability import _split_tet

    m = _split_tet(kind, 1e-12)
    vol = np.abs(m.signed_volumes())
    assert vol.min() / vol.max() < 1e-10
    tf = default_tf(m)
    res = run(m, tf=tf)
    ref, st = render_reference(m, res.camera, tf)
    e_table = table_error(table_for(m, tf), tf, n=4000)["max"]
    err = np.abs(res.pixels - ref).max(axis=-1)
    bound = st["segments_per_pixel"] * e_table + 2e-5
    assert ref[..., 3].max() > 0.3
    assert np.all(err <= bound), float((err - bound).max())


@pytest.mark.parametrize("kind", ["tiny_scalar_range", "offset_1e6"])
def test_float32_keeps_the_variation_of_tiny_ranges_and_far_meshes(box, kind):
    # Scalars 1 + 1e-9 s (float32 rounds them all to 1.0) and a mesh 1e6 from the origin
    # (float32 positions keep 0.0625 there): the maps hold scalars mapped to [0, 1] and
    # positions relative to the mesh centre (float64 before float32), so the image agrees
    # with the float64 reference as well as the plain box's does.
    from celproj.mesh.tetmesh import TetMesh
    from celproj.reference import render_reference

    lo, hi = box.scalar_range
    pts, sc = box.points, box.scalars
    if kind == "tiny_scalar_range":
        sc = 1.0 + 1e-9 * (sc - lo) / (hi - lo)
        assert np.all(sc.astype(np.float32) == np.float32(1.0))
    else:
        pts = pts + 1.0e6
        # float32 would move vertices by 6 % of the 1/3 cell width
        assert np.abs(pts.astype(np.float32) - pts).max() > 0.02
    m = TetMesh(pts, box.cells, sc, {}, "scalar", kind)
    tf = default_tf(m)
    res = run(m, tf=tf)
    ref, st = render_reference(m, res.camera, tf)
    e_table = table_error(table_for(m, tf), tf, n=4000)["max"]
    err = np.abs(res.pixels - ref).max(axis=-1)
    bound = st["segments_per_pixel"] * e_table + 2e-5
    assert ref[..., 3].max() > 0.8
    assert np.all(err <= bound), float((err - bound).max())


def test_the_query_stops_when_no_ray_advanced(box, box_full, box_reference):
    _, st = box_reference
    rc = box_full.stats["raycast"]
    segs = st["segments_per_pixel"]
    assert rc["stop"] == "complete"
    assert abs(rc["passes"] - int(segs.max())) <= 1
    alive = np.array(rc["alive_per_pass"])
    assert np.all(np.diff(alive) <= 0) and alive[-1] > 0
    # rays alive in pass k = rays with more than k cells on them (up to silhouette pixels)
    want = np.array([np.count_nonzero(segs > k) for k in range(alive.size)])
    assert np.all(np.abs(alive - want) <= 0.02 * segs.size)
    # enter_cell, enter_point, mask; four per pass; the last advance that finds no ray
    assert rc["rendering_passes"] == 3 + 4 * rc["passes"] + 1


def test_pass_limit_leaves_exactly_the_unfinished_rays_incomplete(box, box_full,
                                                                   box_reference):
    k = 4
    seen = {}

    def record(frame):
        if frame.passes == k:
            seen["image"] = frame.image().copy()
            seen["flags"] = frame.cells()[..., 3].copy()

    full = run(box, on_pass=record)
    assert np.array_equal(full.pixels, box_full.pixels)
    part = run(box, max_passes=k)
    assert part.stats["raycast"]["stop"] == "pass limit" and part.stats["raycast"]["passes"] == k
    assert np.array_equal(part.pixels, seen["image"])
    done = seen["flags"] < 0
    assert np.array_equal(part.pixels[done], full.pixels[done])
    assert np.all(part.pixels[~done][:, 3] < full.pixels[~done][:, 3])
    # the unfinished rays are those with more than k cells (reference), up to silhouettes
    segs = box_reference[1]["segments_per_pixel"]
    assert np.count_nonzero((segs > k) != ~done) <= 0.02 * segs.size
    assert np.count_nonzero(~done) > 50


def test_time_limit_zero_renders_no_pass(box):
    res = run(box, time_limit=0.0)
    assert res.stats["raycast"]["stop"] == "time limit"
    assert res.stats["raycast"]["passes"] == 0 and not res.pixels.any()


# ------------------------------------------------------------------ non-convex mesh
def test_nonconvex_mesh_with_and_without_reentry():
    from celproj.reference import render_reference

    mesh = generators.notched_box(4)
    on = run(mesh, view=(90.0, 10.0))
    off = run(mesh, view=(90.0, 10.0), reentry=False)
    ref, st = render_reference(mesh, on.camera, default_tf(mesh))
    tf = default_tf(mesh)
    e_table = table_error(table_for(mesh, tf), tf, n=4000)["max"]
    segs = st["segments_per_pixel"]
    err_on = np.abs(on.pixels - ref).max(axis=-1)
    assert np.all(err_on <= segs * e_table + 2e-5)
    again = st["entries"] > 1
    assert again.sum() > 20 and on.stats["raycast"]["reentry_rounds"] >= 1
    assert abs(sum(on.stats["raycast"]["rays_reentered"]) - int(again.sum())) <= \
        0.02 * again.size
    # without re-entry: rays that enter once are bit-identical, the others miss the far part
    once = st["entries"] == 1
    assert np.array_equal(on.pixels[once], off.pixels[once])
    err_off = np.abs(off.pixels - ref).max(axis=-1)
    assert err_off[again].mean() > 20 * e_table
    assert off.stats["left_out"] and not on.stats["left_out"]


# ------------------------------------------------------------------ options
def test_early_depth_test_gives_the_same_image_for_less_work(box, box_full):
    off = run(box, early_depth_test=False)
    assert np.array_equal(off.pixels, box_full.pixels)
    a, b = box_full.stats["raycast"], off.stats["raycast"]
    assert a["fragments_shaded"]["advance"] < b["fragments_shaded"]["advance"]
    # with the mask every rectangle of steps 2-3 shades only the live rays
    assert a["fragments_shaded"]["advance"] == sum(a["alive_per_pass"])
    assert b["fragments_shaded"]["advance"] == SIZE[0] * SIZE[1] * (b["passes"] + 1)


def test_early_ray_termination(box, box_full):
    thr = 0.6
    res = run(box, opacity_threshold=thr)
    full = box_full.pixels
    below = full[..., 3] < thr
    assert np.array_equal(res.pixels[below], full[below])
    stopped = ~below
    assert stopped.sum() > 20
    a = res.pixels[stopped][:, 3]
    assert np.all(a >= thr) and np.all(a <= full[stopped][:, 3])
    # what is left out is at most the transmittance at the stop
    assert np.all(np.abs(res.pixels[stopped] - full[stopped]) <= (1 - a)[:, None] + 1e-6)
    assert res.stats["raycast"]["instructions_total"] < \
        box_full.stats["raycast"]["instructions_total"]
    assert any("early ray termination" in n for n in res.stats["notes"])


def test_cell_layout_does_not_change_the_image(box, box_full):
    res = run(box, cells_per_row=2)
    assert res.stats["settings"]["cell_textures"][:2] == [2, 128]
    assert np.array_equal(res.pixels, box_full.pixels)


def test_rgba8_table_error_is_bounded_by_its_quantization(box, box_full, box_reference):
    ref, st = box_reference
    res = run(box, table_format="rgba8")
    err = np.abs(res.pixels - ref).max(axis=-1)
    e_float = np.abs(box_full.pixels - ref).max(axis=-1)
    # an 8-bit table adds at most half a step per segment
    assert np.all(err <= e_float + st["segments_per_pixel"] * 0.5 / 255 + 1e-6)


def test_bad_arguments(box):
    with pytest.raises(raycast.RaycastError, match="emission-absorption"):
        run(box, model="mip")
    with pytest.raises(raycast.RaycastError, match="power of two"):
        run(box, table_size=48)
    with pytest.raises(raycast.RaycastError, match="max_passes"):
        run(box, max_passes=-1)
    with pytest.raises(raycast.RaycastError, match="viewport"):
        run(box, camera=Camera(np.eye(4), np.eye(4), (2, 0, 8, 8)))


# ------------------------------------------------------------------ programs
def test_programs_assemble_and_name_the_reports_step():
    progs = raycast.load_programs()
    assert tuple(progs) == raycast.PROGRAMS
    for name, fp in progs.items():
        text = programs.read(f"kraus2002/{name}.fp")
        assert text.startswith("!!ARBfp1.0\n# kraus2002/")
        assert "Step" in text or "early depth test" in text
        r = fp.resources
        lim = arbfp.LIMITS["radeon9700"]
        assert r["instructions"] <= lim.max_instructions
        assert r["tex_indirections"] <= lim.max_tex_indirections
        assert not fp.program.writes_depth          # every pass may be depth-tested early
    # the README's table states the resources as they are
    readme = programs.read("kraus2002/README.md")
    for name, fp in progs.items():
        r = fp.resources
        row = f"| `{name}.fp` | {r['alu_instructions']} | {r['tex_instructions']} | " \
              f"{r['instructions']} | {r['tex_indirections']} | {r['temporaries']} |"
        assert row in readme, row


def test_programs_diagnostics_under_the_spec_minimum():
    with pytest.raises(ProgramError) as exc:
        raycast.load_programs("minimum")
    msg = str(exc.value)
    assert "kraus2002/" in msg and "error:" in msg and "texture image unit" in msg


def test_engines_bit_identical():
    mesh = generators.box(2)
    a = run(mesh, size=(20, 20), engine="numpy", perspective=30.0)
    b = run(mesh, size=(20, 20), engine="numba", perspective=30.0)
    c = run(mesh, size=(20, 20), engine="fused", perspective=30.0)
    assert a.pixels[..., 3].max() > 0.3
    assert np.array_equal(a.pixels.view(np.uint32), b.pixels.view(np.uint32))
    assert np.array_equal(a.pixels.view(np.uint32), c.pixels.view(np.uint32))
    assert a.stats["raycast"]["alive_per_pass"] == b.stats["raycast"]["alive_per_pass"] \
        == c.stats["raycast"]["alive_per_pass"]
    assert a.stats["raycast"]["fragments_shaded"] == c.stats["raycast"]["fragments_shaded"]
    # the fused engine ran the ARB fragment programs' draws as lanes of its routines
    assert c.stats["engines"].get("fused", 0) > 0, c.stats["engines"]
    assert set(b.stats["engines"]) == {"numba"}, b.stats["engines"]


# ------------------------------------------------------------------ the CLI path
def test_cli_options_and_the_renderer_path(box, box_full):
    import argparse

    from celproj.projection.renderer import Renderer
    from celproj.errors import RenderError

    ap = argparse.ArgumentParser()
    raycast.add_arguments(ap)
    args = ap.parse_args(["--max-passes", "3", "--time-limit", "9.5", "--table-format",
                          "float32", "--no-early-depth"])
    opts = raycast.options_from_args(args)
    assert opts["max_passes"] == 3 and opts["time_limit"] == 9.5
    assert opts["reentry"] and not opts["early_depth_test"]
    opts.update(max_passes=None, time_limit=None, early_depth_test=True)
    res = raycast.render_for_path(Renderer(box), size=SIZE, engine="numpy", progress=None,
                                  iso=None, **opts)
    assert np.array_equal(res.pixels, box_full.pixels)
    assert res.stats["counts"]["front_faces"] == res.stats["counts"]["boundary_faces"] > 0
    assert res.stats["counts"]["fragments"] > 0
    with pytest.raises(RenderError, match="does not use iso"):
        raycast.render_for_path(Renderer(box), size=SIZE, engine="numpy", iso=[0.5])


def test_rays_along_mesh_edges():
    """View (0, 0) looks along -y: the centre pixel's ray of a 33 x 33 image runs along the
    grid edges through the box's centre vertex, where the denominators of several faces
    vanish; the walk must neither stall nor lose the ray."""
    from celproj.reference import render_reference

    mesh = generators.box(2)
    res = run(mesh, size=(33, 33), view=(0.0, 0.0))
    ref, _ = render_reference(mesh, res.camera, default_tf(mesh))
    err = np.abs(res.pixels - ref).max(axis=-1)
    assert ref[16, 16, 3] > 0.3
    assert err[16, 16] < 2e-3 and err.max() < 5e-3
    assert res.stats["raycast"]["rays"]["stuck"] == 0
    assert res.stats["raycast"]["rays"]["unfinished"] == 0


# ------------------------------------------------------------------ folds of the boundary
def _fold_camera(edge_offset: float, n: int = 16) -> Camera:
    """An orthographic n x n view of ``notched_box(4)`` along r = (-1, 0.13, -1)/|.|, shifted so
    that the centres of pixel column n/2 pass ``edge_offset`` subpixel units (1/256 pixel) on
    the floor's side of the slot's reflex edge x = 0.75, z = 0.5. Those rays leave the mesh
    through the slot's wall (back-facing) just before the edge and re-enter through its floor
    (front-facing) just after it: a fold of the boundary."""
    r = np.array([-1.0, 0.13, -1.0])
    r /= np.linalg.norm(r)
    z = -r
    x = np.cross((0.0, 1.0, 0.0), z)
    x /= np.linalg.norm(x)
    mv = np.eye(4)
    mv[:3, :3] = np.stack([x, np.cross(z, x), z])
    mv[:3, 3] = -mv[:3, :3] @ np.full(3, 0.5) - (0.0, 0.0, 3.0)
    pr = np.diag([1.0, 1.0, -0.5, 1.0])                      # glOrtho(-1, 1, -1, 1, 1, 5)
    pr[2, 3] = -1.5

    def xw(p):                                             # window x at shift 0
        return ((pr @ mv @ np.r_[p, 1.0])[0] + 1.0) * n / 2
    edge, floor = xw([0.75, 0.5, 0.5]), xw([0.5, 0.5, 0.5])
    side = np.sign(floor - edge)
    # pixel centre n/2 + 0.5 = edge + side * offset / 256
    pr[0, 3] = (n / 2 + 0.5 - side * edge_offset / 256.0 - edge) * 2.0 / n
    return Camera(mv, pr, (0, 0, n, n))


def test_boundary_edge_neighbours_pair_the_triangles_of_each_edge():
    tri = np.array([[0, 1, 2], [0, 3, 1], [1, 3, 2], [0, 2, 3], [4, 5, 6]])
    nb = raycast.boundary_edge_neighbours(tri)
    # the four faces of tetrahedron (0, 1, 2, 3): edge j of triangle k runs from vertex j to
    # j + 1, e.g. (0, 1) of triangle 0 is (1, 0) of triangle 1
    expect = np.array([[1, 2, 3], [3, 2, 0], [1, 3, 0], [0, 2, 1], [-1, -1, -1]])
    assert np.array_equal(nb, expect)
    # a non-manifold edge (three triangles) has no partner
    nb3 = raycast.boundary_edge_neighbours(np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]]))
    assert np.all(nb3[:, 0] == -1)


def test_widened_boundary_moves_only_fold_edges_by_delta():
    mesh = generators.notched_box(4)
    enc = raycast.encode_mesh(mesh)
    cam = _fold_camera(0.03)
    delta = 2.0 / 256
    wide = raycast.widened_boundary(enc, cam, delta).reshape(-1, 3, 3).astype(np.float64)
    orig = enc.boundary_positions.reshape(-1, 3, 3).astype(np.float64)
    M = cam.projection @ cam.modelview
    M = M @ np.block([[np.eye(3), enc.origin[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]])

    def window(p):
        c = np.concatenate([p, np.ones(p.shape[:-1] + (1,))], -1) @ M.T
        return (c[..., :2] / c[..., 3:] + 1.0) * 8.0
    a, b = window(orig), window(wide)
    # the moved vertices stay in their triangle's plane (model space)
    nrm = np.cross(orig[:, 1] - orig[:, 0], orig[:, 2] - orig[:, 0])
    assert np.abs(np.einsum("ij,ikj->ik", nrm, wide - orig[:, :1])).max() < 1e-6
    # each edge line moved outwards by 0 or delta pixels; only front-facing triangles moved
    area = ((a[:, 1, 0] - a[:, 0, 0]) * (a[:, 2, 1] - a[:, 0, 1]) -
            (a[:, 1, 1] - a[:, 0, 1]) * (a[:, 2, 0] - a[:, 0, 0]))
    moved = np.zeros(a.shape[:2])
    for j in range(3):
        p0, p1 = a[:, j], a[:, (j + 1) % 3]
        d = p1 - p0
        out = np.stack([d[:, 1], -d[:, 0]], -1) / np.linalg.norm(d, axis=1)[:, None]
        out *= np.sign(area)[:, None]
        moved[:, j] = np.einsum("ij,ij->i", b[:, j] - p0, out)      # vertex j on edge j
    assert np.all((np.abs(moved) < 1e-4) | (np.abs(moved - delta) < 1e-4))
    fold = np.abs(moved - delta) < 1e-4
    assert fold.any() and np.all(area[fold.any(axis=1)] > 0)
    # the fold edges lie on the slot's two reflex edges (x = 0.25 or 0.75, z = 0.5)
    k, j = np.nonzero(fold)
    for e in (orig[k, j], orig[k, (j + 1) % 3]):
        g = e + enc.origin
        assert np.allclose(g[:, 2], 0.5) and np.all(np.isclose(g[:, 0], 0.25) |
                                                     np.isclose(g[:, 0], 0.75))


def test_rays_at_a_fold_of_the_boundary_reenter():
    """Pixel centres 0.03 subpixel units on the floor's side of the reflex edge: the exact ray
    re-enters the mesh there, but the snapped floor triangle leaves them out (the edge is its
    right edge, so the tie falls outside). With the fold edges widened the rays are restarted
    and the image agrees with the reference (the default scene had three such pixels, errors
    0.74, 0.58 and 0.06)."""
    from celproj.reference import render_reference

    mesh = generators.notched_box(4)
    cam = _fold_camera(0.03)
    on = run(mesh, camera=cam)
    off = run(mesh, camera=cam, conservative_entry=False)
    ref, st = render_reference(mesh, cam, default_tf(mesh))
    tf = default_tf(mesh)
    e_table = table_error(table_for(mesh, tf), tf, n=4000)["max"]
    col = st["entries"][:, 8] == 2
    assert col.sum() >= 4                              # the rays through the fold re-enter
    err_on = np.abs(on.pixels - ref).max(axis=-1)
    err_off = np.abs(off.pixels - ref).max(axis=-1)
    assert np.all(err_on <= st["segments_per_pixel"] * e_table + 2e-5)
    # without the widening the same rays stop at the fold (what the fix removes)
    assert np.all(err_off[col, 8] > 0.02) and err_off[col, 8].max() > 0.08
    assert on.stats["settings"]["conservative_entry"] and \
        not off.stats["settings"]["conservative_entry"]
