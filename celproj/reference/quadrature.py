"""Quadrature constants and the Gauss-Legendre error bound of the reference ray caster.

Part of :mod:`celproj.reference` (the package docstring describes the method).
"""
from __future__ import annotations

import numpy as np


#: Kernel codes of the optical models.
MODEL_CODES = {"emission_absorption": 0, "emission_only": 1, "absorption_only": 2, "mip": 3,
               "isosurface": 4, "depth_cue": 5}

N_GAUSS = 8                    # Gauss-Legendre nodes per sub-piece of the exponential integrals
_GX, _GW = np.polynomial.legendre.leggauss(N_GAUSS)
_GX = np.ascontiguousarray(0.5 * (_GX + 1.0))                # nodes on [0, 1]
_GW = np.ascontiguousarray(0.5 * _GW)
_G3X, _G3W = np.polynomial.legendre.leggauss(3)              # exact up to degree 5
_G3X = np.ascontiguousarray(0.5 * (_G3X + 1.0))
_G3W = np.ascontiguousarray(0.5 * _G3W)
N_LEVELS = 12                  # a-posteriori refinement levels (delta halves per level)
EPS_DIR = 1e-13                # |n . r| below this: the face is parallel to the ray (ignored)
TIE_REL = 1e-12                # exit-face ties: within this times the cell's longest edge
ENTRY_REL = 1e-12              # entry/exit overlap tolerance, times the mesh diagonal
AMBIENT = 0.2                  # lit isosurfaces: default ambient and headlight colour, the
HEADLIGHT = 0.8                # same as the emulated model's (celproj.projection.models.iso)


# ------------------------------------------------------------------ quadrature constants
def gauss_error_constant(delta: float, n: int = N_GAUSS) -> tuple[float, float]:
    """Error constant of ``n``-point Gauss-Legendre on a sub-piece with exponent variation
    ``delta``.

    For ``f(y) = P(y) exp(-Q(y))`` on ``[0, w]`` with quadratic ``P`` and ``Q`` and
    ``|Q'(0)| w + |Q''/2| w^2 <= delta``, Trefethen's bound for Gauss quadrature of a function
    analytic in the Bernstein ellipse ``E_rho`` (ATAP, Theorem 19.3:
    ``|I - I_n| <= 64 M / (15 (rho^2 - 1) rho^(2n))`` on ``[-1, 1]``) gives

    ``|error| <= (w / 2) E exp(-Q(0)) (|P(0)| + |P'(0)| w Z + |P''/2| w^2 Z^2)``

    with ``Z = (1 + (rho + 1/rho) / 2) / 2`` (the largest ``|y / w|`` on the ellipse) and
    ``E = 64 exp(delta Z^2) / (15 (rho^2 - 1) rho^(2n))``. ``rho`` is chosen to minimise
    ``E Z^2``. Returns ``(E, Z)``.
    """
    rho = np.exp(np.linspace(np.log(1.05), np.log(400.0), 2000))
    a = 0.5 * (rho + 1.0 / rho)
    Z = 0.5 * (1.0 + a)
    with np.errstate(over="ignore"):
        logE = np.log(64.0 / 15.0) + delta * Z * Z - np.log(rho * rho - 1.0) - 2 * n * np.log(rho)
    k = int(np.argmin(logE + 2 * np.log(Z)))
    return float(np.exp(logE[k])), float(Z[k])


def quadrature_levels(tol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sub-piece sizes ``delta`` (optical-depth variation per Gauss sub-piece) for the
    refinement levels of a tolerance, and their error constants.

    Level 0 takes the largest ``delta`` whose constant ``E Z^2`` is at most ``tol / 8`` (a
    pixel whose emission integral is at most 1 then has a quadrature bound near ``tol / 4``);
    each further level halves ``delta``. Returns ``(delta, E, Z)``, each ``(N_LEVELS,)`` float64.
    """
    grid = np.exp(np.linspace(np.log(1e-3), np.log(24.0), 400))
    best = grid[0]
    for d in grid:
        E, Z = gauss_error_constant(float(d))
        if E * Z * Z <= tol / 8.0:
            best = d
        else:
            break
    deltas = best / 2.0 ** np.arange(N_LEVELS)
    EZ = np.array([gauss_error_constant(float(d)) for d in deltas])
    return deltas.astype(np.float64), np.ascontiguousarray(EZ[:, 0]), np.ascontiguousarray(EZ[:, 1])


