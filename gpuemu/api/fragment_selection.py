"""Which fragment-shading configuration a draw uses: plugged Python objects
(``set_fragment_shader``), an ARB fragment program, the extensions' state-built ones, or the
conventional texture environments: a mixin of :class:`gpuemu.Context`."""
from __future__ import annotations

from .. import gl
from ..pipeline.batch import BoundTextures
from ._common import any_enum_name as _enum_name

#: Caps that select a fragment-shading configuration instead of the conventional texenv.
FRAGMENT_CAPS = (gl.TEXTURE_SHADER_NV, gl.REGISTER_COMBINERS_NV, gl.FRAGMENT_SHADER_ATI)


class FragmentShaderSelection:
    """The fragment configuration of the next draw."""

    # ================================================================== fragment shading
    def set_fragment_shader(self, obj, *, when: tuple[int, ...] | int | None = None) -> None:
        """Plug a fragment-shading configuration (``shade(frags, textures) -> (rgba, keep)``).

        Parameters
        ----------
        obj : object with ``shade`` or None
            None removes the configuration registered for ``when`` (or the unconditional one).
        when : cap or tuple of caps, optional
            Use ``obj`` only while all these caps are enabled (e.g. ``gl.REGISTER_COMBINERS_NV``
            or ``(gl.TEXTURE_SHADER_NV, gl.REGISTER_COMBINERS_NV)``). Without it, ``obj``
            replaces the conventional texture environment unconditionally.

        Notes
        -----
        Optional attributes of ``obj`` limit what is interpolated for it: ``texture_units``
        (the TEXi it reads; default all) and ``attributes_read`` (which of ``"COL1"`` and
        ``"FOGC"`` it reads; default both; ``COL0`` is always interpolated).
        """
        if obj is not None and not callable(getattr(obj, "shade", None)):
            raise TypeError("set_fragment_shader: the object needs a shade(frags, textures) "
                            "method")
        if when is None:
            self._fragment_shader = obj
            return
        caps = (when,) if isinstance(when, int) else tuple(when)
        for c in caps:
            if c not in FRAGMENT_CAPS:
                raise ValueError(f"set_fragment_shader: {_enum_name(c)} is not one of "
                                 "TEXTURE_SHADER_NV, REGISTER_COMBINERS_NV, FRAGMENT_SHADER_ATI")
        self._fragment_configs = [(k, o) for k, o in self._fragment_configs if k != caps]
        if obj is not None:
            self._fragment_configs.insert(0, (caps, obj))

    def active_fragment_shader(self):
        """The configuration the next draw uses, or None for conventional texenv."""
        return self._fragment_config()[1]

    def _fragment_config(self):
        """(caps, configuration) of the next draw: the caps that selected a registered
        configuration, None for the unconditional one, an ARB fragment program or texenv."""
        if self._fragment_shader is not None:
            return None, self._fragment_shader
        arb = self._arb_fragment_configuration()       # FRAGMENT_PROGRAM_ARB wins (ARBfp 3.11)
        if arb is not None:
            return None, arb
        best = (None, None)
        for caps, obj in self._fragment_configs:
            if all(c in self.enables for c in caps):
                if best[0] is None or len(caps) > len(best[0]):
                    best = (caps, obj)
        if best[1] is None:
            return self._state_fragment_configuration()    # built by the extensions' calls
        return best

    def _keeps_color_sum_and_fog(self, shader) -> bool:
        """Whether color sum and fog still follow the plugged configuration ``shader``.

        The combiners (RC 3.8.12) and ARB fragment programs (ARBfp 3.11) replace them; an
        ATI fragment shader replaces only texture application and texenv (ATI_text_fragment_
        shader 3.10: "subsequent processing is still applied normally, including fog, color
        sum"; rev 1.0.2: neither did ATI_fragment_shader). So they follow a configuration
        selected by FRAGMENT_SHADER_ATI (without REGISTER_COMBINERS_NV), or one that says so
        itself with ``replaces_color_sum_and_fog = False``.
        """
        if shader is None:
            return False
        own = getattr(shader, "replaces_color_sum_and_fog", None)
        if own is not None:
            return not own
        caps, obj = self._fragment_config()
        return (obj is shader and caps is not None and gl.FRAGMENT_SHADER_ATI in caps
                and gl.REGISTER_COMBINERS_NV not in caps)

    def _bound_textures(self, lod_for=None) -> BoundTextures:
        active = {}
        targets = {}
        for u, unit in enumerate(self.tex_units):
            tgt = unit.active_target()
            if tgt is not None:
                active[u] = self.bound_texture(u, tgt)
        for (u, tgt), _name in self.bindings.items():
            targets[(u, tgt)] = self.bound_texture(u, tgt)
        return BoundTextures(active, targets, lod_for)
