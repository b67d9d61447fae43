"""The golden-image regression suite (docs/golden_images.md).

Every case of :mod:`tests.golden.cases` is made again from its settings and compared with its
standard under the case's idiff thresholds. ``pytest tests/golden --update-golden`` accepts
the current images as the standards (after review); a normal run never writes a standard.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from . import compare as cmp
from .cases import CASES, produce_all


def _record(case):
    return {"settings": case["settings"], "thresholds": case["thresholds"],
            "file": f"{case['name']}.{case['ext']}"}


@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_golden(case, request):
    name, ext = case["name"], case["ext"]
    # {engine: image}: a case drawn with several engines compares each with the one standard
    images = produce_all(case)
    if request.config.getoption("--update-golden"):
        first, *others = images.values()
        for engine, img in list(images.items())[1:]:
            if not np.array_equal(np.asarray(img), np.asarray(first)):
                pytest.fail(f"{name}: engine {engine!r} differs from "
                            f"{next(iter(images))!r}; not accepting a standard")
        paths = cmp.write_standard(name, first, ext, _record(case))
        print(f"accepted {', '.join(str(p) for p in paths)}" if paths else f"{name}: unchanged")
        return
    standard, recorded = cmp.read_standard(name, ext)
    if standard is None:
        pytest.fail(f"no standard for {name} in {cmp.STANDARDS}: review the image and accept "
                    f"it with 'pytest tests/golden --update-golden -k {name}'")
    if recorded != _record(case):
        pytest.fail(f"{name}: the settings in tests/golden/cases.py differ from those recorded "
                    f"with the standard ({cmp.STANDARDS / (name + '.json')}); regenerate it "
                    f"with --update-golden after review")
    for engine, img in images.items():
        label = name if engine is None else f"{name} (engine {engine})"
        result = cmp.quantize_like_standard(img, ext)
        out = cmp.compare(result, standard, cmp.Thresholds.from_json(case["thresholds"]))
        if not out.ok:
            # the first failing engine's files; its settings.json names the engine
            record = _record(case) if engine is None else {**_record(case), "engine": engine}
            files = cmp.write_failure(name, result, standard, ext, record)
            pytest.fail(f"{label}: {out.message}\n  written: "
                        + "\n           ".join(map(str, files)))


def test_compare_counts_failing_pixels_like_idiff():
    a = np.zeros((10, 10, 3), np.float32)
    b = a.copy()
    b[0, 0, 1] = 0.2          # one failing pixel (1%)
    b[1, 1, 0] = 0.05         # one warning pixel
    t = cmp.Thresholds(fail=0.1, warn=0.01, failpercent=1.0, hardfail=0.5)
    out = cmp.compare(b, a, t)
    assert out.ok and out.nfail == 1 and out.nwarn == 2 and out.warned
    assert out.maxerror == pytest.approx(0.2) and out.max_at == (0, 0, 1)
    out = cmp.compare(b, a, cmp.Thresholds(fail=0.1, warn=0.01, failpercent=0.5))
    assert not out.ok and "1 of 100 pixels (1%)" in out.message
    out = cmp.compare(b, a, cmp.Thresholds(fail=0.1, warn=0.01, failpercent=5, hardfail=0.15))
    assert not out.ok                                   # hardfail
    c = a.copy()
    c[3, 4, 2] = np.nan
    out = cmp.compare(c, a, t)
    assert not out.ok and "first at x=4, y=3" in out.message
    out = cmp.compare(a[:5], a, t)
    assert not out.ok and "shape" in out.message


def test_standards_refuse_nan_and_empty_images():
    img = np.zeros((4, 4, 4), np.float32)
    with pytest.raises(ValueError, match="empty image"):
        cmp.check_acceptable(img, "x")
    with pytest.raises(ValueError, match="empty image"):
        cmp.check_acceptable(np.zeros((0, 4, 4), np.float32), "x")
    img[1, 2, 0] = np.nan
    with pytest.raises(ValueError, match="NaN in 1 pixels"):
        cmp.check_acceptable(img, "x")
    img[1, 2, 0] = 0.5
    cmp.check_acceptable(img, "x")


def test_a_failure_writes_result_standard_and_difference(tmp_path, monkeypatch):
    from gpuemu.imageio import read_image

    monkeypatch.setattr(cmp, "STANDARDS", tmp_path / "std")
    monkeypatch.setattr(cmp, "FAILURES", tmp_path / "fail")
    rng = np.random.default_rng(0)
    img = rng.uniform(0, 1, (8, 8, 4)).astype(np.float32)
    cmp.write_standard("t", img, "exr", {"x": 1})
    std, rec = cmp.read_standard("t", "exr")
    assert rec == {"x": 1} and np.array_equal(std, img)
    worse = img.copy()
    worse[2, 3] += 0.5
    files = cmp.write_failure("t", worse, std, "exr", {"x": 1})
    names = sorted(p.name for p in files)
    assert names == ["diff.exr", "result.exr", "side_by_side.png", "standard.exr"]
    diff, _ = read_image(tmp_path / "fail" / "t" / "diff.exr")
    assert diff[2, 3, 0] == pytest.approx(0.5, abs=1e-6) and diff[0, 0, 0] == 0
    side, _ = read_image(tmp_path / "fail" / "t" / "side_by_side.png")
    assert side.shape == (8, 3 * 8 + 4, 3)


def test_accepting_an_unchanged_standard_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(cmp, "STANDARDS", tmp_path)
    img = np.zeros((4, 4, 4), np.float32)
    img[1:3, 1:3] = (0.25, 0.5, 0.75, 1.0)
    first = cmp.write_standard("probe", img, "exr", {"s": 1})
    assert [p.name for p in first] == ["probe.exr", "probe.json"]
    mtime = (tmp_path / "probe.exr").stat().st_mtime_ns
    assert cmp.write_standard("probe", img, "exr", {"s": 1}) == []
    assert (tmp_path / "probe.exr").stat().st_mtime_ns == mtime
    changed = img.copy()
    changed[0, 0] = (0.5, 0.5, 0.5, 1.0)
    assert len(cmp.write_standard("probe", changed, "exr", {"s": 1})) == 2
    assert len(cmp.write_standard("probe", changed, "exr", {"s": 2})) == 2


def test_every_engine_of_a_context_case_is_compared(monkeypatch, tmp_path):
    import sys
    import types

    from . import cases

    case = cases.BY_NAME["ctx_logic_op_xor"]
    assert case["settings"]["engines"] == ["numba", "numpy"]
    standard, _ = cmp.read_standard(case["name"], case["ext"])
    wrong = standard.copy()
    wrong[5, 7, 1] = 0.0 if wrong[5, 7, 1] > 0.5 else 1.0     # one pixel, numpy engine only
    mod = sys.modules[__name__]
    monkeypatch.setattr(mod, "produce_all", lambda c: {"numba": standard, "numpy": wrong})
    monkeypatch.setattr(cmp, "FAILURES", tmp_path)
    request = types.SimpleNamespace(config=types.SimpleNamespace(getoption=lambda o: False))
    with pytest.raises(pytest.fail.Exception, match=r"ctx_logic_op_xor \(engine numpy\)"):
        test_golden(case, request)
    written = json.loads((tmp_path / "ctx_logic_op_xor" / "settings.json").read_text())
    assert written["engine"] == "numpy"
    update = types.SimpleNamespace(config=types.SimpleNamespace(getoption=lambda o: True))
    with pytest.raises(pytest.fail.Exception, match="engine 'numpy' differs"):
        test_golden(case, update)                    # refuses; the standard is not touched
    monkeypatch.setattr(mod, "produce_all", lambda c: {"numba": standard, "numpy": standard})
    test_golden(case, request)
