"""RC Table 4 mappings, output clamping and the 9-bit quantizer, against float64 formulas."""
import numpy as np
import pytest

from gpuemu.rc import ops

E = np.array([-1.0, -0.3, -0.0, 0.0, 0.25, 0.5, 0.75, 1.0], np.float32)

# float64 reference formulas written from RC Table 4 (negatives clamp to 0 first).
REF = {
    "unsigned_identity": lambda e: np.maximum(0, e),
    "unsigned_invert": lambda e: 1 - np.clip(e, 0, 1),
    "expand_normal": lambda e: 2 * np.maximum(0, e) - 1,
    "expand_negate": lambda e: -2 * np.maximum(0, e) + 1,
    "half_bias_normal": lambda e: np.maximum(0, e) - 0.5,
    "half_bias_negate": lambda e: -np.maximum(0, e) + 0.5,
    "signed_identity": lambda e: e,
    "signed_negate": lambda e: -e,
}


@pytest.mark.parametrize("mapping", sorted(REF))
def test_mapping_matches_table4(mapping):
    got = ops.map_input(E, mapping)
    assert got.dtype == np.float32
    np.testing.assert_array_equal(got, REF[mapping](E.astype(np.float64)).astype(np.float32))


def test_unsigned_mappings_clamp_negative_inputs_first():
    e = np.float32([-0.3])
    assert ops.map_input(e, "expand_normal")[0] == -1.0
    assert ops.map_input(e, "expand_negate")[0] == 1.0
    assert ops.map_input(e, "half_bias_normal")[0] == -0.5
    assert ops.map_input(e, "unsigned_invert")[0] == 1.0


def test_output_clamp_adds_bias_before_scale():
    x = np.float32([0.875, 0.25, -0.75])
    # (x - 0.5) * 2: 0.75, -0.5, -2.5 -> -1; scaling first would give 1.25 -> 1 for 0.875
    np.testing.assert_array_equal(ops.output_clamp(x, np.float32(-0.5), np.float32(2)),
                                  np.float32([0.75, -0.5, -1.0]))
    np.testing.assert_array_equal(ops.output_clamp(x, np.float32(0), np.float32(4)),
                                  np.float32([1.0, 1.0, -1.0]))


def test_mux_threshold_is_half():
    s = np.float32([0.5, 0.49, -0.7, 1.0])
    np.testing.assert_array_equal(ops.mux_select(s, np.float32(1), np.float32(2)),
                                  np.float32([2, 1, 1, 2]))


@pytest.mark.parametrize("x, k", [(1.0, 255), (-1.0, -255), (-1.5, -256), (2.0, 255),
                                  (0.6 / 255, 1), (0.4 / 255, 0), (-0.4 / 255, 0), (-0.6 / 255, -1), (1.6 / 255, 2),
                                  (0.3, 77), (0.0, 0)])
def test_quantize9_rounds_to_nearest_k_over_255(x, k):
    assert ops.quantize9(np.float32([x]))[0] == np.float32(k / 255)
    assert ops.quantize9_scalar(np.float32(x)) == np.float32(k / 255)


def test_final_rgb_and_color_sum():
    a, b, c, d = (np.float32([v]) for v in (0.25, 0.5, 1.0, 0.5))
    assert ops.final_rgb(a, b, c, d)[0] == 1.0          # 0.125 + 0.75 + 0.5 -> min 1
    assert ops.final_rgb(a, b, c, np.float32([0]))[0] == np.float32(0.875)
    s = ops.color_sum(np.float32([0.75, -0.5]), np.float32([0.5, 0.25]), True)
    np.testing.assert_array_equal(s, np.float32([1.0, 0.25]))
    s = ops.color_sum(np.float32([0.75]), np.float32([0.5]), False)
    assert s[0] == 1.25
