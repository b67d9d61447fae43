"""``celproj info MESH``."""
import json

import meshio
import numpy as np

from celproj import cli
from tests.celproj.mesh.test_convert import _block


def test_info_lists_cells_arrays_bounds_and_findings(tmp_path, capsys):
    pts, blocks = _block()
    kv = [np.array([1.0]), np.array([2.0, 4.0]), np.array([3.0]), np.array([5.0, 7.0])]
    p = tmp_path / "mixed.vtu"
    meshio.write(p, meshio.Mesh(pts, blocks, point_data={"p": pts[:, 0], "v": pts},
                                cell_data={"k": kv}))
    assert cli.main(["info", str(p), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["points"] == 14 and info["cells"] == 6
    assert info["cell_types"] == {"hexahedron": 1, "wedge": 2, "pyramid": 1, "tetra": 2}
    assert info["bounds"] == [0, 2, 0, 1, 0, 1.5]            # VTK's order
    arrays = {a["name"]: a for a in info["arrays"]}
    assert arrays["p"]["range"] == [0, 2] and arrays["k"]["association"] == "cell"
    assert arrays["k"]["range"] == [1, 7]
    assert arrays["v"]["components"] == 3
    assert abs(arrays["v"]["magnitude_range"][1] - np.sqrt(6.0)) < 1e-12     # corner (2, 1, 1)
    t = info["tetrahedral"]
    assert t["cells"] == 12 + 8 + 8 + 2 + 1 + 1 and "k" in t["fields"]
    assert info["validation"]["flipped"] == 0 and info["validation"]["folded_faces"] == 0
    assert cli.main(["info", str(p)]) == 0
    text = capsys.readouterr().out
    assert "bounds (xmin, xmax, ymin, ymax, zmin, zmax): 0, 2, 0, 1, 0, 1.5" in text
    assert "cell  k: [1, 7]" in text and "CellDataToPointData" in text


def test_info_of_a_missing_file_is_one_error_line(tmp_path, capsys):
    assert cli.main(["info", str(tmp_path / "none.vtu")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("celproj info: error:") and err.count("\n") == 1
