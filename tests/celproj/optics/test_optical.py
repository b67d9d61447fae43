import numpy as np
import pytest

from celproj.optics.optical import (AbsorptionOnly, DepthCue, EmissionAbsorption, EmissionOnly,
                                    Isosurface, MaximumIntensity, get_model, isosurface_lighting,
                                    segment_integral)
from celproj.optics.transfer import TransferFunction

TF = TransferFunction([0, 0.3, 0.6, 1], [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]], [0.5, 4, 0.1, 10])


def brute_ea(tf, sf, sb, l, separate=False, scale=1.0, n=100001):
    """Volume rendering integral by Simpson's rule on a fine grid (independent of the code)."""
    x = np.linspace(0, l, n)
    s = sf + (sb - sf) * x / l
    c = np.stack([np.interp(s, tf.s, tf.rgb[:, k]) for k in range(3)], axis=1)
    t = np.interp(s, tf.s, tf.tau)
    D = np.concatenate([[0], np.cumsum(0.5 * (t[1:] + t[:-1]) * np.diff(x))])
    f = (c * scale if separate else c * t[:, None]) * np.exp(-D)[:, None]
    h = x[1] - x[0]
    C = h / 3 * (f[0] + f[-1] + 4 * f[1:-1:2].sum(0) + 2 * f[2:-1:2].sum(0))
    return np.r_[C, 1 - np.exp(-D[-1])]


def test_ea_against_quadrature_random_segments():
    rng = np.random.default_rng(7)
    for _ in range(12):
        sf, sb = rng.uniform(-0.1, 1.1, 2)
        l = rng.uniform(0.01, 3.0)
        got = segment_integral(TF, sf, sb, l)
        np.testing.assert_allclose(got, brute_ea(TF, sf, sb, l), atol=2e-9)
        got = segment_integral(TF, sf, sb, l, EmissionAbsorption("separate", 2.0))
        np.testing.assert_allclose(got, brute_ea(TF, sf, sb, l, True, 2.0), atol=2e-9)


def test_constant_segment_closed_form():
    tau, l = 4.0 * 0.5 + 0.5 * 0.5 * 0, 0.7
    s = 0.15          # tau(0.15) = 0.5 + 3.5 * 0.5 = 2.25, colour (0.5, 0.5, 0)
    tau = 2.25
    got = segment_integral(TF, s, s, l)
    a = 1 - np.exp(-tau * l)
    np.testing.assert_allclose(got, [0.5 * a, 0.5 * a, 0, a], rtol=1e-14)
    got = segment_integral(TF, s, s, l, EmissionAbsorption("separate", 3.0))
    np.testing.assert_allclose(got[:3], np.array([0.5, 0.5, 0]) * 3.0 * a / tau, rtol=1e-13)


@pytest.mark.parametrize("tau0,tau1,l", [(0.0, 1e6, 1.0), (1e8, 1e8, 1e3), (3.0, 0.0, 1e300), (0, 0, 5.0)])
def test_stiff_linear_tau_closed_form(tau0, tau1, l):
    # constant colour, tau linear in s: C = c * alpha exactly, alpha = 1 - exp(-l (tau0+tau1)/2)
    tf = TransferFunction([0, 1], [[0.2, 0.4, 0.6]] * 2, [tau0, tau1])
    got = segment_integral(tf, 0.0, 1.0, l)
    a = -np.expm1(-l * 0.5 * (tau0 + tau1))
    assert np.all(np.isfinite(got))
    np.testing.assert_allclose(got, [0.2 * a, 0.4 * a, 0.6 * a, a], rtol=1e-12, atol=1e-300)


def test_zero_length_and_broadcast():
    got = segment_integral(TF, [0.1, 0.2], 0.5, np.array([[0.0], [1.0]]))
    assert got.shape == (2, 2, 4)
    np.testing.assert_array_equal(got[0], 0.0)
    with pytest.raises(ValueError, match="lengths must be finite and >= 0"):
        segment_integral(TF, 0, 1, -1.0)
    with pytest.raises(ValueError, match="scalars must be finite"):
        segment_integral(TF, np.nan, 1, 1.0)


