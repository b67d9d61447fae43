"""Parameters and GL state of an ARB fragment program: the values of ``program.env[]``,
``program.local[]`` and the ``state.*`` bindings (3.11.8), and whether lambda matters for a
texture's lookups. Shared by the staged programs (:mod:`gpuemu.arbfp.program`) and the fused
lane (:mod:`gpuemu.pipeline.arbfp_stage`)."""

from __future__ import annotations

import re

import numpy as np

from . import ir
from .parser import DEFAULT_LIMITS, Limits

__all__ = ["state_vector", "resolve_params", "lod_matters"]

_MAT_DEFAULT = {
    "ambient": (0.2, 0.2, 0.2, 1.0), "diffuse": (0.8, 0.8, 0.8, 1.0),
    "specular": (0.0, 0.0, 0.0, 1.0), "emission": (0.0, 0.0, 0.0, 1.0),
    "shininess": (0.0, 0.0, 0.0, 1.0),
}


def _lookup(state: dict, name: str):
    for k in (name, "state." + name):
        if k in state:
            return state[k]
    return None


def _vec(v, name: str) -> np.ndarray:
    a = np.asarray(v, np.float64).reshape(-1)
    if a.size == 1 and name.endswith("shininess"):
        a = np.array([a[0], 0.0, 0.0, 1.0])
    if a.size != 4:
        raise ValueError(f"state {name!r} must be 4 values, not {a.size}")
    return a


def _matrix(state: dict, base: str) -> np.ndarray:
    """4x4 float64 matrix (row-major, M[row, col]) for ``modelview[0]``, ``mvp``, ..."""
    keys = [base]
    if base == "modelview[0]":
        keys.append("modelview")
    if base == "texture[0]":
        keys.append("texture")
    for k in keys:
        m = _lookup(state, "matrix." + k)
        if m is None:
            m = _lookup(state, k)
        if m is not None:
            m = np.asarray(m, np.float64)
            if m.shape != (4, 4):
                raise ValueError(f"matrix {k!r} must have shape (4, 4), not {m.shape}")
            return m
    if base == "mvp":
        return _matrix(state, "projection") @ _matrix(state, "modelview[0]")
    return np.eye(4)


