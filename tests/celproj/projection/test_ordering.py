import numpy as np
import pytest

from celproj.mesh.generators import box, hollow_box, notched_box
from celproj.mesh.tetmesh import TetMesh
from celproj.projection.ordering import (centroid_order, face_relations, needs_ordering,
                                         order_violations, ray_order_errors, visibility_order)


def two_tets():
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]], float)
    return TetMesh(pts, [[0, 1, 2, 3], [1, 2, 3, 4]], np.zeros(5))


def test_two_cells_analytic():
    m = two_tets()
    # looking along +(1,1,1): cell 1 (containing (1,1,1)) is behind, drawn first
    assert visibility_order(m, direction=[1, 1, 1]).order.tolist() == [1, 0]
    assert visibility_order(m, direction=[-1, -1, -1]).order.tolist() == [0, 1]
    assert visibility_order(m, eye=[-5, -5, -5]).order.tolist() == [1, 0]
    assert visibility_order(m, eye=[5, 5, 5]).order.tolist() == [0, 1]
    rel = face_relations(m, direction=[1, 1, 1])
    assert rel[0, 0] == 1 and rel[1].tolist().count(-1) == 1
    # a view along the shared face's plane gives no relation
    assert np.all(face_relations(m, direction=[1, -1, 0]) == 0)


@pytest.mark.parametrize("direction", [[1.0, 0.3, 0.2], [-0.2, 1.0, -0.7], [0.0, 0.0, 1.0]])
def test_mpvo_exact_on_convex(direction):
    m = box(5, jitter=0.2, seed=4)
    o = visibility_order(m, direction)
    assert o.method == "mpvo" and o.exact and o.cycles_broken == 0
    assert order_violations(o.order, m, direction)["violated"] == 0
    assert ray_order_errors(o.order, m, direction, n_rays=150)["wrong_pairs"] == 0
    # the measure detects errors: the reversed order is wrong on every ray with two cells
    rev = ray_order_errors(o.order[::-1], m, direction, n_rays=50)
    assert rev["wrong_pairs"] == rev["pairs"] > 0
    c = visibility_order(m, direction, method="centroid")
    assert c.order.tolist() == centroid_order(m, direction).tolist()
    assert sorted(c.order.tolist()) == list(range(m.n_cells))


def test_centroid_error_measured_on_jittered_mesh():
    m = box(6, jitter=0.25, seed=1)
    d = [1.0, 0.3, 0.2]
    v = order_violations(centroid_order(m, d), m, d)
    assert v["relations"] > 0 and 0 < v["fraction"] < 0.2


@pytest.mark.parametrize("make", [notched_box, hollow_box])
def test_nonconvex_mpvonc(make):
    m = make(8)
    d = [1.0, 0.15, 0.1]
    o = visibility_order(m, d)
    assert o.method == "mpvonc" and not o.exact
    e_nc = ray_order_errors(o.order, m, d, n_rays=150)
    e_mpvo = ray_order_errors(visibility_order(m, d, method="mpvo").order, m, d, n_rays=150)
    assert order_violations(o.order, m, d)["violated"] == 0
    assert e_nc["wrong_pairs"] <= e_mpvo["wrong_pairs"]
    assert e_nc["pair_fraction"] < 0.01


def test_perspective_respects_relations():
    m = box(4, jitter=0.1)
    eye = [2.5, 1.7, 3.1]
    o = visibility_order(m, eye=eye)
    assert o.cycles_broken == 0
    assert order_violations(o.order, m, eye=eye)["violated"] == 0


def test_commutative_models_skip_sorting():
    m = box(2)
    for model in ("emission_only", "absorption_only", "mip"):
        assert not needs_ordering(model)
        o = visibility_order(m, [0, 0, 1], model=model)
        assert o.method == "none" and o.order.tolist() == list(range(m.n_cells))
    assert needs_ordering("emission_absorption")


def test_bad_view():
    m = box(1)
    with pytest.raises(ValueError, match="exactly one of direction"):
        visibility_order(m)
    with pytest.raises(ValueError, match="non-zero 3-vector"):
        visibility_order(m, direction=[0, 0, 0])
    with pytest.raises(ValueError, match="unknown ordering method"):
        visibility_order(m, [0, 0, 1], method="bsp")


@pytest.mark.parametrize("use_heap", [False, True])
def test_cycle_is_broken_at_the_farthest_cell(use_heap):
    from celproj.projection.ordering import _kahn
    # three cells in a ring: 1 behind 0, 2 behind 1, 0 behind 2
    nb = np.array([[1, 2, -1, -1], [2, 0, -1, -1], [0, 1, -1, -1]], np.int64)
    rel = np.array([[1, -1, 0, 0], [1, -1, 0, 0], [1, -1, 0, 0]], np.int8)
    depth = np.array([0.0, 5.0, 1.0])
    order, cycles = _kahn(nb, rel, depth, use_heap)
    assert cycles == 1
    # cell 1 is farthest and goes first; then 0 (1 was behind it), then 2
    assert order.tolist() == [1, 0, 2]
