"""Texture shader stage consistency (TS Tables 3.A, 3.B, 3.D; 3.8.13.1.*; TS2 3.8.13.1.22-23).

Consistency depends only on the configuration and on the bound textures (their targets,
completeness and formats), never on fragment values, so it is decided once per draw by
:func:`analyse`. An inconsistent stage operates exactly as NONE: RGBA result (0,0,0,0) and an
invalid shader result; stages that depend on it (previous texture input, i-1, i-2 or i+1
partner) become inconsistent in turn.

Order of decision: stages are decided in unit order, since every dependency points to an
earlier unit, except DOT_PRODUCT_DIFFUSE_CUBE_MAP's on unit i+1. A diffuse stage is first
decided on its other rules, the reflect stage after it reads that provisional answer (its
i-1 rule), and then the diffuse stage is final: consistent iff provisionally consistent and
unit i+1 is a consistent (CONST_EYE_)REFLECT_CUBE_MAP stage. Nothing else can read the
diffuse stage before unit i+2, so this is exact.
"""
from __future__ import annotations

from dataclasses import dataclass

from .. import gl
from . import ir

__all__ = ["ResultType", "StageInfo", "analyse", "texture_format", "TARGET_ENUM"]

TARGET_ENUM = {
    "TEXTURE_1D": gl.TEXTURE_1D, "TEXTURE_2D": gl.TEXTURE_2D, "TEXTURE_3D": gl.TEXTURE_3D,
    "TEXTURE_CUBE_MAP": gl.TEXTURE_CUBE_MAP, "TEXTURE_RECTANGLE": gl.TEXTURE_RECTANGLE_NV,
}
_BASE_NAMES = {
    gl.ALPHA: "ALPHA", gl.LUMINANCE: "LUMINANCE", gl.LUMINANCE_ALPHA: "LUMINANCE_ALPHA",
    gl.INTENSITY: "INTENSITY", gl.RGB: "RGB", gl.RGBA: "RGBA", gl.HILO_NV: "HILO",
    gl.DSDT_NV: "DSDT", gl.DSDT_MAG_NV: "DSDT_MAG", gl.DSDT_MAG_INTENSITY_NV: "DSDT_MAG_INTENSITY",
}
COLOR_BASES = frozenset({"ALPHA", "LUMINANCE", "LUMINANCE_ALPHA", "INTENSITY", "RGB", "RGBA"})
DSDT_BASES = frozenset({"DSDT", "DSDT_MAG", "DSDT_MAG_INTENSITY"})


@dataclass(frozen=True)
class ResultType:
    """Type of a texture shader result (TS Table 3.D).

    Attributes
    ----------
    kind : str
        ``"RGBA"``, ``"HILO"``, ``"DSDT"`` (texture offset group), ``"FLOAT"`` or ``"INVALID"``.
    signedness : str or None
        ``"unsigned"``, ``"signed"`` or ``"mixed"`` over the stored components.
    base : str or None
        Base internal format of the texture the result was fetched from (None if none).
    """

    kind: str
    signedness: str | None = None
    base: str | None = None


INVALID = ResultType("INVALID")


@dataclass(frozen=True)
class StageInfo:
    """What one stage does for a given set of bound textures.

    Attributes
    ----------
    unit : int
    requested : str
        The configured SHADER_OPERATION.
    operation : str
        The operation it performs: ``requested`` if consistent, else ``"NONE"``.
    consistent : bool
        SHADER_CONSISTENT_NV.
    result : ResultType
    fetch_base : str or None
        Base format of the fetched texture (fetching operations only).
    reason : str
        Why the stage is inconsistent (empty if consistent), for debugging sanity.
    """

    unit: int
    requested: str
    operation: str
    consistent: bool
    result: ResultType
    fetch_base: str | None = None
    reason: str = ""


def texture_format(tex) -> tuple[str, tuple]:
    """(base format name, per-component signed flags) of a texture object.

    Reads ``tex.internal_format`` (a :class:`gpuemu.texture.formats.InternalFormat`) when present,
    else ``tex.base_format`` (name or GL enumerant) and ``tex.signed`` (default unsigned).
    """
    fmt = getattr(tex, "internal_format", None)
    if fmt is None or not hasattr(fmt, "base"):
        fmt = getattr(tex, "format", None)
    if fmt is not None and hasattr(fmt, "base"):
        base = str(fmt.base)
        if base == "DEPTH_COMPONENT":
            # GL 1.4 3.8.5: treated as the LUMINANCE, INTENSITY or ALPHA texture its
            # DEPTH_TEXTURE_MODE names (``base_format``); unsigned
            base = tex.base_format
        return base, tuple(bool(x) for x in fmt.signed)
    base = tex.base_format
    if not isinstance(base, str):
        base = _BASE_NAMES[int(base)]
    base = base.removesuffix("_NV")
    signed = getattr(tex, "signed", None)
    if signed is None:
        signed = (False,)
    return base, tuple(bool(x) for x in signed)


