"""The module names of celproj's earlier flat layout import for one release, with a warning,
and give the new modules' objects (celproj._deprecated)."""
from __future__ import annotations

import importlib
import sys

import pytest

from celproj._deprecated import MOVED, new_name


@pytest.fixture(autouse=True)
def _restore_names():
    """Importing an old name binds it on its parent package (``celproj.render`` becomes the
    alias module): put the package and sys.modules back as they were for the other tests."""
    import celproj
    import celproj.reports

    pkgs = {p: dict(vars(p)) for p in (celproj, celproj.reports)}
    mods = dict(sys.modules)
    yield
    for p, d in pkgs.items():
        for k in set(vars(p)) - set(d):
            delattr(p, k)
        for k, v in d.items():
            setattr(p, k, v)
    for k in set(sys.modules) - set(mods):
        if new_name(k) is not None:           # the aliases only: nothing else is re-imported
            del sys.modules[k]


def _fresh_import(name):
    for k in [k for k in sys.modules if new_name(k) is not None
              and (k == name or k.startswith(name + "."))]:
        del sys.modules[k]
    return importlib.import_module(name)


@pytest.mark.parametrize("old", sorted(MOVED))
def test_old_module_names_warn_and_give_the_new_objects(old):
    new = importlib.import_module(MOVED[old])
    with pytest.warns(DeprecationWarning, match=rf"{old} is deprecated: use {MOVED[old]}"):
        mod = _fresh_import(old)
    public = [n for n in getattr(new, "__all__", dir(new)) if not n.startswith("_")]
    assert public
    name = public[0]
    with pytest.warns(DeprecationWarning, match=rf"{old}\.{name} is deprecated"):
        got = getattr(mod, name)
    assert got is getattr(new, name)


def test_from_imports_of_old_names_and_submodules_warn():
    from celproj.projection.paths.radeon8500 import radeon_vertex_program as new_fn
    from celproj.projection.renderer import Renderer as new_renderer
    with pytest.warns(DeprecationWarning):
        _fresh_import("celproj.paths")
        from celproj.paths.radeon8500 import radeon_vertex_program
    with pytest.warns(DeprecationWarning):
        from celproj.render import Renderer
    assert radeon_vertex_program is new_fn and Renderer is new_renderer
    assert new_name("celproj.models.iso") == "celproj.projection.models.iso"
    assert new_name("celproj.mesh") is None and new_name("celproj.pathsx") is None


def test_celproj_render_stays_the_function_and_the_old_module_is_callable(tmp_path):
    import celproj
    from celproj.mesh.generators import single_tetrahedron
    from celproj.projection import renderer

    assert celproj.render is renderer.render
    with pytest.warns(DeprecationWarning):
        old = _fresh_import("celproj.render")
    # importing the old module binds celproj.render to it; calling it still renders
    assert celproj.render is old
    res = celproj.render(single_tetrahedron(), size=(4, 4), path="float", progress=False)
    assert res.pixels.shape == (4, 4, 4)


def test_gpuemu_renamed_names_warn():
    import numpy as np

    from gpuemu.pipeline import fragment_ops
    from gpuemu.runtime import quantize, quantize_weight, requantize
    from gpuemu.texture import formats, kernels, sampling

    with pytest.warns(DeprecationWarning, match="use gpuemu.runtime.quantizers.quantize"):
        assert formats.quantise is quantize
    with pytest.warns(DeprecationWarning):
        assert formats.requantise is requantize
    with pytest.warns(DeprecationWarning):
        assert sampling.quantise_weight is quantize_weight
    with pytest.warns(DeprecationWarning):
        assert kernels.quantise_weight is kernels.quantize_weight
    with pytest.warns(DeprecationWarning):
        assert fragment_ops.BACKENDS == fragment_ops.ENGINES == ("numpy", "numba")
    # the weight rounding: 0.3 to 4 fraction bits is floor(4.8 + 0.5) / 16 = 5/16
    w = np.float32([0.3])
    assert quantize_weight(w, 4)[0] == np.float32(5 / 16)
    assert kernels.quantize_weight(np.float32(0.3), 4) == np.float32(5 / 16)


def test_apply_fragment_ops_backend_keyword_warns_and_means_engine():
    import numpy as np

    from gpuemu.pipeline.fragment_ops import apply_fragment_ops
    from gpuemu.pipeline.fragments import Fragments
    from gpuemu.pipeline.framebuffer import Framebuffer
    from gpuemu.pipeline.state import FragmentOpsState

    def run(**kw):
        fb = Framebuffer(2, 1)
        frags = Fragments(np.array([0, 1], np.int32), np.array([0, 0], np.int32),
                          np.array([0.5, 0.5], np.float32), np.arange(2, dtype=np.int32),
                          np.ones(2, bool))
        apply_fragment_ops(fb, frags, np.array([[1, 0.5, 0, 1], [0, 0, 1, 1]], np.float32),
                           FragmentOpsState(), **kw)
        return fb.read_pixels()

    want = run(engine="numpy")
    with pytest.warns(DeprecationWarning, match="backend"):
        got = run(backend="numpy")
    np.testing.assert_array_equal(got, want)
    # the stored colours are the inputs rounded to 8 bits: 0.5 -> 128/255
    assert np.isclose(float(want.reshape(-1, 4)[0, 1]), 128 / 255)
