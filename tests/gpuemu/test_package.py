"""``gpuemu`` itself: the attributes its docstring promises after a plain ``import gpuemu``."""
import subprocess
import sys

import pytest

import gpuemu


@pytest.mark.parametrize("name", gpuemu.LAZY_SUBMODULES)
def test_language_packages_are_attributes_after_a_plain_import(name):
    # A fresh interpreter: in this one another test has long imported the subpackage, which
    # binds the attribute whether or not __getattr__ resolves it.
    code = (f"import gpuemu, sys; m = gpuemu.{name}; "
            f"assert m is sys.modules['gpuemu.{name}'], m; print(m.__name__)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == f"gpuemu.{name}"


def test_vp_assemble_runs_after_a_plain_import():
    code = ("import gpuemu; p = gpuemu.vp.assemble('!!VP1.0\\nMOV o[HPOS], v[OPOS];\\nEND\\n'); "
            "print(type(p).__name__)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


def test_unknown_attributes_still_raise():
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        gpuemu.nonexistent
    assert {"vp", "ts", "rc", "afs", "Context"} <= set(dir(gpuemu))
