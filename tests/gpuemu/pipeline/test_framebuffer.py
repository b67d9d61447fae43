"""Framebuffer formats, quantization, Clear and readback (GL 1.4 sections 2.10.1, 2.13.9,
4.2.3, 4.3.2)."""
from __future__ import annotations

import numpy as np
import pytest

from gpuemu.pipeline.framebuffer import Framebuffer, quantize_depth, quantize_unorm8
from gpuemu.pipeline.state import ClearState, ScissorState


def test_unorm8_rounding_is_to_nearest():
    # 0.5 * 255 = 127.5 rounds up to 128; 1/255 is exactly representable as k = 1.
    c = np.array([0.0, 0.5, 1.0, 1 / 255, 0.51 / 255, 0.49 / 255, 254.6 / 255, 254.4 / 255,
                  -0.2, 1.7, np.nan], np.float32)
    want = [0, 128, 255, 1, 1, 0, 255, 254, 0, 255, 0]
    assert quantize_unorm8(c).tolist() == want


def test_unorm8_matches_float64_round_everywhere():
    c = np.random.default_rng(3).random(100000).astype(np.float32)
    want = np.floor(c.astype(np.float64) * 255 + 0.5)
    assert np.array_equal(quantize_unorm8(c), want.astype(np.uint8))


@pytest.mark.parametrize("bits", [16, 24])
def test_depth_fixed_point(bits):
    m = 2 ** bits - 1
    z = np.array([0.0, 1.0, 0.5, 1 / m, 0.5 / m, -1.0, 2.0], np.float32)
    want = [0, m, int(np.floor(np.float64(np.float32(0.5)) * m + 0.5)),
            int(np.floor(np.float64(np.float32(1 / m)) * m + 0.5)),
            int(np.floor(np.float64(np.float32(0.5 / m)) * m + 0.5)), 0, m]
    assert quantize_depth(z, bits).tolist() == want


def test_formats_and_initial_state():
    fb = Framebuffer(3, 2)
    assert fb.color.dtype == np.uint8 and fb.color.shape == (2, 3, 4)
    assert fb.depth.dtype == np.uint32 and (fb.depth == 2 ** 24 - 1).all()
    fbf = Framebuffer(3, 2, color="float32", depth=False)
    assert fbf.color.dtype == np.float32 and fbf.depth is None
    with pytest.raises(ValueError, match="color format"):
        Framebuffer(3, 2, color="rgb565")
    with pytest.raises(ValueError, match="depth_bits"):
        Framebuffer(3, 2, depth_bits=40)
    with pytest.raises(ValueError, match="at least 1x1"):
        Framebuffer(0, 2)


def test_clear_values_masks_and_scissor():
    fb = Framebuffer(4, 3, depth_bits=16)
    cs = ClearState()
    cs.set_color(0.5, 2.0, -1.0, 0.25)  # clampf: clamped when specified
    cs.set_depth(0.5)
    fb.clear(clear=cs)
    assert (fb.color[..., 0] == 128).all() and (fb.color[..., 1] == 255).all()
    assert (fb.color[..., 2] == 0).all() and (fb.color[..., 3] == 64).all()  # 63.75 -> 64
    assert (fb.depth == 32768).all()  # 0.5 * 65535 = 32767.5 -> 32768
    # Scissored clear with red masked and depth masked.
    cs2 = ClearState((1.0, 1.0, 1.0, 1.0), 0.0)
    fb.clear(clear=cs2, color_mask=(False, True, True, True), depth_mask=False,
             scissor=ScissorState(True, (1, 1, 2, 5)))
    inside = np.zeros((3, 4), bool)
    inside[1:3, 1:3] = True
    assert (fb.color[..., 0] == 128).all()
    assert (fb.color[..., 2][inside] == 255).all() and (fb.color[..., 2][~inside] == 0).all()
    assert (fb.depth == 32768).all()
    # A disabled scissor clears everything.
    fb.clear(color=False, clear=cs2, scissor=ScissorState(False, (0, 0, 1, 1)))
    assert (fb.depth == 0).all()


def test_float32_clear_clamps_but_does_not_quantize():
    fb = Framebuffer(2, 2, color="float32")
    fb.clear(clear=ClearState((0.3, 0.7, 0.1, 1.0), 1.0))
    assert (fb.color[..., 0] == np.float32(0.3)).all()
    assert (fb.color[..., 1] == np.float32(0.7)).all()


def test_readback_orientation():
    fb = Framebuffer(3, 2)
    fb.color[0, 0] = (255, 0, 0, 255)  # bottom-left pixel (x=0, y=0)
    fb.color[1, 2] = (0, 255, 0, 255)  # top-right pixel
    rp = fb.read_pixels()
    assert rp.shape == (2, 3, 4) and rp.dtype == np.float32
    assert rp[0, 0].tolist() == [1, 0, 0, 1]
    img = fb.image(dtype="uint8")
    assert img[1, 0].tolist() == [255, 0, 0, 255] and img[0, 2].tolist() == [0, 255, 0, 255]
    sub = fb.read_pixels(2, 1, 5, 5, dtype="uint8")  # clipped to the window
    assert sub.shape == (1, 1, 4) and sub[0, 0, 1] == 255
    assert fb.read_depth().shape == (2, 3) and fb.read_depth()[0, 0] == 1.0
    assert fb.read_depth(raw=True).dtype == np.uint32
    with pytest.raises(ValueError):
        Framebuffer(1, 1, depth=False).read_depth()


def test_decode_is_k_over_255():
    fb = Framebuffer(1, 1)
    k = np.arange(256, dtype=np.uint8)
    assert np.array_equal(fb.decode_color(k), (k / 255.0).astype(np.float32))


def test_no_alpha_buffer_reads_one():
    fb = Framebuffer(2, 1, alpha=False)
    fb.clear(clear=ClearState((0, 0, 0, 0), 1.0))
    assert (fb.color[..., 3] == 255).all()
