"""PNG / OpenEXR writing through OpenImageIO: round trips, metadata, atomic replace."""
from __future__ import annotations

import os

import numpy as np
import pytest

import gpuemu.imageio as imageio
from gpuemu.imageio import (SOFTWARE, read_image, write_exr, write_framebuffer, write_image,
                            write_png)
from gpuemu.pipeline.framebuffer import Framebuffer


def test_png_round_trip_uint8_and_metadata(tmp_path):
    rng = np.random.default_rng(0)
    img = rng.integers(0, 256, (5, 7, 4)).astype(np.uint8)
    img[0, 0] = (200, 100, 50, 0)  # color under zero alpha is kept: no premultiplication
    p = tmp_path / "a.png"
    write_png(p, img, {"gpuemu:blend": "SRC_ALPHA ONE_MINUS_SRC_ALPHA", "gpuemu:tets": 12})
    back, attrs = read_image(p)
    assert back.dtype == np.uint8 and np.array_equal(back, img)
    assert attrs["Software"] == SOFTWARE
    assert attrs["gpuemu:blend"] == "SRC_ALPHA ONE_MINUS_SRC_ALPHA"
    assert attrs["gpuemu:tets"] == "12"  # PNG text chunks hold strings
    assert "srgb" in attrs["oiio:ColorSpace"].lower()


def test_png_from_float_rounds_to_nearest(tmp_path):
    img = np.array([[[0.5, 1 / 255, 0.0, 1.0], [2.0, -1.0, 0.2, 0.702]]], np.float32)
    p = tmp_path / "f.png"
    write_png(p, img)
    back, _ = read_image(p)
    assert back[0, 0].tolist() == [128, 1, 0, 255]
    assert back[0, 1].tolist() == [255, 0, 51, 179]  # 0.2*255 = 51.00..., 0.702*255 = 179.01


@pytest.mark.parametrize("ptype", ["float", "half"])
def test_exr_round_trip(tmp_path, ptype):
    rng = np.random.default_rng(1)
    img = (rng.random((4, 6, 3)) * 4 - 1).astype(np.float32)  # unclamped values survive
    p = tmp_path / f"a_{ptype}.exr"
    write_exr(p, img, {"gpuemu:n": 3, "gpuemu:scale": 0.25, "gpuemu:mode": "cells"},
              pixel_type=ptype, color_space="lin_rec709")
    back, attrs = read_image(p)
    assert back.dtype == np.float32 and back.shape == (4, 6, 3)
    want = img if ptype == "float" else img.astype(np.float16).astype(np.float32)
    assert np.array_equal(back, want)
    assert attrs["gpuemu:n"] == 3 and attrs["gpuemu:scale"] == 0.25
    assert attrs["gpuemu:mode"] == "cells" and attrs["Software"] == SOFTWARE
    assert "lin" in attrs["oiio:ColorSpace"].lower()


def test_framebuffer_image_written_top_row_first(tmp_path):
    fb = Framebuffer(2, 2)
    fb.color[0, 0] = (255, 0, 0, 255)  # bottom-left
    p = tmp_path / "fb.png"
    write_image(p, fb.image(dtype="uint8"))
    back, _ = read_image(p)
    assert back[1, 0].tolist() == [255, 0, 0, 255] and back[0, 0].tolist() == [0, 0, 0, 0]


def test_atomic_replace_keeps_old_file_on_failure(tmp_path, monkeypatch):
    p = tmp_path / "keep.png"
    write_png(p, np.full((2, 2, 3), 7, np.uint8))
    before = p.read_bytes()

    class Boom(RuntimeError):
        pass

    real_replace = os.replace

    def failing_replace(src, dst):
        raise Boom("disk full")

    monkeypatch.setattr(imageio.os, "replace", failing_replace)
    with pytest.raises(Boom):
        write_png(p, np.full((2, 2, 3), 9, np.uint8))
    monkeypatch.setattr(imageio.os, "replace", real_replace)
    assert p.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["keep.png"]  # no temporary left behind
    write_png(p, np.full((2, 2, 3), 9, np.uint8))
    assert read_image(p)[0][0, 0, 0] == 9
    assert sorted(os.listdir(tmp_path)) == ["keep.png"]


def test_errors(tmp_path):
    with pytest.raises(ValueError, match="extension"):
        write_image(tmp_path / "a.jpg", np.zeros((1, 1, 3), np.uint8))
    with pytest.raises(ValueError, match="shape"):
        write_png(tmp_path / "a.png", np.zeros((1, 1, 5), np.uint8))
    with pytest.raises(ValueError, match="pixel_type"):
        write_exr(tmp_path / "a.exr", np.zeros((1, 1, 3), np.float32), pixel_type="double")
    with pytest.raises(FileNotFoundError):
        write_png(tmp_path / "missing" / "a.png", np.zeros((1, 1, 3), np.uint8))
    with pytest.raises(OSError):
        read_image(tmp_path / "nothing.png")


def test_write_framebuffer_png_and_exact_exr(tmp_path):
    fb = Framebuffer(3, 2, color="float32")
    fb.color[0, 0] = (0.1, 0.2, 0.3, 0.4)  # bottom-left
    write_framebuffer(tmp_path / "fb.exr", fb, {"gpuemu:draws": 1}, pixel_type="float")
    back, attrs = read_image(tmp_path / "fb.exr")
    assert np.array_equal(back, fb.color[::-1])
    assert attrs["gpuemu:framebuffer"] == "float32 3x2" and attrs["gpuemu:draws"] == 1
    write_framebuffer(tmp_path / "fb.png", fb)
    back, _ = read_image(tmp_path / "fb.png")
    assert back[1, 0].tolist() == [26, 51, 77, 102]  # 25.5 -> 26, 51, 76.5 -> 77, 102