def _target_of(tex):
    t = tex.target
    return int(t) if not isinstance(t, str) else TARGET_ENUM[t.removesuffix("_NV").removesuffix("_ARB")]


def _signedness(signed: tuple) -> str:
    if all(signed):
        return "signed"
    if not any(signed):
        return "unsigned"
    return "mixed"


def _target_check(op: str, unit: int, textures) -> tuple:
    """(ok, base, signedness, reason) for the texture target an operation accesses."""
    target = ir.FETCH_TARGET[op]
    tex = textures.get(unit) if textures is not None else None
    if tex is None:
        return False, None, None, f"no texture bound to the {target} target of unit {unit}"
    if _target_of(tex) != TARGET_ENUM[target]:
        return False, None, None, f"unit {unit}'s texture is not a {target} texture"
    if not tex.is_complete():
        return False, None, None, f"the {target} texture of unit {unit} is not complete"
    base, signed = texture_format(tex)
    return True, base, _signedness(signed), ""


def _fetched_type(base: str, signedness: str) -> ResultType:
    if base in COLOR_BASES:
        return ResultType("RGBA", signedness, base)
    if base == "HILO":
        return ResultType("HILO", signedness, base)
    return ResultType("DSDT", signedness, base)


def _dot_input_ok(prev: StageInfo, infos) -> str:
    """Reason why a stage's previous input cannot feed a dot product ('' if it can)."""
    r = prev.result
    if not prev.consistent:
        return f"previous texture input unit {prev.unit} is inconsistent"
    if prev.requested == "DOT_PRODUCT":
        return f"previous texture input unit {prev.unit} is a DOT_PRODUCT stage"
    if r.kind == "INVALID":
        return f"previous texture input unit {prev.unit} has an invalid result"
    if r.kind not in ("RGBA", "HILO") or r.base == "DSDT_MAG_INTENSITY":
        return f"previous texture input unit {prev.unit} is neither RGBA nor HILO"
    if r.signedness == "mixed":
        return f"previous texture input unit {prev.unit} has mixed signedness"
    return ""


def _prev_common(prev: StageInfo) -> str:
    if not prev.consistent:
        return f"previous texture input unit {prev.unit} is inconsistent"
    if prev.requested == "DOT_PRODUCT":
        return f"previous texture input unit {prev.unit} is a DOT_PRODUCT stage"
    if prev.result.kind == "INVALID":
        return f"previous texture input unit {prev.unit} has an invalid result"
    return ""


def _partner(infos, unit: int, allowed: tuple, what: str) -> str:
    if unit < 0 or unit >= len(infos):
        return f"there is no unit {unit} ({what})"
    p = infos[unit]
    if p.requested not in allowed:
        return f"unit {unit} ({what}) is {p.requested}, not {' or '.join(allowed)}"
    if not p.consistent:
        return f"unit {unit} ({what}) is inconsistent"
    return ""


