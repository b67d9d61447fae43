"""The commands on a LocalCluster they start and stop themselves (`--scheduler local:2`), run
as `python -m celproj` in a subprocess: the spawned workers import the main module again,
which must not run the command a second time."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("dask.distributed")
ROOT = Path(__file__).resolve().parents[3]


def _run(args, cwd):
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run([sys.executable, "-m", "celproj", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


@pytest.mark.slow
def test_render_bricks_and_stability_on_a_local_cluster(tmp_path):
    import meshio

    from celproj.mesh.generators import box

    m = box(2, field="linear")
    meshio.write(str(tmp_path / "b.vtu"), meshio.Mesh(m.points, [("tetra", m.cells)],
                                                     point_data={"s": m.scalars}))
    r = _run(["render", "b.vtu", "--bricks", "3", "--scheduler", "local:2", "--path", "float",
              "--size", "16x16", "-o", "sl.png", "--no-progress"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert "3 bricks" in r.stdout and (tmp_path / "sl.png").stat().st_size > 100
    r = _run(["report", "stability", "-o", "st", "--case", "equal_scalars", "--size", "16",
              "--scheduler", "local:2"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert "LocalCluster of 2 worker" in r.stderr and "[4/4] renders" in r.stderr   # 4 paths, no convergence check
    assert (tmp_path / "st" / "stability.md").stat().st_size > 100