def test_written_files_get_the_usual_mode_not_the_temporary_files(tmp_path):
    import stat

    img = np.zeros((2, 2, 4), np.float32)
    old = os.umask(0o022)
    try:
        p = tmp_path / "new.png"
        imageio.write_png(p, img)
        assert stat.S_IMODE(os.stat(p).st_mode) == 0o644
        q = tmp_path / "kept.png"
        q.write_bytes(b"x")
        os.chmod(q, 0o640)
        imageio.write_png(q, img)              # replacing keeps the existing file's mode
        assert stat.S_IMODE(os.stat(q).st_mode) == 0o640
    finally:
        os.umask(old)


# ---------------------------------------------------------------- killed writers, bad targets
_WRITER = """
import sys
import numpy as np
from gpuemu import imageio
if sys.argv[2] == "named":
    imageio._open_unnamed = lambda folder: None      # as on a file system without O_TMPFILE
a = np.random.default_rng(0).random((512, 512, 4)).astype(np.float32)
imageio.write_png(sys.argv[1], a)          # the target exists before the kills begin
print("ready", flush=True)
while True:
    imageio.write_png(sys.argv[1], a)
"""


def _kill_while_writing(folder, target, mode, kills, seed=1):
    import signal
    import subprocess
    import sys
    import time

    rng = np.random.default_rng(seed)
    left = []
    for _ in range(kills):
        p = subprocess.Popen([sys.executable, "-c", _WRITER, str(target), mode],
                             stdout=subprocess.PIPE, text=True)
        try:
            assert p.stdout.readline().strip() == "ready"
            time.sleep(float(rng.uniform(0.1, 0.5)))     # one write takes about 0.2 s
        finally:
            p.send_signal(signal.SIGKILL)
            p.wait()
            p.stdout.close()
        left.append(sorted(n for n in os.listdir(folder) if n != target.name))
    return left


def test_a_writer_killed_mid_write_leaves_no_temporary(tmp_path):
    target = tmp_path / "img.png"
    left = _kill_while_writing(tmp_path, target, "unnamed", kills=8)
    assert left == [[]] * 8                 # O_TMPFILE: the temporary never had a name
    assert read_image(target)[0].shape == (512, 512, 4)


def test_named_temporaries_of_killed_writers_are_removed_by_the_next_write(tmp_path):
    target = tmp_path / "img.png"
    left = _kill_while_writing(tmp_path, target, "named", kills=6)
    names = {n for lst in left for n in lst}
    assert all(n.startswith(".img.") and n.endswith(imageio.TEMP_MARK + ".png") for n in names)
    # A live writer's temporary and another host's stay; a dead writer's of this host goes.
    alive = tmp_path / f".img.{imageio._host_tag()}-{os.getpid()}-0123abcd{imageio.TEMP_MARK}.png"
    other = tmp_path / f".img.00000000-1-0123abcd{imageio.TEMP_MARK}.png"
    dead = tmp_path / f".img.{imageio._host_tag()}-999999999-0123abcd{imageio.TEMP_MARK}.png"
    for p in (alive, other, dead):
        p.write_bytes(b"partial")
    write_png(target, np.zeros((2, 2, 3), np.uint8))
    assert sorted(os.listdir(tmp_path)) == sorted([target.name, alive.name, other.name])


@pytest.mark.parametrize("case", ["missing", "file_as_folder", "folder_as_target"])
def test_check_writable_names_the_problem_in_one_line(tmp_path, case):
    (tmp_path / "f").write_text("a file")
    (tmp_path / "d").mkdir()
    path, exc, words = {
        "missing": (tmp_path / "nope" / "deeper" / "a.png", FileNotFoundError, "does not exist"),
        "file_as_folder": (tmp_path / "f" / "a.png", NotADirectoryError, "is a file, not a folder"),
        "folder_as_target": (tmp_path / "d", IsADirectoryError, "it is a folder"),
    }[case]
    with pytest.raises(exc, match=words) as info:
        imageio.check_writable(path)
    assert "\n" not in str(info.value) and str(path) in str(info.value)
    with pytest.raises(exc):
        write_png(path, np.zeros((1, 1, 3), np.uint8))
    assert sorted(os.listdir(tmp_path)) == ["d", "f"]


def test_check_writable_refuses_an_unwritable_folder(tmp_path, monkeypatch):
    folder = tmp_path / "ro"
    folder.mkdir()
    real_open = os.open

    def deny(p, flags, *a, **k):           # what a folder without write permission answers
        if os.fspath(p).startswith(str(folder)) and flags & os.O_WRONLY:
            raise PermissionError(13, "Permission denied")
        return real_open(p, flags, *a, **k)

    monkeypatch.setattr(imageio.os, "open", deny)
    with pytest.raises(PermissionError, match=r"folder .*ro is not writable \(Permission denied\)"):
        imageio.check_writable(folder / "a.png")
    monkeypatch.setattr(imageio, "_open_unnamed", lambda f: None)   # the named probe too
    with pytest.raises(PermissionError, match="is not writable"):
        imageio.check_writable(folder / "a.png")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_check_writable_refuses_a_read_only_folder_for_real(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        with pytest.raises(PermissionError, match="is not writable"):
            imageio.check_writable(folder / "a.png")
    finally:
        folder.chmod(0o700)
