"""Pre-integration benchmark: build time and table error against the float64 segment integral,
per resolution, for the exact build and Engel et al.'s approximation.

Run: ``python benchmarks/bench_preintegration.py`` (prints Markdown tables) or
``pytest benchmarks/bench_preintegration.py -m benchmark``.
"""
from __future__ import annotations

import time

import pytest

from celproj.optics.preintegration import build_table, table_error
from celproj.optics.transfer import TransferFunction

# A transfer function with a sharp, strongly absorbing feature (optical depth up to 8 per
# unit length) next to a thin one; segments up to l_max = 1.
TF = TransferFunction([0.0, 0.3, 0.35, 0.4, 0.7, 1.0],
                      [[0.1, 0.1, 0.8], [0.2, 0.8, 0.2], [1.0, 1.0, 0.2], [0.2, 0.8, 0.2], [0.8, 0.2, 0.1], [1, 1, 1]],
                      [0.1, 0.2, 8.0, 0.2, 1.0, 3.0])
# The same colours with a thin medium (optical depth at most 0.3 per unit length), where
# Engel's neglect of the attenuation inside a segment matters less.
TF_THIN = TF.scaled(0.3 / 8.0)
RESOLUTIONS = [(32, 16), (64, 32), (128, 64), (256, 128)]


def run(resolutions=RESOLUTIONS, n=4000, length_axis="linear", tf=TF):
    rows = []
    for n_s, n_l in resolutions:
        for method in ("exact", "engel"):
            t0 = time.perf_counter()
            tab = build_table(tf, n_s=n_s, n_l=n_l, l_max=1.0, method=method, length_axis=length_axis, cache=False)
            dt = time.perf_counter() - t0
            e = table_error(tab, tf, n=n, seed=2)
            rows.append((n_s, n_l, method, length_axis, dt, e["max"], e["rms"]))
    return rows


@pytest.mark.benchmark
def test_exact_error_decreases():
    rows = [r for r in run(RESOLUTIONS[:3], n=2000) if r[2] == "exact"]
    assert rows[-1][6] < rows[0][6] / 4


def main():
    build_table(TF, n_s=4, n_l=4, cache=False)   # compile
    print("| n_s | n_l | build | length axis | time (s) | max abs error | rms error |")
    print("|---|---|---|---|---|---|---|")
    for r in run() + run([(64, 32), (128, 64)], length_axis="log"):
        print(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} | {r[4]:.2f} | {r[5]:.2e} | {r[6]:.2e} |")
    print()
    print("thin medium (extinction scaled by 0.3/8):")
    print("| n_s | n_l | build | length axis | time (s) | max abs error | rms error |")
    print("|---|---|---|---|---|---|---|")
    for r in run(RESOLUTIONS[:3], tf=TF_THIN):
        print(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} | {r[4]:.2f} | {r[5]:.2e} | {r[6]:.2e} |")


if __name__ == "__main__":
    main()
