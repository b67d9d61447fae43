"""Image error figures of an emulated render against the reference.

Both images are premultiplied (associated) RGBA in the same pixel order (``RenderResult.pixels``
and :func:`celproj.reference.render_reference` both put row 0 at the bottom). Values are in
[0, 1] for every model of :mod:`celproj.optics.optical` (the reference does not clamp, the RGBA8
framebuffer does; the comparison takes both as they are, so a clamp that changes a value
counts as error).

Figures (``docs/error_and_stability.md``):

* per channel ``c`` of R, G, B, A over all ``N`` pixels, ``e = image - reference``:
  ``rmse_c = sqrt(mean(e^2))``, ``max_c = max |e|``, ``p99_c`` = the 99th percentile of ``|e|``
  (numpy's linear interpolation between order statistics);
* over all four channels together: ``rmse`` (the root of the mean of all ``4 N`` squared
  errors), ``max``, ``p99``, and ``psnr = 10 log10(1 / mse)`` dB (peak value 1; ``inf`` for
  identical images);
* ``nan`` and ``inf``: how many values of ``image`` are NaN or infinite. Such a value counts as
  an error of ``inf`` (so ``max`` and ``rmse`` are ``inf`` and ``psnr`` is ``-inf``): a
  non-finite pixel is never hidden by an average.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["CHANNELS", "error_figures", "psnr", "bounded", "nonfinite_counts"]

CHANNELS = ("r", "g", "b", "a")


def nonfinite_counts(image) -> tuple[int, int]:
    """``(NaN count, Inf count)`` of an array."""
    a = np.asarray(image)
    return int(np.count_nonzero(np.isnan(a))), int(np.count_nonzero(np.isinf(a)))


def bounded(image, lo: float = 0.0, hi: float = 1.0, slack: float = 1e-6) -> bool:
    """True if every value is finite and within ``[lo - slack, hi + slack]``."""
    a = np.asarray(image, np.float64)
    return bool(np.all(np.isfinite(a)) and np.all(a >= lo - slack) and np.all(a <= hi + slack))


def psnr(mse: float, peak: float = 1.0) -> float:
    """Peak signal-to-noise ratio in dB for a mean squared error (``inf`` for 0)."""
    if not math.isfinite(mse):
        return -math.inf
    if mse <= 0.0:
        return math.inf
    return 10.0 * math.log10(peak * peak / mse)


def error_figures(image, reference) -> dict:
    """Error figures of ``image`` against ``reference``.

    Parameters
    ----------
    image, reference : array_like, shape (H, W, 4)
        Premultiplied RGBA (float32 or float64); same shape.

    Returns
    -------
    dict
        ``rmse``, ``max``, ``p99``, ``psnr`` (all channels), ``rmse_r`` ... ``p99_a`` (per
        channel), ``nan``, ``inf`` (counts in ``image``), ``pixels``; plain Python floats/ints.
    """
    img = np.asarray(image, np.float64)
    ref = np.asarray(reference, np.float64)
    if img.shape != ref.shape or img.ndim != 3 or img.shape[-1] != 4:
        raise ValueError(f"images must both be (H, W, 4), got {img.shape} and {ref.shape}")
    n_nan, n_inf = nonfinite_counts(img)
    err = np.abs(img - ref)
    err[~np.isfinite(err)] = np.inf          # a NaN pixel is an infinite error
    flat = err.reshape(-1, 4)
    out = {"pixels": int(flat.shape[0]), "nan": n_nan, "inf": n_inf}
    with np.errstate(over="ignore", invalid="ignore"):
        sq = flat * flat
        for c, name in enumerate(CHANNELS):
            col = flat[:, c]
            out[f"rmse_{name}"] = float(np.sqrt(np.mean(sq[:, c])))
            out[f"max_{name}"] = float(col.max())
            out[f"p99_{name}"] = float(np.percentile(col, 99.0)) if np.all(np.isfinite(col)) \
                else math.inf
        mse = float(np.mean(sq))
    out["rmse"] = math.sqrt(mse) if math.isfinite(mse) else math.inf
    out["max"] = float(flat.max())
    out["p99"] = float(np.percentile(flat, 99.0)) if np.all(np.isfinite(flat)) else math.inf
    out["psnr"] = psnr(mse)
    return out