def state_vector(name: str, state: dict | None = None) -> np.ndarray:
    """The value of a canonical state binding (``"state.fog.color"``, ...) as float64 (4,).

    ``state`` maps binding names (with or without ``"state."``) to 4 values, and matrix
    names (``"modelview"``/``"modelview[0]"``, ``"projection"``, ``"texture[n]"``,
    ``"program[n]"``, ``"palette[n]"``; ``"mvp"`` is P * M0 unless given) to 4x4 arrays
    (row-major: ``M[row, col]``). Missing entries take GL's initial values. ``fog.params``
    may also be given as ``fog.density``, ``fog.start``, ``fog.end``; ``depth.range`` as
    ``(near, far)``. Derived vectors (light products, scene colours, half vectors, inverse
    and transposed matrices) are computed in float64 from the base values.
    """
    state = state or {}
    n = name[len("state."):] if name.startswith("state.") else name
    direct = _lookup(state, n)
    if direct is not None and not n.startswith("matrix."):
        if n == "depth.range" and np.size(direct) == 2:
            near, far = np.asarray(direct, np.float64)
            return np.array([near, far, far - near, 1.0])
        return _vec(direct, n)
    m = re.fullmatch(r"matrix\.(\w+(?:\[\d+\])?)(?:\.(inverse|transpose|invtrans))?"
                     r"\.row\[(\d)\]", n)
    if m:
        base, mod, row = m.group(1), m.group(2), int(m.group(3))
        if base in ("modelview", "texture"):
            base += "[0]"
        mat = _matrix(state, base)
        if mod in ("inverse", "invtrans"):
            mat = np.linalg.inv(mat)
        if mod in ("transpose", "invtrans"):
            mat = mat.T
        return mat[row].copy()
    m = re.fullmatch(r"material\.(front|back)\.(\w+)", n)
    if m:
        v = _lookup(state, n)
        if v is None and m.group(1) == "front":
            v = _lookup(state, f"material.{m.group(2)}")
        return _vec(v, n) if v is not None else np.array(_MAT_DEFAULT[m.group(2)])
    m = re.fullmatch(r"light\[(\d+)\]\.(.+)", n)
    if m:
        i, prop = int(m.group(1)), m.group(2)
        if prop in ("ambient",):
            return np.array([0.0, 0.0, 0.0, 1.0])
        if prop in ("diffuse", "specular"):
            return np.array([1.0, 1.0, 1.0, 1.0] if i == 0 else [0.0, 0.0, 0.0, 1.0])
        if prop == "position":
            return np.array([0.0, 0.0, 1.0, 0.0])
        if prop == "attenuation":
            return np.array([1.0, 0.0, 0.0, 0.0])
        if prop == "spot.direction":
            return np.array([0.0, 0.0, -1.0, -1.0])
        if prop == "half":
            # P: the unit vector from the eye (0, 0, 0, 1) to the light's eye-space position
            # (2.13.1: its direction for w = 0, else the point xyz / w)
            pos = state_vector(f"light[{i}].position", state)
            p = pos[:3] / pos[3] if pos[3] != 0 else pos[:3]
            if np.linalg.norm(p) > 0:
                p = p / np.linalg.norm(p)
            h = p + np.array([0.0, 0.0, 1.0])
            nh = np.linalg.norm(h)
            h = h / nh if nh > 0 else h
            return np.array([h[0], h[1], h[2], 1.0])
    if n == "lightmodel.ambient":
        return np.array([0.2, 0.2, 0.2, 1.0])
    m = re.fullmatch(r"lightmodel\.(front|back)\.scenecolor", n)
    if m:
        f = m.group(1)
        acs = state_vector("lightmodel.ambient", state)
        acm = state_vector(f"material.{f}.ambient", state)
        ecm = state_vector(f"material.{f}.emission", state)
        dcm = state_vector(f"material.{f}.diffuse", state)
        c = acs * acm + ecm
        return np.array([c[0], c[1], c[2], dcm[3]])
    m = re.fullmatch(r"lightprod\[(\d+)\]\.(front|back)\.(\w+)", n)
    if m:
        light = state_vector(f"light[{m.group(1)}].{m.group(3)}", state)
        mat = state_vector(f"material.{m.group(2)}.{m.group(3)}", state)
        p = light * mat
        return np.array([p[0], p[1], p[2], mat[3]])
    if re.fullmatch(r"texenv\[\d+\]\.color", n):
        v = _lookup(state, "texenv.color") if n == "texenv[0].color" else None
        return _vec(v, n) if v is not None else np.zeros(4)
    if n == "fog.color":
        return np.zeros(4)
    if n == "fog.params":
        def get(key, default):
            v = _lookup(state, key)
            return float(default if v is None else v)
        d, s, e = get("fog.density", 1.0), get("fog.start", 0.0), get("fog.end", 1.0)
        with np.errstate(divide="ignore"):
            inv = 1.0 / np.float64(e - s)
        return np.array([d, s, e, inv])
    if n == "depth.range":
        return np.array([0.0, 1.0, 1.0, 1.0])
    raise ValueError(f"unknown state binding {name!r}")


def _param_file(values, count: int, what: str) -> dict:
    if values is None:
        return {}
    if isinstance(values, dict):
        return {int(k): v for k, v in values.items()}
    a = np.asarray(values, np.float64)
    if a.ndim != 2 or a.shape[1] != 4:
        raise ValueError(f"program {what} parameters must be an (n, 4) array or a dict "
                         f"index -> 4 values, not shape {a.shape}")
    return {i: a[i] for i in range(min(a.shape[0], count))}


def resolve_params(program: ir.Program, env=None, local=None, state=None,
                   limits: Limits = DEFAULT_LIMITS) -> np.ndarray:
    """Values of ``program.params`` as float32 (P, 4).

    Parameters
    ----------
    env, local : (n, 4) array or dict int -> 4 values, optional
        program.env[] / program.local[] (unset entries are (0, 0, 0, 0), 3.11.8).
    state : dict, optional
        See :func:`state_vector`.
    """
    envd = _param_file(env, limits.max_env_parameters, "env")
    locd = _param_file(local, limits.max_local_parameters, "local")
    out = np.zeros((len(program.params), 4), np.float32)
    for i, p in enumerate(program.params):
        if p.kind == "const":
            out[i] = p.value
        elif p.kind in ("env", "local"):
            d = envd if p.kind == "env" else locd
            v = d.get(p.value[0])
            if v is not None:
                out[i] = _vec(v, f"program.{p.kind}[{p.value[0]}]")
        else:
            with np.errstate(over="ignore"):
                out[i] = state_vector(p.value[0], state).astype(np.float32)
    return out


def lod_matters(tex) -> bool:
    """Whether lambda can change a lookup of ``tex`` (3.8.8): not for a texture without a
    mipmap whose minification and magnification filters are the same (either branch of the
    c test samples the base level alike), so its derivatives need not be computed."""
    return bool(getattr(tex, "mipmapped", True)) or \
        getattr(tex, "min_filter", None) != getattr(tex, "mag_filter", None)