def test_emission_and_absorption_only():
    rng = np.random.default_rng(3)
    for _ in range(5):
        sf, sb, l = rng.uniform(0, 1), rng.uniform(0, 1), rng.uniform(0.1, 2)
        u = np.linspace(0, 1, 200001)
        s = sf + (sb - sf) * u
        c = np.stack([np.interp(s, TF.s, TF.rgb[:, k]) for k in range(3)], 1)
        t = np.interp(s, TF.s, TF.tau)
        e = np.trapezoid(c * t[:, None], u, axis=0) * l
        np.testing.assert_allclose(segment_integral(TF, sf, sb, l, "emission_only")[:3], e, rtol=1e-8, atol=1e-12)
        a = 1 - np.exp(-np.trapezoid(t, u) * l)
        got = segment_integral(TF, sf, sb, l, AbsorptionOnly())
        np.testing.assert_allclose(got, [0, 0, 0, a], rtol=1e-8)
        # emission only equals emission-absorption in the limit of no attenuation
    assert not EmissionOnly().needs_sorting and EmissionAbsorption().needs_sorting


def test_mip():
    got = segment_integral(TF, 0.1, 0.5, 1.0, MaximumIntensity())
    # colour max over [0.1, 0.5]: red at 0.1 is 2/3, green peaks 1 at 0.3, blue at 0.5 is 2/3
    np.testing.assert_allclose(got, [2 / 3, 1, 2 / 3, 0.5], rtol=1e-14)
    np.testing.assert_allclose(segment_integral(TF, 0.5, 0.1, 3.0, "mip"), got)


def test_isosurfaces():
    m = Isosurface((0.3, 0.7), colors=((1, 0, 0), (0, 0, 1)))
    got = segment_integral(None, np.array([0.0, 1.0, 0.4, 0.5, 0.7]), np.array([1.0, 0.0, 0.5, 0.9, 0.7]), 1.0, m)
    np.testing.assert_allclose(got, [[1, 0, 0, 1], [0, 0, 1, 1], [0, 0, 0, 0], [0, 0, 1, 1], [0, 0, 1, 1]])
    assert not m.needs_sorting
    semi = Isosurface((0.3, 0.7), colors=((1, 0, 0), (0, 0, 1)), opacities=(0.5, 0.5))
    assert semi.needs_sorting
    np.testing.assert_allclose(segment_integral(None, 0.0, 1.0, 1.0, semi), [0.5, 0, 0.25, 0.75])
    with pytest.raises(ValueError, match="one \\(r, g, b\\) colour and one opacity"):
        Isosurface((0.1, 0.2), colors=((1, 1, 1),))


def test_lighting_and_depth_cue():
    g = np.array([[0, 0, 2.0], [0, 0, -1.0], [0, 0, 0]])
    col = isosurface_lighting(g, [0.1, 0.1, 0.1], [([0, 0, 1], [1, 0.5, 0])])
    np.testing.assert_allclose(col, [[1.1, 0.6, 0.1], [1.1, 0.6, 0.1], [0.1, 0.1, 0.1]])
    d = DepthCue(near=1.0, far=3.0)
    np.testing.assert_allclose(d.weight([0.0, 2.0, 5.0]), [1.0, 0.5, 0.0])
    np.testing.assert_allclose(DepthCue(near=1.0, mode="exp", density=2.0).weight(2.0), np.exp(-2.0))
    np.testing.assert_allclose(segment_integral(TF, 0.2, 0.4, 1.0, d), segment_integral(TF, 0.2, 0.4, 1.0, "emission_only"))


def test_get_model_errors():
    assert isinstance(get_model("ea"), EmissionAbsorption)
    with pytest.raises(ValueError, match="unknown optical model"):
        get_model("xray")
    with pytest.raises(ValueError, match="emission must be"):
        EmissionAbsorption("plain")


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=40, deadline=None)
@given(sf=st.floats(-0.2, 1.2), sb=st.floats(-0.2, 1.2), l=st.floats(1e-3, 20.0), u=st.floats(0.05, 0.95))
def test_ea_splitting_composes_front_to_back(sf, sb, l, u):
    # Splitting a segment at u and compositing the halves front to back (seed 000's formula)
    # must give the whole segment: an identity of the integral, independent of the code.
    sm = sf + (sb - sf) * u
    a = segment_integral(TF, sf, sm, u * l)
    b = segment_integral(TF, sm, sb, (1 - u) * l)
    whole = segment_integral(TF, sf, sb, l)
    comp = np.r_[a[:3] + (1 - a[3]) * b[:3], 1 - (1 - a[3]) * (1 - b[3])]
    np.testing.assert_allclose(comp, whole, rtol=1e-12, atol=1e-14)