def _decide(unit: int, st: ir.Stage, infos: list, textures) -> StageInfo:
    op = st.operation
    reason = ""
    base = signedness = None
    if op in ir.FETCH_TARGET:
        ok, base, signedness, reason = _target_check(op, unit, textures)
    prev = infos[st.previous_input] if (op in ir.USES_PREVIOUS_INPUT and st.previous_input < unit) else None
    if not reason and op in ir.USES_PREVIOUS_INPUT and prev is None:
        reason = "PREVIOUS_TEXTURE_INPUT does not name an earlier unit"
    if not reason and op.startswith("OFFSET_TEXTURE"):
        scaled = op.endswith("_SCALE")
        reason = _prev_common(prev)
        wanted = ("DSDT_MAG", "DSDT_MAG_INTENSITY") if scaled else tuple(sorted(DSDT_BASES))
        if not reason and prev.result.base not in wanted:
            reason = f"previous texture input unit {prev.unit}'s base format is not {' or '.join(wanted)}"
        if not reason and scaled and (base not in COLOR_BASES or signedness != "unsigned"):
            reason = f"the texture of unit {unit} is not unsigned RGBA"
    elif not reason and op.startswith("DEPENDENT_"):
        reason = _prev_common(prev)
        r = prev.result
        if not reason and (r.kind != "RGBA" or r.base == "DSDT_MAG_INTENSITY"):
            reason = f"previous texture input unit {prev.unit} is not RGBA"
        if not reason and r.signedness != "unsigned":
            reason = f"previous texture input unit {prev.unit} has signed components"
    elif not reason and op in ir.DOT_OPERATIONS:
        reason = _dot_input_ok(prev, infos)
        if not reason and op in ("DOT_PRODUCT_TEXTURE_2D", "DOT_PRODUCT_TEXTURE_RECTANGLE",
                                 "DOT_PRODUCT_DEPTH_REPLACE", "DOT_PRODUCT_DIFFUSE_CUBE_MAP"):
            reason = _partner(infos, unit - 1, ("DOT_PRODUCT",), "i-1")
        if not reason and op in ("DOT_PRODUCT_TEXTURE_CUBE_MAP", "DOT_PRODUCT_TEXTURE_3D"):
            reason = (_partner(infos, unit - 1, ("DOT_PRODUCT",), "i-1")
                      or _partner(infos, unit - 2, ("DOT_PRODUCT",), "i-2"))
        if not reason and op in ("DOT_PRODUCT_REFLECT_CUBE_MAP", "DOT_PRODUCT_CONST_EYE_REFLECT_CUBE_MAP"):
            if st.previous_input in (unit - 1, unit - 2):
                reason = "PREVIOUS_TEXTURE_INPUT refers to unit i-1 or i-2"
            reason = reason or (
                _partner(infos, unit - 2, ("DOT_PRODUCT",), "i-2")
                or _partner(infos, unit - 1, ("DOT_PRODUCT", "DOT_PRODUCT_DIFFUSE_CUBE_MAP"), "i-1"))
        if not reason and op == "DOT_PRODUCT_DEPTH_REPLACE":
            for p in infos:
                if p.requested == "DOT_PRODUCT_DEPTH_REPLACE" and p.consistent:
                    reason = f"unit {p.unit} already performs a consistent depth replace"
                    break
    if reason:
        return StageInfo(unit, op, "NONE", False, INVALID, None, reason)
    if op in ir.FETCH_TARGET:
        if op in ("OFFSET_TEXTURE_2D_SCALE", "OFFSET_TEXTURE_RECTANGLE_SCALE"):
            result = ResultType("RGBA", "unsigned", base)
        else:
            result = _fetched_type(base, signedness)
        return StageInfo(unit, op, op, True, result, base)
    if op == "PASS_THROUGH":
        return StageInfo(unit, op, op, True, ResultType("RGBA", "unsigned", None))
    if op == "DOT_PRODUCT":
        return StageInfo(unit, op, op, True, ResultType("FLOAT"))
    # NONE, CULL_FRAGMENT, DOT_PRODUCT_DEPTH_REPLACE: always an invalid shader result.
    return StageInfo(unit, op, op, True, INVALID)


def analyse(program: ir.Program, textures=None) -> tuple:
    """Decide consistency and result types of every stage.

    Parameters
    ----------
    program : ir.Program
    textures : dict int -> texture, optional
        The texture bound to each unit (the one of the target its operation accesses).

    Returns
    -------
    tuple of StageInfo
        One per unit.
    """
    textures = textures or {}
    infos: list[StageInfo] = []
    for unit, st in enumerate(program.stages):
        info = _decide(unit, st, infos, textures)
        infos.append(info)
        # Finalise a diffuse stage at unit-1 now that its i+1 partner is decided.
        if unit >= 1 and infos[unit - 1].requested == "DOT_PRODUCT_DIFFUSE_CUBE_MAP" and infos[unit - 1].consistent:
            why = _partner(infos, unit, ("DOT_PRODUCT_REFLECT_CUBE_MAP",
                                         "DOT_PRODUCT_CONST_EYE_REFLECT_CUBE_MAP"), "i+1")
            if why:
                d = infos[unit - 1]
                infos[unit - 1] = StageInfo(d.unit, d.requested, "NONE", False, INVALID, None, why)
    last = infos[-1]
    if last.requested == "DOT_PRODUCT_DIFFUSE_CUBE_MAP" and last.consistent:
        infos[-1] = StageInfo(last.unit, last.requested, "NONE", False, INVALID, None, "there is no unit i+1")
    return tuple(infos)
