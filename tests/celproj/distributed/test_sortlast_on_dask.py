"""Sort-last on a LocalCluster of 2 worker processes: the same image bits as in one process,
the bricks scattered once (each on one worker, not copied by the renders), two views from
the same bricks; and `celproj render --bricks`."""
import io

import numpy as np
import pytest

from celproj.distributed import sortlast as sl
from celproj.mesh.generators import box, notched_box

pytest.importorskip("dask.distributed")


def test_cluster_composite_is_the_in_process_composite(client):
    m = notched_box(4)
    here = sl.SortLastScene(m, 4)
    there = sl.SortLastScene(m, 4, client=client)
    keys = [f.key for f in there._futures]
    for view in ((30.0, 20.0), (-60.0, 45.0)):
        for model in ("ea", "mip"):
            a = here.render(path="float", model=model, size=(20, 20), view=view)
            b = there.render(path="float", model=model, size=(20, 20), view=view)
            assert np.array_equal(a.pixels.view(np.uint32), b.pixels.view(np.uint32))
            assert a.stats["sort_last"]["order"] == b.stats["sort_last"]["order"]
            assert a.pixels[..., 3].max() > 0.05
    # the bricks were scattered once and stayed where they were put
    assert [f.key for f in there._futures] == keys
    held = client.who_has(there._futures)
    assert all(len(w) == 1 for w in held.values())
    assert len({w[0] for w in held.values()}) == 2           # spread over both workers


def test_render_sort_last_function(client):
    m = box(2, field="linear")
    a = sl.render_sort_last(m, bricks=3, client=client, path="geforce3", size=(16, 16))
    b = sl.render_sort_last(m, bricks=3, path="geforce3", size=(16, 16))
    assert np.array_equal(a.pixels, b.pixels) and a.stats["sort_last"]["bricks"] == 3


def test_cli_render_bricks(tmp_path):
    import meshio

    from celproj import cli

    m = box(2, field="linear")
    path = tmp_path / "box.vtu"
    meshio.write(str(path), meshio.Mesh(m.points, [("tetra", m.cells)],
                                        point_data={"s": m.scalars}))
    from celproj.cli import build_parser, render_command

    out, err = io.StringIO(), io.StringIO()
    png = tmp_path / "sl.png"
    args = build_parser().parse_args(["render", str(path), "--bricks", "3", "--path", "float",
                                      "--size", "16x16", "-o", str(png), "--no-progress"])
    rc = render_command(args, out=out, err=err)
    assert rc == 0, err.getvalue()
    assert png.stat().st_size > 100
    assert "3 bricks" in out.getvalue() and "composited 'over'" in out.getvalue()
    err = io.StringIO()
    args = build_parser().parse_args(["render", str(path), "--bricks", "2", "--path",
                                      "reference", "-o", str(png)])
    assert render_command(args, err=err) == 2 and "emulated paths" in err.getvalue()
    args = build_parser().parse_args(["render", str(path), "--bricks", "0", "-o", str(png)])
    err = io.StringIO()
    assert render_command(args, err=err) == 2 and "positive number of bricks" in err.getvalue()
